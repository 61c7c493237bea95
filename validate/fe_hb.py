"""The FE response curves of a case by harmonic balance with continuation, and their checks.

The curves are the run layer's (:meth:`validate.runs.Runs.fe_curve_job`); this module says which
curves a case asks for, runs them together and checks them: :func:`mesh_study` (the curves on 2x
and 4x the elements, Richardson-extrapolated along the curve) and :func:`time_domain` (the FE
orbit by shooting at h, h/2 and h/4 from the HB orbit's state, extrapolated to h -> 0).
"""
from __future__ import annotations

import hashlib
import math
from functools import partial

import numpy as np

from fem.corotational.frc import MESH_AUDIT_FACTOR, case_model, harmonic_table
from fem.corotational.modal import solve_modes
from fem.corotational.shooting import FePeriodicOrbit, ShootingError, fe_periodic_orbit

from . import executor
from .case import Case
from .case import level_text as level
from .continuation import MAX_SENSITIVITY, log_slope
from .executor import Deterministic, Failed
from .results import PeriodDoubling, ResponseCurve


def default_range(case: Case) -> tuple[float, float]:
    """The case's Omega range: ``[excitation] sweep``, else 3 % either side of its first resonance."""
    if case.excitation is not None and case.excitation.sweep is not None:
        return tuple(case.excitation.sweep)
    om1 = float(solve_modes(case_model(case), 1)[0][0])
    return 0.97 * om1, 1.03 * om1


def default_w0s(case: Case) -> tuple[float, ...]:
    """The case's base amplitudes: ``[excitation] w0``, else those of its ``[[excitation.points]]``."""
    exc = case.excitation
    return () if exc is None else tuple(exc.w0) or tuple(sorted({p.w0 for p in exc.points}))


def curves(runs, w0s, lam_range: tuple[float, float], *, harmonics: int = 0, executor=None) -> list:
    """The FE curve in Omega over ``lam_range`` at each w0 of ``w0s`` (a failed one a ``Failed``)."""
    jobs = [runs.fe_curve_job("omega", v, *lam_range, harmonics=harmonics) for v in w0s]
    return runs.prefetch(jobs, executor, desc="FE curves by harmonic balance")


def curve_dict(c: ResponseCurve) -> dict:
    """The curve as the command line's JSON: points, folds, bifurcations, peak, hysteresis."""
    key, fixed = ("omega", "w0") if c.parameter == "omega" else ("w0", "omega")
    pts = [{**{k: v for k, v in r.items() if k != fixed},
            "max_multiplier": r["max_multiplier"] if np.isfinite(r["max_multiplier"]) else None} for r in curve_rows(c)]
    zone = c.hysteresis
    return {fixed: c.fixed, "points": pts,
            "folds": [{key: f["at"], "amplitude": f["amplitude"], "exact": f["exact"]} for f in c.folds],
            "bifurcations": [bifurcation_dict(c, b) for b in c.bifurcations],
            "peak": None if c.peak is None else {key: c.peak["at"], "amplitude": c.peak["amplitude"]},
            "hysteresis": None if zone is None else {"from": zone[0], "to": zone[1]},
            "ended": c.ended, "complete": c.complete, "messages": list(c.messages), "wall_time": c.wall_time,
            "harmonic_audit": c.info.get("harmonic_audit"), "mesh_audit": c.info.get("mesh_audit")}


def bifurcation_dict(c: ResponseCurve, b: dict) -> dict:
    """A bifurcation of the curve as the command line's JSON."""
    omega, w0 = (b["at"], c.fixed) if c.parameter == "omega" else (c.fixed, b["at"])
    return {"type": b["kind"], "omega": float(omega), "w0": float(w0), "amplitude": float(b["amplitude"])}


def period_doubling_dict(r: PeriodDoubling) -> dict:
    """A period-doubling result as the command line's JSON: its period doublings and both curves
    (:func:`curve_dict`, with the response point's Omega / 2 and Omega components per point)."""
    def one(c):
        d = curve_dict(c)
        for p, half, full in zip(d["points"], c.info["components"]["half"], c.info["components"]["one"]):
            p["half"], p["one"] = float(half), float(full)
        return d
    return {"bifurcations": r.bifurcations, "period_1": one(r.period_1), "period_2": [one(b) for b in r.period_2]}


