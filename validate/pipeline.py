"""Run every model a report needs on one case, through the run layer (:mod:`validate.runs`).

The GMM and FE modal analyses; at each steady point every ROM's orbit and the FE's by harmonic balance; each ROM's
and the FE's response curve, and the transients that verify the FE's. The work is a list of :class:`Task` run in waves
(what the FE runs need, the FE runs, the FE checks that read them); a wave's independent runs are computed together.

A solver that gives up (:data:`SOLVER_ERRORS`) or a result the run layer may not compute
(:class:`validate.runs.Unavailable`) makes its part :class:`Missing` with the reason, which the report shows instead of
a number; any other error propagates.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from itertools import product
from typing import Any, Callable

import numpy as np
from tqdm.auto import tqdm

from fem import FemSolveError
from fem.mesh import resolve_settings
from gmm.linear import frequency_response
from gmm.models import NotApplicable
from gmm.modes import modes_from_case
from gmm.slewing_sim import RomSolveError

from . import fe_hb, formulations, slewing
from .cache import Cache
from .case import MODELS, Case, level_text
from .executor import Executor, ExecutorFailure, Job
from .fe_hb import default_range
from .plan import FE_CHECKS, FE_RUNS, PREPARE, Missing, Point, Task, run_task, steady_points
from .profiles import Profile
from .results import ModalResult, PeriodDoubling, ResponseCurve, ResponseResult, SweepResult
from .runs import Runs, Unavailable

#: exceptions of a solver that gave up (reported as a failed run), not of wrong code (which propagates)
SOLVER_ERRORS = (FemSolveError, RomSolveError, ExecutorFailure)


@dataclass
class SteadyPoint(Point):
    """All models' steady states at one (Omega, w0)."""

    rom: dict[str, ResponseResult] = field(default_factory=dict)
    #: the FE orbit by harmonic balance (:func:`fem.corotational.frc.orbit_response`)
    fe: ResponseResult | None = None
    #: why the FE orbit was not found, if so (a solver error, reported instead of a number)
    fe_failed: str | None = None


@dataclass
class CaseResults:
    """Everything computed for one case under one profile."""

    case: Case
    profile: Profile
    gmm_modal: ModalResult | None = None
    fe_modal: ModalResult | None = None
    steady: list[SteadyPoint] = field(default_factory=list)
    sweeps: dict[str, list[SweepResult]] = field(default_factory=dict)
    linear_frc: dict[str, np.ndarray] | None = None
    slewing: Any = None
    #: the FE formulations side by side (:class:`validate.formulations.Formulations`)
    formulations: Any = None
    #: the FE's response curve by harmonic balance at each w0 of the ROM sweeps, {w0: curve}
    fe_curves: dict[float, ResponseCurve] = field(default_factory=dict)
    #: the Lagrangian ROM's curves of higher order ({(label, w0): curve}, :data:`ROM_ORDERS`)
    rom_curves: dict[tuple[str, float], ResponseCurve] = field(default_factory=dict)
    #: the time-domain verification of the FE curve: the points (w0, Omega, index on the curve of
    #: w0) and the transient of each of :data:`VERIFY_ELEMENTS` there, {(k, element): result}
    verify_points: list[tuple[float, float, int]] | None = None
    fe_verify: dict[tuple[int, str], ResponseResult] = field(default_factory=dict)
    #: the amplitude of the ROM orbit each verification transient started on, {k: amplitude}
    verify_starts: dict[int, float] = field(default_factory=dict)
    #: ``[excitation.period_doubling]``: each model's curves on the Omega / 2 basis, {(label of
    #: :data:`PD_MODELS`, parameter): result}, and the multiple-scales reference (:func:`gmm.multiple_scales.reference`)
    period_doubling: dict[tuple[str, str], PeriodDoubling] = field(default_factory=dict)
    mms: dict | None = None
    #: the FE transient from a seeded rest above the period doubling (:data:`TRANSIENT_FACTOR`),
    #: read as its spectrum (:class:`validate.runs.SeededSpectrum`)
    fe_seeded: dict | None = None
    missing: list[Missing] = field(default_factory=list)

    def provenance(self) -> list[dict]:
        """Provenance of every result, for the report."""
        out = [r.provenance.to_dict() for r in (self.gmm_modal, self.fe_modal) if r is not None]
        out += [{**r.provenance.to_dict(), "omega": r.omega, "w0": r.w0} for p in self.steady
                for r in list(p.rom.values()) + ([p.fe] if p.fe is not None else [])]
        out += [s.provenance.to_dict() for ss in self.sweeps.values() for s in ss]
        out.extend({**r.provenance.to_dict(), "omega": r.omega, "w0": r.w0} for r in self.fe_verify.values())
        if self.slewing is not None:
            out.extend({**r.provenance.to_dict(), "run": label} for label, r in self.slewing.responses.items())
        if self.formulations is not None:
            out.extend(self.formulations.provenance())
        return out


