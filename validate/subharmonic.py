"""The period-doubling study of a report (``[excitation.period_doubling]``: a 2:1 internal resonance) as tables and
findings: each model's threshold, band and saturated levels against the FE's, the multiple-scales reference
(:func:`gmm.multiple_scales.reference`) against the harmonic balance, and the FE transient that confirms the Omega / 2
line in the time domain; every number read off the pipeline's :class:`validate.results.PeriodDoubling` results.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .jsonout import strict
from .results import PeriodDoubling

#: the levels on the period-2 branch where the saturation is compared, as multiples of the FE's
#: threshold (those inside the study's range)
SATURATION_LEVELS = (2.0, 4.0, 8.0)


def _pd_at(result: PeriodDoubling | None) -> list[float]:
    """The parameter values of the result's period doublings, in order ([] without a result)."""
    return [] if result is None else sorted(b["w0"] if result.period_1.parameter == "w0" else b["omega"]
                                            for b in result.bifurcations)


def _labels(pd_results: dict) -> list[str]:
    """The models of the study in their order, FE first."""
    return sorted(dict.fromkeys(label for label, _ in pd_results), key=lambda m: m != "FE")


def _on_branch(result: PeriodDoubling, w0: float, key: str) -> float | None:
    """A component ("half", "one") of the period-2 branch at w0, interpolated (None off it)."""
    for b in result.period_2:
        v = np.asarray(b.values)
        if len(v) > 1 and v.min() <= w0 <= v.max() and np.all(np.diff(v) > 0):
            return float(np.interp(w0, v, b.info["components"][key]))
    return None


def threshold_table(pd_results: dict) -> pd.DataFrame:
    """One row per model: the period doubling of its force-response curve (w0, amplitude) and the
    band of its frequency-response curve (its two period doublings), each against the FE's."""
    ref_w, ref_f = _pd_at(pd_results.get(("FE", "w0"))), _pd_at(pd_results.get(("FE", "omega")))
    rows = []
    for m in _labels(pd_results):
        rw, rf = pd_results.get((m, "w0")), pd_results.get((m, "omega"))
        at_w, at_f = _pd_at(rw), _pd_at(rf)
        row = {"model": m, "w0_threshold": at_w[0] if at_w else None,
               "amp_threshold": rw.bifurcations[0]["amplitude"] if at_w else None,
               "threshold_err_pct": 100 * (at_w[0] / ref_w[0] - 1) if at_w and ref_w and m != "FE" else None,
               "band_low": at_f[0] if len(at_f) == 2 else None, "band_high": at_f[1] if len(at_f) == 2 else None}
        other = row["band_low"] is not None and len(ref_f) == 2 and m != "FE"
        row["band_low_diff"] = row["band_low"] - ref_f[0] if other else None
        row["band_high_diff"] = row["band_high"] - ref_f[1] if other else None
        rows.append(row)
    return pd.DataFrame(rows)


def saturation_table(pd_results: dict) -> pd.DataFrame:
    """The response point's Omega component (mode 2, saturated) and Omega / 2 component (mode 1)
    on each model's period-2 branch at :data:`SATURATION_LEVELS` times the FE's threshold, with
    each ROM's error against the FE at the same w0."""
    fe = pd_results.get(("FE", "w0"))
    if fe is None or not fe.bifurcations:
        return pd.DataFrame()
    th = _pd_at(fe)[0]
    rows = []
    for f in SATURATION_LEVELS:
        w0 = f * th
        ref = {k: _on_branch(fe, w0, k) for k in ("one", "half")}
        if ref["one"] is None:
            continue
        for m in _labels(pd_results):
            r = pd_results.get((m, "w0"))
            if r is None:
                continue
            one, half = _on_branch(r, w0, "one"), _on_branch(r, w0, "half")
            if one is None:                       # no period-2 branch there (LINEAR has none)
                continue
            rows.append({"factor": f, "w0": w0, "model": m, "one": one, "half": half,
                         "one_err_pct": None if m == "FE" else 100 * (one / ref["one"] - 1),
                         "half_err_pct": None if half is None or m == "FE" else 100 * (half / ref["half"] - 1)})
    return pd.DataFrame(rows)


def mms_table(mms: dict | None, pd_results: dict) -> pd.DataFrame:
    """The multiple-scales reference (threshold at the study's Omega, band edges at its level)
    against the harmonic balance of the same Lagrangian ROM (``mms["modes"]``) and of the FE."""
    if mms is None:
        return pd.DataFrame()
    rom = f"LAGRANGE {mms['modes']} modes"
    rows = []

    def add(quantity, unit, value, at_rom, at_fe):
        rows.append({"quantity": quantity, "unit": unit, "mms": value, "rom_hb": at_rom, "fe_hb": at_fe,
                     "rom_vs_mms": None if at_rom is None else at_rom - value if unit == "rad/s" else at_rom / value - 1,
                     "fe_vs_mms": None if at_fe is None else at_fe - value if unit == "rad/s" else at_fe / value - 1})

    def first(label, parameter, k=0):
        at = _pd_at(pd_results.get((label, parameter)))
        return at[k] if len(at) > k else None

    add(f"threshold w0 at Ω = {mms['omega']:g} rad/s", "m", mms["w0"], first(rom, "w0"), first("FE", "w0"))
    for k, edge in enumerate(mms["band"][:2]):
        add(f"{'lower' if k == 0 else 'upper'} band edge at w0 = {mms['level']:g} m", "rad/s", edge,
            first(rom, "omega", k), first("FE", "omega", k))
    return pd.DataFrame(rows)


