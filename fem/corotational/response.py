"""The base-excited nonlinear transient of the corotational model (the counterpart of
:func:`fem.transient.fem_response`, same :class:`validate.results.ResponseResult`).

ws(t) = w0 cos(Omega t) along the case's ``[excitation] along`` beam. The model is integrated in
the frame translating with the base (:mod:`.dynamics`), which for the constant mass matrix is
the inertial-frame problem with the clamp moving by ws(t) exactly; ``[fem] base_motion``
("prescribed" / "inertial", two ways of the exudyn models) therefore names the same equations
here. Channels are relative to the base by construction.

The compiled integrator runs ``steady_periods`` excitation periods per call; between calls the
steady-state test :func:`validate.signals.settled` decides whether to stop (Python once per
``steady_periods`` periods, never per step). Results are reproducible to the last digit: fixed
step, fixed Newton sequence, no threads.
"""
from __future__ import annotations

import time

import numpy as np

from validate.case import Case, tee_roles
from validate.results import InitialState, Provenance, ResponseResult
from validate.signals import BaseMotion, harmonics, settled, steady_state

from ..mesh import time_grid
from .dynamics import Integrator
from .fields import coordinates_from_state
from .model import CorotationalModel, build_corotational


class CorotationalSolveError(RuntimeError):
    """Newton did not converge or the state became non-finite."""


def probes(model: CorotationalModel) -> tuple[np.ndarray, dict]:
    """Free coordinates to record (x, y of the response tip, the junction, beam 3's tip) and
    how each channel reads them: name -> (column of x, column of y, unit vector)."""
    case = model.case
    resp = model.beam(case.response.beam if case.response is not None else model.beams[-1].name)
    dofs, channels = [], {}

    def add(name, node, direction):
        cols = []
        for j in (0, 1):
            dofs.append(int(model.mesh.dof[node, j]))
            cols.append(len(dofs) - 1)
        channels[name] = (cols[0], cols[1], np.asarray(direction, float))

    add("tip", resp.nodes[-1], resp.normal)
    try:
        roles = tee_roles(case)
    except Exception:                   # other trees: only the response point
        roles = None
    if roles is not None:
        trunk, up = model.beams[roles.trunk], model.beams[roles.up]
        add("junction_v", trunk.nodes[-1], trunk.normal)
        add("beam3_tip", up.nodes[-1], trunk.axis)
    return np.array(dofs, dtype=np.int64), channels


def corotational_response(case: Case, settings, omega: float, w0: float, *,
                          initial_state: InitialState | None = None, t_max: float | None = None) -> ResponseResult:
    """Transient of the case's corotational model under ws(t) = w0 cos(Omega t).

    Parameters and the returned channels as :func:`fem.transient.fem_response` ("tip",
    "tip_vel", "junction_v", "beam3_tip" for a T, "ws"); the run stops when the steady state of
    "tip" has settled (``[fem] steady_periods``, ``steady_tol``) or at ``t_max``.

    Raises
    ------
    CorotationalSolveError
        If Newton fails in a step or the state becomes non-finite.
    """
    motion = BaseMotion(w0=float(w0), omega=float(omega))
    T = motion.period
    t0, t_end, steps, h = time_grid(settings, initial_state, t_max)
    # CPU time of this thread: the model is single-threaded, while idle BLAS worker threads left
    # spinning by an earlier scipy call (e.g. a modal analysis) would inflate the process's clock
    wall0, cpu0 = time.perf_counter(), time.thread_time()
    model = build_corotational(case, settings)
    probe_dofs, chan = probes(model)
    run = Integrator(model.mesh, model.asm, h, settings.spectral_radius, settings.newton_tolerance,
                     settings.newton_max_iterations, steps, probe_dofs, motion=motion, along=model.along,
                     forces=model.forces)
    if initial_state is not None:
        q0, v0 = coordinates_from_state(model, initial_state)
    else:
        q0, v0 = np.zeros(model.mesh.n), np.zeros(model.mesh.n)
    run.start(q0, v0, t0)
    K = settings.steady_periods
    chunk = max(1, int(round(K * T / h)))
    done, ended, measure = 0, "max_time", None

    def tip(rows):
        cx, cy, n = chan["tip"]
        return run.pq[:rows, cx] * n[0] + run.pq[:rows, cy] * n[1]

    while done < steps:
        todo = min(chunk, steps - done)
        k = run.advance(todo)
        done += k
        if k < todo or not np.all(np.isfinite(run.q)):
            t_fail = t0 + done * h
            raise CorotationalSolveError(
                f"corotational FE transient (Omega={omega:g}, w0={w0:g}): Newton did not converge in the step "
                f"from t = {t_fail:.4f} s (step {done + 1} of {steps}, h = {h:.3g} s); reduce fem.time_step, raise "
                f"fem.newton_max_iterations ({settings.newton_max_iterations}) or loosen fem.newton_tolerance "
                f"({settings.newton_tolerance:g})")
        measure = settled(run.t[:run.rows], tip(run.rows), motion.omega, K, settings.steady_tol)
        if measure.converged:
            ended = "converged"
            break
    rows = run.rows
    t = run.t[:rows].copy()
    ch = {}
    for name, (cx, cy, n) in chan.items():
        ch[name] = run.pq[:rows, cx] * n[0] + run.pq[:rows, cy] * n[1]
        if name == "tip":
            ch["tip_vel"] = run.pv[:rows, cx] * n[0] + run.pv[:rows, cy] * n[1]
    ch["ws"] = motion.ws(t)
    wall, cpu = time.perf_counter() - wall0, time.thread_time() - cpu0
    ss = steady_state(t, ch["tip"], motion.omega, K)
    hm = harmonics(t, ch["tip"], motion.omega, K)
    sim_time = float(t[-1] - t[0])
    info = {**model.info(), "time_step": h, "spectral_radius": settings.spectral_radius,
            "base_motion": settings.base_motion,
            "newton": {"residual": "increment", "tolerance": settings.newton_tolerance,
                       "iterations": int(run.stats[1]), "iterations_per_step": float(run.stats[1] / max(run.stats[0], 1))},
            "t0": t0, "start": "initial_state" if initial_state is not None else "rest",
            "wall_per_sim_second": wall / sim_time if sim_time > 0 else float("nan"),
            "cpu_time": cpu, "cpu_clock": "thread",
            "cpu_per_sim_second": cpu / sim_time if sim_time > 0 else float("nan"),
            "steady": measure.to_dict(), "solver_messages": []}
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model="fem-corotational",
                      settings={"omega": float(omega), "w0": float(w0), "element": "corotational",
                                "elements_per_beam": list(model.counts),
                                "axial_stiffness_factor": settings.axial_stiffness_factor,
                                "damping_matrix": "consistent", "time_step": h,
                                "spectral_radius": settings.spectral_radius, "base_motion": settings.base_motion,
                                "newton_residual": "increment", "newton_tolerance": settings.newton_tolerance,
                                "steady_periods": K, "steady_tol": settings.steady_tol, "t0": t0,
                                "t_end": float(t[-1]), "start": info["start"]})
    return ResponseResult(omega=float(omega), w0=float(w0), t=t, channels=ch, amplitude=ss.amplitude, mean=ss.mean,
                          change=ss.change, periods=K, ended=ended, provenance=prov, harmonics=hm, wall_time=wall,
                          sim_time=sim_time, info=info)
