"""What a report's runs are planned from, shared by :mod:`validate.pipeline` and
:mod:`validate.formulations`: the steady points, the refinement of an FE run, the record of a piece
not computed, and the tasks of a case's work in their waves."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Callable

from .case import Case
from .executor import Job
from .results import ResponseResult

#: the waves of a case's work: what the FE runs need, the FE runs, the FE checks that read them
PREPARE, FE_RUNS, FE_CHECKS = 0, 1, 2


@dataclass
class Task:
    """One piece of a case's work: ``run()`` stores its result or records a :class:`Missing`. A
    task with an independent run of its own has ``plan``, which returns that run as a
    :class:`validate.executor.Job` (None without its inputs), computed with its wave's others."""

    label: str
    run: Callable[[], None]
    wave: int = PREPARE
    plan: Callable[[], Job | None] | None = None


def run_task(runs, label: str, section: str, make_job: Callable[[], Job | None], store: Callable[[Any], None],
             guarded, wave: int, on_fail=None) -> Task:
    """A task whose work is one independent run, ``make_job()`` (None: nothing to run), built once;
    the task stores its result (computed ahead by the executor, or now by ``runs``) with ``store``."""
    plan = lru_cache(maxsize=None)(make_job)

    def run():
        job = plan()
        if job is not None:
            store(runs.resolve(job))
    return Task(label, guarded(section, run, on_fail), wave, plan)


@dataclass
class Point:
    """A steady point of the case, (Omega, w0) and its label; the results there are a subclass's."""

    omega: float
    w0: float
    label: str

    @property
    def name(self) -> str:
        return f"Omega={self.omega:g}, w0={self.w0:g}"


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
