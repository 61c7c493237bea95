"""Harmonic balance (HB) for the polynomial ROMs of :mod:`gmm.rom`: periodic orbits as truncated
Fourier series, their Jacobian, and their stability by Hill's method or by the monodromy matrix
along the HB orbit.

The ROM equations (every model: LINEAR, LAGRANGE, CNDM, INDM; see :mod:`gmm.rom`)

    r(q, q', q'', t) = M(q) q'' + C q' + K q + Q2:qq + Q3:qqq + D2:q'q' + H3:q'q'q
                       + ws''(t) (g + A q) = 0,      ws = w0 cos(Omega t),

are balanced in the time scale tau = Omega t with

    q(tau) = a_0 + sum_{m=1..H} a_m cos(m tau) + b_m sin(m tau)      (a_m, b_m in R^n).

The coefficients are stored as an array c of shape (2H+1, n), rows (a_0, a_1, b_1, ..., a_H, b_H).
The fifth-order Lagrangian ROM (``rom.order == 5``) adds M3:qqq q'', M4:qqqq q'', Q5:q^5,
H4:q'q'qq, H5:q'q'qqq and ws'' A3:qqq to r (:mod:`gmm.rom`); everything below holds for it with
the sample count of its degree (:func:`n_samples`).
The residual is evaluated by alternating frequency-time (AFT): q, q', q'' at N = 4H + 2 equally
spaced times, r there, and its Fourier coefficients by the discrete transform. Every term of r is
at most cubic in (q, q', q'') (M2:qq q'' and Q3:qqq are the cubic ones), so the product has
harmonics up to 3H; with N >= 4H + 1 samples none of them aliases onto the harmonics 0..H
retained, and the AFT is *exactly* the Galerkin projection (the same numbers as the harmonic
convolution of the coefficients, :func:`residual_convolution`, to round-off). At order 5 the
products reach 5H: N = 6H + 2; the monodromy evaluates the tangents (degree 4H) once more on
8H + 2 samples for their exact interpolation (:func:`tangent_samples`). The transforms are
products with precomputed real DFT matrices (E, its derivatives and the projector P), which for
the N ~ 30 samples needed is faster than numpy's FFT calls (:func:`residual_fft`) and than the
exact convolution; ``gmmval bench`` times all three.

The Jacobian is analytic: with the time-domain tangents Kt = dr/dq, Ct = dr/dq', Mt = dr/dq'' =
M(q) at the samples,

    dR/dc = P [Kt E + Omega Ct E' + Omega^2 Mt E''],

and dR/dOmega, dR/dw0 likewise (:meth:`HbSystem.evaluate`).

Stability (Hill's method): a perturbation y = exp(lambda t) p(tau), p periodic, of the orbit obeys
(J + lambda D1 + lambda^2 D2) p = 0 with J = dR/dc, D1 = P[Ct E + 2 Omega Mt E'], D2 = P[Mt E].
Its 2 n (2H+1) eigenvalues are the Floquet exponents, each repeated as lambda + i k Omega; the 2n
physical ones are those whose eigenvectors are centred on the harmonic 0 (the weight-centroid of
|p_k|^2 over k = -H..H closest to zero: Lazarus & Thomas, C. R. Mecanique 338 (2010) 510), which
stays reliable where sorting by |Im lambda| <= Omega/2 fails (the stiff modes of the T-beam have
omega_4 ~ 18 Omega, far outside any truncated family). Floquet multipliers mu = exp(lambda T).

Stability (monodromy, the default of :class:`HbSettings`): the variational equations
M(q) y'' + Ct y' + Kt y = 0 along the HB orbit integrated over one period by the RK4 of the
shooting path (:func:`monodromy`); the tangents are trigonometric polynomials of degree 2H, exact
from the AFT samples. It gives Hill's multipliers (``tests/test_hb.py``) at a fraction of the cost
of the 2n(2H+1)-square eigenproblem.

The number of harmonics is chosen by a convergence test (:func:`solve`, ``harmonics=0``): H is
raised until the energy in the highest retained harmonics, (e_H + e_{H-1}) / sum_k e_k with
e_k = a_k^T (K + (k Omega)^2 M0) a_k + b_k^T (K + (k Omega)^2 M0) b_k, is below ``energy_tol``.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import combinations_with_replacement, permutations
from math import factorial

import numba
import numpy as np

from validate import fourier
from validate.signals import extrema

from .dynamics import RomSettings, steps_per_period
from .lagrange import sym_all
from .odekernel import higher_symmetric
from .rom import PolyRom, drive


@dataclass(frozen=True)
class HbSettings:
    """Numerical settings of the harmonic balance.

    harmonics : fixed number of harmonics H, or 0 to choose it by the energy test.
    h_min, h_max : range of H the energy test may choose from.
    energy_tol : largest admissible energy fraction in the two highest retained harmonics
        (1e-7: the T-beam's peak amplitude then changes by ~1e-6 relative when H is raised).
    tol : Newton convergence, |dc| <= tol (|c| + atol) with atol tiny.
    max_newton : Newton iterations per solve.
    stability_margin : a multiplier with |mu| > 1 + margin counts as unstable (the 1e-9 of
        :attr:`gmm.dynamics.Orbit.stable`).
    stability : "floquet" (monodromy of the variational equations along the HB orbit, RK4 as in
        shooting: the default, 3 to 5 times faster than Hill's eigenproblem for 4 to 8 modes),
        "hill" (Hill's method with eigenvector sorting), or "both".
    """

    harmonics: int = 0
    h_min: int = 3
    h_max: int = 40
    energy_tol: float = 1e-7
    tol: float = 1e-11
    max_newton: int = 20
    stability_margin: float = 1e-9
    stability: str = "floquet"


def single_threaded():
    """BLAS and LAPACK on one thread for the block: the HB matrices (tens to a few hundred rows)
    are solved and decomposed 3 to 5 times faster so than with OpenBLAS threads contending for
    the cores (measured by ``gmmval bench``)."""
    try:
        from threadpoolctl import threadpool_limits      # optional: only the speed depends on it
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")


# --------------------------------------------------------------------------- the Fourier basis


def n_samples(H: int, order: int = 3) -> int:
    """Time samples per period that make the AFT of a ROM of polynomial ``order`` exact: the
    residual is of degree order H in tau and so are the products P [Kt E] of the Jacobian, so
    N = (order + 1) H + 2 (4H + 2 for the cubic ROMs, 6H + 2 at order 5)."""
    return (order + 1) * H + 2


def tangent_samples(H: int, order: int = 3) -> int:
    """Samples that give the tangents Kt, Ct, Mt (degree (order - 1) H) exactly, for their
    interpolation to the RK4 stage times of the monodromy: 2 (order - 1) H + 2 (4H + 2 for the
    cubic ROMs, where it is :func:`n_samples`; 8H + 2 at order 5)."""
    return 2 * (order - 1) * H + 2


def basis(H: int, N: int | None = None):
    """The real Fourier basis of :func:`validate.fourier.basis` at N samples (default
    :func:`n_samples`): E, E1, E2, P, Dm."""
    return fourier.basis(H, N or n_samples(H))


resize = fourier.resize


def state_at(c: np.ndarray, omega: float, tau: float = 0.0) -> np.ndarray:
    """(q, q') at time t = tau / Omega of the orbit c: the shooting state x of
    :mod:`gmm.dynamics` at t = 0 for tau = 0."""
    q, dq = fourier.at_phase(c, tau)
    return np.concatenate([q, omega * dq])


def linear_coefficients(rom: PolyRom, omega: float, w0: float, H: int) -> np.ndarray:
    """The steady orbit of the linearized ROM M0 q'' + C q' + K q = w0 Omega^2 g cos(Omega t)
    as HB coefficients (the start of a continuation)."""
    Z = rom.K - omega**2 * rom.M0 + 1j * omega * rom.C
    g = rom.phasor_g() if isinstance(rom, PolyRom) else rom.g       # the exact-kinematics ROM: one channel
    Q = np.linalg.solve(Z, -drive(rom, omega, w0)[0] * g)
    c = np.zeros((2 * H + 1, rom.n))
    c[1], c[2] = Q.real, -Q.imag
    return c


# --------------------------------------------------------------------------- the system


def _sym(T: np.ndarray, axes: tuple[int, ...]) -> np.ndarray:
    """T averaged over all permutations of the given axes (the symmetric part that a
    contraction with equal vectors sees; its derivative is then a plain multiple)."""
    perms = list(permutations(axes))
    out = np.zeros_like(T, dtype=float)
    for p in perms:
        order = list(range(T.ndim))
        for a, b in zip(axes, p):
            order[a] = b
        out += np.transpose(T, order)
    return out / len(perms)


class Monomial:
    """A tensor symmetric in its last k axes, contracted there with k copies of q by one product
    with the distinct degree-k monomials of q (20 instead of 64 terms for k = 3, n = 4; 35 instead
    of 256 for k = 4): T[..., a1..ak] q_a1 .. q_ak = sum_m T_red[..., m] prod_j q_idx[m, j]."""

    def __init__(self, T: np.ndarray, k: int):
        n = T.shape[-1]
        idx = np.array(list(combinations_with_replacement(range(n), k)))
        counts = np.stack([(idx == a).sum(axis=1) for a in range(n)], axis=1)
        mult = factorial(k) / np.prod([[factorial(c) for c in row] for row in counts], axis=1)
        flat = T.reshape(-1, n**k)
        cols = np.ravel_multi_index(idx.T, (n,) * k)
        self.red = np.ascontiguousarray((flat[:, cols] * mult).T)      # (monomials, rest)
        self.idx, self.shape = idx, T.shape[:-k]

        self.k = k

    def monomials(self, q: np.ndarray) -> np.ndarray:
        """The distinct degree-k monomials of q (N, n) at every sample (shared by the tensors
        of the same k and n)."""
        return np.prod(q[:, self.idx], axis=2)

    def __call__(self, q: np.ndarray, mono: np.ndarray | None = None) -> np.ndarray:
        """(N, *rest) at the samples q (N, n); ``mono`` the precomputed :meth:`monomials`."""
        mono = self.monomials(q) if mono is None else mono
        return (mono @ self.red).reshape((len(q),) + self.shape)


class MonomialGroup:
    """Several :class:`Monomial` contractions of the same degree k, done as one matrix product
    (the order-5 terms are many small tensors: at H ~ 5 the number of numpy calls, not the
    flops, sets the cost)."""

    def __init__(self, tensors: list, k: int):
        parts = [Monomial(T, k) for T in tensors]
        self.first = parts[0]
        self.red = np.ascontiguousarray(np.hstack([m.red for m in parts]))
        self.shapes = [m.shape for m in parts]
        self.splits = np.cumsum([m.red.shape[1] for m in parts])[:-1]

    def __call__(self, q: np.ndarray) -> list:
        out = self.first.monomials(q) @ self.red
        return [a.reshape((len(q),) + sh) for a, sh in zip(np.split(out, self.splits, axis=1), self.shapes)]


@dataclass(frozen=True)
class Tensors:
    """The ROM's tensors, symmetrized where a contraction with equal vectors makes only the
    symmetric part matter, and reshaped for matrix products."""

    n: int
    M0: np.ndarray
    C: np.ndarray
    K: np.ndarray
    g: np.ndarray
    A: np.ndarray
    M1: np.ndarray           # (n*n, n): (M1:q)_{sr} = M1[s, r, k] q_k
    M2: np.ndarray           # (n*n*n, n) of M2 symmetric in (j, k)
    Q2: np.ndarray           # (n*n, n) of Q2 symmetric in (j, k)
    Q3: np.ndarray           # (n*n*n, n) of Q3 symmetric in (j, k, r)
    D2: np.ndarray           # (n*n, n) of D2 symmetric in (j, k)
    H3: np.ndarray           # (n*n*n, n) of H3 symmetric in the velocity slots (j, k): H3[s, j, k, r]
    H3r: np.ndarray          # (n*n*n, n): H3 with the displacement slot r moved first: [s, r, j, k]
    has: dict = field(default_factory=dict)
    #: order 5: (M3, M4, A3, Q5, H4, H5, C1 .. C4) symmetrized in their coordinate slots (and
    #: velocity pair), as :class:`Monomial` contractions or reshaped (n^(k-1), n); empty at order 3
    high: tuple = ()
    #: the second forcing channel, multiplied by a sin tau (point forces out of phase,
    #: :attr:`gmm.rom.PolyRom.g2`): g2, A2 and A3_2 as a Monomial contraction; None without one
    g2: np.ndarray | None = None
    A2: np.ndarray | None = None
    A32: object = None

    @classmethod
    def of(cls, rom: PolyRom) -> "Tensors":
        n = rom.n
        M2 = _sym(rom.M2, (2, 3))
        Q2 = _sym(rom.Q2, (1, 2))
        Q3 = _sym(rom.Q3, (1, 2, 3))
        D2 = _sym(rom.D2, (1, 2))
        H3 = _sym(rom.H3, (1, 2))
        has = {k: bool(np.any(getattr(rom, k))) for k in ("A", "M1", "M2", "Q2", "Q3", "D2", "H3")}
        high = ()
        if rom.order == 5:
            M3, M4, A3, Q5, H4, H5, C1, C2, C3, C4 = higher_symmetric(rom)
            # each tensor with the slots that meet q alone folded onto the distinct monomials of
            # q, grouped by degree: (H4, C2) once in q, (M3, A3, H5, C3) twice, (M4, C4) three
            # times, Q5 four times
            high = (MonomialGroup([H4, C2], 1), MonomialGroup([M3, A3, H5, C3], 2), MonomialGroup([M4, C4], 3),
                    MonomialGroup([Q5], 4), C1)
        second = {}
        if rom.g2 is not None:
            second = dict(g2=rom.g2, A2=rom.A2, A32=None if rom.A32 is None else
                          MonomialGroup([sym_all(rom.A32, 1)], 2))
        return cls(**second, n=n, M0=rom.M0, C=rom.C, K=rom.K, g=rom.g, A=rom.A,
                   M1=rom.M1.reshape(n * n, n), M2=M2.reshape(n**3, n), Q2=Q2.reshape(n * n, n),
                   Q3=Q3.reshape(n**3, n), D2=D2.reshape(n * n, n), H3=H3.reshape(n**3, n),
                   H3r=np.ascontiguousarray(H3.transpose(0, 3, 1, 2)).reshape(n**3, n), has=has, high=high)

    def forcing(self, q: np.ndarray) -> np.ndarray:
        """b(q) = g + A q (+ A3:qqq), what ws'' multiplies, at every sample (N, n)."""
        b = self.g + q @ self.A.T
        if self.high:
            b = b + _last(self.high[1](q)[1], q)
        return b

    def forcing2(self, q: np.ndarray) -> np.ndarray:
        """g2 + A2 q (+ A3_2:qqq), what the second channel's a sin tau multiplies (N, n)."""
        b = self.g2 + q @ self.A2.T
        if self.A32 is not None:
            b = b + _last(self.A32(q)[0], q)
        return b


_TENSORS: dict[int, tuple[PolyRom, Tensors]] = {}


def tensors(rom: PolyRom) -> Tensors:
    """The rom's HB tensors (cached per ROM object)."""
    hit = _TENSORS.get(id(rom))
    if hit is not None and hit[0] is rom:
        return hit[1]
    t = Tensors.of(rom)
    if len(_TENSORS) > 64:
        _TENSORS.clear()
    _TENSORS[id(rom)] = (rom, t)
    return t


def _contract(T2d: np.ndarray, v: np.ndarray, n: int, rank: int) -> np.ndarray:
    """Contract the last index of a reshaped tensor with v at every sample: (N, n, ..., n)."""
    return (v @ T2d.T).reshape((len(v),) + (n,) * (rank - 1))


def time_terms(tz: Tensors, q, qd, qdd, wsdd, *, tangents: bool = True, wsdd2=None):
    """r and its tangents at the samples.

    Parameters
    ----------
    q, qd, qdd : ndarray (N, n)
        Displacement, velocity and acceleration of the modal coordinates at the samples.
    wsdd : ndarray (N,)
        Base acceleration ws'' (the forcing's time function, :func:`gmm.rom.drive`).
    wsdd2 : ndarray (N,), optional
        The second channel's time function (a sin tau), with ``tz.g2``.

    Returns
    -------
    r : ndarray (N, n)
    Kt, Ct, Mt : ndarray (N, n, n) or None
        dr/dq, dr/dq', dr/dq'' (= M(q)).
    """
    if hasattr(tz, "time_terms"):         # a non-polynomial model (gmm.kinematic) evaluates its own
        return tz.time_terms(q, qd, qdd, wsdd, tangents=tangents)
    n = tz.n
    N = len(q)
    Mq = np.broadcast_to(tz.M0, (N, n, n)).copy()
    r = q @ tz.K.T + qd @ tz.C.T + wsdd[:, None] * (tz.g + q @ tz.A.T)
    Kt = np.broadcast_to(tz.K, (N, n, n)) + wsdd[:, None, None] * tz.A if tangents else None
    Ct = np.broadcast_to(tz.C, (N, n, n)).copy() if tangents else None
    h = tz.has
    if h["M1"]:
        M1q = _contract(tz.M1, q, n, 3)                            # [t, s, r]
        Mq += M1q
        if tangents:
            # d/dq_k of M1[s, r, k] q_k q''_r
            Kt = Kt + np.einsum("srk,tr->tsk", tz.M1.reshape(n, n, n), qdd)
    if h["M2"]:
        M2q = _contract(tz.M2, q, n, 4)                            # [t, s, r, j] = M2[s, r, j, k] q_k
        Mq += np.einsum("tsrj,tj->tsr", M2q, q)
        if tangents:
            Kt = Kt + 2 * np.einsum("tsrj,tr->tsj", M2q, qdd)
    r = r + np.einsum("tsr,tr->ts", Mq, qdd)
    if h["Q2"]:
        Q2q = _contract(tz.Q2, q, n, 3)                            # [t, s, j]
        r = r + np.einsum("tsj,tj->ts", Q2q, q)
        if tangents:
            Kt = Kt + 2 * Q2q
    if h["Q3"]:
        Q3qq = np.einsum("tsjk,tj->tsk", _contract(tz.Q3, q, n, 4), q)  # [t, s, k]
        r = r + np.einsum("tsk,tk->ts", Q3qq, q)
        if tangents:
            Kt = Kt + 3 * Q3qq
    if h["D2"]:
        D2v = _contract(tz.D2, qd, n, 3)
        r = r + np.einsum("tsj,tj->ts", D2v, qd)
        if tangents:
            Ct = Ct + 2 * D2v
    if h["H3"]:
        H3q = _contract(tz.H3, q, n, 4)                            # [t, s, j, k] = H3[s, j, k, r] q_r
        H3qv = np.einsum("tsjk,tk->tsj", H3q, qd)
        r = r + np.einsum("tsj,tj->ts", H3qv, qd)
        if tangents:
            Ct = Ct + 2 * H3qv
            H3v = _contract(tz.H3r, qd, n, 4)                      # [t, s, r, j] = H3[s, j, k, r] q'_k
            Kt = Kt + np.einsum("tsrj,tj->tsr", H3v, qd)
    if tz.high:
        r, Kt, Ct, Mq = _quintic_terms(tz, q, qd, qdd, wsdd, r, Kt, Ct, Mq, tangents)
    if wsdd2 is not None and getattr(tz, "g2", None) is not None:
        r = r + wsdd2[:, None] * (tz.g2 + q @ tz.A2.T)
        if tangents:
            Kt = Kt + wsdd2[:, None, None] * tz.A2
        if tz.A32 is not None:
            A32qq = tz.A32(q)[0]                                   # [t, s, a]
            r = r + _last(wsdd2[:, None, None] * A32qq, q)
            if tangents:
                Kt = Kt + 3 * wsdd2[:, None, None] * A32qq
    return r, Kt, Ct, Mq


def _last(T: np.ndarray, v: np.ndarray) -> np.ndarray:
    """T (N, ..., n) contracted on its last axis with v (N, n) at every sample (a batched
    matrix-vector product: cheaper than einsum for these small, many-axis tensors)."""
    N, n = v.shape
    return (T.reshape(N, -1, n) @ v[:, :, None]).reshape(T.shape[:-1])


def _quintic_terms(tz: Tensors, q, qd, qdd, wsdd, r, Kt, Ct, Mq, tangents: bool):
    """The order-5 terms of :func:`time_terms` (module docstring of :mod:`gmm.odekernel` for
    the tangents), by the grouped monomial contractions of :class:`Tensors`. The residual
    takes M(q) q'' with the full M(q), so Mq is completed first."""
    n = tz.n
    G1, G2, G3, G4, C1 = tz.high
    H4q, C2q = G1(q)                      # H4:q [t, s, j, k, a], C2:q [t, s, r, a]
    M3qq, A3qq, H5qq, C3qq = G2(q)        # [t, s, r, a], [t, s, a], [t, s, j, k, a], [t, s, r, a]
    M4qqq, C4qqq = G3(q)                  # [t, s, r, a]
    Q5q4, = G4(q)                         # [t, s, a]
    dM = M3qq + M4qqq
    dMq = _last(dM, q)                                                       # [t, s, r]
    Hqq = _last(H4q + H5qq, q)                                               # [t, s, j, k]
    Cq = _last(C1[None] + C2q + C3qq + C4qqq, q)                             # C(q) - C [t, s, r]
    Hqd = _last(Hqq, qd)                                                     # [t, s, j]
    r = r + _last(dMq, qdd) + _last(Cq, qd) + _last(Q5q4 + wsdd[:, None, None] * A3qq, q) + _last(Hqd, qd)
    if tangents:
        N = len(q)
        dC = C1[None] + 2 * C2q + 3 * C3qq + 4 * C4qqq
        vv = (qd[:, :, None] * qd[:, None, :]).reshape(N, 1, 1, n * n)
        # sum over the second axis r of [t, s, r, a] with a vector: batched (1, n) @ (n, n) products
        Kt = (Kt + (qdd[:, None, None, :] @ (3 * M3qq + 4 * M4qqq))[:, :, 0] + (qd[:, None, None, :] @ dC)[:, :, 0]
              + 5 * Q5q4 + 3 * wsdd[:, None, None] * A3qq
              + (vv @ (2 * H4q + 3 * H5qq).reshape(N, n, n * n, n))[:, :, 0])
        Ct = Ct + 2 * Hqd + Cq
    Mq = Mq + dMq
    return r, Kt, Ct, Mq


def _assemble(P, blocks) -> np.ndarray:
    """P [sum_b T_b(t) E_b(t)] as the (Nh n, Nh n) matrix on coefficient vectors flattened
    harmonic-major (index k n + i): blocks are pairs (T (N, n, n), E (N, Nh))."""
    N, Nh = blocks[0][1].shape
    n = blocks[0][0].shape[1]
    B = np.zeros((N, n, Nh, n))
    for T, Eb in blocks:
        B += T[:, :, None, :] * Eb[:, None, :, None]
    return (P @ B.reshape(N, -1)).reshape(Nh * n, Nh * n)


@dataclass
class Evaluation:
    """Residual R (Nh, n) and, if asked, J = dR/dc (Nh n, Nh n), dR/dOmega, dR/dw0 (Nh, n) and
    the time-domain tangents (for Hill's method)."""

    R: np.ndarray
    J: np.ndarray | None = None
    R_omega: np.ndarray | None = None
    R_w0: np.ndarray | None = None
    tangents: tuple | None = None


class HbSystem:
    """The harmonic balance equations of one ROM with H harmonics of Omega / nu: nu = 1 for the
    orbits of the excitation's period, nu = 2 for period-doubled (subharmonic) orbits, whose
    base motion is then harmonic nu of the basis. ``omega`` is always the excitation's Omega."""

    def __init__(self, rom: PolyRom, H: int, nu: int = 1):
        self.rom, self.H, self.n, self.nu = rom, int(H), rom.n, int(nu)
        if not 1 <= self.nu <= self.H:
            raise ValueError(f"nu {nu}: expected 1 <= nu <= H = {H} (the excitation is harmonic nu)")
        self.Nh = 2 * self.H + 1
        self.tz = rom if hasattr(rom, "time_terms") else tensors(rom)
        self.E, self.E1, self.E2, self.P, self.Dm = basis(self.H, n_samples(self.H, rom.order))
        N = len(self.E)
        self.cos_tau = np.cos(self.nu * 2 * np.pi * np.arange(N) / N)
        self.sin_tau = np.sin(self.nu * 2 * np.pi * np.arange(N) / N)
        self.second = getattr(self.tz, "g2", None) is not None      # a sin tau channel
    @property
    def size(self) -> int:
        return self.Nh * self.n

    def evaluate(self, c: np.ndarray, omega: float, w0: float, *, jacobian: bool = True) -> Evaluation:
        """Residual and (analytic) derivatives of the balance at coefficients c (Nh, n)."""
        c = np.asarray(c, float).reshape(self.Nh, self.n)
        q, qt, qtt = self.E @ c, self.E1 @ c, self.E2 @ c
        wb = omega / self.nu                                        # the basis' frequency
        a, a_om, a_w0 = drive(self.rom, omega, w0)
        wsdd = a * self.cos_tau
        wsdd2 = a * self.sin_tau if self.second else None
        r, Kt, Ct, Mt = time_terms(self.tz, q, wb * qt, wb**2 * qtt, wsdd, tangents=jacobian, wsdd2=wsdd2)
        R = self.P @ r
        if not jacobian:
            return Evaluation(R)
        J = _assemble(self.P, [(Kt, self.E), (wb * Ct, self.E1), (wb**2 * Mt, self.E2)])
        forcing = self.tz.forcing(q)                                # (N, n): multiplies ws''
        r_om = ((np.einsum("tsr,tr->ts", Ct, qt) + 2 * wb * np.einsum("tsr,tr->ts", Mt, qtt)) / self.nu
                + a_om * self.cos_tau[:, None] * forcing)
        r_w0 = a_w0 * self.cos_tau[:, None] * forcing
        if self.second:
            forcing2 = self.tz.forcing2(q)
            r_om = r_om + a_om * self.sin_tau[:, None] * forcing2
            r_w0 = r_w0 + a_w0 * self.sin_tau[:, None] * forcing2
        return Evaluation(R, J, self.P @ r_om, self.P @ r_w0, (Kt, Ct, Mt))

    def hill_matrices(self, ev: Evaluation, omega: float, Hs: int | None = None):
        """J, D1, D2 of Hill's quadratic eigenproblem (J + lambda D1 + lambda^2 D2) p = 0 for
        perturbations p with Hs <= H harmonics (default H: then J = dR/dc). The coefficients
        Kt, Ct, Mt come from the full orbit; the projection stays exact (products have at most
        2H + Hs <= 3H harmonics)."""
        Kt, Ct, Mt = ev.tangents
        wb = omega / self.nu
        k = 2 * (self.H if Hs is None else min(Hs, self.H)) + 1
        E, E1, E2, P = self.E[:, :k], self.E1[:, :k], self.E2[:, :k], self.P[:k]
        J = ev.J if k == self.Nh else _assemble(P, [(Kt, E), (wb * Ct, E1), (wb**2 * Mt, E2)])
        D1 = _assemble(P, [(Ct, E), (2 * wb * Mt, E1)])
        D2 = _assemble(P, [(Mt, E)])
        return J, D1, D2


_SYSTEMS: dict[tuple[int, int, int], tuple[PolyRom, HbSystem]] = {}


def system(rom: PolyRom, H: int, nu: int = 1) -> HbSystem:
    """HbSystem of a ROM, H and nu (cached)."""
    key = (id(rom), int(H), int(nu))
    hit = _SYSTEMS.get(key)
    if hit is not None and hit[0] is rom:
        return hit[1]
    s = HbSystem(rom, H, nu)
    if len(_SYSTEMS) > 128:
        _SYSTEMS.clear()
    _SYSTEMS[key] = (rom, s)
    return s


# --------------------------------------------------------------------------- exact convolution


def residual_convolution(rom: PolyRom, c: np.ndarray, omega: float, w0: float) -> np.ndarray:
    """The HB residual by exact harmonic convolution of the complex Fourier coefficients (no
    time samples): an independent evaluation of what the AFT computes, for tests and timing.

    Products of signals are convolutions of their two-sided spectra q_hat_k, k = -H..H; the cubic
    products reach |k| = 3H (5H at order 5) and are truncated to |k| <= H only at the end.
    """
    H = (len(c) - 1) // 2
    n = rom.n
    k = np.arange(-H, H + 1)
    z = np.zeros((2 * H + 1, n), complex)                         # q = sum_k z_k exp(i k tau)
    z[H] = c[0]
    z[H + 1:] = 0.5 * (c[1::2] - 1j * c[2::2])
    z[:H] = np.conj(z[H + 1:][::-1])
    zd = 1j * omega * k[:, None] * z
    zdd = -(omega * k[:, None]) ** 2 * z

    def conv(*sig):
        """Full two-sided convolution over the first axis of each (outer product over modes)."""
        out = sig[0]
        for s in sig[1:]:
            L = len(out) + len(s) - 1
            res = np.zeros((L,) + out.shape[1:] + s.shape[1:], complex)
            for i in range(len(s)):
                res[i:i + len(out)] += out[..., None] * s[i]
            out = res
        return out

    ws = np.zeros(3, complex)                                    # ws'' = a cos tau
    ws[0] = ws[2] = 0.5 * drive(rom, omega, w0)[0]
    terms = []                                                   # (spectrum (L, n), index of k = 0)
    terms.append((zdd @ rom.M0.T + zd @ rom.C.T + z @ rom.K.T, H))
    terms.append((ws[:, None] * rom.g, 1))
    terms.append((conv(ws[:, None], z @ rom.A.T)[:, 0, :], H + 1))
    if rom.g2 is not None:                                       # a sin tau on the second channel
        ws2 = np.array([0.5j, 0.0, -0.5j]) * drive(rom, omega, w0)[0]
        terms.append((ws2[:, None] * rom.g2, 1))
        terms.append((conv(ws2[:, None], z @ rom.A2.T)[:, 0, :], H + 1))
        if rom.A32 is not None:
            terms.append((np.einsum("sabc,labc->ls", rom.A32, conv(ws2[:, None], z, z, z)[:, 0]), 3 * H + 1))
    qq = conv(z, z)                                              # [l, j, k], centre 2H
    terms.append((np.einsum("sjk,ljk->ls", rom.Q2, qq), 2 * H))
    terms.append((np.einsum("srk,lkr->ls", rom.M1, conv(z, zdd)), 2 * H))
    terms.append((np.einsum("sjk,ljk->ls", rom.D2, conv(zd, zd)), 2 * H))
    qqq = conv(z, z, z)                                          # [l, j, k, r], centre 3H
    terms.append((np.einsum("sjkr,ljkr->ls", rom.Q3, qqq), 3 * H))
    terms.append((np.einsum("srjk,ljkr->ls", rom.M2, conv(z, z, zdd)), 3 * H))
    terms.append((np.einsum("sjkr,ljkr->ls", rom.H3, conv(zd, zd, z)), 3 * H))
    if rom.order == 5:                                           # products reach |k| = 5H
        terms.append((np.einsum("srabc,labcr->ls", rom.M3, conv(z, z, z, zdd)), 4 * H))
        terms.append((np.einsum("srabcd,labcdr->ls", rom.M4, conv(z, z, z, z, zdd)), 5 * H))
        terms.append((np.einsum("sabcde,labcde->ls", rom.Q5, conv(z, z, z, z, z)), 5 * H))
        terms.append((np.einsum("sabc,labc->ls", rom.A3, conv(ws[:, None], z, z, z)[:, 0]), 3 * H + 1))
        terms.append((np.einsum("sjkab,ljkab->ls", rom.H4, conv(zd, zd, z, z)), 4 * H))
        terms.append((np.einsum("sjkabc,ljkabc->ls", rom.H5, conv(zd, zd, z, z, z)), 5 * H))
        terms.append((np.einsum("srk,lkr->ls", rom.C1, conv(z, zd)), 2 * H))
        terms.append((np.einsum("srab,labr->ls", rom.C2, conv(z, z, zd)), 3 * H))
        terms.append((np.einsum("srabc,labcr->ls", rom.C3, conv(z, z, z, zd)), 4 * H))
        terms.append((np.einsum("srabcd,labcdr->ls", rom.C4, conv(z, z, z, z, zd)), 5 * H))
    R = np.zeros((2 * H + 1, n), complex)                        # harmonics -H..H
    for spec, centre in terms:
        ks = np.arange(len(spec)) - centre
        keep = np.abs(ks) <= H
        R[ks[keep] + H] += spec[keep]
    out = np.zeros((2 * H + 1, n))
    out[0] = R[H].real
    out[1::2] = 2 * R[H + 1:].real
    out[2::2] = -2 * R[H + 1:].imag
    return out


def residual_fft(rom: PolyRom, c: np.ndarray, omega: float, w0: float) -> np.ndarray:
    """The AFT residual with numpy's real FFTs instead of the DFT matrices of :class:`HbSystem`
    (the same samples and numbers; kept to time the two, see ``gmmval bench``)."""
    H = (len(c) - 1) // 2
    N = n_samples(H, rom.order)
    n = rom.n
    k = np.arange(H + 1)[:, None]
    Z = np.zeros((N // 2 + 1, n), complex)                       # rfft convention: q = irfft(Z) N
    Z[0] = c[0]
    Z[1:H + 1] = 0.5 * (c[1::2] - 1j * c[2::2])
    spec = [Z[:H + 1], 1j * k * Z[:H + 1], -(k**2) * Z[:H + 1]]
    sig = []
    for s_ in spec:
        full = np.zeros_like(Z)
        full[:H + 1] = s_
        sig.append(np.fft.irfft(full, n=N, axis=0) * N)
    q, qt, qtt = sig
    tau = 2 * np.pi * np.arange(N) / N
    a = drive(rom, omega, w0)[0]
    r, *_ = time_terms(tensors(rom), q, omega * qt, omega**2 * qtt, a * np.cos(tau), tangents=False,
                       wsdd2=a * np.sin(tau))
    F = np.fft.rfft(r, axis=0) / N
    out = np.empty((2 * H + 1, n))
    out[0] = F[0].real
    out[1::2] = 2 * F[1:H + 1].real
    out[2::2] = -2 * F[1:H + 1].imag
    return out


# --------------------------------------------------------------------------- solving


@dataclass
class HbPoint:
    """A periodic orbit by harmonic balance.

    ``c`` (2H+1, n) coefficients of harmonics of Omega / ``nu`` (nu = 2: a period-doubled
    orbit); ``energy_ratio`` the energy fraction in the highest harmonic; ``exponents`` the 2n
    Floquet exponents, ``multipliers`` exp(lambda nu T) over the orbit's period; ``stable`` all
    exponents in the left half plane (margin :attr:`HbSettings.stability_margin`).
    """

    omega: float
    w0: float
    c: np.ndarray
    converged: bool
    residual: float
    iterations: int
    energy_ratio: float = float("nan")
    exponents: np.ndarray | None = None
    multipliers: np.ndarray | None = None
    stable: bool | None = None
    hill_exponents: np.ndarray | None = None
    nu: int = 1

    @property
    def H(self) -> int:
        return (len(self.c) - 1) // 2

    @property
    def x0(self) -> np.ndarray:
        """(q, q') at t = 0, the shooting state."""
        return state_at(self.c, self.omega / self.nu)

    @property
    def max_multiplier(self) -> float:
        return float(np.max(np.abs(self.multipliers))) if self.multipliers is not None else float("nan")


def harmonic_energy(rom: PolyRom, c: np.ndarray, omega: float) -> np.ndarray:
    """e_k, k = 0..H: a_k^T (K + (k Omega)^2 M0) a_k + b_k^T (...) b_k (the modal energy scale of
    each harmonic; only ratios are used)."""
    H = (len(c) - 1) // 2
    e = np.empty(H + 1)
    e[0] = abs(c[0] @ rom.K @ c[0])
    for m in range(1, H + 1):
        S = rom.K + (m * omega) ** 2 * rom.M0
        e[m] = abs(c[2 * m - 1] @ S @ c[2 * m - 1]) + abs(c[2 * m] @ S @ c[2 * m])
    return e


def energy_ratio(rom: PolyRom, c: np.ndarray, omega: float) -> float:
    """Energy fraction in the two highest retained harmonics (H and H - 1: a system odd in q,
    like the Duffing oscillator, has no even harmonics, and the top one alone would pass the
    test at every even H)."""
    e = harmonic_energy(rom, c, omega)
    return float(e[-2:].sum() / max(e.sum(), 1e-300)) if len(e) > 2 else 1.0


def newton(rom: PolyRom, c0: np.ndarray, omega: float, w0: float, settings: HbSettings | None = None,
           nu: int = 1):
    """Newton's method on R(c) = 0 at fixed (Omega, w0) from c0 (its H is kept; harmonics of
    Omega / ``nu``, see :class:`HbSystem`).

    Returns (c, converged, residual norm, iterations)."""
    settings = settings or HbSettings()
    H = (len(c0) - 1) // 2
    sysm = system(rom, H, nu)
    c = np.array(c0, float)
    scale = np.abs(rom.K).max()
    res, prev = np.inf, np.inf
    for it in range(1, settings.max_newton + 1):
        ev = sysm.evaluate(c, omega, w0)
        res = float(np.linalg.norm(ev.R)) / scale
        try:
            dc = np.linalg.solve(ev.J, -ev.R.ravel())
        except np.linalg.LinAlgError:
            return c, False, res, it
        if not np.all(np.isfinite(dc)):
            return c, False, res, it
        c = c + dc.reshape(c.shape)
        step = float(np.linalg.norm(dc))
        if min(step, newton_error(step, prev)) <= settings.tol * (np.linalg.norm(c) + 1e-300):
            res = float(np.linalg.norm(sysm.evaluate(c, omega, w0, jacobian=False).R)) / scale
            return c, True, res, it
        prev = step
    return c, False, res, settings.max_newton


def newton_error(step: float, prev: float) -> float:
    """Error left after a Newton update of size ``step`` that followed one of size ``prev``,
    assuming quadratic convergence (e_k+1 = C e_k^2 with C estimated from the two steps):
    step^3 / prev^2. Stopping on it saves the last, confirming iteration; only where the
    contraction is quadratic already (step << prev) does it fall below the step itself."""
    if not np.isfinite(prev) or prev <= 0 or step >= 0.5 * prev:
        return np.inf
    return step**3 / prev**2


def hill(rom: PolyRom, c: np.ndarray, omega: float, w0: float, ev: Evaluation | None = None,
         Hs: int | None = None, nu: int = 1):
    """Floquet exponents (2n,) of the orbit c (harmonics of Omega / ``nu``) by Hill's method with
    eigenvector sorting; the multipliers over the orbit's period are exp(2 pi nu lambda / Omega).

    Returns
    -------
    exponents : ndarray complex (2n,)
    spread : float
        Largest |centroid| of the chosen eigenvectors' harmonic weight (near 0 when the
        truncation resolves the perturbations; a value near 1/2 flags an ambiguous choice).
    """
    H = (len(c) - 1) // 2
    n = rom.n
    sysm = system(rom, H, nu)
    if ev is None or ev.tangents is None:
        ev = sysm.evaluate(c, omega, w0)
    J, D1, D2 = sysm.hill_matrices(ev, omega, Hs)
    m = len(J)
    Hs = (m // n - 1) // 2
    A = np.zeros((2 * m, 2 * m))
    A[:m, m:] = np.eye(m)
    A[m:] = -np.linalg.solve(D2, np.hstack([J, D1]))
    lam, V = np.linalg.eig(A)
    p = V[:m].reshape(2 * Hs + 1, n, -1)                        # real-basis components per eigenvector
    # two-sided harmonic weights |z_k|^2, z_{+m} = (a_m - i b_m)/2, z_{-m} = (a_m + i b_m)/2
    a, b = p[1::2], p[2::2]
    w_pos = np.sum(np.abs(a - 1j * b) ** 2, axis=1)              # (H, 2m)
    w_neg = np.sum(np.abs(a + 1j * b) ** 2, axis=1)
    w0_ = 4 * np.sum(np.abs(p[0]) ** 2, axis=0)
    ks = np.arange(1, Hs + 1)[:, None]
    centroid = (np.sum(ks * (w_pos - w_neg), axis=0)) / (w0_ + np.sum(w_pos + w_neg, axis=0))
    pick = np.argsort(np.abs(centroid), kind="stable")[:2 * n]
    return lam[pick], float(np.max(np.abs(centroid[pick])))


def stability(rom: PolyRom, point: HbPoint, settings: HbSettings | None = None,
              ev: Evaluation | None = None) -> HbPoint:
    """Fill in the point's Floquet exponents, multipliers and verdict by ``settings.stability``:
    "floquet" (the monodromy matrix of :func:`monodromy`), "hill" (:func:`hill`) or "both"
    (Hill's exponents kept in ``hill_exponents``, the verdict from the monodromy; the two are
    compared in ``tests/test_hb.py``)."""
    settings = settings or HbSettings()
    T = 2 * np.pi * point.nu / point.omega                      # the orbit's period
    if settings.stability in ("hill", "both"):
        lam, _ = hill(rom, point.c, point.omega, point.w0, ev, nu=point.nu)
        point.hill_exponents = lam
    if settings.stability in ("floquet", "both"):
        mu = np.linalg.eigvals(monodromy(rom, point, ev))
        point.multipliers = mu
        point.exponents = np.log(mu.astype(complex)) / T
    elif settings.stability == "hill":
        point.exponents = lam
        point.multipliers = np.exp(lam * T)
    else:
        raise ValueError(f"stability {settings.stability!r}; expected 'floquet', 'hill' or 'both'")
    point.stable = bool(np.max(np.abs(point.multipliers)) < 1.0 + settings.stability_margin)
    return point


@numba.njit(cache=True)
def _stage_matrices(Ms, KC):
    """B = -M^-1 [Kt Ct] at every stage time (Gaussian elimination with partial pivoting; n <= 8,
    so a loop here beats a batched LAPACK call): the lower block row of A(t)."""
    S, n, m2 = KC.shape
    B = np.empty((S, n, m2))
    for s in range(S):
        M = Ms[s].copy()
        X = KC[s].copy()
        for k in range(n):
            p = k
            for i in range(k + 1, n):
                if abs(M[i, k]) > abs(M[p, k]):
                    p = i
            if p != k:
                for j in range(n):
                    M[k, j], M[p, j] = M[p, j], M[k, j]
                for j in range(m2):
                    X[k, j], X[p, j] = X[p, j], X[k, j]
            for i in range(k + 1, n):
                f = M[i, k] / M[k, k]
                for j in range(k, n):
                    M[i, j] -= f * M[k, j]
                for j in range(m2):
                    X[i, j] -= f * X[k, j]
        for k in range(n - 1, -1, -1):
            for j in range(m2):
                acc = X[k, j]
                for i in range(k + 1, n):
                    acc -= M[k, i] * X[i, j]
                X[k, j] = acc / M[k, k]
                B[s, k, j] = -X[k, j]
    return B


@numba.njit(cache=True)
def _stage(B, Y, K, X, a, Z):
    """K = A (Y + a X) for A = [[0, I], [B]] (B the lower block row (n, 2n)); Y, X, K, Z (2n, 2n),
    Z scratch. Loops without temporaries: for 2n <= 16 the BLAS call overhead would dominate."""
    n, m = B.shape
    for k in range(m):
        for j in range(m):
            Z[k, j] = Y[k, j] + a * X[k, j]
    for i in range(n):
        for j in range(m):
            K[i, j] = Z[n + i, j]
    for i in range(n):
        for j in range(m):
            K[n + i, j] = 0.0
        for k in range(m):
            b = B[i, k]
            for j in range(m):
                K[n + i, j] += b * Z[k, j]


@numba.njit(cache=True)
def _rk4_monodromy(B, h):
    """Phi(T) of Y' = A(t) Y, Y(0) = I, A = [[0, I], [B(t)]], by RK4 with B given at the stage
    times t = k h / 2, k = 0 .. 2 steps (B.shape[0] = 2 steps + 1)."""
    m = B.shape[2]
    steps = (B.shape[0] - 1) // 2
    Phi = np.eye(m)
    K1, K2, K3, K4, Z = (np.zeros((m, m)), np.zeros((m, m)), np.zeros((m, m)), np.zeros((m, m)),
                         np.zeros((m, m)))
    for k in range(steps):
        _stage(B[2 * k], Phi, K1, K4, 0.0, Z)
        _stage(B[2 * k + 1], Phi, K2, K1, 0.5 * h, Z)
        _stage(B[2 * k + 1], Phi, K3, K2, 0.5 * h, Z)
        _stage(B[2 * k + 2], Phi, K4, K3, h, Z)
        for i in range(m):
            for j in range(m):
                Phi[i, j] += (h / 6.0) * (K1[i, j] + 2.0 * K2[i, j] + 2.0 * K3[i, j] + K4[i, j])
    return Phi


@lru_cache(maxsize=64)
def _stage_interpolation(H: int, steps: int, order: int = 3) -> np.ndarray:
    """(2 steps + 1, N) matrix taking samples at N = 2 D + 2 equally spaced times of a trigonometric
    polynomial of degree <= D = (order - 1) H (the tangents Kt, Ct, Mt) to the RK4 stage times."""
    N = tangent_samples(H, order)
    D = (order - 1) * H
    P2 = basis(D, N)[3]
    tau = np.pi * np.arange(2 * steps + 1) / steps
    m = np.arange(1, D + 1)
    Es = np.empty((len(tau), 2 * D + 1))
    Es[:, 0] = 1.0
    Es[:, 1::2] = np.cos(np.outer(tau, m))
    Es[:, 2::2] = np.sin(np.outer(tau, m))
    out = Es @ P2
    out.setflags(write=False)
    return out


#: the fewest RK4 steps of the monodromy per sample of the tangents over the period (8 x (2 (order -
#: 1) H + 2): some 16 steps per cycle of their highest harmonic)
MONODROMY_STEPS_PER_SAMPLE = 8


def monodromy(rom: PolyRom, point: "HbPoint", ev: Evaluation | None = None, steps: int | None = None) -> np.ndarray:
    """Monodromy matrix of the variational equations along the HB orbit over one period, by the
    RK4 of the shooting path (:func:`gmm.dynamics.steps_per_period` steps, and at least
    :data:`MONODROMY_STEPS_PER_SAMPLE` per tangent sample: the tangents' highest harmonic,
    (order - 1) H, sets the RK4 error, which falls as steps^-4; measured on the Y-tree at w0 = 7 mm,
    order 5, H = 18: the critical multiplier is off by 1.2e-3 at 256 steps, 7e-5 at 512 and 4e-6
    at 1024).

    The tangents Kt, Ct, Mt are trigonometric polynomials of degree <= (order - 1) H in tau,
    given exactly by their values at :func:`tangent_samples` times; they are interpolated to the RK4 stage times and
    M(q)^-1 is applied there, so the orbit itself is not integrated (no drift off it)."""
    H, n, nu = point.H, rom.n, point.nu
    if ev is None or ev.tangents is None:
        ev = system(rom, H, nu).evaluate(point.c, point.omega, point.w0)
    N = tangent_samples(H, rom.order)
    steps = steps or max(nu * steps_per_period(rom, point.omega, RomSettings()), MONODROMY_STEPS_PER_SAMPLE * N)
    Kt, Ct, Mt = ev.tangents
    if len(Kt) != N:                      # order 5: the AFT grid is too coarse to interpolate them
        E, E1, E2, _, _ = basis(H, N)
        om, wb = point.omega, point.omega / nu
        tau = 2 * np.pi * np.arange(N) / N
        # a model with its own time_terms (gmm.kinematic) evaluates them; the polynomial ROMs by tensors
        tz = rom if hasattr(rom, "time_terms") else tensors(rom)
        a = drive(rom, om, point.w0)[0]
        _, Kt, Ct, Mt = time_terms(tz, E @ point.c, wb * (E1 @ point.c), wb**2 * (E2 @ point.c),
                                   a * np.cos(nu * tau), wsdd2=a * np.sin(nu * tau))
    G = _stage_interpolation(H, steps, rom.order)
    S = len(G)
    KC = (G @ np.concatenate([Kt, Ct], axis=2).reshape(N, -1)).reshape(S, n, 2 * n)
    Ms = (G @ np.ascontiguousarray(Mt).reshape(N, -1)).reshape(S, n, n)
    return _rk4_monodromy(_stage_matrices(Ms, KC), 2 * np.pi * nu / point.omega / steps)


def solve(rom: PolyRom, omega: float, w0: float, c0: np.ndarray | None = None,
          settings: HbSettings | None = None, *, with_stability: bool = True, nu: int = 1) -> HbPoint:
    """The periodic orbit at (Omega, w0) by harmonic balance from c0 (default the linear orbit;
    with ``nu`` = 2 c0 is needed: the coefficients of a period-doubled orbit's harmonics of
    Omega / 2).

    With ``settings.harmonics == 0`` the number of harmonics starts at ``h_min`` (or c0's) and
    is raised until :func:`energy_ratio` < ``energy_tol`` (or ``h_max``).
    """
    settings = settings or HbSettings()
    H = settings.harmonics or max(settings.h_min, (len(c0) - 1) // 2 if c0 is not None else 0)
    c = linear_coefficients(rom, omega, w0, H) if c0 is None else resize(np.asarray(c0, float), H)
    while True:
        c, ok, res, it = newton(rom, c, omega, w0, settings, nu=nu)
        er = energy_ratio(rom, c, omega / nu)
        if settings.harmonics or not ok or er < settings.energy_tol or H >= settings.h_max:
            break
        H = min(H + max(1, H // 4), settings.h_max)
        c = resize(c, H)
    pt = HbPoint(omega, w0, c, ok, res, it, er, nu=nu)
    if with_stability and ok:
        stability(rom, pt, settings)
    return pt


# --------------------------------------------------------------------------- measures


@lru_cache(maxsize=64)
def _fine_basis(H: int, m: int = 512):
    E, _, _, _, _ = basis(H, m)
    return E


def tip_signal(rom: PolyRom, c: np.ndarray, m: int = 512) -> np.ndarray:
    """The response point tip(q(tau)) at m equally spaced times over one period."""
    H = (len(c) - 1) // 2
    return rom.tip(_fine_basis(H, m) @ c)


def tip_amplitude(rom: PolyRom, c: np.ndarray) -> tuple[float, float]:
    """(amplitude, mean) of the response point: half peak-to-peak and mid-range of tip(q(t)),
    the measures of :func:`validate.signals.extrema`."""
    lo, hi = extrema(tip_signal(rom, c), periodic=True)
    return 0.5 * (hi - lo), 0.5 * (hi + lo)


def max_slope(rom: PolyRom, c: np.ndarray) -> float:
    """Largest beam slope over the orbit (sampled at the AFT times and a fine grid)."""
    H = (len(c) - 1) // 2
    return rom.max_slope(_fine_basis(H, 128) @ c)
