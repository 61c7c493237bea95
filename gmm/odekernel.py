"""Compiled hot path of the ROM dynamics: M(q) q'' = -f(q, q', t) and its Jacobian, fixed-step RK4.

The equations are those of :class:`gmm.rom.PolyRom` with ws(t) = w0 cos(Omega t):
    f = C q' + K q + Q2:qq + Q3:qqq + D2:q'q' + H3:q'q'q + ws''(t) (g + A q),
    M(q) = M0 + M1:q + M2:qq.

:func:`compile_rom` symmetrizes the tensors once (Q2, D2 in their last two axes, Q3 in its last
three, H3 in its velocity pair, M2 in its coordinate pair; the equations are unchanged), which
makes the Jacobian a few contractions:
    df/dq   = K + ws'' A + 2 Q2:q + 3 Q3:qq + H3:q'q'(.) + [M1 + 2 M2:q](.) q''
    df/dq'  = C + 2 D2:q' + 2 H3:q'q
    dq''/dy = -M(q)^-1 [df/dq, df/dq'].

The variational equations Phi' = J(y) Phi are integrated with the same RK4 stages as the state,
so Phi is the exact derivative of the discrete period map (what Newton's method on it needs);
its eigenvalues are the Floquet multipliers.

At order 5 (:attr:`gmm.rom.PolyRom.order`) the forces gain Q5:q^5 + H4:q'q'qq + H5:q'q'qqq +
ws'' A3:qqq and the mass M3:qqq + M4:qqqq; each tensor is symmetrized in its coordinate slots
and contracted with q one slot at a time (T q, then (T q) q, ...), so the Jacobian takes the
intermediate contractions:
    df/dq  += 5 Q5:q^4 + 3 ws'' A3:qq + 2 H4:q'q'q(.) + 3 H5:q'q'qq(.) + [3 M3:qq + 4 M4:qqq](.) q''
    df/dq' += 2 H4:q'qq + 2 H5:q'qqq + C(q) - C,

with the damping C(q) q' (C(q) = C + C1:q + ... + C4:qqqq, contracted like M(q)) adding
[C1 + 2 C2:q + 3 C3:qq + 4 C4:qqq](.) q' to df/dq.

A cubic ROM passes ``high = None``: numba prunes the order-5 branches from that specialization.

Everything per step runs in numba-compiled loops (n <= 8: a few thousand flops per stage at
order 3, ~n^6 at order 5).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from itertools import permutations

import numba
import numpy as np

from .lagrange import sym_all, sym_pairs
from .rom import PolyRom


@dataclass(frozen=True)
class CompiledRom:
    """Contiguous, symmetrized tensors of a PolyRom for the compiled kernels."""

    M0: np.ndarray
    M1: np.ndarray
    M2: np.ndarray
    C: np.ndarray
    K: np.ndarray
    g: np.ndarray
    A: np.ndarray
    Q2: np.ndarray
    Q3: np.ndarray
    D2: np.ndarray
    H3: np.ndarray
    #: the order-5 tensors flattened to (n^(k-1), n), in PolyRom.HIGHER order; None for a cubic
    #: ROM (numba then compiles the kernels without the order-5 branches: no cost at order 3)
    high: tuple | None = None
    #: the second forcing channel (sin(Omega t)) of point forces out of phase (:attr:`PolyRom.g2`):
    #: g2, A2 and A3_2 flattened like high's A3, and a scratch copy of high; empty arrays without one
    g2: np.ndarray = field(default_factory=lambda: np.zeros(0))
    A2: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    A32: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    high_t: tuple | None = None

    @property
    def n(self) -> int:
        return len(self.g)

    def args(self) -> tuple:
        return (self.M0, self.M1, self.M2, self.C, self.K, self.g, self.A, self.Q2, self.Q3, self.D2, self.H3,
                self.high)

    def channel_args(self) -> tuple:
        """The second channel's arguments of :func:`integrate_rk4`."""
        return self.g2, self.A2, self.A32, self.high_t


def _sym_slots(T: np.ndarray, first: int, last: int) -> np.ndarray:
    """T symmetrized over its axes first..last-1 (the coordinate or velocity slots)."""
    axes = list(range(first, last))
    perms = list(permutations(axes))
    out = np.zeros_like(T)
    for p in perms:
        order = list(range(T.ndim))
        order[first:last] = p
        out += np.transpose(T, order)
    return out / len(perms)


