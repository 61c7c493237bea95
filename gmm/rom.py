"""Polynomial reduced-order models: the common form of every ROM built on the global modes.

All models (the paper's CNDM and INDM (39), the energy-consistent Lagrangian model and the
linear model) are written as

    M(q) q'' + C q' + K q + Q2:qq + Q3:qqq + D2:q'q' + H3:q'q'q + ws''(t) (g + A q) = 0,
    M(q) = M0 + M1:q + M2:qq,

and, for the fifth-order Lagrangian model (``order == 5``, :mod:`gmm.lagrange`), the quartic
and quintic terms besides

    + Q5:q^5 + H4:q'q'qq + H5:q'q'qqq + ws''(t) A3:qqq,     M(q) += M3:qqq + M4:qqqq,
    C q' -> C(q) q',   C(q) = C + C1:q + C2:qq + C3:qqq + C4:qqqq

(the damping (13) on the full transverse velocity, junction shifts included; contracted like M).

with the tensors contracted as

    (M1:q)_{sr}   = M1[s, r, k] q_k            (M2:qq)_{sr} = M2[s, r, j, k] q_j q_k
    (Q2:qq)_s     = Q2[s, j, k] q_j q_k        (Q3:qqq)_s   = Q3[s, j, k, r] q_j q_k q_r
    (D2:q'q')_s   = D2[s, j, k] q'_j q'_k      (H3:q'q'q)_s = H3[s, j, k, r] q'_j q'_k q_r
    (M3:qqq)_{sr} = M3[s, r, a, b, c] q_a q_b q_c          (M4:qqqq)_{sr} likewise
    (Q5:q^5)_s    = Q5[s, a, b, c, d, e] q_a ... q_e        (A3:qqq)_s = A3[s, a, b, c] q_a q_b q_c
    (H4:q'q'qq)_s = H4[s, j, k, a, b] q'_j q'_k q_a q_b     (H5:q'q'qqq)_s likewise

In the paper's notation (39): M0 = diag(M_s), C = mu, A = a, M1[s, k, j] = b_sjk,
Q2 = c, D2 = d, Q3 = e, H3 = h, M2[s, r, j, k] = p_sjkr, and g_s = int rho2 phi2s - int rho3 phi3s
(the right-hand side moved to the left).

The response point (the case's ``[response]``, for chen2022 v2(l2, t) relative to the base) is
``tip(q) = tip_lin . q + q . tip_quad . q (+ tip_quart:qqqq at order 5)``: the quadratic part
is the junction shift u1(l1) = -1/2 int_0^l1 v1'^2 where a model includes it, the quartic part
its next term -1/8 int_0^l1 v1'^4. ``slope`` samples the slopes v_i' of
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
    # the fifth-order terms (None for the cubic models; :mod:`gmm.lagrange` with order=5)
    M3: np.ndarray | None = None
    M4: np.ndarray | None = None
    A3: np.ndarray | None = None
    Q5: np.ndarray | None = None
    H4: np.ndarray | None = None
    H5: np.ndarray | None = None
    tip_quart: np.ndarray | None = None
    C1: np.ndarray | None = None
    C2: np.ndarray | None = None
    C3: np.ndarray | None = None
    C4: np.ndarray | None = None
    #: what the time function ws''(t) = a cos(Omega t) of the forcing term ws'' (g + A q) is:
    #: "base", the base acceleration (a = -w0 Omega^2); "force", the level F of point forces
    #: (a = F; g, A, A3 hold minus their generalized force, :func:`gmm.lagrange.force_tensors`)
    drive: str = "base"
    #: a second forcing channel ws''(t) = a sin(Omega t) on g2 + A2 q (+ A32:qqq at order 5): point
    #: forces out of phase with the first (a cos(phase) on g, A, A3 and -a sin(phase) here); None
    g2: np.ndarray | None = None
    A2: np.ndarray | None = None
    A32: np.ndarray | None = None

    #: the fifth-order tensors, in the order the kernels take them
    HIGHER = ("M3", "M4", "A3", "Q5", "H4", "H5", "C1", "C2", "C3", "C4")

    @property
    def n(self) -> int:
        return len(self.g)

    @property
    def order(self) -> int:
        """Highest power of the amplitude in the forces: 3, or 5 with the fifth-order tensors."""
        return 5 if self.M4 is not None else 3

    def higher(self) -> tuple[np.ndarray, ...]:
        """(M3, M4, A3, Q5, H4, H5, C1, C2, C3, C4), zero-filled for a cubic model."""
        if self.order == 5:
            return tuple(getattr(self, k) for k in self.HIGHER)
        n = self.n
        return tuple(np.zeros((n,) * r) for r in (5, 6, 4, 6, 5, 6, 3, 4, 5, 6))

    def phasor_g(self) -> np.ndarray:
        """g - i g2: the linear forcing pattern as a phasor, a cos(Omega t) g + a sin(Omega t) g2 =
        Re(a (g - i g2) exp(i Omega t)); g itself with one channel."""
        return self.g if self.g2 is None else self.g - 1j * self.g2

    def damping(self, q: np.ndarray) -> np.ndarray:
        """C(q), shape (n, n) (C for a cubic model)."""
        if self.order != 5:
            return self.C
        return (self.C + _power(self.C1, q, 1) + _power(self.C2, q, 2) + _power(self.C3, q, 3)
                + _power(self.C4, q, 4))

    @classmethod
    def linear(cls, name, M0, C, K, g, tip_lin, slope, omega, drive: str = "base", **info) -> "PolyRom":
        n = len(g)
        z2, z3, z4 = np.zeros((n, n)), np.zeros((n, n, n)), np.zeros((n, n, n, n))
        return cls(name=name, M0=M0, C=C, K=K, g=g, A=z2, M1=z3, M2=z4, Q2=z3, Q3=z4, D2=z3, H3=z4,
                   tip_lin=tip_lin, tip_quad=z2, slope=slope, omega=omega, info=info, drive=drive)

    def restrict(self, terms: str) -> "PolyRom":
        """Keep only quadratic (``"quadratic"``) or cubic (``"cubic"``) nonlinear terms of the
        equations (Figs. 10-12), or ``"both"``, or none (``"linear"``).

        Quadratic terms of the equations: M1 (q q''), Q2, D2, A (ws'' q, parametric); cubic:
        M2 (q q q''), Q3, H3. The output map keeps its quadratic part in every case. The figures
        split a cubic model: a fifth-order model loses its quartic and quintic terms in every
        restriction (and keeps the quartic part of its output map).
        """
        if terms == "both":
            return self
        z = np.zeros_like
        quad = dict(M1=z(self.M1), Q2=z(self.Q2), D2=z(self.D2), A=z(self.A))
        if self.A2 is not None:
            quad.update(A2=z(self.A2), **({} if self.A32 is None else {"A32": z(self.A32)}))
        cubic = dict(M2=z(self.M2), Q3=z(self.Q3), H3=z(self.H3))
        if self.order == 5:
            quad.update({k: z(getattr(self, k)) for k in self.HIGHER})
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
        M = self.M0 + np.einsum("srk,k->sr", self.M1, q) + np.einsum("srjk,j,k->sr", self.M2, q, q)
        if self.order == 5:
            M = M + _power(self.M3, q, 3) + _power(self.M4, q, 4)
        return M

    def forces(self, q: np.ndarray, qd: np.ndarray, ws_ddot: float, ws2: float = 0.0) -> np.ndarray:
        """Everything but M(q) q'': C q' + K q + ... + ws''(g + A q) (+ ws2 (g2 + A2 q) of a second
        channel), shape (n,)."""
        f = (self.damping(q) @ qd + self.K @ q + np.einsum("sjk,j,k->s", self.Q2, q, q)
             + np.einsum("sjkr,j,k,r->s", self.Q3, q, q, q) + np.einsum("sjk,j,k->s", self.D2, qd, qd)
             + np.einsum("sjkr,j,k,r->s", self.H3, qd, qd, q) + ws_ddot * (self.g + self.A @ q))
        if self.order == 5:
            f = (f + _power(self.Q5, q, 5) + ws_ddot * _power(self.A3, q, 3)
                 + _power(_power(self.H4, q, 2), qd, 2) + _power(_power(self.H5, q, 3), qd, 2))
        if self.g2 is not None and ws2:
            f = f + ws2 * (self.g2 + self.A2 @ q)
            if self.A32 is not None:
                f = f + ws2 * _power(self.A32, q, 3)
        return f

    def acceleration(self, q, qd, ws_ddot: float) -> np.ndarray:
        """q'' = -M(q)^-1 (forces)."""
        return -np.linalg.solve(self.mass(q), self.forces(q, qd, ws_ddot))

    def tip(self, q) -> np.ndarray:
        """Response point displacement for q of shape (n,) or (m, n)."""
        q = np.asarray(q)
        out = q @ self.tip_lin + np.einsum("...j,jk,...k->...", q, self.tip_quad, q)
        if self.tip_quart is not None:          # as (q q) . T . (q q): a 5-operand einsum is slow
            qq = (q[..., :, None] * q[..., None, :]).reshape(q.shape[:-1] + (-1,))
            n2 = qq.shape[-1]
            out = out + np.sum((qq @ self.tip_quart.reshape(n2, n2)) * qq, axis=-1)
        return out

    def tip_velocity(self, q, qd) -> np.ndarray:
        q, qd = np.asarray(q), np.asarray(qd)
        sym = self.tip_quad + self.tip_quad.T
        out = qd @ self.tip_lin + np.einsum("...j,jk,...k->...", qd, sym, q)
        if self.tip_quart is not None:            # tip_quart is fully symmetric (gmm.lagrange)
            n = self.n
            qqq = (q[..., :, None, None] * q[..., None, :, None] * q[..., None, None, :]).reshape(q.shape[:-1] + (-1,))
            out = out + 4.0 * np.sum(qd * (qqq @ self.tip_quart.reshape(n, n**3).T), axis=-1)
        return out

    def max_slope(self, q) -> float:
        """Largest |v_i'| over the sampled points for q of shape (n,) or (m, n)."""
        return float(np.abs(np.asarray(q) @ self.slope.T).max())


