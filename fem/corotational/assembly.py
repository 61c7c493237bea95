"""Compiled assembly into banded symmetric storage, and the banded L D L^T solve.

Storage: the lower band of a symmetric (n, n) matrix A with half bandwidth b as an array
``Ab`` (b + 1, n) with Ab[i - j, j] = A[i, j] for j <= i <= j + b (LAPACK's "lower" band
layout). The element loops, the factorization (n b^2 / 2 flops) and the solves are numba
kernels: nothing in Python per element, per Newton iteration or per step.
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
                        Kb[di - dj, dj] += scale * Ke[i, j]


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
    for e in range(edof.shape[0]):
        dofs = edof[e]
        for i in range(6):
            di = dofs[i]
            if di < 0:
                continue
            for j in range(6):
                dj = dofs[j]
                if dj >= 0 and dj <= di:
                    Mb[di - dj, dj] += Me[e, i, j]


@njit(cache=True)
def band_matvec(Ab, x, y):
    """y = A x for the symmetric band matrix Ab (overwrites y)."""
    b1, n = Ab.shape
    for i in range(n):
        y[i] = Ab[0, i] * x[i]
    for k in range(1, b1):
        for j in range(n - k):
            a = Ab[k, j]
            if a != 0.0:
                y[j + k] += a * x[j]
                y[j] += a * x[j + k]


@njit(cache=True)
def band_ldl(Ab, Lb):
    """Factor the symmetric band matrix Ab = L D L^T (L unit lower, same band layout): Lb[0]
    holds D, Lb[k, j] = L[j + k, j]. No pivoting: the Newton matrices here are dominated by
    M / (beta h^2) and need none; they can be indefinite (compressive geometric stiffness,
    static paths past a limit point), which Cholesky would not accept.

    Returns False if a pivot is zero or not finite.
    """
    b1, n = Ab.shape
    b = b1 - 1
    w = np.empty(b1)
    for j in range(n):
        s = Ab[0, j]
        k0 = max(0, j - b)
        for k in range(k0, j):
            ljk = Lb[j - k, k]
            w[j - k] = ljk * Lb[0, k]            # L_jk d_k
            s -= ljk * w[j - k]
        if s == 0.0 or not math.isfinite(s):
            return False
        Lb[0, j] = s
        for i in range(j + 1, min(n, j + b1)):
            s = Ab[i - j, j]
            for k in range(max(0, i - b), j):
                s -= Lb[i - k, k] * w[j - k]
            Lb[i - j, j] = s / Lb[0, j]
    return True


@njit(cache=True)
def band_solve(Lb, x):
    """Solve L D L^T y = x in place (x becomes y) with the factor of :func:`band_ldl`."""
    b1, n = Lb.shape
    for i in range(n):
        s = x[i]
        for k in range(max(0, i - b1 + 1), i):
            s -= Lb[i - k, k] * x[k]
        x[i] = s
    for i in range(n):
        x[i] /= Lb[0, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, min(n, i + b1)):
            s -= Lb[k - i, i] * x[k]
        x[i] = s


def band_to_dense(Ab: np.ndarray) -> np.ndarray:
    """The full symmetric matrix of a lower band (for the modal analysis and tests)."""
    b1, n = Ab.shape
    A = np.zeros((n, n))
    for k in range(b1):
        idx = np.arange(n - k)
        A[idx + k, idx] = Ab[k, : n - k]
        A[idx, idx + k] = Ab[k, : n - k]
    return A


class Assembler:
    """The constant banded matrices of a mesh and calls of the compiled kernels.

    Attributes
    ----------
    Mb, Db : ndarray (band + 1, n)
        Mass (elements and point masses) and damping (13).
    """

    def __init__(self, mesh):
        self.mesh = mesh
        n, b = mesh.n, mesh.band
        self.Mb = np.zeros((b + 1, n))
        assemble_constant(mesh.element_matrices("mass"), mesh.edof, self.Mb)
        self.Mb[0] += mesh.point_mass_vector()
        self.Db = np.zeros((b + 1, n))
        if np.any(mesh.c != 0.0):
            assemble_constant(mesh.element_matrices("damping"), mesh.edof, self.Db)

    def internal(self, q: np.ndarray, tangent: bool = True):
        """(f, Kb): internal force and banded tangent at q."""
        m = self.mesh
        f = np.zeros(m.n)
        Kb = np.zeros((m.band + 1, m.n))
        assemble_internal(np.ascontiguousarray(q, float), m.ref, m.prop, m.edof, f, Kb, 1.0, tangent)
        return f, Kb

    def energy(self, q: np.ndarray) -> float:
        m = self.mesh
        return float(strain_energy(np.ascontiguousarray(q, float), m.ref, m.prop, m.edof))

    def mass_times(self, x: np.ndarray) -> np.ndarray:
        y = np.zeros(self.mesh.n)
        band_matvec(self.Mb, np.ascontiguousarray(x, float), y)
        return y