def curve_rows(c: ResponseCurve) -> list[dict]:
    """One row per point, for ``--csv``."""
    fixed = "w0" if c.parameter == "omega" else "omega"
    return [{fixed: c.fixed, c.parameter: float(v), "amplitude": float(a), "mean": float(m), "stable": bool(s),
             "max_multiplier": float(mu), "max_slope": float(sl), "harmonics": int(h)}
            for v, a, m, s, mu, sl, h in zip(c.values, c.amplitude, c.mean, c.stable, c.max_multiplier, c.max_slope,
                                             c.harmonics)]


def describe(c: ResponseCurve, timing: bool = True, force: bool = False) -> str:
    """One line: the curve's extent, folds, hysteresis zone, peak (and, with ``timing``, its wall
    time); ``force``: the level is a force F (N)."""
    unit = "rad/s" if c.parameter == "omega" else ("N" if force else "m")
    name = "Omega" if c.parameter == "omega" else ("F" if force else "w0")
    fixed = level(c.fixed, force) if c.parameter == "omega" else f"Omega = {c.fixed:g} rad/s"
    if not len(c.values):
        return f"{fixed}: no curve ({'; '.join(c.messages) or c.ended})"
    parts = [f"{fixed}: {len(c.values)} points over {name} = {c.values.min():.5g}..{c.values.max():.5g} {unit}, "
             f"H = {int(c.harmonics.min())}..{int(c.harmonics.max())}, {int((~c.stable).sum())} unstable"]
    zone = c.hysteresis
    if c.folds:
        parts.append("folds at " + ", ".join(f"{f['at']:.6g} {unit} ({1e3 * f['amplitude']:.3f} mm)"
                                             for f in sorted(c.folds, key=lambda f: f["at"])))
    else:
        parts.append("no fold: a single branch")
    if zone is not None:
        parts.append(f"hysteresis zone {zone[0]:.6g}..{zone[1]:.6g} {unit}")
    parts += [f"{b['kind'].replace('_', ' ')} at {b['at']:.6g} {unit}" for b in c.bifurcations]
    parts.append("no peak inside the range" if c.peak is None else
                 f"peak {1e3 * c.peak['amplitude']:.4f} mm at {c.peak['at']:.6g} {unit}")
    line = "; ".join(parts) + (f" ({c.wall_time:.1f} s)" if timing else "")
    if not c.complete:
        line += "; INCOMPLETE: " + "; ".join(c.messages)
    return line


def audit_text(c: ResponseCurve, kind: str = "harmonic") -> str:
    """The curve's harmonic or mesh audit (``kind``, :mod:`fem.corotational.frc`) in words, or ""."""
    au = c.info.get(f"{kind}_audit") or {}
    if au.get("at") is None and not (au.get("steep") or {}).get("points") and not au.get("failed"):
        return ""
    unit = "rad/s" if c.parameter == "omega" else "m"
    name = "Ω" if c.parameter == "omega" else "w0"
    nth = {1: "", 2: "2nd ", 3: "3rd "}.get(au["every"], f"{au['every']}th ")
    how = (f"with {au['extra_harmonics']} harmonics more" if kind == "harmonic" else
           f"on {au['factor']}× the elements ({', '.join(str(n) for n in au['elements_per_beam'])})")
    text = f"every {nth}point solved again {how} moves the amplitude by at most "
    text += (f"{au['max_change']:.1e} (relative) where |d ln A / d ln {name}| ≤ {MAX_SENSITIVITY:g}" if au["points"]
             else f"(no point with |d ln A / d ln {name}| ≤ {MAX_SENSITIVITY:g})")
    steep = au.get("steep") or {}
    if steep.get("points"):
        text += (f"; on the {steep['points']} steeper points it amounts to a shift of the curve by at most "
                 f"{steep['max_shift']:.1e} {unit}")
    return text + _unaudited(au, unit)


