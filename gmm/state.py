"""Deformation fields of a tree of beams from modal coordinates, for starting an FE run on a ROM orbit.

With v_i = sum_j phi_ij q_j (35) and inextensible beams (7), the axial displacement along each
beam is u_i(x) = u_i(0) - 1/2 int_0^x v_i'^2. The junction moves by (u1(l1), v1(l1)) in the
frame of beam 1; seen from beams 2 and 3 (axes -90 and +90 deg from beam 1) that is

    beam 2: axial u2(0) = -v1(l1), transverse v2(0) = u1(l1)
    beam 3: axial u3(0) = +v1(l1), transverse v3(0) = -u1(l1)

which is the nonlinear matching condition (22). With ``shift=True`` the transverse fields of
beams 2 and 3 include that junction shift (as the Lagrangian ROM does); the global modes alone
have phi2(0) = phi3(0) = 0.

Two kinematics of the foreshortening (``kinematics``):

- "second_order": u' = -1/2 v'^2, the expansion of (7) every ROM here is built on;
- "exact": u' = sqrt(1 - v'^2) - 1, so (1 + u')^2 + v'^2 = 1 holds exactly and the rate
  u_dot' = -v' v_dot' / sqrt(1 - v'^2) keeps it. The second-order field stretches the arc by
  ~v'^4/8: at the chen2022 resonance (slopes ~0.4 rad) an axial strain ~4e-5, i.e. ~180 N of
  EA-force and a strain rate ~0.02 1/s at the start of an FE run, an axial shock under which the
  FE's first Newton steps diverge. FE starts (:func:`initial_state`) therefore use "exact".
"""
from __future__ import annotations

import numpy as np

from validate.results import BeamState, InitialState

from .linear import channels, damping_matrix, force_participation, participation, point_forces
from .modes import GlobalModes
from .rom import linear_steady

KINEMATICS = ("exact", "second_order")


def _foreshortening(modes: GlobalModes, beam: int, q, qd, x_out, kinematics: str = "second_order"):
    """u(x) = int_0^x (u') and u_dot(x) at every x in x_out, with u' = -1/2 v'^2 (second order)
    or u' = sqrt(1 - v'^2) - 1 (exact inextensibility).

    One Gauss-Legendre rule mapped onto each [0, x] (vectorized over the output points):
    exact to round-off for the smooth products of mode slopes.
    """
    if kinematics not in KINEMATICS:
        raise ValueError(f"kinematics {kinematics!r}: expected one of {', '.join(KINEMATICS)}")
    t, w = np.polynomial.legendre.leggauss(48)
    x_out = np.asarray(x_out, float)
    nodes = 0.5 * x_out[:, None] * (t[None, :] + 1.0)            # (m, 48)
    weights = 0.5 * x_out[:, None] * w[None, :]
    d1 = modes.phi(beam, nodes.ravel(), 1)                        # (n_modes, m*48)
    s1 = (q @ d1).reshape(nodes.shape)
    s1d = (qd @ d1).reshape(nodes.shape)
    if kinematics == "second_order":
        return -0.5 * np.sum(weights * s1 * s1, axis=1), -np.sum(weights * s1 * s1d, axis=1)
    if np.abs(s1).max(initial=0.0) >= 1.0:
        raise ValueError(f"beam {beam + 1}: a slope |v'| reaches 1; no inextensible state exists "
                         "(the modal state is far outside the range of the ROM)")
    root = np.sqrt(1.0 - s1 * s1)
    return np.sum(weights * (root - 1.0), axis=1), -np.sum(weights * s1 * s1d / root, axis=1)


def beam_fields(modes: GlobalModes, q, qd, points: int = 41, shift: bool = True,
                kinematics: str = "second_order"):
    """(x, v, v_dot, u, u_dot) for each beam in the structure's order (the paper's for the T),
    at ``points`` equally spaced positions (``kinematics`` of the foreshortening: see the module
    docstring).

    Each beam's start moves with its parent's end, whose displacement (U_p(l_p), V_p(l_p)) in
    the parent's frame is turned by the junction angle alpha (22):
    U_c(0) = cos(alpha) U_p + sin(alpha) V_p, V_c(0) = -sin(alpha) U_p + cos(alpha) V_p. The
    global modes carry the linear part of V_c(0) already (phi_c(0)); ``shift=True`` adds the rest.
    """
    s = modes.structure
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    out: list = [None] * s.nb
    ends: dict[int, tuple[float, float, float, float]] = {}
    for i in range(s.nb):                           # parents first
        x = np.linspace(0.0, s.l[i], points)
        v, vd = q @ modes.phi(i, x), qd @ modes.phi(i, x)
        fs, fsd = _foreshortening(modes, i, q, qd, x, kinematics)
        p = s.parent[i]
        if p < 0:
            u0 = u0d = 0.0
        else:
            ca, sa = s.junction(i)
            Up, Upd, Vp, Vpd = ends[p]
            u0, u0d = ca * Up + sa * Vp, ca * Upd + sa * Vpd
            if shift:
                v0, v0d = -sa * Up + ca * Vp, -sa * Upd + ca * Vpd
                v, vd = v + (v0 - v[0]), vd + (v0d - vd[0])
        u, ud = u0 + fs, u0d + fsd
        out[i] = (x, v, vd, u, ud)
        ends[i] = (u[-1], ud[-1], v[-1], vd[-1])
    return out


def initial_state(modes: GlobalModes, q, qd, t0: float = 0.0, points: int = 41, shift: bool = True,
                  kinematics: str = "exact") -> InitialState:
    """The :class:`validate.results.InitialState` of the structure at modal state (q, q'), with
    exactly inextensible beams by default (an FE start without an axial shock)."""
    fields = beam_fields(modes, q, qd, points, shift, kinematics)
    beams = tuple(BeamState(beam=name, x=x, v=v, v_dot=vd, u=u, u_dot=ud)
                  for name, (x, v, vd, u, ud) in zip(modes.structure.names, fields))
    return InitialState(t0=t0, beams=beams)


def linear_orbit_state(modes: GlobalModes, c: float, Omega: float, w0: float, t0: float = 0.0,
                       points: int = 41, case=None) -> InitialState:
    """State at t0 on the steady orbit of the linear modal model (gmm.linear) for
    ws = w0 cos(Omega t), or for the point forces of a force-driven ``case`` at level w0: a start
    that spares an FE run most of its transient."""
    mu = damping_matrix(modes, c)
    forces = point_forces(modes, case)
    cos, sin = channels(forces)
    G = participation(modes) if not forces else -force_participation(modes, cos) + (
        0 if sin is None else 1j * force_participation(modes, sin))           # g - i g2
    Q = linear_steady(np.diag(modes.omega**2), np.eye(modes.n), mu, G, Omega, w0, forced=bool(forces))
    e = np.exp(1j * Omega * t0)
    q = (Q * e).real
    qd = (1j * Omega * Q * e).real
    return initial_state(modes, q, qd, t0, points, shift=True)
