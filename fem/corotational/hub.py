"""The slewing beam on a DC-motor-driven hub with corotational elements, and its integrator.

The same system as :mod:`fem.slewing` (exudyn's Beam2D), here with the planar corotational
Euler-Bernoulli element of :mod:`.element` and a compiled generalized-alpha integrator of its own.

Model
-----
- Beam: ``n`` equal corotational elements (shallow-arch local strain, EA and EI of the case)
  along +x from the hub node. The root node sits on the slewing axis (``[hub] radius = 0``): its
  x and y are held and its rotation coordinate *is* the hub angle theta, so the root section
  turns with the hub (an exact clamp).
- Inertia (:func:`hub_element_mass`): the constant mass of the linearly interpolated centreline
  and cross-section rotation, rho l0 / 6 [[2, 1], [1, 2]] (x) diag(A, A, I) per element, i.e.
  T = 1/2 int (rho A |x_dot|^2 + rho I theta_dot^2) ds of the piecewise linear position and
  rotation fields. Because the translational block acts on the *global* x and y alike (an
  isotropic 2 x 2 block), T is invariant under rigid rotations of any size: a rigidly turning
  straight beam has exactly the kinetic energy 1/2 (rho A L^3 / 3 + rho I L) theta_dot^2. No
  centrifugal or Coriolis vectors are lost, since the inertia is exact for the interpolated
  field; what is neglected is the cubic (Hermite) part of the deflection's velocity inside an
  element: the transverse mass is that of a piecewise linear field, an O(h^2) error in the
  frequencies (measured: tests/test_slewing_corotational.py, clamped-free omega1 -0.11 % /
  -0.028 % / -0.0071 % at 8 / 16 / 32 elements on 0.3 m: order 2.0). This replaces the element's
  constant Hermite mass of :mod:`.element`, which is exact only for translations: its transverse
  block couples the nodal rotations to the translations along the element's *reference* normal,
  wrong once the beam has turned by a large angle with the hub.
- Hub: the point inertia J = I_shaft + Ng^2 I_motor (:func:`validate.motor.drive_from_case`) on
  the root rotation.
- Ideal drive: theta(t) of the motor alone (:class:`validate.motor.MotorAlone`, exact) prescribed
  on the root rotation as a time-dependent Dirichlet condition: its q, v, a at every step are the
  motor's, its row and column of the Newton matrix become the identity (an exact elimination, no
  penalty). The root moment is the reaction, beam on hub, M_root = -(M a + f_int)_theta.
- Nonideal drive: as in :mod:`fem.slewing`, an electric-charge coordinate Q with i = Q',
  mass L, damping R and the non-symmetric coupling

        L i' + R i + Kb Ng theta' = U(t),   J theta'' + Ng^2 Cm theta' - Ng Kt i = M_root,

  M_root = -(M_beam a + f_int)_theta the moment of the beam on the hub. Q is integrated with the
  same generalized-alpha scheme as the beam (:func:`integrate_hub`: Arnold & Bruls 2007, the
  equations held at t_{n+1}, so that the rotating beam's chords are not shortened by blending
  two configurations). The coupling
  touches only the theta row and column, so the Newton matrix is the banded symmetric beam block
  A (with cm J + cd Ng^2 Cm on theta) bordered by one row and column; each iteration solves it
  exactly by the Schur complement: with y = A^-1 e_theta and z = A^-1 r,

        dQ = (r_Q - S_Qt z_t) / (S_QQ - S_Qt S_tQ y_t),   dq = z - S_tQ dQ y

  (one banded L D L^T and two back-substitutions per iteration: the exact Jacobian).
- Damping: none in the beam, as in :mod:`fem.slewing` (the slewing cases have mu = 0, enforced
  by the case reader); the dissipation is the armature resistance and the motor friction.

Outputs are the channels of :func:`fem.slewing_channels.slewing_channels` (the same projection and
energies as the Beam2D run); the beam's kinetic energy is 1/2 v^T M_beam v and its strain energy
the elements' (exact for the discrete model, no quadrature).
"""
from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np
import scipy.linalg as sl
from numba import njit

from validate.case import Case, CaseError, SlewingRun
from validate.motor import MotorAlone, VoltageProfile, drive_from_case
from validate.results import Provenance, SlewingResponse

from .. import FemSolveError
from ..slewing_channels import NEWTON_MAX_ITERATIONS, settings_from_case, slewing_channels
from .assembly import (assemble_constant, assemble_internal, band_ldl, band_matvec, band_solve, band_to_dense,
                       strain_energy)
