"""The paper's section 6 studies on the T-beam ROMs (``gmmval study`` runs and prints them).

Each study composes the ROM numerics (sweeps and jumps of :mod:`gmm.sweep`, orbits of
:mod:`gmm.dynamics`, equation residuals of :mod:`gmm.residuals`) into one of the paper's analyses:
:func:`jump_study` (Figs. 8, 9), :func:`spectrum_study` (Figs. 10-12), :func:`mode_count_study` and
:func:`steady_amplitude_by_modes` (Figs. 4, 5), :func:`force_response_study` (Fig. 7),
:func:`amplitude_scaling` and :func:`fixed_point_differences` (how CNDM / INDM depart from the
Lagrangian model), :func:`convergence_study` (in the number of modes). :func:`compute_study` runs
one by name.
"""
from __future__ import annotations

import numpy as np
from tqdm.auto import tqdm

from .dynamics import poincare_section, rom_response, settings_of
from .hb_continuation import hb_sweeps, sweep_peak
from .linear import linear_amplitude
from .models import STUDY_MODELS, build_rom
from .modes import modes_from_case
from .residuals import parseval_table, residual_comparison
from .rom import PolyRom
from .sweep import force_sweep, frequency_sweep, hysteresis, linear_peak


def sweep_jumps(up, down) -> dict:
    """Jumps of an up and a down sweep, whichever way the response curve bends
    (:func:`gmm.sweep.hysteresis`, in the terms of the studies).

    Returns
    -------
    dict with
        character : "hardening" (the up-sweep drops at the fold of the upper branch, the down-sweep
            rises below it), "softening" (the up-sweep rises, the down-sweep drops below it), or
            "no jump";
        up_sweep, down_sweep : [(at, kind)] of every jump met, kind "up" or "down";
        high, low : the higher and the lower jump frequency of the hysteresis loop (None without one);
        width : high - low (None without a loop).
    """
    def rec(s):
        return [(float(d["at"]), d["kind"]) for d in s.info.get("jump_details", [])]

    hy = hysteresis(up, down)
    out = {"up_sweep": rec(up), "down_sweep": rec(down), "character": hy["character"], "high": None, "low": None,
           "width": None}
    if hy["character"] in ("hardening", "softening"):
        out.update(high=max(hy["jump_down"], hy["jump_up"]), low=min(hy["jump_down"], hy["jump_up"]))
        out["width"] = out["high"] - out["low"]
    return out


def rom_sweeps(rom: PolyRom, parameter: str, fixed: float, lo: float, hi: float, points: int,
               directions=("up", "down"), method: str = "hb", settings=None, progress: bool = False,
               provenance=None) -> dict:
    """Sweeps of ``parameter`` ("omega" at fixed w0, or "w0" at fixed Omega) over ``points`` values in
    [lo, hi], {direction: SweepResult}: by harmonic balance, every direction from one traced curve
    (:func:`gmm.hb_continuation.hb_sweeps`; exact folds, the whole curve in ``info["curve"]``), or by
    shooting (:mod:`gmm.sweep`, ``settings`` its RomSettings), the cross-check."""
    if method == "hb":
        res, _ = hb_sweeps(rom, parameter, fixed, lo, hi, points, tuple(directions), provenance=provenance,
                           credible_slope=getattr(settings, "credible_slope", None), progress=progress)
        return res
    if method != "shooting":
        raise ValueError(f"method {method!r}; expected 'hb' or 'shooting'")

    f = frequency_sweep if parameter == "omega" else force_sweep
    return {d: f(rom, fixed, lo, hi, points, d, settings=settings, progress=progress, provenance=provenance)
            for d in directions}


def both_sweeps(rom: PolyRom, parameter: str, fixed: float, lo: float, hi: float, points: int, settings=None,
                method: str = "hb"):
    """The up and the down sweep (:func:`rom_sweeps`) as a pair."""
    res = rom_sweeps(rom, parameter, fixed, lo, hi, points, ("up", "down"), method, settings)
    return res["up"], res["down"]


