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

import hashlib
from dataclasses import asdict, dataclass, field

import numpy as np

from .case import Case
from .fe_sweep import DISTINCT_REL, bistability, fe_sweep, rom_comparison, tail_job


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


def mesh_stage(case: Case, study: dict, settings: FrcSettings, *, runs=None, executor=None,
               progress: bool = True) -> None:
    """The mesh stage of the ROM-order study ``study`` (its rows, summary and orbits; changed in
    place): :func:`mesh_study` at its most sensitive orbits, :func:`mode_study` there with its
    :func:`mode_verdict`, and :func:`against_mesh`."""
    study["mesh"] = mesh_study(case, study["rows"], study["orbits"], settings, runs=runs, executor=executor,
                               progress=progress)
    study["mesh"]["rom_modes"] = mode_study(case, study["mesh"]["points"], runs=runs,
                                            omega_range=settings.omega_range, progress=progress)
    study["mesh"]["rom_modes"]["verdict"] = mode_verdict(study["mesh"])
    study["rows"], study["summary"] = against_mesh(study["rows"], study["summary"], study["mesh"])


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


# --------------------------------------------------------------------------- the page

#: marker and colour of the FE runs by the ROM whose orbit started them
START_STYLE = {"LAGRANGE": ("o", "tab:green"), "CNDM": ("s", "tab:blue"), "INDM": ("^", "tab:orange"),
               "LINEAR": ("v", "0.5")}


def figure(curve: FrcCurve, path=None):
    """Every ROM's HB response curve (stable solid, unstable dashed, folds as diamonds) and the FE
    runs, marked by the ROM orbit they started from (filled: settled; open: stopped at t_max)."""
    from .figures import STYLE, _branches, _fig, _legend, _save

    fig, ax = _fig(h=4.6)
    for m, s in curve.sweeps.items():
        _branches(ax, s, f"{m} (HB)", color=STYLE.get(m, {}).get("color"))
    r = curve.runs[np.isfinite(curve.runs["fe_amplitude"].to_numpy(float))]
    for m, (mk, col) in START_STYLE.items():
        g = r[r["start_model"] == m]
        if g.empty:
            continue
        ok = g["ended"] == "converged"
        ax.plot(g["omega"][ok], 1e3 * g["fe_amplitude"][ok], mk, color="black", mfc=col, ms=6, zorder=5,
                label=f"FE from {m} orbit (settled)")
        if (~ok).any():
            ax.plot(g["omega"][~ok], 1e3 * g["fe_amplitude"][~ok], mk, color=col, mfc="none", ms=6, zorder=5,
                    label=f"FE from {m} orbit (not settled)")
    ax.plot([], [], color="0.3", ls=(0, (3, 2)), label="unstable branch")
    ax.plot([], [], "D", color="0.3", mfc="white", ms=4.5, label="fold (jump)")
    ax.set_xlabel("Ω (rad/s)")
    ax.set_ylabel("tip amplitude v2(l2) (mm)")
    ax.set_ylim(bottom=0)
    ax.set_xlim(*curve.runs["omega"].agg(["min", "max"]).to_numpy() + np.array([-0.05, 0.05]))
    ax.grid(alpha=0.3)
    _legend(fig, 3)
    ax.set_title(f"FE frequency response on every branch, w0 = {curve.w0:g} m", fontsize=10)
    return _save(fig, path)


#: the FE runs' columns and their names (with units) in the page's tables/fe_frc_runs_w0_*.csv
RUN_COLUMNS = {"omega": "omega_rad_per_s", "w0": "w0_m", "start_amplitude": "start_amplitude_m",
               "start_mean": "start_mean_m", "fe_amplitude": "fe_amplitude_m", "fe_mean": "fe_mean_m",
               "fe_limit": "fe_limit_m", "remaining": "remaining_frac", "sim_time": "sim_time_s",
               "wall_time": "wall_time_s", "cpu_time": "cpu_time_s"}
#: the ROM-order study's stages as write_page files them in summary.json and tables/
PAGE_STAGES = (("step", "fe_step_refinement"), ("judge", "fe_judge"), ("mesh", "fe_mesh"), ("orbits", "fe_orbits"))


