"""Harmonic balance of the corotational FE model: its periodic orbits as truncated Fourier series.

The equations of motion in the frame translating with the base (:mod:`.dynamics`),

    M q'' + D q' + f_int(q) = -ws''(t) M T = w0 Omega^2 cos(Omega t) M T,            (1)

have a constant mass M and damping D (:mod:`.element`): only the internal force is nonlinear.
A case driven by point forces has the load Re(F L exp(i Omega t)) in place of the right side of
(1), its cos and sin parts in rows e_1 and e_2 of (2) (:meth:`.model.CorotationalModel.load`).
In tau = Omega t every coordinate gets H harmonics, q_i(tau) = sum_k c_ki e_k(tau) with the real
basis of :mod:`validate.fourier` (e_0 = 1, e_2m-1 = cos m tau, e_2m = sin m tau), and the Galerkin
projection of (1) onto the same harmonics is

    R(c) = Omega^2 (Dm^2 c) M + Omega (Dm c) D + P f_int(E c) - w0 Omega^2 e_1 (M T)^T = 0,     (2)

Dm the derivative on coefficients, E the samples of the basis at N times per period and P its
projector. f_int and its tangent K_t are evaluated at the N samples by the compiled element loop
(alternating frequency-time, AFT); the Jacobian is analytic,

    dR/dc: the block (i, j) of coordinates is  Omega^2 M_ij Dm^2 + Omega D_ij Dm + P diag(K_t,ij(tau)) E,

a (2H+1)-square block wherever K_t, M or D couple i and j (one element). Ordered coordinate-major
(unknown i (2H+1) + k), it is a tree of dense node blocks, factored block by block along the
mesh's node tree (:mod:`.blocklu`); no dense factorization of the whole system.
dR/dOmega = 2 Omega (Dm^2 c) M + (Dm c) D - 2 w0 Omega e_1 (M T)^T, dR/dw0 = -Omega^2 e_1 (M T)^T.

Aliasing. The corotational f_int is analytic but not polynomial; in the stretch and the rotations
of an element it is cubic to leading order (the shallow-arch strain is quadratic in the local
rotations), with higher powers of the rotation in the chord's turning. N = :func:`n_samples`
(8H + 2, a seventh-degree polynomial's exact rule, at least 64) leaves the balance of the
retained harmonics unchanged by doubling N to round-off on the T-beam at its peak
(``tests/test_fe_hb.py``).

Stability (Hill's method). A perturbation exp(lambda t) p(tau) of the orbit obeys the quadratic
eigenproblem (dR/dc + lambda D1 + lambda^2 D2) p = 0 with D1 = D x I + 2 Omega M x Dm and
D2 = M x I (constant, as M and D are). Its eigenvalues are the Floquet exponents, each repeated
as lambda + i k Omega. Those nearest zero are the physical copies of the modes the orbit can
destabilize: a fold crosses at lambda = 0, a Neimark-Sacker pair at +-i omega mod Omega, period
doubling at i Omega / 2. They are found by shift-invert Arnoldi at sigma = 0 (ARPACK), whose
operator needs only solves with dR/dc -- the Newton factorization already made -- so stability
costs a few dozen back-substitutions. Of the eigenvalues returned, the copy of each exponent
centred on the harmonic 0 (the harmonic-weight centroid of its eigenvector nearest zero,
Lazarus & Thomas, C. R. Mecanique 338 (2010) 510) is kept. Modes far above H Omega (the axial and
high bending modes) have no copy near zero: their exponents are the linearization's (damped, or
for the axial modes undamped by (13)), which an orbit cannot move across the imaginary axis
without a parametric resonance omega_k ~ m Omega / 2 that the truncation would resolve.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from numba import njit

from validate.continuation import Factor, border_layout
from validate.fourier import basis, fine_basis, resize
from validate.signals import extrema

from .assembly import assemble_internal, band_to_dense
from .blocklu import block_plan
from .mesh import NCOORD
from .modal import solve_modes
from .model import CorotationalModel

#: the fewest AFT samples per period (a low H still samples the chord's rotation finely)
MIN_SAMPLES = 64


def n_samples(H: int) -> int:
    """AFT samples per period: the exact rule of a seventh-degree force, 8H + 2 (module docstring),
    and at least :data:`MIN_SAMPLES`."""
    return max(MIN_SAMPLES, 8 * H + 2)


@njit(cache=True)
def sample_forces(Q, ref, prop, edof, F, Kb, tangent):
    """f_int and (if ``tangent``) its banded tangent at every sample: Q (N, n) -> F (N, n),
    Kb (N, n, b + 1) (lower band, :mod:`.assembly` storage; overwritten). Without the tangent Kb
    may have one sample (it is not touched)."""
    for t in range(Q.shape[0]):
        if tangent:
            Kb[t, :, :] = 0.0
            assemble_internal(Q[t], ref, prop, edof, F[t], Kb[t], 1.0, True)
        else:
            assemble_internal(Q[t], ref, prop, edof, F[t], Kb[0], 0.0, False)


def block_recipe(H: int):
    """How the block P diag(f) E of a sampled coefficient f(tau) is made of f's Fourier sums
    C_p = 1/N sum_t f cos(p tau_t), S_p = 1/N sum_t f sin(p tau_t), p = 0..2H: with the products of
    the real basis (cos m cos n = [cos(m-n) + cos(m+n)] / 2, ...) every entry is a signed sum of at
    most two C's and two S's (the projector's weight 2/N times the 1/2). Returns the (Nh, Nh)
    arrays (iC1, sC1, iC2, sC2, iS1, sS1, iS2, sS2) of indices p and signs."""
    Nh = 2 * H + 1
    out = np.zeros((8, Nh, Nh))
    out[1::2] = 0.0

    def freq(k):
        return (0, "1") if k == 0 else ((k + 1) // 2, "c" if k % 2 else "s")

    for k in range(Nh):
        m, a = freq(k)
        for l in range(Nh):
            n, b = freq(l)
            terms = []                                    # (kind, p, sign) with p possibly negative
            if a == "1" and b == "1":
                terms = [("C", 0, 1.0)]
            elif a == "1":
                terms = [("C" if b == "c" else "S", n, 1.0)]
            elif b == "1":
                terms = [("C" if a == "c" else "S", m, 2.0)]
            elif a == "c" and b == "c":
                terms = [("C", m - n, 1.0), ("C", m + n, 1.0)]
            elif a == "s" and b == "s":
                terms = [("C", m - n, 1.0), ("C", m + n, -1.0)]
            elif a == "c" and b == "s":
                terms = [("S", m + n, 1.0), ("S", m - n, -1.0)]
            else:
                terms = [("S", m + n, 1.0), ("S", m - n, 1.0)]
            c_i = s_i = 0
            for kind, p, sign in terms:
                if kind == "S" and p < 0:                 # S_-p = -S_p
                    p, sign = -p, -sign
                p = abs(p)                                # C_-p = C_p
                if kind == "C":
                    out[0 + 2 * c_i, k, l], out[1 + 2 * c_i, k, l] = p, sign
                    c_i += 1
                else:
                    out[4 + 2 * s_i, k, l], out[5 + 2 * s_i, k, l] = p, sign
                    s_i += 1
    idx = np.ascontiguousarray(out[0::2].astype(np.int64))
    sgn = np.ascontiguousarray(out[1::2])
    return idx, sgn


@njit(cache=True)
def fill_jacobian(C, S, idx, sgn, M_low, D_low, om2, om, Dm2, Dm, start, data):
    """dR/dx in CSC storage: for every coupled pair p (i >= j) and every harmonic pair (k, l), the
    entry of P diag(K_t) E from the Fourier sums C, S (pairs, 2H + 1) by the recipe of
    :func:`block_recipe`, plus Omega^2 M Dm^2 + Omega D Dm. The block (j, i) has the same entries
    (K_t, M, D symmetric), so each is computed once and written to both: to data[start[p, l] + k]
    and data[start[npairs + p, l] + k] (that row of ``start`` negative on the diagonal). Column l of a
    block is one run of its CSC column, written in order; the recipe and Dm, Dm2 come transposed
    ([l, k]) to be read in that order too."""
    Nh = idx.shape[1]
    npairs = C.shape[0]
    buf = np.empty(Nh)
    for p in range(npairs):
        mq, dq = om2 * M_low[p], om * D_low[p]
        for l in range(Nh):
            for k in range(Nh):
                v = (sgn[0, l, k] * C[p, idx[0, l, k]] + sgn[1, l, k] * C[p, idx[1, l, k]]
                     + sgn[2, l, k] * S[p, idx[2, l, k]] + sgn[3, l, k] * S[p, idx[3, l, k]])
                buf[k] = v + mq * Dm2[l, k] + dq * Dm[l, k]
            at = start[p, l]
            for k in range(Nh):
                data[at + k] = buf[k]
            at = start[npairs + p, l]
            if at >= 0:
                for k in range(Nh):
                    data[at + k] = buf[k]


class FeHbSystem:
    """The balance (2) of one corotational model with H harmonics of Omega / ``nu``: nu = 2 for a
    period-doubled orbit, whose base motion is then harmonic nu (row e_nu of (2), and Omega / nu
    in place of Omega wherever (2) differentiates in time).

    Unknowns x are coordinate-major: x[i (2H+1) + k] = c[k, i], c (2H+1, n) the coefficients of
    the free coordinates (:mod:`validate.fourier`).
    """

    def __init__(self, model: CorotationalModel, H: int, N: int | None = None, nu: int = 1):
        if H < 1:
            raise ValueError(f"harmonics H = {H}: expected at least 1")
        if not 1 <= nu <= H:
            raise ValueError(f"nu {nu}: expected 1 <= nu <= H = {H} (the base motion is harmonic nu)")
        self.model, self.H, self.nu = model, int(H), int(nu)
        mesh = model.mesh
        self.n, self.Nh = mesh.n, 2 * self.H + 1
        self.N = int(N or n_samples(self.H))
        if self.N < 2 * self.H + 2:
            raise ValueError(f"AFT samples N = {self.N} for H = {self.H}: expected at least 2H + 2 = {2 * self.H + 2}")
        self.E, self.E1, self.E2, self.P, self.Dm = basis(self.H, self.N)
        self.Dm2 = self.Dm @ self.Dm
        self.M = band_to_dense(model.asm.Mb)
        self.D = band_to_dense(model.asm.Db)
        self.MT = model.asm.mass_times(mesh.translation(model.along))
        self.K0 = band_to_dense(model.asm.internal(np.zeros(self.n))[1])
        self._pattern(mesh)

    # ------------------------------------------------------------------ sparsity
    def _pattern(self, mesh) -> None:
        """The coupled coordinate pairs (i >= j) in band storage and the CSC layout of dR/dc."""
        n, b, Nh = self.n, mesh.band, self.Nh
        e = np.asarray(mesh.edof, np.int64)
        i, j = np.repeat(e, e.shape[1], axis=1).ravel(), np.tile(e, (1, e.shape[1])).ravel()
        keep = (i >= j) & (j >= 0)
        # with the diagonal: point masses on otherwise free nodes
        low = np.unique(np.concatenate([np.stack([i[keep], j[keep]], 1), np.repeat(np.arange(n), 2).reshape(n, 2)]),
                        axis=0)
        self.low = low
        self.band_index = low[:, 0] * (b + 1) + (b - (low[:, 0] - low[:, 1]))   # into Kb (n, b+1) flattened
        self.M_low = self.M[low[:, 0], low[:, 1]]
        self.D_low = self.D[low[:, 0], low[:, 1]]
        # every block of the full symmetric pattern is its lower partner's (K_t, M, D symmetric)
        off = low[:, 0] != low[:, 1]
        bi = np.concatenate([low[:, 0], low[off, 1]])
        bj = np.concatenate([low[:, 1], low[off, 0]])
        src = np.concatenate([np.arange(len(low)), np.nonzero(off)[0]])
        # the coordinate pattern (bi, bj) in CSC order, each entry a dense (Nh, Nh) block: a
        # coordinate column j of c_j blocks makes Nh columns of c_j Nh rows, the block of rank r
        # among them filling rows r Nh .. r Nh + Nh - 1 of each
        order = np.lexsort((bi, bj))
        bi, bj, src = bi[order], bj[order], src[order]
        counts = np.bincount(bj, minlength=n)
        first = np.concatenate([[0], np.cumsum(counts)])              # each coordinate column's first block
        rank = np.arange(len(bj)) - first[bj]
        col_start = Nh * Nh * first[bj][:, None] + np.arange(Nh)[None, :] * (counts[bj] * Nh)[:, None]
        # by coupled pair: row p the block of the pair p, row len(low) + p its mirror's (-1: none)
        start = np.full((2 * len(low), Nh), -1, dtype=np.int64)
        start[np.where(order < len(low), src, len(low) + src)] = col_start + (rank * Nh)[:, None]
        self._start = start
        self._indices = self._column_rows(bi, first, counts, Nh)
        self._indptr = np.concatenate([[0], np.cumsum(np.repeat(counts * Nh, Nh))]).astype(np.int32)
        self._layout = border_layout(self._indices, self._indptr)
        self._blocks = block_plan(self._indices, self._indptr, NCOORD * Nh)
        idx, sgn = block_recipe(self.H)
        # transposed to (.., l, k), the order fill_jacobian reads them in
        self._recipe = (np.ascontiguousarray(idx.transpose(0, 2, 1)), np.ascontiguousarray(sgn.transpose(0, 2, 1)))
        self._DmT, self._Dm2T = np.ascontiguousarray(self.Dm.T), np.ascontiguousarray(self.Dm2.T)

    @staticmethod
    def _column_rows(bi, first, counts, Nh) -> np.ndarray:
        """CSC row indices: every column (j, l) lists the rows bi Nh + k of coordinate column j's
        blocks in order (the same for its Nh columns)."""
        out = []
        for j in range(len(counts)):
            r = (bi[first[j]:first[j + 1]][:, None] * Nh + np.arange(Nh)[None, :]).ravel()
            out.append(np.tile(r, Nh))
        return np.concatenate(out).astype(np.int32)

    @property
    def size(self) -> int:
        return self.n * self.Nh

    # ------------------------------------------------------------------ layout
    def coefficients(self, x: np.ndarray) -> np.ndarray:
        """c (2H+1, n) of the unknowns x."""
        return np.asarray(x, float).reshape(self.n, self.Nh).T

    def unknowns(self, c: np.ndarray) -> np.ndarray:
        """x of coefficients c (2H'+1, n), truncated or padded to this system's H."""
        return np.ascontiguousarray(resize(c, self.H).T).ravel()

    # ------------------------------------------------------------------ evaluation
    def samples(self, c: np.ndarray, tangent: bool):
        """(q, f_int, Kb) at the N samples."""
        mesh = self.model.mesh
        Q = np.ascontiguousarray(self.E @ c)
        F = np.empty_like(Q)
        Kb = np.empty((self.N, self.n, mesh.band + 1)) if tangent else np.empty((1, self.n, mesh.band + 1))
        sample_forces(Q, mesh.ref, mesh.prop, mesh.edof, F, Kb, tangent)
        return Q, F, Kb

    def evaluate(self, x: np.ndarray, omega: float, w0: float, *, jacobian: bool = True) -> "FeHbEvaluation":
        """R (2), and with ``jacobian`` dR/dx (scipy CSC), dR/dOmega and dR/dw0, all coordinate-major."""
        c = self.coefficients(x)
        _, F, Kb = self.samples(c, jacobian)
        wb, f = omega / self.nu, 2 * self.nu - 1         # the basis' frequency; the base motion's row
        R = wb**2 * (self.Dm2 @ c) @ self.M + wb * (self.Dm @ c) @ self.D + self.P @ F
        L, L_om, L_w0 = self.model.load(omega, w0)
        R[f] -= L.real                                   # Re(L exp(i Omega t)): cos and sin rows
        R[f + 1] += L.imag
        load = float(np.max(np.abs(L)))
        if not jacobian:
            return FeHbEvaluation(self._flat(R), load_scale=load)
        # the Fourier sums of every sampled tangent entry, then the blocks straight into CSC order
        Z = np.fft.rfft(Kb.reshape(self.N, -1)[:, self.band_index], axis=0) / self.N
        C, S = np.ascontiguousarray(Z.real.T), np.ascontiguousarray(-Z.imag.T)
        data = np.empty(len(self._indices))
        idx, sgn = self._recipe
        fill_jacobian(C, S, idx, sgn, self.M_low, self.D_low, wb**2, wb, self._Dm2T, self._DmT, self._start, data)
        J = sp.csc_matrix((data, self._indices, self._indptr), shape=(self.size, self.size))
        J.has_canonical_format = True           # rows sorted by the pattern's lexsort
        J.border_layout, J.block_plan = self._layout, self._blocks
        R_om = (2 * wb * (self.Dm2 @ c) @ self.M + (self.Dm @ c) @ self.D) / self.nu
        R_om[f] -= L_om.real
        R_om[f + 1] += L_om.imag
        R_w0 = np.zeros_like(R)
        R_w0[f], R_w0[f + 1] = -L_w0.real, L_w0.imag
        return FeHbEvaluation(self._flat(R), J, self._flat(R_om), self._flat(R_w0), load_scale=load)

    def _flat(self, R: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(R.T).ravel()

    # ------------------------------------------------------------------ linear limit
    def linear(self, omega: float, w0: float) -> np.ndarray:
        """x of the linear steady orbit (K0 - Omega^2 M + i Omega D) Q = L (w0 Omega^2 M T, or the
        point forces' load)."""
        Z = self.K0 - omega**2 * self.M + 1j * omega * self.D
        Q = np.linalg.solve(Z, self.model.load(omega, w0)[0])
        c = np.zeros((self.Nh, self.n))
        c[2 * self.nu - 1], c[2 * self.nu] = Q.real, -Q.imag
        return self.unknowns(c)

    # ------------------------------------------------------------------ stability
    def hill_operators(self, omega: float):
        """D1 = D x I + 2 Omega M x Dm and D2 = M x I of Hill's problem, coordinate-major (CSC)."""
        if not hasattr(self, "_hill"):
            I = sp.identity(self.Nh, format="csr")
            M, D = sp.csr_matrix(self.M), sp.csr_matrix(self.D)
            self._hill = (sp.kron(D, I).tocsc(), sp.kron(M, sp.csr_matrix(self.Dm)).tocsc(), sp.kron(M, I).tocsc())
        DI, MDm, MI = self._hill
        return DI + 2 * (omega / self.nu) * MDm, MI


@dataclass
class FeHbEvaluation:
    """Residual R and, if asked, dR/dx (sparse), dR/dOmega and dR/dw0 (coordinate-major);
    ``load_scale`` the load's largest nodal force (w0 Omega^2 max|M T| of base motion)."""

    R: np.ndarray
    J: sp.csc_matrix | None = None
    R_omega: np.ndarray | None = None
    R_w0: np.ndarray | None = None
    load_scale: float = 1.0


def hill_exponents(system: FeHbSystem, omega: float, solver, k: int | None = None):
    """The Floquet exponents of an orbit by Hill's method (module docstring): one copy of each, the
    one in the strip |Im lambda| <= Omega / 2.

    Parameters
    ----------
    solver : an object whose ``solve(r)`` solves dR/dx x = r at the orbit (its
        :class:`validate.continuation.Factor`);
    k : eigenvalues nearest zero to compute (default: the strip's, two per linear mode below
        (H + 1/2) Omega, and 6 more).

    Returns
    -------
    ndarray complex
        The exponents in the strip, by decreasing real part; where one is near the axis, only those
        the truncation resolves (:data:`EDGE_WEIGHT`).
    """
    n, Nh = system.n, system.Nh
    m = n * Nh
    D1, D2 = system.hill_operators(omega)
    omega = omega / system.nu              # the basis' frequency: the strip and the period are its

    # companion form of the quadratic problem: [0 I; -J -D1] y = lambda [I 0; 0 D2] y; with
    # sigma = 0 its shift-invert operator is y = (u, w) -> (x, u), J x = -(D1 u + D2 w)
    def op(y):
        u, w = y[:m], y[m:]
        return np.concatenate([-solver.solve(D1 @ u + D2 @ w), u])

    A = spl.LinearOperator((2 * m, 2 * m), matvec=op, dtype=float)
    k = min(k or 2 * _modes_in_strip(system, omega) + 6, 2 * m - 2)
    kw = {"k": k, "which": "LM", "v0": np.ones(2 * m), "tol": 1e-10, "maxiter": 100 * k}
    mu, V = spl.eigs(A, **kw)                 # the Ritz vectors cost little beside the iteration
    lam = 1.0 / mu
    if np.max(lam.real) * 2 * np.pi / omega > -CRITICAL_GROWTH:
        # an exponent near or across the axis: keep only those the truncation resolves (a spurious
        # one of Hill's truncated problem puts ~10 % of its eigenvector in the highest harmonics,
        # a physical one < 1e-6)
        w = np.sum(np.abs(V[:m].reshape(n, Nh, -1)) ** 2, axis=0)
        lam = lam[w[-4:].sum(axis=0) <= EDGE_WEIGHT * w.sum(axis=0)]
    lam = lam[np.abs(lam.imag) <= 0.5 * omega * (1 + 1e-9)]
    return lam[np.argsort(-lam.real)]


#: an exponent whose growth per period exceeds -this is checked for its resolution
CRITICAL_GROWTH = 1e-3
#: the largest share of an exponent's eigenvector in the two highest harmonics (cos and sin) for
#: it to count as resolved by the truncation
EDGE_WEIGHT = 1e-2


def _modes_in_strip(system: FeHbSystem, omega: float) -> int:
    """Linear modes below (H + 1/2) Omega: those with a Hill copy in the strip."""
    om = _LOW_MODES.get(id(system.model))
    if om is None or om[0] is not system.model:
        om = (system.model, solve_modes(system.model, min(40, system.n))[0])
        _LOW_MODES[id(system.model)] = om
    return int(np.sum(om[1] < (system.H + 0.5) * omega))


_LOW_MODES: dict = {}


# ---------------------------------------------------------------------- measures


def harmonic_energy(system: FeHbSystem, c: np.ndarray, omega: float) -> np.ndarray:
    """e_k, k = 0..H: a_k^T (K0 + (k Omega)^2 M) a_k + b_k^T (...) b_k, the energy scale of each
    harmonic of the orbit c (as :func:`gmm.hb.harmonic_energy` measures a ROM's; only ratios
    are used)."""
    H = (len(c) - 1) // 2
    K0c = c @ system.K0
    Mc = c @ system.M
    kin = np.einsum("ki,ki->k", c, Mc)
    pot = np.einsum("ki,ki->k", c, K0c)
    m = np.arange(1, H + 1)
    e = np.empty(H + 1)
    e[0] = abs(pot[0])
    e[1:] = np.abs(pot[1::2] + pot[2::2] + (m * omega) ** 2 * (kin[1::2] + kin[2::2]))
    return e


def energy_ratio(system: FeHbSystem, c: np.ndarray, omega: float) -> float:
    """Energy fraction in the two highest retained harmonics (the ROMs' test,
    :func:`gmm.hb.energy_ratio`)."""
    e = harmonic_energy(system, c, omega)
    return float(e[-2:].sum() / max(e.sum(), 1e-300)) if len(e) > 2 else 1.0



def response_dofs(model: CorotationalModel) -> tuple[np.ndarray, np.ndarray]:
    """Free coordinates (x, y) of the response point (the case's ``[response]`` beam end) and the
    unit direction of the channel (the beam's normal): tip = n . (q_x, q_y)."""
    case = model.case
    bm = model.beam(case.response.beam if case.response is not None else model.beams[-1].name)
    node = bm.nodes[-1]
    return np.array([model.mesh.dof[node, 0], model.mesh.dof[node, 1]], dtype=np.int64), np.asarray(bm.normal, float)


def tip_coefficients(model: CorotationalModel, c: np.ndarray) -> np.ndarray:
    """(2H+1,) coefficients of the response channel."""
    dofs, nrm = response_dofs(model)
    return c[:, dofs] @ nrm


def tip_amplitude(model: CorotationalModel, c: np.ndarray) -> tuple[float, float]:
    """(amplitude, mean) of the response channel over the orbit: half peak-to-peak and mid-range of
    its values at 512 times per period (:func:`validate.signals.extrema`, the estimator of the
    transient runs)."""
    H = (len(c) - 1) // 2
    lo, hi = extrema(fine_basis(H) @ tip_coefficients(model, c), periodic=True)
    return 0.5 * (hi - lo), 0.5 * (hi + lo)


def max_slope(model: CorotationalModel, c: np.ndarray, samples: int = 128) -> float:
    """Largest rotation |theta| of any node over the orbit (rad): the beam slope of the ROMs'
    credibility limit, measured on the FE."""
    mesh = model.mesh
    rot = mesh.dof[:, 2][mesh.dof[:, 2] >= 0]
    H = (len(c) - 1) // 2
    return float(np.max(np.abs(fine_basis(H, samples) @ c[:, rot])))


@dataclass
class FeHbPoint:
    """A periodic orbit of the corotational model by harmonic balance."""

    omega: float
    w0: float
    c: np.ndarray = field(repr=False)
    converged: bool
    residual: float
    iterations: int
    exponents: np.ndarray | None = None
    stable: bool | None = None
    wall_time: float = 0.0
    #: c holds harmonics of Omega / nu; the multipliers are over the orbit's period nu 2 pi / Omega
    nu: int = 1

    @property
    def H(self) -> int:
        return (len(self.c) - 1) // 2

    @property
    def multipliers(self) -> np.ndarray | None:
        return None if self.exponents is None else np.exp(self.exponents * 2 * np.pi * self.nu / self.omega)


#: the largest Newton update relative to |x| (longer ones are shortened to it)
MAX_STEP = 0.5


def newton(system: FeHbSystem, x0: np.ndarray, omega: float, w0: float, *, tol: float = 1e-10,
           max_iter: int = 25):
    """Newton on R(x) = 0 at fixed (Omega, w0) from x0.

    Converged when the update is below ``tol`` relative to |x| (a length scale for the
    displacements, 1 rad-equivalent for rotations, as every coordinate's coefficient norm).

    Returns (x, converged, residual (max |R| / the largest nodal load), iterations, lu)."""
    x = np.array(x0, float)
    scale = max(float(np.max(np.abs(system.model.load(omega, max(abs(w0), 1e-300))[0]))), 1e-300)
    lu = None
    prev = np.inf
    for it in range(1, max_iter + 1):
        ev = system.evaluate(x, omega, w0)
        try:
            lu = Factor(ev.J)
            dx = lu.solve(-ev.R)
        except (RuntimeError, np.linalg.LinAlgError):
            return x, False, float(np.max(np.abs(ev.R))) / scale, it, None
        if not np.all(np.isfinite(dx)):
            return x, False, float("inf"), it, None
        size, cap = np.linalg.norm(dx), MAX_STEP * max(np.linalg.norm(x), 1e-300)
        if size > cap:                       # far from the orbit: a damped step, not a jump away
            dx *= cap / size
        x = x + dx
        step = np.linalg.norm(dx)
        # converged; or stalled at the round-off floor of a near-singular J just above tol
        if step <= tol * max(np.linalg.norm(x), 1e-300) or (
                step <= 1e3 * tol * np.linalg.norm(x) and step >= 0.5 * prev):
            R = system.evaluate(x, omega, w0, jacobian=False).R
            return x, True, float(np.max(np.abs(R))) / scale, it, lu
        prev = step
    R = system.evaluate(x, omega, w0, jacobian=False).R
    return x, False, float(np.max(np.abs(R))) / scale, max_iter, lu