from .dynamics import alpha_parameters, scaled_max
from .mesh import Mesh, MeshBuilder

MASS = "linear centreline and rotation, rho l/6 [[2,1],[1,2]] x diag(A, A, I) (rotation invariant)"


# --------------------------------------------------------------------------- the model


def hub_element_mass(l0: float, rhoA: float, rhoI: float) -> np.ndarray:
    """Element mass (6, 6) on (x1, y1, theta1, x2, y2, theta2) of the linearly interpolated
    centreline and section rotation: rho l0 / 6 [[2, 1], [1, 2]] (x) diag(A, A, I). Isotropic in
    x, y, hence the same in every orientation (exact under rigid rotation)."""
    c = np.array([[2.0, 1.0], [1.0, 2.0]]) * l0 / 6.0
    return np.kron(c, np.diag([rhoA, rhoA, rhoI]))


def hub_beam_mesh(case: Case, elements: int) -> tuple[Mesh, int, np.ndarray]:
    """The case's beam as ``elements`` corotational elements along +x from the hub node (its x,
    y held). Returns (mesh, free index of the hub rotation theta, banded beam mass Mb)."""
    if case.hub.radius != 0.0:
        raise CaseError(f"{case.path}: hub.radius: found {case.hub.radius!r}; expected 0 for the corotational "
                        "FE model (the beam root sits on the slewing axis; an offset root is not built yet)")
    beam = case.beams[0]
    mb = MeshBuilder()
    part = mb.add_beam(beam.name, (0.0, 0.0), 0.0, beam.length, int(elements), EA=beam.EA, EI=beam.EI,
                       rhoA=beam.rhoA)
    mb.pin(part.nodes[0])
    mesh = mb.finish()
    kth = int(mesh.dof[part.nodes[0], 2])
    rhoI = beam.material.density * beam.section.I
    Me = np.stack([hub_element_mass(mesh.ref[e, 0], beam.rhoA, rhoI) for e in range(mesh.ne)])
    Mb = np.zeros((mesh.n, mesh.band + 1))
    assemble_constant(Me, mesh.edof, Mb)
    return mesh, kth, Mb


# --------------------------------------------------------------------------- compiled kernels


@njit(cache=True)
def _residual(q1, v1, x1, m1, Mb, ref, prop, edof, kth, ideal, hub, u, f, r):
    """Residuals of the equations of motion at t_{n+1}: r (beam, n) and the motor's r_Q
    (returned); f gets f_int(q_{n+1})."""
    n = q1.shape[0]
    Kdummy = np.empty((1, 1))
    assemble_internal(q1, ref, prop, edof, f, Kdummy, 0.0, False)
    band_matvec(Mb, x1, r)
    for i in range(n):
        r[i] = -r[i] - f[i]
    if ideal:
        r[kth] = 0.0
        return 0.0
    Cf, NgKt, NgKb, Lm, Rm = hub[1], hub[2], hub[3], hub[4], hub[5]
    # J theta'' is inside Mb; friction and motor torque on the theta row; m1 = (Q, i, i', a_Q)
    r[kth] += -Cf * v1[kth] + NgKt * m1[1]
    return u - Lm * m1[2] - Rm * m1[1] - NgKb * v1[kth]


@njit(cache=True)
def _bordered_solve(Lf, prof, r, rQ, y, kth, ideal, sTQ, sQT, sQQ):
    """Solve the bordered system [[A, sTQ e_t], [sQT e_t^T, sQQ]] (dq, dQ) = (r, rQ) in place (r
    becomes dq) with A = L D L^T and y = A^-1 e_t; returns dQ."""
    band_solve(Lf, r, prof)
    if ideal:
        return 0.0
    dQ = (rQ - sQT * r[kth]) / (sQQ - sQT * sTQ * y[kth])
    for i in range(r.shape[0]):
        r[i] -= sTQ * dQ * y[i]
    return dQ


