"""The linear modal model of a tree of beams on the moving base, and its frequency response.

Linearizing (39) (or Lagrange's equations from T (11) and V (10)) about rest gives, with the
mass-normalized global modes,

    q_s'' + sum_j mu_sj q_j' + omega_s^2 q_s = -ws''(t) Gamma_s,
    mu_sj = c sum_i int_0^li phi_is phi_ij dx_i                      (Appendix B),
    Gamma_s = sum_i rho_i [(e.a_i) l_i u_is + (e.n_i) int_0^li phi_is dx_i]
              + sum_ends m_i [(e.a_i) u_is + (e.n_i) phi_is(l_i)]      (right side of (39)),

e the direction of the base motion, a_i and n_i the axis and normal of beam i, u_is its rigid
axial translation (for the T, e = a_1 and Gamma_s = rho2 int phi_2s - rho3 int phi_3s).
mu is from the distributed damping (13), which acts on the transverse velocities only (so mu
is not diagonal, and not c times the modal mass: the axial terms of (33) are absent).
The response is the transverse displacement of the free end of the structure's response beam
(the case's ``[response]``; the T's v2(l2, t)), sum_s phi_rs(l_r) q_s(t), relative to the base.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from validate.case import Case
from validate.case.topology import cos_sin_deg

from .modes import GlobalModes, modes_from_case
from .rom import PolyRom, linear_steady


def damping_matrix(modes: GlobalModes, c: float, n: int = 24, panels: int = 4) -> np.ndarray:
    """mu_sj = c sum_i int phi_is phi_ij (13), shape (N, N)."""
    mu = np.zeros((modes.n, modes.n))
    for i in range(modes.structure.nb):
        x, w = modes.quadrature(i, n, panels)
        P = modes.phi(i, x)
        mu += (P * w) @ P.T
    return c * mu


def participation(modes: GlobalModes, n: int = 24, panels: int = 4) -> np.ndarray:
    """Gamma_s (module docstring): how ws'' drives mode s, for base motion along any direction."""
    s = modes.structure
    pa, pn = s.base_projection()
    out = np.zeros(modes.n)
    for i in range(s.nb):
        u = modes.axial[:, i]
        if pn[i]:
            x, w = modes.quadrature(i, n, panels)
            out += pn[i] * s.rho[i] * (modes.phi(i, x) @ w)
        if pa[i]:
            out += pa[i] * s.rho[i] * s.l[i] * u
        if s.m_end[i]:
            out += s.m_end[i] * (pa[i] * u + pn[i] * modes.phi(i, np.array([s.l[i]]))[:, 0])
    return out


def point_forces(modes: GlobalModes, case) -> list[tuple[int, complex, float]]:
    """[(beam index, phasor a_k exp(i phase_k), direction deg)] of the case's point forces (none
    for base motion)."""
    if case is None or not case.force_driven:
        return []
    names = list(modes.structure.names)
    return [(names.index(f.beam), f.phasor, f.direction_deg) for f in case.excitation.forces]


def channels(forces) -> tuple[list, list | None]:
    """The forces split onto the two forcing channels F cos(Omega t) and F sin(Omega t):
    a cos(Omega t + phase) = a cos(phase) cos(Omega t) - a sin(phase) sin(Omega t); the second
    list is None when every force is in phase or in anti-phase (one channel)."""
    cos = [(i, w.real, d) for i, w, d in forces]
    sin = [(i, -w.imag, d) for i, w, d in forces]
    return cos, (sin if any(w for _, w, _ in sin) else None)


def force_participation(modes: GlobalModes, forces) -> np.ndarray:
    """f_s = sum_k a_k d_k . (u_is a_i + phi_is(l_i) n_i): how a unit force level drives mode s
    (the linear part of :func:`gmm.lagrange.force_tensors`)."""
    s = modes.structure
    out = np.zeros(modes.n, dtype=np.result_type(float, *(w for _, w, _ in forces)))
    for i, weight, deg in forces:
        ca, cn = cos_sin_deg(deg - float(s.theta_deg[i]))
        out += weight * (ca * modes.axial[:, i] + cn * modes.phi(i, np.array([s.l[i]]))[:, 0])
    return out


def response_tip(modes: GlobalModes, beam: int | None = None) -> np.ndarray:
    """phi_rs(l_r): transverse displacement of the response beam's free end per unit q_s
    (``beam`` defaults to the structure's response beam)."""
    r = modes.structure.response if beam is None else beam
    return modes.phi(r, np.array([modes.structure.l[r]]))[:, 0]


def slope_samples(modes: GlobalModes, points: int = 21) -> np.ndarray:
    """v_i' per unit q_j at ``points`` positions on each beam, shape (B * points, N)."""
    return np.concatenate([modes.phi(i, np.linspace(0, modes.structure.l[i], points), 1).T
                           for i in range(modes.structure.nb)])


def linear_rom(modes: GlobalModes, c: float, case=None) -> PolyRom:
    """The linear model as a :class:`gmm.rom.PolyRom` (response without the junction shift),
    driven by the case's base motion or, for a force-driven case, its point forces."""
    n = modes.n
    tip = response_tip(modes)
    forces = point_forces(modes, case)
    cos, sin = channels(forces)
    g = -force_participation(modes, cos) if forces else participation(modes)
    rom = PolyRom.linear("LINEAR", M0=np.eye(n), C=damping_matrix(modes, c), K=np.diag(modes.omega**2),
                         g=g, tip_lin=tip, slope=slope_samples(modes), omega=modes.omega,
                         drive="force" if forces else "base")
    if sin is not None:
        rom = replace(rom, g2=-force_participation(modes, sin), A2=np.zeros((n, n)))
    return rom


def frequency_response(modes: GlobalModes, c: float, Omega, w0: float, case=None) -> np.ndarray:
    """Complex amplitude V of the response point (the T's v2(l2, t)) = Re(V exp(i Omega t)) for
    ws = w0 cos(Omega t), or, for a force-driven ``case``, under its point forces at level F = w0
    (each F Re(a_k exp(i Omega t)), :func:`point_forces`).

    Solves (K - Omega^2 I + i Omega mu) Q = w0 Omega^2 Gamma, or = F f with f the
    :func:`force_participation` of the forces' complex phasors (both channels of
    :func:`linear_rom` at once), for each Omega (vectorized).
    """
    Omega = np.atleast_1d(np.asarray(Omega, dtype=float))
    forces = point_forces(modes, case)
    g = -force_participation(modes, forces) if forces else participation(modes)
    Q = linear_steady(np.diag(modes.omega**2), np.eye(modes.n), damping_matrix(modes, c), g, Omega, w0,
                      forced=bool(forces))
    return Q @ response_tip(modes)


def linear_amplitude(case: Case, Omega, w0: float, n_modes: int | None = None) -> np.ndarray:
    """|V|: steady amplitude of the response point of the linear model with the case's damping and
    excitation (base motion, or its point forces at level F = w0)."""
    modes = modes_from_case(case, n_modes)
    return np.abs(frequency_response(modes, case.damping.c, Omega, w0, case))
