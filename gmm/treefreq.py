"""The frequency equation |H(omega)| = 0 of a planar tree of beams with point masses, its
Wittrick-Williams mode count and its roots.

Unknowns (6 per beam i, columns 6i..6i+5): the four coefficients of phi_i (31) in the beam's
well-conditioned basis (:mod:`gmm.beamfunc`), its rigid axial translation u_i and the axial
force N_i(0) at its start, written N_i(0) = E_i I_i beta_i^3 n_i so that every unknown is a
length. With the shear force Q = -EI v''' and the bending moment M = EI v'' that the outer part
of a beam exerts on the inner one, N_i(x) = N_i(0) + omega^2 rho_i u_i x (axial inertia of an
inextensible beam) and, at the end of beam i carrying the point mass m_i, J_i and the children
c (junction angles alpha_c), the rows are (all divided by E_i I_i beta_i^k, so they reduce to
Appendix A's scaling for the T):
    start of a beam from the base    v_i(0) = 0, v_i'(0) = 0, u_i = 0
    start of a child c of p          u_c = cos a u_p + sin a v_p(l_p),
                                     v_c(0) = -sin a u_p + cos a v_p(l_p),  v_c'(0) = v_p'(l_p)   (22)
    end of i, along a_i              N_i(0) - omega^2 (rho_i l_i + m_i) u_i
                                         - sum_c [N_c(0) cos a_c + E_c I_c v_c'''(0) sin a_c] = 0
    end of i, along n_i              E_i I_i v_i'''(l_i) + omega^2 m_i v_i(l_i)
                                         + sum_c [N_c(0) sin a_c - E_c I_c v_c'''(0) cos a_c] = 0
    end of i, moment                 E_i I_i v_i''(l_i) - omega^2 J_i v_i'(l_i) - sum_c E_c I_c v_c''(0) = 0

(a free tip has no children: N_i(0) = omega^2 (rho_i l_i + m_i) u_i, E I v''' = -omega^2 m v, E I v'' =
omega^2 J v', the tip-mass conditions). For the T this is (28) with the junction mass
rho2 l2 + rho3 l3 of Appendix A carried by u2 = -v1(l1), u3 = v1(l1): the same roots.

The mode count J(omega) = sum_i J0_i + s{K(omega)} (Wittrick & Williams 1971) uses the exact
dynamic stiffness on the node coordinates (x, y, rotation of every beam end), with the
inextensibility a_i . (d_end - d_start) = 0 eliminated by a constant null-space basis; the rigid
axial translation of each beam and the point masses enter as -omega^2 mass terms.
"""
from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.linalg import null_space as _null_space
from scipy.sparse.linalg import splu, svds

from .beamfunc import DET_SIGN, KRYLOV_BELOW, krylov_funcs
from .frequency import (beam_basis, clamped_clamped_count, member_stiffness, scaled_null_space, scaled_signed_logdet,
                        scan_roots)
from .tree import TreeStructure

#: unknowns per beam: 4 coefficients, the axial translation u, the scaled axial force n
PER_BEAM = 6


def bases_for(s: TreeStructure, omega) -> np.ndarray:
    """The well-conditioned basis of each beam, shape omega.shape + (B,)."""
    return np.where(s.beta(omega) * s.l < KRYLOV_BELOW, "krylov", "exp")


def _exp_orders(beta: np.ndarray, x, length) -> list[np.ndarray]:
    """The "exp" basis of :func:`gmm.beamfunc.basis` and its derivatives of order 0..3 at x,
    from one evaluation of cos, sin and the two exponentials; each beta.shape + (4,) (beta
    (m, beams) with x and length per beam, or (m,) with one x)."""
    c, sn = np.cos(beta * x), np.sin(beta * x)
    em, ep = np.exp(-beta * x), np.exp(beta * (x - length))
    trig = ((c, sn), (-sn, c), (-c, -sn), (sn, -c))          # d^k/d(beta x)^k of (cos, sin)
    out = []
    for k in range(4):
        bk = beta**k
        out.append(np.stack([bk * trig[k][0], bk * trig[k][1], (-beta) ** k * em, bk * ep], axis=-1))
    return out