@njit(cache=True)
def integrate_hub(q, v, x, a, m, h, nsteps, Mb, ref, prop, edof, kth, ideal, hub, presc, u1, params,
                  scale, scale_q, tol, max_iter, out_q, out_v, out_a, out_m, stats):
    """Advance the hub-beam state by ``nsteps`` steps of h, in place: q, v, x (the acceleration)
    and a (the acceleration-like variable of the scheme) of the beam, m = (Q, i, i', a_Q) of the
    motor.

    Generalized-alpha in the form of Arnold & Bruls (2007, Multibody Syst. Dyn. 18:185-202,
    eqs. 8-9): the equations of motion hold at t_{n+1},

        M x_{n+1} + D v_{n+1} + f_int(q_{n+1}) = F(t_{n+1}),
        (1 - am) a_{n+1} + am a_n = (1 - af) x_{n+1} + af x_n,
        q_{n+1} = q_n + h v_n + h^2 ((1/2 - beta) a_n + beta a_{n+1}),
        v_{n+1} = v_n + h ((1 - gamma) a_n + gamma a_{n+1}),

    with the (am, af, gamma, beta) of Chung & Hulbert (identical to their scheme on linear
    systems: second order, the same spectral radius). Not the Chung-Hulbert form
    f_int(q_{n+1-af}) of :mod:`.dynamics`: the blend (1 - af) q_{n+1} + af q_n of a beam turning
    by dtheta per step shortens every chord by ~dtheta^2 / 8 (1.1e-4 at 30 rad/s and h = 1 ms,
    ten times the centrifugal strain), a spurious axial strain this form does not have. Newton
    on q_{n+1} with the exact Jacobian S = cm M + cd D + K_t(q_{n+1}), cm = (1 - am) / ((1 - af)
    beta h^2), cd = gamma / (beta h), bordered by the motor's row and column (module docstring).

    Parameters
    ----------
    Mb : (n, b + 1) banded mass (beam, plus J on theta for the nonideal drive).
    kth : free index of the hub rotation theta; ideal : prescribed theta (True) or the motor.
    hub : (6,) J, Ng^2 Cm, Ng Kt, Ng Kb, L, R.
    presc : (nsteps + 1, 3) theta, theta', theta'' of the motor alone at the step times (ideal).
    u1 : (nsteps + 1,) U at the step times.
    params : alpha_m, alpha_f, gamma, beta; scale : Newton scale per coordinate, scale_q of Q.
    out_q, out_v, out_a : (nsteps + 1, n) q, v, x after each step (row 0 is the start);
    out_m : (nsteps + 1, 3) Q, i, i'.

    Returns the steps completed (fewer if Newton failed; the failed step is not applied).
    """
    am, af, gamma, beta = params[0], params[1], params[2], params[3]
    n = q.shape[0]
    b = Mb.shape[1] - 1
    ca = 1.0 / (beta * h * h)                        # d a_{n+1} / d q_{n+1}
    cx = (1.0 - am) / (1.0 - af) * ca                # d x_{n+1} / d q_{n+1}
    cv = gamma / (beta * h)                          # d v_{n+1} / d q_{n+1}
    Cf, NgKt, NgKb, Lm, Rm = hub[1], hub[2], hub[3], hub[4], hub[5]
    sTQ = -NgKt * cv            # d(-r_theta)/dQ through i = Q'
    sQT = NgKb * cv             # d(-r_Q)/d theta through theta'
    sQQ = cx * Lm + cv * Rm
    q1 = np.empty(n)
    v1 = np.empty(n)
    x1 = np.empty(n)
    a1 = np.empty(n)
    f = np.empty(n)
    r = np.empty(n)
    y = np.empty(n)
    m1 = np.empty(4)
    S = np.empty((n, b + 1))
    Lf = np.empty((n, b + 1))
    prof = np.empty(n, dtype=np.int64)
    S0 = cx * Mb
    if not ideal:
        S0[kth, b] += cv * Cf
    for step in range(nsteps):
        # predictor: the acceleration kept, the acceleration-like variable and q, v from it
        for i in range(n):
            x1[i] = x[i]
            a1[i] = ((1.0 - af) * x[i] + af * x[i] - am * a[i]) / (1.0 - am)
            q1[i] = q[i] + h * v[i] + h * h * ((0.5 - beta) * a[i] + beta * a1[i])
            v1[i] = v[i] + h * ((1.0 - gamma) * a[i] + gamma * a1[i])
        m1[2] = m[2]
        m1[3] = (m[2] - am * m[3]) / (1.0 - am)
        m1[0] = m[0] + h * m[1] + h * h * ((0.5 - beta) * m[3] + beta * m1[3])
        m1[1] = m[1] + h * ((1.0 - gamma) * m[3] + gamma * m1[3])
        if ideal:
            q1[kth], v1[kth], x1[kth] = presc[step + 1, 0], presc[step + 1, 1], presc[step + 1, 2]
        u = u1[step + 1]
        ok = False
        prev = np.inf
        for it in range(max_iter):
            S[:, :] = S0
            assemble_internal(q1, ref, prop, edof, f, S, 1.0, True)
            rQ = _residual(q1, v1, x1, m1, Mb, ref, prop, edof, kth, ideal, hub, u, f, r)
            if ideal:
                # exact Dirichlet elimination: theta's row and column become the identity
                for j in range(max(0, kth - b), kth):
                    S[kth, b + j - kth] = 0.0
                for i in range(kth + 1, min(n, kth + b + 1)):
                    S[i, b + kth - i] = 0.0
                S[kth, b] = 1.0
            if not band_ldl(S, Lf, prof):
                break
            if not ideal:
                for i in range(n):
                    y[i] = 0.0
                y[kth] = 1.0
                band_solve(Lf, y, prof)
            dQ = _bordered_solve(Lf, prof, r, rQ, y, kth, ideal, sTQ, sQT, sQQ)
            stats[1] += 1
            first = abs(dQ) / scale_q
            for i in range(n):
                dq = r[i]
                q1[i] += dq
                a1[i] += ca * dq
                x1[i] += cx * dq
                v1[i] += cv * dq
                e = abs(dq) / scale[i]
                if not e <= first:
                    first = e
            m1[0] += dQ
            m1[3] += ca * dQ
            m1[2] += cx * dQ
            m1[1] += cv * dQ
            if not math.isfinite(first):
                break
            if first <= tol:
                ok = True
                break
            # the next increment from this factorization (as fem.corotational.dynamics.integrate)
            rQ = _residual(q1, v1, x1, m1, Mb, ref, prop, edof, kth, ideal, hub, u, f, r)
            dQ = _bordered_solve(Lf, prof, r, rQ, y, kth, ideal, sTQ, sQT, sQQ)
            nxt = scaled_max(r, scale, abs(dQ) / scale_q)
            if not math.isfinite(nxt):
                break
            if nxt <= tol or (nxt <= 1e3 * tol and nxt >= prev):
                ok = True
                break
            prev = nxt
        if not ok:
            return step
        for i in range(n):
            q[i] = q1[i]
            v[i] = v1[i]
            x[i] = x1[i]
            a[i] = a1[i]
        for k in range(4):
            m[k] = m1[k]
        for i in range(n):
            out_q[step + 1, i] = q[i]
            out_v[step + 1, i] = v[i]
            out_a[step + 1, i] = x[i]
        out_m[step + 1, 0], out_m[step + 1, 1], out_m[step + 1, 2] = m[0], m[1], m[2]
        stats[0] += 1
    return nsteps