def frequency_response(rom: PolyRom, w0: float, lo: float, hi: float, points: int, settings=None,
                       method: str = "hb") -> dict:
    """Up and down frequency sweeps of one ROM (:func:`both_sweeps`) and what they show.

    Returns
    -------
    dict with
        peak_omega, peak_amplitude : the largest amplitude (m) and where: on the stable branches of
            the traced harmonic-balance curve (its step control resolves the peak), by shooting on
            the sweep grid;
        character, high, low, width, up_sweep, down_sweep : from :func:`sweep_jumps`;
        jumps : all jump locations met (both sweeps);
        max_step_change : largest relative amplitude change between neighbouring points that the
            sweeps did not flag as a jump (a check that the grid resolves the curve);
        max_slope : largest slope on the sweeps (rad); up, down : the SweepResults.
    """
    up, down = both_sweeps(rom, "omega", w0, lo, hi, points, settings, method)
    # by HB both sweeps share one traced curve; by shooting each has its own grid points
    (peak_omega, peak_amplitude) = max((sweep_peak(s) for s in (up, down)), key=lambda p: p[1])
    unflagged = 0.0
    for s in (up, down):
        a = s.amplitude
        ok = np.array([h != "jump" for h in s.info["how"]][1:])
        ch = np.abs(np.diff(a)) / np.maximum(a[1:], a[:-1])
        unflagged = max(unflagged, float(ch[ok].max()) if ok.any() else 0.0)
    return {"peak_omega": peak_omega, "peak_amplitude": peak_amplitude, **sweep_jumps(up, down),
            "jumps": sorted(set(up.jumps) | set(down.jumps)), "max_step_change": unflagged,
            "max_slope": float(max(max(up.info["max_slope"]), max(down.info["max_slope"]))),
            "method": method, "up": up, "down": down}


def _strip(fr: dict) -> dict:
    return {k: v for k, v in fr.items() if k not in ("up", "down")}


def jump_study(case, models=STUDY_MODELS, w0_values=(0.0002, 0.0004, 0.0006, 0.0008), n_modes: int = 4,
               lo: float = 31.4, hi: float = 32.6, points: int = 241, progress: bool = True) -> dict:
    """Figs. 8, 9: frequency responses of every model at every w0 (up and down sweeps).

    Returns {model: {w0: frequency_response(...) without the SweepResults}} plus "linear_peak":
    the linear model's resonance (Omega, amplitude) at each w0 (the reference for the bend of the
    response curve: a peak above it is hardening, below softening).
    """
    settings = settings_of(case)
    c = case.damping.c
    modes = modes_from_case(case, n_modes)
    out = {"n_modes": n_modes, "range": (lo, hi, points),
           "linear_peak": {w0: linear_peak(modes, c, w0, lo, hi) for w0 in w0_values}}
    jobs = [(m, w0) for m in models for w0 in w0_values]
    for m, w0 in tqdm(jobs, desc="jump study", disable=not progress):
        fr = frequency_response(build_rom(case, m, n_modes), w0, lo, hi, points, settings)
        out.setdefault(m, {})[w0] = _strip(fr)
    return out


def spectrum_study(case, models=("CNDM", "INDM", "LAGRANGE"), omega: float = 32.34, w0: float = 0.0008,
                   n_modes: int = 4) -> dict:
    """Figs. 10-12: harmonics 0..3 x Omega of v2(l2) on the steady orbit reached from the linear
    orbit, for both, quadratic-only and cubic-only terms, each relative to the 1 x Omega
    amplitude, with the response point as the paper plots it (phi2(l2).q, ``paper_output``) and
    with the junction shift u1(l1) (``physical_output``). Also the stroboscopic (Poincare) points
    of the orbit over its output periods: one distinct point = a period-1 orbit."""
    settings = settings_of(case)
    out = {"omega": omega, "w0": w0, "n_modes": n_modes}
    for m in models:
        for terms in ("both", "quadratic", "cubic"):
            for label, shift in (("paper_output", False), ("physical_output", True)):
                if m not in ("CNDM", "INDM") and not shift:
                    continue
                rom = build_rom(case, m, n_modes, terms, output_shift=shift)
                res = rom_response(rom, omega, w0, settings=settings)
                h = res.harmonics
                pc = poincare_section(res)
                out.setdefault(m, {}).setdefault(terms, {})[label] = {
                    "amplitude": res.amplitude, "stable": res.info["stable"],
                    "poincare_spread": float(np.ptp(pc[:, 0]) / max(res.amplitude, 1e-300)),
                    "relative": {k: h[k] / h[1] for k in sorted(h)}}
    return out


def _steady(rom: PolyRom, omega: float, w0: float, settings) -> dict:
    r = rom_response(rom, omega, w0, settings=settings)
    return {"amplitude": r.amplitude, "h0": r.harmonics[0], "h1": r.harmonics[1], "h2": r.harmonics[2],
            "stable": r.info["stable"], "converged": r.ended == "converged"}


def fit_exponent(x, y) -> float:
    """Least-squares slope of log y against log x."""
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.abs(np.asarray(y, float))), 1)[0])


