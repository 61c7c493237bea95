"""Regression thresholds: every metric of a case against the limits of its ``[thresholds]``.

A threshold key names a metric of :mod:`validate.compare`; one ending in ``_max`` is an upper
limit, ``_min`` a lower one. A limit whose metric could not be computed is reported as ``missing``
and fails the check, so CI never goes green on a comparison it did not make.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Iterable, Mapping

from .compare import Metric
from .text import fmt

PASS, FAIL, MISSING, UNCHECKED = "pass", "fail", "missing", "unchecked"


@dataclass(frozen=True)
class Verdict:
    """A metric beside its limit."""

    key: str
    value: float | None
    threshold: float | None
    limit: str | None          # "max", "min" or None (no threshold)
    status: str
    unit: str = ""
    description: str = ""
    reason: str = ""

    @property
    def failed(self) -> bool:
        return self.status in (FAIL, MISSING)

    def as_dict(self) -> dict:
        return asdict(self)


def limit_kind(key: str) -> str:
    if key.endswith("_max") or "_max_" in key:
        return "max"
    if key.endswith("_min") or "_min_" in key:
        return "min"
    raise ValueError(f"threshold key {key!r} names neither a _max nor a _min limit")


def evaluate(metrics: Iterable[Metric], thresholds: Mapping[str, float]) -> list[Verdict]:
    """One verdict per metric, plus one per threshold that names no computed metric."""
    out, seen = [], set()
    for m in metrics:
        seen.add(m.key)
        thr = thresholds.get(m.key)
        kind = None if thr is None else limit_kind(m.key)
        ok = m.value is not None and kind is not None and (m.value <= thr if kind == "max" else m.value >= thr)
        status = UNCHECKED if thr is None else MISSING if m.value is None else PASS if ok else FAIL
        out.append(Verdict(m.key, m.value, thr, kind, status, m.spec.unit, m.spec.description, m.reason))
    for k, thr in thresholds.items():
        if k not in seen:
            out.append(Verdict(k, None, thr, limit_kind(k), MISSING,
                               reason="this case's comparison has no such metric"))
    return out


def format_table(verdicts: list[Verdict]) -> str:
    """Fixed-width table: metric, value, limit, status (and why a value is missing)."""
    w = max([len(v.key) for v in verdicts] + [6])
    lines = [f"{'metric':<{w}} {'value':>12} {'limit':>14}  status"]
    for v in verdicts:
        # "%" sticks to its number; a word unit ("ratio") takes a space
        unit = v.unit if v.unit in ("", "%") else f" {v.unit}"
        val = "-" if v.value is None else fmt(v.value, ".5g", "-") + unit     # inf: ∞, NaN: -
        lim = "-" if v.threshold is None else f"{'<=' if v.limit == 'max' else '>='} {v.threshold:g}{unit}"
        line = f"{v.key:<{w}} {val:>12} {lim:>14}  {v.status.upper() if v.failed else v.status}"
        if v.value is None and v.reason:
            line += f"  ({v.reason})"
        lines.append(line)
    return "\n".join(lines)
