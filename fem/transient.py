"""Geometrically nonlinear transient of the FE model under harmonic base motion or point forces.

The base moves by ws(t) = w0 cos(Omega t) along the axis of the case's ``[excitation] along``
beam (section 6 of chen2022). Two equivalent ways (``[fem] base_motion``):

- "prescribed" (default): the clamped coordinate of the base node follows ws(t) in the inertial
  frame through the clamp constraint's offset; the transverse dampers (13) act relative to the
  base node. Per-step work stays in C++ (one scalar offset function per constraint evaluation).
- "inertial": the base is held and every element carries the mass-proportional load
  -rho A ws''(t) of the translating base frame, set once per step (at the step's end time, as
  the implicit integrator needs it) and at t0 before the solve (exudyn's initial accelerations
  use it; without it the start is inconsistent and the scheme falls to first order).

The two agree to O(h^2) and far below the step's own error (tests/test_fem_transient.py).

A force-driven case (``[excitation] kind = "force"``) holds the base whatever ``[fem]
base_motion`` says: no prescribed motion, no inertial load. Each point force is a load
F Re(a exp(i phase) exp(i Omega t)) d on the end node of its beam, with the level F passed as
``w0``; it is set once per step like the inertial loads (tests/test_exudyn_forces.py).

Exudyn's implicit generalized-alpha integrator runs at the fixed step ``[fem] time_step`` with
spectral radius ``[fem] spectral_radius`` (numerical dissipation of the stiff axial modes; at
omega_1 h ~ 0.01 its damping is negligible against (13)). The step shifts the numerical omega_1
by O(h^2) -- near resonance the amplitude is sensitive to it, so the step is part of every
result's provenance and is converged in the tests.

The run stops when the steady state of "tip" has converged (:func:`validate.signals.settled`
over ``[fem] steady_periods`` periods below ``[fem] steady_tol``) or at ``t_max``; a Newton
failure or a non-finite state stops it with :class:`FemSolveError` naming the time, the step
and the setting to change.
"""
from __future__ import annotations

import math
import time

import exudyn as exu
import numpy as np
from tqdm import tqdm

from validate.case import Case, CaseError, tee_roles
from validate.results import InitialState, Provenance, ResponseResult
from validate.signals import BaseMotion, harmonics, settled, steady_state

from . import FemSolveError
from .build import FeModel, build_model, exudyn_console
from .corotational.response import CorotationalSolveError, corotational_response
from .fields import coordinates_from_state
from .mesh import element_counts, resolve_settings, time_grid


def integrator_settings(spectral_radius: float, newton_residual: str, newton_tolerance: float,
                        newton_max_iterations: int, t0: float, t_end: float, steps: int, *,
                        sparse: bool = True, modified_newton: bool = True, initial_accelerations: bool = True):
    """exudyn's generalized-alpha settings of every FE transient: a fixed step (the step size is
    part of the result), sensors stored internally at every step, no solution file; the start's
    accelerations computed from the equations of motion (``initial_accelerations``) or zero."""
    sim = exu.SimulationSettings()
    sim.solution.file.write = False
    sim.solution.sensors.writePeriod = 0.5 * (t_end - t0) / steps   # every step
    sim.show.statistics = False
    ti = sim.timeIntegration
    ti.startTime, ti.endTime, ti.numberOfSteps = t0, t_end, steps
    ti.verboseMode = 0
    ti.adaptiveStep = False
    ti.generalizedAlpha.spectralRadius = spectral_radius
    ti.generalizedAlpha.computeInitialAccelerations = initial_accelerations
    nw = ti.newton
    nw.maxIterations = newton_max_iterations
    nw.useModifiedNewton = modified_newton
    if newton_residual == "increment":
        # the residual test stalls at round-off against the stiff EA terms at small amplitudes;
        # the increment test converges in 1-2 iterations (exudyn wants equal rel/abs here)
        nw.residualMode = 1
        nw.relativeTolerance = nw.absoluteTolerance = newton_tolerance
    else:
        nw.residualMode = 0
        nw.relativeTolerance = newton_tolerance
        nw.absoluteTolerance = 1e-3 * newton_tolerance
    if sparse:
        sim.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return sim


def _simulation_settings(settings, t0: float, t_end: float, steps: int, initial_accelerations: bool = True):
    return integrator_settings(settings.spectral_radius, settings.newton_residual, settings.newton_tolerance,
                               settings.newton_max_iterations, t0, t_end, steps,
                               initial_accelerations=initial_accelerations)