def _krylov_orders(beta: np.ndarray, x) -> list[np.ndarray]:
    """The Krylov-Duncan basis and its derivatives of order 0..3 at x (derivative shift
    (S, T, U, V)' = (beta^4 V, S, T, U)); each beta.shape + (4,), as :func:`_exp_orders`."""
    f = krylov_funcs(beta, x)
    b4 = beta**4
    out = [f]
    for _ in range(3):
        f = np.stack([b4 * f[..., 3], f[..., 0], f[..., 1], f[..., 2]], axis=-1)
        out.append(f)
    return out


def H_matrix(s: TreeStructure, omega, kinds=None) -> np.ndarray:
    """H(omega), (6B, 6B), columns (phi_i coefficients, u_i, n_i) per beam; vectorized over omega.

    ``kinds`` (omega.shape + (B,)) selects each beam's basis; default the well-conditioned one.
    """
    scalar = np.ndim(omega) == 0
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    N = PER_BEAM * s.nb
    rows, cols, vals = H_entries(s, omega, kinds)
    H = np.zeros((len(omega), N * N))
    H[:, rows * N + cols] = vals
    H = H.reshape(omega.shape + (N, N))
    return H[0] if scalar else H


def H_entries(s: TreeStructure, omega: np.ndarray, kinds=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nonzero entries of H at each omega (1-d): rows (t,), columns (t,), each position once,
    and values (m, t). A beam's rows hold its own, its parent's and its children's unknowns only:
    about 40 entries per beam, where H has 36 B^2."""
    rows, cols, vals = _H_terms(s, omega, kinds)
    N = PER_BEAM * s.nb
    at, where = np.unique(rows * N + cols, return_inverse=True)
    add = sparse.csr_matrix((np.ones(len(where)), (where, np.arange(len(where)))), shape=(len(at), len(where)))
    return at // N, at % N, (add @ vals.T).T             # terms at one position summed


def _H_terms(s: TreeStructure, omega: np.ndarray, kinds=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The terms of the conditions that make H, as :func:`H_entries` but a position repeated where
    terms add."""
    nb = s.nb
    if kinds is None:
        kinds = bases_for(s, omega)
    kinds = np.broadcast_to(np.asarray(kinds), omega.shape + (nb,))
    b = s.beta(omega)                                       # (m, B)
    w2 = omega**2
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    vals: list[np.ndarray] = []
    cache: dict = {}

    # the basis of every beam whose kind is the same at every omega, and its derivatives of order
    # 0..3, at both ends: all those beams at once (the hot path; the others one by one below)
    uniform = np.all(kinds == kinds[:1], axis=0)
    for kind, orders in (("exp", _exp_orders), ("krylov", lambda beta, x, length: _krylov_orders(beta, x))):
        sel = np.flatnonzero(uniform & (kinds[0] == kind))
        for at_end in (False, True):
            x = s.l[sel] if at_end else np.zeros(len(sel))
            for k, val in enumerate(orders(b[:, sel], x, s.l[sel])):       # (m, len(sel), 4)
                for j, i in enumerate(sel):
                    cache[(i, at_end, k)] = val[:, j]

    def phi(i, at_end, k):
        key = (i, at_end, k)
        if key not in cache:
            x = s.l[i] if at_end else 0.0
            cache[key] = beam_basis(b[:, i], x, k, kinds[:, i], s.l[i])     # (m, 4)
        return cache[key]

    def add_phi(row, i, at_end, k, factor):
        rows.append(np.full(4, row))
        cols.append(np.arange(PER_BEAM * i, PER_BEAM * i + 4))
        vals.append(np.asarray(factor)[..., None] * phi(i, at_end, k))

    def add(row, col, factor):
        rows.append(np.array([row]))
        cols.append(np.array([col]))
        vals.append(np.broadcast_to(np.asarray(factor, dtype=float), omega.shape)[:, None])

    def u(i):
        return PER_BEAM * i + 4

    def n(i):
        return PER_BEAM * i + 5

    for i in range(nb):
        r = PER_BEAM * i
        bi, EIi = b[:, i], s.EI[i]
        p = s.parent[i]
        # ---- start of beam i
        if p < 0:
            add_phi(r, i, False, 0, 1.0)
            add_phi(r + 1, i, False, 1, 1.0 / bi)
            add(r + 2, u(i), 1.0)
        else:
            ca, sa = s.junction(i)
            add(r, u(i), 1.0)
            add(r, u(p), -ca)
            add_phi(r, p, True, 0, -sa)
            add_phi(r + 1, i, False, 0, 1.0)
            add(r + 1, u(p), sa)
            add_phi(r + 1, p, True, 0, -ca)
            add_phi(r + 2, i, False, 1, 1.0 / b[:, p])
            add_phi(r + 2, p, True, 1, -1.0 / b[:, p])
        # ---- end of beam i
        f3 = 1.0 / (EIi * bi**3)
        m, J = s.m_end[i], s.J_end[i]
        add(r + 3, n(i), 1.0)
        add(r + 3, u(i), -w2 * (s.rho[i] * s.l[i] + m) * f3)
        add_phi(r + 4, i, True, 3, 1.0 / bi**3)
        if m:
            add_phi(r + 4, i, True, 0, w2 * m * f3)
        add_phi(r + 5, i, True, 2, 1.0 / bi**2)
        if J:
            add_phi(r + 5, i, True, 1, -w2 * J / (EIi * bi**2))
        for c in s.children(i):
            ca, sa = s.junction(c)
            Nc = s.EI[c] * b[:, c] ** 3 * f3                 # N_c(0) / (E_i I_i beta_i^3) per unit n_c
            add(r + 3, n(c), -ca * Nc)
            add_phi(r + 3, c, False, 3, -sa * s.EI[c] * f3)
            add(r + 4, n(c), sa * Nc)
            add_phi(r + 4, c, False, 3, -ca * s.EI[c] * f3)
            add_phi(r + 5, c, False, 2, -s.EI[c] / (EIi * bi**2))
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals, axis=1)


