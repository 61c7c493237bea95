"""The linear modal model of the T-beam on the moving base, and its frequency response.

Linearizing (39) (or Lagrange's equations from T (11) and V (10)) about rest gives, with the
mass-normalized global modes,

    q_s'' + sum_j mu_sj q_j' + omega_s^2 q_s = -ws''(t) Gamma_s,
    mu_sj = c sum_i int_0^li phi_is phi_ij dx_i                      (Appendix B),
    Gamma_s = rho2 int_0^l2 phi_2s dx2 - rho3 int_0^l3 phi_3s dx3     (right side of (39)),

mu from the distributed damping (13), which acts on the transverse velocities only (so mu is
not diagonal, and not c times the modal mass: the junction mass term of (33) is absent).
The response is v2(l2, t) = sum_s phi_2s(l2) q_s(t), relative to the moving base.
"""
from __future__ import annotations

import numpy as np

from validate.case import Case

from .modes import GlobalModes, modes_from_case
from .rom import PolyRom, linear_steady


def damping_matrix(modes: GlobalModes, c: float, n: int = 24, panels: int = 4) -> np.ndarray:
    """mu_sj = c sum_i int phi_is phi_ij (13), shape (N, N)."""
    mu = np.zeros((modes.n, modes.n))
    for i in range(3):
        x, w = modes.quadrature(i, n, panels)
        P = modes.phi(i, x)
        mu += (P * w) @ P.T
    return c * mu


def participation(modes: GlobalModes, n: int = 24, panels: int = 4) -> np.ndarray:
    """Gamma_s = rho2 int phi_2s - rho3 int phi_3s: how ws'' drives mode s."""
    s = modes.structure
    out = np.zeros(modes.n)
    for i, sign in ((1, 1.0), (2, -1.0)):
        x, w = modes.quadrature(i, n, panels)
        out += sign * s.rho[i] * (modes.phi(i, x) @ w)
    return out


def slope_samples(modes: GlobalModes, points: int = 21) -> np.ndarray:
    """v_i' per unit q_j at ``points`` positions on each beam, shape (3 * points, N)."""
    return np.concatenate([modes.phi(i, np.linspace(0, modes.structure.l[i], points), 1).T for i in range(3)])


def linear_rom(modes: GlobalModes, c: float) -> PolyRom:
    """The linear model as a :class:`gmm.rom.PolyRom` (response without the junction shift)."""
    n = modes.n
    tip = modes.phi(1, np.array([modes.structure.l[1]]))[:, 0]
    return PolyRom.linear("LINEAR", M0=np.eye(n), C=damping_matrix(modes, c), K=np.diag(modes.omega**2),
                          g=participation(modes), tip_lin=tip, slope=slope_samples(modes), omega=modes.omega)


def frequency_response(modes: GlobalModes, c: float, Omega, w0: float) -> np.ndarray:
    """Complex amplitude V of v2(l2, t) = Re(V exp(i Omega t)) for ws = w0 cos(Omega t).

    Solves (K - Omega^2 I + i Omega mu) Q = w0 Omega^2 Gamma for each Omega (vectorized).
    """
    Omega = np.atleast_1d(np.asarray(Omega, dtype=float))
    mu = damping_matrix(modes, c)
    G = participation(modes)
    K = np.diag(modes.omega**2)
    Q = linear_steady(K, np.eye(modes.n), mu, G, Omega, w0)
    tip = modes.phi(1, np.array([modes.structure.l[1]]))[:, 0]
    return Q @ tip


def linear_amplitude(case: Case, Omega, w0: float, n_modes: int | None = None) -> np.ndarray:
    """|V|: steady amplitude of the beam-2 tip of the linear model with the case's damping."""
    modes = modes_from_case(case, n_modes)
    return np.abs(frequency_response(modes, case.damping.c, Omega, w0))