class Runner:
    """The runs of a case under a profile: :class:`validate.runs.Runs` with the profile's settings."""

    def __init__(self, case: Case, profile: Profile, cache: Cache, compute: bool = True, progress: bool = False):
        self.case, self.profile = case, profile
        self.runs = Runs(case, cache, compute=compute, progress=progress)

    def fe_modal_job(self) -> Job:
        return self.runs.fe_modal_job(self.case.gmm.modes, self.profile.shape_points, dict(self.profile.fe_modal))

    def rom_response(self, model: str, omega: float, w0: float) -> ResponseResult:
        return self.runs.rom_response(model, omega, w0, self.profile.rom_modes)

    @cached_property
    def curve_range(self) -> tuple[float, float]:
        """The Omega range of the response curves (:func:`validate.fe_hb.default_range`)."""
        return default_range(self.case)

    def rom_curve_job(self, model: str, order, w0: float) -> Job:
        return self.runs.rom_curve_job(model, w0, *self.curve_range, self.profile.rom_modes, order)

    def fe_job(self, omega: float, w0: float, start: ResponseResult | None,
               extra: dict[str, Any] | None = None) -> Job:
        """The FE steady state at (omega, w0) over the profile's periods as a job, started on the
        orbit of ``start`` (a ROM response) or, without one, on the linear orbit."""
        duration = self.profile.fe_periods * 2 * np.pi / omega
        return self.runs.fe_job(omega, w0, start, duration, n_modes=self.profile.rom_modes,
                                overrides={**self.profile.fe_response, **(extra or {})})


def linear_frc(case: Case, profile: Profile, points: int = 801) -> dict[str, np.ndarray] | None:
    """The linear modal model's amplitude over the sweep range at every level (w0 or F) of the case."""
    if case.excitation is None or case.excitation.sweep is None:
        return None
    modes = modes_from_case(case, profile.rom_modes)
    omega = np.linspace(*case.excitation.sweep, points)
    w0s = sorted(set(case.excitation.w0) | {w for _, w, _ in steady_points(case)})
    return {"omega": omega, "w0": np.array(w0s),
            "amplitude": np.array([np.abs(frequency_response(modes, case.damping.c, omega, w, case)) for w in w0s])}


def sweep_w0s(case: Case, profile: Profile) -> list[float]:
    """Base amplitudes of the ROM frequency sweeps (:attr:`Profile.sweep_w0`)."""
    points = {w for _, w, _ in steady_points(case)}
    if profile.sweep_w0 == "all" or not points:
        points |= set(case.excitation.w0)
    return sorted(points)


