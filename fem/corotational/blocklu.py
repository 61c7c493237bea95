"""Block LU of the harmonic-balance Jacobian along the mesh's node tree.

dR/dx of the balance (:mod:`.hb`) is coordinate-major, so the coordinates of one node, each with
its 2H + 1 harmonics, make one dense block row and column of size b = 3 (2H + 1); two node blocks
couple only where an element joins the nodes. The node graph of a planar tree of beams is a tree.
Eliminating its nodes leaves first, each node p into the one neighbour q still left (its parent),

    D_q <- D_q - A_qp D_p^-1 A_pq,

creates no fill outside the pattern: the factors take the Jacobian's own blocks, every
elimination is one LAPACK LU and BLAS-3 products of b x b blocks, and a solve is one compiled sweep
up and down the tree. SuperLU factors the same matrix column by column inside its band, at about
three times the cost (``gmmval bench --fe`` prints both).

The continuation's bordered matrix [[J, c], [r^T, d]] is eliminated with the nodes: c and r are
carried into each parent, and the border joins the root's block. So the last dense factorization
has size b + 1, and at a fold, where J alone is singular, the bordered matrix still factors.
Pivoting is partial inside each diagonal block. A pivot block D_p is the dynamic stiffness of the
subtree below p with its parent held, singular only where a harmonic of the orbit meets a
resonance of that held subtree; a singular block raises :class:`numpy.linalg.LinAlgError`, as a
singular Jacobian does.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from numba import njit
from scipy.linalg.lapack import dgetrf as getrf, dgetrs as getrs
from threadpoolctl import ThreadpoolController


class BlockPlan:
    """The node blocks of a CSC pattern and their leaves-first elimination order (made by
    :func:`block_plan`): ``b`` scalars per node block, ``start`` and ``stride`` where each node's
    column panel starts in the CSC data and how many blocks it holds, ``order`` and ``parent`` of
    the elimination, and ``slot_*`` the place of a node's own, its parent's and its child's block
    in the panels."""

    def __init__(self, indptr: np.ndarray, size: int, order, parent, slot_self, slot_parent, slot_child):
        self.b, self.m = size, len(indptr) - 1
        self.start = np.asarray(indptr[::size][:-1], np.int64)
        self.stride = np.diff(indptr[::size]) // (size * size)    # blocks in a node's column panel
        self.order, self.parent = order, parent
        self.slot_self, self.slot_parent, self.slot_child = slot_self, slot_parent, slot_child

    def bordered(self, J, col, row, corner: float) -> "Bordered":
        """[[J, col], [row^T, corner]], to be factored by :meth:`factor`."""
        return Bordered(J, np.ascontiguousarray(col, float), np.ascontiguousarray(row, float), float(corner), self)

    def factor(self, A) -> "BlockLU":
        """The factors of J or of its :meth:`bordered` matrix (J alone is bordered by the identity's
        last row and column: one kernel for both)."""
        with one_blas_thread():
            if isinstance(A, Bordered):
                return BlockLU(self, _factor(A.J.data, self, A.col, A.row, A.corner))
            return BlockLU(self, _factor(A.data, self, np.zeros(self.m), np.zeros(self.m), 1.0))


@dataclass
class Bordered:
    """[[J, col], [row^T, corner]] with J's plan (``block_plan``, as J carries it)."""

    J: object
    col: np.ndarray
    row: np.ndarray
    corner: float
    block_plan: BlockPlan


class BlockLU:
    """``solve(r)``: J x = r (r of length m) or the bordered system (length m + 1)."""

    def __init__(self, plan: BlockPlan, factors):
        self.plan, self.factors = plan, factors

    def solve(self, r) -> np.ndarray:
        r = np.asarray(r, float)
        m = self.plan.m
        y = np.append(r, 0.0) if len(r) == m else np.array(r)
        with one_blas_thread():
            x = _solve(*self.factors, self.plan.order, self.plan.parent, self.plan.b, y)
        return x[:len(r)]


@cache
def _blas() -> ThreadpoolController:
    return ThreadpoolController()


def one_blas_thread():
    """The BLAS pools held to one thread: the products are of b x b blocks, where OpenBLAS's
    threads cost far more than they save (most on a loaded machine)."""
    return _blas().limit(limits=1, user_api="blas")


