"""Response curves compared over their whole length: each ROM's against the FE's.

A ROM fails where the response is large and bent (the peak, the folds), so each model's harmonic-balance curve
(:class:`validate.results.ResponseCurve`) is read against the FE's at the same w0, without running a solver:

- the peak (located on the curve) in height and frequency;
- the folds: each FE fold paired with the ROM's nearest; a ROM fold left over is a false jump, an
  FE fold left over a missed one;
- |A / A_FE - 1| at equal Omega: every stable orbit of either curve against the other's stable
  orbit of nearest amplitude there (a false or missed branch counts against the other's single
  one), overall and where the FE's largest beam slope stays below the credible slope; between
  paired folds (one curve has jumped, the other not yet) the fold shift is the measure.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .results import ResponseCurve, SweepResult
from .case import level_text as level


def from_sweep(s: SweepResult) -> ResponseCurve | None:
    """The traced curve of a ROM's harmonic-balance sweep (``info["curve"]``, its folds and peak)
    as a :class:`ResponseCurve`; None for a shooting sweep (no curve)."""
    c = s.info.get("curve")
    if not c:
        return None
    peak = max(s.info.get("peaks") or [], key=lambda p: p["amplitude"], default=None)
    return ResponseCurve(parameter=s.parameter, fixed=float(s.fixed), values=np.asarray(c["values"], float),
                         amplitude=np.asarray(c["amplitude"], float), mean=np.asarray(c["mean"], float),
                         stable=np.asarray(c["stable"], bool), provenance=s.provenance,
                         harmonics=np.asarray(c.get("harmonics", []), int),
                         folds=tuple(s.info.get("folds", ())), peak=peak, ended=c.get("ended", ""))


@dataclass(frozen=True)
class CurveComparison:
    """One model's curve against the FE's at one w0 (module docstring)."""

    model: str
    w0: float                                    # the fixed value: w0 (parameter "omega"), else Omega
    peak: tuple[float, float] | None           # (parameter, amplitude) of the model
    fe_peak: tuple[float, float] | None
    folds: tuple[float, ...]
    fe_folds: tuple[float, ...]
    false_folds: tuple[float, ...]
    missed_folds: tuple[float, ...]
    fold_shifts: tuple[tuple[float, float], ...]  # (FE fold, model - FE) of the paired folds
    max_error: float | None                      # largest |A / A_FE - 1| (signed)
    max_error_at: float | None
    max_error_credible: float | None             # the same where the FE's slope <= credible_slope
    credible_slope: float
    compared: int                                # orbits compared
    parameter: str = "omega"                     # "omega" (w0 fixed) or "w0" (Omega fixed)
    force: bool = False                          # the level is a force F (N), not w0

    def _at(self, v: float, digits: int = 3) -> str:
        """A parameter value with its unit (w0 in mm)."""
        if self.parameter == "omega":
            return f"{v:.{digits}f} rad/s"
        return f"{v:.{digits}g} N" if self.force else f"{1e3 * v:.{digits}g} mm"

    @property
    def peak_error(self) -> float | None:
        return None if self.peak is None or self.fe_peak is None else self.peak[1] / self.fe_peak[1] - 1.0

    @property
    def peak_shift(self) -> float | None:
        return None if self.peak is None or self.fe_peak is None else self.peak[0] - self.fe_peak[0]

    @property
    def sentence(self) -> str:
        """The model's verdict over the curve in one sentence."""
        at, parts = self._at, []
        if self.peak_error is not None:
            shift = (f"{self.peak_shift:+.3f} rad/s" if self.parameter == "omega" else f"{1e3 * self.peak_shift:+.3g} mm")
            parts.append(f"peak {1e3 * self.peak[1]:.2f} mm at {at(self.peak[0])} against the FE's "
                         f"{1e3 * self.fe_peak[1]:.2f} mm at {at(self.fe_peak[0])} ({100 * self.peak_error:+.2f} %, "
                         f"{shift})")
        elif self.fe_peak is not None:
            parts.append(f"no peak in the range, where the FE peaks at {at(self.fe_peak[0])} "
                         f"({1e3 * self.fe_peak[1]:.2f} mm)")
        if self.fold_shifts:
            parts.append("folds " + ", ".join(f"{at(f + d)} ({d:+.3g})" for f, d in self.fold_shifts)
                         + " against the FE's")
        for what, folds in (("false jump", self.false_folds), ("misses the FE's jump", self.missed_folds)):
            if folds:
                parts.append(what + ("s" if len(folds) > 1 else "") + " at " + ", ".join(at(f) for f in folds))
        if not self.folds and not self.fe_folds:
            parts.append("no jump, as the FE")
        if self.max_error is not None:
            s = (f"|A/A_FE - 1| up to {100 * abs(self.max_error):.2f} % (at {at(self.max_error_at)}"
                 + ("; between paired folds the shift is the measure" if self.fold_shifts else "") + ")")
            if self.max_error_credible is not None and abs(self.max_error_credible) < abs(self.max_error):
                s += (f", {100 * abs(self.max_error_credible):.2f} % where the FE's slopes stay below "
                      f"{self.credible_slope:g} rad")
            parts.append(s)
        fixed = level(self.w0, self.force, mm=True) if self.parameter == "omega" else f"Ω = {self.w0:g} rad/s"
        return f"{self.model} at {fixed}: " + "; ".join(parts) + "."

    def as_dict(self) -> dict:
        return {"model": self.model, "w0": self.w0, "peak": self.peak, "fe_peak": self.fe_peak,
                "peak_error": self.peak_error, "peak_shift": self.peak_shift, "folds": list(self.folds),
                "fe_folds": list(self.fe_folds), "false_folds": list(self.false_folds),
                "missed_folds": list(self.missed_folds), "fold_shifts": [list(p) for p in self.fold_shifts],
                "max_error": self.max_error, "max_error_at": self.max_error_at,
                "max_error_credible": self.max_error_credible, "credible_slope": self.credible_slope,
                "compared": self.compared, "sentence": self.sentence}