def tasks(runner: Runner, res: CaseResults, curves: bool = True) -> list[Task]:
    """The work of a case as :class:`Task` in dependency order and waves, storing into ``res``."""
    case, prof = runner.case, runner.profile

    def guarded(section: str, fn: Callable[[], None], on_fail: Callable[[str], None] | None = None):
        def run():
            try:
                fn()
            except Unavailable as exc:
                res.missing.append(Missing(section, str(exc)))
            except NotApplicable as exc:      # CNDM / INDM beyond the paper's T
                res.missing.append(Missing(section, f"does not apply: {exc}"))
            except SOLVER_ERRORS as exc:
                msg = f"run failed: {type(exc).__name__}: {exc}"
                res.missing.append(Missing(section, msg))
                if on_fail is not None:
                    on_fail(msg)
        return run

    if case.slewing is not None:
        def slew():
            res.slewing = slewing.run_slewing(case, prof.name, runs=runner.runs, progress=runner.runs.progress)
            for label, reason in res.slewing.missing.items():
                res.missing.append(Missing(f"slewing run {label}", reason))
        return [Task("slewing runs", guarded("slewing", slew))]

    def gmm():
        res.gmm_modal = runner.runs.gmm_modal(case.gmm.modes, prof.shape_points)

    out = [Task("GMM modal", guarded("GMM modal analysis", gmm)),
           run_task(runner.runs, "FE modal", "FE modal analysis", runner.fe_modal_job, _onto(res, "fe_modal"), guarded,
                     FE_RUNS)]

    def lin():
        res.linear_frc = linear_frc(case, prof)

    out.append(Task("linear FRC", lin))

    for omega, w0, label in steady_points(case):
        point = SteadyPoint(omega, w0, label)
        res.steady.append(point)
        out += _point_tasks(runner, point, guarded)

    out += formulations.tasks(runner, res, guarded)

    if case.excitation is not None and curves:
        out += _curve_tasks(runner, res, guarded)
        out += _verify_tasks(runner, res, guarded)
        if case.excitation.period_doubling is not None:
            out += _period_doubling_tasks(runner, res, guarded)
    # each sweep a job of its own: the sweeps of a report run side by side on a cluster
    w0s = sweep_w0s(case, prof) if case.excitation is not None else []
    for w0, model, direction in product(w0s, MODELS, ("up", "down")):
        def store(result, model=model):
            res.sweeps.setdefault(model, []).append(result)
        out.append(run_task(runner.runs, f"{model} sweep {direction} w0={w0:g}", f"ROM {model} frequency sweep",
                            lambda model=model, direction=direction, w0=w0: runner.runs.rom_sweep_job(
                                model, w0, *runner.curve_range, prof.sweep_points, direction, prof.rom_modes,
                                method=prof.sweep_method), store, guarded, PREPARE))
    return out


#: the Lagrangian ROM's higher orders drawn and judged beside the paper's models: (label, order)
ROM_ORDERS = (("LAGRANGE order 5", 5), ("LAGRANGE exact", "exact"))


def _curve_tasks(runner: Runner, res: CaseResults, guarded) -> list[Task]:
    """The FE's response curve at each w0 of the sweeps and the Lagrangian ROM's of :data:`ROM_ORDERS`."""
    force, w0s = runner.case.force_driven, sweep_w0s(runner.case, runner.profile)
    return [run_task(runner.runs, f"FE curve w0={w0:g}", f"FE response curve at {level_text(w0, force)}",
                     lambda w0=w0: runner.runs.fe_curve_job("omega", w0, *runner.curve_range),
                     _into(res.fe_curves, w0), guarded, FE_RUNS) for w0 in w0s] + [
        run_task(runner.runs, f"{label} curve w0={w0:g}", f"ROM {label} response curve at {level_text(w0, force)}",
                 lambda order=order, w0=w0: runner.rom_curve_job("LAGRANGE", order, w0),
                 _into(res.rom_curves, (label, w0)), guarded, PREPARE) for w0 in w0s for label, order in ROM_ORDERS]


#: the transients that verify the FE curve: the project's corotational element (the curve's own
#: model, integrated in time) and exudyn's ANCF cable (an independent formulation)
VERIFY_ELEMENTS = ("corotational", "ancf")


def verify_points(res: CaseResults, count: int) -> list[tuple[float, float, int]]:
    """The time-domain verification's points (:func:`validate.fe_hb.attracting_points`) on the FE curve of the largest
    w0, [(w0, Omega, index)], chosen once."""
    if res.verify_points is None:
        w0 = max(res.fe_curves, default=None)
        c = res.fe_curves.get(w0)
        on_curve = c is not None and c.parameter == "omega" and len(c.values)
        res.verify_points = [(w0, float(c.values[i]), i) for i in fe_hb.attracting_points(c, count)] if on_curve else []
    return res.verify_points


