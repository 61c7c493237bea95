"""The FE frequency-response curve on every branch: does the structure jump where the ROMs do?

Near the first resonance the reduced models disagree on the shape of the response curve itself
(CNDM hardens, INDM softens, LAGRANGE jumps only at larger w0). A report's few FE points cannot
settle that: it takes FE runs at many frequencies, each started from *every* stable orbit of
every ROM there (:func:`validate.fe_sweep.fe_sweep`: inside a ROM's hysteresis zone both of its
orbits), each run until settled. This module runs that matrix at each base amplitude and reads off
what the FE says:

- its orbits at each Omega: the settled FE runs, grouped into distinct orbits when their
  amplitudes differ by more than :data:`validate.fe_sweep.DISTINCT_REL` (the ROMs' coexisting
  orbits differ by tens of per cent);
- its hysteresis zone, if any: the Omegas with two distinct settled FE orbits, and its jump
  frequencies bracketed by the grid; or the demonstration that there is none (every Omega where
  the starts lie apart ends on one orbit);
- its peak: the largest settled amplitude, located on a fine grid around the coarse grid's top
  point (and, where that top is bent -- one neighbour far below it, the response nearly folding --
  a finer grid between the top and that steep neighbour), with a parabola through the three
  highest points where the top is smooth, and the same run with twice the
  elements and half the step (the FE's own discretization error there);
- beside it each ROM's response curve by harmonic balance: folds, hysteresis width, peak.

The FE element is the project's corotational beam (``[fem] element = "corotational"``, the fast
formulation: about 0.075 CPU s per simulated second on the T-beam, ``gmmval bench --fe``; the
report's side-by-side of the formulations shows it within the ANCF model's own uncertainty), so a
run can simulate the several hundred seconds a start far from the FE orbit needs to settle (the
free motion near omega_1 decays by ~0.996 per period). Every run goes through the run layer's
cache and the executor (serially, or on a dask cluster with ``--workers`` / ``--scheduler``).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from .case import Case
from .fe_sweep import DISTINCT_REL, bistability, fe_sweep, rom_comparison


@dataclass(frozen=True)
class FrcSettings:
    """What the FE frequency-response curve runs (defaults: the T-beam's open questions).

    w0s : base amplitudes (m); omega_range, points : the coarse grid (rad/s);
    starts : ROMs whose stable orbits start FE runs; same_start : starts closer than this
    (relative) are one run; element, t_max : FE element and simulated seconds per run at most
    (a run stops once settled to ``[fem] steady_tol``); settle_t_max : a run still unsettled at
    t_max runs again from its start for at most this long (None: not;
    :func:`validate.fe_sweep.run_until_settled`); peak_halfwidth, peak_points : the fine
    grid around the coarse top point; steep_points : where the fine grid's top is bent (a neighbour
    more than :data:`SMOOTH_TOP` below it), this many more Omegas between the top and that steep
    neighbour; rom_points : HB sweep points of the ROM curves; modes : ROM
    modes (None: ``[rom] modes``); force_omega, force_w0s : the FE force-response curve of the
    ROM-order study (:mod:`validate.order_study`; None: no such curve), order_modes : the modes of its
    ROMs (0: no study); mesh_points : the judged points of largest FE sensitivity whose orbit is
    solved again on :data:`MESH_FACTORS` times the elements (:func:`mesh_study`; 0: none)."""

    w0s: tuple[float, ...] = (0.0008, 0.0012)
    omega_range: tuple[float, float] = (31.6, 32.6)
    points: int = 25
    starts: tuple[str, ...] = ("LAGRANGE", "CNDM", "INDM")
    same_start: float = 0.01
    element: str = "corotational"
    t_max: float = 400.0
    settle_t_max: float | None = 2400.0
    peak_halfwidth: float = 0.03
    peak_points: int = 13
    steep_points: int = 6
    rom_points: int = 201
    modes: int | None = None
    force_omega: float | None = 32.05
    force_w0s: tuple[float, ...] = (0.0001, 0.0002, 0.0003, 0.0004, 0.0005, 0.0006, 0.0008, 0.001, 0.0012)
    order_modes: int = 8
    mesh_points: int = 0

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class FrcCurve:
    """The FE frequency-response curve at one w0 and what it shows (see the module docstring)."""

    w0: float
    runs: object                 # pandas.DataFrame of validate.fe_sweep.fe_sweep (coarse and fine grid)
    roms: object                 # ROM orbits at the grid Omegas, with the FE beside them (rom_comparison)
    verdict: dict                # validate.fe_sweep.bistability
    orbits: list = field(default_factory=list)     # per Omega: distinct settled FE amplitudes
    fe: dict = field(default_factory=dict)         # hysteresis zone, jumps, peak, refinement
    rom: dict = field(default_factory=dict)        # per ROM: folds, zone, peak (HB)
    sweeps: dict = field(default_factory=dict)     # per ROM: the HB SweepResult (its traced curve)


def distinct_orbits(runs, rel: float = DISTINCT_REL) -> list[dict]:
    """Per Omega the distinct orbits the settled FE runs ended on (amplitudes grouped when within
    ``rel`` of each other), the unsettled runs counted apart."""
    out = []
    for om, g in runs.groupby("omega", sort=True):
        ok = g[g["ended"] == "converged"]
        amps = sorted(float(a) for a in ok["fe_amplitude"])
        groups: list[list[float]] = []
        for a in amps:
            if groups and a - groups[-1][-1] <= rel * a:
                groups[-1].append(a)
            else:
                groups.append([a])
        starts = g["start_amplitude"].to_numpy(float)
        out.append({"omega": float(om), "orbits": [float(np.mean(x)) for x in groups], "settled": int(len(ok)),
                    "unsettled": int(len(g) - len(ok)),
                    "starts_apart": bool(len(g) > 1 and np.ptp(starts) > rel * starts.max())})
    return out


def fe_hysteresis(orbits: list[dict]) -> dict:
    """The FE's hysteresis zone on the grid: Omegas with two distinct settled orbits, the zone's
    bracket (first and last such Omega, and the neighbouring grid Omegas outside it: each jump lies
    between a zone edge and its outer neighbour) and its width bounds; or ``None`` with the
    evidence of a single branch (Omegas where starts lay apart and all settled on one orbit)."""
    om = [o["omega"] for o in orbits]
    two = [o["omega"] for o in orbits if len(o["orbits"]) >= 2]
    single_tested = [o["omega"] for o in orbits if o["starts_apart"] and len(o["orbits"]) == 1 and not o["unsettled"]]
    open_ = [o["omega"] for o in orbits if o["starts_apart"] and o["unsettled"] and len(o["orbits"]) < 2]
    if not two:
        return {"zone": None, "single_branch_tested_at": single_tested, "undecided_at": open_}
    lo, hi = min(two), max(two)
    i, j = om.index(lo), om.index(hi)
    outer_lo = om[i - 1] if i > 0 else None
    outer_hi = om[j + 1] if j + 1 < len(om) else None
    return {"zone": [lo, hi], "bistable_at": two,
            "lower_jump_between": [outer_lo, lo], "upper_jump_between": [hi, outer_hi],
            "width_min": hi - lo,
            "width_max": (outer_hi - outer_lo) if outer_lo is not None and outer_hi is not None else None,
            "single_branch_tested_at": single_tested, "undecided_at": open_}


#: a peak's neighbours within this fraction of it make a smooth top, where a parabola applies
SMOOTH_TOP = 0.02


def peak_estimate(runs) -> dict:
    """The largest settled FE amplitude, its neighbours on the grid (the peak lies between them)
    and, where the top is smooth (both neighbours within :data:`SMOOTH_TOP` of it), a parabola
    through the three points: its vertex is the peak estimate, |vertex - largest sample| its grid
    uncertainty."""
    ok = runs[runs["ended"] == "converged"]
    best = ok.loc[ok.groupby("omega")["fe_amplitude"].idxmax()].sort_values("omega")
    if best.empty:
        return {"omega": None, "amplitude": None}
    om, a = best["omega"].to_numpy(float), best["fe_amplitude"].to_numpy(float)
    k = int(np.argmax(a))
    out = {"omega": float(om[k]), "amplitude": float(a[k]), "start": str(best["start_model"].iloc[k]),
           "remaining": float(best["remaining"].iloc[k])}
    if 0 < k < len(a) - 1:
        out["neighbours"] = [float(om[k - 1]), float(om[k + 1])]
        out["neighbour_drops"] = [float(1 - a[k - 1] / a[k]), float(1 - a[k + 1] / a[k])]
        c = np.polyfit(om[k - 1:k + 2], a[k - 1:k + 2], 2)
        # a parabola describes a smooth top only: both neighbours within SMOOTH_TOP of the maximum;
        # a bent (nearly folding) resonance drops steeply on one side, and there only the bracket holds
        if c[0] < 0 and max(out["neighbour_drops"]) <= SMOOTH_TOP:
            v = -c[1] / (2 * c[0])
            out.update(vertex_omega=float(v), vertex_amplitude=float(np.polyval(c, v)),
                       grid_uncertainty=float(abs(np.polyval(c, v) - a[k]) / a[k]))
    return out


def steep_side(peak: dict) -> float | None:
    """The grid neighbour of a bent top on its steep side (the one more than :data:`SMOOTH_TOP`
    below the top; the steeper if both are), or None for a smooth top or a top at the grid's end."""
    drops = peak.get("neighbour_drops")
    if not drops or max(drops) <= SMOOTH_TOP:
        return None
    return float(peak["neighbours"][int(np.argmax(drops))])


