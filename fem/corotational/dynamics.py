"""Compiled generalized-alpha time integration (Chung & Hulbert 1993) with Newton.

Equations of motion in the frame translating with the base (the clamp at rest in it):

    M q_ddot + D q_dot + f_int(q) = -ws_ddot(t) M T                                   (1)

q the displacements relative to the base, T every translation moved along the base motion,
ws(t) = w0 cos(Omega t). With the constant mass matrix of :mod:`.element` this is the inertial
frame's equation with the clamp moving by ws(t) T, exactly: f_int is invariant under
translations and (13) damps the velocity relative to the base.

Generalized-alpha (Chung & Hulbert 1993): with x_{n+1-a} = (1 - a) x_{n+1}
+ a x_n,

    M a_{n+1-am} + D v_{n+1-af} + f_int(q_{n+1-af}) = F(t_{n+1-af})
    q_{n+1} = q_n + h v_n + h^2 ((1/2 - beta) a_n + beta a_{n+1})
    v_{n+1} = v_n + h ((1 - gamma) a_n + gamma a_{n+1})

am = (2 rho - 1) / (rho + 1), af = rho / (rho + 1), gamma = 1/2 - am + af,
beta = (1 - am + af)^2 / 4 for the spectral radius rho = rho_inf. Second order for every rho;
rho = 1 is the implicit midpoint rule (M (v1 - v0) / h = -f_int((q0 + q1) / 2), symplectic:
no energy drift). Newton on q_{n+1} with the exact Jacobian

    S = (1 - am) / (beta h^2) M + (1 - af) gamma / (beta h) D + (1 - af) K_t(q_{n+1-af})

factored by banded L D L^T every iteration. Converged when an increment is below ``tol`` x
``scale`` in every coordinate (a length for translations, 1 rad for rotations; the remaining
error is then of the order of its square), or when the next increment -- the residual at the
updated state back-substituted through this iteration's factorization, a force-only assembly
instead of a second factorization -- is below it, or has stopped decreasing within 1e3 x
``tol`` (round-off floor of a very tight tolerance). The predictor extrapolates the
acceleration linearly, so near a steady state the first increment is already below ``tol``:
one factorization per step. The whole loop over steps
and iterations is one compiled call.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .assembly import assemble_internal, band_ldl, band_matvec, band_matvec2, band_solve  # noqa: F401


def alpha_parameters(rho_inf: float) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, gamma, beta) of Chung & Hulbert (1993) for the spectral radius rho_inf in [0, 1]."""
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return am, af, gamma, beta


@njit(cache=True)
def initial_acceleration(q, v, t, Mb, Db, F_unit, w0, Om, ref, prop, edof, a):
    """a0 = M^-1 (F(t0) - D v0 - f_int(q0)) (consistent start of the scheme); the load
    F(t) = w0 (cos(Om t) F_unit[0] + sin(Om t) F_unit[1]) (:class:`Integrator`)."""
    n = q.shape[0]
    f = np.empty(n)
    dv = np.empty(n)
    Kb = np.zeros(Mb.shape)
    assemble_internal(q, ref, prop, edof, f, Kb, 0.0, False)
    band_matvec(Db, v, dv)
    lc, ls = w0 * math.cos(Om * t), w0 * math.sin(Om * t)
    for i in range(n):
        a[i] = lc * F_unit[0, i] + ls * F_unit[1, i] - dv[i] - f[i]
    L = np.zeros(Mb.shape)
    first = np.empty(n, dtype=np.int64)
    band_ldl(Mb, L, first)
    band_solve(L, a, first)


@njit(cache=True)
def scaled_max(r, scale, start):
    """max(start, max_i |r_i| / scale_i), NaN if any term is NaN: the convergence measure of an
    increment in the units of each coordinate (a length for translations, 1 rad for rotations)."""
    out = start
    for i in range(r.shape[0]):
        e = abs(r[i]) / scale[i]
        if not e <= out:            # also catches NaN
            out = e
    return out


@njit(cache=True)
def _midpoint(q, q1, af, qm):
    """q_{n+1-af}."""
    for i in range(q.shape[0]):
        qm[i] = (1.0 - af) * q1[i] + af * q[i]