def _verify_tasks(runner: Runner, res: CaseResults, guarded) -> list[Task]:
    """At each of :func:`verify_points` the corotational transient from the ``fe_start`` ROM orbit (and the ANCF one
    at the first ``fe_verify_ancf``): which stable orbit attracts it."""
    prof = runner.profile
    out = []
    for k in range(prof.fe_verify_points):
        for element in VERIFY_ELEMENTS if k < prof.fe_verify_ancf else VERIFY_ELEMENTS[:1]:
            def job(k=k, element=element):
                pts = verify_points(res, prof.fe_verify_points)
                if k >= len(pts):
                    return None
                w0, omega, _ = pts[k]
                start = runner.rom_response(prof.fe_start, omega, w0)
                res.verify_starts[k] = start.amplitude
                try:
                    return runner.fe_job(omega, w0, start, extra={"element": element})
                except ValueError as exc:       # the ROM orbit has no inextensible state to start from
                    raise NotApplicable(f"no FE start at Omega = {omega:.6g} rad/s from the {prof.fe_start} orbit "
                                        f"(amplitude {1e3 * start.amplitude:.4g} mm): {exc}") from exc
            out.append(run_task(runner.runs, f"FE {element} transient at verification point {k + 1}",
                                 f"time-domain verification of the FE curve, point {k + 1} ({element})", job,
                                 _into(res.fe_verify, (k, element)), guarded, FE_CHECKS))
    return out


#: the models of the period-doubling study: (label, model, modes (None: the profile's), order); the
#: Lagrangian ROM with 2, 4 and 8 modes shows whether the two interacting modes set it
PD_MODELS = (("FE", "fe", None, None), ("LAGRANGE 2 modes", "LAGRANGE", 2, 3), ("LAGRANGE 4 modes", "LAGRANGE", 4, 3),
             ("LAGRANGE 8 modes", "LAGRANGE", 8, 3), ("LAGRANGE order 5", "LAGRANGE", None, 5),
             ("LINEAR", "LINEAR", None, None), ("CNDM", "CNDM", None, None), ("INDM", "INDM", None, None))

#: the FE transient that confirms the period doubling in the time domain: from rest with a mode-1 seed (q1 = 1e-6) at
#: this multiple of the FE's threshold, for this many periods (the Omega / 2 line settles through a beat that decays at
#: the period-2 orbit's slowest exponent: tests/test_subharmonic_transient.py), read over windows of this many periods
TRANSIENT_FACTOR, TRANSIENT_SEED, TRANSIENT_PERIODS, TRANSIENT_WINDOW = 4.0, 1e-6, 12500, 20

def _period_doubling_tasks(runner: Runner, res: CaseResults, guarded) -> list[Task]:
    """Every model of :data:`PD_MODELS` on the Omega / 2 basis in w0 and in Omega, with their
    period-2 branches; the multiple-scales reference; the FE transient above the period doubling."""
    study = runner.case.excitation.period_doubling
    modes = runner.profile.rom_modes
    spans = (("w0", study.omega, study.level_range), ("omega", study.level, study.omega_range))
    out = [run_task(runner.runs, f"{label} period doubling in {parameter}",
                    f"{label} period-doubling study in {'Omega' if parameter == 'omega' else 'w0'}",
                    lambda model=model, n=n, order=order, parameter=parameter, fixed=fixed, span=span:
                    runner.runs.period_doubling_job(model, parameter, fixed, *span,
                                                    None if model == "fe" else n or modes, order),
                    _into(res.period_doubling, (label, parameter)), guarded, FE_RUNS if model == "fe" else PREPARE)
           for label, model, n, order in PD_MODELS for parameter, fixed, span in spans]

    def mms():
        res.mms = runner.runs.multiple_scales(study, modes)
    out.append(Task("multiple scales", guarded("the multiple-scales reference", mms)))

    def transient():
        fe = res.period_doubling.get(("FE", "w0"))
        if fe is None or not fe.bifurcations:
            return None
        T = 2 * np.pi / study.omega
        steps = int(np.ceil(T / resolve_settings(runner.case).time_step))     # a divisor of T
        return runner.runs.fe_seeded_job(study.omega, TRANSIENT_FACTOR * fe.bifurcations[0]["w0"], [TRANSIENT_SEED],
                                         TRANSIENT_PERIODS, n_modes=modes, window=TRANSIENT_WINDOW,
                                         overrides={"element": "corotational", "time_step": T / steps})

    out.append(run_task(runner.runs, "FE transient above the period doubling", "the FE transient above the period "
                         "doubling", transient, _onto(res, "fe_seeded"), guarded, FE_CHECKS))
    return out


