"""The one compiled generalized-alpha integrator with Newton, of the tree and of the hub-beam.

Equations of motion of the tree in the frame translating with the base (the clamp at rest in it):

    M q_ddot + D q_dot + f_int(q) = -ws_ddot(t) M T                                   (1)

q the displacements relative to the base, T every translation moved along the base motion,
ws(t) = w0 cos(Omega t). With the constant mass matrix of :mod:`.element` this is the inertial
frame's equation with the clamp moving by ws(t) T, exactly: f_int is invariant under
translations and (13) damps the velocity relative to the base. A point force or the slewing hub's
drive (:mod:`.hub`) takes the right-hand side's place.

Generalized-alpha in the form of Arnold & Bruls (2007, Multibody Syst. Dyn. 18:185-202,
eqs. 8-9): the equations hold at t_{n+1}, with x = q_ddot and the acceleration-like a,

    M x_{n+1} + D v_{n+1} + f_int(q_{n+1}) = F(t_{n+1}),
    (1 - am) a_{n+1} + am a_n = (1 - af) x_{n+1} + af x_n,
    q_{n+1} = q_n + h v_n + h^2 ((1/2 - beta) a_n + beta a_{n+1}),
    v_{n+1} = v_n + h ((1 - gamma) a_n + gamma a_{n+1}),

am = (2 rho - 1) / (rho + 1), af = rho / (rho + 1), gamma = 1/2 - am + af,
beta = (1 - am + af)^2 / 4 for the spectral radius rho = rho_inf (Chung & Hulbert 1993: second
order for every rho, the same spectral radius). This form rather than Chung & Hulbert's
f_int(q_{n+1-af}): the blend (1 - af) q_{n+1} + af q_n of a beam turning by dtheta per step
shortens every chord by ~dtheta^2 / 8 (1.1e-4 at 30 rad/s and h = 1 ms on the slewing hub, ten
times the centrifugal strain), a spurious axial strain this form does not have. At rho = 1 it is
the trapezoidal rule, conjugate to the implicit midpoint rule: no energy drift.

Newton on q_{n+1} with the exact Jacobian

    S = cx M + cv D + K_t(q_{n+1}),   cx = (1 - am) / ((1 - af) beta h^2),   cv = gamma / (beta h)

factored by banded L D L^T every iteration. A drive (:data:`FREE`, :data:`PRESCRIBED`,
:data:`MOTOR`) acts on one rotation coordinate theta: prescribed, its row and column become the
identity (an exact Dirichlet elimination); a motor, its charge Q borders S by one row and column,
solved exactly by the Schur complement (:func:`_bordered_solve`). Converged when an increment is
below ``tol`` x ``scale`` in every coordinate (a length for translations, 1 rad for rotations; the
remaining error is then of the order of its square), or when the next increment -- the residual at
the updated state back-substituted through this iteration's factorization, a force-only assembly
instead of a second factorization -- is below it, or has stopped decreasing within 1e3 x ``tol``
(round-off floor of a very tight tolerance). The predictor extrapolates the acceleration linearly,
so near a steady state the first increment is already below ``tol``: one factorization per step.
The whole loop over steps and iterations is one compiled call.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .assembly import assemble_internal, band_ldl, band_matvec, band_matvec2, band_solve

#: the drive on the coordinate theta (``kth``) of :func:`integrate`: none (a tree on a moving base
#: or under point forces), theta prescribed (the slewing hub's ideal drive), or a DC motor whose
#: charge Q is one more unknown (the nonideal drive)
FREE, PRESCRIBED, MOTOR = 0, 1, 2


def alpha_parameters(rho_inf: float) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, gamma, beta) of Chung & Hulbert (1993) for the spectral radius rho_inf in [0, 1]."""
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return am, af, gamma, beta


