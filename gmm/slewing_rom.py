"""ROM (b): the energy-consistent n-mode model of a nonlinear-curvature, inextensible cantilever
clamped to a rotating hub (the project's derivation; balthazar2004 prints only its result, eq. 1).

Kinematics. In the hub frame (angle theta) the point at arc length s sits at (X + u, v), X = r + s;
inextensibility (1 + u')^2 + v'^2 = 1 gives u = u2 + u4 + O(v^6), u2 = -1/2 int_0^s v'^2,
u4 = -1/8 int_0^s v'^4. Its inertial speed squared is (u' - theta' v)^2 + (v' + theta' (X + u))^2
(dots on u, v: time rates in the hub frame), so the beam's kinetic energy is
m/2 int [u'^2 + v'^2 + theta'^2 ((X + u)^2 + v^2) + 2 theta' ((X + u) v' - v u')]: centrifugal
(theta'^2 terms), Coriolis (theta' terms) and axial-shortening inertia (u'^2) all follow from it.
The curvature of the inextensible beam, kappa = v'' / sqrt(1 - v'^2), gives the strain energy
EI/2 int kappa^2 = EI/2 int (v''^2 + v'^2 v''^2) + O(v^6).

Generalized coordinates z = (theta, q_1..q_n), v(s) = sum psi_k(s) q_k with psi_k(s) = phi_k(s/L)
the unit-mean-square cantilever modes of :mod:`gmm.slewing_modes` (q in metres). With m = rho A,
the Lagrangian truncated at degree 4 in (q, q') (exact in theta') is

    T = 1/2 z'^T M(q) z',    V = 1/2 K:qq + 1/2 W:qqqq,
    M_tt(q) = J + I_b + S2:qq + S4:qqqq,   M_tq(q) = a + B:qq,   M_qq(q) = mL 1 + N:qq,

    a_i    = m int X psi_i                        (hub-beam coupling; c1, d1 of the paper * m L^2)
    I_b    = m int X^2                            (rigid beam about the axis)
    S2_ij  = m int psi_i psi_j - m int X P_ij     (centrifugal softening - stiffening)
    S4     = m int (P P / 4 - X R / 4)            (quartic centrifugal terms)
    B_ijk  = m int (-psi_i P_jk / 2 + psi_j P_ki) (Coriolis / axial-shortening coupling)
    N_ijkl = m int P_ik P_jl                      (axial-shortening inertia)
    K_ij   = EI int psi_i'' psi_j'',  W_abcd = EI int psi_a' psi_b' psi_c'' psi_d''  (curvature)
    P_ij(s) = int_0^s psi_i' psi_j',  R_ijkl(s) = int_0^s psi_i' psi_j' psi_k' psi_l'.

Lagrange's equations with the hub torque Q_t = Ng Kt i - Ng^2 Cm theta' (validate.motor):
    M(q) z'' + h(q, q', theta') = (Q_t, 0),
    h_t = (dM_tt/dq . q') theta' + q'^T DB q',                        DB_ik = dM_tq_i/dq_k
    h_a = theta' (DB - DB^T)_ak q'_k + (2 N_abkl - N_bkal) q'_b q'_k q_l
          - 1/2 theta'^2 dM_tt/dq_a + (K q)_a + 2 (W:qqq)_a.

Undamped and unforced, E = T + V and the angular momentum M_tt theta' + M_tq . q' are conserved
exactly by these equations (tests check both). The moment of the beam on the hub is
M_root = -dH_b/dt with H_b = (M_tt - J) theta' + M_tq . q', i.e. J theta'' - Q_t.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import permutations

import numba
import numpy as np
from scipy.linalg import eigh

from .quadrature import cumulative_matrix, gauss_legendre
from .slewing_modes import CantileverModes


def _sym(T: np.ndarray, axes: tuple[int, ...]) -> np.ndarray:
    """Average of T over all permutations of the given axes."""
    perms = list(permutations(axes))
    out = np.zeros_like(T)
    full = list(range(T.ndim))
    for p in perms:
        order = full.copy()
        for src, dst in zip(axes, p):
            order[src] = dst
        out += np.transpose(T, order)
    return out / len(perms)


@dataclass(frozen=True)
class HubBeamRom:
    """Tensors of ROM (b) for one beam (SI units, q in metres); the hub inertia J is separate.

    Attributes are named as in the module docstring; ``tip`` (n,) maps q to the transverse tip
    deflection v(L) in the hub frame, ``root_curvature`` (n,) to v''(0), ``omega0`` are the
    clamped-free frequencies (rad/s).
    """

    L: float
    m: float
    EI: float
    radius: float
    a: np.ndarray
    I_b: float
    Mq0: np.ndarray
    S2: np.ndarray
    S4: np.ndarray
    B: np.ndarray
    N: np.ndarray
    K: np.ndarray
    W: np.ndarray
    tip: np.ndarray
    root_curvature: np.ndarray
    omega0: np.ndarray

    @property
    def n(self) -> int:
        return len(self.a)

    # ------------------------------------------------------------------ building

    @classmethod
    def build(cls, n: int, L: float, rhoA: float, EI: float, radius: float = 0.0,
              points: int = 24, panels: int = 6) -> "HubBeamRom":
        """Assemble the tensors by composite Gauss-Legendre quadrature (nested integrals by the
        cumulative quadrature matrix, exact to round-off for these smooth integrands).

        Parameters
        ----------
        n : int
            Number of cantilever modes.
        L, rhoA, EI, radius : float
            Beam length (m), mass per length (kg/m), bending stiffness (N m^2), root radius (m).
        """
        modes = CantileverModes(n)
        xi, w = gauss_legendre(0.0, 1.0, points, panels)
        C = cumulative_matrix(0.0, 1.0, points, panels)
        s, ws = L * xi, L * w
        X = radius + s
        p0 = modes.phi(xi, 0)
        p1 = modes.phi(xi, 1) / L
        p2 = modes.phi(xi, 2) / L**2
        m = rhoA
        P = L * np.einsum("pq,jkq->jkp", C, p1[:, None, :] * p1[None, :, :])
        R = L * np.einsum("pq,ijklq->ijklp", C, np.einsum("iq,jq,kq,lq->ijklq", p1, p1, p1, p1))
        a = m * p0 @ (ws * X)
        I_b = m * float(ws @ X**2)
        Mq0 = m * (p0 * ws) @ p0.T
        S2 = Mq0 - m * np.einsum("p,ijp->ij", ws * X, P)
        S4 = m * (0.25 * np.einsum("p,ijp,klp->ijkl", ws, P, P) - 0.25 * np.einsum("p,ijklp->ijkl", ws * X, R))
        B = m * (-0.5 * np.einsum("p,ip,jkp->ijk", ws, p0, P) + np.einsum("p,jp,kip->ijk", ws, p0, P))
        N = m * np.einsum("p,ikp,jlp->ijkl", ws, P, P)
        K = EI * (p2 * ws) @ p2.T
        W = EI * np.einsum("p,ap,bp,cp,dp->abcd", ws, p1, p1, p2, p2)
        return cls(L=L, m=m, EI=EI, radius=radius, a=a, I_b=I_b, Mq0=Mq0, S2=_sym(S2, (0, 1)),
                   S4=_sym(S4, (0, 1, 2, 3)), B=_sym(B, (1, 2)), N=_sym(N, (2, 3)), K=0.5 * (K + K.T),
                   W=_sym(W, (0, 1, 2, 3)), tip=modes.phi(1.0, 0)[:, 0].copy(),
                   root_curvature=modes.phi(0.0, 2)[:, 0] / L**2, omega0=modes.omega(EI, rhoA, L))

    # ------------------------------------------------------------------ reduced variants

    #: ``variant`` names of :meth:`reduced`
    VARIANTS = ("full", "linear_curvature", "linear")

    def reduced(self, variant: str) -> "HubBeamRom":
        """The same model with nonlinear terms removed, to measure what they contribute.

        ``"full"``: unchanged; ``"linear_curvature"``: W = 0 (strain energy EI/2 int v''^2, the
        paper's "linear curvature" alternative), inertia nonlinearities kept; ``"linear"``: every
        term of degree > 2 in (q, q') dropped (W = N = B = S4 = 0), keeping the centrifugal
        stiffening S2 theta'^2 (linear in q), the standard linear slewing-beam model.
        """
        if variant == "full":
            return self
        if variant == "linear_curvature":
            return replace(self, W=np.zeros_like(self.W))
        if variant == "linear":
            return replace(self, W=np.zeros_like(self.W), N=np.zeros_like(self.N), B=np.zeros_like(self.B),
                           S4=np.zeros_like(self.S4))
        raise ValueError(f"variant {variant!r}; expected one of {', '.join(self.VARIANTS)}")

    # ------------------------------------------------------------------ inertia

    def M_tt(self, q, J: float) -> float:
        return J + self.I_b + q @ self.S2 @ q + np.einsum("ijkl,i,j,k,l->", self.S4, q, q, q, q)

    def M_tq(self, q) -> np.ndarray:
        return self.a + np.einsum("ijk,j,k->i", self.B, q, q)

    def M_qq(self, q) -> np.ndarray:
        return self.Mq0 + np.einsum("ijkl,k,l->ij", self.N, q, q)

    def mass(self, q, J: float) -> np.ndarray:
        """M(q) of z = (theta, q), shape (n + 1, n + 1)."""
        n = self.n
        M = np.empty((n + 1, n + 1))
        M[0, 0] = self.M_tt(q, J)
        M[0, 1:] = M[1:, 0] = self.M_tq(q)
        M[1:, 1:] = self.M_qq(q)
        return M

    # ------------------------------------------------------------------ forces

    def h(self, q, qd, thd) -> np.ndarray:
        """Velocity and stiffness terms h(q, q', theta') of M z'' + h = Q, shape (n + 1,)."""
        S4q3 = np.einsum("ijkl,j,k,l->i", self.S4, q, q, q)
        dMtt = 2.0 * self.S2 @ q + 4.0 * S4q3
        DB = 2.0 * np.einsum("ijk,j->ik", self.B, q)
        Nq = np.einsum("abkl,l->abk", self.N, q)
        gam = 2.0 * np.einsum("abk,b,k->a", Nq, qd, qd) - np.einsum("bka,b,k->a", Nq, qd, qd)
        out = np.empty(self.n + 1)
        out[0] = (dMtt @ qd) * thd + qd @ DB @ qd
        out[1:] = (thd * (DB - DB.T) @ qd + gam - 0.5 * thd**2 * dMtt + self.K @ q
                   + 2.0 * np.einsum("abcd,b,c,d->a", self.W, q, q, q))
        return out

    def evaluate(self, q, qd, thd, torque: float, J: float, ideal: bool) -> tuple[float, np.ndarray, float]:
        """(theta'', q'', M_root) in compiled code: nonideal (hub loaded by the beam, torque Q_t)
        or ideal (theta'' = Q_t / J, the motor alone, imposed on the beam)."""
        return _evaluate(self.a, self.I_b, self.Mq0, self.S2, self.S4, self.B, self.N, self.K, self.W,
                         np.ascontiguousarray(q, dtype=np.float64), np.ascontiguousarray(qd, dtype=np.float64),
                         float(thd), float(torque), float(J), bool(ideal))

    def accelerations(self, q, qd, thd, torque: float, J: float) -> np.ndarray:
        """(theta'', q'') of the nonideal system for a given hub torque Q_t."""
        rhs = -self.h(q, qd, thd)
        rhs[0] += torque
        return np.linalg.solve(self.mass(q, J), rhs)

    def beam_accelerations(self, q, qd, thd, thdd) -> np.ndarray:
        """q'' with theta(t) prescribed (the ideal system)."""
        rhs = -self.h(q, qd, thd)[1:] - self.M_tq(q) * thdd
        return np.linalg.solve(self.M_qq(q), rhs)

    def root_moment(self, q, qd, thd, thdd, qdd) -> float:
        """Moment of the beam on the hub, -dH_b/dt (N m)."""
        return -((self.M_tt(q, 0.0)) * thdd + self.M_tq(q) @ qdd + self.h(q, qd, thd)[0])

    # ------------------------------------------------------------------ energies

    def kinetic(self, q, qd, thd, J: float = 0.0) -> float:
        """T of hub (inertia J) and beam."""
        z = np.r_[thd, qd]
        return 0.5 * z @ self.mass(q, J) @ z

    def strain(self, q) -> float:
        """V = 1/2 EI int kappa^2 to degree 4."""
        return 0.5 * q @ self.K @ q + 0.5 * np.einsum("abcd,a,b,c,d->", self.W, q, q, q, q)

    def angular_momentum(self, q, qd, thd, J: float) -> float:
        return self.M_tt(q, J) * thd + self.M_tq(q) @ qd

    # ------------------------------------------------------------------ linear limits

    def linear_frequencies(self, J: float | None = None, spin: float = 0.0) -> np.ndarray:
        """Natural frequencies (rad/s) of the model linearized about rest or steady spin.

        ``J=None``: theta prescribed (clamped hub), spinning at ``spin`` rad/s:
        M_qq q'' + (K - spin^2 S2) q = 0. ``J`` given: free hub of inertia J at rest (the rigid
        mode omega = 0 is dropped).
        """
        if J is None:
            w2 = eigh(self.K - spin**2 * self.S2, self.Mq0, eigvals_only=True)
            return np.sqrt(np.clip(w2, 0.0, None))
        n = self.n
        M = np.zeros((n + 1, n + 1))
        M[0, 0] = J + self.I_b
        M[0, 1:] = M[1:, 0] = self.a
        M[1:, 1:] = self.Mq0
        K = np.zeros_like(M)
        K[1:, 1:] = self.K
        w2 = eigh(K, M, eigvals_only=True)
        return np.sqrt(np.clip(w2[1:], 0.0, None))


@numba.njit(cache=True)
def _cubic(T, q, i):
    """sum_jkl T[i, j, k, l] q_j q_k q_l."""
    n = q.shape[0]
    acc = 0.0
    for j in range(n):
        for k in range(n):
            qjk = q[j] * q[k]
            for l in range(n):
                acc += T[i, j, k, l] * qjk * q[l]
    return acc


@numba.njit(cache=True)
def _evaluate(a, I_b, Mq0, S2, S4, B, N, K, W, q, qd, thd, torque, J, ideal):
    """Compiled :meth:`HubBeamRom.h` + solve (the same formulas, loops over n <= 8)."""
    n = a.shape[0]
    S2q = S2 @ q
    S4q3 = np.zeros(n)
    for i in range(n):
        S4q3[i] = _cubic(S4, q, i)
    dMtt = 2.0 * S2q + 4.0 * S4q3
    Mtt = J + I_b + q @ S2q + q @ S4q3
    DB = np.zeros((n, n))
    Mtq = a.copy()
    for i in range(n):
        for k in range(n):
            acc = 0.0
            for j in range(n):
                acc += B[i, j, k] * q[j]
            DB[i, k] = 2.0 * acc
            Mtq[i] += acc * q[k]
    Nq = np.zeros((n, n, n))
    Mqq = Mq0.copy()
    for i in range(n):
        for j in range(n):
            for k in range(n):
                acc = 0.0
                for l in range(n):
                    acc += N[i, j, k, l] * q[l]
                Nq[i, j, k] = acc
                Mqq[i, j] += acc * q[k]
    h = np.zeros(n + 1)
    h[0] = (dMtt @ qd) * thd + qd @ (DB @ qd)
    Kq = K @ q
    for aa in range(n):
        cor = 0.0
        gam = 0.0
        for k in range(n):
            cor += (DB[aa, k] - DB[k, aa]) * qd[k]
            for b in range(n):
                gam += (2.0 * Nq[aa, b, k] - Nq[b, k, aa]) * qd[b] * qd[k]
        cub = _cubic(W, q, aa)
        h[aa + 1] = thd * cor + gam - 0.5 * thd * thd * dMtt[aa] + Kq[aa] + 2.0 * cub
    if ideal:
        thdd = torque / J
        qdd = np.linalg.solve(Mqq, -h[1:] - Mtq * thdd)
    else:
        M = np.zeros((n + 1, n + 1))
        M[0, 0] = Mtt
        M[0, 1:] = Mtq
        M[1:, 0] = Mtq
        M[1:, 1:] = Mqq
        rhs = -h
        rhs[0] += torque
        z = np.linalg.solve(M, rhs)
        thdd = z[0]
        qdd = z[1:].copy()
    mroot = -((Mtt - J) * thdd + Mtq @ qdd + h[0])
    return thdd, qdd, mroot
