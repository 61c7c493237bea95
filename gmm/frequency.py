"""The frequency equation |H(omega)| = 0 (32) of the T-beam and its roots.

H is assembled in code from the linear boundary and matching conditions (28), each written as
a sum of terms ``factor * phi_i^(k)(x)`` evaluated on the basis of beam i. Beams may differ in
rho_i, E_i I_i and l_i. Rows are scaled so that, for equal beams in the paper basis, H equals
Appendix A entry by entry (tested).

Roots are found by a scan of the sign of det H in beta_1 (roots are nearly evenly spaced in
beta, not in omega), refined with Brent's method, and *counted* independently with the
Wittrick-Williams algorithm on the exact dynamic stiffness of the same structure: the number
of natural frequencies below omega is J(omega) = sum_m J0_m(omega) + s{K(omega)}. Every scan
interval whose sign changes disagree with that count is bisected until they agree, so no root
is missed (two roots closer than the scan step) and no sign change is taken for a root. Each
root is confirmed by the null space of H (one small singular value per multiplicity).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .beamfunc import DET_SIGN, KRYLOV_BELOW, basis
from .structure import TeeStructure

# --------------------------------------------------------------------------- conditions (28)


@dataclass(frozen=True)
class Term:
    """factor * d^k phi_beam / dx^k at x = 0 ("start") or x = l ("end")."""

    beam: int          # 0, 1, 2 for beams 1, 2, 3
    at: str            # "start" | "end"
    k: int
    factor: float | np.ndarray


def conditions(s: TeeStructure, omega) -> list[tuple[str, list[Term]]]:
    """The twelve linear conditions (28) at frequency omega, in the row order of Appendix A.

    Each row is divided by the factor that makes it dimensionless (beta_i^k, or
    E1 I1 beta_1^k for the junction balances), which reproduces Appendix A for equal beams.
    ``omega`` may be an array; the factors then are arrays of the same shape.
    """
    b = s.beta(omega)
    b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2]
    EI, m23 = s.EI, s.m23
    return [
        ("v1(0) = 0", [Term(0, "start", 0, 1.0)]),
        ("v1'(0) = 0", [Term(0, "start", 1, 1 / b1)]),
        ("E2I2 v2''(l2) = 0", [Term(1, "end", 2, 1 / b2**2)]),
        ("E2I2 v2'''(l2) = 0", [Term(1, "end", 3, 1 / b2**3)]),
        ("E3I3 v3''(l3) = 0", [Term(2, "end", 2, 1 / b3**2)]),
        ("E3I3 v3'''(l3) = 0", [Term(2, "end", 3, 1 / b3**3)]),
        ("v2(0) = 0", [Term(1, "start", 0, 1.0)]),
        ("v3(0) = 0", [Term(2, "start", 0, 1.0)]),
        ("v2'(0) = v3'(0)", [Term(1, "start", 1, 1 / b1), Term(2, "start", 1, -1 / b1)]),
        ("v1'(l1) = v2'(0)", [Term(0, "end", 1, 1 / b1), Term(1, "start", 1, -1 / b1)]),
        # vertical force on the junction: E1I1 v1'''(l1) = m23 v1_tt(l1) = -m23 omega^2 v1(l1)
        ("E1I1 v1'''(l1) = (rho2 l2 + rho3 l3) v1_tt(l1)",
         [Term(0, "end", 3, 1 / b1**3), Term(0, "end", 0, m23 * np.asarray(omega) ** 2 / (EI[0] * b1**3))]),
        # moment balance: E1I1 v1''(l1) = E2I2 v2''(0) + E3I3 v3''(0)
        ("E1I1 v1''(l1) = E2I2 v2''(0) + E3I3 v3''(0)",
         [Term(0, "end", 2, 1 / b1**2), Term(1, "start", 2, -EI[1] / (EI[0] * b1**2)),
          Term(2, "start", 2, -EI[2] / (EI[0] * b1**2))]),
    ]


def bases_for(s: TeeStructure, omega) -> np.ndarray:
    """The well-conditioned basis of each beam (see :mod:`gmm.beamfunc`), shape omega.shape + (3,)."""
    bl = s.beta(omega) * s.l
    return np.where(bl < KRYLOV_BELOW, "krylov", "exp")


def beam_basis(beta, x, k, kinds, length):
    """basis() for an array of beta with a basis kind per entry; shape beta.shape + (4,)."""
    beta = np.atleast_1d(np.asarray(beta, dtype=float))
    kinds = np.broadcast_to(np.asarray(kinds), beta.shape)
    out = np.empty(beta.shape + (4,))
    for kind in np.unique(kinds):
        m = kinds == kind
        out[m] = basis(beta[m], x, k, str(kind), length)
    return out


def H_matrix(s: TeeStructure, omega, kinds=None) -> np.ndarray:
    """H(omega) of (32), 12 x 12, columns (coefficients of beam 1 | beam 2 | beam 3).

    ``omega`` may be an array of shape (m,); the result then has shape (m, 12, 12). With
    ``kinds = ("paper",) * 3`` the columns are (B_i, C_i, D_i, G_i) of (31) as in Appendix A;
    by default each beam uses its well-conditioned basis at each omega.
    """
    scalar = np.ndim(omega) == 0
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if kinds is None:
        kinds = bases_for(s, omega)
    kinds = np.broadcast_to(np.asarray(kinds), omega.shape + (3,))
    b = s.beta(omega)
    H = np.zeros(omega.shape + (12, 12))
    for row, (_, terms) in enumerate(conditions(s, omega)):
        for t in terms:
            x = 0.0 if t.at == "start" else s.l[t.beam]
            val = beam_basis(b[:, t.beam], x, t.k, kinds[:, t.beam], s.l[t.beam])
            H[:, row, 4 * t.beam: 4 * t.beam + 4] += np.asarray(t.factor)[..., None] * val
    return H[0] if scalar else H


def signed_logdet(s: TeeStructure, omega):
    """(sign, ln |det|) of H(omega) with rows scaled to unit max norm, the sign that of the
    paper-basis determinant: continuous in omega, no poles, zero exactly at the natural
    frequencies (:func:`scaled_signed_logdet`). Vectorized over omega."""
    return scaled_signed_logdet(s, omega, bases_for, H_matrix)


def scaled_signed_logdet(s, omega, bases, H_of):
    """(sign, ln |det|) of the row-scaled ``H_of(s, omega, kinds)`` in the bases ``bases(s,
    omega)``, the sign turning each basis' determinant into the paper basis's (vectorized over
    omega): the one determinant the T's and the tree's root scans follow. As a logarithm it
    neither underflows nor overflows: the determinant itself of a tree of 40 beams (240 x 240)
    is below 1e-308 at the scan start, read as 0, a sign change without a root."""
    scalar = np.ndim(omega) == 0
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    kinds = bases(s, omega)
    H = H_of(s, omega, kinds)
    H = H / np.abs(H).max(axis=-1, keepdims=True)
    sign = np.where(kinds == "krylov", DET_SIGN["krylov"], DET_SIGN["exp"]).prod(axis=-1)
    det_sign, log_abs = np.linalg.slogdet(H)
    sign = sign * det_sign
    return (float(sign[0]), float(log_abs[0])) if scalar else (sign, log_abs)


# --------------------------------------------------------------------------- Wittrick-Williams


def member_stiffness(beta, length: float, EI: float) -> np.ndarray:
    """Exact dynamic stiffness of a Bernoulli-Euler member at wavenumber beta.

    Relates the end displacements (v(0), v'(0), v(l), v'(l)) to the conjugate end forces
    (EI v'''(0), -EI v''(0), -EI v'''(l), EI v''(l)), read off
    int EI v'' dv'' - omega^2 rho v dv = [EI v'' dv' - EI v''' dv] from 0 to l.
    Vectorized over beta: shape beta.shape + (4, 4).
    """
    beta = np.atleast_1d(np.asarray(beta, dtype=float))
    kinds = np.where(beta * length < KRYLOV_BELOW, "krylov", "exp")

    def at(x, k):
        return beam_basis(beta, x, k, kinds, length)

    A = np.stack([at(0.0, 0), at(0.0, 1), at(length, 0), at(length, 1)], axis=-2)
    F = EI * np.stack([at(0.0, 3), -at(0.0, 2), -at(length, 3), at(length, 2)], axis=-2)
    K = np.swapaxes(np.linalg.solve(np.swapaxes(A, -1, -2), np.swapaxes(F, -1, -2)), -1, -2)
    return 0.5 * (K + np.swapaxes(K, -1, -2))


def clamped_clamped_count(lam):
    """Number of clamped-clamped frequencies of a member below beta*l = lam
    (roots of cos(lam) cosh(lam) = 1), Wittrick & Williams (1971). Vectorized."""
    lam = np.asarray(lam, dtype=float)
    i = np.floor(lam / np.pi).astype(int)
    # 1 - cosh cos = lam^4 / 6 + O(lam^8) > 0 below the first root (4.73): where that is below
    # round-off (lam < ~1e-4, a short member) the product rounds to 1 or above it
    sgn = np.where(lam < 1.0, 1, np.sign(1.0 - np.cosh(lam) * np.cos(lam))).astype(int)
    return i - (1 - (-1) ** i * sgn) // 2


def mode_count(s: TeeStructure, omega):
    """Number of natural frequencies of the linear T-beam strictly below omega (vectorized).

    Nodes: the junction (v1(l1), slope) and the free ends of beams 2 and 3 (displacement,
    slope); the junction's displacement along beam 1 is zero (inextensible beam 1) and
    beams 2 and 3 move rigidly with v1(l1) as the tip mass m23.
    """
    scalar = np.ndim(omega) == 0
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    b = s.beta(omega)
    K = np.zeros(omega.shape + (6, 6))
    k1 = member_stiffness(b[:, 0], s.l[0], s.EI[0])
    K[:, :2, :2] += k1[:, 2:, 2:]
    K[:, 0, 0] -= omega**2 * s.m23
    for m, dofs in ((1, (2, 3)), (2, (4, 5))):
        km = member_stiffness(b[:, m], s.l[m], s.EI[m])
        idx = np.array([1, dofs[0], dofs[1]])   # member DOFs v'(0) = theta, v(l), v'(l); v(0) = 0
        K[:, idx[:, None], idx[None, :]] += km[:, 1:, 1:]
    negative = np.sum(np.linalg.eigvalsh(K) < 0.0, axis=-1)
    j0 = sum(clamped_clamped_count(b[:, m] * s.l[m]) for m in range(3))
    n = j0 + negative
    return int(n[0]) if scalar else n


# --------------------------------------------------------------------------- roots


class RootFindingError(RuntimeError):
    pass


def _roots_in(f, count, lo, hi, f_lo, f_hi, n_lo, n_hi, depth=0):
    """Roots (beta1, multiplicity) in (lo, hi), given (sign, ln |det|) and mode counts at the ends."""
    n = n_hi - n_lo
    changes = f_lo[0] != f_hi[0]
    if n == 0 and not changes:
        return []
    if n == 1 and changes:
        if f_lo[0] == 0 or f_hi[0] == 0:                 # exactly singular at an end
            return [(lo if f_lo[0] == 0 else hi, 1)]
        # det scaled by a constant (the same root, analytic, for Brent's superlinear steps); the
        # power only where the ends differ by more than 1000 e-folds, which would under/overflow
        ref, power = 0.5 * (f_lo[1] + f_hi[1]), max(1.0, abs(f_hi[1] - f_lo[1]) / 1000.0)

        def g(b):
            sign, log = f(b)
            return sign * np.exp((log - ref) / power)

        r = brentq(g, lo, hi, xtol=1e-15 * hi, rtol=4 * np.finfo(float).eps, maxiter=200)
        return [(r, 1)]
    if hi - lo <= 1e-12 * hi or depth > 60:
        if n == 0:
            raise RootFindingError(f"det H changes sign without a root near beta1 = {lo:.15g} 1/m")
        return [(0.5 * (lo + hi), n)]   # a multiple root, within round-off
    mid = 0.5 * (lo + hi)
    f_mid, n_mid = f(mid), count(mid)
    return (_roots_in(f, count, lo, mid, f_lo, f_mid, n_lo, n_mid, depth + 1)
            + _roots_in(f, count, mid, hi, f_mid, f_hi, n_mid, n_hi, depth + 1))


def find_roots(s: TeeStructure, n_modes: int, points_per_root: int = 64) -> list[tuple[float, int]]:
    """The first ``n_modes`` natural frequencies as (omega, multiplicity), ascending; a root
    of multiplicity m appears m times (:func:`scan_roots` of this H(omega) and mode count)."""
    return scan_roots(s, lambda w: signed_logdet(s, w), lambda w: mode_count(s, w), n_modes, points_per_root)


def scan_roots(s, det, count_modes, n_modes: int, points_per_root: int = 64) -> list[tuple[float, int]]:
    """The roots of ``det(omega)`` (the (sign, ln |det|) of H) as (omega, multiplicity), each
    bracket confirmed by ``count_modes(omega)`` (the Wittrick-Williams count): the scan runs in
    beta_1 with ``points_per_root`` points per expected root spacing pi / sum(l_i beta_i / beta_1)
    of the structure ``s``, in blocks, until the mode count reaches ``n_modes``.
    """
    L_eff = float(np.sum(s.l * s.beta_ratio()))
    step = np.pi / L_eff / points_per_root

    def f(beta1):
        return det(s.omega_of_beta1(beta1))

    def count(beta1):
        return count_modes(s.omega_of_beta1(beta1))

    lo = 0.05 * step
    if count(lo) != 0:
        raise RootFindingError(f"modes below the scan start beta1 = {lo:g} 1/m")
    found: list[tuple[float, int]] = []
    total = 0
    block = points_per_root * (n_modes + 1)
    while total < n_modes:
        grid = lo + step * np.arange(block + 1)
        (sv, lv), nv = f(grid), count(grid)
        for k in range(block):
            if total >= n_modes:
                break
            if nv[k + 1] == nv[k] and sv[k + 1] == sv[k]:
                continue
            for r, mult in _roots_in(f, count, grid[k], grid[k + 1], (sv[k], lv[k]), (sv[k + 1], lv[k + 1]),
                                     nv[k], nv[k + 1]):
                found.append((r, mult))
                total += mult
        lo = grid[-1]
        if lo > 1e3 * (n_modes + 2) * np.pi / L_eff:
            raise RootFindingError("scan ran far beyond the expected root range")
    flat = []
    for beta1, mult in found:
        flat.extend([(float(s.omega_of_beta1(beta1)), mult)] * mult)
    return flat[:n_modes]


def null_space(s: TeeStructure, omega: float, multiplicity: int = 1,
               kinds: tuple[str, str, str] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Right singular vectors of H(omega) for its ``multiplicity`` smallest singular values.

    Rows and columns are scaled to unit max norm first, so the singular values measure how
    nearly singular H is, not the scale of the basis functions.

    Returns
    -------
    vectors : ndarray (12, multiplicity)
        Coefficients in the bases ``kinds`` (default: the well-conditioned ones).
    sigma : ndarray (12,)
        Singular values relative to the largest, ascending.
    """
    if kinds is None:
        kinds = tuple(str(k) for k in bases_for(s, omega))
    return scaled_null_space(H_matrix(s, omega, kinds), multiplicity)


def scaled_null_space(H: np.ndarray, multiplicity: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Right singular vectors of H for its ``multiplicity`` smallest singular values, rows and
    columns scaled to unit max norm first (the singular values then measure how nearly singular
    H is, not the scale of the basis functions), and the relative singular values, ascending."""
    Hs = H / np.abs(H).max(axis=1, keepdims=True)
    cols = np.abs(Hs).max(axis=0)
    Hs = Hs / cols
    _, sv, vt = np.linalg.svd(Hs)
    vec = vt[-multiplicity:].T / cols[:, None]
    return vec, (sv / sv[0])[::-1]
