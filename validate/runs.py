"""The run layer: every cached computation of a case, through one cache scheme.

Each method of :class:`Runs` computes one result of its case or reads it from the :class:`validate.cache.Cache`. An
entry's key is the case's model hash, the kind of result, the model and every setting the method passes to the solver;
the cache adds the package version and a digest of the model code (:func:`validate.cache.code_version`), so editing a
report, a figure, the comparison or a command keeps every cached result.

The FE start from a ROM orbit exists once (:func:`fe_start_state`), and so does the FE steady run from it with its retry
policy (:func:`fe_from_orbit`). A run can also be asked for as a :class:`validate.executor.Job`, not run (its key and a
picklable task, e.g. :meth:`Runs.fe_job`), so that :meth:`Runs.prefetch` computes independent runs together, serially or
on a dask cluster, the results written into this cache by this process either way.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial
from typing import Any, Callable, Sequence

import numpy as np

from fem import FemSolveError
from fem.corotational.frc import MESH_AUDIT_FACTOR, FeHbSettings, case_model, orbit_response
from fem.corotational.frc import period_doubling as fe_period_doubling
from fem.corotational.frc import response_curve as fe_response_curve
from fem.mesh import resolve_settings
from fem.modal import fem_modal
from fem.slewing import run_fem
from fem.transient import fem_response
from gmm.dynamics import orbit_state, rom_response
from gmm.hb_continuation import hb_sweeps
from gmm.hb_continuation import period_doubling as rom_period_doubling
from gmm.hb_continuation import response_curve as rom_response_curve
from gmm.models import build_rom
from gmm.modes import modal_result, modes_from_case
from gmm.multiple_scales import reference as mms_reference
from gmm.slewing_modes import CantileverModes
from gmm.slewing_sim import simulate_rom_a, simulate_rom_b
from gmm.state import initial_state, linear_orbit_state
from gmm.sweep import frequency_sweep

from .cache import Cache
from .case import Case
from .executor import Executor, Job, unwrap
from .results import (InitialState, ModalResult, PeriodDoubling, ResponseCurve, ResponseResult, SlewingResponse,
                      SweepResult)
from .signals import spectrum


class Unavailable(Exception):
    """A result that is not in the cache while the run layer may not compute it."""


# --------------------------------------------------------------------------- the one FE start

def fe_start_state(case: Case, omega: float, w0: float, start: ResponseResult | None = None,
                   n_modes: int | None = None) -> tuple[InitialState, dict]:
    """The state an FE steady run starts from, and where it came from: the exactly inextensible beam fields of the ROM
    periodic orbit ``start`` (its ``info`` holds q, q' at t0; :func:`gmm.dynamics.orbit_state`: the second-order
    foreshortening would be an axial shock at the FE's first steps), or without one the steady orbit of the linear modal
    model with ``n_modes`` modes (:func:`gmm.state.linear_orbit_state`)."""
    if start is not None:
        init = orbit_state(modes_from_case(case, len(start.info["q0"])), start)
        # the orbit's own state identifies the start (two branches of one ROM at one Omega differ)
        return init, {"model": start.provenance.model, "case_hash": start.provenance.case_hash,
                      "settings": dict(start.provenance.settings), "state": "inextensible",
                      "orbit": {k: np.asarray(start.info[k], float).tolist() for k in ("q0", "qd0")}
                      | {"t0": float(start.info.get("t0", 0.0))}}

    init = linear_orbit_state(modes_from_case(case, n_modes), case.damping.c, omega, w0, case=case)
    return init, {"model": "LINEAR", "analytic": True}


def rom_start(case: Case, model: str, omega: float, w0: float,
              n_modes: int | None = None) -> tuple[InitialState, ResponseResult]:
    """The FE start on a ROM's periodic orbit at (omega, w0), found by shooting (uncached: under a
    second), and the orbit itself. Raises ``ValueError`` for an unknown model."""
    orbit = rom_response(build_rom(case, model, n_modes), omega, w0, method="shooting")
    return fe_start_state(case, omega, w0, orbit)[0], orbit


def fe_from_orbit(case: Case, omega: float, w0: float, init: InitialState, duration: float, *,
                  overrides: dict | None = None, progress: bool = False) -> ResponseResult:
    """An FE steady run of ``duration`` simulated seconds from ``init`` (uncached).

    A start on a large ROM orbit can need more Newton iterations in its first steps than ``[fem]
    newton_max_iterations``: a failed run is repeated once with a larger limit (the same tolerance, the same converged
    steps), said in ``info["newton_max_iterations_retry"]``; a second failure raises :class:`fem.FemSolveError`.
    """
    over = dict(overrides or {})
    t_max = init.t0 + duration
    try:
        return fem_response(case, omega, w0, initial_state=init, t_max=t_max, progress=progress, **over)
    except FemSolveError:
        retry = max(30, 2 * resolve_settings(case, over).newton_max_iterations)
        r = fem_response(case, omega, w0, initial_state=init, t_max=t_max, progress=progress,
                         **{**over, "newton_max_iterations": retry})
        return replace(r, info={**r.info, "newton_max_iterations_retry": retry})


@dataclass(frozen=True)
class FeRun:
    """One FE steady run as plain data: the case, the start state and every setting of
    :func:`fe_from_orbit`. It pickles, so any worker can run it; calling it runs it (uncached)
    and labels the result with the model whose orbit started it."""

    case: Case
    omega: float
    w0: float
    init: InitialState
    duration: float
    overrides: dict
    start_model: str
    progress: bool = False

    def __call__(self) -> ResponseResult:
        r = fe_from_orbit(self.case, self.omega, self.w0, self.init, self.duration, overrides=self.overrides,
                          progress=self.progress)
        return replace(r, info={**r.info, "start_model": self.start_model})


def _rom_sweep(case: Case, model: str, w0: float, lo: float, hi: float, points: int, direction: str, n_modes: int,
               terms: str, method: str, progress: bool = False) -> SweepResult:
    """One ROM frequency sweep (:meth:`Runs.rom_sweep`), uncached: a job's task, as a ``partial``."""
    rom = build_rom(case, model, n_modes=n_modes, terms=terms)
    if method == "hb":
        res, _ = hb_sweeps(rom, "omega", w0, lo, hi, points, (direction,), credible_slope=case.rom.credible_slope,
                           progress=progress)
        return res[direction]
    return frequency_sweep(rom, w0, lo, hi, points, direction, progress=progress)