def _into(d: dict, key) -> Callable[[Any], None]:
    """A task's ``store``: the result under ``key`` in ``d``."""
    return lambda result: d.__setitem__(key, result)


def _onto(obj, name: str) -> Callable[[Any], None]:
    """A task's ``store`` (or ``on_fail``): the result (or the reason) as ``obj.name``."""
    return lambda result: setattr(obj, name, result)


def _point_tasks(runner: Runner, point: SteadyPoint, guarded) -> list[Task]:
    """Every ROM's orbit at a steady point and the FE's there (by harmonic balance)."""
    prof = runner.profile
    out = []
    for model in [prof.fe_start] + [m for m in MODELS if m != prof.fe_start]:
        def rom(model=model):
            point.rom[model] = runner.rom_response(model, point.omega, point.w0)
        out.append(Task(f"{model} orbit at {point.name}", guarded(f"ROM {model} steady state at {point.name}", rom)))

    out.append(run_task(runner.runs, f"FE steady state at {point.name}", f"FE steady state at {point.name}",
                         lambda: runner.runs.fe_orbit_job(point.omega, point.w0), _onto(point, "fe"), guarded,
                         FE_RUNS, _onto(point, "fe_failed")))
    return out


def collect(case: Case, profile: Profile, cache: Cache | None = None, *, compute: bool = True,
            progress: bool = True, executor: Executor | None = None, curves: bool = True) -> CaseResults:
    """Compute (or read from the cache) every result of a case under a profile.

    Parameters
    ----------
    compute : bool
        With ``False`` only cached results are used (a notebook); anything else is :class:`Missing`.
    executor : validate.executor.Executor, optional
        Where the independent runs of each wave are computed (default: serially here).
    curves : bool
        The response curves of the FE and the higher-order ROMs (a check without limits on them skips them).
    """
    cache = cache or Cache()
    runner = Runner(case, profile, cache, compute=compute, progress=progress)
    executor = executor or Executor(progress=progress)
    res = CaseResults(case=case, profile=profile)
    work = tasks(runner, res, curves)
    with tqdm(total=len(work), desc=f"{case.name} [{profile.name}]", unit="task", disable=not progress,
              dynamic_ncols=True, leave=False) as bar:
        for wave in (PREPARE, FE_RUNS, FE_CHECKS):
            # read when the wave starts: a task of an earlier wave may add tasks to later ones
            group = [t for t in work if t.wave == wave]
            bar.total = len(work)
            if compute:
                runner.runs.prefetch([j for j in map(_planned, group) if j is not None], executor,
                                     desc=f"{case.name}: FE runs" if wave else f"{case.name}: runs")
            for t in group:
                bar.set_postfix_str(t.label, refresh=True)
                t.run()
                bar.update()
    runner.runs.ready.clear()
    res.missing = merge_missing(res.missing)
    return res


def _planned(task: Task) -> Job | None:
    """The job of a task, None without one or when building it fails (its own run then meets that
    error where it is reported)."""
    if task.plan is None:
        return None
    try:
        return task.plan()
    except Exception:       # noqa: BLE001 -- reported by the task's guarded run
        return None


def merge_missing(missing: list[Missing]) -> list[Missing]:
    """One note per reason (a missing module stops many runs), sections joined."""
    by_reason: dict[str, dict[str, None]] = {}
    for m in missing:
        by_reason.setdefault(m.reason, {})[m.section] = None       # the sections in order, once each
    return [Missing("; ".join(s), r) for r, s in by_reason.items()]
