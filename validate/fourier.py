"""The real Fourier basis of harmonic balance, shared by the ROM's (:mod:`gmm.hb`) and the FE's
(:mod:`fem.corotational.hb`) balance equations.

A periodic signal of period 2 pi in tau = Omega t with H harmonics,

    q(tau) = a_0 + sum_{m=1..H} a_m cos(m tau) + b_m sin(m tau),

is stored as the coefficient array c of shape (2H+1, ...) with rows (a_0, a_1, b_1, ..., a_H, b_H).
Alternating frequency-time (AFT) evaluation samples q at N equally spaced times (``E @ c``),
evaluates a nonlinear force there, and projects the samples back onto the harmonics (``P @ f``):
for a force of polynomial degree d in q the product has harmonics up to d H, so N >= (d + 1) H + 1
samples make the projection exactly the Galerkin one (no aliasing onto the retained harmonics).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=64)
def basis(H: int, N: int):
    """Real Fourier basis for H harmonics at N samples tau_j = 2 pi j / N: (E, E1, E2, P, Dm), each
    read-only; q(tau_j) = E c, dq/dtau = E1 c, d^2q/dtau^2 = E2 c (each (N, 2H+1)); P (2H+1, N) the
    Fourier coefficients of samples (P E = I: the Galerkin projection); Dm (2H+1, 2H+1) d/dtau on
    coefficient vectors (the coefficients of dq/dtau are Dm c, E1 = E Dm)."""
    tau = 2 * np.pi * np.arange(N) / N
    m = np.arange(1, H + 1)
    E = np.empty((N, 2 * H + 1))
    E[:, 0] = 1.0
    E[:, 1::2] = np.cos(np.outer(tau, m))
    E[:, 2::2] = np.sin(np.outer(tau, m))
    Dm = np.zeros((2 * H + 1, 2 * H + 1))
    # d/dtau (a cos m tau + b sin m tau) = m b cos m tau - m a sin m tau
    Dm[2 * m - 1, 2 * m] = m
    Dm[2 * m, 2 * m - 1] = -m
    E1 = E @ Dm
    E2 = E1 @ Dm
    w = np.full(2 * H + 1, 2.0 / N)
    w[0] = 1.0 / N
    P = (E * w).T
    for a in (E, E1, E2, P, Dm):
        a.setflags(write=False)
    return E, E1, E2, P, Dm


def resize(c: np.ndarray, H: int) -> np.ndarray:
    """Coefficients c (2H'+1, ...) truncated or zero-padded to H harmonics."""
    c = np.asarray(c, float)
    out = np.zeros((2 * H + 1,) + c.shape[1:])
    k = min(len(c), 2 * H + 1)
    out[:k] = c[:k]
    return out


def at_phase(c: np.ndarray, tau: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(q, dq/dtau) of the coefficients c at the phase tau."""
    H = (len(c) - 1) // 2
    m = np.arange(1, H + 1)
    e = np.concatenate([[1.0], np.ravel(np.column_stack([np.cos(m * tau), np.sin(m * tau)]))])
    de = np.concatenate([[0.0], np.ravel(np.column_stack([-m * np.sin(m * tau), m * np.cos(m * tau)]))])
    return e @ c, de @ c


@lru_cache(maxsize=64)
def fine_basis(H: int, m: int = 512) -> np.ndarray:
    """E of :func:`basis` at m samples: a signal's values over one period for its extrema."""
    return basis(H, m)[0]


def harmonic_amplitudes(c: np.ndarray) -> np.ndarray:
    """|c_m| = sqrt(a_m^2 + b_m^2) per harmonic m = 0..H (|a_0| for m = 0)."""
    c = np.asarray(c, float)
    out = [np.abs(c[0])]
    out += [np.hypot(c[2 * m - 1], c[2 * m]) for m in range(1, (len(c) - 1) // 2 + 1)]
    return np.array(out)


def embed(c: np.ndarray, nu: int) -> np.ndarray:
    """The coefficients c of an orbit on harmonics of Omega rewritten on harmonics of Omega / nu
    (harmonic k becomes k nu): the same orbit, a solution of either model's balance on that basis,
    where a period-nu orbit branches from it."""
    H = (len(c) - 1) // 2
    out = np.zeros((2 * nu * H + 1,) + np.shape(c)[1:])
    out[0] = c[0]
    for k in range(1, H + 1):
        out[2 * nu * k - 1], out[2 * nu * k] = c[2 * k - 1], c[2 * k]
    return out


def subharmonic(c: np.ndarray, nu: int) -> np.ndarray:
    """The rows of c (harmonics of Omega / nu) whose harmonic is not a multiple of nu: the part of
    the orbit at fractions of Omega, zero on an orbit of period 2 pi / Omega (:func:`embed`)."""
    c = np.asarray(c, float)
    k = (np.arange(len(c)) + 1) // 2                    # each row's harmonic: 0, 1, 1, 2, 2, ...
    return c[k % nu != 0]
