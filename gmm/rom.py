"""Polynomial reduced-order models: the common form of every ROM built on the global modes.

All models (the paper's CNDM and INDM (39), the energy-consistent Lagrangian model and the
linear model) are written as

    M(q) q'' + C q' + K q + Q2:qq + Q3:qqq + D2:q'q' + H3:q'q'q + ws''(t) (g + A q) = 0,
    M(q) = M0 + M1:q + M2:qq,

with the tensors contracted as

    (M1:q)_{sr}   = M1[s, r, k] q_k            (M2:qq)_{sr} = M2[s, r, j, k] q_j q_k
    (Q2:qq)_s     = Q2[s, j, k] q_j q_k        (Q3:qqq)_s   = Q3[s, j, k, r] q_j q_k q_r
    (D2:q'q')_s   = D2[s, j, k] q'_j q'_k      (H3:q'q'q)_s = H3[s, j, k, r] q'_j q'_k q_r

In the paper's notation (39): M0 = diag(M_s), C = mu, A = a, M1[s, k, j] = b_sjk,
Q2 = c, D2 = d, Q3 = e, H3 = h, M2[s, r, j, k] = p_sjkr, and g_s = int rho2 phi2s - int rho3 phi3s
(the right-hand side moved to the left).

The response point (the case's ``[response]``, for chen2022 v2(l2, t) relative to the base) is
``tip(q) = tip_lin . q + q . tip_quad . q``: the quadratic part is the junction shift
u1(l1) = -1/2 int_0^l1 v1'^2 where a model includes it. ``slope`` samples the slopes v_i' of
all beams (rows) per mode (columns) to judge whether the response stays where the cubic
truncation is credible.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Mapping

import numpy as np



@dataclass(frozen=True)
class PolyRom:
    """Tensors of a polynomial ROM with n modes (see the module docstring)."""

    name: str
    M0: np.ndarray
    C: np.ndarray
    K: np.ndarray
    g: np.ndarray
    A: np.ndarray
    M1: np.ndarray
    M2: np.ndarray
    Q2: np.ndarray
    Q3: np.ndarray
    D2: np.ndarray
    H3: np.ndarray
    tip_lin: np.ndarray
    tip_quad: np.ndarray
    slope: np.ndarray
    omega: np.ndarray
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.g)

    @classmethod
    def linear(cls, name, M0, C, K, g, tip_lin, slope, omega, **info) -> "PolyRom":
        n = len(g)
        z2, z3, z4 = np.zeros((n, n)), np.zeros((n, n, n)), np.zeros((n, n, n, n))
        return cls(name=name, M0=M0, C=C, K=K, g=g, A=z2, M1=z3, M2=z4, Q2=z3, Q3=z4, D2=z3, H3=z4,
                   tip_lin=tip_lin, tip_quad=z2, slope=slope, omega=omega, info=info)

    def restrict(self, terms: str) -> "PolyRom":
        """Keep only quadratic (``"quadratic"``) or cubic (``"cubic"``) nonlinear terms of the
        equations (Figs. 10-12), or ``"both"``, or none (``"linear"``).

        Quadratic terms of the equations: M1 (q q''), Q2, D2, A (ws'' q, parametric); cubic:
        M2 (q q q''), Q3, H3. The output map keeps its quadratic part in every case.
        """
        if terms == "both":
            return self
        z = np.zeros_like
        quad = dict(M1=z(self.M1), Q2=z(self.Q2), D2=z(self.D2), A=z(self.A))
        cubic = dict(M2=z(self.M2), Q3=z(self.Q3), H3=z(self.H3))
        if terms == "quadratic":
            return replace(self, name=f"{self.name}[quadratic]", **cubic)
        if terms == "cubic":
            return replace(self, name=f"{self.name}[cubic]", **quad)
        if terms == "linear":
            return replace(self, name=f"{self.name}[linear]", **quad, **cubic)
        raise ValueError(f"terms {terms!r}; expected 'both', 'quadratic', 'cubic' or 'linear'")

    # ------------------------------------------------------------------ evaluation

    def mass(self, q: np.ndarray) -> np.ndarray:
        """M(q), shape (n, n)."""
        return self.M0 + np.einsum("srk,k->sr", self.M1, q) + np.einsum("srjk,j,k->sr", self.M2, q, q)

    def forces(self, q: np.ndarray, qd: np.ndarray, ws_ddot: float) -> np.ndarray:
        """Everything but M(q) q'': C q' + K q + ... + ws''(g + A q), shape (n,)."""
        return (self.C @ qd + self.K @ q + np.einsum("sjk,j,k->s", self.Q2, q, q)
                + np.einsum("sjkr,j,k,r->s", self.Q3, q, q, q) + np.einsum("sjk,j,k->s", self.D2, qd, qd)
                + np.einsum("sjkr,j,k,r->s", self.H3, qd, qd, q) + ws_ddot * (self.g + self.A @ q))

    def acceleration(self, q, qd, ws_ddot: float) -> np.ndarray:
        """q'' = -M(q)^-1 (forces)."""
        return -np.linalg.solve(self.mass(q), self.forces(q, qd, ws_ddot))

    def tip(self, q) -> np.ndarray:
        """Response point displacement for q of shape (n,) or (m, n)."""
        q = np.asarray(q)
        return q @ self.tip_lin + np.einsum("...j,jk,...k->...", q, self.tip_quad, q)

    def tip_velocity(self, q, qd) -> np.ndarray:
        q, qd = np.asarray(q), np.asarray(qd)
        sym = self.tip_quad + self.tip_quad.T
        return qd @ self.tip_lin + np.einsum("...j,jk,...k->...", qd, sym, q)

    def max_slope(self, q) -> float:
        """Largest |v_i'| over the sampled points for q of shape (n,) or (m, n)."""
        return float(np.abs(np.asarray(q) @ self.slope.T).max())


def linear_steady(K: np.ndarray, M: np.ndarray, C: np.ndarray, g: np.ndarray, Omega, w0: float) -> np.ndarray:
    """Complex amplitudes Q of the steady orbit q = Re(Q exp(i Omega t)) of the linear part
    M q'' + C q' + K q = -ws''(t) g under ws = w0 cos(Omega t):
    (K - Omega^2 M + i Omega C) Q = w0 Omega^2 g.

    The one implementation of the linear steady orbit (the linear frequency response, the
    shooting's first guess, the FE start on the linear orbit and the studies' residuals).
    ``Omega`` scalar gives Q of shape (n,), an array of shape (m,) gives (m, n).
    """
    Om = np.asarray(Omega, dtype=float)
    W = np.atleast_1d(Om)[:, None, None]
    Z = K[None] - W**2 * M[None] + 1j * W * C[None]
    Q = np.linalg.solve(Z, (w0 * W[..., 0] ** 2 * g[None, :])[..., None])[..., 0]
    return Q[0] if Om.ndim == 0 else Q