def newton_scale(mesh, length: float) -> np.ndarray:
    """The Newton scale of every free coordinate: ``length`` for a translation, 1 rad for a rotation."""
    rot = np.zeros(mesh.n, dtype=bool)
    rot[mesh.dof[:, 2][mesh.dof[:, 2] >= 0]] = True
    return np.where(rot, 1.0, float(length))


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
def _residual(q1, v1, x1, m1, Mb, Db, F_unit, lc, ls, f, drive, kth, hub, u, r):
    """r = F(t_{n+1}) - M x_{n+1} - D v_{n+1} - f_int(q_{n+1}) (f given), and the motor's
    residual r_Q (returned; 0 without a motor). A motor adds friction and torque to theta's row,
    m1 = (Q, i, i', a_Q); a prescribed theta has no residual."""
    n = q1.shape[0]
    band_matvec2(Mb, x1, Db, v1, r)
    for i in range(n):
        r[i] = lc * F_unit[0, i] + ls * F_unit[1, i] - r[i] - f[i]
    if drive == PRESCRIBED:
        r[kth] = 0.0
    if drive != MOTOR:
        return 0.0
    Cf, NgKt, NgKb, Lm, Rm = hub[1], hub[2], hub[3], hub[4], hub[5]
    r[kth] += -Cf * v1[kth] + NgKt * m1[1]
    return u - Lm * m1[2] - Rm * m1[1] - NgKb * v1[kth]


@njit(cache=True)
def _bordered_solve(Lf, prof, r, rQ, y, kth, drive, sTQ, sQT, sQQ):
    """Solve [[A, sTQ e_t], [sQT e_t^T, sQQ]] (dq, dQ) = (r, rQ) in place (r becomes dq) with
    A = L D L^T and y = A^-1 e_t (the Schur complement, exact); returns dQ (0 without a motor):

        dQ = (r_Q - sQT z_t) / (sQQ - sQT sTQ y_t),   dq = z - sTQ dQ y,   z = A^-1 r."""
    band_solve(Lf, r, prof)
    if drive != MOTOR:
        return 0.0
    dQ = (rQ - sQT * r[kth]) / (sQQ - sQT * sTQ * y[kth])
    for i in range(r.shape[0]):
        r[i] -= sTQ * dQ * y[i]
    return dQ