def signed_logdet(s: TreeStructure, omega):
    """(sign, ln |det|) of H(omega) with rows scaled to unit max norm, the sign that of the
    paper-basis determinant (:func:`gmm.frequency.scaled_signed_logdet`): continuous in omega,
    zero exactly at the natural frequencies (vectorized). From :data:`SPARSE_FROM` beams on, by
    the sparse LU of H at one omega at a time (:func:`sparse_signed_logdet`)."""
    if s.nb >= SPARSE_FROM:
        return sparse_signed_logdet(s, omega)
    return scaled_signed_logdet(s, omega, bases_for, H_matrix)


#: from this many beams on, H is factorized as a sparse matrix: it has about 40 entries per beam,
#: where the dense (6B)^2 matrix of a 300-beam chain is 26 MB per omega, its LU 0.3 s and its SVD
#: (the null space of a mode) 30 s
SPARSE_FROM = 16


def sparse_H(s: TreeStructure, omega: np.ndarray, kinds=None) -> list:
    """H at each omega (1-d) as a ``scipy.sparse`` CSR matrix, rows scaled to unit max norm."""
    N = PER_BEAM * s.nb
    rows, cols, vals = H_entries(s, omega, kinds)
    out = []
    for v in vals:
        H = sparse.csr_matrix((v, (rows, cols)), shape=(N, N))
        out.append(sparse.diags(1.0 / abs(H).max(axis=1).toarray().ravel()) @ H)
    return out


def sparse_signed_logdet(s: TreeStructure, omega):
    """:func:`gmm.frequency.scaled_signed_logdet` of the tree's H by its sparse LU
    (``scipy.sparse.linalg.splu``, one omega at a time): the same numbers to round-off, in memory
    and time proportional to the number of beams."""
    scalar = np.ndim(omega) == 0
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    kinds = bases_for(s, omega)
    basis_sign = np.where(kinds == "krylov", DET_SIGN["krylov"], DET_SIGN["exp"]).prod(axis=-1)
    sign, log = np.zeros(len(omega)), np.full(len(omega), -np.inf)
    for part in _parts(omega, 64 * PER_BEAM * s.nb):
        for k, H in zip(range(part.start, part.stop), sparse_H(s, omega[part], kinds[part])):
            try:
                lu = splu(H.tocsc())
            except RuntimeError:                                         # exactly singular
                continue
            u = lu.U.diagonal()
            sign[k] = basis_sign[k] * np.prod(np.sign(u)) * _parity(lu.perm_r) * _parity(lu.perm_c)
            log[k] = np.sum(np.log(np.abs(u)))
    return (float(sign[0]), float(log[0])) if scalar else (sign, log)


