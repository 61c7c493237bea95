"""The exact-kinematics ROM ("kinematic" model): the inextensible beam fields reconstructed from
the modal coordinates without truncation, the energies by quadrature at every evaluation.

The reference that shows where the polynomial ROMs of :mod:`gmm.lagrange` (order 3 and 5) stop
being enough. The kinematics are those of :func:`gmm.lagrange.tree_fields` with the
foreshortening and the curvature left whole: with v_i = phi_i . q the transverse field of beam i
(v_i' = sin(theta_i)) and s = v_i', nu = v_i'' at the quadrature points,

    U_i(x) = u_i . q + U0_i(q) - int_0^x f(s),   V_i(x) = phi_i(x) . q + V0_i(q),
    f(s) = 1 - sqrt(1 - s^2),                    kappa^2 = nu^2 h(s),  h(s) = 1 / (1 - s^2),

(U0_i, V0_i) the nonlinear part of the parent's end displacement turned by the junction angle
(for the T: v2(0) = -v3(0) = u1(l1) = -int_0^l1 f(v1')). Every nonlinear displacement is then a
fixed linear map of the point values f(s_j): X(q) = L q + Z f(S q), with S the stacked phi' rows
and Z built once from the cumulative quadrature and the junction recursion. Hence

    X'  = L q' + Z [f'(s) s'],       X'' = L q'' + Z [f''(s) s'^2 + f'(s) s''],
    J   = dX/dq = L + Z diag(f'(s)) S,

and Lagrange's equations (every material point's inertia force projected, sum rho J^T X''; the
base acceleration likewise; the damping (13) on the transverse components; the potential's
gradient) give the residual

    r = sum rho w J^T (X'' + ws'' e) + c sum_transverse w J^T X' + grad V,
    grad V = D2^T (EI w nu h(s)) + S^T (EI w nu^2 h'(s) / 2).

``order`` 3 or 5 replaces f and h by their truncations (s^2/2, 1 + s^2; s^2/2 + s^4/8,
1 + s^2 + s^4): order 3 is then the cubic Lagrangian ROM exactly (``tests/test_rom_order5.py``
compares the residuals), order 5 the fifth-order kinematics (whose energies, unlike those of
the polynomial order-5 model, keep every power the truncated kinematics produce).

For harmonic balance (:mod:`gmm.hb`) the model supplies ``time_terms`` with the tangents
dr/dq, dr/dq' by the complex step (exact to round-off: f, h are analytic) and dr/dq'' = M(q);
the AFT is not exact for this non-polynomial residual, so it samples as a seventh-order
polynomial would (8H + 2 samples for the residual; the aliasing left is checked by raising
the sample count in the tests). Hill stability (:func:`gmm.hb.monodromy`) uses the same
tangents.

It has no compiled kernel: time integration and shooting (:func:`gmm.dynamics.integrate`
dispatches here) run the same fixed-step RK4 in numpy (:func:`integrate_rk4`), the monodromy
matrix by the complex step through the whole integration: the flow is analytic in the initial
state, so Im y(T; y0 + i h e_k) / h = dy(T)/dy0_k to round-off, the 2n columns integrated as one
batch beside the real trajectory.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from threadpoolctl import threadpool_limits

from .linear import damping_matrix, response_tip, slope_samples
from .modes import GlobalModes
from .quadrature import cumulative_matrix, gauss_legendre

#: (f, h) of the exact kinematics and of its truncations, and their derivatives f', f'', h'
KINEMATICS = {
    "exact": (lambda s: 1.0 - np.sqrt(1.0 - s * s), lambda s: s / np.sqrt(1.0 - s * s),
              lambda s: (1.0 - s * s) ** -1.5, lambda s: 1.0 / (1.0 - s * s), lambda s: 2.0 * s / (1.0 - s * s) ** 2),
    3: (lambda s: 0.5 * s * s, lambda s: s, lambda s: np.ones_like(s), lambda s: 1.0 + s * s, lambda s: 2.0 * s),
    5: (lambda s: 0.5 * s * s + 0.125 * s**4, lambda s: s + 0.5 * s**3, lambda s: 1.0 + 1.5 * s * s,
        lambda s: 1.0 + s * s + s**4, lambda s: 2.0 * s + 4.0 * s**3),
}


@dataclass(frozen=True)
class KinematicRom:
    """The exact (or truncated) inextensible kinematics of a tree of beams on the global modes
    (module docstring). Attributes M0, C, K, g are the linear part (as a PolyRom's)."""

    name: str
    kinematics: Any
    L: np.ndarray          # (c, n) linear part of the displacement components
    Z: np.ndarray          # (c, m) map of the point values f(s_j) to the components
    S: np.ndarray          # (m, n) phi' at the points
    D2: np.ndarray         # (m, n) phi''
    rw: np.ndarray         # (c,) rho x weight of each component
    cw: np.ndarray         # (c,) damping c x weight (transverse components only)
    ew: np.ndarray         # (c,) rho x weight x cosine to the base motion
    EIw: np.ndarray        # (m,)
    tip_row: int           # component of the response point
    M0: np.ndarray
    C: np.ndarray
    K: np.ndarray
    g: np.ndarray
    slope: np.ndarray
    omega: np.ndarray
    order: int = 7         # sampling of the AFT (module docstring)
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.S.shape[1]

    # ------------------------------------------------------------------ fields

    def _f(self, k: int):
        return KINEMATICS[self.kinematics][k]

    def displacement(self, q):
        """X (..., c) for q (..., n) (real or complex)."""
        s = q @ self.S.T
        return q @ self.L.T + self._f(0)(s) @ self.Z.T

    def tip(self, q) -> np.ndarray:
        return np.asarray(self.displacement(np.asarray(q)))[..., self.tip_row]

    def tip_velocity(self, q, qd) -> np.ndarray:
        """d/dt of :meth:`tip`: the response point's row of X' = L q' + Z [f'(s) s']."""
        q, qd = np.asarray(q), np.asarray(qd)
        s, sd = q @ self.S.T, qd @ self.S.T
        return qd @ self.L[self.tip_row] + (self._f(1)(s) * sd) @ self.Z[self.tip_row]

    def max_slope(self, q) -> float:
        return float(np.abs(np.asarray(q) @ self.slope.T).max())

    def mass(self, q) -> np.ndarray:
        """M(q) = sum rho w J^T J, (..., n, n), with J = L + Z G, G = diag(f'(s)) S:
        L^T R L + L^T R Z G + (.)^T + G^T (Z^T R Z) G from the products precomputed in
        ``_mass_parts`` (the components never formed: c x m is the large dimension)."""
        A, B, C = self._mass_parts
        G = self._f(1)(np.asarray(q) @ self.S.T)[..., :, None] * self.S    # (..., m, n)
        BG = B @ G
        return A + BG + np.swapaxes(BG, -1, -2) + np.swapaxes(G, -1, -2) @ (C @ G)

    @functools.cached_property
    def _mass_parts(self):
        RL, RZ = self.rw[:, None] * self.L, self.rw[:, None] * self.Z
        return self.L.T @ RL, self.L.T @ RZ, self.Z.T @ RZ

    def _jacobian(self, q):
        s = q @ self.S.T
        return self.L + self.Z @ (self._f(1)(s)[..., :, None] * self.S)

    def residual(self, q, qd, qdd, wsdd):
        """r at states (..., n) with ws'' (...)."""
        s, sd, sdd = q @ self.S.T, qd @ self.S.T, qdd @ self.S.T
        f1 = self._f(1)(s)
        Xd = qd @ self.L.T + (f1 * sd) @ self.Z.T
        Xdd = qdd @ self.L.T + (self._f(2)(s) * sd * sd + f1 * sdd) @ self.Z.T
        y = self.rw * Xdd + self.cw * Xd + np.asarray(wsdd)[..., None] * self.ew
        # J^T y = L^T y + S^T (f'(s) * (Z^T y))
        r = y @ self.L + (f1 * (y @ self.Z)) @ self.S
        nu = q @ self.D2.T
        r = r + (self.EIw * nu * self._f(3)(s)) @ self.D2 + (0.5 * self.EIw * nu * nu * self._f(4)(s)) @ self.S
        return r

    def forcing(self, q) -> np.ndarray:
        """b(q) = sum rho w e J^T (what ws'' multiplies), (N, n)."""
        s = q @ self.S.T
        return self.ew @ self.L + (self._f(1)(s) * (self.ew @ self.Z)) @ self.S

    def acceleration(self, q, qd, wsdd):
        """q'' = -M(q)^-1 r(q, q', 0, ws'') at states (..., n) (real or complex): r is linear in q''
        with the coefficient M(q)."""
        rest = self.residual(q, qd, np.zeros_like(qd), wsdd)
        return -np.linalg.solve(self.mass(q), rest[..., None])[..., 0]

    def time_terms(self, q, qd, qdd, wsdd, *, tangents: bool = True):
        """(r, Kt, Ct, Mt) at the samples, as :func:`gmm.hb.time_terms` returns them; Kt and Ct
        by the complex step along each coordinate (h = 1e-30: no subtraction, exact)."""
        N, n = q.shape
        r = self.residual(q, qd, qdd, wsdd)
        if not tangents:
            return r, None, None, None
        h = 1e-30
        E = 1j * h * np.eye(n)
        qq = q[:, None, :] + E[None]                         # (N, n, n): sample, direction, coordinate
        rows = self.residual(qq, qd[:, None, :], qdd[:, None, :], wsdd[:, None])
        Kt = np.swapaxes(rows.imag / h, 1, 2)                 # [t, s, k] = dr_s/dq_k
        rows = self.residual(q[:, None, :], qd[:, None, :] + E[None], qdd[:, None, :], wsdd[:, None])
        Ct = np.swapaxes(rows.imag / h, 1, 2)
        return r, Kt, Ct, self.mass(q)


def kinematic_rom(modes: GlobalModes, case=None, *, c: float | None = None, kinematics="exact",
                  points: int | None = None, panels: int | None = None) -> KinematicRom:
    """The exact-kinematics ROM of a tree of beams without point masses (module docstring).

    Parameters
    ----------
    modes : GlobalModes
    case : validate.case.Case, optional
        The damping c of (13) and the quadrature (``[gmm] quadrature_points``, ``panels``).
    kinematics : "exact", 3 or 5
        The foreshortening and curvature whole, or truncated as the order-3 / order-5 models.
    """
    if kinematics not in KINEMATICS:
        raise ValueError(f"kinematics {kinematics!r}; expected 'exact', 3 or 5")
    if c is None:
        c = 0.0 if case is None else case.damping.c
    points = points or (case.gmm.quadrature_points if case is not None else 24)
    panels = panels or (case.gmm.panels if case is not None else 4)
    st = modes.structure
    if np.any(np.asarray(st.m_end)) or np.any(np.asarray(st.J_end)):
        raise ValueError("kinematic_rom: point masses are not implemented; use gmm.lagrange")
    n = modes.n
    pa, pn = st.base_projection()
    rules = []
    for i in range(st.nb):
        x, w = gauss_legendre(0.0, st.l[i], points, panels)
        rules.append((x, w, cumulative_matrix(0.0, st.l[i], points, panels)))
    offs = np.cumsum([0] + [len(r[0]) for r in rules])
    m = offs[-1]
    # nonlinear start displacement of each beam as rows over the point values f(s_j)
    U0, V0 = [None] * st.nb, [None] * st.nb
    for i in range(st.nb):
        p = st.parent[i]
        if p < 0:
            U0[i], V0[i] = np.zeros(m), np.zeros(m)
            continue
        ca, sa = st.junction(i)
        end = np.zeros(m)
        end[offs[p]:offs[p + 1]] = rules[p][1]                # int_0^l_p f(s) over the parent
        u_end = U0[p] - end
        U0[i], V0[i] = ca * u_end + sa * V0[p], -sa * u_end + ca * V0[p]
    L, Z, rw, cw, ew, S, D2, EIw = [], [], [], [], [], [], [], []
    for i, (x, w, Cm) in enumerate(rules):
        k = len(x)
        phi, d1, d2 = (modes.phi(i, x, j).T for j in (0, 1, 2))
        Zu = np.tile(U0[i], (k, 1))
        Zu[:, offs[i]:offs[i + 1]] -= Cm                      # - int_0^x f(s)
        L += [np.broadcast_to(modes.axial[:, i], (k, n)), phi]
        Z += [Zu, np.tile(V0[i], (k, 1))]
        rw += [st.rho[i] * w, st.rho[i] * w]
        cw += [np.zeros(k), c * w]
        ew += [pa[i] * st.rho[i] * w, pn[i] * st.rho[i] * w]
        S.append(d1)
        D2.append(d2)
        EIw.append(st.EI[i] * w)
    L, Z = np.vstack(L), np.vstack(Z)
    r = st.response
    # the response point: the transverse field of the response beam at its end (x = l_r)
    xe = np.array([st.l[r]])
    tipL = response_tip(modes)
    tipZ = V0[r]
    L = np.vstack([L, tipL[None]])
    Z = np.vstack([Z, tipZ[None]])
    rw, cw, ew = (np.concatenate(a + [np.zeros(1)]) for a in (rw, cw, ew))
    S, D2, EIw = np.vstack(S), np.vstack(D2), np.concatenate(EIw)
    K = D2.T @ (EIw[:, None] * D2)
    M0 = (L * rw[:, None]).T @ L
    del xe
    name = "KINEMATIC" if kinematics == "exact" else f"KINEMATIC{kinematics}"
    return KinematicRom(name=name, kinematics=kinematics, L=L, Z=Z, S=S, D2=D2, rw=rw, cw=cw, ew=ew, EIw=EIw,
                        tip_row=len(L) - 1, M0=M0, C=damping_matrix(modes, c, points, panels), K=K,
                        g=ew @ L, slope=slope_samples(modes), omega=modes.omega,
                        info={"c": c, "kinematics": kinematics, "order": kinematics, "quadrature": (points, panels)})


def integrate_rk4(rom: KinematicRom, y0, t0: float, h: float, steps: int, w0: float, omega: float,
                  variational: bool, out: np.ndarray | None = None):
    """Classical RK4 of (q, q')' = (q', :meth:`KinematicRom.acceleration`) under the base motion
    ws = w0 cos(Omega t), as :func:`gmm.odekernel.integrate_rk4` integrates the polynomial ROMs:
    ``steps`` steps of ``h`` from (t0, y0); the states at every step into ``out`` ((steps + 1, 2n)
    or (1, 2n): only the end); returns (y_end, Phi), Phi = dy_end/dy0 with ``variational`` (the
    complex step, module docstring), else the identity."""
    n = rom.n
    y0 = np.asarray(y0, float)
    cs = 1e-30
    if variational:
        Y = np.empty((2 * n + 1, 2 * n), complex)
        Y[:] = y0
        Y[1:] += 1j * cs * np.eye(2 * n)
    else:
        Y = y0[None, :].astype(float)

    with threadpool_limits(1):           # small products: BLAS threads only contend
        return _rk4(rom, Y, t0, h, steps, w0, omega, variational, out, cs)


def _rk4(rom, Y, t0, h, steps, w0, omega, variational, out, cs):
    n = rom.n

    def rate(t, Y):
        q, qd = Y[:, :n], Y[:, n:]
        wsdd = np.full(len(Y), -w0 * omega**2 * np.cos(omega * t))
        return np.concatenate([qd, rom.acceleration(q, qd, wsdd)], axis=1)

    store = out is not None and len(out) == steps + 1
    if store:
        out[0] = Y[0].real
    t = t0
    for k in range(steps):
        k1 = rate(t, Y)
        k2 = rate(t + 0.5 * h, Y + 0.5 * h * k1)
        k3 = rate(t + 0.5 * h, Y + 0.5 * h * k2)
        k4 = rate(t + h, Y + h * k3)
        Y = Y + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        t = t0 + (k + 1) * h
        if store:
            out[k + 1] = Y[0].real
    y_end = Y[0].real.copy()
    if out is not None and not store:
        out[0] = y_end
    Phi = (Y[1:].imag / cs).T if variational else np.eye(2 * n)
    return y_end, Phi