def block_plan(indices: np.ndarray, indptr: np.ndarray, size: int) -> BlockPlan | None:
    """The :class:`BlockPlan` of a pattern made of dense node blocks of ``size`` scalars that
    couple as a tree; None for any other pattern (then SuperLU factors it)."""
    m = len(indptr) - 1
    if size < 1 or m % size:
        return None
    nodes = m // size
    counts = np.diff(indptr)
    first = indptr[:-1:size]
    if np.any(counts.reshape(nodes, size) != counts[::size][:, None]) or np.any(counts[::size] % size):
        return None
    neighbours = []
    for p in range(nodes):
        rows = indices[first[p]:first[p] + counts[p * size]]
        blocks = rows.reshape(-1, size)
        if np.any(blocks != (blocks[:, :1] // size * size + np.arange(size))) or np.any(blocks[:, 0] % size):
            return None
        neighbours.append(blocks[:, 0] // size)
    for p in range(nodes):           # every column of a node has the rows of its first column
        seg = indices[first[p]:first[p] + size * counts[p * size]].reshape(size, -1)
        if np.any(seg != seg[:1]):
            return None
    adjacent = [set(int(q) for q in nb) - {p} for p, nb in enumerate(neighbours)]
    if any(p not in set(int(q) for q in neighbours[p]) for p in range(nodes)) or \
            any(p not in adjacent[q] for p in range(nodes) for q in adjacent[p]):
        return None
    order, parent = _leaves_first(adjacent)
    if order is None:
        return None
    slot = [{int(q): k for k, q in enumerate(nb)} for nb in neighbours]
    slot_self = np.array([slot[p][p] for p in range(nodes)], np.int64)
    slot_parent = np.array([slot[p].get(int(parent[p]), -1) for p in range(nodes)], np.int64)
    slot_child = np.array([slot[int(parent[p])][p] if parent[p] >= 0 else -1 for p in range(nodes)], np.int64)
    return BlockPlan(indptr, size, order, parent, slot_self, slot_parent, slot_child)


def _leaves_first(adjacent: list[set]):
    """(order, parent) eliminating a node with at most one neighbour left each time (the root
    last, parent -1); (None, None) when the graph is not a tree."""
    left = [set(a) for a in adjacent]
    degree = np.array([len(a) for a in left])
    leaves = [p for p in range(len(left)) if degree[p] <= 1][::-1]
    order, parent, done = [], np.full(len(left), -1, np.int64), np.zeros(len(left), bool)
    while leaves:
        p = leaves.pop()
        if done[p]:
            continue
        done[p] = True
        order.append(p)
        for q in left[p]:
            parent[p] = q
            left[q].discard(p)
            if len(left[q]) == 1 or (len(left[q]) == 0 and not done[q]):
                leaves.append(q)
        left[p] = set()
    if len(order) != len(left) or np.sum(parent < 0) != 1:
        return None, None
    return np.array(order, np.int64), parent


def _factor(data, plan: BlockPlan, col, row, corner: float):
    """The eliminations (LAPACK getrf/getrs and one product per node; the loop over the nodes is
    the elimination order itself): per node its LU and pivots, Y_p = D_p^-1 [A_pq, c_p] and
    L_p = [A_qp; r_p]; the root's bordered block last."""
    b, nodes = plan.b, len(plan.order)
    panels = [data[s:s + b * b * k].reshape(b, k * b) for s, k in zip(plan.start, plan.stride)]

    def block(p, slot):                    # node p's columns in the rows of its neighbour at slot
        return panels[p][:, slot * b:(slot + 1) * b].T

    D = np.stack([block(p, plan.slot_self[p]) for p in range(nodes)])
    C, R = col.reshape(nodes, b).copy(), row.reshape(nodes, b).copy()
    lu, piv = np.empty((nodes, b, b)), np.zeros((nodes, b), np.int32)
    Y, L = np.empty((nodes, b, b + 1)), np.empty((nodes, b + 1, b))
    right = np.empty((b, b + 1), order="F")
    d = corner
    for p in plan.order[:-1]:
        q = plan.parent[p]
        f, piv[p], info = getrf(D[p])
        if info > 0:
            raise np.linalg.LinAlgError(f"singular node block {p}")
        lu[p] = f
        right[:, :b] = block(q, plan.slot_child[p])
        right[:, b] = C[p]
        Y[p] = getrs(f, piv[p], right)[0]
        L[p, :b] = block(p, plan.slot_parent[p])
        L[p, b] = R[p]
        S = L[p] @ Y[p]
        D[q] -= S[:b, :b]
        C[q] -= S[:b, b]
        R[q] -= S[b, :b]
        d -= S[b, b]
    r = plan.order[-1]
    top = np.block([[D[r], C[r][:, None]], [R[r][None, :], np.array([[d]])]])
    f, p_top, info = getrf(top)
    if info > 0:
        raise np.linalg.LinAlgError("singular root block")
    return lu, piv, Y, L, np.ascontiguousarray(f), p_top.astype(np.int32)


@njit(cache=True)
def _lu_solve(f, piv, y):
    """y <- A^-1 y in place from getrf's packed LU and (0-based) pivots."""
    n = len(y)
    for i in range(n):
        j = piv[i]
        if j != i:
            y[i], y[j] = y[j], y[i]
    for i in range(n):
        s = y[i]
        for j in range(i):
            s -= f[i, j] * y[j]
        y[i] = s
    for i in range(n - 1, -1, -1):
        s = y[i]
        for j in range(i + 1, n):
            s -= f[i, j] * y[j]
        y[i] = s / f[i, i]


@njit(cache=True)
def _solve(lu, piv, Y, L, top, p_top, order, parent, b, y):
    nodes = len(order)
    m = nodes * b
    z = np.empty((nodes, b))
    for k in range(nodes - 1):
        p = order[k]
        q = parent[p]
        z[p] = y[p * b:(p + 1) * b]
        _lu_solve(lu[p], piv[p], z[p])
        t = L[p] @ z[p]
        y[q * b:(q + 1) * b] -= t[:b]
        y[m] -= t[b]
    r = order[nodes - 1]
    x = np.empty(m + 1)
    last = np.empty(b + 1)
    last[:b] = y[r * b:(r + 1) * b]
    last[b] = y[m]
    _lu_solve(top, p_top, last)
    x[r * b:(r + 1) * b] = last[:b]
    x[m] = last[b]
    v = np.empty(b + 1)
    for k in range(nodes - 2, -1, -1):
        p = order[k]
        q = parent[p]
        v[:b] = x[q * b:(q + 1) * b]
        v[b] = x[m]
        x[p * b:(p + 1) * b] = z[p] - Y[p] @ v
    return x
