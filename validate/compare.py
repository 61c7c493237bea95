"""Comparisons of the models of one case: tables and metrics from computed results.

Nothing here runs a solver: :func:`compare` turns a :class:`validate.pipeline.CaseResults` into a
:class:`Comparison`, pandas tables for the report and a flat list of :class:`Metric` keyed as the
case file's thresholds (:data:`validate.case.METRICS`). Definitions (sections of chen2022):

- Re % (section 5): |omega - omega_ref| / omega_ref x 100; MAC of the sampled transverse shapes.
- Amplitude error (Fig. 6): (A - A_FE) / A_FE x 100, A the steady amplitude (half peak-to-peak) of
  the response point's displacement or velocity; mean error (m - m_FE) / A_FE x 100.
- Orbit error: max_theta |u(theta) - u_FE(theta)| / A_FE x 100 over the last period on the same
  excitation phase theta = Omega t mod 2 pi, zero only if amplitude, mean, wave form and phase
  all agree; the first-harmonic phase difference beside it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline

from gmm.hb_continuation import sweep_peak

from . import curves, formulations, subharmonic
from .case import METRICS, MODELS
from .case.metrics import STEADY_PREFIXES
from .mass_mac import aligned_shapes, mass_mac
from .results import ModalResult, ResponseResult, mac
from .signals import last_periods
from .signals import steady_state
from .slewing import AGGREGATES, measure_in_report_units, slewing_metrics

#: harmonic orders shown in the spectra (Figs. 10-12 of chen2022 show 0..3)
ORDERS = (0, 1, 2, 3, 4, 5)


@dataclass(frozen=True)
class Metric:
    """One number of the comparison, a metric of the registry (:data:`validate.case.METRICS`: its
    description, unit and group); ``value`` is ``None`` when its data are missing (``reason``)."""

    key: str
    value: float | None
    reason: str = ""

    @property
    def spec(self):
        return METRICS[self.key]


@dataclass
class Comparison:
    """Tables and metrics of one case."""

    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    metrics: list[Metric] = field(default_factory=list)
    missing: list[Any] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)

    def metric(self, key: str) -> Metric | None:
        return next((m for m in self.metrics if m.key == key), None)

    def value(self, key: str) -> float | None:
        """The value of metric ``key``, None when it is missing or was not computed."""
        m = self.metric(key)
        return None if m is None else m.value


def re_pct(value, ref, signed: bool = False):
    """Re of chen2022 section 5, percent (``nan`` where the reference is missing); ``signed``
    keeps the sign of value - ref (the paper prints the magnitude)."""
    value, ref = np.asarray(value, float), np.asarray(ref, float)
    d = (value - ref) / ref * 100.0
    return d if signed else np.abs(d)


def _ref(values: tuple, n: int) -> np.ndarray:
    out = np.full(n, np.nan)
    k = min(n, len(values))
    out[:k] = values[:k]
    return out


def mac_matrix(a: ModalResult, b: ModalResult) -> np.ndarray:
    """MAC_ij between mode i of ``a`` and mode j of ``b`` (all beams' transverse samples)."""
    return mac(*aligned_shapes(a, b))


def frequency_table(gmm: ModalResult | None, fe: ModalResult | None, reference) -> pd.DataFrame:
    """Natural frequencies (rad/s): GMM, FE, the paper's GMM and FEM columns, Re % and the MAC
    diagonal. One row per mode of the GMM (or of the FE model without a GMM result)."""
    base = gmm if gmm is not None else fe
    n = base.n if base is not None else len(reference.frequencies_gmm)
    cols: dict[str, Any] = {"mode": np.arange(1, n + 1)}
    g = gmm.omega[:n] if gmm is not None else np.full(n, np.nan)
    f = _ref(tuple(fe.omega), n) if fe is not None else np.full(n, np.nan)
    pg, pf = _ref(reference.frequencies_gmm, n), _ref(reference.frequencies_fem, n)
    cols.update(gmm=g, fe=f, re_gmm_fe_pct=re_pct(g, f), paper_gmm=pg, re_gmm_paper_gmm_pct=re_pct(g, pg),
                paper_fem=pf, re_gmm_paper_fem_pct=re_pct(g, pf), re_fe_paper_fem_pct=re_pct(f, pf))
    both = gmm is not None and fe is not None
    cols["mac"] = _ref(tuple(np.diag(mac_matrix(gmm, fe))), n) if both else np.full(n, np.nan)
    return pd.DataFrame(cols)


def velocity_amplitude(r: ResponseResult) -> float:
    """Steady amplitude of "tip_vel" over the same window as the displacement amplitude."""
    return steady_state(r.t, r.channels["tip_vel"], r.omega, r.periods).amplitude


def one_period(r: ResponseResult, channel: str = "tip", n: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """The last whole excitation period of a channel on a uniform phase grid theta = Omega t mod
    2 pi in [0, 2 pi), so two responses to the same base motion line up in phase."""
    tw, yw = last_periods(r.t, np.asarray(r.channels[channel]), r.omega, 1)
    theta = np.mod(r.omega * tw, 2 * np.pi)
    grid = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return grid, np.interp(grid, theta, yw, period=2 * np.pi)


def first_harmonic_phase(theta: np.ndarray, y: np.ndarray) -> float:
    """Phase (rad) of the first harmonic of y(theta) relative to cos(theta) (the base motion)."""
    return float(np.angle(np.mean(y * np.exp(-1j * theta))))


def steady_errors(rom: ResponseResult, fe: ResponseResult) -> dict[str, float]:
    """The paper's amplitude errors, the first-harmonic error and the phase-aware orbit error of
    one ROM orbit vs the FE's (percent; phase in degrees)."""
    a, a_fe = rom.amplitude, fe.amplitude
    va, va_fe = velocity_amplitude(rom), velocity_amplitude(fe)
    th, u = one_period(rom)
    _, u_fe = one_period(fe)
    dphi = first_harmonic_phase(th, u) - first_harmonic_phase(th, u_fe)
    dphi = (dphi + np.pi) % (2 * np.pi) - np.pi
    h1_fe = fe.harmonics.get(1, np.nan)
    return {"amp_rel_err_pct": (a - a_fe) / a_fe * 100.0,
            "vel_rel_err_pct": (va - va_fe) / va_fe * 100.0,
            "h1_rel_err_pct": (rom.harmonics.get(1, np.nan) - h1_fe) / h1_fe * 100.0,
            "mean_err_pct": (rom.mean - fe.mean) / a_fe * 100.0,
            "orbit_err_pct": float(np.max(np.abs(u - u_fe)) / a_fe * 100.0),
            "phase_diff_deg": float(np.degrees(dphi))}


def _paper_steady(reference, omega: float, w0: float) -> dict[str, float]:
    ss = reference.steady_state
    if ss and np.isclose(ss.get("omega", np.nan), omega) and np.isclose(ss.get("w0", np.nan), w0):
        return {k: ss[k] for k in ("disp_amp_max_rel_err_pct", "vel_amp_max_rel_err_pct") if k in ss}
    return {}


def steady_table(points, reference) -> pd.DataFrame:
    """One row per (point, model): amplitude, velocity amplitude, first harmonic and mean of the
    response point, the FE values and the errors of :func:`steady_errors` with the paper's figures;
    the FE row carries the orbit's harmonics H and its largest Floquet multiplier."""
    rows = []
    for p in points:
        paper = _paper_steady(reference, p.omega, p.w0)
        models = [(m, p.rom[m]) for m in MODELS if m in p.rom] + ([("FE", p.fe)] if p.fe else [])
        for name, r in models:
            row = {"point": p.label or p.name, "omega": p.omega, "w0": p.w0, "model": name,
                   "amp": r.amplitude, "vel_amp": velocity_amplitude(r), "h1": r.harmonics.get(1, np.nan),
                   "mean": r.mean, "ended": r.ended, "max_slope": r.info.get("max_slope", np.nan),
                   "warnings": "; ".join(r.warnings)}
            if name == "FE":
                row.update(H=r.info.get("H"), max_multiplier=r.info.get("max_multiplier", np.nan),
                           wall_time=r.wall_time)
            elif p.fe is not None:
                row.update(fe_amp=p.fe.amplitude, fe_vel_amp=velocity_amplitude(p.fe), fe_mean=p.fe.mean,
                           **steady_errors(r, p.fe))
            if name != "FE":
                row.update({f"paper_{k}": v for k, v in paper.items()})
            rows.append(row)
        if p.fe is None and p.fe_failed:
            rows.append({"point": p.label or p.name, "omega": p.omega, "w0": p.w0, "model": "FE",
                         "ended": "failed", "warnings": p.fe_failed})
    return pd.DataFrame(rows)


def whole_period_harmonics(t, y, omega: float, periods: int, orders=ORDERS, per_period: int = 256) -> dict[int, float]:
    """Amplitudes of k Omega over exactly the last ``periods`` excitation periods: the record
    resampled (cubic spline) onto ``per_period`` uniform points per period and projected by the
    rectangle rule, exact for trigonometric polynomials. (The raw samples cover a window a fraction
    of a step short of whole periods where the step does not divide the period, and the first
    harmonic then leaks into every order at the size of the physical 4 and 5 Omega content.)"""
    t, y = np.asarray(t, float), np.asarray(y, float)
    T = 2 * np.pi / omega
    t0 = t[-1] - periods * T
    keep = t >= t0 - 4 * (t[1] - t[0] if len(t) > 1 else T)       # the window and a margin for the spline
    tg = t0 + np.arange(per_period * periods) * (T / per_period)
    yg = CubicSpline(t[keep], y[keep])(np.clip(tg, t[keep][0], t[-1]))
    return {k: float(abs(yg.mean())) if k == 0 else float(2 * abs(np.mean(yg * np.exp(-1j * k * omega * tg))))
            for k in orders}


def harmonics_table(points) -> pd.DataFrame:
    """Amplitudes of 0..5 x Omega in the response point's displacement, per point and model, over whole
    periods of the steady window (:func:`whole_period_harmonics`)."""
    rows = []
    for p in points:
        for name, r in [(m, p.rom[m]) for m in MODELS if m in p.rom] + ([("FE", p.fe)] if p.fe else []):
            whole = int(np.floor((r.t[-1] - r.t[0]) * r.omega / (2 * np.pi) + 1e-9))      # periods recorded
            h = whole_period_harmonics(r.t, r.channels["tip"], r.omega, max(1, min(r.periods, whole)))
            rows.append({"point": p.label or p.name, "model": name, **{f"h{k}": h[k] for k in ORDERS}})
    return pd.DataFrame(rows)


def jumps_table(sweeps: dict) -> pd.DataFrame:
    """Jump frequencies of every ROM sweep (rad/s), the folds of its traced harmonic-balance curve
    (exact, by a bordered solve), and its peak (:func:`sweep_peak`)."""
    rows = []
    for model in MODELS:
        for s in sweeps.get(model, []):
            om, amp = sweep_peak(s)
            folds = s.info.get("folds", [])
            rows.append({"model": model, "direction": s.direction, "w0": s.fixed,
                         "method": s.info.get("method", "shooting"),
                         "jumps": " ".join(f"{j:.4f}" for j in s.jumps) or "-",
                         "folds": " ".join(f"{f['at']:.4f}" for f in folds) or "-",
                         "max_amp": amp, "omega_at_max": om})
    return pd.DataFrame(rows)


def max_abs(values: Iterable[float]) -> float | None:
    """The largest |value| of the finite ones (None without one)."""
    v = [abs(x) for x in values if x is not None and np.isfinite(x)]
    return float(max(v)) if v else None


#: what changes from one run of the same case to the next (how long, when): kept out of the tables,
#: so that a regenerated committed report changes no file unless a number changed
VOLATILE_FIELDS = ("wall_time", "created", "cpu_time")


def compare(results) -> Comparison:
    """Tables and metrics of a :class:`validate.pipeline.CaseResults` (tables without :data:`VOLATILE_FIELDS`)."""
    cmp = _compare(results)
    cmp.tables = {name: df.drop(columns=[c for c in VOLATILE_FIELDS if c in df.columns])
                  for name, df in cmp.tables.items()}
    return cmp


def _compare(results) -> Comparison:
    case = results.case
    cmp = Comparison(missing=list(results.missing))
    if results.slewing is not None or (results.gmm_modal is None and results.fe_modal is None
                                       and any(m.section == "slewing" for m in results.missing)):
        _compare_slewing(results, cmp)
        return cmp
    ref = case.reference
    gm, fe = results.gmm_modal, results.fe_modal
    missing_fe = _why(results, "FE modal analysis", "no FE modal result")
    missing_gmm = _why(results, "GMM modal analysis", "no GMM result")

    if gm is not None or fe is not None:
        ft = frequency_table(gm, fe, ref)
        cmp.tables["frequencies"] = ft
        M = (lambda k, v, ok, why: cmp.metrics.append(Metric(k, v if ok else None, "" if ok else why)))
        M("paper_freq_re_pct_max", max_abs(ft.re_gmm_paper_gmm_pct), gm is not None, missing_gmm)
        M("paper_fem_freq_re_pct_max", max_abs(ft.re_gmm_paper_fem_pct), gm is not None, missing_gmm)
        ok = gm is not None and fe is not None
        M("freq_re_pct_max", max_abs(ft.re_gmm_fe_pct), ok, missing_fe)
        M("fe_paper_fem_freq_re_pct_max", max_abs(ft.re_fe_paper_fem_pct), fe is not None, missing_fe)
        if ok:
            m = mac_matrix(gm, fe)
            k = min(m.shape)
            off = m[:k, :k] - np.diag(np.diag(m[:k, :k]))
            for name, a in (("mac", m), ("mac_mass", mass_mac(case, gm, fe))):
                cmp.extra[name] = a
                cmp.tables[name] = pd.DataFrame(a, index=[f"GMM {i + 1}" for i in range(a.shape[0])],
                                                columns=[f"FE {j + 1}" for j in range(a.shape[1])])
        M("mac_min", float(np.min(np.diag(m[:k, :k]))) if ok else None, ok, missing_fe)
        M("mac_offdiag_max", float(np.max(off)) if ok else None, ok, missing_fe)

    if results.steady:
        st = steady_table(results.steady, ref)
        cmp.tables["steady_state"] = st
        cmp.tables["harmonics"] = harmonics_table(results.steady)
        _steady_metrics(results, st, cmp)
    if results.sweeps:
        cmp.tables["jumps"] = jumps_table(results.sweeps)
    if getattr(results, "fe_verify", None):
        vt = verification_table(results)
        if vt is not None:
            cmp.tables["fe_verification"] = vt
    if getattr(results, "fe_curves", None):
        _compare_curves(results, cmp)
    if getattr(results, "period_doubling", None):
        _compare_period_doubling(results, cmp)
    if getattr(results, "formulations", None) is not None:
        ftab = formulations.table(results.formulations)
        cmp.tables["formulations"] = ftab
        cmp.extra["formulations"] = results.formulations
        cmp.metrics += formulations.metrics(results.formulations, ftab, Metric)
    return cmp


def rom_curves(results) -> dict:
    """Every ROM's response curve, {(label, w0): ResponseCurve}: the paper's models' traced
    harmonic-balance sweeps, then the Lagrangian ROM's higher orders (``results.rom_curves``)."""
    out = {}
    for model in MODELS:
        for s in results.sweeps.get(model, []):
            key = (model, float(s.fixed))
            if key not in out:
                c = curves.from_sweep(s)
                if c is not None:
                    out[key] = c
    out.update(results.rom_curves)
    return out


def _compare_curves(results, cmp: Comparison) -> None:
    """Each ROM's curve against the FE's (:mod:`validate.curves`): the table ``curves``, the
    comparisons in ``extra["curves"]``."""
    found = curves.compare_curves(rom_curves(results), results.fe_curves, results.case.rom.credible_slope,
                                  force=results.case.force_driven)
    cmp.extra["curves"] = found
    if found:
        cmp.tables["curves"] = pd.DataFrame([{k: v for k, v in c.as_dict().items() if k != "sentence"}
                                             for c in found])
    cmp.metrics += curve_metrics(found)


def curve_metrics(found: list[curves.CurveComparison]) -> list[Metric]:
    """Per model its worst over the FE curves (:data:`validate.case.metrics.CURVE_PREFIXES`):
    |A / A_FE - 1| at equal Omega and in peak height (%), and its false plus missed jumps."""
    out = []
    for model in MODELS:
        mine = [c for c in found if c.model == model]
        for key, values in (("curve_amp_rel_err_pct_max", [c.max_error for c in mine]),
                            ("curve_peak_rel_err_pct_max", [c.peak_error for c in mine]),
                            ("curve_false_jumps_max", [len(c.false_folds) + len(c.missed_folds) for c in mine])):
            v = [abs(x) * (1 if "jumps" in key else 100) for x in values if x is not None]
            why = ("" if v else f"no {model} response curve compared with the FE's" if not mine else
                   "no peak inside the range" if "peak" in key else "no orbit compared")
            out.append(Metric(f"{key}_{model}", max(v) if v else None, why))
    return out


def _compare_period_doubling(results, cmp: Comparison) -> None:
    """The period-doubling study (:mod:`validate.subharmonic`): its tables and, in
    ``extra["period_doubling"]``, its findings and every model's period doublings."""
    pdr = results.period_doubling
    for name, df in (("period_doubling", subharmonic.threshold_table(pdr)),
                     ("saturation", subharmonic.saturation_table(pdr)),
                     ("multiple_scales", subharmonic.mms_table(results.mms, pdr)),
                     ("multiple_scales_convergence", subharmonic.convergence_table(results.mms))):
        if len(df):
            cmp.tables[name] = df
    seeded = getattr(results, "fe_seeded", None)
    cmp.extra["period_doubling"] = {
        "headline": subharmonic.headline(pdr), "findings": subharmonic.findings(pdr, seeded),
        "bifurcations": subharmonic.bifurcations(pdr),
        "seeded_reference": None if seeded is None else subharmonic.seeded_reference(seeded, pdr)}


def verification_table(results) -> pd.DataFrame | None:
    """The time-domain verification of the FE curve: at each ``verify_points`` the HB curve's stable orbits and, per FE
    formulation, the transient's amplitude from the ROM orbit, the stable orbit (branch) it settled nearest, their
    difference, whether it settled, and the difference the largest Floquet multiplier predicts (the start's distance
    from that orbit times |mu| per period: the check where a transient cannot settle within the run)."""
    rows = []
    for k, (w0, omega, i) in enumerate(results.verify_points or []):
        c = results.fe_curves[w0]
        stable = sorted(o["amplitude"] for o in c.at(omega) if o["stable"])
        mu, a_hb = float(c.max_multiplier[i]), float(c.amplitude[i])
        a_start = (getattr(results, "verify_starts", None) or {}).get(k)
        row = {"point": k + 1, "w0": w0, "omega": omega, "hb_amp": a_hb, "hb_stable": stable, "max_multiplier": mu,
               "start_amp": a_start}
        for (j, element), r in sorted(results.fe_verify.items()):
            if j != k or r is None:
                continue
            if a_start is not None and stable:
                # the start's distance from the stable orbit nearest it, shrunk by |mu| per period to
                # the middle of the amplitude window
                home = min(stable, key=lambda a: abs(a - a_start))
                n = r.sim_time * omega / (2 * np.pi) - 0.5 * r.periods
                row[f"{element}_predicted_pct"] = 100.0 * (a_start / home - 1.0) * mu ** max(n, 0.0)
            near = min(stable, key=lambda a: abs(a - r.amplitude)) if stable else float("nan")
            branch = ("the only" if len(stable) == 1 else "upper" if near == stable[-1] else
                      "lower" if near == stable[0] else "middle")
            row.update({f"{element}_amp": r.amplitude, f"{element}_diff_pct": 100.0 * (r.amplitude / near - 1.0),
                        f"{element}_branch": branch, f"{element}_settled": r.ended == "converged",
                        f"{element}_remaining_pct": 100.0 * formulations.fe_remaining(r)})
        rows.append(row)
    return pd.DataFrame(rows) if rows else None


#: the steady table column behind each per-model steady metric (:data:`validate.case.metrics.STEADY_PREFIXES`)
STEADY_COLUMNS = {
    "steady_amp_rel_err_pct_max": "amp_rel_err_pct",
    "steady_vel_rel_err_pct_max": "vel_rel_err_pct",
    "steady_h1_rel_err_pct_max": "h1_rel_err_pct",
    "steady_mean_err_pct_max": "mean_err_pct",
    "orbit_err_pct_max": "orbit_err_pct",
}


def _why(results, fragment: str, default: str) -> str:
    """The reason a part is missing (``results.missing`` sections are joined by "; ")."""
    return next((m.reason for m in results.missing if fragment in m.section), default)


def _steady_metrics(results, st: pd.DataFrame, cmp: Comparison) -> None:
    """Per-variant errors at the case's steady points."""
    points = results.steady
    no_fe = next((_why(results, f"FE steady state at {p.name}", "no FE steady state") for p in points
                  if p.fe is None), None)
    for model in MODELS:
        rows = st[st.model == model] if "model" in st else st.iloc[0:0]
        why_rom = _why(results, f"ROM {model} steady state", f"no {model} steady state")
        for prefix, col in STEADY_COLUMNS.items():
            key = f"{prefix}_{model}"
            if rows.empty or len(rows) < len(points):
                cmp.metrics.append(Metric(key, None, why_rom))
            elif no_fe is not None or col not in rows:
                cmp.metrics.append(Metric(key, None, no_fe or "no FE steady state"))
            else:
                cmp.metrics.append(Metric(key, max_abs(rows[col])))


def _compare_slewing(results, cmp: Comparison) -> None:
    """Slewing cases: every measure of ``validate.slewing.slewing_metrics`` as a metric
    (the aggregates, ``validate.slewing.AGGREGATES``, are the ones the case's [thresholds] limit),
    the per-run table and the ROM (a) / ROM (b) coefficient table."""
    why = "; ".join(sorted({m.reason for m in results.missing})) or "its runs are missing"
    if results.slewing is None:
        cmp.metrics += [Metric(key, None, why) for key in AGGREGATES]
        return
    cmp.extra["slewing_results"] = results.slewing      # the findings compare every model's runs
    values = slewing_metrics(results.slewing)
    limited = results.case.thresholds.values
    for key in AGGREGATES:
        v = values.get(key)
        if v is None and key not in limited:
            continue            # does not apply to this case (e.g. the null measure of a coupled case)
        cmp.metrics.append(Metric(key, None if v is None or not np.isfinite(v) else float(v),
                                  "" if v is not None else why))
    rows = []
    for key, v in values.items():
        if key in AGGREGATES:
            continue
        measure, _, run = key.partition("/")
        value, unit = measure_in_report_units(measure, v)
        rows.append({"measure": measure, "run": run, "value": value, "unit": unit})
    if rows:
        cmp.tables["slewing_metrics"] = pd.DataFrame(rows)
    coeffs = getattr(results.slewing, "coefficients", None)
    if coeffs:
        cmp.tables["slewing_coefficients"] = pd.DataFrame(coeffs)
    runs = [{"run": label, "model": r.model, "drive": r.drive, "gear_ratio": r.gear_ratio,
             "t_end": float(r.t[-1]), "samples": len(r.t), "peak_tip": float(np.max(np.abs(r["tip"]))),
             "theta_end": float(r["theta"][-1]), "wall_time": r.wall_time, "warnings": "; ".join(r.warnings)}
            for label, r in results.slewing.responses.items()]
    if runs:
        cmp.tables["slewing_runs"] = pd.DataFrame(runs)


def side_by_side_variants(cmp: Comparison, a: str, b: str) -> pd.DataFrame:
    """The per-variant metrics of two ROM variants of one comparison, one row per measure."""
    rows = [{"metric": prefix, "unit": METRICS[f"{prefix}_{a}"].unit, a: cmp.value(f"{prefix}_{a}"),
             b: cmp.value(f"{prefix}_{b}"), "what": desc} for prefix, desc in STEADY_PREFIXES.items()]
    st = cmp.tables.get("steady_state")
    if st is not None and not st.empty:
        for col in ("amp", "vel_amp", "mean", "phase_diff_deg"):
            for p in st.point.unique():
                cells = {m: st[(st.model == m) & (st.point == p)][col] if col in st else [] for m in (a, b)}
                rows.append({"metric": f"{col} at {p}", "unit": "",
                             **{m: float(v.iloc[0]) if len(v) else None for m, v in cells.items()}, "what": col})
    return pd.DataFrame(rows)


def side_by_side_cases(ca: Comparison, cb: Comparison, labels: tuple[str, str] = ("A", "B")) -> pd.DataFrame:
    """Every metric of two comparisons (two cases, or one case under two profiles or overrides),
    and the natural frequencies of both, one row each."""
    la, lb = labels
    freq = [ca.tables.get("frequencies"), cb.tables.get("frequencies")]
    rows = [{"quantity": f"omega_{i + 1} {what} (rad/s)",
             **{lab: float(f[col].iloc[i]) if f is not None and i < len(f) else None for lab, f in zip(labels, freq)}}
            for i in range(max((len(f) for f in freq if f is not None), default=0))
            for col, what in (("gmm", "GMM"), ("fe", "FE"))]
    keys = [m.key for m in ca.metrics] + [m.key for m in cb.metrics if ca.metric(m.key) is None]
    rows += [{"quantity": k, la: ca.value(k), lb: cb.value(k)} for k in keys]
    df = pd.DataFrame(rows)
    df["difference"] = pd.to_numeric(df[lb], errors="coerce") - pd.to_numeric(df[la], errors="coerce")
    return df
