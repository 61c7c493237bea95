"""The FE judges of the ROM-order study (:func:`validate.fe_frc.rom_orders`): how far the FE
amplitude the ROMs are measured against is from the FE's own converged answer, stage by stage.

1. **The time step** (:func:`step_refinement`): every steep-side and force-response orbit whose
   amplitude the generalized-alpha period error could move by more than :data:`STEP_CHECK` runs
   again at h/2 and h/4, extrapolated in the step (:func:`step_ladder`, :func:`richardson`);
2. **the settling** (:func:`settling_judge`): every credible orbit again from its start at the
   finest step of its study, until settled to :data:`JUDGE_TOL`;
3. **the periodic orbit itself** (:func:`shooting_judge`): the FE's orbit by shooting
   (:mod:`validate.fe_periodic`) at every judged point, a failed point continued from a solved
   neighbour (:func:`continue_failed`);
4. **the mesh** (:func:`mesh_study`): the most sensitive orbits again on 2x and 4x the elements,
   extrapolated, with the exact ROM at more modes beside them (:func:`mode_study`,
   :func:`mode_verdict`), the three in :func:`mesh_stage`.

Each stage's ``against_*`` puts its better FE amplitude in place of the previous one in the
study's rows and summary (one helper, :func:`_against`); points of a run and of a page's tables
are matched by :class:`PointMap`.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from .case import Case
from .fe_frc import FrcCurve, FrcSettings, case_elements
from .fe_sweep import DISTINCT_REL, tail_job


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
    # the levels' ratio of element lengths, alike for both pairs (MESH_FACTORS 2, 4: 2)
    ratio = levels[1] / levels[0]
    for p in pts:
        p["amplitude_m1"] = p["amplitude_orbit"]
        a = np.array([p.get(f"amplitude_m{k}", float("nan")) for k in levels])
        d1, d2 = a[0] - a[1], a[1] - a[2]
        whole = bool(np.all(np.isfinite(a)))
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


#: the refined points of least sensitivity whose mesh effect the page sets beside the points left out
LEAST_SENSITIVE = 4


def against_mesh(rows: list[dict], summary: dict, mesh: dict) -> tuple[list[dict], dict]:
    """The rows and summary of :func:`against_orbits` with the mesh-converged FE orbit
    (:func:`mesh_study`) in place where one was found: per row ``fe_amplitude_mesh``,
    ``mesh_refined`` and per ROM ``<order>_err_mesh``; per ROM ``max_abs_err_credible_mesh``,
    ``within_target_mesh`` and ``max_abs_err_credible_unrefined`` (over the credible points the
    mesh study left out, judged by their orbit: what the mesh has not checked), with
    ``unrefined_points`` and their largest :func:`sensitivity`, ``unrefined_max_sensitivity``; and
    ``least_sensitive_refined``: the mesh's largest |change| at the :data:`LEAST_SENSITIVE`
    extrapolated points of least sensitivity (points, sensitivity range, max_abs_change), the
    refined points nearest those left out."""
    from .order_study import CREDIBLE_SLOPE

    best = PointMap((p, p["amplitude_mesh"])
                    for p in mesh.get("points", []) if np.isfinite(p.get("amplitude_mesh", np.nan)))
    out, sm, errs = _against(rows, summary, best, "fe_amplitude_orbit", "mesh", "mesh_refined")
    left = np.array([r["slope"] <= CREDIBLE_SLOPE and not r["mesh_refined"] for r in out])
    sens = [sensitivity(r) for r, x in zip(out, left) if x]
    sm.update(mesh_points=len(best), unrefined_points=int(left.sum()),
              unrefined_max_sensitivity=float(np.nanmax(sens)) if np.isfinite(sens).any() else None)
    for o, e in errs.items():
        sm["models"][o]["max_abs_err_credible_unrefined"] = float(np.nanmax(np.abs(e[left]))) if left.any() else None
    # the mesh's effect nearest the points left out: at the refined points of least sensitivity
    done = sorted((p for p in mesh.get("points", []) if np.isfinite(p.get("mesh_change", np.nan))),
                  key=lambda p: p["sensitivity"])[:LEAST_SENSITIVE]
    sm["least_sensitive_refined"] = ({"points": len(done), "sensitivity": [done[0]["sensitivity"],
                                                                           done[-1]["sensitivity"]],
                                      "max_abs_change": max(abs(p["mesh_change"]) for p in done)} if done else None)
    return out, sm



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
