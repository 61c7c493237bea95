"""The metric registry: every comparison metric a case may put a limit on.

``gmmval check`` compares a metric with the case's ``[thresholds]`` limit of the same key; the
comparison (:mod:`validate.compare`) and the slewing measures (:mod:`validate.slewing`) produce
metrics under exactly these keys; :data:`MODELS` names the T-beam's reduced models.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from .reader import Table, describe


@dataclass(frozen=True)
class Thresholds:
    """Regression limits checked by ``gmmval check``; ``None`` means not checked."""

    values: Mapping[str, float] = field(default_factory=dict)

    def get(self, key: str, default: float | None = None) -> float | None:
        return self.values.get(key, default)


#: the T-beam's reduced models compared with FE, in report order (the one list of model names:
#: gmm.models builds them, the pipeline runs them, the comparison and the limits name them)
MODELS = ("LINEAR", "LAGRANGE", "CNDM", "INDM")


@dataclass(frozen=True)
class Metric:
    """One comparison metric a ``[thresholds]`` limit may name: ``key`` ends in ``_max`` (an upper limit) or ``_min`` (a
    lower limit), ``group`` is what it checks (the report groups its checks table by it), ``low`` / ``high`` bound a
    meaningful limit (a MAC lies in [0, 1], a percentage is >= 0)."""

    key: str
    description: str
    group: str
    unit: str = ""
    low: float = 0.0
    high: float = float("inf")


def _metrics(group: str, entries: dict[str, str], **bounds) -> dict[str, Metric]:
    return {k: Metric(k, d, group, **bounds) for k, d in entries.items()}


#: the per-model steady-state metrics of the T-beam: key = <prefix>_<MODEL>
STEADY_PREFIXES = {
    "steady_amp_rel_err_pct_max": "max |A - A_FE| / A_FE, response point displacement amplitude "
                                  "(the paper's Fig. 6 measure)",
    "steady_vel_rel_err_pct_max": "max |A' - A'_FE| / A'_FE, response point velocity amplitude "
                                  "(the paper's Fig. 6 measure)",
    "steady_h1_rel_err_pct_max": "max |H1 - H1_FE*| / H1_FE*, first harmonic against the FE run's "
                                 "extrapolated steady limit",
    "steady_mean_err_pct_max": "max |mean - mean_FE| / A_FE, response point mean offset",
    "orbit_err_pct_max": "max over the period of |u - u_FE| / A_FE at equal excitation phase (phase-aware)",
}

#: the per-model metrics over the response curve against the FE's (:mod:`validate.curves`, at every
#: level with an FE curve): key = <prefix>_<MODEL>
CURVE_PREFIXES = {
    "curve_amp_rel_err_pct_max": "max |A / A_FE - 1| at equal Omega over the FE's response curve (every stable "
                                 "orbit against the other curve's nearest stable one)",
    "curve_peak_rel_err_pct_max": "|A_peak / A_peak,FE - 1|, the response curve's peak height against the FE's",
    "curve_false_jumps_max": "folds of the response curve without an FE fold near them, and FE folds it misses",
}

#: the FE formulations ``[fem] element`` selects (:func:`validate.case.settings.read_fem`), in
#: report order: the formulations compared side by side (:mod:`validate.formulations`)
ELEMENTS = ("ancf", "beam2d", "corotational")

#: the per-formulation metrics, each against the case's own ``[fem] element``: key = <prefix>_<ELEMENT>
FORMULATION_PREFIXES = {
    "fe_formulation_freq_rel_err_pct_max": "max over the modes |omega_E - omega_own| / omega_own, natural "
                                           "frequencies of this FE formulation against the case's own element",
    "fe_formulation_amp_rel_err_pct_max": "max over the steady points |A_E - A_own| / A_own, steady amplitude of "
                                          "the response point, both run to their steady states from the same "
                                          "ROM orbit",
    "fe_formulation_window_amp_rel_err_pct_max": "max over the steady points |A_E - A_own| / A_own, amplitude of "
                                                 "the response point over the last period of the same window "
                                                 "from the same ROM orbit",
    "fe_formulation_window_diff_pct_max": "max over the steady points and the window of |u_E(t) - u_own(t)| / "
                                          "A_own, the time histories from the same ROM orbit (phase-aware)",
}

#: every metric a limit may name; any other key in [thresholds] is an error (a misspelled limit
#: must not silently go unchecked)
METRICS: dict[str, Metric] = {
    **_metrics("frequencies", {
        "paper_freq_re_pct_max": "max Re of GMM vs the paper's GMM column (Table 1)",
        "paper_fem_freq_re_pct_max": "max Re of GMM vs the paper's ANSYS column (the paper: 0.1192 %)",
        "freq_re_pct_max": "max Re of GMM vs this project's FE model",
        "fe_paper_fem_freq_re_pct_max": "max Re of this project's FE model vs the paper's ANSYS column",
    }, unit="%"),
    **_metrics("mode shapes", {
        "mac_min": "min diagonal MAC of GMM vs FE mode shapes",
        "mac_offdiag_max": "max off-diagonal MAC of GMM vs FE mode shapes",
    }, high=1.0),
    **{f"{k}_{m}": Metric(f"{k}_{m}", f"{d} ({m})", f"steady states {m}", unit="%")
       for m in MODELS for k, d in STEADY_PREFIXES.items()},
    **{f"{k}_{m}": Metric(f"{k}_{m}", f"{d} ({m})", f"response curve {m}", unit="" if "jumps" in k else "%")
       for m in MODELS for k, d in CURVE_PREFIXES.items()},
    **{f"{k}_{e}": Metric(f"{k}_{e}", f"{d} ({e})", "FE formulations", unit="%")
       for e in ELEMENTS for k, d in FORMULATION_PREFIXES.items()},
    **_metrics("slewing", {
        "slewing_null_rel_pct_max": "null case: max over ROM (b), FE, Ng and (theta, tip) of ideal vs nonideal",
        "slewing_rom_fe_tip_peak_rel_pct_max": "|peak tip ROM (b) - FE| / FE, nonideal, first gear ratio",
        "slewing_rom_fe_theta_rel_pct_max": "max |theta ROM (b) - FE| / max |theta FE|, nonideal, first gear ratio",
        "slewing_energy_closure_pct_max": "max energy-balance residual (whole system and beam alone), ROM (b) and FE",
    }, unit="%"),
    **_metrics("slewing", {
        "slewing_interaction_trend_max": "ideal-vs-nonideal tip difference at the last Ng over that at the first "
                                         "(FE, or ROM (b) without FE): < 1 when the interaction shrinks with Ng",
    }, unit="ratio"),
}

#: key -> description of every metric (what ``gmmval check`` lists)
THRESHOLD_KEYS = {k: m.description for k, m in METRICS.items()}


def group_keys(group: str) -> tuple[str, ...]:
    """The keys of one group of :data:`METRICS`, in registry order."""
    return tuple(k for k, m in METRICS.items() if m.group == group)


def read_thresholds(top: Table) -> Thresholds:
    """``[thresholds]``: each key a :data:`METRICS` key, each limit within the metric's range."""
    t = top.table("thresholds", {})
    values = {}
    for k in list(t.data):
        if k not in METRICS:
            raise t.error_at(t.key(k), f"unknown threshold (value {describe(t.data[k])})",
                             "one of " + ", ".join(sorted(METRICS)))
        m = METRICS[k]
        v = t.float(k)
        if not m.low <= v <= m.high:
            rng = f"in [{m.low:g}, {m.high:g}]" if m.high < float("inf") else f">= {m.low:g}"
            raise t.error(k, v, f"a limit {rng} ({m.description})")
        values[k] = v
    t.finish()
    return Thresholds(values=values)