def higher_symmetric(rom: PolyRom) -> tuple[np.ndarray, ...]:
    """(M3, M4, A3, Q5, H4, H5, C1, C2, C3, C4) symmetrized in their coordinate slots (and H4, H5
    in their velocity pair): the form the contractions one slot at a time assume."""
    M3, M4, A3, Q5, H4, H5, C1, C2, C3, C4 = rom.higher()
    return (_sym_slots(M3, 2, 5), _sym_slots(M4, 2, 6), _sym_slots(A3, 1, 4), _sym_slots(Q5, 1, 6),
            _sym_slots(sym_pairs(H4, (1, 2)), 3, 5), _sym_slots(sym_pairs(H5, (1, 2)), 3, 6),
            C1, _sym_slots(C2, 2, 4), _sym_slots(C3, 2, 5), _sym_slots(C4, 2, 6))


def compile_rom(rom: PolyRom) -> CompiledRom:
    """Symmetrized contiguous copies of the tensors (the equations are unchanged)."""
    c = np.ascontiguousarray
    n = rom.n
    high = tuple(c(T.reshape(-1, n), float) for T in higher_symmetric(rom)) if rom.order == 5 else None
    second = dict(high_t=high)              # one type for numba: the tuple itself without a channel 2
    if rom.g2 is not None:
        second = dict(g2=c(rom.g2, float), A2=c(rom.A2, float),
                      A32=c(_sym_slots(rom.A32, 1, 4).reshape(-1, n), float) if high is not None else np.zeros((0, 0)),
                      high_t=tuple(T.copy() for T in high) if high is not None else None)
    return CompiledRom(**second, M0=c(rom.M0, float), M1=c(rom.M1, float), M2=c(sym_pairs(rom.M2, (2, 3)), float),
                       C=c(rom.C, float), K=c(rom.K, float), g=c(rom.g, float), A=c(rom.A, float),
                       Q2=c(sym_pairs(rom.Q2, (1, 2)), float), Q3=c(sym_all(rom.Q3, 1), float),
                       D2=c(sym_pairs(rom.D2, (1, 2)), float), H3=c(sym_pairs(rom.H3, (1, 2)), float),
                       high=high)