def _initial_coordinates(model: FeModel, motion: BaseMotion, state: InitialState | None, t0: float):
    """Nodal coordinates and velocities at t0: the given state, or rest relative to the base."""
    shift = vel = np.zeros(2)
    if model.base_motion == "prescribed":
        shift = motion.ws(t0) * model.along
        vel = motion.ws_dot(t0) * model.along
    if state is not None:
        return coordinates_from_state(model, state, shift, vel)
    q, qd = np.zeros(model.ndof), np.zeros(model.ndof)
    pos = model.node_indices(_all_nodes(model))[:, :2]
    q[pos] = shift
    qd[pos] = vel
    return q, qd


def _load_signals(motion: BaseMotion) -> dict:
    """The time functions a timed load's vector is scaled by, per kind (:attr:`FeModel.timed_loads`):
    ws''(t) and ws'(t) of the base motion; F exp(i Omega t) of a point force, with the level F
    in ``motion.w0`` (the load takes the real part)."""
    F, om = motion.w0, motion.omega
    return {"ws_ddot": motion.ws_ddot, "ws_dot": motion.ws_dot,
            "force": lambda t: F * complex(math.cos(om * t), math.sin(om * t))}


def _all_nodes(model: FeModel) -> list[int]:
    return list(dict.fromkeys(n for bm in model.beams for n in bm.nodes))


