"""The findings of a report: where each reduced model agrees with FE, where it does not, and
how sure the FE is there.

The regression limits of ``[thresholds]`` (:mod:`validate.check`) say whether the numbers moved;
they say nothing about the points nobody put a limit on. The findings look at *every* FE point of
a report, the case's steady points and the FE points on the frequency response alike, and give
per model its worst steady-amplitude disagreement with FE (the paper's Fig. 6 measure
(A - A_FE) / A_FE x 100), where it occurs, and a one-line verdict.

An FE point counts only if its FE run settled (``ended == "converged"``: its settling test
passed, :mod:`validate.signals`); an FE run stopped at its time limit is not a steady state, and
a disagreement with it is reported beside the claim ("at unsettled FE points ..."), never in it.

Nothing here runs a solver: everything comes from the comparison's tables
(:func:`validate.compare.compare`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .case import MODELS
from .formulations import finding
from .slewing import DRIVES, compare_runs

#: agreement band (%): a model agrees with FE at a point if its amplitude error is within this
#: band. The FE model's own uncertainty at a settled point is an order smaller (the fast profile's
#: refinement check changes H1* by ~0.05 %, another start by ~0.001 %, the settling estimate
#: leaves < 0.1 %), so an error beyond 1 % is a difference of the models, not FE noise.
AGREEMENT_PCT = 1.0

#: the comparison tables that hold per-point model rows against FE
POINT_TABLES = ("steady_state",)


@dataclass(frozen=True)
class PointError:
    """One model's amplitude error against FE at one FE point."""

    point: str
    omega: float
    w0: float
    error_pct: float          # signed (A - A_FE) / A_FE x 100
    settled: bool             # did the FE run at this point pass its settling test
    fe_ended: str
    fe_remaining_pct: float   # the FE settling fit's predicted remaining distance (%), inf if none
    label: str = ""           # where, when not a (Omega, w0) point (the slewing runs)

    @property
    def where(self) -> str:
        return self.label or f"Ω = {self.omega:g} rad/s, w0 = {self.w0:g} m"


@dataclass(frozen=True)
class Finding:
    """One model's agreement with FE over every FE point of a report."""

    model: str
    errors: tuple[PointError, ...] = field(default_factory=tuple)
    band: float = AGREEMENT_PCT       # agreement band, %
    measure: str = "A error"          # what error_pct is

    @property
    def settled(self) -> tuple[PointError, ...]:
        return tuple(e for e in self.errors if e.settled and np.isfinite(e.error_pct))

    @property
    def unsettled(self) -> tuple[PointError, ...]:
        return tuple(e for e in self.errors if not e.settled and np.isfinite(e.error_pct))

    @property
    def worst(self) -> PointError | None:
        """The settled FE point with the largest |error| (``None`` without one)."""
        return max(self.settled, key=lambda e: abs(e.error_pct), default=None)

    @property
    def worst_unsettled(self) -> PointError | None:
        return max(self.unsettled, key=lambda e: abs(e.error_pct), default=None)

    @property
    def status(self) -> str:
        """"agrees", "disagrees" or "unknown" (no settled FE point)."""
        w = self.worst
        if w is None:
            return "unknown"
        return "agrees" if abs(w.error_pct) <= self.band else "disagrees"

    @property
    def sentence(self) -> str:
        """The one-line verdict of this model."""
        w, n = self.worst, len(self.settled)
        pts = f"{n} settled FE point{'s' if n != 1 else ''}" if self.measure == "A error" else \
            f"{n} FE run{'s' if n != 1 else ''}"
        if w is None:
            head = f"{self.model}: no settled FE point to compare with"
        elif self.status == "agrees":
            head = (f"{self.model} agrees with FE within {abs(w.error_pct):.2g} % at every one of {pts} "
                    f"(worst at {w.where})")
        else:
            head = (f"{self.model} is off FE by {w.error_pct:+.3g} % at {w.where} "
                    f"(worst of {pts}; agreement band ±{self.band:g} %)")
        u = self.worst_unsettled
        if u is not None:
            rem = "no settling estimate" if not np.isfinite(u.fe_remaining_pct) else \
                f"{u.fe_remaining_pct:.2g} % from steady"
            head += (f"; {u.error_pct:+.3g} % at {u.where}, where the FE run did not settle "
                     f"({u.fe_ended}, {rem}): not counted")
        return head + "."

    def as_dict(self) -> dict:
        w, u = self.worst, self.worst_unsettled
        return {"model": self.model, "status": self.status, "sentence": self.sentence,
                "settled_points": len(self.settled), "unsettled_points": len(self.unsettled),
                "worst_error_pct": None if w is None else w.error_pct,
                "worst_point": None if w is None else w.point,
                "worst_omega": None if w is None else w.omega,
                "worst_unsettled_error_pct": None if u is None else u.error_pct,
                "worst_unsettled_omega": None if u is None else u.omega}