@njit(cache=True)
def integrate(q, v, x, a, x_prev, m, t0, h, nsteps, Mb, Db, F_unit, w0, Om, ref, prop, edof, drive, kth, hub,
              presc, u1, params, scale, scale_q, tol, max_iter, probes, out_t, out_q, out_v, out_x, out_m,
              out_offset, stats):
    """Advance the state by ``nsteps`` steps of size h from t0, in place.

    Parameters
    ----------
    q, v, x, a : ndarray (n,)
        Displacements, velocities, accelerations and the scheme's acceleration-like variable.
    x_prev : ndarray (n,)
        The acceleration of the step before (the predictor's; ``x`` at a start), updated.
    m : ndarray (4,)
        The motor's Q, i, i' and acceleration-like a_Q (unused without a motor).
    Mb, Db : ndarray (n, b + 1)
        Banded mass (with the hub inertia J on theta for a motor) and damping.
    F_unit, w0, Om
        The load F(t) = w0 (cos(Om t) F_unit[0] + sin(Om t) F_unit[1]).
    drive, kth, hub
        :data:`FREE`, :data:`PRESCRIBED` or :data:`MOTOR` on the coordinate kth;
        hub = (J, Ng^2 Cm, Ng Kt, Ng Kb, L, R).
    presc, u1 : ndarray (rows, 3), (rows,)
        theta, theta', theta'' of a prescribed drive and the motor voltage U, by output row.
    params : ndarray (4,)
        alpha_m, alpha_f, gamma, beta.
    scale, scale_q : ndarray (n,), float
        Newton scale per coordinate and of Q.
    probes : ndarray (k,) of int
        Coordinates recorded after every step into out_q / out_v / out_x (rows out_offset +
        step), the time into out_t, a motor's Q, i, i' into out_m.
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
    b = Mb.shape[1] - 1
    ca = 1.0 / (beta * h * h)                        # d a_{n+1} / d q_{n+1}
    cx = (1.0 - am) / (1.0 - af) * ca                # d x_{n+1} / d q_{n+1}
    cv = gamma / (beta * h)                          # d v_{n+1} / d q_{n+1}
    Cf, NgKt, NgKb, Lm, Rm = hub[1], hub[2], hub[3], hub[4], hub[5]
    sTQ = -NgKt * cv            # d(-r_theta)/dQ through i = Q'
    sQT = NgKb * cv             # d(-r_Q)/d theta through theta'
    sQQ = cx * Lm + cv * Rm
    q1 = np.empty(n)
    v1 = np.empty(n)
    x1 = np.empty(n)
    a1 = np.empty(n)
    f = np.empty(n)
    r = np.empty(n)
    y = np.empty(n)
    m1 = np.empty(4)
    S = np.empty((n, b + 1))
    Lf = np.empty((n, b + 1))
    prof = np.empty(n, dtype=np.int64)          # first column of every row of the factor
    S0 = cx * Mb + cv * Db                      # the constant part of S
    if drive == MOTOR:
        S0[kth, b] += cv * Cf
    for step in range(nsteps):
        row = out_offset + step
        t1 = t0 + (step + 1) * h
        lc, ls = w0 * math.cos(Om * t1), w0 * math.sin(Om * t1)
        # predictor: the acceleration extrapolated linearly from the last two steps (O(h^4) in
        # q: near a steady state the first Newton increment is then already below tol)
        for i in range(n):
            x1[i] = 2.0 * x[i] - x_prev[i]
            a1[i] = ((1.0 - af) * x1[i] + af * x[i] - am * a[i]) / (1.0 - am)
            q1[i] = q[i] + h * v[i] + h * h * ((0.5 - beta) * a[i] + beta * a1[i])
            v1[i] = v[i] + h * ((1.0 - gamma) * a[i] + gamma * a1[i])
        m1[2] = m[2]
        m1[3] = (m[2] - am * m[3]) / (1.0 - am)
        m1[0] = m[0] + h * m[1] + h * h * ((0.5 - beta) * m[3] + beta * m1[3])
        m1[1] = m[1] + h * ((1.0 - gamma) * m[3] + gamma * m1[3])
        if drive == PRESCRIBED:
            q1[kth], v1[kth], x1[kth] = presc[row, 0], presc[row, 1], presc[row, 2]
        u = u1[row] if drive == MOTOR else 0.0
        ok = False
        prev = np.inf
        for it in range(max_iter):
            S[:, :] = S0
            assemble_internal(q1, ref, prop, edof, f, S, 1.0, True)
            rQ = _residual(q1, v1, x1, m1, Mb, Db, F_unit, lc, ls, f, drive, kth, hub, u, r)
            if drive == PRESCRIBED:
                # exact Dirichlet elimination: theta's row and column become the identity
                for j in range(max(0, kth - b), kth):
                    S[kth, b + j - kth] = 0.0
                for i in range(kth + 1, min(n, kth + b + 1)):
                    S[i, b + kth - i] = 0.0
                S[kth, b] = 1.0
            if not band_ldl(S, Lf, prof):
                break
            if drive == MOTOR:
                for i in range(n):
                    y[i] = 0.0
                y[kth] = 1.0
                band_solve(Lf, y, prof)
            dQ = _bordered_solve(Lf, prof, r, rQ, y, kth, drive, sTQ, sQT, sQQ)
            stats[1] += 1
            first = abs(dQ) / scale_q
            for i in range(n):
                dq = r[i]
                q1[i] += dq
                a1[i] += ca * dq
                x1[i] += cx * dq
                v1[i] += cv * dq
                e = abs(dq) / scale[i]
                if not e <= first:
                    first = e
            m1[0] += dQ
            m1[3] += ca * dQ
            m1[2] += cx * dQ
            m1[1] += cv * dQ
            if not math.isfinite(first):
                break
            if first <= tol:                # this increment was already below tol
                ok = True
                break
            # convergence: the next Newton increment, estimated with this (exact) Jacobian from
            # the residual at the updated state, is below tol (a force-only assembly and a
            # back-substitution instead of a second factorization)
            assemble_internal(q1, ref, prop, edof, f, S, 0.0, False)
            rQ = _residual(q1, v1, x1, m1, Mb, Db, F_unit, lc, ls, f, drive, kth, hub, u, r)
            dQ = _bordered_solve(Lf, prof, r, rQ, y, kth, drive, sTQ, sQT, sQQ)
            nxt = scaled_max(r, scale, abs(dQ) / scale_q)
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
            x_prev[i] = x[i]
            q[i] = q1[i]
            v[i] = v1[i]
            x[i] = x1[i]
            a[i] = a1[i]
        for k in range(4):
            m[k] = m1[k]
        out_t[row] = t1
        for k in range(probes.shape[0]):
            out_q[row, k] = q[probes[k]]
            out_v[row, k] = v[probes[k]]
            out_x[row, k] = x[probes[k]]
        if drive == MOTOR:
            out_m[row, 0], out_m[row, 1], out_m[row, 2] = m[0], m[1], m[2]
        stats[0] += 1
    return nsteps


@njit(cache=True)
def kinetic_energy(Mb, v):
    """1/2 v^T M v."""
    w = np.empty(v.shape[0])
    band_matvec(Mb, v, w)
    return 0.5 * np.dot(v, w)


class Integrator:
    """One run of :func:`integrate` on a tree's mesh (no drive): the state (q, v, x, a), the
    workspace and the recorded probes.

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
        self.scale = newton_scale(mesh, max(b.length for b in mesh.beams))
        self.tol, self.max_iter = float(tol), int(max_iter)
        self.probes = np.asarray(probes, dtype=np.int64)
        self.t = np.zeros(capacity + 1)
        self.pq, self.pv, self.px = (np.zeros((capacity + 1, len(self.probes))) for _ in range(3))
        # no drive: the motor state, theta's index, hub constants, prescribed theta, U and the motor's record
        self._none = (np.zeros(4), 0, np.zeros(6), np.zeros((1, 3)), np.zeros(1), np.zeros((1, 3)))
        self.stats = np.zeros(2, dtype=np.int64)
        self.rows = 0

    def start(self, q0, v0, t0: float) -> None:
        """Set the state at t0 and its consistent acceleration (a = x)."""
        m = self.mesh
        self.t0 = float(t0)
        self.q, self.v, self.x = np.array(q0, float), np.array(v0, float), np.zeros(m.n)
        initial_acceleration(self.q, self.v, self.t0, self.asm.Mb, self.asm.Db, self.F_unit, self.w0, self.Om,
                             m.ref, m.prop, m.edof, self.x)
        self.a, self.x_prev = self.x.copy(), self.x.copy()
        self.t[0] = self.t0
        self.pq[0], self.pv[0], self.px[0] = self.q[self.probes], self.v[self.probes], self.x[self.probes]
        self.rows = 1

    def advance(self, steps: int) -> int:
        """Run ``steps`` steps from the current state. Returns the steps completed (fewer on a
        Newton failure)."""
        m = self.mesh
        done_before = self.rows - 1
        motor, kth, hub, presc, u1, out_m = self._none
        done = integrate(self.q, self.v, self.x, self.a, self.x_prev, motor, self.t0 + done_before * self.h, self.h,
                         steps, self.asm.Mb, self.asm.Db, self.F_unit, self.w0, self.Om, m.ref, m.prop, m.edof, FREE,
                         kth, hub, presc, u1, self.params, self.scale, 1.0, self.tol, self.max_iter, self.probes,
                         self.t, self.pq, self.pv, self.px, out_m, self.rows, self.stats)
        self.rows += done
        return done

    def energy(self) -> float:
        """Kinetic plus strain energy of the current state (relative motion)."""
        return float(kinetic_energy(self.asm.Mb, self.v)) + self.asm.energy(self.q)
