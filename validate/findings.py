"""The slewing findings of a report: per slewing ROM its worst peak-tip difference from FE over
every drive and gear ratio, and a one-line verdict.

(The other cases' findings are read off the response curves, :mod:`validate.curves`.) The limits
of ``[thresholds]`` say whether the numbers moved; the findings say where each model agrees.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from .slewing import DRIVES, compare_runs

#: slewing agreement band (%): the project's ROM (b) vs FE acceptance criterion
#: (:data:`validate.slewing.ROM_FE_LIMIT`, 3 %)
SLEWING_BAND_PCT = 3.0

#: the slewing models compared with FE, in report order, with their page names
SLEWING_MODELS = {"rom_a": "ROM (a) as printed", "rom_b": "ROM (b)"}


class RunError(NamedTuple):
    """One model's error against FE in one FE run: where, and the signed peak-tip error (%)."""

    where: str
    error_pct: float


@dataclass(frozen=True)
class Finding:
    """One model's agreement with FE over every FE run of a report."""

    model: str
    errors: tuple[RunError, ...] = field(default_factory=tuple)
    band: float = SLEWING_BAND_PCT       # agreement band, %

    @property
    def worst(self) -> RunError | None:
        """The run with the largest |error| (``None`` without one)."""
        return max(self.errors, key=lambda e: abs(e.error_pct), default=None)

    @property
    def status(self) -> str:
        """"agrees", "disagrees" or "unknown" (no FE run)."""
        w = self.worst
        return "unknown" if w is None else "agrees" if abs(w.error_pct) <= self.band else "disagrees"

    @property
    def sentence(self) -> str:
        """The one-line verdict of this model."""
        w, n = self.worst, len(self.errors)
        runs = f"{n} FE run{'s' if n != 1 else ''}"
        if w is None:
            return f"{self.model}: no FE run to compare with."
        if self.status == "agrees":
            return f"{self.model} agrees with FE within {abs(w.error_pct):.2g} % in every one of {runs} (worst at {w.where})."
        return f"{self.model} is off FE by {w.error_pct:+.3g} % at {w.where} (worst of {runs}; agreement band ±{self.band:g} %)."

    def as_dict(self) -> dict:
        w = self.worst
        return {"model": self.model, "status": self.status, "sentence": self.sentence, "runs": len(self.errors),
                "worst_error_pct": None if w is None else w.error_pct, "worst_at": None if w is None else w.where}


def headline(found: list[Finding]) -> str:
    """The one sentence above the per-model lines: who agrees, and the worst model and run."""
    rated = [f for f in found if f.worst is not None]
    if not rated:
        return "No model was compared with an FE run."
    agree = [f for f in rated if f.status == "agrees"]
    off = sorted((f for f in rated if f.status == "disagrees"), key=lambda f: -abs(f.worst.error_pct))
    parts = []
    if agree:
        wa = max(agree, key=lambda f: abs(f.worst.error_pct))
        parts.append(f"{', '.join(f.model for f in agree)} agree{'s' if len(agree) == 1 else ''} with FE within "
                     f"{abs(wa.worst.error_pct):.2g} % in every FE run"
                     + ("" if off else f" (worst: {wa.model}, {wa.worst.error_pct:+.2g} % at {wa.worst.where})"))
    if off:
        w = off[0].worst
        parts.append(f"{', '.join(f.model for f in off)} {'is' if len(off) == 1 else 'are'} off by up to "
                     f"{abs(w.error_pct):.3g} % (worst: {off[0].model}, {w.error_pct:+.3g} % at {w.where})")
    return "; ".join(parts) + "."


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
                if math.isfinite(v):
                    errs.append(RunError(f"Ng = {g:g}, {d} drive", float(v)))
        if errs:
            out.append(Finding(name, tuple(errs)))
    return out