@njit(cache=True)
def hub_outputs(Q, V, A, Mbeam, ref, prop, edof, kth, out):
    """Per recorded state: out[:, 0] strain energy, out[:, 1] beam kinetic energy 1/2 v^T M v,
    out[:, 2] moment of the beam on the hub -(M a + f_int)_theta."""
    n = Q.shape[1]
    f = np.empty(n)
    w = np.empty(n)
    Kdummy = np.empty((1, 1))
    for k in range(Q.shape[0]):
        q = Q[k].copy()
        assemble_internal(q, ref, prop, edof, f, Kdummy, 0.0, False)
        band_matvec(Mbeam, V[k].copy(), w)
        out[k, 1] = 0.5 * np.dot(V[k], w)
        band_matvec(Mbeam, A[k].copy(), w)
        out[k, 2] = -(w[kth] + f[kth])
        out[k, 0] = strain_energy(q, ref, prop, edof)


# --------------------------------------------------------------------------- runs


def _hub_constants(dr) -> np.ndarray:
    mo, ng = dr.motor, dr.gear_ratio
    return np.array([dr.J, dr.friction, ng * mo.torque_constant, ng * mo.back_emf_constant, mo.inductance,
                     mo.resistance])


def _scales(mesh: Mesh, length: float) -> np.ndarray:
    """Newton scale: translations by the beam length, rotations by 1 rad (as :mod:`.dynamics`)."""
    rot = np.zeros(mesh.n, dtype=bool)
    rot[mesh.dof[:, 2][mesh.dof[:, 2] >= 0]] = True
    return np.where(rot, 1.0, length)


