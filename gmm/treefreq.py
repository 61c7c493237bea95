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
from scipy.linalg import null_space as _null_space

from .beamfunc import KRYLOV_BELOW, _krylov_funcs
from .frequency import _beam_basis, clamped_clamped_count, member_stiffness, scaled_null_space, scaled_signed_det, scan_roots
from .tree import TreeStructure

#: unknowns per beam: 4 coefficients, the axial translation u, the scaled axial force n
PER_BEAM = 6


def bases_for(s: TreeStructure, omega) -> np.ndarray:
    """The well-conditioned basis of each beam, shape omega.shape + (B,)."""
    return np.where(s.beta(omega) * s.l < KRYLOV_BELOW, "krylov", "exp")


def _exp_orders(beta: np.ndarray, x: float, length: float) -> list[np.ndarray]:
    """The "exp" basis of :func:`gmm.beamfunc.basis` and its derivatives of order 0..3 at one x,
    from one evaluation of cos, sin and the two exponentials; each (m, 4)."""
    c, sn = np.cos(beta * x), np.sin(beta * x)
    em, ep = np.exp(-beta * x), np.exp(beta * (x - length))
    trig = ((c, sn), (-sn, c), (-c, -sn), (sn, -c))          # d^k/d(beta x)^k of (cos, sin)
    out = []
    for k in range(4):
        bk = beta**k
        out.append(np.stack([bk * trig[k][0], bk * trig[k][1], (-beta) ** k * em, bk * ep], axis=-1))
    return out


def _krylov_orders(beta: np.ndarray, x: float) -> list[np.ndarray]:
    """The Krylov-Duncan basis and its derivatives of order 0..3 at one x (derivative shift
    (S, T, U, V)' = (beta^4 V, S, T, U)); each (m, 4)."""
    f = _krylov_funcs(beta, x)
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
    nb = s.nb
    if kinds is None:
        kinds = bases_for(s, omega)
    kinds = np.broadcast_to(np.asarray(kinds), omega.shape + (nb,))
    b = s.beta(omega)                                       # (m, B)
    w2 = omega**2
    H = np.zeros(omega.shape + (PER_BEAM * nb, PER_BEAM * nb))
    cache: dict = {}

    uniform = [bool(np.all(kinds[:, i] == kinds[0, i])) for i in range(nb)]

    def phi(i, at_end, k):
        key = (i, at_end, k)
        if key not in cache:
            x = s.l[i] if at_end else 0.0
            if uniform[i] and str(kinds[0, i]) == "exp":     # all orders at once (the hot path)
                for kk, val in enumerate(_exp_orders(b[:, i], x, s.l[i])):
                    cache[(i, at_end, kk)] = val
            elif uniform[i]:                                 # krylov: one series, then shifts
                for kk, val in enumerate(_krylov_orders(b[:, i], x)):
                    cache[(i, at_end, kk)] = val
            else:
                cache[key] = _beam_basis(b[:, i], x, k, kinds[:, i], s.l[i])     # (m, 4)
        return cache[key]

    def add_phi(row, i, at_end, k, factor):
        H[:, row, PER_BEAM * i: PER_BEAM * i + 4] += np.asarray(factor)[..., None] * phi(i, at_end, k)

    def add(row, col, factor):
        H[:, row, col] += factor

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
    return H[0] if scalar else H


def signed_det(s: TreeStructure, omega):
    """det H(omega) with rows scaled to unit max norm and the sign of the paper-basis
    determinant: continuous in omega, zero exactly at the natural frequencies (vectorized)."""
    return scaled_signed_det(s, omega, bases_for, H_matrix)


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
    """Number of natural frequencies strictly below omega (vectorized): Wittrick-Williams."""
    scalar = np.ndim(omega) == 0
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    T, ends = _node_maps(s)
    nb = s.nb
    b = s.beta(omega)
    w2 = omega**2
    K = np.zeros(omega.shape + (3 * nb, 3 * nb))
    for i, (start, end) in enumerate(ends):
        nrm, a = s.normal(i), s.axis(i)
        G = np.zeros((4, 3 * nb))                   # (v(0), v'(0), v(l), v'(l)) of the member
        if start is not None:
            G[0, start[:2]] = nrm
            G[1, start[2]] = 1.0
        G[2, end[:2]] = nrm
        G[3, end[2]] = 1.0
        k = member_stiffness(b[:, i], s.l[i], s.EI[i])
        K += np.einsum("ai,mab,bj->mij", G, k, G)
        g = np.zeros(3 * nb)
        g[end[:2]] = a
        K -= w2[:, None, None] * (s.rho[i] * s.l[i]) * np.outer(g, g)[None]     # rigid axial motion
        K[:, end[0], end[0]] -= w2 * s.m_end[i]
        K[:, end[1], end[1]] -= w2 * s.m_end[i]
        K[:, end[2], end[2]] -= w2 * s.J_end[i]
    Kr = np.einsum("ia,mij,jb->mab", T, K, T)
    negative = np.sum(np.linalg.eigvalsh(Kr) < 0.0, axis=-1)
    j0 = sum(clamped_clamped_count(b[:, i] * s.l[i]) for i in range(nb))
    out = j0 + negative
    return int(out[0]) if scalar else out


# --------------------------------------------------------------------------- roots


def find_roots(s: TreeStructure, n_modes: int, points_per_root: int = 64) -> list[tuple[float, int]]:
    """The first ``n_modes`` natural frequencies as (omega, multiplicity), ascending, a root of
    multiplicity m repeated m times: the sign scan of det H in beta_1 with every interval checked
    against the mode count (:func:`gmm.frequency.scan_roots`)."""
    return scan_roots(s, lambda w: signed_det(s, w), lambda w: mode_count(s, w), n_modes, points_per_root)


def null_space(s: TreeStructure, omega: float, multiplicity: int = 1, kinds=None):
    """Right singular vectors of H(omega) for its ``multiplicity`` smallest singular values, rows
    and columns scaled to unit max norm first.

    Returns
    -------
    vectors : ndarray (6B, multiplicity)
    sigma : ndarray (6B,)
        Singular values relative to the largest, ascending.
    """
    if kinds is None:
        kinds = tuple(str(k) for k in bases_for(s, omega))
    return scaled_null_space(H_matrix(s, omega, kinds), multiplicity)