def _peak(c: ResponseCurve) -> tuple[float, float] | None:
    """(parameter, amplitude) of the curve's located peak (inside the traced range), or None."""
    return None if c.peak is None else (float(c.peak["at"]), float(c.peak["amplitude"]))


def pair_folds(folds, fe_folds):
    """(pairs (FE fold, model - FE), false, missed): each FE fold, in order, paired with the
    model's nearest fold not paired yet (a shifted zone is a shift, not a false jump and a missed
    one); the model's folds left over are false jumps, the FE's left over missed ones."""
    left, pairs, missed = sorted(folds), [], []
    for f in sorted(fe_folds):
        if not left:
            missed.append(f)
            continue
        j = int(np.argmin([abs(g - f) for g in left]))
        pairs.append((f, left.pop(j) - f))
    return tuple(pairs), tuple(left), tuple(missed)


def fold_points(c: ResponseCurve) -> np.ndarray:
    """Which traced points are the curve's located folds (each inserted into the curve)."""
    out = np.zeros(len(c.values), bool)
    for f in c.folds:
        if len(c.values):
            i = int(np.argmin(np.abs(c.values - f["at"]) / max(abs(f["at"]), 1e-300)
                              + np.abs(c.amplitude - f["amplitude"]) / max(abs(f["amplitude"]), 1e-300)))
            out[i] |= bool(np.isclose(c.values[i], f["at"], rtol=1e-12)
                           and np.isclose(c.amplitude[i], f["amplitude"], rtol=1e-9))
    return out


def errors(a: ResponseCurve, b: ResponseCurve, slope_a=None, slope_b=None):
    """Signed a/b - 1 at each stable orbit of ``a`` against ``b``'s stable orbit of nearest amplitude at the same Omega
    (``b`` linear between its traced points), with the beam slope there (``slope_b`` interpolated at the match, else
    ``slope_a`` of the orbit; nan without): (omega, error, slope) arrays; no orbit above ``b``'s :func:`reach`."""
    idx = np.nonzero(a.stable & (a.amplitude <= reach(b)[0]))[0]
    q, Aq = a.values[idx], a.amplitude[idx]
    va, vb = b.values[:-1], b.values[1:]
    d0, d1 = va[None, :] - q[:, None], vb[None, :] - q[:, None]
    # a stable branch runs up to its fold: the fold point (marginal, labelled either way) ends it
    fold = fold_points(b)
    end = b.stable | fold
    stable_segment = end[:-1] & end[1:] & (b.stable[:-1] | b.stable[1:])
    cross = ((d0 == 0) | (d0 * d1 < 0)) & stable_segment[None, :]
    Aa, Ab = b.amplitude[:-1][None, :], b.amplitude[1:][None, :]
    with np.errstate(divide="ignore", invalid="ignore"):         # segments not crossing: masked below
        f = np.where(d0 == 0, 0.0, d0 / (d0 - d1))
        amp = (1 - f) * Aa + f * Ab
        # beside a fold lam - lam_fold goes as (A - A_fold)^2: A as the square root there, not
        # linear (which misses the branch's steep end by the chord's sagitta)
        fc = np.clip(f, 0.0, 1.0)
        amp = np.where(fold[1:][None, :] & ~fold[:-1][None, :], Ab + (Aa - Ab) * np.sqrt(1 - fc), amp)
        amp = np.where(fold[:-1][None, :] & ~fold[1:][None, :], Aa + (Ab - Aa) * np.sqrt(fc), amp)
    dist = np.where(cross, np.abs(amp - Aq[:, None]), np.inf)
    k = np.argmin(dist, axis=1) if dist.size else np.zeros(len(q), int)
    rows = np.nonzero(np.isfinite(dist[np.arange(len(q)), k]))[0] if dist.size else np.zeros(0, int)
    kk, ff = k[rows], f[rows, k[rows]]
    err = Aq[rows] / amp[rows, kk] - 1.0
    if slope_b is not None:
        slope = (1 - ff) * slope_b[kk] + ff * slope_b[kk + 1]
    elif slope_a is not None:
        slope = np.asarray(slope_a)[idx[rows]]
    else:
        slope = np.full(len(rows), np.nan)
    return q[rows], err, slope