def simulate_hub_beam(mesh: Mesh, kth: int, Mbeam: np.ndarray, hub: np.ndarray, *, ideal: bool, h: float,
                      steps: int, rho_inf: float, tol: float, presc: np.ndarray | None = None,
                      u1: np.ndarray | None = None, q0=None, v0=None, length: float = 1.0,
                      max_iter: int = NEWTON_MAX_ITERATIONS) -> dict:
    """Integrate the hub-beam model from (q0, v0) (default rest) for ``steps`` steps of h.

    ``hub`` = (J, Ng^2 Cm, Ng Kt, Ng Kb, L, R) (:func:`_hub_constants`); ``presc`` (steps + 1, 3)
    the prescribed theta, theta', theta'' (ideal), ``u1`` (steps + 1,) U at the step times
    (nonideal; default 0). Returns the states after every step (q, v, a: (steps + 1, n); motor:
    (steps + 1, 3) Q, i, i'), the per-state outputs (strain, kinetic, root moment), the Newton
    statistics and ``done`` (steps completed).
    """
    n, b = mesh.n, mesh.band
    params = np.array(alpha_parameters(rho_inf))
    Mb = Mbeam.copy()
    if not ideal:
        Mb[kth, b] += hub[0]
    q = np.zeros(n) if q0 is None else np.array(q0, float)
    v = np.zeros(n) if v0 is None else np.array(v0, float)
    presc = np.zeros((steps + 1, 3)) if presc is None else np.ascontiguousarray(presc, float)
    u1 = np.zeros(steps + 1) if u1 is None else np.ascontiguousarray(u1, float)
    if ideal:
        q[kth], v[kth] = presc[0, 0], presc[0, 1]
    # consistent start: M a0 = -f_int(q0) (+ the hub and motor terms); the motor starts at rest
    f = np.zeros(n)
    assemble_internal(q, mesh.ref, mesh.prop, mesh.edof, f, np.empty((1, 1)), 0.0, False)
    M = band_to_dense(Mb)
    rhs = -f
    m = np.zeros(4)
    if ideal:
        a = np.zeros(n)
        a[kth] = presc[0, 2]
        free = np.arange(n) != kth
        a[free] = np.linalg.solve(M[np.ix_(free, free)], rhs[free] - M[free, kth] * a[kth])
    else:
        rhs[kth] -= hub[1] * v[kth]
        a = np.linalg.solve(M, rhs)
        m[2] = m[3] = (float(u1[0]) - hub[3] * v[kth]) / hub[4] if hub[4] > 0 else 0.0
    out_q, out_v, out_a = (np.zeros((steps + 1, n)) for _ in range(3))
    out_m = np.zeros((steps + 1, 3))
    out_q[0], out_v[0], out_a[0], out_m[0] = q, v, a, m[:3]
    stats = np.zeros(2, dtype=np.int64)
    t0 = time.perf_counter()
    done = integrate_hub(q, v, a, a.copy(), m, float(h), int(steps), Mb, mesh.ref, mesh.prop, mesh.edof, int(kth),
                         bool(ideal), np.asarray(hub, float), presc, u1, params, _scales(mesh, length), 1.0,
                         float(tol), int(max_iter), out_q, out_v, out_a, out_m, stats)
    wall = time.perf_counter() - t0
    rows = done + 1
    out = np.zeros((rows, 3))
    hub_outputs(out_q[:rows], out_v[:rows], out_a[:rows], Mbeam, mesh.ref, mesh.prop, mesh.edof, int(kth), out)
    return {"q": out_q[:rows], "v": out_v[:rows], "a": out_a[:rows], "motor": out_m[:rows], "strain": out[:, 0],
            "kinetic": out[:, 1], "root_moment": out[:, 2], "done": done, "steps": int(stats[0]),
            "iterations": int(stats[1]), "wall": wall}


