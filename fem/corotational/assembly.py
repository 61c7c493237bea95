"""Compiled assembly into banded symmetric storage, and the banded L D L^T solve.

Storage: the lower band of a symmetric (n, n) matrix A with half bandwidth b, row by row, as an
array ``Ab`` (n, b + 1) with Ab[i, b - d] = A[i, i - d] for d = 0..b (the diagonal in the last
column). Rows are contiguous, so the factorization's inner products and the triangular solves
run over contiguous memory. The element loops, the factorization (n b^2 / 2 multiply-adds) and
the solves are numba kernels: nothing in Python per element, per Newton iteration or per step.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .element import element_energy, element_force_tangent


@njit(cache=True)
def gather(q, dofs, p):
    """Element displacements p (6,) from the free coordinates q (held ones 0)."""
    for i in range(6):
        d = dofs[i]
        p[i] = q[d] if d >= 0 else 0.0


@njit(cache=True)
def assemble_internal(q, ref, prop, edof, f, Kb, scale, tangent):
    """f = sum of element internal forces; if ``tangent``, Kb += scale x (banded tangent).

    f is overwritten; Kb is added to (the caller zeroes or pre-fills it with M and D terms).
    """
    ne = edof.shape[0]
    b = Kb.shape[1] - 1
    p = np.empty(6)
    fe = np.empty(6)
    Ke = np.empty((6, 6))
    f[:] = 0.0
    for e in range(ne):
        dofs = edof[e]
        gather(q, dofs, p)
        element_force_tangent(ref[e], prop[e], p, fe, Ke, tangent)
        for i in range(6):
            di = dofs[i]
            if di < 0:
                continue
            f[di] += fe[i]
            if tangent:
                for j in range(6):
                    dj = dofs[j]
                    if dj >= 0 and dj <= di:
                        Kb[di, b + dj - di] += scale * Ke[i, j]


@njit(cache=True)
def strain_energy(q, ref, prop, edof):
    """Total strain energy of the elements."""
    p = np.empty(6)
    U = 0.0
    for e in range(edof.shape[0]):
        gather(q, edof[e], p)
        U += element_energy(ref[e], prop[e], p)
    return U


@njit(cache=True)
def assemble_constant(Me, edof, Mb):
    """Banded sum of constant element matrices Me (ne, 6, 6) (mass or damping), added to Mb."""
    b = Mb.shape[1] - 1
    for e in range(edof.shape[0]):
        dofs = edof[e]
        for i in range(6):
            di = dofs[i]
            if di < 0:
                continue
            for j in range(6):
                dj = dofs[j]
                if dj >= 0 and dj <= di:
                    Mb[di, b + dj - di] += Me[e, i, j]


@njit(cache=True)
def band_matvec(Ab, x, y):
    """y = A x for the symmetric band matrix Ab (overwrites y)."""
    n, b1 = Ab.shape
    b = b1 - 1
    for i in range(n):
        y[i] = Ab[i, b] * x[i]
    for i in range(n):
        xi = x[i]
        acc = 0.0
        for j in range(max(0, i - b), i):
            a = Ab[i, b + j - i]
            acc += a * x[j]
            y[j] += a * xi
        y[i] += acc


@njit(cache=True)
def band_matvec2(Ab, x, Bb, z, y):
    """y = A x + B z for two symmetric band matrices of the same layout (one pass)."""
    n, b1 = Ab.shape
    b = b1 - 1
    for i in range(n):
        y[i] = Ab[i, b] * x[i] + Bb[i, b] * z[i]
    for i in range(n):
        xi, zi = x[i], z[i]
        acc = 0.0
        for j in range(max(0, i - b), i):
            a = Ab[i, b + j - i]
            c = Bb[i, b + j - i]
            acc += a * x[j] + c * z[j]
            y[j] += a * xi + c * zi
        y[i] += acc


@njit(cache=True)
def band_ldl(Ab, F, first):
    """Factor the symmetric band matrix Ab = L D L^T (L unit lower) into F, same layout:
    F[i, b] = D_i, F[i, b + k - i] = L_ik; ``first[i]`` (output) is the column of the first
    nonzero of row i. The factor stays inside that envelope (profile), so rows are factored from
    there: within a beam a row spans 2 nodes (5 columns), only junction rows the whole band.
    No pivoting: the Newton matrices here are dominated by M / (beta h^2) and need none; they
    can be indefinite (compressive geometric stiffness, static paths past a limit point), which
    Cholesky would not accept.

    Returns False if a pivot is zero or not finite.
    """
    n, b1 = Ab.shape
    b = b1 - 1
    c = np.empty(b1)
    for i in range(n):
        j0 = max(0, i - b)
        while j0 < i and Ab[i, b + j0 - i] == 0.0:
            j0 += 1
        first[i] = j0
        # c_j = L_ij d_j = A_ij - sum_k c_k L_jk  (Crout, row i)
        for j in range(j0, i):
            s = Ab[i, b + j - i]
            for k in range(max(j0, first[j]), j):
                s -= c[k - j0] * F[j, b + k - j]
            c[j - j0] = s
        d = Ab[i, b]
        for j in range(j0, i):
            lij = c[j - j0] / F[j, b]
            F[i, b + j - i] = lij
            d -= lij * c[j - j0]
        if d == 0.0 or not math.isfinite(d):
            return False
        F[i, b] = d
    return True


@njit(cache=True)
def band_solve(F, x, first):
    """Solve L D L^T y = x in place (x becomes y) with the factor of :func:`band_ldl`."""
    n, b1 = F.shape
    b = b1 - 1
    for i in range(n):
        s = x[i]
        for k in range(first[i], i):
            s -= F[i, b + k - i] * x[k]
        x[i] = s
    for i in range(n):
        x[i] /= F[i, b]
    for i in range(n - 1, -1, -1):
        xi = x[i]
        for k in range(first[i], i):
            x[k] -= F[i, b + k - i] * xi


def band_to_dense(Ab: np.ndarray) -> np.ndarray:
    """The full symmetric matrix of a band (for the modal analysis and tests)."""
    n, b1 = Ab.shape
    b = b1 - 1
    A = np.zeros((n, n))
    for d in range(b1):
        idx = np.arange(d, n)
        A[idx, idx - d] = Ab[d:, b - d]
        A[idx - d, idx] = Ab[d:, b - d]
    return A


class Assembler:
    """The constant banded matrices of a mesh and calls of the compiled kernels.

    Attributes
    ----------
    Mb, Db : ndarray (n, band + 1)
        Mass (elements and point masses) and damping (13).
    """

    def __init__(self, mesh):
        self.mesh = mesh
        n, b = mesh.n, mesh.band
        self.Mb = np.zeros((n, b + 1))
        assemble_constant(mesh.element_matrices("mass"), mesh.edof, self.Mb)
        self.Mb[:, b] += mesh.point_mass_vector()
        self.Db = np.zeros((n, b + 1))
        if np.any(mesh.c != 0.0):
            assemble_constant(mesh.element_matrices("damping"), mesh.edof, self.Db)

    def internal(self, q: np.ndarray, tangent: bool = True):
        """(f, Kb): internal force and banded tangent at q."""
        m = self.mesh
        f = np.zeros(m.n)
        Kb = np.zeros((m.n, m.band + 1))
        assemble_internal(np.ascontiguousarray(q, float), m.ref, m.prop, m.edof, f, Kb, 1.0, tangent)
        return f, Kb

    def energy(self, q: np.ndarray) -> float:
        m = self.mesh
        return float(strain_energy(np.ascontiguousarray(q, float), m.ref, m.prop, m.edof))

    def mass_times(self, x: np.ndarray) -> np.ndarray:
        y = np.zeros(self.mesh.n)
        band_matvec(self.Mb, np.ascontiguousarray(x, float), y)
        return y
