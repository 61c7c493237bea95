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
  on the root rotation as a time-dependent Dirichlet condition (drive
  :data:`.dynamics.PRESCRIBED`): its q, v, a at every step are the motor's, its row and column of
  the Newton matrix become the identity (an exact elimination, no penalty). The root moment is
  the reaction, beam on hub, M_root = -(M a + f_int)_theta.
- Nonideal drive: as in :mod:`fem.slewing`, an electric-charge coordinate Q with i = Q',
  mass L, damping R and the non-symmetric coupling

        L i' + R i + Kb Ng theta' = U(t),   J theta'' + Ng^2 Cm theta' - Ng Kt i = M_root,

  M_root = -(M_beam a + f_int)_theta the moment of the beam on the hub. Q is integrated with the
  same generalized-alpha scheme as the beam, the tree's (:func:`.dynamics.integrate`, drive
  :data:`.dynamics.MOTOR`: the equations held at t_{n+1}, so that the rotating beam's chords are
  not shortened by blending two configurations). The coupling touches only the theta row and
  column, so the Newton matrix is the banded symmetric beam block bordered by one row and column,
  solved exactly by its Schur complement (one banded L D L^T and two back-substitutions per
  iteration: the exact Jacobian).
- Damping: none in the beam, as in :mod:`fem.slewing` (the slewing cases have mu = 0, enforced
  by the case reader); the dissipation is the armature resistance and the motor friction.

Outputs are the channels of :func:`fem.slewing_channels.slewing_channels` (the same projection and
energies as the Beam2D run); the beam's kinetic energy is 1/2 v^T M_beam v and its strain energy
the elements' (exact for the discrete model, no quadrature).
"""
from __future__ import annotations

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
from .assembly import assemble_constant, assemble_internal, band_matvec, band_to_dense, strain_energy
from .dynamics import MOTOR, PRESCRIBED, alpha_parameters, integrate, newton_scale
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


# --------------------------------------------------------------------------- outputs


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
    out_t = np.zeros(steps + 1)
    none = np.zeros((2, n))                 # no load and no beam damping: the drive moves the beam
    done = integrate(q, v, a, a.copy(), a.copy(), m, 0.0, float(h), int(steps), Mb, np.zeros_like(Mb), none, 0.0, 0.0,
                     mesh.ref, mesh.prop, mesh.edof, PRESCRIBED if ideal else MOTOR, int(kth), np.asarray(hub, float),
                     presc, u1, params, newton_scale(mesh, length), 1.0, float(tol), int(max_iter), np.arange(n),
                     out_t, out_q, out_v, out_a, out_m, 1, stats)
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