def _unaudited(au: dict, unit: str) -> str:
    """The audit's points whose refined solve failed (not audited: their change is unknown), or ""."""
    failed = au.get("failed") or []
    if not failed:
        return ""
    key = "omega" if unit == "rad/s" else "w0"
    at = ", ".join(f"{f[key]:.4f}" for f in failed[:3]) + (", ..." if len(failed) > 3 else "")
    return (f"; NOT audited at {len(failed)} point{'s' if len(failed) > 1 else ''} where the refined solve "
            f"failed ({at} {unit})")


def uncertainty_text(c: ResponseCurve) -> str:
    """Both audits of a curve in one short clause (the report's findings), and where the curve
    ended early, that nothing beyond is judged."""
    unit = "rad/s" if c.parameter == "omega" else "m"
    changes, shifts, unaudited = [], [], []
    for kind in ("harmonic", "mesh"):
        au = c.info.get(f"{kind}_audit") or {}
        if not au:
            continue
        how = f"+{au['extra_harmonics']} harmonics" if kind == "harmonic" else f"{au['factor']}× elements"
        if au.get("points"):
            changes.append(f"{au['max_change']:.1e} ({how})")
        if (au.get("steep") or {}).get("points"):
            shifts.append(f"{au['steep']['max_shift']:.1e} {unit} ({how})")
        if au.get("failed"):
            unaudited.append(f"{len(au['failed'])} ({how})")
    h = f", H ≤ {int(np.max(c.harmonics))}" if c.harmonics is not None and len(c.harmonics) else ""
    text = f"{len(c.values)} points{h}"
    if changes:
        text += "; A changes by ≤ " + ", ".join(changes)
    if shifts:
        text += "; the steep points shift by ≤ " + ", ".join(shifts)
    if unaudited:
        text += "; points not audited (the refined solve failed): " + ", ".join(unaudited)
    if not changes and not shifts and not unaudited:
        text += "; no audit"
    if not c.complete:
        at = f"{c.values[-1]:.3f} rad/s" if c.parameter == "omega" else f"{1e3 * c.values[-1]:.3g} mm"
        text += f"; the curve ends at {at} ({c.ended}): no model judged past it or above {1e3 * c.amplitude[-1]:.1f} mm"
    return text