def _power(T: np.ndarray, v: np.ndarray, k: int) -> np.ndarray:
    """T contracted k times with v on its last axes: T[..., a1, .., ak] v_a1 .. v_ak."""
    for _ in range(k):
        T = T @ v
    return T


def drive(rom, omega, w0: float) -> tuple[float, float, float]:
    """(a, da/dOmega, da/dw0) of the forcing's time function ws''(t) = a cos(Omega t) at
    excitation level w0 (:attr:`PolyRom.drive`): a = -w0 Omega^2 for base motion, a = w0 (the
    force level F) for point forces."""
    if getattr(rom, "drive", "base") == "force":
        return float(w0), 0.0, 1.0
    return -w0 * omega**2, -2.0 * w0 * omega, -omega**2


def linear_steady(K: np.ndarray, M: np.ndarray, C: np.ndarray, g: np.ndarray, Omega, w0: float,
                  forced: bool = False) -> np.ndarray:
    """Complex amplitudes Q of the steady orbit q = Re(Q exp(i Omega t)) of the linear part
    M q'' + C q' + K q = -ws''(t) g under ws = w0 cos(Omega t):
    (K - Omega^2 M + i Omega C) Q = w0 Omega^2 g; ``forced`` (a ROM driven by point forces,
    ws'' = w0 cos(Omega t), :func:`drive`): (K - Omega^2 M + i Omega C) Q = -w0 g.

    The one implementation of the linear steady orbit (the linear frequency response, the
    shooting's first guess, the FE start on the linear orbit and the studies' residuals).
    ``Omega`` scalar gives Q of shape (n,), an array of shape (m,) gives (m, n).
    """
    Om = np.asarray(Omega, dtype=float)
    W = np.atleast_1d(Om)[:, None, None]
    Z = K[None] - W**2 * M[None] + 1j * W * C[None]
    scale = -w0 * np.ones_like(W[..., 0]) if forced else w0 * W[..., 0] ** 2
    Q = np.linalg.solve(Z, (scale * g[None, :])[..., None])[..., 0]
    return Q[0] if Om.ndim == 0 else Q