def convergence_table(mms: dict | None) -> pd.DataFrame:
    """The threshold by multiple scales and by the ROM's harmonic balance at Omega = 2 omega_1 as
    the damping, and with it the threshold amplitude, goes to 0: the expansion's limit."""
    return pd.DataFrame([] if mms is None else [
        {"damping_c": r["damping_c"], "omega": r["omega"], "mms_w0": r["mms_w0"], "hb_w0": r["hb_w0"],
         "hb_vs_mms": None if r["hb_w0"] is None else r["hb_w0"] / r["mms_w0"] - 1} for r in mms["convergence"]])


def findings(pd_results: dict, seeded: dict | None = None) -> list[str]:
    """One sentence per model: its threshold, band and saturated levels against the FE's, naming a
    missed period doubling; and one of the FE transient."""
    th, sat = threshold_table(pd_results), saturation_table(pd_results)
    out = []
    for r in strict(th.to_dict(orient="records"))[0]:
        m = r["model"]
        if m == "FE":
            if r["w0_threshold"] is None:
                out.append("FE: no period doubling inside the study's range.")
                continue
            band = (f"; at the study's level its band of period-2 orbits is {r['band_low']:.5f}..{r['band_high']:.5f} rad/s"
                    if r["band_low"] is not None else "")
            out.append(f"FE: the Ω-periodic orbit loses stability by period doubling at w0 = {r['w0_threshold']:.4g} m "
                       f"(response amplitude {1e3 * r['amp_threshold']:.4f} mm){band}.")
            continue
        if r["w0_threshold"] is None:
            out.append(f"{m}: no period doubling — it misses the saturation (a model without the quadratic modal "
                       "coupling has no threshold).")
            continue
        parts = [f"threshold {r['threshold_err_pct']:+.3f} % from the FE's"]
        if r["band_low_diff"] is not None:
            parts.append(f"band edges {r['band_low_diff']:+.2e} and {r['band_high_diff']:+.2e} rad/s from the FE's")
        s = sat[sat.model == m] if len(sat) else sat
        if len(s):
            parts.append(f"on the period-2 branch (w0 = {', '.join(f'{f:g}' for f in s.factor)} × the FE's threshold) "
                         f"the saturated Ω component within {s.one_err_pct.abs().max():.3f} % and the Ω/2 component "
                         f"within {s.half_err_pct.abs().max():.3f} % of the FE's")
        out.append(f"{m}: " + "; ".join(parts) + ".")
    if seeded is not None:
        out.append(seeded_sentence(seeded, pd_results))
    return out


def headline(pd_results: dict) -> str:
    """The study in one sentence: the FE's threshold, the worst ROM error in the threshold and in
    the saturated levels, and the models that miss the period doubling."""
    th = strict(threshold_table(pd_results).to_dict(orient="records"))[0]
    fe = next((r for r in th if r["model"] == "FE"), None)
    if fe is None or fe["w0_threshold"] is None:
        return "the FE has no period doubling inside the study's range."
    found = [r for r in th if r["model"] != "FE" and r["w0_threshold"] is not None]
    missed = [r["model"] for r in th if r["model"] != "FE" and r["w0_threshold"] is None]
    text = f"the FE's Ω-periodic orbit period-doubles at w0 = {fe['w0_threshold']:.4g} m"
    if found:
        worst = max(found, key=lambda r: abs(r["threshold_err_pct"]))
        sat = saturation_table(pd_results)
        sat = sat[sat.model != "FE"] if len(sat) else sat
        text += f"; the ROMs' thresholds are within {abs(worst['threshold_err_pct']):.3f} % of it ({worst['model']} the worst)"
        if len(sat):
            text += (f" and their saturated levels within {np.nanmax(np.abs(sat.one_err_pct)):.3f} % (Ω) and "
                     f"{np.nanmax(np.abs(sat.half_err_pct)):.3f} % (Ω/2) on the period-2 branch")
    if missed:
        text += f"; {', '.join(missed)} {'misses' if len(missed) == 1 else 'miss'} it"
    return text + "."


def seeded_reference(seeded: dict, pd_results: dict) -> dict | None:
    """The FE harmonic balance's period-2 orbit at the transient's w0: {"half", "one"}."""
    fe = pd_results.get(("FE", "w0"))
    if fe is None:
        return None
    ref = {k: _on_branch(fe, seeded["w0"], k) for k in ("half", "one")}
    return ref if ref["one"] is not None else None


def seeded_sentence(seeded: dict, pd_results: dict) -> str:
    """What the FE transient from a seeded rest shows, against the FE harmonic balance."""
    ref = seeded_reference(seeded, pd_results)
    periods = round(seeded["sim_time"] * seeded["omega"] / (2 * np.pi))
    text = (f"FE transient (corotational, from rest with a mode-1 seed, w0 = {seeded['w0']:.4g} m, {periods} periods at "
            f"h = T/{round(2 * np.pi / seeded['omega'] / seeded['time_step'])}): the tip's spectrum over the last "
            f"{seeded['window']} periods has the Ω/2 line at {1e3 * seeded['half']:.4f} mm beside the Ω line at "
            f"{1e3 * seeded['one']:.4f} mm")
    if ref is not None:
        text += (f", the FE harmonic balance's period-2 orbit {100 * (seeded['half'] / ref['half'] - 1):+.2f} % and "
                 f"{100 * (seeded['one'] / ref['one'] - 1):+.2f} % (the integrator's O(h²) frequency error detunes the "
                 "2:1 resonance)")
    return text + "."


def bifurcations(pd_results: dict) -> dict[str, list[dict]]:
    """Every model's period doublings ({"type": "period_doubling", "omega", "w0", "amplitude"}),
    for the report's JSON."""
    out: dict[str, list[dict]] = {}
    for (m, _), r in pd_results.items():
        out.setdefault(m, []).extend(r.bifurcations)
    return out