def harmonic_tables(case: Case, c: ResponseCurve) -> list[dict]:
    """At the curve's peak and next to each fold, the orbit solved again at H = 1, 3, 5, ... up to
    four beyond the energy test's (the harmonic-convergence tables)."""
    model = case_model(case, {"elements_per_beam": list(c.provenance.settings["elements_per_beam"])})
    orbits = c.info.get("orbits") or {}
    where = ([("the peak", orbits["peak"])] if orbits.get("peak") else []) + [
        (f"next to the fold at {f['at']:.6g}", o) for f, o in zip(c.folds, orbits.get("next_to_folds", []))]
    where = [(label, o, (len(o["c"]) - 1) // 2) for label, o in where]          # and the energy test's H
    return [{"where": label, "omega": o["omega"], "w0": o["w0"], "H": H,
             "rows": harmonic_table(model, o, sorted(set(range(1, H + 5, 2)) | {H, H + 4}))} for label, o, H in where]


#: the mesh study's levels: twice and four times the elements of the case's mesh
MESH_FACTORS = (2, 4)


def refined_overrides(case: Case, factor: int) -> dict:
    """``[fem]`` overrides with ``factor`` times the corotational elements of every beam."""
    return {"elements_per_beam": [factor * int(n) for n in case_model(case).counts]}


def _matched(fine: ResponseCurve, value: float, amplitude: float) -> float:
    """The amplitude of the orbit of ``fine`` at ``value`` nearest to ``amplitude`` (nan if none)."""
    orbits = fine.at(value)
    if not orbits:
        return float("nan")
    return min((o["amplitude"] for o in orbits), key=lambda a: abs(a - amplitude))


def extrapolate(levels) -> tuple[float | None, float]:
    """Three levels of a discretization, each twice as fine as the last (meshes, time steps): the
    order p their changes show (None where they do not shrink monotonically) and the Richardson
    extrapolation of the two finest at p (else at 2)."""
    d1, d2 = levels[1] - levels[0], levels[2] - levels[1]
    p = None if d1 == 0 or d2 == 0 or d1 * d2 < 0 or abs(d2) >= abs(d1) else math.log(abs(d1 / d2)) / math.log(2.0)
    return p, levels[2] + (levels[2] - levels[1]) / (2.0 ** (2.0 if p is None else p) - 1)


def mesh_study(runs, w0s, lam_range, *, executor=None, harmonics: int = 0) -> list[dict]:
    """Per curve in Omega: the case's mesh and :data:`MESH_FACTORS` times its elements, compared along the
    curve point by point; "max_change" is the largest |A_finest / A_case - 1| over the points
    matched on every level outside the folds' shifts, "max_change_last" between the two finest."""
    factors = MESH_FACTORS
    levels = [None] + [refined_overrides(runs.case, k) for k in factors]
    jobs = [runs.fe_curve_job("omega", v, *lam_range, overrides=o, harmonics=harmonics,
                              mesh_audit=MESH_AUDIT_FACTOR if o is None else 0) for o in levels for v in w0s]
    outcomes = runs.prefetch(jobs, executor, desc="FE curves on refined meshes")
    out = []
    for j, v in enumerate(w0s):
        cs = outcomes[j::len(w0s)]         # the curve of v on every level, the case's mesh first
        if not all(isinstance(c, ResponseCurve) for c in cs):
            out.append({"fixed": v, "error": "a refined curve failed"})
            continue
        base = cs[0]
        rows = []
        for val, a in zip(base.values, base.amplitude):
            amps = [float(a)] + [_matched(c, val, a) for c in cs[1:]]
            if not np.all(np.isfinite(amps)):
                continue
            p, ext = extrapolate(amps)
            rows.append({"value": float(val), "amplitudes": amps,
                         "changes": [amps[k + 1] / amps[k] - 1 for k in range(len(amps) - 1)],
                         "order": p, "extrapolated": ext})
        peak = ({k: extrapolate([c.peak[k] for c in cs])[1] for k in ("amplitude", "at")}
                if all(c.peak is not None for c in cs) else None)
        same = len({len(c.folds) for c in cs}) == 1
        fold_levels = list(zip(*[sorted(f["at"] for f in c.folds) for c in cs]))     # per fold, its level positions
        folds = [extrapolate(at)[1] for at in fold_levels] if same and fold_levels else None
        # between the levels' positions of one fold the branches differ in number: there the fold's
        # shift is the measure (``levels[*]["folds"]``), not an amplitude at equal parameter
        windows = [(min(fs), max(fs)) for fs in fold_levels] if same else []
        pad = 1e-6 * max(abs(lam_range[1] - lam_range[0]), 1e-300)
        for r in rows:
            r["fold_window"] = any(lo - pad <= r["value"] <= hi + pad for lo, hi in windows)
        judged = [r for r in rows if not r["fold_window"]]
        ch = [abs(r["amplitudes"][-1] / r["amplitudes"][0] - 1) for r in judged]
        last = [abs(r["changes"][-1]) for r in judged]
        out.append({"fixed": v, "parameter": "omega", "factors": [1, *factors],
                    "levels": [{"factor": k, "elements": c.provenance.settings.get("elements_per_beam"),
                                "peak": c.peak, "folds": [f["at"] for f in c.folds], "points": len(c.values),
                                "complete": c.complete} for k, c in zip([1, *factors], cs)],
                    "points": rows, "matched": len(rows), "of": len(base.values),
                    "in_fold_windows": len(rows) - len(judged),
                    "max_change": max(ch) if ch else None, "max_change_last": max(last) if last else None,
                    "peak": peak, "folds": folds})
    return out


#: the time domain's levels: the case's step, its half and its quarter
STEP_FACTORS = (1, 2, 4)


def sensitivity(c: ResponseCurve) -> np.ndarray:
    """|d ln A / d ln lam| along the curve's own tangent (exact beside a fold), else by differences."""
    return np.asarray(c.sensitivity, float) if c.sensitivity is not None else log_slope(c.values, c.amplitude)


#: a fold's neighbourhood in the time domain: the nearest point on each side whose largest multiplier is this fraction
#: of the damping's distance from 1 (the curve's median over its stable points) from 1; closer, the shooting's Newton
#: meets J - I nearly singular (at 0.6 of it, by the T-beam's 1.2 mm peak, it does not converge)
FOLD_SIDE_GAP = 0.9
#: the other checked points: at least this fraction
SHOOTING_GAP = 0.75


def multiplier_gaps(c: ResponseCurve) -> tuple[np.ndarray, float]:
    """| |mu|max - 1 | at every point and the damping's (its median over the stable points)."""
    gap = np.abs(np.nan_to_num(c.max_multiplier, nan=1.0) - 1.0)
    ref = float(np.median(gap[c.stable])) if np.any(c.stable) else float(np.median(gap))
    return gap, ref


def fold_sides(c: ResponseCurve) -> list[int]:
    """Indices of the points nearest each fold on either side whose largest multiplier is at least
    :data:`FOLD_SIDE_GAP` of the damping's distance from 1: there the time domain checks the
    multipliers, the amplitude's sensitivity being unbounded at the fold."""
    gap, ref = multiplier_gaps(c)
    out: list[int] = []
    for f in c.folds:
        k = int(np.argmin(np.abs(c.values - f["at"]) / (np.ptp(c.values) or 1.0)
                          + np.abs(c.amplitude - f["amplitude"]) / max(c.amplitude.max(), 1e-300)))
        for side in (range(k - 1, -1, -1), range(k + 1, len(c.values))):
            i = next((i for i in side if gap[i] >= FOLD_SIDE_GAP * ref and c.stable[i] == c.stable[side[0]]), None)
            if i is not None and i not in out:
                out.append(i)
    return out


def verification_points(c: ResponseCurve, count: int = 5) -> list[int]:
    """Indices of ``count`` points to check in the time domain (the first, the stable one nearest
    the peak, the middle of each stable branch of a hysteresis zone, then the most sensitive where
    the amplitude check is well posed) and both sides of every fold (:func:`fold_sides`)."""
    v, a, st = c.values, c.amplitude, c.stable
    gap, ref = multiplier_gaps(c)
    ok = st & (sensitivity(c) <= MAX_SENSITIVITY) & (gap >= SHOOTING_GAP * ref)
    cand = np.nonzero(ok)[0]
    sides = fold_sides(c)
    picks: list[int] = []

    def add(i):
        if i is not None and ok[i] and int(i) not in picks and len(picks) < count:
            picks.append(int(i))

    if len(cand):
        add(cand[0])
        if c.peak is not None:
            scale = np.ptp(v) or 1.0
            add(cand[np.argmin(np.abs(v[cand] - c.peak["at"]) / scale
                               + np.abs(a[cand] - c.peak["amplitude"]) / max(a.max(), 1e-300))])
        zone = c.hysteresis
        if zone is not None:
            mid = 0.5 * (zone[0] + zone[1])
            inside = cand[(v[cand] > zone[0]) & (v[cand] < zone[1])]
            if len(inside):
                # the two stable branches by amplitude (the upper one has the more points: not the median)
                cut = 0.5 * (a[inside].min() + a[inside].max())
                for branch in (inside[a[inside] > cut], inside[a[inside] <= cut]):
                    if len(branch):
                        add(branch[np.argmin(np.abs(v[branch] - mid))])
        for i in cand[np.argsort(-sensitivity(c)[cand])]:
            add(i)
    return picks + [i for i in sides if i not in picks]


def attracting_points(c: ResponseCurve, count: int = 5) -> list[int]:
    """Indices of ``count`` stable points where a transient checks which orbit attracts: those of
    :func:`verification_points` a transient can settle on, the peak first."""
    picks = verification_points(c, count)
    head, sides = picks[:2][::-1], [i for i in fold_sides(c) if c.stable[i]]
    out = head + [i for i in sides if i not in head] + [i for i in picks[2:] if c.stable[i]]
    return list(dict.fromkeys(out))[:count]


def _hb_shooting(case: Case, omega: float, w0: float, state: tuple, overrides: dict) -> FePeriodicOrbit:
    """The FE orbit by shooting from an HB orbit's state, uncached: a job's task, as a ``partial``."""
    try:
        # from the HB state the fast transients are small: a short warm-up
        return fe_periodic_orbit(case, omega, w0, None, overrides=overrides, warmup_periods=20, state=state)
    except ShootingError as exc:
        raise Deterministic(executor.describe(exc)) from exc


def shooting_job(runs, c: ResponseCurve, index: int, factor: int):
    """The FE orbit by shooting at the curve's point ``index`` with the step h / ``factor`` from
    its HB state (a Newton that fails is cached as that failure)."""
    om, w0 = (float(c.values[index]), c.fixed) if c.parameter == "omega" else (c.fixed, float(c.values[index]))
    x = np.asarray(c.info["states"][index], float)
    n = len(x) // 2
    over = {"time_step": runs.case.fem.time_step / factor}
    key = {"omega": om, "w0": w0, "start": {"hb_amplitude": float(c.amplitude[index]),
                                            "state": hashlib.sha256(x.tobytes()).hexdigest()[:16]}, **over}
    return runs.job("fe_orbit", "fem-corotational", key, partial(_hb_shooting, runs.case, om, w0, (x[:n], x[n:]), over),
                    FePeriodicOrbit.from_dict, f"FE shooting at {c.parameter}={c.values[index]:g}, h/{factor}")


def time_domain(runs, c: ResponseCurve, indices=None, *, executor=None) -> list[dict]:
    """At the curve's points ``indices`` (default :func:`verification_points`): the shooting orbit at each step factor,
    their extrapolation to h -> 0 and its difference from the HB amplitude; the multipliers of both."""
    indices = verification_points(c) if indices is None else list(indices)
    sens, factors = sensitivity(c), STEP_FACTORS
    jobs = [shooting_job(runs, c, i, k) for i in indices for k in factors]
    outs = runs.prefetch(jobs, executor, desc="FE orbits by shooting at h, h/2, h/4")
    rows = []
    for n, i in enumerate(indices):
        got = outs[n * len(factors):(n + 1) * len(factors)]
        row = {"index": i, c.parameter: float(c.values[i]), "amplitude_hb": float(c.amplitude[i]),
               "stable_hb": bool(c.stable[i]), "multipliers_hb": c.info["multipliers"][i],
               "sensitivity": float(sens[i]), "amplitude_judged": bool(sens[i] <= MAX_SENSITIVITY)}
        if not all(isinstance(g, FePeriodicOrbit) for g in got):
            row["error"] = "; ".join(g.error for g in got if isinstance(g, Failed))
            rows.append(row)
            continue
        amps = [g.amplitude for g in got]
        p, ext = extrapolate(amps)
        mu = [[float(m.real), float(m.imag)] for m in got[-1].multipliers[:6]]
        row.update({"h": [g.h for g in got], "amplitude_shooting": amps, "order": p, "extrapolated": ext,
                    "difference": float(c.amplitude[i] / ext - 1), "stable_shooting": got[-1].stable,
                    "multipliers_shooting": mu, "largest_multiplier_hb": _largest(c.info["multipliers"][i]),
                    "largest_multiplier_shooting": _largest(mu),
                    "multiplier_difference": _multiplier_difference(c.info["multipliers"][i], mu)})
        rows.append(row)
    return rows


def _multiplier_difference(hb_mu, shooting_mu) -> float | None:
    """|max |mu_HB| - max |mu_shooting||: the largest modulus, which decides stability. Not
    multiplier by multiplier: mass-proportional damping gives every mode nearly the same modulus,
    and their phases carry the time step's and the truncated Hill problem's period errors."""
    return abs(_largest(hb_mu) - _largest(shooting_mu)) if hb_mu and shooting_mu else None


def _largest(mu) -> float | None:
    """The largest modulus of multipliers given as [re, im] pairs."""
    return float(max(abs(complex(*m)) for m in mu)) if mu else None
