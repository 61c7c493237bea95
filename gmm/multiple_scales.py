"""The 2:1 internal resonance by the method of multiple scales: where the orbit of a ROM that is
driven near omega_j = 2 omega_i loses stability to a subharmonic of mode i (the onset of the
saturation phenomenon, Nayfeh & Mook, *Nonlinear Oscillations*, ch. 6).

Derivation, with the ROM's own tensors (:mod:`gmm.rom`, M0 = I for the global modes). Under the
base motion ws = w0 cos(Omega t) the linear orbit is q = Re(Q e^{i Omega t}),

    (K - Omega^2 M0 + i Omega C) Q = w0 Omega^2 g,

whose component Q_j drives mode j near its resonance (the other components are forced off
resonance, but they are of the same order in w0 and enter alike). Linearize the equation of
mode i about that orbit and keep the terms in a free q_i whose coefficient oscillates at Omega:
the quadratic inertia M1 and D2 and the quadratic stiffness Q2 with every component Q_k of the
orbit, and the parametric base term ws'' A:

    q_i'' + 2 mu q_i' + omega_i^2 q_i + Re(P e^{iOt}) q_i + Re(R e^{iOt}) q_i' + Re(S e^{iOt}) q_i'' = 0,
    P = sum_k [(Q2_iik + Q2_iki) - Omega^2 M1_iki] Q_k - w0 Omega^2 A_ii,
    R = i Omega sum_k (D2_iik + D2_iki) Q_k,          S = sum_k M1_iik Q_k,

with mu = C_ii / 2 and omega_i^2 = K_ii. With q_i = a(T) e^{i omega_i t} + c.c. on the slow time
and Omega = 2 omega_i + sigma, the terms at e^{i omega_i t} come from e^{i Omega t} times the
conjugate part of q_i (Omega - omega_i = omega_i + sigma), and the solvability condition is

    2 i omega_i (a' + mu a) + E conj(a) e^{i sigma t} = 0,   E = (P - i omega_i R - omega_i^2 S) / 2.

With a = b e^{i sigma t / 2}, b grows as e^{lambda t}, lambda = -mu + sqrt(|E|^2 / (4 omega_i^2) -
sigma^2 / 4): the orbit without mode i is unstable (a multiplier through -1: period doubling)
where

    |E| > 2 omega_i sqrt(mu^2 + sigma^2 / 4).

E is proportional to w0, so the threshold is one w0. Validity: first order in the amplitude and
in the damping (the MMS ordering: mu, sigma and |E| / omega_i small against omega_i); the
orbit's second harmonic and mean (from its quadratic self-terms), the damping's coupling C_ij
of the free q_i to the other modes and the cubic terms of the ROM enter at the next order. The ROM's harmonic balance, whose Hill exponents locate
the same loss of stability, must approach this as the threshold amplitude goes to 0 (as the
damping does: tests/test_lframe_2to1.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from validate.case import build_case

from .hb_continuation import period_doubling
from .models import build_rom
from .rom import PolyRom


@dataclass(frozen=True)
class SubharmonicThreshold:
    """The multiple-scales onset of the Omega/2 response of mode ``i`` through mode ``j``.

    Attributes
    ----------
    w0 : float
        The base amplitude (m) above which the orbit without mode i is unstable.
    amplitude_j : float
        |Q_j| at that w0: mode j's modal amplitude there.
    sigma, mu : float
        Omega - 2 omega_i and mode i's modal damping C_ii / 2 (1/s).
    coupling : complex
        E per unit w0 (1/s^2 per m).
    """

    w0: float
    amplitude_j: float
    sigma: float
    mu: float
    coupling: complex


def subharmonic_threshold(rom: PolyRom, omega: float, i: int = 0, j: int = 1) -> SubharmonicThreshold:
    """The w0 above which the base-driven orbit of ``rom`` at ``omega`` (near omega_j = 2 omega_i)
    loses stability to mode i at omega / 2 (module docstring); w0 = inf where the couplings vanish."""
    n = rom.n
    Q = np.linalg.solve(rom.K - omega**2 * rom.M0 + 1j * omega * rom.C, omega**2 * rom.g.astype(complex))
    m_ii = rom.M0[i, i]
    P = ((rom.Q2[i, i, :] + rom.Q2[i, :, i]) - omega**2 * rom.M1[i, :, i]) @ Q - omega**2 * rom.A[i, i]
    R = 1j * omega * ((rom.D2[i, i, :] + rom.D2[i, :, i]) @ Q)
    S = rom.M1[i, i, :] @ Q
    w_i = float(np.sqrt(rom.K[i, i] / m_ii))
    E = (P - 1j * w_i * R - w_i**2 * S) / (2.0 * m_ii)
    mu = float(rom.C[i, i] / (2.0 * m_ii))
    sigma = float(omega - 2.0 * w_i)
    need = 2.0 * w_i * np.sqrt(mu**2 + 0.25 * sigma**2)
    w0 = float(need / abs(E)) if abs(E) > 0 and n > max(i, j) else float("inf")
    return SubharmonicThreshold(w0=w0, amplitude_j=float(abs(Q[j]) * w0), sigma=sigma, mu=mu, coupling=complex(E))


def band_edges(rom: PolyRom, w0: float, omega_range: tuple[float, float], i: int = 0, j: int = 1) -> list[float]:
    """The Omega where the threshold of :func:`subharmonic_threshold` equals ``w0`` inside
    ``omega_range``: the edges of the band of Omega-periodic orbits unstable to mode i at Omega / 2
    (the period doublings of the frequency-response curve at w0), located by Brent's method
    between the samples of a grid of 401 values that bracket them."""
    om = np.linspace(*omega_range, 401)
    f = np.array([subharmonic_threshold(rom, o, i, j).w0 for o in om]) - w0
    return [float(brentq(lambda o: subharmonic_threshold(rom, o, i, j).w0 - w0, om[k], om[k + 1]))
            for k in np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)[0]]


#: the damping factors of :func:`reference`'s convergence table: the threshold amplitude goes to 0
#: with the damping, and the harmonic balance must approach the expansion
DAMPING_FACTORS = (1.0, 0.5, 0.25, 0.125)


def reference(case, omega: float, w0: float, omega_range: tuple[float, float], n_modes: int) -> dict:
    """The multiple-scales reference of a period-doubling study with the case's Lagrangian ROM
    of ``n_modes``: the threshold at ``omega`` with its saturated mode-2 amplitude, the band edges
    at ``w0`` over ``omega_range``, and the convergence table -- the threshold by the expansion and
    by the ROM's harmonic balance (:func:`gmm.hb_continuation.period_doubling`) at Omega = 2
    omega_1 as the damping, and with it the threshold amplitude, goes to 0
    (:data:`DAMPING_FACTORS`)."""
    rom = build_rom(case, "LAGRANGE", n_modes=n_modes)
    th = subharmonic_threshold(rom, omega)
    rows = []
    for f in DAMPING_FACTORS:
        damped = build_case({**case.raw, "damping": {**case.raw["damping"], "c": f * case.damping.c}}, case.path)
        r = build_rom(damped, "LAGRANGE", n_modes=n_modes)
        om = 2 * float(r.omega[0])
        m = subharmonic_threshold(r, om)
        hb = period_doubling(r, "w0", om, (0.5 * m.w0, 1.5 * m.w0)).bifurcations
        rows.append({"damping_c": f * case.damping.c, "omega": om, "mms_w0": m.w0,
                     "hb_w0": hb[0]["w0"] if hb else None})
    return {"modes": n_modes, "omega": float(omega), "w0": th.w0, "amplitude_2": th.amplitude_j, "sigma": th.sigma,
            "mu": th.mu, "level": float(w0), "band": band_edges(rom, w0, omega_range), "convergence": rows}