@njit(cache=True)
def _residual(a, v, a1, v1, am, af, Mb, Db, F_unit, lc, ls, f, work, tmp, r):
    """r = F(t_{n+1-af}) - M a_{n+1-am} - D v_{n+1-af} - f_int(q_{n+1-af}) (f given)."""
    n = a.shape[0]
    for i in range(n):
        work[i] = (1.0 - am) * a1[i] + am * a[i]
        tmp[i] = (1.0 - af) * v1[i] + af * v[i]
    band_matvec2(Mb, work, Db, tmp, r)
    for i in range(n):
        r[i] = lc * F_unit[0, i] + ls * F_unit[1, i] - r[i] - f[i]


@njit(cache=True)
def integrate(q, v, a, a_prev, t0, h, nsteps, Mb, Db, F_unit, w0, Om, ref, prop, edof, params, scale, tol, max_iter,
              probes, out_t, out_q, out_v, out_offset, stats):
    """Advance (q, v, a) by ``nsteps`` steps of size h from t0, in place.

    Parameters
    ----------
    a_prev : ndarray (n,)
        The acceleration of the step before (for the predictor; equal to ``a`` at the start),
        updated in place.
    params : ndarray (4,)
        alpha_m, alpha_f, gamma, beta.
    probes : ndarray (k,) of int
        Free coordinates recorded after every step into out_q / out_v (rows out_offset + step),
        time into out_t.
    stats : ndarray (2,) of int
        Incremented by the number of steps and of Newton iterations done.

    Returns
    -------
    int
        Steps completed: ``nsteps`` on success; fewer if Newton failed (the failed step is not
        applied) or the state became non-finite.
    """
    am, af, gamma, beta = params[0], params[1], params[2], params[3]
    n = q.shape[0]
    b1 = Mb.shape[1]
    cm = (1.0 - am) / (beta * h * h)
    cd = (1.0 - af) * gamma / (beta * h)
    ck = 1.0 - af
    q1 = np.empty(n)
    v1 = np.empty(n)
    a1 = np.empty(n)
    qm = np.empty(n)
    work = np.empty(n)
    r = np.empty(n)
    f = np.empty(n)
    tmp = np.empty(n)
    S = np.empty((n, b1))
    L = np.empty((n, b1))
    prof = np.empty(n, dtype=np.int64)          # first column of every row of the factor
    # the constant part of S
    S0 = cm * Mb + cd * Db
    for step in range(nsteps):
        t = t0 + step * h
        tm = t + (1.0 - af) * h
        lc, ls = w0 * math.cos(Om * tm), w0 * math.sin(Om * tm)     # the load at t_{n+1-af}
        # predictor: the acceleration extrapolated linearly from the last two steps (O(h^4) in
        # q: near a steady state the first Newton increment is then already below tol)
        for i in range(n):
            a1[i] = 2.0 * a[i] - a_prev[i]
            q1[i] = q[i] + h * v[i] + h * h * ((0.5 - beta) * a[i] + beta * a1[i])
            v1[i] = v[i] + h * ((1.0 - gamma) * a[i] + gamma * a1[i])
        ok = False
        prev = np.inf
        for it in range(max_iter):
            _midpoint(q, q1, af, qm)
            S[:, :] = S0
            assemble_internal(qm, ref, prop, edof, f, S, ck, True)
            _residual(a, v, a1, v1, am, af, Mb, Db, F_unit, lc, ls, f, work, tmp, r)
            if not band_ldl(S, L, prof):
                break
            band_solve(L, r, prof)
            stats[1] += 1
            first = 0.0
            for i in range(n):
                dq = r[i]
                q1[i] += dq
                a1[i] += dq / (beta * h * h)
                v1[i] += gamma * dq / (beta * h)
                e = abs(dq) / scale[i]
                if not e <= first:
                    first = e
            if not math.isfinite(first):
                break
            if first <= tol:                # this increment was already below tol
                ok = True
                break
            # convergence: the next Newton increment, estimated with this (exact) Jacobian from
            # the residual at the updated state, is below tol (a force-only assembly and a
            # back-substitution instead of a second factorization)
            _midpoint(q, q1, af, qm)
            assemble_internal(qm, ref, prop, edof, f, S, 0.0, False)
            _residual(a, v, a1, v1, am, af, Mb, Db, F_unit, lc, ls, f, work, tmp, r)
            band_solve(L, r, prof)
            nxt = scaled_max(r, scale, 0.0)
            if not math.isfinite(nxt):
                break
            # converged; or stalled at round-off just above a very tight tolerance
            if nxt <= tol or (nxt <= 1e3 * tol and nxt >= prev):
                ok = True
                break
            prev = nxt
        if not ok:
            return step
        for i in range(n):
            a_prev[i] = a[i]
            q[i] = q1[i]
            v[i] = v1[i]
            a[i] = a1[i]
        row = out_offset + step
        out_t[row] = t + h
        for k in range(probes.shape[0]):
            out_q[row, k] = q[probes[k]]
            out_v[row, k] = v[probes[k]]
        stats[0] += 1
    return nsteps