@numba.njit(cache=True)
def _lu(M, piv):
    """In-place LU with partial pivoting of a small square matrix."""
    n = M.shape[0]
    for k in range(n):
        p = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            if abs(M[i, k]) > big:
                big = abs(M[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = M[k, j]
                M[k, j] = M[p, j]
                M[p, j] = tmp
        inv = 1.0 / M[k, k]
        for i in range(k + 1, n):
            M[i, k] *= inv
            lik = M[i, k]
            for j in range(k + 1, n):
                M[i, j] -= lik * M[k, j]


@numba.njit(cache=True)
def _lu_solve(LU, piv, b):
    """Solve in place for b (n,) or the columns of b (n, m)."""
    n = LU.shape[0]
    m = b.shape[1]
    for k in range(n):
        p = piv[k]
        if p != k:
            for j in range(m):
                tmp = b[k, j]
                b[k, j] = b[p, j]
                b[p, j] = tmp
    for i in range(n):
        for k in range(i):
            lik = LU[i, k]
            for j in range(m):
                b[i, j] -= lik * b[k, j]
    for i in range(n - 1, -1, -1):
        inv = 1.0 / LU[i, i]
        for k in range(i + 1, n):
            uik = LU[i, k]
            for j in range(m):
                b[i, j] -= uik * b[k, j]
        for j in range(m):
            b[i, j] *= inv


@numba.njit(cache=True)
def _mv(T, v):
    """T (rows, n) @ v (n,): one slot of a flattened tensor contracted."""
    rows, n = T.shape
    out = np.empty(rows)
    for i in range(rows):
        acc = 0.0
        for k in range(n):
            acc += T[i, k] * v[k]
        out[i] = acc
    return out


@numba.njit(cache=True)
def _high(q, qd, wdd, high, f, Mq, jac):
    """The order-5 terms at one state: subtracts the forces from f (n, 1), adds M3:qqq + M4:qqqq
    to Mq; returns dmq = [3 M3:qq + 4 M4:qqq] (flattened [s, r, m], to multiply q''_r once it is
    known) and Rh (n, 2n), the rest of d(forces)/d(q, q') (zeros unless ``jac``)."""
    M3, M4, A3, Q5, H4, H5, C1, C2, C3, C4 = high
    n = q.shape[0]
    n2 = n * n
    n3 = n2 * n
    m3 = _mv(_mv(M3, q).reshape((n3, n)), q)                  # M3:qq [s, r, m]
    m4 = _mv(_mv(_mv(M4, q).reshape((n2 * n2, n)), q).reshape((n3, n)), q)   # M4:qqq [s, r, m]
    a2 = _mv(_mv(A3, q).reshape((n2, n)), q)                  # A3:qq [s, m]
    q4 = _mv(_mv(_mv(_mv(Q5, q).reshape((n2 * n2, n)), q).reshape((n3, n)), q).reshape((n2, n)), q)   # Q5:q^4
    h41 = _mv(H4, q)                                          # H4:q [s, j, k, m]
    h42 = _mv(h41.reshape((n3, n)), q)                        # H4:qq [s, j, k]
    h52 = _mv(_mv(H5, q).reshape((n2 * n2, n)), q)            # H5:qq [s, j, k, m]
    h53 = _mv(h52.reshape((n3, n)), q)                        # H5:qqq [s, j, k]
    # C(q) - C = C1:q + C2:qq + C3:qqq + C4:qqqq [s, r], and its q-derivative [s, r, m]
    c2q = _mv(C2, q)
    c3qq = _mv(_mv(C3, q).reshape((n3, n)), q)
    c4qqq = _mv(_mv(_mv(C4, q).reshape((n2 * n2, n)), q).reshape((n3, n)), q)
    cq = _mv(C1, q) + _mv(c2q.reshape((n2, n)), q) + _mv(c3qq.reshape((n2, n)), q) + _mv(c4qqq.reshape((n2, n)), q)
    for s in range(n):
        fs = 0.0
        for m in range(n):
            fs += (q4[s * n + m] + wdd * a2[s * n + m]) * q[m] + cq[s * n + m] * qd[m]
            for k in range(n):
                fs += (h42[(s * n + m) * n + k] + h53[(s * n + m) * n + k]) * qd[m] * qd[k]
        f[s, 0] -= fs
        for r in range(n):
            acc = 0.0
            for m in range(n):
                acc += (m3[(s * n + r) * n + m] + m4[(s * n + r) * n + m]) * q[m]
            Mq[s, r] += acc
    dmq = np.empty(n3)
    for i in range(n3):
        dmq[i] = 3.0 * m3[i] + 4.0 * m4[i]
    Rh = np.zeros((n, 2 * n))
    if jac:
        for s in range(n):
            for m in range(n):
                a = 5.0 * q4[s * n + m] + 3.0 * wdd * a2[s * n + m]
                av = cq[s * n + m]
                for r in range(n):
                    dc = C1[s * n + r, m] + 2.0 * c2q[(s * n + r) * n + m] + 3.0 * c3qq[(s * n + r) * n + m] \
                        + 4.0 * c4qqq[(s * n + r) * n + m]
                    a += dc * qd[r]
                    av += 2.0 * (h42[(s * n + m) * n + r] + h53[(s * n + m) * n + r]) * qd[r]
                    for k in range(n):
                        a += (2.0 * h41[((s * n + r) * n + k) * n + m]
                              + 3.0 * h52[((s * n + r) * n + k) * n + m]) * qd[r] * qd[k]
                Rh[s, m] = a
                Rh[s, n + m] = av
    return dmq, Rh


@numba.njit(cache=True)
def _rhs(y, wdd, M0, M1, M2, C, K, g, A, Q2, Q3, D2, H3, high, dy, jac, J):
    """dy = (q', q'') at state y = (q, q'); if ``jac``, J (n, 2n) = dq''/d(q, q'); ``high``:
    add the order-5 terms (:func:`_high`; M3 .. C4 flattened to (n^(k-1), n))."""
    n = g.shape[0]
    q = y[:n]
    qd = y[n:]
    Mq = np.empty((n, n))
    M2q = np.empty((n, n, n))
    for s in range(n):
        for r in range(n):
            acc = M0[s, r]
            for m in range(n):
                t = 0.0
                for k in range(n):
                    t += M2[s, r, m, k] * q[k]
                M2q[s, r, m] = t
                acc += (M1[s, r, m] + t) * q[m]
            Mq[s, r] = acc
    Q2q = np.empty((n, n))
    Q3qq = np.empty((n, n))
    D2qd = np.empty((n, n))
    H3qqd = np.empty((n, n))
    Hqdqd = np.zeros((n, n))
    f = np.empty((n, 1))
    for s in range(n):
        fs = wdd * g[s]
        for j in range(n):
            fs += C[s, j] * qd[j] + (K[s, j] + wdd * A[s, j]) * q[j]
            a2 = 0.0
            a3 = 0.0
            d2 = 0.0
            h3 = 0.0
            for k in range(n):
                a2 += Q2[s, j, k] * q[k]
                d2 += D2[s, j, k] * qd[k]
                t3 = 0.0
                th = 0.0
                for r in range(n):
                    t3 += Q3[s, j, k, r] * q[r]
                    th += H3[s, j, k, r] * q[r]
                    if jac:
                        Hqdqd[s, r] += H3[s, j, k, r] * qd[j] * qd[k]
                a3 += t3 * q[k]
                h3 += th * qd[k]
            Q2q[s, j] = a2
            Q3qq[s, j] = a3
            D2qd[s, j] = d2
            H3qqd[s, j] = h3
            fs += (a2 + a3) * q[j] + (d2 + h3) * qd[j]
        f[s, 0] = -fs
    dmq = g                              # placeholders (views): the cubic path allocates nothing
    Rh = J
    if high is not None:
        dmq, Rh = _high(q, qd, wdd, high, f, Mq, jac)
    piv = np.empty(n, np.int64)
    _lu(Mq, piv)
    _lu_solve(Mq, piv, f)
    for i in range(n):
        dy[i] = qd[i]
        dy[n + i] = f[i, 0]
    if jac:
        R = np.empty((n, 2 * n))
        for s in range(n):
            for m in range(n):
                a = K[s, m] + wdd * A[s, m] + 2.0 * Q2q[s, m] + 3.0 * Q3qq[s, m] + Hqdqd[s, m]
                for r in range(n):
                    a += (M1[s, r, m] + 2.0 * M2q[s, r, m]) * f[r, 0]
                R[s, m] = -a
                R[s, n + m] = -(C[s, m] + 2.0 * D2qd[s, m] + 2.0 * H3qqd[s, m])
        if high is not None:
            for s in range(n):
                for m in range(n):
                    a = Rh[s, m]
                    for r in range(n):
                        a += dmq[(s * n + r) * n + m] * f[r, 0]
                    R[s, m] -= a
                    R[s, n + m] -= Rh[s, n + m]
        _lu_solve(Mq, piv, R)
        for s in range(n):
            for m in range(2 * n):
                J[s, m] = R[s, m]


@numba.njit(cache=True)
def _var_rhs(J, P, n, dP):
    """dP = [[0, I], [J]] P for the variational matrix P (2n, k)."""
    kcols = P.shape[1]
    for i in range(n):
        for c in range(kcols):
            dP[i, c] = P[n + i, c]
    for i in range(n):
        for c in range(kcols):
            acc = 0.0
            for m in range(2 * n):
                acc += J[i, m] * P[m, c]
            dP[n + i, c] = acc


@numba.njit(cache=True)
def _mix(c, s, X, X2, out):
    """out = c X + s X2 (arrays of one shape, flattened)."""
    a, b, o = X.ravel(), X2.ravel(), out.ravel()
    for i in range(o.shape[0]):
        o[i] = c * a[i] + s * b[i]


@numba.njit(cache=True)
def _channels(t, Om, amp, g, A, g2, A2, A32, high, gt, At, high_t):
    """(ws'', g, A, high) for _rhs at time t: with a second forcing channel (g2 non-empty) the
    tensors cos(Om t) (g, A, A3) + sin(Om t) (g2, A2, A3_2) into gt, At, high_t under ws'' = amp;
    otherwise ws'' = amp cos(Om t) and the tensors themselves (the floats of one channel)."""
    if g2.shape[0] == 0:
        return amp * np.cos(Om * t), g, A, high
    c, s = np.cos(Om * t), np.sin(Om * t)
    _mix(c, s, g, g2, gt)
    _mix(c, s, A, A2, At)
    if high is not None and high_t is not None:
        _mix(c, s, high[2], A32, high_t[2])
    return amp, gt, At, high_t


@numba.njit(cache=True)
def integrate_rk4(y0, t0, h, nsteps, amp, Om, variational, out, M0, M1, M2, C, K, g, A, Q2, Q3, D2, H3,
                  high, g2, A2, A32, high_t):
    """Fixed-step classical RK4 from (t0, y0) for ``nsteps`` steps of size h, with the forcing's
    time function ws''(t) = amp cos(Om t) (:func:`gmm.rom.drive`) on (g, A, A3), and a second
    channel amp sin(Om t) on (g2, A2, A32) unless g2 is empty (:attr:`gmm.rom.PolyRom.g2`;
    ``high_t`` a scratch copy of ``high``).

    Stores the state at every step in ``out`` (nsteps + 1, 2n) (pass an array of shape
    (1, 2n) to store nothing). Returns (y_end, Phi) with Phi the (2n, 2n) derivative of y_end
    with respect to y0 if ``variational`` (else the identity).
    """
    n = g.shape[0]
    N = 2 * n
    y = y0.copy()
    P = np.eye(N)
    k1, k2, k3, k4 = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    yt = np.empty(N)
    J1, J2, J3, J4 = np.empty((n, N)), np.empty((n, N)), np.empty((n, N)), np.empty((n, N))
    P1, P2, P3, P4 = np.empty((N, N)), np.empty((N, N)), np.empty((N, N)), np.empty((N, N))
    Pt = np.empty((N, N))
    gt, At = np.empty(n), np.empty((n, n))
    store = out.shape[0] == nsteps + 1
    if store:
        out[0, :] = y
    for step in range(nsteps):
        t = t0 + step * h
        w1, ga, Aa, ha = _channels(t, Om, amp, g, A, g2, A2, A32, high, gt, At, high_t)
        _rhs(y, w1, M0, M1, M2, C, K, ga, Aa, Q2, Q3, D2, H3, ha, k1, variational, J1)
        for i in range(N):
            yt[i] = y[i] + 0.5 * h * k1[i]
        w2, ga, Aa, ha = _channels(t + 0.5 * h, Om, amp, g, A, g2, A2, A32, high, gt, At, high_t)
        _rhs(yt, w2, M0, M1, M2, C, K, ga, Aa, Q2, Q3, D2, H3, ha, k2, variational, J2)
        if variational:
            _var_rhs(J1, P, n, P1)
            for i in range(N):
                for j in range(N):
                    Pt[i, j] = P[i, j] + 0.5 * h * P1[i, j]
            _var_rhs(J2, Pt, n, P2)
        for i in range(N):
            yt[i] = y[i] + 0.5 * h * k2[i]
        _rhs(yt, w2, M0, M1, M2, C, K, ga, Aa, Q2, Q3, D2, H3, ha, k3, variational, J3)
        if variational:
            for i in range(N):
                for j in range(N):
                    Pt[i, j] = P[i, j] + 0.5 * h * P2[i, j]
            _var_rhs(J3, Pt, n, P3)
        for i in range(N):
            yt[i] = y[i] + h * k3[i]
        w4, ga, Aa, ha = _channels(t + h, Om, amp, g, A, g2, A2, A32, high, gt, At, high_t)
        _rhs(yt, w4, M0, M1, M2, C, K, ga, Aa, Q2, Q3, D2, H3, ha, k4, variational, J4)
        if variational:
            for i in range(N):
                for j in range(N):
                    Pt[i, j] = P[i, j] + h * P3[i, j]
            _var_rhs(J4, Pt, n, P4)
            for i in range(N):
                for j in range(N):
                    P[i, j] += h / 6.0 * (P1[i, j] + 2.0 * P2[i, j] + 2.0 * P3[i, j] + P4[i, j])
        for i in range(N):
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if store:
            out[step + 1, :] = y
    return y, P


def rhs(crom: CompiledRom, y, wdd: float, jac: bool = False):
    """(dy, J) of the compiled right-hand side at one state (for tests and diagnostics)."""
    n = crom.n
    dy = np.empty(2 * n)
    J = np.zeros((n, 2 * n))
    _rhs(np.ascontiguousarray(y, float), float(wdd), *crom.args(), dy, jac, J)
    return dy, J