def amplitude_scaling(case, models=("CNDM", "CNDM+shift", "INDM"), reference: str = "LAGRANGE",
                      omega: float = 32.34, w0_values=(1e-5, 2e-5, 4e-5, 8e-5, 1.6e-4), n_modes: int = 4) -> dict:
    """Small-amplitude agreement of the ROMs' steady responses and how their differences scale with w0.

    For every model and w0, on the periodic orbit at ``omega`` (shooting from the linear orbit):

    * ``rel_amplitude``: |A_model - A_ref| / A_ref of the response amplitude (half peak to peak of
      v2(l2)). Models with the same linear part differ here at relative order w0^2 (the first
      harmonic is corrected by the quadratic terms at second and by the cubic terms at first order
      of the correction, both O(w0^2) relative): exponent ``exponent_amplitude`` ~ 2.
    * ``rel_mean``: |h0_model - h0_ref| / h0_ref of the mean offset (0 x Omega), a purely
      quadratic quantity (h0 ~ w0^2): models whose quadratic terms differ keep a constant ratio as
      w0 -> 0 (exponent ~ 0); models that share their quadratic terms would show ~ 1.
    * ``nonlinear_coefficient``: (A_model / A_linear - 1) / w0^2 at the smallest w0, the
      small-amplitude nonlinear correction of each model (A_linear from the LINEAR ROM with the
      same integrator, so the discretization cancels).
    """
    settings = settings_of(case)
    names = ("LINEAR", reference) + tuple(models)
    roms = {m: build_rom(case, m, n_modes) for m in names}
    runs = {m: [_steady(r, omega, w0, settings) for w0 in w0_values] for m, r in roms.items()}
    ref = runs[reference]
    lin = runs["LINEAR"]
    out = {"omega": omega, "w0": list(map(float, w0_values)), "reference": reference, "n_modes": n_modes,
           "amplitude": {m: [x["amplitude"] for x in v] for m, v in runs.items()},
           "mean": {m: [x["h0"] for x in v] for m, v in runs.items()},
           "all_converged": all(x["converged"] for v in runs.values() for x in v),
           "nonlinear_coefficient": {m: (runs[m][0]["amplitude"] / lin[0]["amplitude"] - 1) / w0_values[0] ** 2
                                     for m in (reference,) + tuple(models)},
           "models": {}}
    for m in models:
        ra = [abs(a["amplitude"] - b["amplitude"]) / b["amplitude"] for a, b in zip(runs[m], ref)]
        rm = [abs(a["h0"] - b["h0"]) / abs(b["h0"]) for a, b in zip(runs[m], ref)]
        out["models"][m] = {"rel_amplitude": ra, "rel_mean": rm,
                            "exponent_amplitude": fit_exponent(w0_values, ra),
                            "exponent_mean": fit_exponent(w0_values, rm)}
    return out


def steady_amplitude_by_modes(case, models=("LINEAR", "LAGRANGE", "CNDM", "INDM"), n_values=(1, 2, 3, 4, 5, 6),
                              omega: float = 32.0, w0: float = 0.0008) -> dict:
    """Steady amplitude of v2(l2) at one (Omega, w0) for n = 1..6 modes (the 3 -> 4 mode question of
    section 6: the paper reports a sudden increase). LINEAR also from the exact frequency response."""
    settings = settings_of(case)
    out = {"omega": omega, "w0": w0, "exact_linear": {}}
    for n in n_values:
        out["exact_linear"][n] = float(np.abs(linear_amplitude(case, omega, w0, n)).ravel()[0])
        for m in models:
            r = _steady(build_rom(case, m, n), omega, w0, settings)
            out.setdefault(m, {})[n] = r
    return out


def mode_count_study(case, models=("LINEAR", "CNDM", "INDM", "LAGRANGE"), n_values=(1, 2, 3, 4, 5, 6),
                     w0: float = 0.0008, lo: float = 31.4, hi: float = 32.6, points: int = 241,
                     progress: bool = True) -> dict:
    """Figs. 4, 5: how the frequency response changes with the number of modes n.

    Returns {model: {n: {peak_omega, peak_amplitude, character, high, low, width, max_step_change}}};
    for LINEAR the exact peak of the linear frequency response."""
    settings = settings_of(case)
    c = case.damping.c
    out = {"w0": w0, "range": (lo, hi, points)}
    jobs = [(m, n) for m in models for n in n_values]
    for m, n in tqdm(jobs, desc="mode-count study", disable=not progress):
        if m == "LINEAR":
            om, amp = linear_peak(modes_from_case(case, n), c, w0, lo, hi)
            entry = {"peak_omega": om, "peak_amplitude": amp, "character": "linear", "high": None, "low": None,
                     "width": None}
        else:
            fr = frequency_response(build_rom(case, m, n), w0, lo, hi, points, settings)
            entry = {k: fr[k] for k in ("peak_omega", "peak_amplitude", "character", "high", "low", "width",
                                        "max_step_change", "max_slope")}
        out.setdefault(m, {})[n] = entry
    return out