@njit(cache=True)
def kinetic_energy(Mb, v):
    """1/2 v^T M v."""
    w = np.empty(v.shape[0])
    band_matvec(Mb, v, w)
    return 0.5 * np.dot(v, w)


class Integrator:
    """One run of :func:`integrate` on a mesh: the state (q, v, a), the workspace and the
    recorded probes.

    Parameters
    ----------
    mesh, asm : Mesh, Assembler
    h, rho_inf, tol, max_iter : float, float, float, int
        Step, spectral radius, Newton tolerance and iteration limit.
    capacity : int
        Steps to make room for in the probe records.
    probes : ndarray of int
        Free coordinates to record after every step.
    motion : validate.signals.BaseMotion, optional
        Base motion ws(t) (None: a held base, free vibration); for point forces its w0 is the
        force level F.
    along : ndarray (2,), optional
        Direction of the base motion.
    forces : ndarray (n,) of complex, optional
        The point forces' load per unit level (:attr:`.model.CorotationalModel.forces`): the
        load is Re(F forces exp(i Omega t)) on a held base instead of -ws'' M T.
    """

    def __init__(self, mesh, asm, h: float, rho_inf: float, tol: float, max_iter: int, capacity: int,
                 probes, *, motion=None, along=None, forces=None):
        self.mesh, self.asm, self.h = mesh, asm, float(h)
        self.Om = 0.0 if motion is None else float(motion.omega)
        level = 0.0 if motion is None else float(motion.w0)
        # the load w0 (cos(Om t) F_unit[0] + sin(Om t) F_unit[1]), w0 here the load's amplitude
        if forces is not None:
            self.w0 = level
            self.F_unit = np.ascontiguousarray(np.stack([forces.real, -forces.imag]))
        else:
            self.w0 = level * self.Om**2
            direction = np.zeros(2) if along is None else np.asarray(along, float)
            self.F_unit = np.stack([asm.mass_times(mesh.translation(direction)), np.zeros(mesh.n)])
        self.params = np.array(alpha_parameters(rho_inf))
        # Newton scale: translations by the longest beam, rotations by 1 rad
        L = max(b.length for b in mesh.beams)
        rot = np.zeros(mesh.n, dtype=bool)
        rot[mesh.dof[:, 2][mesh.dof[:, 2] >= 0]] = True
        self.scale = np.where(rot, 1.0, L)
        self.tol, self.max_iter = float(tol), int(max_iter)
        self.probes = np.asarray(probes, dtype=np.int64)
        self.t = np.zeros(capacity + 1)
        self.pq = np.zeros((capacity + 1, len(self.probes)))
        self.pv = np.zeros((capacity + 1, len(self.probes)))
        self.stats = np.zeros(2, dtype=np.int64)
        self.rows = 0

    def start(self, q0, v0, t0: float) -> None:
        """Set the state at t0 and its consistent acceleration."""
        m = self.mesh
        self.t0 = float(t0)
        self.q, self.v, self.a = np.array(q0, float), np.array(v0, float), np.zeros(m.n)
        initial_acceleration(self.q, self.v, self.t0, self.asm.Mb, self.asm.Db, self.F_unit, self.w0, self.Om,
                             m.ref, m.prop, m.edof, self.a)
        self.a_prev = self.a.copy()
        self.t[0] = self.t0
        self.pq[0] = self.q[self.probes]
        self.pv[0] = self.v[self.probes]
        self.rows = 1

    def advance(self, steps: int) -> int:
        """Run ``steps`` steps from the current state. Returns the steps completed (fewer on a
        Newton failure)."""
        m = self.mesh
        done_before = self.rows - 1
        done = integrate(self.q, self.v, self.a, self.a_prev, self.t0 + done_before * self.h, self.h, steps, self.asm.Mb,
                         self.asm.Db, self.F_unit, self.w0, self.Om, m.ref, m.prop, m.edof, self.params, self.scale,
                         self.tol, self.max_iter, self.probes, self.t, self.pq, self.pv, self.rows, self.stats)
        self.rows += done
        return done

    def energy(self) -> float:
        """Kinetic plus strain energy of the current state (relative motion)."""
        return float(kinetic_energy(self.asm.Mb, self.v)) + self.asm.energy(self.q)