def _channels(model: FeModel, motion: BaseMotion) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Time and response channels from the internally stored sensors, relative to the base."""
    mbs = model.mbs
    base = model.base_nodes[0]
    data = {key: np.asarray(mbs.GetSensorStoredData(s)) for key, s in model.sensors.items()}
    t = data[(base, "disp")][:, 0]
    n = len(t)
    rel = {}
    for (node, kind), arr in data.items():
        arr = arr[:n]
        rel[(node, kind)] = arr[:, 1:3] - data[(base, kind)][:n, 1:3]
    case = model.case
    resp_name = case.response.beam if case.response is not None else model.beams[-1].name
    rb = model.beam(resp_name)
    ch = {"tip": rel[(rb.nodes[-1], "disp")] @ rb.normal, "tip_vel": rel[(rb.nodes[-1], "vel")] @ rb.normal}
    try:
        roles = tee_roles(case)
    except CaseError:                   # other trees: only the response point
        roles = None
    if roles is not None:
        trunk = model.beams[roles.trunk]
        up = model.beams[roles.up]
        ch["junction_v"] = rel[(trunk.nodes[-1], "disp")] @ trunk.normal
        ch["beam3_tip"] = rel[(up.nodes[-1], "disp")] @ trunk.axis
    ch["ws"] = data[(base, "disp")][:n, 1:3] @ model.along if model.base_motion == "prescribed" else motion.ws(t)
    return t, ch


#: a failure within this many steps of a start from a given state is retried with zero initial
#: accelerations (:func:`fem_response`)
START_STEPS = 20


def _solve(case: Case, settings, motion: BaseMotion, initial_state, t0: float, t_end: float, steps: int,
           check_every: int, base_motion, forced: bool, progress: bool, initial_accelerations: bool):
    """Build the exudyn model, set the start and run exudyn's generalized-alpha over the time grid,
    stopping early once the response point has settled. Returns (model, mbs, ok, reason, state):
    ``state`` the settling check's {"ended", "measure", "bad"}."""
    model = build_model(case, settings, base_motion=base_motion, motion=motion, sensors=True, point_forces=forced)
    mbs = model.mbs
    q0, qd0 = _initial_coordinates(model, motion, initial_state, t0)
    mbs.systemData.SetODE2Coordinates(q0.tolist(), configuration=exu.ConfigurationType.Initial)
    mbs.systemData.SetODE2Coordinates_t(qd0.tolist(), configuration=exu.ConfigurationType.Initial)
    sim = _simulation_settings(settings, t0, t_end, steps, initial_accelerations)
    K = settings.steady_periods
    resp = model.beam(case.response.beam if case.response is not None else model.beams[-1].name)
    tip_node = resp.nodes[-1]
    s_tip = model.sensors[(tip_node, "disp")]
    s_base = model.sensors[(model.base_nodes[0], "disp")]
    state = {"step": 0, "ended": "max_time", "measure": None, "bad": None}
    bar = None
    if progress:
        bar = tqdm(total=round(t_end - t0, 6), unit="s", desc=f"FE Omega={motion.omega:g} w0={motion.w0:g}",
                   leave=False)
    signals = _load_signals(motion)
    timed = [(ld, np.asarray(vec).tolist(), signals[kind])             # Python floats or complex
             for ld, vec, kind in model.timed_loads]

    force = model.timed_force

    def set_loads(t):
        for ld, vec, f in timed:
            a = f(t)
            mbs.SetLoadParameter(ld, "loadVector", [(a * vec[0]).real, (a * vec[1]).real, 0.0])
        if force is not None:
            mbs.SetObjectParameter(force[0], "forceVector", force[1] * motion.ws_dot(t))

    def pre_step(mbs_, t):
        if timed or force is not None:
            set_loads(t)                    # t is the end of the step (exudyn's convention)
        state["step"] += 1
        if state["step"] % check_every == 0:
            tip = np.asarray(mbs_.GetSensorStoredData(s_tip))
            base = np.asarray(mbs_.GetSensorStoredData(s_base))
            n = min(len(tip), len(base))
            y = (tip[:n, 1:3] - base[:n, 1:3]) @ resp.normal
            if not np.all(np.isfinite(y)):
                state["bad"] = float(tip[n - 1, 0])
                return False
            m = settled(tip[:n, 0], y, motion.omega, K, settings.steady_tol)
            state["measure"] = m
            if bar is not None:
                bar.update(round(float(tip[n - 1, 0]) - bar.n - t0, 6))
            if m.converged:
                state["ended"] = "converged"
                return False
        return True

    # the loads at t0 enter exudyn's initial accelerations: without them the generalized-alpha
    # start is inconsistent and the scheme drops to first order
    set_loads(t0)
    mbs.SetPreStepUserFunction(pre_step)
    reason = "Newton did not converge"
    try:
        with exudyn_console(model.messages):       # exudyn prints to stdout: keep it out of --json output
            ok = mbs.SolveDynamic(sim, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    except exu.ExudynError as exc:   # SolverError (Newton failed), or an error raised in a user function
        ok = False
        text = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        reason = f"Newton did not converge (exudyn: {text})"
    finally:
        if bar is not None:
            bar.close()
    return model, mbs, ok, reason, state


def fem_response(case: Case, omega: float, w0: float, *, initial_state: InitialState | None = None,
                 t_max: float | None = None, progress: bool = False, **overrides) -> ResponseResult:
    """Transient response of the case's FE model to ws(t) = w0 cos(Omega t), or for a force-driven
    case to its point forces at the level F = ``w0`` on a held base.

    Parameters
    ----------
    case : Case
    omega, w0 : float
        Excitation frequency (rad/s) and level: base motion amplitude (m) or force level (N).
    initial_state : InitialState, optional
        Start state (beam fields in the base frame) at its ``t0``; default: rest relative to the
        base at t0 = 0.
    t_max : float, optional
        End time of the run (absolute, s); default t0 + ``[fem] t_max``.
    progress : bool
        Show a tqdm bar of simulated time.
    **overrides
        ``[fem]`` keys (``time_step``, ``elements_per_beam``, ``base_motion``, ``steady_periods``...).

    Returns
    -------
    ResponseResult
        Channels "tip" (transverse displacement of the response point relative to the base; for
        the T-beam the horizontal displacement of the free end of beam 2 minus ws), "tip_vel",
        "junction_v" (vertical displacement of the junction), "beam3_tip" (horizontal displacement
        of the free end of beam 3 relative to the base) and "ws"; steady-state metrics over the
        last ``steady_periods`` periods; ``ended`` "converged" or "max_time"; ``info`` with the
        mesh, the step and the extrapolated steady state.

    Raises
    ------
    FemSolveError
        If Newton fails to converge or the state becomes non-finite.
    """
    settings = resolve_settings(case, overrides)
    if settings.element == "corotational":           # its own compiled model (fem.corotational)
        try:
            return corotational_response(case, settings, omega, w0, initial_state=initial_state, t_max=t_max)
        except CorotationalSolveError as exc:
            raise FemSolveError(str(exc)) from None

    motion = BaseMotion(w0=float(w0), omega=float(omega))
    T = motion.period
    t0, t_end, steps, h = time_grid(settings, initial_state, t_max)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    forced = case.force_driven
    base_motion = None if forced else settings.base_motion
    K = settings.steady_periods
    check_every = max(1, int(round(K * T / h)))
    model, mbs, ok, reason, state = _solve(case, settings, motion, initial_state, t0, t_end, steps, check_every,
                                           base_motion, forced, progress, True)
    t_reached = float(mbs.systemData.GetTime(exu.ConfigurationType.Current))
    zero_start = (not ok and state["ended"] != "converged" and initial_state is not None
                  and t_reached - t0 < START_STEPS * h)
    if zero_start:
        # exudyn's initial accelerations of a state mapped from a reduced model carry the FE's stiff
        # (axial, slope) modes, which the mapping excites slightly, at their full size; at a
        # junction slope of a large orbit (the L-frame's at 90 mm) that is ~1e8 1/s^2 and Newton
        # fails within the first steps. Zero accelerations instead: the slow part missing is a
        # velocity kick of (1 - gamma) h Omega^2 A (about 1e-3 of the orbit's velocity), which the
        # run then settles out like any other start error
        model, mbs, ok, reason, state = _solve(case, settings, motion, initial_state, t0, t_end, steps, check_every,
                                               base_motion, forced, progress, False)
    t_reached = float(mbs.systemData.GetTime(exu.ConfigurationType.Current))
    messages = model.messages
    t, ch = _channels(model, motion)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    if state["bad"] is not None or not all(np.all(np.isfinite(v)) for v in ch.values()):
        bad_t = state["bad"] if state["bad"] is not None else float(t[-1])
        raise FemSolveError(f"FE transient (Omega={omega:g}, w0={w0:g}): non-finite state by t = {bad_t:.4f} s "
                            f"(step {int(round((bad_t - t0) / h))}, h = {h:.3g} s); reduce fem.time_step or "
                            "refine fem.elements_per_beam")
    if not ok and state["ended"] != "converged":
        t_fail = max(t_reached, float(t[-1]) if len(t) else t0)
        raise FemSolveError(f"FE transient (Omega={omega:g}, w0={w0:g}): {reason} in the step from t = {t_fail:.4f} s "
                            f"(step {int(round((t_fail - t0) / h)) + 1} of {steps}, h = {h:.3g} s); reduce "
                            f"fem.time_step, raise fem.newton_max_iterations ({settings.newton_max_iterations}) "
                            f"or loosen fem.newton_tolerance ({settings.newton_tolerance:g})")
    ss = steady_state(t, ch["tip"], motion.omega, K)
    hm = harmonics(t, ch["tip"], motion.omega, K)
    if state["ended"] == "converged":
        # the run stopped on the check in pre_step: report that measure (one more stored
        # sample can shift the whole-period windows of a re-evaluation)
        final, ended = state["measure"], "converged"
    else:
        final = settled(t, ch["tip"], motion.omega, K, settings.steady_tol)
        ended = "converged" if final.converged else "max_time"
    sim_time = float(t[-1] - t[0])
    held = "held (point forces)" if forced else settings.base_motion
    info = {**model.info(), "time_step": h, "spectral_radius": settings.spectral_radius,
            "base_motion": held, "newton": {"residual": settings.newton_residual,
                                            "tolerance": settings.newton_tolerance},
            "t0": t0, "start": "initial_state" if initial_state is not None else "rest",
            # zero: exudyn's accelerations of the start made Newton fail in its first steps
            "initial_accelerations": "zero" if zero_start else "equations of motion",
            "wall_per_sim_second": wall / sim_time if sim_time > 0 else float("nan"),
            # CPU time of this process: on a shared machine wall time also counts other jobs
            "cpu_time": cpu, "cpu_per_sim_second": cpu / sim_time if sim_time > 0 else float("nan"),
            "steady": final.to_dict(), "solver_messages": messages}
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model=f"fem-{model.element}",
                      settings={"omega": float(omega), "w0": float(w0), "element": model.element,
                                "elements_per_beam": list(element_counts(case, settings)),
                                "axial_stiffness_factor": settings.axial_stiffness_factor,
                                "damping_matrix": settings.damping_matrix, "time_step": h, "spectral_radius": settings.spectral_radius,
                                "base_motion": held, "newton_residual": settings.newton_residual,
                                "newton_tolerance": settings.newton_tolerance, "steady_periods": K,
                                "steady_tol": settings.steady_tol, "t0": t0, "t_end": float(t[-1]),
                                "start": info["start"]})
    return ResponseResult(omega=float(omega), w0=float(w0), t=t, channels=ch, amplitude=ss.amplitude, mean=ss.mean,
                          change=ss.change, periods=K, ended=ended, provenance=prov, harmonics=hm, wall_time=wall,
                          sim_time=sim_time, info=info)