def force_response_study(case, cases=(("INDM", 32.15), ("CNDM", 32.66), ("LAGRANGE", 32.15), ("LAGRANGE", 32.66),
                                      ("CNDM", 32.15), ("INDM", 32.66)),
                         n_values=(1, 2, 3, 4, 5, 6), lo: float = 0.0001, hi: float = 0.0016, points: int = 76,
                         progress: bool = True) -> dict:
    """Fig. 7: force-response curves (w0 swept up and down at fixed Omega) for n = 1..6 modes.

    The paper shows the INDM at Omega = 32.15 and the CNDM at 32.66 rad/s; the other pairings are
    added for comparison. Returns {"MODEL@OMEGA": {n: {character, high, low, width, amplitude at
    ``hi`` (up sweep), max_slope}}}; here "hardening"/"softening" only name the direction of the
    loop: the up sweep jumps up ("softening" pattern in :func:`sweep_jumps`) when the response
    reaches the upper branch as w0 grows."""
    settings = settings_of(case)
    out = {"range": (lo, hi, points)}
    jobs = [(m, om, n) for m, om in cases for n in n_values]
    for m, om, n in tqdm(jobs, desc="force-response study", disable=not progress):
        up, down = both_sweeps(build_rom(case, m, n), "w0", om, lo, hi, points, settings)
        j = sweep_jumps(up, down)
        out.setdefault(f"{m}@{om}", {})[n] = {
            "loop": j["high"] is not None, "w0_high": j["high"], "w0_low": j["low"], "width": j["width"],
            "up_sweep": j["up_sweep"], "down_sweep": j["down_sweep"],
            "amplitude_at_hi": float(up.amplitude[-1]),
            "max_slope": float(max(max(up.info["max_slope"]), max(down.info["max_slope"])))}
    return out


def fixed_point_differences(case, models=("CNDM", "INDM", "CNDM+shift"), reference: str = "LAGRANGE",
                            points=((32.15, 0.0008), (32.34, 0.0008), (32.66, 0.0008), (32.0, 0.0004)),
                            n_modes: int = 4) -> dict:
    """Steady amplitude of every model at fixed (Omega, w0) (orbit reached from the linear orbit)
    and its relative difference to the reference model."""
    settings = settings_of(case)
    roms = {m: build_rom(case, m, n_modes) for m in (reference,) + tuple(models)}
    out = {"reference": reference, "n_modes": n_modes, "points": []}
    for om, w0 in points:
        amps = {m: rom_response(r, om, w0, settings=settings).amplitude for m, r in roms.items()}
        out["points"].append({"omega": om, "w0": w0, "amplitude": amps,
                              "relative": {m: amps[m] / amps[reference] - 1 for m in models}})
    return out


def convergence_study(case, models=("LAGRANGE", "CNDM", "CNDM+shift", "INDM"), n_values=(4, 6, 8),
                      w0: float = 0.0008, lo: float = 31.4, hi: float = 32.6, points: int = 241,
                      progress: bool = True) -> dict:
    """Peak and jumps of each model as n grows: the CNDM+shift and LAGRANGE differ by a term that
    vanishes as n -> infinity (paper_form.md, section 6), so they should approach each other."""
    return mode_count_study(case, models, n_values, w0, lo, hi, points, progress)


STUDIES = ("residuals", "scaling", "spectra", "fixed", "jumps", "modes", "forces", "convergence")


def compute_study(case, name: str, progress: bool = False) -> dict:
    """The results of the study ``name`` (one of :data:`STUDIES`) on ``case``."""
    if name == "residuals":
        modes = modes_from_case(case, 4)
        roms = {m: build_rom(case, m, 4) for m in ("LAGRANGE", "CNDM", "CNDM+shift", "INDM")}
        res = residual_comparison(roms, "LAGRANGE", 32.34, [1e-6, 1e-5, 1e-4, 8e-4], modes=modes)
        res["parseval"] = parseval_table(case)
        return res
    if name == "scaling":
        return amplitude_scaling(case)
    if name == "spectra":
        return spectrum_study(case)
    if name == "fixed":
        return fixed_point_differences(case)
    if name == "jumps":
        return jump_study(case, progress=progress)
    if name == "modes":
        return {"sweeps": mode_count_study(case, progress=progress), "at_32": steady_amplitude_by_modes(case)}
    if name == "forces":
        return force_response_study(case, progress=progress)
    if name == "convergence":
        return convergence_study(case, progress=progress)
    raise ValueError(f"study {name!r}; expected one of {STUDIES}")