def run_corotational(case: Case, gear_ratio: float, drive: str, run: SlewingRun, *,
                     shapes: Callable[[int, np.ndarray], np.ndarray], elements: int | None = None,
                     step: float | None = None, modes: int | None = None) -> SlewingResponse:
    """One corotational FE slewing run; the arguments and the result as :func:`fem.slewing.run_fem`."""
    if drive not in ("ideal", "nonideal"):
        raise ValueError(f"drive {drive!r}; expected 'ideal' or 'nonideal'")
    st = settings_from_case(case, run, elements, step)
    beam = case.beams[0]
    mesh, kth, Mbeam = hub_beam_mesh(case, st.elements)
    dr = drive_from_case(case, gear_ratio)
    U = VoltageProfile(case.voltage)
    ideal = drive == "ideal"
    steps = int(round(run.t_end / st.step))
    tk = np.arange(steps + 1) * st.step
    presc = u1 = None
    if ideal:
        motor = MotorAlone(dr, U)
        ms = motor.on_grid(st.step, steps + 1)
        presc = np.stack([ms.theta, ms.theta_dot, ms.theta_ddot], axis=1)
    else:
        u1 = np.asarray(U(tk), float)
    res = simulate_hub_beam(mesh, kth, Mbeam, _hub_constants(dr), ideal=ideal, h=st.step, steps=steps,
                            rho_inf=st.spectral_radius, tol=st.newton_tolerance, presc=presc, u1=u1,
                            length=beam.length)
    if res["done"] < steps:
        raise FemSolveError(f"corotational FE slewing run {drive} Ng={gear_ratio:g} failed at step {res['done']} "
                            "(Newton did not converge); try a smaller [slewing.<profile>] fem_step")
    nodal = np.moveaxis(mesh.full(res["q"].T), 2, 0)                  # (m, nn, 3)
    nodes = np.array(mesh.beams[0].nodes)
    nodal = nodal[:, nodes]
    theta = res["q"][:, kth]
    thd, thdd = res["v"][:, kth], res["a"][:, kth]
    current = ms.current if ideal else res["motor"][:, 1]
    n_modes = max(2, modes or run.rom_modes)
    ch, slope = slewing_channels(tk, theta, thd, thdd, current, res["root_moment"], nodal, mesh.beams[0].s,
                                 res["kinetic"], res["strain"], dr, U, shapes, n_modes, beam.length)
    every = int(round(run.output_step / st.step))
    ch = {k: np.asarray(val)[::every] for k, val in ch.items()}
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model="fem",
                      settings={"drive": drive, "gear_ratio": gear_ratio, "t_end": run.t_end,
                                "output_step": run.output_step, **st.as_dict(), "element": "corotational"})
    return SlewingResponse(model="fem", drive=drive, gear_ratio=float(gear_ratio), t=tk[::every], channels=ch,
                           provenance=prov, wall_time=res["wall"],
                           info={"elements": st.elements, "step": st.step, "J": dr.J, "max_slope": slope,
                                 "element": "corotational", "mass": MASS, "coordinates": int(mesh.n) + (0 if ideal else 1),
                                 "half_bandwidth": int(mesh.band), "newton_iterations": res["iterations"]})


def hub_beam_frequencies_corotational(case: Case, gear_ratio: float, elements: int | None = None, n: int = 4,
                                      hub_inertia: float | None = None) -> np.ndarray:
    """Natural frequencies (rad/s) of the corotational beam on a free hub of inertia J at rest
    (motor circuit open, no friction), the rigid rotation dropped: the tangent K_t(0) and the
    mass of :func:`hub_element_mass` plus J on theta, as :func:`fem.slewing.hub_beam_frequencies`.
    ``hub_inertia`` overrides J (0: hinged-free, large: clamped-free)."""
    J = drive_from_case(case, gear_ratio).J if hub_inertia is None else float(hub_inertia)
    mesh, kth, Mbeam = hub_beam_mesh(case, elements or case.slewing.full.fem_elements)
    f = np.zeros(mesh.n)
    Kb = np.zeros((mesh.n, mesh.band + 1))
    assemble_internal(np.zeros(mesh.n), mesh.ref, mesh.prop, mesh.edof, f, Kb, 1.0, True)
    K, M = band_to_dense(Kb), band_to_dense(Mbeam)
    M[kth, kth] += J
    # the rigid rotation makes K singular: shift, K_s = K + s M, and solve M phi = mu K_s phi for
    # the largest mu = 1 / (w^2 + s), diagonally scaled (as .modal.solve_modes): the tiny rotary
    # inertias of the free nodal rotations leave M ill-conditioned, K_s is not
    s = 1.0
    Ks = K + s * M
    d = 1.0 / np.sqrt(np.diag(Ks))
    mu = sl.eigh(d[:, None] * M * d[None, :], d[:, None] * Ks * d[None, :], eigvals_only=True,
                 subset_by_index=[mesh.n - n - 1, mesh.n - 1])
    w2 = np.sort(1.0 / mu - s)
    return np.sqrt(np.clip(w2, 0.0, None))[1:n + 1]