def rom_curves(runs_layer, case: Case, w0: float, settings: FrcSettings) -> tuple[dict, dict]:
    """Each ROM's HB response curve over the range: folds, hysteresis zone and width, peak on its
    stable branches; and the SweepResults (for the overlay)."""
    from .case import MODELS
    from .compare import sweep_peak
    from .pipeline import hysteresis_zones

    lo, hi = settings.omega_range
    n = settings.modes or case.rom.modes
    out, sweeps = {}, {}
    for m in MODELS:
        s = runs_layer.rom_sweep(m, w0, lo, hi, settings.rom_points, "up", n)
        sweeps[m] = s
        zone = hysteresis_zones({m: [s]}, w0).get(m)
        peak_omega, peak_amplitude = sweep_peak(s)
        out[m] = {"folds": sorted(float(f["at"]) for f in s.info["folds"]), "zone": list(zone) if zone else None,
                  "width": zone[1] - zone[0] if zone else 0.0,
                  "peak_omega": peak_omega, "peak_amplitude": peak_amplitude}
    return out, sweeps


def fe_frc(case: Case, settings: FrcSettings | None = None, *, runs=None, executor=None,
           progress: bool = True) -> list[FrcCurve]:
    """The FE frequency-response curve at every ``settings.w0s`` (see the module docstring)."""
    from .runs import Runs

    settings = settings or FrcSettings()
    runs = runs if runs is not None else Runs(case)
    over = {"element": settings.element}
    out = []
    for w0 in settings.w0s:
        grid = np.round(np.linspace(*settings.omega_range, settings.points), 6)
        kw = dict(n_modes=settings.modes, t_max=settings.t_max, fem_overrides=over, runs=runs,
                  progress=progress, transient_rom=None, executor=executor, same_start=settings.same_start,
                  settle_t_max=settings.settle_t_max)
        coarse, roms = fe_sweep(case, w0, grid, settings.starts, **kw)
        top = peak_estimate(coarse)
        frames, rom_frames = [coarse], [roms]
        if top["omega"] is not None and settings.peak_points:
            h = settings.peak_halfwidth
            fine = np.round(np.linspace(top["omega"] - h, top["omega"] + h, settings.peak_points), 6)
            fine = [om for om in fine if not np.any(np.isclose(om, grid))]
            f_runs, f_roms = fe_sweep(case, w0, fine, (top["start"],), **kw)
            frames.append(f_runs)
            rom_frames.append(f_roms)
        import pandas as pd

        all_runs = pd.concat(frames, ignore_index=True)
        all_roms = pd.concat(rom_frames, ignore_index=True)
        peak = peak_estimate(all_runs)
        steep = steep_side(peak)
        if steep is not None and settings.steep_points:
            # a bent top: the peak lies between the top sample and its steep neighbour, where the
            # fine grid has no point; fill that interval
            taken = all_runs["omega"].to_numpy(float)
            more = np.round(np.linspace(peak["omega"], steep, settings.steep_points + 2)[1:-1], 6)
            more = [om for om in more if not np.any(np.isclose(om, taken))]
            if more:
                s_runs, s_roms = fe_sweep(case, w0, more, (peak["start"],), **kw)
                all_runs = pd.concat([all_runs, s_runs], ignore_index=True)
                all_roms = pd.concat([all_roms, s_roms], ignore_index=True)
                peak = peak_estimate(all_runs)
        if peak["omega"] is not None:
            fine_mesh = {**over, **refined_mesh(case, settings.element)}
            r_runs, _ = fe_sweep(case, w0, [peak["omega"]], (peak["start"],), **{**kw, "fem_overrides": fine_mesh})
            r = r_runs.iloc[0]
            peak["refined_amplitude"] = float(r["fe_amplitude"])
            peak["refined_ended"] = str(r["ended"])
            peak["refinement_change"] = float(r["fe_amplitude"] / peak["amplitude"] - 1)
            # at the edge of a hysteresis zone the refined model may already have jumped: then its
            # run ends on the other orbit, and the difference is a fold's shift, not the peak's error
            peak["refined_same_orbit"] = bool(abs(peak["refinement_change"]) <= DISTINCT_REL)
        orbits = distinct_orbits(all_runs)
        rom, sweeps = rom_curves(runs, case, w0, settings)
        out.append(FrcCurve(w0=float(w0), runs=all_runs, roms=rom_comparison(all_runs, all_roms),
                            verdict=bistability(all_runs, roms=all_roms), orbits=orbits,
                            fe={**fe_hysteresis(orbits), "peak": peak}, rom=rom, sweeps=sweeps))
    return out


