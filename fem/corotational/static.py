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


def arc_length(mesh, P: np.ndarray, ds: float, steps: int, *, lam_scale: float = 1.0, tol: float = 1e-11,
               max_iter: int = 30, max_halvings: int = 10, stop_past_limit: bool = False):
    """Equilibrium path (q, lambda) by arc length with a normal-plane constraint (Riks 1979):
    the path is parametrized by s with |dq|^2 + (lam_scale dlambda)^2 = ds^2 per step; each
    step predicts along the secant of the last two points and corrects in the plane normal to
    it, solving [K -P; t_q^T lam_scale^2 t_lam] for (dq, dlambda). Passes limit points in
    load and turning points in any displacement. The first step starts along the linear
    solution K^-1 P. ``stop_past_limit`` ends the path two steps after the first maximum of
    lambda (a limit load).

    Returns
    -------
    (q, lam) : ndarray (steps + 1, n), ndarray (steps + 1,), the reference state first.
    """
    asm = Assembler(mesh)
    n = mesh.n
    w2 = lam_scale * lam_scale
    scale = max(np.abs(P).max(), 1e-300)
    _, Kb = asm.internal(np.zeros(n))
    t = np.r_[np.linalg.solve(band_to_dense(Kb), P), 1.0]
    qs, lams = [np.zeros(n)], [0.0]
    x = np.zeros(n + 1)
    h = ds
    k = 0
    halvings = 0
    while k < steps:
        tn = t / np.sqrt(t[:n] @ t[:n] + w2 * t[n] ** 2)
        y = x + h * tn
        ok = False
        for _ in range(max_iter):
            f, Kb = asm.internal(y[:n])
            r = y[n] * P - f
            g = tn[:n] @ (y[:n] - x[:n] - h * tn[:n]) + w2 * tn[n] * (y[n] - x[n] - h * tn[n])
            if np.max(np.abs(r)) <= tol * scale * max(abs(y[n]), 1.0) and abs(g) <= tol * h:
                ok = True
                break
            A = np.zeros((n + 1, n + 1))
            A[:n, :n] = band_to_dense(Kb)
            A[:n, n] = -P
            A[n, :n] = tn[:n]
            A[n, n] = w2 * tn[n]
            y = y + np.linalg.solve(A, np.r_[r, -g])
            if not np.all(np.isfinite(y)):
                break
        if not ok:
            halvings += 1
            if halvings > max_halvings:
                raise StaticSolveError(f"arc length: Newton did not converge after step {k} (lambda = {x[n]:g})")
            h *= 0.5
            continue
        t = y - x
        x = y
        qs.append(x[:n].copy())
        lams.append(x[n])
        k += 1
        h = ds
        halvings = 0
        if stop_past_limit and len(lams) >= 3 and lams[-1] < lams[-2] < lams[-3]:
            break
    return np.array(qs), np.array(lams)