def point_rows(tables: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Every (FE point, model) row of the comparison with an amplitude error against FE, with
    the FE run's settling status of that point: columns point, omega, w0, model,
    amp_rel_err_pct, fe_ended, fe_remaining_pct, settled."""
    frames = []
    for name in POINT_TABLES:
        df = tables.get(name)
        if df is None or df.empty or "model" not in df:
            continue
        fe = df[df.model == "FE"].set_index("point")
        roms = df[(df.model != "FE")]
        if "amp_rel_err_pct" not in roms:
            continue
        roms = roms[["point", "omega", "w0", "model", "amp_rel_err_pct"]].copy()
        ended = fe["ended"] if "ended" in fe else pd.Series(dtype=object)
        remaining = fe["remaining"] if "remaining" in fe else pd.Series(dtype=float)
        roms["fe_ended"] = roms.point.map(ended).fillna("missing")
        roms["fe_remaining_pct"] = roms.point.map(remaining).astype(float) * 100.0
        roms["settled"] = roms.fe_ended == "converged"
        frames.append(roms)
    if not frames:
        return pd.DataFrame(columns=["point", "omega", "w0", "model", "amp_rel_err_pct", "fe_ended",
                                     "fe_remaining_pct", "settled"])
    return pd.concat(frames, ignore_index=True)


def findings(tables: dict[str, pd.DataFrame]) -> list[Finding]:
    """One :class:`Finding` per model of :data:`validate.case.MODELS` that has FE points."""
    rows = point_rows(tables)
    out = []
    for model in MODELS:
        r = rows[rows.model == model]
        if r.empty:
            continue
        errs = tuple(PointError(str(x.point), float(x.omega), float(x.w0), float(x.amp_rel_err_pct),
                                bool(x.settled), str(x.fe_ended),
                                float(x.fe_remaining_pct) if np.isfinite(x.fe_remaining_pct) else float("inf"))
                     for x in r.itertuples())
        out.append(Finding(model, errs))
    return out


def headline(found: list[Finding]) -> str:
    """The one sentence above the per-model lines: who agrees, and the worst model and point."""
    if not found:
        return "No model was compared with a settled FE point."
    agree = [f.model for f in found if f.status == "agrees"]
    off = sorted((f for f in found if f.status == "disagrees"), key=lambda f: -abs(f.worst.error_pct))
    parts = []
    if agree:
        wa = max((f for f in found if f.status == "agrees"), key=lambda f: abs(f.worst.error_pct))
        parts.append(f"{', '.join(agree)} agree{'s' if len(agree) == 1 else ''} with FE within "
                     f"{abs(wa.worst.error_pct):.2g} % at every "
                     f"{'settled FE point' if found[0].measure == 'A error' else 'FE run'}"
                     + ("" if off else f" (worst: {wa.model}, {wa.worst.error_pct:+.2g} % at {wa.worst.where})"))
    if off:
        w = off[0].worst
        parts.append(f"{', '.join(f.model for f in off)} {'is' if len(off) == 1 else 'are'} off by up to "
                     f"{abs(w.error_pct):.3g} % (worst: {off[0].model}, {w.error_pct:+.3g} % at {w.where})")
    un = [(f, f.worst_unsettled) for f in found if f.worst_unsettled is not None]
    if un:
        f, u = max(un, key=lambda x: abs(x[1].error_pct))
        if f.worst is None or abs(u.error_pct) > abs(f.worst.error_pct):
            parts.append(f"where the FE did not settle the models spread up to {abs(u.error_pct):.3g} % "
                         f"({f.model}, {u.error_pct:+.3g} % at {u.where}), not counted until the FE settles there")
    unknown = [f.model for f in found if f.status == "unknown"]
    if unknown:
        parts.append(f"{', '.join(unknown)}: no settled FE point")
    return "; ".join(parts) + "."


def agreement_metrics(tables: dict[str, pd.DataFrame], metric_cls) -> list:
    """The registry's agreement metrics (``fe_points_amp_rel_err_pct_max_<MODEL>``): per model the
    max |amplitude error| over every settled FE point, as ``metric_cls(key, value, reason)``."""
    out = []
    by_model = {f.model: f for f in findings(tables)}
    for model in MODELS:
        key = f"fe_points_amp_rel_err_pct_max_{model}"
        f = by_model.get(model)
        if f is None:
            out.append(metric_cls(key, None, f"no FE point compared with {model}"))
        elif f.worst is None:
            out.append(metric_cls(key, None, "no settled FE point (every FE run stopped at its time limit)"))
        else:
            out.append(metric_cls(key, abs(f.worst.error_pct)))
    return out


def fe_runs_all(tables: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """Every FE run of a report, one row each: the steady points' main, second-start and refined
    runs (columns point, run, ended, remaining_pct)."""
    frames = []
    fc = tables.get("fe_runs")
    if fc is not None and not fc.empty:
        frames.append(pd.DataFrame({"point": fc.point, "run": fc.run, "ended": fc.ended,
                                    "remaining_pct": fc.remaining.astype(float) * 100.0}))
    if not frames:
        return pd.DataFrame(columns=["point", "run", "ended", "remaining_pct"])
    return pd.concat(frames, ignore_index=True)


def fe_health_metrics(tables: dict[str, pd.DataFrame], metric_cls) -> list:
    """FE settling over every FE run (not only the steady points' main runs):
    ``fe_unsettled_runs_max`` (how many stopped at their time limit without passing the settling
    test) and ``fe_settling_remaining_all_pct_max`` (the largest predicted remaining distance; inf
    if a run has no settling estimate at all)."""
    runs = fe_runs_all(tables)
    if runs.empty:
        why = "no FE steady run"
        return [metric_cls("fe_unsettled_runs_max", None, why),
                metric_cls("fe_settling_remaining_all_pct_max", None, why)]
    ok = runs.ended == "converged"
    bad = runs[~ok]
    why = "; ".join(f"{r.point} ({r.run}): {r.ended}" for r in bad.itertuples())
    rem = runs.remaining_pct.to_numpy(float)
    rem = np.where(np.isnan(rem), np.inf, rem)
    return [metric_cls("fe_unsettled_runs_max", float(len(bad)), why),
            metric_cls("fe_settling_remaining_all_pct_max", float(np.max(rem)), why)]


def fe_uncertainty(tables: dict[str, pd.DataFrame]) -> dict[str, dict]:
    """Per FE point (steady and FRC points): whether its FE run settled, the settling fit's
    predicted remaining distance (%), and, where the profile ran them, the change of the steady
    first harmonic H1* with another start and with the refined mesh and step (%); ``text`` says
    all of it in one line for a table header."""
    out: dict[str, dict] = {}
    for name in POINT_TABLES:
        df = tables.get(name)
        if df is None or df.empty or "model" not in df:
            continue
        for r in df[df.model == "FE"].itertuples():
            rem = float(getattr(r, "remaining", np.nan)) * 100.0
            out[str(r.point)] = {"settled": r.ended == "converged", "ended": str(r.ended),
                                 "remaining_pct": rem if np.isfinite(rem) else float("inf")}
    fc = tables.get("fe_runs")
    if fc is not None and not fc.empty:
        for r in fc.itertuples():
            d = out.setdefault(str(r.point), {"settled": False, "ended": "missing", "remaining_pct": float("inf")})
            if r.run != "main":
                d[r.run] = {"change_pct": float(r.h1_limit_diff_pct), "ended": str(r.ended),
                            "remaining_pct": float(r.remaining) * 100.0}
    for d in out.values():
        rem = d["remaining_pct"]
        parts = [("settled" if d["settled"] else f"NOT settled ({d['ended']})") + ", "
                 + ("no settling estimate" if not np.isfinite(rem) else f"remaining {rem:.2g} %")]
        for run, what in (("refined", "refinement change"), ("second start", "other-start change")):
            if run in d:
                c = d[run]
                flag = "" if c["ended"] == "converged" else f" (that run: {c['ended']}, remaining {c['remaining_pct']:.2g} %)"
                parts.append(f"{what} {c['change_pct']:+.2g} %{flag}")
        d["text"] = "FE: " + "; ".join(parts)
    return out


#: slewing agreement band (%): the project's ROM (b) vs FE acceptance criterion
#: (:data:`validate.slewing.ROM_FE_LIMIT`, 3 %)
SLEWING_BAND_PCT = 3.0

#: the slewing models compared with FE, in report order, with their page names
SLEWING_MODELS = {"rom_a": "ROM (a) as printed", "rom_b": "ROM (b)"}


def slewing_findings(slewing) -> list[Finding]:
    """Per slewing ROM (ROM (a) as printed too) its worst peak-tip difference from FE,
    (peak |tip| - peak |tip_FE|) / peak |tip_FE| x 100, over every drive and gear ratio
    (:func:`validate.slewing.compare_runs`, ``tip_peak_rel``)."""
    out = []
    for m, name in SLEWING_MODELS.items():
        errs = []
        for g in slewing.gear_ratios:
            for d in DRIVES:
                r, fe = slewing.get(m, d, g), slewing.get("fem", d, g)
                if r is None or fe is None:
                    continue
                v = compare_runs(r, fe).get("tip_peak_rel", float("nan")) * 100.0
                errs.append(PointError(f"Ng={g:g}/{d}", float("nan"), float("nan"), float(v), True, "done", 0.0,
                                       label=f"Ng = {g:g}, {d} drive"))
        if errs:
            out.append(Finding(name, tuple(errs), band=SLEWING_BAND_PCT, measure="peak tip error"))
    return out


def formulation_finding(tab: pd.DataFrame | None) -> dict | None:
    """Do the FE formulations agree within their own uncertainties (:func:`validate.formulations.finding`,
    from the comparison's ``formulations`` table)? ``None`` without that table."""
    return None if tab is None else finding(tab)
