"""What a report's runs are planned from, shared by the pipeline (:mod:`validate.pipeline`) and
the FE-formulations section (:mod:`validate.formulations`): the case's steady points, the
settings that refine an FE run, and the record of a piece a solver could not compute."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .case import Case
from .results import ResponseResult


@dataclass(frozen=True)
class Missing:
    """A part of the comparison that could not be computed, and why."""

    section: str
    reason: str


def steady_points(case: Case) -> list[tuple[float, float, str]]:
    """The case's (Omega, w0, label) steady points: ``[[excitation.points]]``."""
    return [] if case.excitation is None else [(p.omega, p.w0, p.label) for p in case.excitation.points]


def fe_refined(fe: ResponseResult, case: Case) -> dict[str, Any]:
    """[fem] overrides of the refinement check: twice the elements per beam, half the step."""
    out: dict[str, Any] = {"time_step": 0.5 * float(fe.info["time_step"])}
    if per_beam := fe.info.get("elements_per_beam"):
        out["elements_per_beam"] = [2 * int(per_beam[b.name]) for b in case.beams]
    return out