def reach(c: ResponseCurve) -> tuple[float, float, float]:
    """(top amplitude, lowest and highest parameter) judged against ``c``: unbounded, or where its trace stopped early
    (climbing into large amplitudes) its last amplitude and traced range, beyond which its branches are unknown."""
    if c.ended and not c.complete and len(c.amplitude):
        return float(c.amplitude[-1]), float(np.min(c.values)), float(np.max(c.values))
    return np.inf, -np.inf, np.inf


def compare_curve(model: str, rom: ResponseCurve, fe: ResponseCurve, credible_slope: float) -> CurveComparison:
    """The comparison of ``rom``'s curve with ``fe``'s (module docstring)."""
    om1, e1, s1 = errors(rom, fe, slope_b=fe.max_slope)
    # the FE's orbits against the model's: a branch the model misses counts too (as A/A_FE - 1)
    om2, e2, s2 = errors(fe, rom, slope_a=fe.max_slope)
    e2 = 1.0 / (1.0 + e2) - 1.0
    om, err, slope = np.concatenate([om1, om2]), np.concatenate([e1, e2]), np.concatenate([s1, s2])
    top, lo, hi = reach(fe)
    folds = tuple(float(f["at"]) for f in rom.folds if f.get("amplitude", 0.0) <= top and lo <= f["at"] <= hi)
    fe_folds = tuple(float(f["at"]) for f in fe.folds)
    pairs, false, missed = pair_folds(folds, fe_folds)
    # between a fold and its shifted partner one curve has jumped and the other not: that
    # difference is the fold shift, reported as such, not an amplitude error
    keep = np.ones(len(om), bool)
    for f, d in pairs:
        keep &= ~((om >= min(f, f + d)) & (om <= max(f, f + d)))
    om, err, slope = om[keep], err[keep], slope[keep]
    worst = int(np.argmax(np.abs(err))) if len(err) else None
    cred = np.isfinite(slope) & (slope <= credible_slope)
    worst_c = np.nonzero(cred)[0][np.argmax(np.abs(err[cred]))] if cred.any() else None
    return CurveComparison(model=model, w0=float(fe.fixed), peak=_peak(rom), fe_peak=_peak(fe), folds=folds,
                           fe_folds=fe_folds, false_folds=false, missed_folds=missed, fold_shifts=pairs,
                           max_error=None if worst is None else float(err[worst]),
                           max_error_at=None if worst is None else float(om[worst]),
                           max_error_credible=None if worst_c is None else float(err[worst_c]),
                           credible_slope=float(credible_slope), compared=int(len(err)), parameter=fe.parameter)


def compare_curves(rom_curves: dict, fe_curves: dict, credible_slope: float,
                   force: bool = False) -> list[CurveComparison]:
    """Every model's comparison at every w0 with an FE curve: ``rom_curves`` {(model, w0): ResponseCurve}, ``fe_curves``
    {w0: ResponseCurve}; in the order of ``rom_curves``; ``force``: the level is a force F (N), as the sentences say."""
    out = []
    for (model, w0), c in rom_curves.items():
        fe = next((f for w, f in fe_curves.items() if np.isclose(w, w0)), None)
        if fe is not None and c is not None and len(c.values) and len(fe.values):
            out.append(replace(compare_curve(model, c, fe, credible_slope), force=force))
    return out


def headline(found: list[CurveComparison]) -> str:
    """The sentence above the per-model ones: the worst model over the curve and the best."""
    rated = [c for c in found if c.max_error is not None]
    if not rated:
        return "No ROM curve could be compared with the FE's."
    by_model: dict[str, CurveComparison] = {}
    for c in rated:
        if c.model not in by_model or abs(c.max_error) > abs(by_model[c.model].max_error):
            by_model[c.model] = c
    worst = max(by_model.values(), key=lambda c: abs(c.max_error))
    best = min(by_model.values(), key=lambda c: abs(c.max_error))
    s = (f"Over the FE's response curve the worst model is {worst.model}: off by up to "
         f"{100 * abs(worst.max_error):.1f} % at {worst.max_error_at:.3f} rad/s ({level(worst.w0, worst.force, mm=True)})")
    jumps = [c for c in rated if c.false_folds or c.missed_folds]
    if jumps:
        names = sorted({c.model for c in jumps})
        s += "; " + ", ".join(names) + (" gets" if len(names) == 1 else " get") + " the jumps wrong"
    if best is not worst:
        s += (f"; the closest is {best.model}, within {100 * abs(best.max_error):.2f} % at every "
              + ("F" if best.force else "w0"))
    return s + "."