@dataclass(frozen=True)
class SeededSpectrum:
    """An FE transient from a seeded rest (:meth:`Runs.fe_seeded_job`) kept as what its reading needs, not its record (a
    lightly damped subharmonic grows over millions of samples): the response point's spectrum up to 3 Omega over the
    last ``window`` periods, its Omega / 2 and Omega lines in every window of the run, and its last four periods."""

    run: FeRun
    window: int

    def __call__(self) -> "Payload":
        r = self.run()
        om, t, y = r.omega, r.t, r.channels["tip"]
        f, a = spectrum(t, y, om, self.window)
        top = f <= 3 * om * (1 + 1e-9)
        per = int(round(self.window * 2 * np.pi / om / (t[1] - t[0])))        # samples per window
        env_t, half, one = [], [], []
        for k in range((len(y) - 1) // per):
            tk, yk = t[k * per: (k + 1) * per + 1], y[k * per: (k + 1) * per + 1]
            _, ak = spectrum(tk, yk, om, self.window)
            env_t.append(float(tk[-1]))
            half.append(float(ak[self.window // 2]))
            one.append(float(ak[self.window]))
        tail = t >= t[-1] - 4 * 2 * np.pi / om * (1 + 1e-9)
        return Payload({"omega": om, "w0": r.w0, "start": self.run.start_model, "time_step": float(t[1] - t[0]),
                        "sim_time": r.sim_time, "wall_time": r.wall_time, "cpu_time": r.info.get("cpu_time"),
                        "ended": r.ended, "window": self.window,
                        "spectrum": {"frequency": f[top].tolist(), "amplitude": a[top].tolist()},
                        "half": float(a[self.window // 2]), "one": float(a[self.window]),
                        "envelope": {"t": env_t, "half": half, "one": one},
                        "tail": {"t": t[tail].tolist(), "tip": y[tail].tolist()}})


def _fe_curve(case: Case, parameter: str, fixed: float, lo: float, hi: float, overrides: dict, harmonics: int,
              energy_tol: float, mesh_audit: int) -> ResponseCurve:
    """One FE response curve (:meth:`Runs.fe_curve_job`), uncached: a job's task, as a ``partial``."""
    settings = FeHbSettings(harmonics=harmonics, energy_tol=energy_tol, mesh_audit=mesh_audit)
    return fe_response_curve(case_model(case, overrides), parameter, fixed, (lo, hi), settings=settings)


def _rom_curve(case: Case, model: str, order: Any, fixed: float, lo: float, hi: float, n_modes: int,
               parameter: str) -> ResponseCurve:
    """One ROM response curve (:meth:`Runs.rom_curve_job`), uncached: a job's task, as a ``partial``."""
    rom = build_rom(case, model, n_modes=n_modes, order=order)
    return rom_response_curve(rom, parameter, fixed, (lo, hi))


def _period_doubling(case: Case, model: str, parameter: str, fixed: float, lo: float, hi: float,
                     n_modes: int | None, order: Any) -> PeriodDoubling:
    """One model's period-doubling study (:meth:`Runs.period_doubling_job`), uncached: ``model`` "fe"
    (the corotational harmonic balance) or a ROM's name with ``n_modes`` and ``order``."""
    if model == "fe":
        return fe_period_doubling(case_model(case), parameter, fixed, (lo, hi))
    return rom_period_doubling(build_rom(case, model, n_modes=n_modes, order=order), parameter, fixed, (lo, hi))


# --------------------------------------------------------------------------- cached runs

class Runs:
    """The cached computations of one case.

    ``cache`` defaults to ``Cache()`` (``$GMMVAL_CACHE`` or ``.gmmval-cache/``). With ``compute`` False only results
    that take under a second are computed when absent, any other miss raises :class:`Unavailable` (a notebook loading a
    report's results); with ``progress`` long runs show progress bars.
    """

    def __init__(self, case: Case, cache: Cache | None = None, *, compute: bool = True, progress: bool = False):
        self.case = case
        self.cache = cache if cache is not None else Cache()
        self.compute, self.progress = compute, progress
        #: outcomes computed ahead by :meth:`prefetch`, by key digest
        self.ready: dict[str, Any] = {}

    def job(self, kind: str, model: str, settings: dict, task: Callable, decode: Callable, label: str = "") -> Job:
        """A run as a :class:`validate.executor.Job`, not run: its key (case, kind, model,
        settings, code), its task and its decoder."""
        return Job(self.cache.key(self.case, kind, model, settings), task, decode, label or f"{kind} {model}")

    def cached(self, kind: str, model: str, settings: dict, compute: Callable, decode: Callable,
               cheap: bool = False):
        """The one cache scheme: ``compute()`` once per (case, kind, model, settings, code)."""
        return self.resolve(self.job(kind, model, settings, compute, decode), cheap)

    def resolve(self, job: Job, cheap: bool = False):
        """The result of ``job``: computed ahead (:meth:`prefetch`; a failure there is raised
        here), read from the cache, or computed now and stored."""
        if job.key.digest in self.ready:
            return unwrap(self.ready[job.key.digest])
        if not (self.compute or cheap):
            hit = self.cache.get(job.key, job.decode)
            if hit is None:
                raise Unavailable(f"{job.key.kind} {job.key.model} {dict(job.key.settings)} is not in the cache "
                                  f"{self.cache.root}")
            self.cache.stats.hits += 1
            return hit
        return self.cache.get_or_compute(job.key, job.task, job.decode)

    def prefetch(self, jobs: Sequence[Job], executor: Executor | None = None, desc: str = "runs") -> list:
        """Compute independent jobs together on ``executor`` (default: serially here), results into
        the cache; each outcome (a result or a :class:`validate.executor.Failed`) is also kept so
        that :meth:`resolve` of the same job returns it. Returns the outcomes."""
        outcomes = (executor or Executor(progress=self.progress)).run(self.cache, jobs, desc=desc)
        self.ready.update((j.key.digest, o) for j, o in zip(jobs, outcomes))
        return outcomes

    # -------------------------------------------------------------- modal analyses

    def gmm_modal(self, n: int, points: int) -> ModalResult:
        return self.cached("modal", "gmm", {"modes": n, "points": points},
                           lambda: modal_result(self.case, n, points=points), ModalResult.from_dict, cheap=True)

    def fe_modal(self, n: int, points: int, overrides: dict | None = None) -> ModalResult:
        return self.resolve(self.fe_modal_job(n, points, overrides))

    def fe_modal_job(self, n: int, points: int, overrides: dict | None = None) -> Job:
        """The run of :meth:`fe_modal` as a job, not run."""
        over = dict(overrides or {})
        return self.job("modal", "fe", {"modes": n, "points": points, **over},
                        partial(fem_modal, self.case, n_modes=n, points=points, **over), ModalResult.from_dict,
                        "FE modal analysis")

    # -------------------------------------------------------------- reduced models

    def rom_response(self, model: str, omega: float, w0: float, n_modes: int, terms: str = "both") -> ResponseResult:
        settings = {"n_modes": n_modes, "terms": terms, "omega": omega, "w0": w0}
        return self.cached("response", model, settings,
                           lambda: rom_response(build_rom(self.case, model, n_modes=n_modes, terms=terms), omega, w0),
                           ResponseResult.from_dict)

    def rom_sweep(self, model: str, w0: float, lo: float, hi: float, points: int, direction: str,
                  n_modes: int, terms: str = "both", method: str = "hb") -> SweepResult:
        """One frequency sweep of a ROM over ``points`` Omegas in [lo, hi]: by harmonic balance with
        continuation (``method="hb"``, :func:`gmm.hb_continuation.hb_sweeps`: the sweep's points plus
        the whole traced curve with its unstable branches and exact folds in ``info``) or by
        shooting (``"shooting"``, :func:`gmm.sweep.frequency_sweep`, the cross-check)."""
        return self.resolve(self.rom_sweep_job(model, w0, lo, hi, points, direction, n_modes, terms, method))

    def rom_sweep_job(self, model: str, w0: float, lo: float, hi: float, points: int, direction: str,
                      n_modes: int, terms: str = "both", method: str = "hb") -> Job:
        """The run of :meth:`rom_sweep` as a job, not run."""
        if method not in ("hb", "shooting"):
            raise ValueError(f"method {method!r}; expected 'hb' or 'shooting'")
        settings = {"n_modes": n_modes, "terms": terms, "w0": w0, "sweep": [lo, hi], "points": points,
                    "direction": direction}
        if method == "hb":
            settings["method"] = "hb"      # shooting keeps its old key: its cached sweeps stay valid
        task = partial(_rom_sweep, self.case, model, w0, lo, hi, points, direction, n_modes, terms, method,
                       self.progress)
        return self.job("sweep", model, settings, task, SweepResult.from_dict,
                        f"{model} sweep {direction} w0={w0:g}")

    # -------------------------------------------------------------- FE steady runs

    def fe_response(self, omega: float, w0: float, start: ResponseResult | None, duration: float, *,
                    n_modes: int | None = None, overrides: dict | None = None) -> ResponseResult:
        """FE steady state at (omega, w0) over ``duration`` simulated seconds, started on the orbit
        of ``start`` (a ROM response) or, without one, on the linear orbit of ``n_modes`` modes."""
        return self.resolve(self.fe_job(omega, w0, start, duration, n_modes=n_modes, overrides=overrides,
                                        progress=self.progress))

    def fe_job(self, omega: float, w0: float, start: ResponseResult | None, duration: float, *,
               n_modes: int | None = None, overrides: dict | None = None, progress: bool = False) -> Job:
        """The run of :meth:`fe_response` as a job (key and :class:`FeRun`), not run."""
        init, origin = fe_start_state(self.case, omega, w0, start, n_modes)
        over = dict(overrides or {})
        settings = {"omega": omega, "w0": w0, "duration": duration, "start": origin, **over}
        task = FeRun(self.case, omega, w0, init, duration, over, origin["model"], progress)
        return self.job("response", "fe", settings, task, ResponseResult.from_dict,
                        f"FE at Omega={omega:g} from {origin['model']}")

    def fe_seeded_job(self, omega: float, w0: float, seed: Sequence[float], periods: int, *, n_modes: int,
                      overrides: dict | None = None, window: int = 20) -> Job:
        """An FE transient of ``periods`` excitation periods at (omega, w0) from rest plus a small
        modal seed, read as its spectrum (:class:`SeededSpectrum`), as a job, not run.

        ``seed`` holds q of the first of ``n_modes`` GMM modes (q' = 0, the others 0; more entries raise
        ``ValueError``): [eps] displaces mode 1, the seed of a subharmonic at Omega / 2, whose growth or decay shows in
        the time domain whether the Omega-periodic orbit is unstable (past a period doubling). A small seed is linear:
        the exact inextensibility and junction shift of :func:`gmm.state.initial_state` are O(q^2).
        """
        if len(seed) > n_modes:
            raise ValueError(f"a seed of {len(seed)} modal coordinates for {n_modes} modes")
        q = np.zeros(n_modes)
        q[:len(seed)] = np.asarray(seed, float)
        init = initial_state(modes_from_case(self.case, n_modes), q, np.zeros(n_modes))
        seeded = "+".join(str(k + 1) for k in np.flatnonzero(q))
        start = f"rest + mode-{seeded} seed" if seeded else "rest"
        over = dict(overrides or {})
        duration = periods * 2 * np.pi / omega
        settings = {"omega": omega, "w0": w0, "periods": int(periods), "window": int(window),
                    "start": {"state": "rest", "seed": q.tolist()}, **over}
        task = SeededSpectrum(FeRun(self.case, omega, w0, init, duration, over, start, self.progress), int(window))
        return self.job("seeded_spectrum", "fe", settings, task, lambda d: d, f"FE at Omega={omega:g} from {start}")

    def fe_orbit_job(self, omega: float, w0: float, overrides: dict | None = None) -> Job:
        """The FE steady state at (omega, w0) by harmonic balance on the corotational model
        (:func:`fem.corotational.frc.orbit_response`: exact in time, with its stability) as a job, not run."""
        over = dict(overrides or {})
        task = partial(orbit_response, self.case, float(omega), float(w0), over)
        return self.job("orbit", "fe-hb", {"omega": float(omega), "w0": float(w0), **over}, task,
                        ResponseResult.from_dict, f"FE orbit at Omega={omega:g}")

    # -------------------------------------------------------------- FE response curves

    def fe_curve_job(self, parameter: str, fixed: float, lo: float, hi: float, *, overrides: dict | None = None,
                     harmonics: int = 0, energy_tol: float | None = None, mesh_audit: int = MESH_AUDIT_FACTOR) -> Job:
        """The FE response curve over [lo, hi] of ``parameter`` ("omega" at w0 = ``fixed``, or "w0" at
        Omega = ``fixed``) by harmonic balance with continuation on the corotational model
        (:func:`fem.corotational.frc.response_curve`) as a job, not run: every branch, its stability,
        folds and peak, and its harmonic and mesh audits (``mesh_audit`` times the elements; 0: none)."""
        tol = FeHbSettings().energy_tol if energy_tol is None else float(energy_tol)
        over = dict(overrides or {})
        settings = {"parameter": parameter, "fixed": float(fixed), "range": [float(lo), float(hi)],
                    "harmonics": int(harmonics), "energy_tol": tol, "mesh_audit": int(mesh_audit), **over}
        task = partial(_fe_curve, self.case, parameter, float(fixed), float(lo), float(hi), over, int(harmonics), tol,
                       int(mesh_audit))
        return self.job("curve", "fe-hb", settings, task, ResponseCurve.from_dict,
                        f"FE curve {parameter} at {'w0' if parameter == 'omega' else 'Omega'}={fixed:g}")

    def rom_curve_job(self, model: str, fixed: float, lo: float, hi: float, n_modes: int, order=None,
                      parameter: str = "omega") -> Job:
        """A ROM's response curve over [lo, hi] of ``parameter`` (as in :meth:`fe_curve_job`) by
        harmonic balance with continuation (:func:`gmm.hb_continuation.response_curve`; ``order``
        3, 5 or "exact" for LAGRANGE) as a job, not run."""
        settings = {"parameter": parameter, "fixed": float(fixed), "range": [float(lo), float(hi)],
                    "n_modes": n_modes, "order": order}
        task = partial(_rom_curve, self.case, model, order, float(fixed), float(lo), float(hi), n_modes, parameter)
        return self.job("curve", model, settings, task, ResponseCurve.from_dict,
                        f"{model} order {order} curve {parameter} at {fixed:g}")

    def period_doubling_job(self, model: str, parameter: str, fixed: float, lo: float, hi: float,
                            n_modes: int | None = None, order=None) -> Job:
        """``model``'s ("fe" or a ROM) Omega-periodic curve over [lo, hi] of ``parameter`` on harmonics of Omega / 2,
        its period doublings and the period-2 branch born at each, as a job, not run."""
        settings = {"parameter": parameter, "fixed": float(fixed), "range": [float(lo), float(hi)],
                    "n_modes": n_modes, "order": order}
        task = partial(_period_doubling, self.case, model, parameter, float(fixed), float(lo), float(hi), n_modes,
                       order)
        return self.job("period_doubling", model, settings, task, PeriodDoubling.from_dict,
                        f"{model} period doubling {parameter} at {fixed:g}")

    def multiple_scales(self, study, n_modes: int) -> dict:
        """The multiple-scales reference of the case's period-doubling study ``study``
        (:func:`gmm.multiple_scales.reference` with the Lagrangian ROM of ``n_modes``), cached."""
        settings = {"omega": study.omega, "level": study.level, "omega_range": list(study.omega_range),
                    "n_modes": n_modes}
        return self.cached("multiple_scales", "LAGRANGE", settings,
                           lambda: Payload(mms_reference(self.case, study.omega, study.level, study.omega_range,
                                                         n_modes)), lambda d: d)

    # -------------------------------------------------------------- studies and slewing runs

    def study(self, name: str, params: dict, compute: Callable[[], dict]) -> dict:
        """A ROM study (:mod:`gmm.studies`): ``params`` are every argument it runs with."""
        return self.cached("study", name, {"params": params}, lambda: Payload(compute()), lambda d: d)

    def slewing(self, model: str, drive: str, gear_ratio: float, profile: str, **overrides) -> SlewingResponse:
        """One slewing run (``overrides``: ``modes``, ``variant`` of ROM (b); ``elements``, ``step`` of the FE)."""
        run = self.case.slewing.run(profile)
        settings = {"profile": profile, "run": run.__dict__, "drive": drive, "gear_ratio": gear_ratio, **overrides}
        return self.cached("slewing", model, settings,
                           lambda: simulate_slewing(self.case, model, drive, gear_ratio, profile, **overrides),
                           SlewingResponse.from_dict)


class Payload:
    """A plain dict as a cache entry (the cache stores ``to_dict()``)."""

    def __init__(self, d: dict):
        self.d = d

    def to_dict(self) -> dict:
        return jsonable(self.d)


def jsonable(x: Any):
    """``x`` with numpy arrays and scalars turned into lists and Python numbers, tuples into lists
    and keys into strings: what a JSON file and a cache entry hold."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return x


def simulate_slewing(case: Case, model: str, drive: str, gear_ratio: float, profile: str = "fast",
                     **overrides) -> SlewingResponse:
    """One slewing run, uncached: ROM (a) as printed, ROM (b) derived (:mod:`gmm.slewing_sim`) or
    the FE model (:mod:`fem.slewing`, which projects its deflection on the cantilever modes of
    :mod:`gmm.slewing_modes`, handed over here: fem does not import gmm)."""
    run = case.slewing.run(profile)
    if model == "rom_b":
        return simulate_rom_b(case, gear_ratio, drive, run, n=overrides.get("modes"),
                              variant=overrides.get("variant", "full"))
    if model == "rom_a":
        return simulate_rom_a(case, gear_ratio, drive, run)
    if model == "fem":
        return run_fem(case, gear_ratio, drive, run, shapes=cantilever_shapes,
                       elements=overrides.get("elements"), step=overrides.get("step"))
    raise ValueError(f"model {model!r}; expected one of rom_a, rom_b, fem")


def cantilever_shapes(n: int, xi) -> np.ndarray:
    """The first n unit-mean-square clamped-free modes at xi (:class:`gmm.slewing_modes.CantileverModes`),
    the basis the FE slewing run projects its deflection on."""
    return CantileverModes(n).phi(xi)