def write_page(case: Case, settings: FrcSettings, curves: list[FrcCurve], out, orders: dict | None = None,
               keep_figures=None) -> "Path":
    """Write ``<out>/<case>_fe_frc/`` (index.html, figures/, tables/, summary.json) under a
    temporary name and swap it in, as the report does; ``keep_figures``: a page directory whose
    response-curve figures are copied in place of drawing them (curves read back by
    :func:`load_page` have no ROM sweeps to draw)."""
    import json
    import os
    import shutil
    import tempfile
    from pathlib import Path

    import jinja2

    from .paths import case_dir
    from .report import _fmt, replace_dir

    final = case_dir(out, f"{case.name}_fe_frc")
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-{os.getpid()}-", dir=final.parent))
    try:
        (tmp / "figures").mkdir()
        (tmp / "tables").mkdir()
        for c in curves:
            name = f"fe_frc_w0_{c.w0:g}.png"
            if keep_figures is not None:
                shutil.copy2(Path(keep_figures) / "figures" / name, tmp / "figures" / name)
            else:
                figure(c, tmp / "figures" / name)
            runs = c.runs.rename(columns=RUN_COLUMNS)
            runs.to_csv(tmp / "tables" / f"fe_frc_runs_w0_{c.w0:g}.csv", index=False, float_format="%.8g")
        summ = {"case": case.name, "case_hash": case.hash(), "settings": settings.to_dict(),
                "curves": summary(curves)}
        if orders is not None:
            from . import order_study as osd

            osd.figure(orders, tmp / "figures" / "rom_orders.png")
            import pandas as pd

            pd.DataFrame(orders["rows"]).to_csv(tmp / "tables" / "rom_orders.csv", index=False, float_format="%.8g")
            summ["rom_orders"] = {**orders["summary"], "force_runs": orders["force_runs"]}
            for stage, table in PAGE_STAGES:
                if orders.get(stage) is not None:
                    summ["rom_orders"][stage] = orders[stage]
                    pd.DataFrame(orders[stage]["points"]).to_csv(tmp / "tables" / f"{table}.csv", index=False,
                                                                 float_format="%.8g")
        (tmp / "summary.json").write_text(json.dumps(summ, indent=1, default=_plain) + "\n")
        env = jinja2.Environment(loader=jinja2.PackageLoader("validate", "templates"),
                                 autoescape=jinja2.select_autoescape(["html", "j2"]))
        env.filters["fmt"] = _fmt
        env.globals["two_level"] = _two_level
        by_row = PointMap((r, r) for r in (orders or {}).get("rows", []))
        env.globals["row_for"] = lambda p: by_row.get(p, {})
        html = env.get_template("fe_frc.html.j2").render(case=case, settings=settings, curves=curves,
                                                         case_file=f"cases/{Path(case.path).name}",
                                                         models=list(curves[0].rom) if curves else [],
                                                         orders=orders, distinct_rel=DISTINCT_REL)
        (tmp / "index.html").write_text(html)
        os.chmod(tmp, 0o755)
        replace_dir(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final


def _plain(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


# --------------------------------------------------------------------------- the FE's time step

#: an FE orbit whose amplitude the time step could move by more than this is run again at half
#: the step: a third of the ROM-order study's target (:data:`validate.order_study.TARGET`), so that
#: what the step leaves unmeasured stays well inside it
STEP_CHECK = 1e-3
#: the order of the FE's time integration (generalized-alpha: second order for every rho_inf)
STEP_ORDER = 2


def period_error(omega_h: float, rho_inf: float) -> float:
    """The relative period elongation T_num / T - 1 of the generalized-alpha scheme (Chung & Hulbert
    1993, the FE's integrator) on an undamped linear oscillator at omega*h: the phase of the
    principal eigenvalues of its amplification matrix. Second order, (omega h)^2 / 12 for the
    trapezoidal rule (rho_inf = 1)."""
    from fem.corotational.dynamics import alpha_parameters

    am, af, g, b = alpha_parameters(rho_inf)
    w2 = omega_h ** 2        # time in units of h, so h = 1 and omega = omega_h
    # (d, v, a)_{n+1}: equilibrium at the generalized midpoint and the Newmark updates
    lhs = np.array([[(1 - af) * w2, 0.0, 1 - am], [1.0, 0.0, -b], [0.0, 1.0, -g]])
    rhs = np.array([[-af * w2, 0.0, -am], [1.0, 1.0, 0.5 - b], [0.0, 1.0, 1 - g]])
    lam = np.linalg.eigvals(np.linalg.solve(lhs, rhs))
    # the principal roots are the complex pair; the third (spurious) root is real, in (-rho_inf, 0]
    phase = float(np.max(np.abs(np.angle(lam[np.abs(lam.imag) > 0]))))
    return omega_h / phase - 1.0


def step_sensitivity(row: dict, h: float, rho_inf: float) -> float:
    """The amplitude change the time step can make at an FE orbit of the ROM-order study: the FE
    curve's local sensitivity |d ln A / d ln Omega| (its ``fe_slope``,
    :func:`validate.order_study.frequency_errors`) times the step's period error at Omega -- the
    step shifts the whole curve in frequency by that much. ``nan`` without a slope (the
    force-response points)."""
    s = row.get("fe_slope", float("nan"))
    if not np.isfinite(s):
        return float("nan")
    return float(abs(s) * row["omega"] / row["fe_amplitude"] * period_error(row["omega"] * h, rho_inf))


def step_refinement(case: Case, curves: list[FrcCurve], rows: list[dict], settings: FrcSettings, *, runs=None,
                    executor=None, progress: bool = True) -> dict:
    """The FE orbits of the ROM-order study whose amplitude the time step could move by more than
    :data:`STEP_CHECK` (:func:`step_sensitivity`: the steep sides of the response curves; and every
    point of the force-response curve, which has no slope in Omega to estimate it with), each run
    again at half and at a quarter of the step from the start of the run that ended on it nearest
    in amplitude (a ROM orbit): a three-level study of the step at every refined orbit
    (:func:`step_ladder`). The step-converged amplitude is the Richardson extrapolation (order
    :data:`STEP_ORDER`) of the two finest levels, A = A_h/4 + (A_h/4 - A_h/2) / (2^p - 1); the
    coarser pair's extrapolation beside it measures what the extrapolation leaves (the judge's own
    step uncertainty), and where the changes exceed the settling noise the observed order shows
    whether the half step was in the asymptotic range. The mesh is kept: its error in omega_1 is
    below 1e-8 relative (the report's FE formulations table), the step's is ~5e-6.

    Returns
    -------
    dict
        ``threshold``, ``time_step``, ``points`` (one dict per refined orbit: curve, omega, w0,
        fe_amplitude, estimate, start, and per level ``amplitude_<h2|h4>``, ``ended_<..>``,
        ``remaining_<..>``, then :func:`step_ladder`'s keys), ``order`` (the observed order at the
        most sensitive point, or None) and ``ladder`` (counts and the largest step uncertainty).
    """
    from .executor import Executor
    from .fe_sweep import run_until_settled
    from .runs import Runs

    runs = runs if runs is not None else Runs(case)
    fem = case.fem
    h, rho = fem.time_step, fem.spectral_radius
    by_w0 = {c.w0: c for c in curves}
    picked = []
    for r in rows:
        est = step_sensitivity(r, h, rho)
        if r["curve"].startswith("force"):
            # a force response has no FE slope in Omega to estimate the step's effect with (and at
            # the peak's Omega it is large on the linear curve's flank): every point is refined
            picked.append({"curve": r["curve"], "omega": float(r["omega"]), "w0": float(r["w0"]),
                           "fe_amplitude": float(r["fe_amplitude"]), "remaining_h": _remaining(r),
                           "estimate": float("nan"), "start": "LAGRANGE force"})
            continue
        if not (np.isfinite(est) and est > STEP_CHECK and r["w0"] in by_w0):
            continue
        start = _nearest_start(by_w0[r["w0"]], r)
        if start is None:
            continue
        picked.append({"curve": r["curve"], "omega": float(r["omega"]), "w0": float(r["w0"]),
                       "fe_amplitude": float(r["fe_amplitude"]), "remaining_h": _remaining(r),
                       "estimate": est, "start": start})
    out = {"threshold": STEP_CHECK, "time_step": h, "spectral_radius": rho, "order_assumed": STEP_ORDER,
           "period_error": period_error(settings.omega_range[1] * h, rho), "points": picked, "order": None,
           "ladder": None}
    if not picked:
        return out
    executor = executor or Executor(progress=progress)
    orbit = _start_orbits(case, runs, picked, settings)

    def job(p, factor):
        res = orbit.get((p["w0"], p["omega"], p["start"]))
        if res is None:
            return None
        over = {"element": settings.element, "time_step": h * factor}
        return (runs.fe_job(p["omega"], p["w0"], res, settings.t_max, overrides=over),
                (p["omega"], p["w0"], res, over))

    # both levels from the same start, independent of each other: handed to the executor together
    made = [(p, tag, job(p, f)) for tag, f in (("h2", 0.5), ("h4", 0.25)) for p in picked]
    made = [(p, tag, j) for p, tag, j in made if j is not None]
    outcomes, _ = run_until_settled(runs, executor, [j[0] for *_, j in made], [j[1] for *_, j in made],
                                    settings.t_max, settings.settle_t_max, desc="FE at h/2 and h/4")
    for (p, tag, _), o in zip(made, outcomes):
        _refined(p, o, tag)
    for p in picked:
        p.update(step_ladder(p))
    best = max((p for p in picked if p["step_converged"] and np.isfinite(p["estimate"])), key=lambda p: p["estimate"],
               default=None)
    if best is not None:
        out["order"] = {"omega": best["omega"], "w0": best["w0"], "amplitude_h": best["fe_amplitude"],
                        "amplitude_h2": best["amplitude_h2"], "amplitude_h4": best["amplitude_h4"],
                        "observed_order": best["observed_order_raw"]}
    conv = [p for p in picked if p["step_converged"]]
    resolved = [p["observed_order"] for p in picked if np.isfinite(p["observed_order"])]
    unc = [p["step_uncertainty"] for p in conv if np.isfinite(p["step_uncertainty"])]
    out["ladder"] = {"points": len(picked), "converged": len(conv),
                     "asymptotic_at_h": sum(bool(p["asymptotic_at_h"]) for p in conv),
                     "orders_resolved": len(resolved),
                     "observed_order_median": float(np.median(resolved)) if resolved else None,
                     "max_step_uncertainty": float(max(unc)) if unc else None}
    return out


def start_orbits(runs, model: str, w0: float, omega: float, n_modes: int | None) -> list:
    """The stable orbits of a ROM at one Omega that FE runs there start from
    (:func:`validate.fe_sweep.rom_orbits` of that one Omega: an up and a down sweep by shooting,
    tens of seconds), cached as a study of the run layer keyed by the source of its module, so
    that a second page recomputes none of them. A decoded orbit carries the same numbers, so the FE
    runs started from it have the same cache keys as from a fresh one.

    Returns
    -------
    list of (branch, :class:`validate.results.ResponseResult`)
    """
    from pathlib import Path

    from . import fe_sweep
    from .results import ResponseResult

    # the module's source, as the studies key theirs (validate.order_study.code_digest)
    code = hashlib.sha256(Path(fe_sweep.__file__).read_bytes()).hexdigest()[:12]

    def compute():
        got = fe_sweep.rom_orbits(runs.case, model, w0, [omega], n_modes=n_modes)[float(omega)]
        return {"orbits": [[b, r.to_dict()] for b, r in got]}

    d = runs.study("fe_start_orbits", {"model": model, "w0": w0, "omega": omega, "modes": n_modes}, compute, code)
    return [(b, ResponseResult.from_dict(r)) for b, r in d["orbits"]]


def _nearest_start(curve: "FrcCurve", row: dict) -> str | None:
    """The start ("<model> <branch>") of the settled run of ``curve`` that ended on the orbit of
    an order-study row and began nearest to it: it settles soonest (a far start needs hundreds of
    seconds more). None where no settled run there is on that orbit."""
    g = curve.runs
    g = g[(g["ended"] == "converged") & np.isclose(g["omega"].to_numpy(float), row["omega"])]
    g = g[np.abs(g["fe_amplitude"].to_numpy(float) / row["fe_amplitude"] - 1) <= DISTINCT_REL]
    if g.empty:
        return None
    src = g.loc[(g["start_amplitude"] - g["fe_amplitude"]).abs().idxmin()]
    return f"{src['start_model']} {src['start_branch']}"


def _start_orbits(case: Case, runs, points: list[dict], settings: FrcSettings) -> dict:
    """The ROM start orbit of each point (keys (w0, omega, start)): a force-response point's own
    (:func:`validate.order_study.force_points`), else :func:`start_orbits` at the point's one
    Omega, so that a run's cache key does not depend on which other points were picked."""
    from .runs import rom_start

    orbit = {}
    for p in points:
        model, branch = p["start"].split()
        if branch == "force":
            orbit[(p["w0"], p["omega"], p["start"])] = rom_start(case, model, p["omega"], p["w0"])[1]
            continue
        for b, res in start_orbits(runs, model, p["w0"], p["omega"], settings.modes):
            orbit[(p["w0"], p["omega"], f"{model} {b}")] = res
    return orbit


def _remaining(row: dict) -> float:
    """The settling fit's remaining drift of an order-study row's FE orbit (the settling tolerance,
    :func:`validate.signals.settled`'s default tolerance 1e-3, where a row does not carry it)."""
    r = row.get("fe_remaining", np.nan)
    return float(r) if r is not None and np.isfinite(r) else 1e-3


def _refined(p: dict, outcome, tag: str) -> None:
    """The refined run's outcome into ``p``: amplitude_<tag>, ended_<tag>, remaining_<tag>."""
    from .executor import Failed

    if isinstance(outcome, Failed):
        p.update({f"amplitude_{tag}": float("nan"), f"ended_{tag}": f"failed: {outcome.error}",
                  f"remaining_{tag}": float("nan")})
        return
    p.update({f"amplitude_{tag}": float(outcome.amplitude), f"ended_{tag}": outcome.ended,
              f"remaining_{tag}": float(outcome.info["steady"]["remaining"])})


def richardson(coarse: float, fine: float, ratio: float, order: float) -> float:
    """The Richardson extrapolation of two levels of a discretization (meshes, time steps) whose
    lengths differ by ``ratio``, the error O(length^order)."""
    return fine + (fine - coarse) / (ratio ** order - 1)


def step_ladder(p: dict) -> dict:
    """The step study of one orbit from its amplitudes at h, h/2 and h/4 (settled runs from one
    start; ``remaining_*`` their settling fits' remaining drift).

    Two levels are on one orbit when both settled and differ by at most
    :data:`validate.fe_sweep.DISTINCT_REL`. The step-converged amplitude is the Richardson value of
    the two finest levels on one orbit with each other (h/2, h/4), A_h/4 + (A_h/4 - A_h/2)/(2^p - 1);
    on a near-vertical side the h to h/2 change can exceed the same-orbit test while h/2 to h/4 is
    a quarter of it, the step's own effect outside its asymptotic range at h. Where all three agree
    the coarser pair's extrapolation gives ``step_uncertainty`` = |R(h/2, h/4) - R(h, h/2)| / A,
    and ``observed_order`` = log2(|A_h - A_h/2| / |A_h/2 - A_h/4|) where both changes exceed the
    settling noise (the sum of the runs' remaining drifts; else nan, ``observed_order_raw`` keeps
    the ratio). ``asymptotic_at_h``: the observed order within 0.5 of :data:`STEP_ORDER` where
    resolved, else the h/2-pair's extrapolation within the uncertainty of the finest pair."""
    a1 = p["fe_amplitude"]
    a2, a4 = p.get("amplitude_h2", np.nan), p.get("amplitude_h4", np.nan)
    ok2, ok4 = p.get("ended_h2") == "converged", p.get("ended_h4") == "converged"
    same12 = bool(ok2 and abs(a2 / a1 - 1) <= DISTINCT_REL)
    same24 = bool(ok2 and ok4 and abs(a4 / a2 - 1) <= DISTINCT_REL)
    k = 2 ** STEP_ORDER - 1
    r12 = richardson(a1, a2, 2, STEP_ORDER) if same12 else np.nan
    r24 = richardson(a2, a4, 2, STEP_ORDER) if same24 else np.nan
    d1, d2 = a1 - a2, a2 - a4
    raw = float(np.log2(abs(d1 / d2))) if same12 and same24 and d2 else np.nan
    noise1 = p.get("remaining_h", 1e-3) + p.get("remaining_h2", np.nan)
    noise2 = p.get("remaining_h2", np.nan) + p.get("remaining_h4", np.nan)
    resolved = bool(np.isfinite(raw) and abs(d1) > noise1 * a2 and abs(d2) > noise2 * a4)
    unc = abs(r24 - r12) / r24 if same12 and same24 else np.nan
    if resolved:
        asym = abs(raw - STEP_ORDER) <= 0.5
    else:
        asym = bool(same12 and same24 and abs(r24 - r12) <= max(abs(a4 - a2) / k, noise2 * a4))
    return {"same_orbit": same12, "same_orbit_h4": same24, "step_converged": same24,
            "amplitude_converged_h2": float(r12), "amplitude_converged": float(r24),
            "step_uncertainty": float(unc), "observed_order_raw": raw,
            "observed_order": raw if resolved else float("nan"), "asymptotic_at_h": bool(asym)}


def _two_level(p: dict) -> bool:
    """A refined orbit judged by its (h, h/2) extrapolation: h/2 on the orbit of h, h/4 unsettled
    or failed."""
    return bool(not p.get("step_converged") and p.get("same_orbit") and p.get("ended_h4") != "converged")


#: two points of one curve at one Omega are the same orbit when their FE amplitudes agree to this
#: (the page's tables hold 8 digits; distinct orbits lie DISTINCT_REL apart)
SAME_POINT = 1e-6


class PointMap:
    """Values by point (curve, Omega, FE amplitude), the amplitude matched to :data:`SAME_POINT`:
    a page run's points and the same points read back from its tables find each other."""

    def __init__(self, items=()):
        self._by = {}
        for p, v in items:
            self._by.setdefault((p["curve"], round(float(p["omega"]), 6)), []).append((float(p["fe_amplitude"]), v))

    def get(self, p: dict, default=None):
        for a, v in self._by.get((p["curve"], round(float(p["omega"]), 6)), ()):
            if abs(a - float(p["fe_amplitude"])) <= SAME_POINT * abs(a):
                return v
        return default

    def __len__(self) -> int:
        return sum(len(v) for v in self._by.values())


def against_step_converged(rows: list[dict], summary: dict, step: dict) -> tuple[list[dict], dict]:
    """The ROM-order study's rows and summary with the step-converged FE beside the FE at its step:
    per row ``fe_amplitude_converged`` (the Richardson value of :func:`step_refinement` where the
    point was refined: from h/2 and h/4 where those stayed on one orbit, from h and h/2 where those
    did and h/4 did not settle, else the FE amplitude as run) and per ROM
    ``<order>_err_converged``; per ROM in the summary ``max_abs_err_credible_converged``,
    ``within_target_converged`` and ``refined_points``. New lists and dicts: the cached study is
    not changed."""
    from .order_study import fit_exponent

    # the finest pair where h/4 settled on the orbit of h/2; the (h, h/2) pair where h/4 did not
    # settle (an h/4 run settled on another orbit leaves the point as run)
    conv = PointMap((p, p["amplitude_converged"] if p.get("step_converged") else p["amplitude_converged_h2"])
                    for p in step["points"] if p.get("step_converged") or _two_level(p))
    out, sm, errs = _against(rows, summary, conv, "fe_amplitude", "converged", "step_refined")
    sm.update(refined_points=len(conv), step_check=step["threshold"])
    slope = np.array([r["slope"] for r in out], float)
    force = np.array([r["curve"].startswith("force") for r in out], bool)
    for o, e in errs.items():
        sm["models"][o]["exponent_force_converged"] = fit_exponent(slope[force], e[force])
    return out, sm


def _against(rows: list[dict], summary: dict, better: dict, base: str, tag: str, flag: str):
    """The rows and summary with a better FE amplitude in place of the ``base`` column where
    ``better`` (a :class:`PointMap`) has one: per row ``flag``,
    ``fe_amplitude_<tag>`` and per ROM ``<order>_err_<tag>``; per ROM in the summary
    ``max_abs_err_credible_<tag>`` and ``within_target_<tag>``. New lists and dicts (the cached
    study is not changed), and per ROM the errors as an array."""
    from .order_study import CREDIBLE_SLOPE, ORDERS, TARGET

    out = []
    for r in rows:
        r = dict(r)
        a = better.get(r)
        r[flag] = a is not None
        r[f"fe_amplitude_{tag}"] = a if a is not None else r[base]
        for o in ORDERS:
            r[f"{o}_err_{tag}"] = r[f"{o}_amplitude"] / r[f"fe_amplitude_{tag}"] - 1
        out.append(r)
    sm = {**summary, "models": {o: dict(v) for o, v in summary["models"].items()}}
    credible = np.array([r["slope"] for r in out], float) <= CREDIBLE_SLOPE
    errs = {}
    for o in ORDERS:
        e = errs[o] = np.array([r[f"{o}_err_{tag}"] for r in out], float)
        m = sm["models"][o]
        m[f"max_abs_err_credible_{tag}"] = float(np.nanmax(np.abs(e[credible]))) if credible.any() else None
        m[f"within_target_{tag}"] = int((np.abs(e[credible]) <= TARGET).sum())
    return out, sm, errs


def _worst(rows: list[dict], summary: dict, errs: dict, tag: str) -> None:
    """Per ROM in ``summary`` ``worst_<tag>``: the credible row of largest |error| (curve, omega,
    w0, err, slope), None without credible rows. ``errs`` as :func:`_against` returns them."""
    from .order_study import CREDIBLE_SLOPE

    credible = np.array([r["slope"] for r in rows], float) <= CREDIBLE_SLOPE
    for o, e in errs.items():
        k = int(np.nanargmax(np.where(credible, np.abs(e), -np.inf))) if credible.any() else None
        summary["models"][o][f"worst_{tag}"] = ({"curve": rows[k]["curve"], "omega": rows[k]["omega"],
                                                 "w0": rows[k]["w0"], "err": float(e[k]),
                                                 "slope": float(rows[k]["slope"])} if k is not None else None)


# --------------------------------------------------------------------------- the judge's settling

#: the settling tolerance of the judge runs: a thirtieth of the ROM-order target
#: (:data:`validate.order_study.TARGET`). At the case's ``[fem] steady_tol`` (1e-3) a run started
#: on a ROM orbit a few per cent off can stop while a slower mode still moves it by several times
#: that tolerance (the settling fit sees the faster decay; ``tests/test_fe_frc.py`` shows it on a
#: two-rate signal): the force-response point at w0 = 0.6 mm stopped 0.38 % above the orbit it
#: settles on at 1e-4.
JUDGE_TOL = 1e-4
#: a judged point is in doubt where order 5 or exact lies farther than this from the step-converged
#: FE: a third of the target (the change the judge makes at the others is the audit of the rest)
JUDGE_DOUBT = 1e-3


def judge_job(runs, p: dict, start, settings: FrcSettings):
    """The judge run of a point of :func:`judge_points` from the ROM orbit ``start``: the run
    layer's FE job (:meth:`validate.runs.Runs.fe_job`) at the point's step with ``steady_tol`` =
    :data:`JUDGE_TOL` for at most ``settle_t_max`` (else ``t_max``) s, its result kept to the last
    :data:`validate.fe_sweep.KEPT_PERIODS` periods (:func:`validate.fe_sweep.tail_job`), cached under its own key."""
    over = {"element": settings.element, "time_step": runs.case.fem.time_step * p["factor"], "steady_tol": JUDGE_TOL}
    j = runs.fe_job(p["omega"], p["w0"], start, float(settings.settle_t_max or settings.t_max), overrides=over)
    return tail_job(runs, j, f"{j.label} (settled to {JUDGE_TOL:g})")


def judge_points(rows: list[dict], step: dict, curves: list[FrcCurve]) -> list[dict]:
    """The order-study points run again settled to :data:`JUDGE_TOL`: every credible point (slope
    <= :data:`validate.order_study.CREDIBLE_SLOPE`, where the claim is made) and every point of
    the force-response curve. A point is ``in_doubt`` where order 5 or exact is farther than
    :data:`JUDGE_DOUBT` from the step-converged FE: the change at the others measures what the
    case's tolerance leaves in verdicts that looked safe. A step-refined point runs at the finest
    level of its step study (h/4) from that study's start, any other at h from the start nearest
    its orbit (:func:`_nearest_start`).

    ``rows`` are :func:`against_step_converged`'s. Returns one dict per point: curve, omega, w0,
    fe_amplitude (as run), fe_amplitude_converged, in_doubt, start, factor (of the step)."""
    from .order_study import CREDIBLE_SLOPE

    refined = PointMap((p, p) for p in step.get("points", []))
    by_w0 = {c.w0: c for c in curves}
    out = []
    for r in rows:
        force = r["curve"].startswith("force")
        if not (r["slope"] <= CREDIBLE_SLOPE or force):
            continue
        doubt = max(abs(r["order 5_err_converged"]), abs(r["exact_err_converged"])) > JUDGE_DOUBT
        p = refined.get(r)
        if p is not None:
            start, factor = p["start"], 0.25
        elif force:
            start, factor = "LAGRANGE force", 1.0
        else:
            start = _nearest_start(by_w0[r["w0"]], r) if r["w0"] in by_w0 else None
            factor = 1.0
        if start is None:
            continue
        out.append({"curve": r["curve"], "omega": float(r["omega"]), "w0": float(r["w0"]),
                    "fe_amplitude": float(r["fe_amplitude"]), "fe_amplitude_converged": float(r["fe_amplitude_converged"]),
                    "in_doubt": bool(doubt), "start": start, "factor": factor})
    return out


def settling_judge(case: Case, curves: list[FrcCurve], rows: list[dict], step: dict, settings: FrcSettings, *,
                   runs=None, executor=None, progress: bool = True) -> dict:
    """The points of :func:`judge_points` run again with ``[fem] steady_tol`` = :data:`JUDGE_TOL`
    for at most ``settle_t_max`` (else ``t_max``) simulated seconds, through the run layer's cache
    and the executor.

    Returns
    -------
    dict
        ``tol``, ``doubt``, ``points`` (judge_points' dicts with amplitude_judge, ended_judge,
        remaining_judge, sim_time_judge and ``shift`` = amplitude_judge / fe_amplitude_converged - 1
        where settled) and ``audit``: counts, the largest |shift| over every settled point and over
        those not in doubt (what the case's tolerance leaves in the verdicts not run again).
    """
    from .executor import Executor, Failed
    from .runs import Runs

    runs = runs if runs is not None else Runs(case)
    pts = judge_points(rows, step, curves)
    out = {"tol": JUDGE_TOL, "doubt": JUDGE_DOUBT, "points": pts, "audit": None}
    if not pts:
        return out
    orbit = _start_orbits(case, runs, pts, settings)
    made = []
    for p in pts:
        res = orbit.get((p["w0"], p["omega"], p["start"]))
        made.append(judge_job(runs, p, res, settings) if res is not None else None)
    jobs = [j for j in made if j is not None]
    got = iter((executor or Executor(progress=progress)).run(runs.cache, jobs, desc=f"FE settled to {JUDGE_TOL:g}"))
    for p, j in zip(pts, made):
        o = next(got) if j is not None else None
        if o is None or isinstance(o, Failed):
            p.update(amplitude_judge=float("nan"), ended_judge=f"failed: {o.error if o else 'no start orbit'}",
                     remaining_judge=float("nan"), sim_time_judge=float("nan"), shift=float("nan"))
            continue
        a = float(o.amplitude)
        ok = o.ended == "converged"
        p.update(amplitude_judge=a, ended_judge=o.ended, remaining_judge=float(o.info["steady"]["remaining"]),
                 sim_time_judge=float(o.sim_time), shift=(a / p["fe_amplitude_converged"] - 1) if ok else float("nan"))
    settled = [p for p in pts if p["ended_judge"] == "converged"]
    quiet = [abs(p["shift"]) for p in settled if not p["in_doubt"]]
    out["audit"] = {"points": len(pts), "in_doubt": sum(p["in_doubt"] for p in pts), "settled": len(settled),
                    "max_abs_shift": max((abs(p["shift"]) for p in settled), default=None),
                    "max_abs_shift_not_in_doubt": max(quiet, default=None),
                    "not_in_doubt_settled": len(quiet)}
    return out


def against_judged(rows: list[dict], summary: dict, judge: dict) -> tuple[list[dict], dict]:
    """The rows and summary of :func:`against_step_converged` with the judge beside them: per row
    ``fe_amplitude_judged`` (the run settled to :data:`JUDGE_TOL` where one was made and settled,
    else the step-converged FE), ``judged`` and per ROM ``<order>_err_judged``; per ROM in the
    summary ``max_abs_err_credible_judged`` and ``within_target_judged``. New lists and dicts."""
    tight = PointMap((p, p["amplitude_judge"])
                     for p in judge.get("points", []) if p.get("ended_judge") == "converged")
    out, sm, errs = _against(rows, summary, tight, "fe_amplitude_converged", "judged", "judged")
    sm.update(judged_points=len(tight), judge_tol=judge.get("tol"))
    _worst(out, sm, errs, "judged")
    return out, sm


# --------------------------------------------------------------------------- the FE's orbits by shooting

@dataclass(frozen=True)
class FeShooting:
    """One FE periodic orbit by shooting (:func:`validate.fe_periodic.fe_periodic_orbit`) as plain
    data: any worker can run it."""

    case: Case
    omega: float
    w0: float
    init: object
    overrides: dict
    start_orbit: object = None          # a neighbour's FePeriodicOrbit: a continuation step

    def __call__(self):
        from .executor import Deterministic, describe
        from .fe_periodic import ShootingError, fe_periodic_orbit

        try:
            return fe_periodic_orbit(self.case, self.omega, self.w0, self.init, overrides=self.overrides,
                                     start_orbit=self.start_orbit)
        except ShootingError as exc:
            # Newton's failure from this start is this start's outcome: cached, not solved again
            raise Deterministic(describe(exc)) from exc


def orbit_job(runs, p: dict, start, extra: dict | None = None, from_orbit=None):
    """The shooting job of a judge point (:func:`judge_points`: its start orbit and its step;
    ``extra`` more ``[fem]`` overrides, e.g. a finer mesh; ``from_orbit`` a solved neighbour's
    FePeriodicOrbit to start from instead, :func:`continuation_neighbour`), cached under the source
    of :mod:`validate.fe_periodic` (not among the model sources)."""
    from pathlib import Path

    from . import fe_periodic
    from .runs import fe_start_state

    init, origin = fe_start_state(runs.case, p["omega"], p["w0"], start)
    over = {"time_step": runs.case.fem.time_step * p["factor"], **(extra or {})}
    code = hashlib.sha256(Path(fe_periodic.__file__).read_bytes()).hexdigest()[:12]
    key = {"omega": p["omega"], "w0": p["w0"], "start": origin, **over, "code": code}
    label = f"FE orbit by shooting at Omega={p['omega']:g}"
    if from_orbit is not None:
        # the neighbour's orbit is itself a cached result: its point and amplitude identify it
        key["continued_from"] = {"omega": from_orbit.omega, "w0": from_orbit.w0, "amplitude": from_orbit.amplitude,
                                 "h": from_orbit.h}
        label += f" from the orbit at Omega={from_orbit.omega:g}, w0={from_orbit.w0:g}"
    return runs.job("fe_orbit", "fem-corotational", key,
                    FeShooting(runs.case, p["omega"], p["w0"], init, over, from_orbit),
                    fe_periodic.FePeriodicOrbit.from_dict, label)


def continuation_neighbour(p: dict, solved: list[tuple[dict, object]]):
    """The solved orbit (of ``solved``: (point, FePeriodicOrbit) pairs, stable) a failed point's
    shooting continues from: on the same curve at the same step, nearest in ln Omega + ln w0 (a
    frequency-response point's neighbours in Omega, a force-response point's in w0); None where
    there is none."""
    cand = [(abs(np.log(q["omega"] / p["omega"])) + abs(np.log(q["w0"] / p["w0"])), k)
            for k, (q, o) in enumerate(solved) if q["curve"] == p["curve"] and q["factor"] == p["factor"]]
    return solved[min(cand)[1]][1] if cand else None


def continue_failed(runs, executor, pts: list[dict], outcome: list, job, desc: str, level=None) -> list:
    """``outcome`` (per point of ``pts``: an FePeriodicOrbit, a Failed or None) with every failed
    point solved again from the orbit of its nearest solved neighbour (:func:`continuation_neighbour`,
    among the points of the same ``level(k)``: a mesh, whose orbits share coordinates), pass after
    pass until no failed point has a neighbour it was not yet continued from (a point solved in one
    pass can be the neighbour of the next). ``job(k, orbit)`` is point k's shooting job from that
    orbit. Next to a fold Newton from the ROM start can fail where it succeeds from a solved
    neighbour."""
    from .executor import Failed

    level = level or (lambda k: None)
    outcome, tried = list(outcome), {}
    while True:
        again = []
        for k, (p, o) in enumerate(zip(pts, outcome)):
            if not isinstance(o, Failed):
                continue
            solved = [(q, r) for j, (q, r) in enumerate(zip(pts, outcome))
                      if level(j) == level(k) and r is not None and not isinstance(r, Failed) and r.stable]
            nb = continuation_neighbour(p, solved)
            if nb is not None and tried.get(k) is not nb:
                tried[k] = nb
                again.append((k, job(k, nb)))
        if not again:
            return outcome
        for (k, _), o in zip(again, executor.run(runs.cache, [j for _, j in again], desc=desc)):
            outcome[k] = o if not isinstance(o, Failed) else Failed(
                o.label, f"{outcome[k].error.split('; continued')[0]}; continued from a neighbour: {o.error}",
                o.exception)


def shooting_judge(case: Case, judge: dict, settings: FrcSettings, *, runs=None,
                   executor=None, progress: bool = True) -> dict:
    """The FE's periodic orbit at every point of the settling judge (:func:`settling_judge`: same
    start, same step) by shooting: the steady state itself, where a transient needs the slowest
    Floquet multiplier's time to reach it. Near the T-beam's bent peak that multiplier is a complex
    pair of modulus 0.995 whose slow beat a settling fit can take for a steady state (at 32.05 rad/s,
    0.8 mm: ``gmmval fem-response cases/tbeam_chen2022.toml --set fem.element=corotational --start rom
    --omega 32.05 --w0 0.0008`` with ``--shoot``, and with ``--set fem.steady_tol=1e-4 --csv FILE``
    for the transient beside it), or on the steep side a real one within 1e-3 of 1 (a time
    constant of hundreds of seconds). A point whose Newton fails from its start (next to a fold,
    where J - I is nearly singular) is solved again from the orbit of its nearest solved neighbour
    (:func:`continuation_neighbour`).

    Returns
    -------
    dict
        ``points``: the judge's points with amplitude_orbit, stable, slowest (|mu| of the slowest
        multiplier), slow_modes, iterations, ended_orbit, continued_from (the neighbour a failed
        point's shooting continued from, :func:`continuation_neighbour`; "" for none) and
        ``shift_orbit`` = amplitude_orbit / amplitude_judge - 1 where the judge settled; ``audit``:
        counts and the largest |shift_orbit|.
    """
    from .executor import Executor, Failed
    from .runs import Runs

    runs = runs if runs is not None else Runs(case)
    pts = [dict(p) for p in judge.get("points", [])]
    out = {"points": pts, "audit": None}
    if not pts or settings.element != "corotational":    # the solver runs the corotational model
        return {"points": [], "audit": None}
    orbit = _start_orbits(case, runs, pts, settings)
    made = []
    for p in pts:
        res = orbit.get((p["w0"], p["omega"], p["start"]))
        made.append(orbit_job(runs, p, res) if res is not None else None)
    executor = executor or Executor(progress=progress)
    got = iter(executor.run(runs.cache, [j for j in made if j is not None], desc="FE orbits by shooting"))
    outcome = [next(got) if j is not None else None for j in made]
    outcome = continue_failed(runs, executor, pts, outcome,
                              lambda k, nb: orbit_job(runs, pts[k], orbit.get((pts[k]["w0"], pts[k]["omega"],
                                                                               pts[k]["start"])), from_orbit=nb),
                              desc="FE orbits by shooting, continued from a neighbour")
    for p, o in zip(pts, outcome):
        if o is None or isinstance(o, Failed):
            p.update(amplitude_orbit=float("nan"), stable=False, slowest=float("nan"), slow_modes=0, iterations=0,
                     continued_from="", ended_orbit=f"failed: {o.error if o else 'no start orbit'}",
                     shift_orbit=float("nan"))
            continue
        settled = p.get("ended_judge") == "converged"
        nb = o.info.get("continued_from")
        p.update(amplitude_orbit=float(o.amplitude), stable=bool(o.stable), slowest=float(o.slowest),
                 slow_modes=int(o.slow_modes), iterations=int(o.iterations), ended_orbit="converged",
                 continued_from=(f"Omega={nb['omega']:g}, w0={nb['w0']:g}" if nb else ""),
                 shift_orbit=(o.amplitude / p["amplitude_judge"] - 1) if settled else float("nan"))
    ok = [p for p in pts if p["ended_orbit"] == "converged"]
    shifts = [abs(p["shift_orbit"]) for p in ok if np.isfinite(p["shift_orbit"])]
    out["audit"] = {"points": len(pts), "converged": len(ok), "stable": sum(p["stable"] for p in ok),
                    "continued": sum(bool(p["continued_from"]) for p in ok),
                    "max_abs_shift_judge": max(shifts, default=None), "judge_settled": len(shifts)}
    return out


def against_orbits(rows: list[dict], summary: dict, orbits: dict) -> tuple[list[dict], dict]:
    """The rows and summary of :func:`against_judged` with the FE's stable periodic orbit (by
    shooting, :func:`shooting_judge`) in place of the judged FE where one was found: per row
    ``fe_amplitude_orbit``, ``orbit`` and per ROM ``<order>_err_orbit``; per ROM in the summary
    ``max_abs_err_credible_orbit``, ``within_target_orbit`` and ``worst_orbit``."""
    best = PointMap((p, p["amplitude_orbit"])
                    for p in orbits.get("points", []) if p.get("ended_orbit") == "converged" and p.get("stable"))
    out, sm, errs = _against(rows, summary, best, "fe_amplitude_judged", "orbit", "orbit")
    sm.update(orbit_points=len(best))
    _worst(out, sm, errs, "orbit")
    return out, sm


#: the meshes of the mesh study: multiples of the case's elements per beam, beside the case's own
MESH_FACTORS = (2, 4)
#: the convergence order in the element length assumed by the mesh study's extrapolation (the
#: corotational element's constant-inertia and shallow-arch approximations are O(l_e^2); observed
#: 2.15 at the T-beam's steepest judged point, 32.060476 rad/s, 0.8 mm:
#: ``gmmval fem-response cases/tbeam_chen2022.toml --set fem.element=corotational --set
#: fem.time_step=6.25e-5 --set fem.elements_per_beam=[64,64,44] --start rom --omega 32.060476 --w0
#: 0.0008 --shoot`` and the same with [32,32,22] and the case's mesh)
MESH_ORDER = 2


def sensitivity(row: dict) -> float:
    """|d ln A / d ln Omega| of the FE curve at an order-study row (its ``fe_slope``, dA/dOmega):
    what turns a shift of the model's frequency into an amplitude error; nan off the frequency
    curves."""
    s = row.get("fe_slope", float("nan"))
    return abs(s * row["omega"] / row["fe_amplitude"]) if s is not None and np.isfinite(s) else float("nan")


def mesh_study(case: Case, rows: list[dict], orbits: dict, settings: FrcSettings, *, runs=None, executor=None,
               progress: bool = True) -> dict:
    """The FE's mesh at the judged points where it matters most: the ``settings.mesh_points``
    solved orbits (:func:`shooting_judge`) of largest :func:`sensitivity` solved again by
    shooting, from the same start at the same step, on :data:`MESH_FACTORS` times the case's
    elements per beam; a three-level study per point: the observed order and the Richardson value
    of the two finest meshes (order :data:`MESH_ORDER`), the coarser pair's extrapolation beside
    it as its uncertainty.

    Returns
    -------
    dict
        ``factors``, ``order_assumed``, ``points``: per point curve, omega, w0, fe_amplitude,
        sensitivity, amplitude_orbit (the case's mesh), ``amplitude_m<k>`` per factor k (1: the
        case's mesh again; nan where the solve failed), ``continued_m<k>`` (the neighbour a finer
        mesh's solve continued from, "" for none), observed_order, mesh_levels (the levels solved,
        e.g. "1,2,4"), amplitude_mesh (the extrapolation of the two finest; where only the middle
        level failed, of the case's and the finest mesh, :func:`richardson`; nan otherwise) and
        mesh_uncertainty (the coarser pair's extrapolation against it; for a two-level point its
        spread over the orders observed at the three-level points).
    """
    from .executor import Executor, Failed
    from .runs import Runs

    runs = runs if runs is not None else Runs(case)
    out = {"factors": list(MESH_FACTORS), "order_assumed": MESH_ORDER, "points": []}
    if not settings.mesh_points:
        return out
    sens = PointMap((r, sensitivity(r)) for r in rows)
    cand = [dict(p, sensitivity=sens.get(p, float("nan")))
            for p in orbits.get("points", []) if p.get("ended_orbit") == "converged" and p.get("stable")]
    cand = sorted((p for p in cand if np.isfinite(p["sensitivity"])), key=lambda p: -p["sensitivity"])
    pts = cand[:settings.mesh_points]
    if not pts:
        return out
    counts = case_elements(case, settings.element)
    orbit = _start_orbits(case, runs, pts, settings)
    # the case's mesh is the orbit stage's solve (continued from a neighbour where it had to be); a
    # finer mesh has other coordinates, so its solve starts from the ROM orbit, and where that
    # fails from the same mesh's orbit of a neighbour
    made = [(p, k) for k in MESH_FACTORS for p in pts if (p["w0"], p["omega"], p["start"]) in orbit]

    def job(i, nb=None):
        p, k = made[i]
        return orbit_job(runs, p, orbit[(p["w0"], p["omega"], p["start"])],
                         {"elements_per_beam": [k * n for n in counts]}, from_orbit=nb)

    executor = executor or Executor(progress=progress)
    got = executor.run(runs.cache, [job(i) for i in range(len(made))], desc="FE orbits on finer meshes")
    got = continue_failed(runs, executor, [p for p, _ in made], got, job,
                          desc="FE orbits on finer meshes, continued from a neighbour", level=lambda i: made[i][1])
    for (p, k), o in zip(made, got):
        ok = not isinstance(o, Failed) and o.stable
        p[f"amplitude_m{k}"] = float(o.amplitude) if ok else float("nan")
        nb = o.info.get("continued_from") if ok else None
        p[f"continued_m{k}"] = f"Omega={nb['omega']:g}, w0={nb['w0']:g}" if nb else ""
    levels = (1, *MESH_FACTORS)
    for p in pts:
        p["amplitude_m1"] = p["amplitude_orbit"]
        a = np.array([p.get(f"amplitude_m{k}", float("nan")) for k in levels])
        d1, d2 = a[0] - a[1], a[1] - a[2]
        whole = bool(np.all(np.isfinite(a)))
        # the levels' ratio of element lengths, alike for both pairs (MESH_FACTORS 2, 4: 2)
        ratio = levels[1] / levels[0]
        p["observed_order"] = float(np.log(abs(d1 / d2)) / np.log(ratio)) if whole and d2 else float("nan")
        p["mesh_levels"] = ",".join(str(k) for k, x in zip(levels, a) if np.isfinite(x))
        r_fine, r_coarse = richardson(a[1], a[2], ratio, MESH_ORDER), richardson(a[0], a[1], ratio, MESH_ORDER)
        p["amplitude_mesh"] = float(r_fine) if whole else float("nan")
        p["mesh_uncertainty"] = float(abs(r_fine - r_coarse) / r_fine) if whole else float("nan")
        p["mesh_change"] = float(r_fine / a[0] - 1) if whole else float("nan")
    # a point whose middle mesh failed (next to a fold its Newton can fail on one mesh and not on
    # the next): the case's and the finest mesh at the assumed order, and as its uncertainty that
    # extrapolation's spread over the orders observed at the three-level points
    seen = [p["observed_order"] for p in pts if np.isfinite(p["observed_order"])]
    for p in pts:
        a1, af = p["amplitude_m1"], p.get(f"amplitude_m{levels[-1]}", float("nan"))
        if np.isfinite(p["amplitude_mesh"]) or not (seen and np.isfinite(a1) and np.isfinite(af)):
            continue
        r = richardson(a1, af, levels[-1], MESH_ORDER)
        spread = [richardson(a1, af, levels[-1], q) for q in (min(seen), max(seen))]
        p.update(amplitude_mesh=float(r), mesh_change=float(r / a1 - 1),
                 mesh_uncertainty=float(max(abs(s - r) for s in spread) / r))
    out["points"] = pts
    return out


#: the ROM mode counts of the mode study beside the mesh study (the order study's 8, and more)
MODE_LEVELS = (8, 10, 12)


def mode_study(case: Case, points: list[dict], *, runs=None, modes=MODE_LEVELS, omega_range=None,
               progress: bool = True) -> dict:
    """The exact-kinematics ROM (:func:`gmm.kinematic.kinematic_rom`) with each of ``modes`` global
    modes at the mesh study's points: the ROM side of the convergence, by the order study's own
    :func:`validate.order_study.rom_errors` (its orbit nearest the point's best FE amplitude).
    Cached as a study of the run layer. ``omega_range``: the page's, which the ROM traces cover
    (a few points of a curve in its hysteresis zone need the branch past the fold,
    :func:`validate.order_study.rom_errors`).

    Returns
    -------
    dict
        ``modes`` and ``points``: per point curve, omega, w0, fe_amplitude and ``exact_n<N>`` per
        mode count N (nan where HB did not converge).
    """
    from . import order_study as osd
    from .runs import Runs

    runs = runs if runs is not None else Runs(case)
    frc = [p for p in points if p["curve"].startswith("FRC")]
    # the ROM orbit nearest the best FE amplitude of the point (its orbit by shooting where solved);
    # per point, not per Omega: in a hysteresis zone two FE orbits share one
    target = [float(p.get("amplitude_orbit", p["fe_amplitude"])) for p in frc]
    params = {"modes": list(modes), "points": [[p["curve"], p["omega"], p["w0"], p["fe_amplitude"], a]
                                               for p, a in zip(frc, target)],
              "omega_range": list(omega_range) if omega_range is not None else None}

    def compute():
        out = [{k: p[k] for k in ("curve", "omega", "w0", "fe_amplitude")} for p in frc]
        orbits = [osd.FeOrbit(p["curve"], p["omega"], p["w0"], a, float("nan")) for p, a in zip(frc, target)]
        for n in modes:
            for p, r in zip(out, osd.rom_errors(case, orbits, n, progress, omega_range)):
                p[f"exact_n{n}"] = float(r["exact_amplitude"])
        return {"modes": list(modes), "points": out}

    return runs.study("rom_modes_at_fe_points", params, compute, osd.code_digest())


def mode_verdict(mesh: dict) -> list[dict]:
    """Per mode count of the mode study (:func:`mode_study`, in ``mesh["rom_modes"]``) the exact
    ROM against the mesh-converged FE (:func:`mesh_study`) at the points where both are known: both
    models refined, the comparison a reviewer asks for at the steepest points.

    Returns
    -------
    list of dict
        modes, points, max_abs_err (None without points), within_target (|e| <= the order
        study's target), worst (curve, omega, err; None without points).
    """
    from .order_study import TARGET

    fe = PointMap((p, p["amplitude_mesh"]) for p in mesh.get("points", [])
                  if np.isfinite(p.get("amplitude_mesh", np.nan)))
    rm = mesh.get("rom_modes") or {}
    out = []
    for n in rm.get("modes", []):
        pairs = [(q, fe.get(q)) for q in rm.get("points", [])]
        e = [(q[f"exact_n{n}"] / a - 1, q) for q, a in pairs
             if a is not None and np.isfinite(q.get(f"exact_n{n}", np.nan))]
        w = max(e, key=lambda t: abs(t[0]), default=None)
        out.append({"modes": int(n), "points": len(e), "max_abs_err": float(abs(w[0])) if w else None,
                    "within_target": sum(abs(x) <= TARGET for x, _ in e),
                    "worst": {"curve": w[1]["curve"], "omega": w[1]["omega"], "err": float(w[0])} if w else None})
    return out


def against_mesh(rows: list[dict], summary: dict, mesh: dict) -> tuple[list[dict], dict]:
    """The rows and summary of :func:`against_orbits` with the mesh-converged FE orbit
    (:func:`mesh_study`) in place where one was found: per row ``fe_amplitude_mesh``,
    ``mesh_refined`` and per ROM ``<order>_err_mesh``; per ROM ``max_abs_err_credible_mesh``,
    ``within_target_mesh``."""
    best = PointMap((p, p["amplitude_mesh"])
                    for p in mesh.get("points", []) if np.isfinite(p.get("amplitude_mesh", np.nan)))
    out, sm, _ = _against(rows, summary, best, "fe_amplitude_orbit", "mesh", "mesh_refined")
    sm.update(mesh_points=len(best))
    return out, sm


def judge_status(case: Case, page, settings: FrcSettings, runs) -> list[dict]:
    """The judge runs (:func:`settling_judge`) of the points of a written page that the run
    layer's cache holds: what a page run in progress (or interrupted) has settled so far. The
    points come from the page's tables (rom_orders.csv, fe_step_refinement.csv and the FE runs
    per w0), so the judge's selection is the one the page's own numbers give; ``runs`` should
    not compute (``Runs(case, compute=False)``): a point whose start orbit is not cached is
    left out.

    Returns
    -------
    list of dict
        judge_points' dicts with amplitude_judge, ended_judge, sim_time_judge, remaining_judge, shift and, per
        ROM, ``<order>_err_judged`` against the judged amplitude and the page's
        ``<order>_err_converged``, plus the orbit's largest slope.
    """
    import pandas as pd
    from pathlib import Path

    from .order_study import ORDERS
    from .runs import Unavailable

    tables = Path(page) / "tables"
    rows = pd.read_csv(tables / "rom_orders.csv").to_dict("records")
    refined = tables / "fe_step_refinement.csv"
    step = {"points": pd.read_csv(refined).to_dict("records") if refined.exists() else []}
    curves = []
    for w0 in settings.w0s:
        g = pd.read_csv(tables / f"fe_frc_runs_w0_{w0:g}.csv").rename(columns={
            "omega_rad_per_s": "omega", "fe_amplitude_m": "fe_amplitude", "start_amplitude_m": "start_amplitude"})
        curves.append(FrcCurve(w0=w0, runs=g, roms=None, verdict={}))
    by_row = PointMap((r, r) for r in rows)
    out = []
    for p in judge_points(rows, step, curves):
        try:
            res = _start_orbits(case, runs, [p], settings)[(p["w0"], p["omega"], p["start"])]
        except (Unavailable, KeyError):
            continue
        j = judge_job(runs, p, res, settings)
        hit = runs.cache.get(j.key, j.decode)
        if hit is None:
            continue
        r = by_row.get(p)
        a = float(hit.amplitude)
        p.update(amplitude_judge=a, ended_judge=hit.ended, sim_time_judge=float(hit.sim_time),
                 remaining_judge=float(hit.info["steady"]["remaining"]), shift=a / p["fe_amplitude_converged"] - 1,
                 slope=float(r["slope"]))
        for o in ORDERS:
            p[f"{o}_err_judged"] = r[f"{o}_amplitude"] / a - 1
            p[f"{o}_err_converged"] = float(r[f"{o}_err_converged"])
        out.append(p)
    return out


def load_page(case: Case, page) -> tuple[FrcSettings, list[FrcCurve], dict]:
    """A page written by :func:`write_page` read back: its settings, its curves (the FE runs of
    tables/, the verdicts, peaks and ROM folds of summary.json; no ROM sweeps, so the page's own
    figures of them are the ones to keep) and its ROM-order study (rows from tables/rom_orders.csv,
    the stages from summary.json).

    Raises
    ------
    UserError
        Where ``page`` holds no such page, one without a ROM-order study, or one of another case
        (its ``case_hash``).
    """
    import json
    from pathlib import Path

    import pandas as pd

    from .errors import UserError

    page = Path(page)
    sj, rows_csv = page / "summary.json", page / "tables" / "rom_orders.csv"
    if not sj.exists() or not rows_csv.exists():
        raise UserError(f"{page}: no fe-frc page with a ROM-order study there (summary.json, tables/rom_orders.csv); "
                        f"expected the directory gmmval fe-frc writes")
    s = json.loads(sj.read_text())
    if s.get("case_hash") != case.hash():
        raise UserError(f"{sj}: case_hash {s.get('case_hash')!r} is not the one of {case.path} ({case.hash()!r}); "
                        f"expected the page of this case as it is now")
    st = {k: (tuple(v) if isinstance(v, list) else v) for k, v in s["settings"].items()}
    settings = FrcSettings(**{k: v for k, v in st.items() if k in FrcSettings.__dataclass_fields__})
    curves = []
    for w0 in settings.w0s:
        c = s["curves"][f"{w0:g}"]
        runs = pd.read_csv(page / "tables" / f"fe_frc_runs_w0_{w0:g}.csv").rename(
            columns={v: k for k, v in RUN_COLUMNS.items()})
        curves.append(FrcCurve(w0=float(w0), runs=runs, roms=None, verdict={"bistable": c["bistable"]},
                               orbits=c["orbits"], fe=c["fe"], rom=c["rom"]))
    ro = dict(s["rom_orders"])
    orders = {"rows": pd.read_csv(rows_csv).to_dict("records"), "force_runs": ro.pop("force_runs", [])}
    for stage, _ in PAGE_STAGES:
        orders[stage] = ro.pop(stage, None)
    orders["summary"] = ro
    return settings, curves, orders


def refine_page(case: Case, page, mesh_points: int, *, order_modes: int | None = None, runs=None, executor=None,
                progress: bool = True) -> tuple[FrcSettings, list[FrcCurve], dict]:
    """The last two stages of the ROM-order study of a written page (:func:`load_page`) by the
    current solver, without the page run before them: the FE orbits by shooting at the page's
    judged points (:func:`shooting_judge`, :func:`against_orbits`) and the mesh study at the
    ``mesh_points`` most sensitive of them (:func:`mesh_study`, :func:`mode_study`,
    :func:`against_mesh`); the FE curves, the step study and the judge as the page has them. With
    ``order_modes`` other than the page's, the ROM side too: the order study's ROMs with that many
    modes at the page's FE points (:func:`validate.order_study.order_study` on the FE orbits of its
    rows), judged again against the page's step study and judge. Returns what :func:`write_page`
    takes to write the page again."""
    from .errors import UserError

    settings, curves, orders = load_page(case, page)
    if orders.get("judge") is None:
        raise UserError(f"{page}: the page has no settling judge (summary.json rom_orders.judge); "
                        f"expected a page of gmmval fe-frc with its judge stage")
    order_modes = settings.order_modes if order_modes is None else int(order_modes)
    if order_modes != settings.order_modes:
        orders = rom_side(case, orders, order_modes, runs=runs, progress=progress)
    settings = FrcSettings(**{**settings.to_dict(), "mesh_points": int(mesh_points), "order_modes": order_modes})
    orders["orbits"] = shooting_judge(case, orders["judge"], settings, runs=runs, executor=executor,
                                      progress=progress)
    orders["rows"], orders["summary"] = against_orbits(orders["rows"], orders["summary"], orders["orbits"])
    mesh_stage(case, orders, settings, runs=runs, executor=executor, progress=progress)
    return settings, curves, orders


def rom_side(case: Case, orders: dict, modes: int, *, runs=None, progress: bool = True) -> dict:
    """The ROM-order study ``orders`` of a page (:func:`load_page`) with its ROMs at ``modes``
    modes: :func:`validate.order_study.order_study` at the FE orbits of its rows (curve, Omega, w0,
    amplitude and settling as the page's table has them), then against the page's step study
    (:func:`against_step_converged`) and judge (:func:`against_judged`); its FE stages kept. A new
    dict."""
    from . import order_study as osd
    from .runs import Runs

    runs = runs if runs is not None else Runs(case)
    points = [osd.FeOrbit(r["curve"], float(r["omega"]), float(r["w0"]), float(r["fe_amplitude"]),
                          float(r["fe_remaining"])) for r in orders["rows"]]
    out = {**orders, **osd.order_study(runs, points, modes, progress)}
    out["rows"], out["summary"] = against_step_converged(out["rows"], out["summary"], out["step"])
    out["rows"], out["summary"] = against_judged(out["rows"], out["summary"], out["judge"])
    return out
