"""Static equilibrium of a corotational mesh: Newton under load or displacement control.

f_int(q) = lambda P for a fixed load pattern P (nodal forces and moments on the free
coordinates). Load control steps lambda; displacement control prescribes one coordinate
q_k = d and solves for q and lambda together (the bordered system [K -P; e_k^T 0]), which
passes limit points of the load (Lee's frame). The small static problems are solved densely.
"""
from __future__ import annotations

import numpy as np

from .assembly import Assembler, band_to_dense


class StaticSolveError(RuntimeError):
    """Newton did not converge in a static step."""


def load_vector(mesh, loads) -> np.ndarray:
    """(n,) load pattern from ``{(node, k): value}`` (k = 0 Fx, 1 Fy, 2 moment)."""
    P = np.zeros(mesh.n)
    for (node, k), val in loads.items():
        d = mesh.dof[node, k]
        if d < 0:
            raise ValueError(f"load on held coordinate {k} of node {node}")
        P[d] += val
    return P


def load_control(mesh, P: np.ndarray, lambdas, *, tol: float = 1e-12, max_iter: int = 50, q0=None):
    """Equilibria q(lambda) for each lambda in ``lambdas`` (increasing), each Newton solve
    started from the previous equilibrium.

    Returns
    -------
    ndarray (len(lambdas), n)
    """
    asm = Assembler(mesh)
    q = np.zeros(mesh.n) if q0 is None else np.array(q0, float)
    out = []
    scale = max(np.abs(P).max(), 1e-300)
    for lam in lambdas:
        for it in range(max_iter):
            f, Kb = asm.internal(q)
            r = lam * P - f
            dq = np.linalg.solve(band_to_dense(Kb), r)
            q = q + dq
            if np.max(np.abs(r)) <= tol * scale * max(abs(lam), 1.0) or np.max(np.abs(dq)) < 1e-15:
                break
        else:
            raise StaticSolveError(f"load control: Newton did not converge at lambda = {lam:g}")
        out.append(q.copy())
    return np.array(out)


def displacement_control(mesh, P: np.ndarray, dof: int, targets, *, tol: float = 1e-11, max_iter: int = 50):
    """Equilibria with the free coordinate ``dof`` prescribed to each value of ``targets``
    and the load factor lambda unknown.

    Returns
    -------
    (q, lam) : ndarray (m, n), ndarray (m,)
    """
    asm = Assembler(mesh)
    n = mesh.n
    q, lam = np.zeros(n), 0.0
    qs, lams = [], []
    scale = max(np.abs(P).max(), 1e-300)
    for d in targets:
        q[dof] = d
        for it in range(max_iter):
            f, Kb = asm.internal(q)
            r = lam * P - f
            A = np.zeros((n + 1, n + 1))
            A[:n, :n] = band_to_dense(Kb)
            A[:n, n] = -P
            A[n, dof] = 1.0
            sol = np.linalg.solve(A, np.r_[r, 0.0])
            q += sol[:n]
            lam += sol[n]
            if np.max(np.abs(r)) <= tol * scale * max(abs(lam), 1.0):
                break
        else:
            raise StaticSolveError(f"displacement control: Newton did not converge at q[{dof}] = {d:g}")
        qs.append(q.copy())
        lams.append(lam)
    return np.array(qs), np.array(lams)
