"""Frequency and force sweeps of a ROM with the orbit carried over, jumps and hysteresis
(chen2022 section 6: Figs. 4, 5, 7, 8, 9).

A sweep is what a slow experiment sees: at each parameter value the ROM settles on the
attractor nearest (in time) to where it was. That is computed without long transients:

1. continuation: the periodic orbit at the previous value (secant predictor from the two before)
   is corrected by shooting at the new value (:func:`gmm.dynamics.shoot`), and accepted only if
   it is stable and close to the predictor (Newton can land on a coexisting branch);
2. if that fails, the curve is traced from the last orbit by pseudo-arclength continuation
   (:mod:`gmm.continuation`): either it passes the new value on a stable branch (a steep stretch
   near the cusp of the response curve, where Phi - I is nearly singular and plain Newton loses
   its way) and the sweep goes on, or the branch ends first at a fold (or loses stability: a
   Floquet multiplier leaves the unit circle); that parameter value is the jump. Then the ROM is
   integrated in time from the last orbit at the new value until shooting finds the stable orbit
   it is attracted to (:func:`gmm.dynamics.settle_and_shoot`), and the sweep continues there.

Jump frequencies are thus those of the fold (or instability) of the branch being followed,
independent of the sweep's step. For a hardening response the up-sweep jumps down at the fold of
the upper branch and the down-sweep jumps up at the fold of the lower branch; the hysteresis
width is their difference (:func:`hysteresis`).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from tqdm.auto import tqdm

from validate.results import Provenance, SweepResult
from validate.signals import extrema

from .continuation import trace
from .dynamics import Orbit, RomSettings, linear_guess, scaled_norm, settings_of, settle_and_shoot, shoot
from .linear import frequency_response
from .models import build_rom
from .modes import modes_from_case
from .rom import PolyRom

#: natural continuation is trusted only when the corrected orbit lies within this fraction of |x|
#: (norm of (q, q'/Omega)) of the secant predictor; farther, pseudo-arclength continuation from the
#: last point decides whether the branch reaches the next value or ends at a fold (a jump).
BRANCH_TOL = 0.02
#: first and largest pseudo-arclength step, halved while Newton fails (metric: x relative to |x|
#: of the last orbit, the parameter relative to the sweep range): 5 % of |x| per step is small
#: enough not to hop between coexisting branches, which differ by tens of percent
ARC_DS = (0.05, 0.05)


@dataclass(frozen=True)
class _Point:
    value: float
    orbit: Orbit
    amplitude: float
    mean: float
    slope: float
    how: str


def _measure(rom: PolyRom, orbit: Orbit, value: float, how: str) -> _Point:
    q = orbit.q
    tip = rom.tip(q[:-1])
    lo, hi = extrema(tip, periodic=True)
    return _Point(value, orbit, 0.5 * (hi - lo), 0.5 * (hi + lo), rom.max_slope(q), how)


def _params(parameter: str, value: float, fixed: float) -> tuple[float, float]:
    """(omega, w0) of a sweep point."""
    return (value, fixed) if parameter == "omega" else (fixed, value)


def _is_linear(rom: PolyRom) -> bool:
    return not any(np.any(getattr(rom, k)) for k in ("A", "M1", "M2", "Q2", "Q3", "D2", "H3"))


def _continue(rom, parameter, fixed, prev: list[_Point], value, settings):
    """Shoot at ``value`` from the secant predictor of the last points; the orbit if Newton
    converges to a stable one within ``BRANCH_TOL`` of the predictor, else None (then the
    caller traces the branch by arclength).

    The distance test is what keeps a sweep on its branch: in a hysteresis zone narrower than a
    sweep step (0.03 rad/s for the 4-mode CNDM at w0 = 0.0008 m) Newton started on the lower
    branch next to its fold converges happily to the coexisting upper-branch orbit, and the
    jump would go unnoticed. Near resonance the orbit's phase turns by ~pi across the
    half-power band (~0.05 rad/s), so genuine steps can fail the test too; they cost an
    arclength trace, not a wrong answer."""
    p1 = prev[-1]
    om, w0 = _params(parameter, value, fixed)
    if len(prev) >= 2 and p1.how != "jump-target" and p1.value != prev[-2].value:
        p0 = prev[-2]
        x_pred = p1.orbit.x + (p1.orbit.x - p0.orbit.x) * (value - p1.value) / (p1.value - p0.value)
    elif len(prev) == 1:
        # first step: shift the start orbit by the change of the linearized orbit
        x_pred = p1.orbit.x + linear_guess(rom, om, w0) - linear_guess(rom, *_params(parameter, p1.value, fixed))
    else:
        x_pred = p1.orbit.x
    orbit = shoot(rom, om, w0, x_pred, settings)
    if not orbit.stable:
        return None
    if _is_linear(rom):                         # a damped linear ROM has one periodic orbit only
        return orbit
    # Newton may converge to a stable orbit of ANOTHER branch (near a fold the one being followed
    # ends between two sweep values while the other coexists): accept only an orbit close to the
    # predictor, else let arclength continuation decide whether the branch passes ``value``.
    err = scaled_norm(orbit.x - x_pred, om)
    if err > BRANCH_TOL * max(scaled_norm(p1.orbit.x, om), scaled_norm(orbit.x, om)):
        return None
    return orbit


def _pass_or_fold(rom, parameter, fixed, prev: list[_Point], value, settings, lam_range):
    """Natural continuation failed between the last point and ``value``: trace the curve by
    pseudo-arclength continuation from the last point towards ``value``.

    Returns (orbit at value, None, "") when the branch passes ``value`` stably (a steep stretch
    that defeated plain Newton), else (None, lam_jump, reason): the fold ("fold"), or the last
    stable value before a loss of stability ("loss of stability"), where the followed branch ends;
    or the last value reached when the continuation itself gave up ("continuation failed: ...").
    """
    last = prev[-1]
    direction = 1 if value > last.value else -1
    br = trace(rom, parameter, fixed, last.value, last.orbit.x, lam_min=lam_range[0], lam_max=lam_range[1],
               direction=direction, ds=ARC_DS[0], ds_max=ARC_DS[1], max_points=400, settings=settings, stop_at=value,
               stop_on_fold=True, stop_on_unstable=True)
    if br.ended == "passed stop_at" and all(br.stable):
        l0, l1 = br.lam[-2], br.lam[-1]
        f = (value - l0) / (l1 - l0)
        x = br.x[-2] + f * (br.x[-1] - br.x[-2])
        om, w0 = _params(parameter, value, fixed)
        orbit = shoot(rom, om, w0, x, settings)
        if orbit.stable:
            return orbit, None, ""
    if br.folds:
        return None, br.folds[0], "fold"
    stable_lams = [lam for lam, st in zip(br.lam, br.stable) if st]
    reason = "loss of stability" if br.ended == "unstable" else f"continuation failed: {br.ended}"
    return None, (stable_lams[-1] if stable_lams else last.value), reason


def sweep(rom: PolyRom, parameter: str, values, fixed: float, *, settings: RomSettings | None = None,
          x0=None, progress: bool = True, provenance: Provenance | None = None,
          direction: str | None = None, desc: str | None = None) -> SweepResult:
    """Steady states along ``values`` of ``parameter`` ("omega" with w0 = ``fixed``, or "w0" with
    Omega = ``fixed``), in the order given, the orbit carried from point to point.

    Parameters
    ----------
    x0 : array_like (2n,), optional
        State (q, q') at t = 0 to start from; default the linear orbit at the first value.

    Returns
    -------
    SweepResult
        ``jumps``: the parameter values where the followed branch ends (fold or loss of
        stability); ``info`` holds per point "stable", "max_slope", "credible" (max_slope within
        ``credible_slope``; a sweep leaving that range also says so in ``warnings``),
        "max_floquet_modulus", "how"
        ("start", "continuation", "jump"), the orbit states "x0" and per jump a record in
        "jump_details" (location, next value, "reason": "fold" / "loss of stability" /
        "continuation failed: ...", amplitudes before/after, "down" or "up").
    """
    settings = settings or RomSettings()
    values = np.asarray(values, dtype=float)
    if direction is None:
        direction = "up" if len(values) < 2 or values[-1] >= values[0] else "down"
    t_start = time.perf_counter()
    om, w0 = _params(parameter, values[0], fixed)
    x = linear_guess(rom, om, w0) if x0 is None else np.asarray(x0, float)
    orbit = shoot(rom, om, w0, x, settings)
    how = "start"
    if not orbit.stable:
        orbit, _ = settle_and_shoot(rom, om, w0, x if x0 is not None else np.zeros(2 * rom.n), settings,
                                    first_shot=False)
        how = "start (time integration)"
    pts = [_measure(rom, orbit, values[0], how)]
    kept = [pts[0]]
    jumps, details, warnings = [], [], []
    bar = tqdm(values[1:], desc=desc or f"{rom.name} {parameter} sweep {direction}", disable=not progress,
               leave=False, unit="pt")
    for value in bar:
        orbit = _continue(rom, parameter, fixed, pts, value, settings)
        if orbit is not None:
            pts.append(_measure(rom, orbit, value, "continuation"))
            kept.append(pts[-1])
            continue
        # plain continuation failed: pass a steep stretch by arclength, or find where the branch ends
        pad = 0.5 * abs(values[1] - values[0])
        lam_range = (float(values.min()) - pad, float(values.max()) + pad)
        orbit, lam_jump, reason = _pass_or_fold(rom, parameter, fixed, pts, value, settings, lam_range)
        if orbit is not None:
            pts.append(_measure(rom, orbit, value, "continuation (arclength)"))
            kept.append(pts[-1])
            continue
        last = pts[-1]
        om, w0 = _params(parameter, value, fixed)
        target, settled = settle_and_shoot(rom, om, w0, last.orbit.x, settings, first_shot=False)
        new = _measure(rom, target, value, "jump")
        if not target.stable:
            warnings.append(f"{rom.name}: no stable orbit found at {parameter} = {value:g} after {settled} "
                            "periods of time integration")
        if reason.startswith("continuation failed"):
            warnings.append(f"{rom.name}: arclength continuation gave up between {parameter} = {last.value:g} and "
                            f"{value:g} ({reason}); the jump location is the last point reached, not a fold")
        jumps.append(float(lam_jump))
        details.append({"at": float(lam_jump), "next": float(value), "reason": reason,
                        "amplitude_before": last.amplitude,
                        "amplitude_after": new.amplitude,
                        "kind": "down" if new.amplitude < last.amplitude else "up", "settle_periods": settled})
        pts.append(_measure(rom, target, value, "jump-target"))
        kept.append(new)
    bar.close()
    slopes = np.array([p.slope for p in kept])
    if np.any(slopes > settings.credible_slope):
        bad = values[slopes > settings.credible_slope]
        warnings.append(f"{rom.name}: slopes reach {slopes.max():.2f} rad (> {settings.credible_slope:g} rad) at "
                        f"{parameter} = {bad.min():g}..{bad.max():g}: outside the range where the cubic "
                        "truncation of the ROM is credible")
    n = rom.n
    info = {"stable": [p.orbit.stable for p in kept], "max_slope": slopes.tolist(),
            "credible": (slopes <= settings.credible_slope).tolist(), "credible_slope": settings.credible_slope,
            "max_floquet_modulus": [p.orbit.max_multiplier for p in kept], "how": [p.how for p in kept],
            "x0": [p.orbit.x.tolist() for p in kept], "jump_details": details, "modes": n,
            "wall_time": time.perf_counter() - t_start}
    prov = provenance or Provenance(case_name=str(rom.info.get("case", "")),
                                    case_hash=str(rom.info.get("case_hash", "")), model=rom.name)
    prov = Provenance(case_name=prov.case_name, case_hash=prov.case_hash, model=prov.model,
                      settings={**prov.settings, "parameter": parameter, "modes": n,
                                "steps_per_period": settings.steps_per_period, "shooting_tol": settings.shooting_tol})
    return SweepResult(parameter=parameter, direction=direction, values=values,
                       amplitude=np.array([p.amplitude for p in kept]), mean=np.array([p.mean for p in kept]),
                       fixed=float(fixed), provenance=prov, jumps=tuple(jumps), warnings=tuple(warnings), info=info)


def frequency_sweep(rom: PolyRom, w0: float, lo: float, hi: float, points: int, direction: str = "up",
                    **kw) -> SweepResult:
    """Sweep Omega over ``points`` equally spaced values in [lo, hi], upwards or downwards."""
    values = np.linspace(lo, hi, points)
    return sweep(rom, "omega", values if direction == "up" else values[::-1], w0, direction=direction, **kw)


def force_sweep(rom: PolyRom, omega: float, lo: float, hi: float, points: int, direction: str = "up",
                **kw) -> SweepResult:
    """Force-response curve: sweep w0 over [lo, hi] at fixed Omega (Fig. 7)."""
    values = np.linspace(lo, hi, points)
    return sweep(rom, "w0", values if direction == "up" else values[::-1], omega, direction=direction, **kw)


def hysteresis(up: SweepResult, down: SweepResult) -> dict:
    """Jump locations of an up and a down sweep and the width of the hysteresis zone between,
    whichever way the response curve bends.

    Returns
    -------
    dict with
        character : "hardening" (the up-sweep drops at the fold of the upper branch, the
            down-sweep rises at a lower frequency), "softening" (the up-sweep rises, the down-sweep
            drops at a lower frequency), "no jump", or "jumps without a loop";
        jump_down : where the amplitude drops (the up-sweep's jump of a hardening loop, the
            down-sweep's of a softening one); jump_up : where it rises;
        width : |jump_down - jump_up| (None without a loop);
        up_jumps, down_jumps : every jump location of each sweep.
    """
    def first(res, kind):
        for d in res.info.get("jump_details", []):
            if d["kind"] == kind:
                return float(d["at"])
        return None

    up_down, down_up = first(up, "down"), first(down, "up")
    up_up, down_down = first(up, "up"), first(down, "down")
    if up_down is not None and down_up is not None and up_down >= down_up:
        character, jd, ju = "hardening", up_down, down_up
    elif up_up is not None and down_down is not None and up_up >= down_down:
        character, jd, ju = "softening", down_down, up_up
    else:
        character = "jumps without a loop" if (up.jumps or down.jumps) else "no jump"
        jd, ju = up_down, down_up
    return {"character": character, "jump_down": jd, "jump_up": ju,
            "width": None if jd is None or ju is None else abs(jd - ju),
            "up_jumps": list(up.jumps), "down_jumps": list(down.jumps)}


# --------------------------------------------------------------------------- mode-count study


def linear_peak(modes, c: float, w0: float, lo: float, hi: float) -> tuple[float, float]:
    """(Omega, |v2(l2)|) at the resonance peak of the linear frequency response in [lo, hi]."""
    grid = np.linspace(lo, hi, 2001)
    a = np.abs(frequency_response(modes, c, grid, w0))
    k = int(np.argmax(a))
    a_lo, a_hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    r = minimize_scalar(lambda om: -abs(frequency_response(modes, c, om, w0)[0]), bounds=(a_lo, a_hi),
                        method="bounded", options={"xatol": 1e-9})
    return float(r.x), float(-r.fun)


def mode_count_study(case, model: str, n_values=(1, 2, 3, 4, 5, 6), *, w0: float, lo: float, hi: float,
                     points: int, direction: str = "both", terms: str = "both", progress: bool = True,
                     settings: RomSettings | None = None) -> dict[int, dict]:
    """Figs. 4, 5 (frequency sweeps) for n = 1..6 modes of one model.

    Returns {n: {"up": SweepResult, "down": SweepResult (per ``direction``), "hysteresis": dict,
    "linear_peak": (Omega, amplitude)}}.
    """
    settings = settings or settings_of(case)
    c = case.damping.c
    out = {}
    for n in n_values:
        rom = build_rom(case, model, n, terms)
        entry = {"linear_peak": linear_peak(modes_from_case(case, n), c, w0, lo, hi)}
        if direction in ("up", "both"):
            entry["up"] = frequency_sweep(rom, w0, lo, hi, points, "up", settings=settings, progress=progress,
                                          desc=f"{model} n={n} up")
        if direction in ("down", "both"):
            entry["down"] = frequency_sweep(rom, w0, lo, hi, points, "down", settings=settings, progress=progress,
                                            desc=f"{model} n={n} down")
        if direction == "both":
            entry["hysteresis"] = hysteresis(entry["up"], entry["down"])
        out[n] = entry
    return out