def _parity(perm: np.ndarray) -> int:
    """The sign of a permutation (+1 even, -1 odd), by its cycles."""
    seen = np.zeros(len(perm), bool)
    swaps = 0
    for i in range(len(perm)):
        j, length = i, 0
        while not seen[j]:
            seen[j] = True
            j = perm[j]
            length += 1
        swaps += max(length - 1, 0)
    return -1 if swaps % 2 else 1


#: bytes of the arrays of one evaluation at most: a scan block of a large tree (577 omegas) is
#: evaluated a part at a time (all at once, the dense H of a 300-beam chain are 577 x 1800 x 1800
#: doubles, 13.9 GiB)
PART_BYTES = 2**25


def _parts(omega: np.ndarray, bytes_per_omega: int) -> list[slice]:
    """Slices of ``omega`` whose arrays of ``bytes_per_omega`` each fit in :data:`PART_BYTES`."""
    per = max(1, PART_BYTES // max(1, bytes_per_omega))
    return [slice(k, min(k + per, len(omega))) for k in range(0, len(omega), per)]


# --------------------------------------------------------------------------- Wittrick-Williams


def _node_maps(s: TreeStructure):
    """Node coordinates (x, y, rotation) of every beam end, the inextensibility null-space basis
    T (3B, 3B - B) and, per beam, its start and end coordinate indices (None: the base)."""
    nb = s.nb

    def coords(node):                  # node 0 is the clamped base, node i + 1 the end of beam i
        return None if node == 0 else np.arange(3 * (node - 1), 3 * node)

    ends = []
    C = np.zeros((nb, 3 * nb))
    for i in range(nb):
        start, end = coords(s.parent[i] + 1), coords(i + 1)
        a = s.axis(i)
        C[i, end[:2]] += a
        if start is not None:
            C[i, start[:2]] -= a
        ends.append((start, end))
    return _null_space(C), ends


def mode_count(s: TreeStructure, omega):
    """Number of natural frequencies strictly below omega (vectorized): Wittrick-Williams, the
    inertia of the dynamic stiffness by elimination along the tree (:func:`_count_by_elimination`;
    where a pivot block is nearly singular, by the dense reduced matrix, :func:`dense_mode_count`)."""
    scalar = np.ndim(omega) == 0
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    out = np.empty(len(omega), dtype=int)
    for part in _parts(omega, 512 * s.nb):
        count, doubtful = _count_by_elimination(s, omega[part])
        if doubtful.any():
            count[doubtful] = dense_mode_count(s, omega[part][doubtful])
        out[part] = count
    return int(out[0]) if scalar else out


def _member_blocks(s: TreeStructure, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The dynamic stiffness K on the node coordinates (x, y, rotation of the end of every beam) in
    3 x 3 blocks: the diagonal blocks (m, B, 3, 3) and each beam's end node's block with its
    parent's end node (rows the beam's, columns the parent's; zero for a beam from the base)."""
    nb = s.nb
    b = s.beta(omega)
    w2 = omega**2
    D = np.zeros((len(omega), nb, 3, 3))
    P = np.zeros((len(omega), nb, 3, 3))
    for i in range(nb):
        nrm, a = s.normal(i), s.axis(i)
        g0, g1 = np.zeros((4, 3)), np.zeros((4, 3))   # (v(0), v'(0), v(l), v'(l)) on the start / end node
        g0[0, :2], g0[1, 2] = nrm, 1.0
        g1[2, :2], g1[3, 2] = nrm, 1.0
        k = member_stiffness(b[:, i], s.l[i], s.EI[i])
        D[:, i] += np.einsum("ai,mab,bj->mij", g1, k, g1)
        D[:, i, :2, :2] -= w2[:, None, None] * (s.rho[i] * s.l[i]) * np.outer(a, a)   # rigid axial motion
        D[:, i, 0, 0] -= w2 * s.m_end[i]
        D[:, i, 1, 1] -= w2 * s.m_end[i]
        D[:, i, 2, 2] -= w2 * s.J_end[i]
        p = s.parent[i]
        if p >= 0:
            D[:, p] += np.einsum("ai,mab,bj->mij", g0, k, g0)
            P[:, i] = np.einsum("ai,mab,bj->mij", g1, k, g0)
    return D, P


def _count_by_elimination(s: TreeStructure, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mode count, doubtful) at each omega: the inertia of K on the inextensible motions, node
    by node from the tips to the base.

    A beam's end node moves as d = a (a . d_parent) + n w (its axial motion is its start's), with
    the rotation: 2 free coordinates (w, rotation) once its parent's end is given. When its
    children are eliminated it couples only with its parent's end node, so substituting that
    motion and completing the square in its 2 coordinates is a congruence of the constrained
    form without fill: the negative eigenvalues of T^T K T are the sum of those of the 2 x 2 pivot
    blocks (Sylvester). Memory and time grow as B. ``doubtful``: an omega where a pivot block
    was nearly singular (|det| < 1e-12 of the product of its diagonal), whose count is left to
    :func:`dense_mode_count`."""
    D, P = _member_blocks(s, omega)
    depth = np.zeros(s.nb, dtype=int)
    for i in range(s.nb):
        p = s.parent[i]
        depth[i] = 0 if p < 0 else depth[p] + 1       # parents first (TreeStructure's order)
    negative = np.zeros(len(omega), dtype=int)
    doubtful = np.zeros(len(omega), dtype=bool)
    for i in np.argsort(-depth, kind="stable"):          # every child before its parent
        nrm, a = s.normal(i), s.axis(i)
        A = np.zeros((3, 2))                             # (x, y, rotation) of the end from (w, rotation)
        A[:2, 0], A[2, 1] = nrm, 1.0
        S = A.T @ D[:, i] @ A                            # (m, 2, 2)
        det = S[:, 0, 0] * S[:, 1, 1] - S[:, 0, 1] ** 2
        tr = S[:, 0, 0] + S[:, 1, 1]
        negative += np.where(det < 0, 1, np.where(tr < 0, 2, 0))
        weak = ~(np.abs(det) > 1e-12 * np.abs(S[:, 0, 0] * S[:, 1, 1]))
        doubtful |= weak
        p = s.parent[i]
        if p < 0:
            continue
        B = np.zeros((3, 3))                             # the end's axial motion, from the parent's end
        B[:2, :2] = np.outer(a, a)
        C = A.T @ (D[:, i] @ B + P[:, i])                # (m, 2, 3): coupling with the parent's end
        Si = np.stack([S[:, 1, 1], -S[:, 0, 1], -S[:, 0, 1], S[:, 0, 0]], axis=-1).reshape(-1, 2, 2)
        Si /= np.where(weak, 1.0, det)[:, None, None]
        PB = np.swapaxes(P[:, i], 1, 2) @ B
        D[:, p] += B.T @ D[:, i] @ B + PB + np.swapaxes(PB, 1, 2) - np.swapaxes(C, 1, 2) @ Si @ C
    j0 = sum(clamped_clamped_count(b * l) for b, l in zip(s.beta(omega).T, s.l))
    return j0 + negative, doubtful


def dense_mode_count(s: TreeStructure, omega) -> np.ndarray:
    """:func:`mode_count` by the eigenvalues of the dense reduced dynamic stiffness T^T K T
    (T: the null space of the inextensibility constraints): the reference of the elimination,
    O(B^3) per omega."""
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    T, ends = _node_maps(s)
    out = np.empty(len(omega), dtype=int)
    for part in _parts(omega, 8 * (3 * s.nb) ** 2):
        out[part] = _dense_count(s, omega[part], T, ends)
    return out


def _dense_count(s: TreeStructure, omega: np.ndarray, T: np.ndarray, ends) -> np.ndarray:
    """:func:`dense_mode_count` at a few omegas: each member's 4 x 4 dynamic stiffness added on its
    own (at most 6) node coordinates, then reduced by the inextensibility basis T."""
    nb = s.nb
    b = s.beta(omega)
    w2 = omega**2
    K = np.zeros(omega.shape + (3 * nb, 3 * nb))
    for i, (start, end) in enumerate(ends):
        nrm, a = s.normal(i), s.axis(i)
        idx = end if start is None else np.concatenate([start, end])
        G = np.zeros((4, len(idx)))                 # (v(0), v'(0), v(l), v'(l)) of the member
        if start is not None:
            G[0, :2] = nrm
            G[1, 2] = 1.0
        G[2, -3:-1] = nrm
        G[3, -1] = 1.0
        k = member_stiffness(b[:, i], s.l[i], s.EI[i])
        K[:, idx[:, None], idx[None, :]] += np.einsum("ai,mab,bj->mij", G, k, G)
        e = end[:2][:, None], end[:2][None, :]
        K[:, e[0], e[1]] -= w2[:, None, None] * (s.rho[i] * s.l[i]) * np.outer(a, a)[None]   # rigid axial motion
        K[:, end[0], end[0]] -= w2 * s.m_end[i]
        K[:, end[1], end[1]] -= w2 * s.m_end[i]
        K[:, end[2], end[2]] -= w2 * s.J_end[i]
    Kr = T.T @ K @ T
    negative = np.sum(np.linalg.eigvalsh(Kr) < 0.0, axis=-1)
    j0 = sum(clamped_clamped_count(b[:, i] * s.l[i]) for i in range(nb))
    return j0 + negative


# --------------------------------------------------------------------------- roots


def find_roots(s: TreeStructure, n_modes: int, points_per_root: int = 64) -> list[tuple[float, int]]:
    """The first ``n_modes`` natural frequencies as (omega, multiplicity), ascending, a root of
    multiplicity m repeated m times: the sign scan of det H in beta_1 with every interval checked
    against the mode count (:func:`gmm.frequency.scan_roots`)."""
    return scan_roots(s, lambda w: signed_logdet(s, w), lambda w: mode_count(s, w), n_modes, points_per_root)


def null_space(s: TreeStructure, omega: float, multiplicity: int = 1, kinds=None):
    """Right singular vectors of H(omega) for its ``multiplicity`` smallest singular values, rows
    and columns scaled to unit max norm first (from :data:`SPARSE_FROM` beams on by
    :func:`sparse_null_space`).

    Returns
    -------
    vectors : ndarray (6B, multiplicity)
    sigma : ndarray
        Singular values relative to the largest, ascending (all 6B of them; from
        :data:`SPARSE_FROM` beams on the ``multiplicity + 1`` smallest).
    """
    if kinds is None:
        kinds = tuple(str(k) for k in bases_for(s, omega))
    if s.nb >= SPARSE_FROM:
        kinds = np.asarray(kinds)[None]
        return sparse_null_space(sparse_H(s, np.atleast_1d(float(omega)), kinds)[0], multiplicity)
    return scaled_null_space(H_matrix(s, omega, kinds), multiplicity)


def sparse_null_space(H, multiplicity: int = 1, tol: float = 1e-8, max_iterations: int = 100):
    """:func:`gmm.frequency.scaled_null_space` of a sparse, row-scaled H, with the sparse LU of H:
    a dense SVD of a 300-beam chain's 1800 x 1800 H takes 30 s per mode.

    The right and left null vectors V, U (``multiplicity`` each) by inverse iteration, the
    smallest singular values as those of H V; the next one as the smallest singular value of
    the bordered matrix [[H, U], [V^T, 0]], which is well conditioned (its singular values are
    H's others and ~1 for each border), by subspace iteration on its LU (stopping when the
    value changes by less than ``tol`` of itself); the largest by ARPACK. Returns the
    ``multiplicity + 1`` smallest, relative to the largest, ascending."""
    cols = abs(H).max(axis=0).toarray().ravel()
    Hs = (H @ sparse.diags(1.0 / cols)).tocsc()
    n = Hs.shape[0]
    rng = np.random.default_rng(0)
    try:
        lu = splu(Hs)
    except RuntimeError:                          # exactly singular: a shift of round-off size
        lu = splu((Hs + 1e-15 * sparse.eye(n, format="csc")).tocsc())
    V, U = rng.standard_normal((n, multiplicity)), rng.standard_normal((n, multiplicity))
    for _ in range(2):
        V = np.linalg.qr(lu.solve(V))[0]
        U = np.linalg.qr(lu.solve(U, trans="T"))[0]
    smallest = np.sort(np.linalg.svd(Hs @ V, compute_uv=False))
    bordered = sparse.bmat([[Hs, sparse.csc_matrix(U)], [sparse.csc_matrix(V.T), None]], format="csc")
    lub = splu(bordered)
    Q = np.linalg.qr(rng.standard_normal((n + multiplicity, 3)))[0]
    last = np.inf
    for _ in range(max_iterations):
        Q = np.linalg.qr(lub.solve(lub.solve(Q, trans="T")))[0]
        nxt = np.linalg.svd(bordered @ Q, compute_uv=False).min()
        if abs(nxt - last) <= tol * nxt:
            break
        last = nxt
    top = svds(Hs, k=1, return_singular_vectors=False)[0]
    return V / cols[:, None], np.append(smallest, nxt) / top