def rom_orders(case: Case, curves: list[FrcCurve], settings: FrcSettings, *, runs=None, executor=None,
               progress: bool = True) -> dict | None:
    """The ROM-order study (:func:`validate.order_study.order_study`) at every distinct settled FE
    orbit of ``curves`` and along the FE force-response curve at ``settings.force_omega``; None
    when ``settings.order_modes`` is 0. The force-response runs' outcomes are in
    ``study["force_runs"]`` (unsettled and failed ones named)."""
    from . import order_study as osd
    from .executor import Failed
    from .runs import Runs

    from .fe_judge import (against_judged, against_orbits, against_step_converged, mesh_stage, settling_judge,
                           shooting_judge, step_refinement)

    if not settings.order_modes:
        return None
    runs = runs if runs is not None else Runs(case)
    points, force = osd.frc_points(curves), []
    if settings.force_omega is not None and settings.force_w0s:
        pts, outcomes = osd.force_points(runs, settings.force_omega, settings.force_w0s, settings.t_max,
                                         settings.element, executor, settings.settle_t_max)
        points += pts
        force = [{"w0": float(w), "ended": (f"failed: {o.error}" if isinstance(o, Failed) else o.ended),
                  "amplitude": (None if isinstance(o, Failed) else float(o.amplitude)),
                  "remaining": (None if isinstance(o, Failed) else float(o.info["steady"]["remaining"]))}
                 for w, o in zip(settings.force_w0s, outcomes)]
    study = dict(osd.order_study(runs, points, settings.order_modes, progress))
    study["force_runs"] = force
    study["step"] = step_refinement(case, curves, study["rows"], settings, runs=runs, executor=executor,
                                    progress=progress)
    study["rows"], study["summary"] = against_step_converged(study["rows"], study["summary"], study["step"])
    study["judge"] = settling_judge(case, curves, study["rows"], study["step"], settings, runs=runs,
                                    executor=executor, progress=progress)
    study["rows"], study["summary"] = against_judged(study["rows"], study["summary"], study["judge"])
    study["orbits"] = shooting_judge(case, study["judge"], settings, runs=runs, executor=executor,
                                     progress=progress)
    study["rows"], study["summary"] = against_orbits(study["rows"], study["summary"], study["orbits"])
    if settings.mesh_points:
        mesh_stage(case, study, settings, runs=runs, executor=executor, progress=progress)
    return study



def case_elements(case: Case, element: str) -> list[int]:
    """The case's elements per beam for ``element`` (its ``[fem]`` settings, that element)."""
    from fem.build import element_counts

    fem = case.fem.replace(file=f"{case.path} (fem overrides)", nbeams=len(case.beams), element=element)
    return list(element_counts(case, fem))


def refined_mesh(case: Case, element: str) -> dict:
    """[fem] overrides of the refinement check: twice the elements per beam, half the step."""
    return {"elements_per_beam": [2 * n for n in case_elements(case, element)], "time_step": 0.5 * case.fem.time_step}


def summary(curves: list[FrcCurve]) -> dict:
    """Plain data of the curves (summary.json): per w0 the FE verdict, zone, jumps, peak, and
    every ROM's folds, width and peak beside them."""
    return {f"{c.w0:g}": {"fe": c.fe, "rom": c.rom, "bistable": c.verdict["bistable"],
                          "runs": int(len(c.runs)), "settled": int((c.runs["ended"] == "converged").sum()),
                          "orbits": c.orbits} for c in curves}
