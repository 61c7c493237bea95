"""The FE's periodic orbit by shooting: the steady state of the corotational model without waiting for it.

A transient FE run reaches its steady orbit at the rate of its slowest Floquet multiplier. Near the
bent peak of the T-beam's 0.8 mm response curve that multiplier is a complex pair of modulus 0.995
(a slow beat that a settling fit over the last windows can take for a steady state) or, on the
steep side, a real one within 1e-3 of 1 (a time constant of hundreds of seconds): a transient
cannot settle to 1e-4 there in 2400 s. Shooting solves for the
orbit instead: the state x = (q, v, q_ddot, a) of the scheme at t0 that the steps of one excitation
period T = 2 pi / Omega return, P(x) = x.

P is the corotational model's own compiled integrator (:class:`fem.corotational.dynamics.Integrator`,
the steps of :func:`fem.corotational.response.corotational_response`, with whole steps per period)
and carries the generalized-alpha acceleration across the period, so the fixed point is the orbit a
long transient of the same steps settles on (``tests/test_fe_periodic.py``). The solve is
Newton-Picard: Newton on the slow subspace -- the modes of the tangent stiffness at the current
deformed state with omega h < 1, positions and rates, the monodromy matrix there by forward
differences along the mode shapes (with the acceleration moved consistently) -- and one period of
the scheme on the rest, whose multipliers are negligible (the scheme's dissipation at rho_inf < 1
over hundreds of steps). The slow multipliers are the eigenvalues of that reduced matrix:
stability and the settling rate of any transient nearby come with the orbit. The amplitude is the
transient runs' estimator (:func:`validate.signals.steady_state` over ``[fem] steady_periods``
periods integrated from the orbit), so the two compare like for like.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import eigh

from fem.corotational.assembly import band_to_dense
from fem.corotational.dynamics import Integrator, newton_scale
from fem.corotational.fields import coordinates_from_state
from fem.corotational.model import build_corotational
from fem.corotational.response import probes
from fem.mesh import resolve_settings
from validate.signals import BaseMotion, steady_state

#: Newton tolerance of each step inside the shooting: the period map's noise must stay far below
#: the difference steps of the monodromy matrix (at the transient runs' 1e-9 one period differs by
#: 2e-7 of the scale from a map at 1e-10 at the T-beam's peak; at 1e-11 Newton stalls at round-off
#: in some steps)
STEP_NEWTON_TOL = 1e-10
#: Newton's stop: the slow modes' residual (scaled) and the last change of the amplitude. The rest
#: of P(x) - x does not go to zero: the steps' Newton tolerance (on displacement increments) leaves
#: velocity noise of ~1e-4 of the scale in the stiff axial modes, period after period, which moves
#: the amplitude by ~1e-5 (T-beam peak, 11 elements: the amplitude of successive iterates within
#: 1e-5 from the third on, and 1e-5 from a full-space Newton's orbit)
SLOW_TOL = 1e-4
AMP_TOL = 1e-5
#: next to a fold (|mu| within ~1e-4 of 1) that noise, divided by 1 - |mu|, keeps the amplitude of
#: the iterates from settling within AMP_TOL: there an orbit is taken once the slow residual is
#: below SLOW_TOL and the last FOLD_ITERATES amplitudes lie within AMP_TOL_FOLD of each other (a
#: tenth of the ROM-order study's 0.3 % target); the spread is reported as ``amplitude_change``
AMP_TOL_FOLD = 3e-4
FOLD_ITERATES = 4
#: "next to a fold": the slowest multiplier within this of the unit circle
FOLD_GAP = 1e-3
#: the largest Newton step on the slow modes (scaled as the residual): next to a fold J - I is
#: nearly singular, and a longer step lands where the steps' Newton fails
STEP_CAP = 3e-2
#: relative size of a difference step of the monodromy matrix (of the coordinate's scale: the
#: longest beam for translations, 1 rad for rotations, Omega times those for rates)
FD_STEP = 1e-7


class ShootingError(RuntimeError):
    """The shooting Newton did not converge (or a period's steps failed)."""


@dataclass
class FePeriodicOrbit:
    """A periodic orbit of the corotational FE model at (omega, w0).

    Attributes
    ----------
    amplitude : float
        Steady amplitude of the response channel ("tip"), as the transient runs estimate it.
    multipliers : ndarray
        Floquet multipliers (eigenvalues of the monodromy matrix), by decreasing modulus.
    residual : float
        Scaled max of the slow modes' part of P(x) - x at the orbit.
    amplitude_change : float
        Relative change of the amplitude in the last Newton iteration (its noise floor, ~1e-5), or
        next to a fold the spread of the last iterates' amplitudes.
    """

    omega: float
    w0: float
    amplitude: float
    mean: float
    multipliers: np.ndarray
    residual: float
    amplitude_change: float
    slow_modes: int
    iterations: int
    h: float
    steps_per_period: int
    start_amplitude: float
    warmup_periods: int
    wall_time: float
    x: np.ndarray = field(repr=False)
    info: dict = field(default_factory=dict)

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.multipliers)) < 1.0)

    @property
    def slowest(self) -> float:
        """|mu| of the slowest multiplier: a transient near the orbit keeps this fraction per period."""
        return float(np.max(np.abs(self.multipliers)))

    def to_dict(self) -> dict:
        mu = np.asarray(self.multipliers)
        return {"omega": self.omega, "w0": self.w0, "amplitude": self.amplitude, "mean": self.mean,
                "multipliers_re": mu.real.tolist(), "multipliers_im": mu.imag.tolist(),
                "residual": self.residual, "amplitude_change": self.amplitude_change,
                "slow_modes": self.slow_modes, "iterations": self.iterations, "h": self.h,
                "steps_per_period": self.steps_per_period, "start_amplitude": self.start_amplitude,
                "warmup_periods": self.warmup_periods, "wall_time": self.wall_time, "x": np.asarray(self.x).tolist(),
                "info": self.info}

    @classmethod
    def from_dict(cls, d: dict) -> "FePeriodicOrbit":
        mu = np.asarray(d["multipliers_re"]) + 1j * np.asarray(d["multipliers_im"])
        kw = {k: d[k] for k in ("omega", "w0", "amplitude", "mean", "residual", "amplitude_change", "slow_modes",
                                "iterations", "h",
                                "steps_per_period", "start_amplitude", "warmup_periods", "wall_time", "info")}
        return cls(multipliers=mu, x=np.asarray(d["x"], float), **kw)


class _PeriodMap:
    """P(x) of one excitation period from t0 on one model (the integrator rebuilt per call: its
    state is the call's)."""

    def __init__(self, model, settings, omega: float, w0: float, t0: float, h_target: float):
        self.model, self.motion = model, BaseMotion(w0=float(w0), omega=float(omega))
        self.N = max(8, int(round(self.motion.period / h_target)))
        self.h = self.motion.period / self.N             # whole steps per period: P maps phase to phase
        self.t0 = float(t0)
        self.n = model.mesh.n
        self.probes, self.channels = probes(model)
        self._make = lambda capacity: Integrator(model.mesh, model.asm, self.h, settings.spectral_radius, STEP_NEWTON_TOL,
                                                 max(30, settings.newton_max_iterations), capacity, self.probes,
                                                 motion=self.motion, along=model.along, forces=model.forces)
        s = newton_scale(model.mesh, max(b.length for b in model.mesh.beams))
        self.scale = np.concatenate([s, omega * s, omega ** 2 * s, omega ** 2 * s])

    def state(self, q, v) -> np.ndarray:
        """x = (q, v, q_ddot, a) of a start at t0, the acceleration (and the scheme's acceleration-like
        variable) the consistent one."""
        r = self._make(0)
        r.start(q, v, self.t0)
        return np.concatenate([r.q, r.v, r.x, r.a])

    def run(self, x: np.ndarray, periods: int = 1):
        """The integrator after ``periods`` periods from x (raises ShootingError on a failed step)."""
        n = self.n
        r = self._make(periods * self.N)
        r.start(x[:n], x[n:2 * n], self.t0)
        # the scheme's own acceleration carried over: a consistent one at every period start would
        # be a kick per period, which the slow orbit at the peak integrates (0.12 % at 32.05 rad/s)
        r.x[:], r.a[:], r.x_prev[:] = x[2 * n:3 * n], x[3 * n:], x[2 * n:3 * n]
        if r.advance(periods * self.N) < periods * self.N or not np.all(np.isfinite(r.q)):
            raise ShootingError(f"a step of the period map failed (Omega={self.motion.omega:g}, w0={self.motion.w0:g})")
        return r

    def __call__(self, x: np.ndarray) -> np.ndarray:
        r = self.run(x)
        return np.concatenate([r.q, r.v, r.x, r.a])

    def amplitude(self, x: np.ndarray, periods: int) -> tuple[float, float]:
        """Steady amplitude and mean of the response channel over ``periods`` periods from x."""
        r = self.run(x, periods)
        cx, cy, nrm = self.channels["tip"]
        y = r.pq[:r.rows, cx] * nrm[0] + r.pq[:r.rows, cy] * nrm[1]
        ss = steady_state(r.t[:r.rows], y, self.motion.omega, periods)
        return float(ss.amplitude), float(ss.mean)


def slow_modes(model, q: np.ndarray, h: float, n_min: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(lambda_k, Phi): the M-orthonormal modes of the tangent stiffness at the deformed state q with
    |omega_k| h < 1, at least ``n_min`` of them. These are the directions in which a period of the
    scheme keeps a perturbation (above, its dissipation at rho_inf < 1 damps a mode by orders of
    magnitude within the hundreds of steps of one period). They are taken at q, not at the
    reference state: at slopes of 0.4 rad a reference bending shape stretches the turned elements,
    an axial shock in a difference step."""
    _, Kb = model.asm.internal(q)
    lam, Phi = eigh(band_to_dense(Kb), band_to_dense(model.asm.Mb))
    order = np.argsort(np.abs(lam))
    lam, Phi = lam[order], Phi[:, order]
    m = max(n_min, int(np.sum(np.sqrt(np.abs(lam)) * h < 1.0)))
    return lam[:m], Phi[:, :m]


def reduced_monodromy(P: _PeriodMap, x: np.ndarray, Px: np.ndarray, lift, proj, scales: np.ndarray) -> np.ndarray:
    """The monodromy matrix on the slow modes: d(proj P)/d(eta, eta_dot) by forward differences
    along the mode shapes (one period per column; a smooth field with its linearized acceleration,
    so no axial shock and no start transient of the scheme in a difference step)."""
    py = proj(Px)
    J = np.empty((scales.size, scales.size))
    for j, e in enumerate(scales):
        d = np.zeros(scales.size)
        d[j] = e
        J[:, j] = (proj(P(x + lift(d))) - py) / e
    return J


def fe_periodic_orbit(case, omega: float, w0: float, init, *, overrides: dict | None = None,
                      warmup_periods: int = 200, tol: float = SLOW_TOL, amp_tol: float = AMP_TOL,
                      max_iter: int = 20, start_orbit: "FePeriodicOrbit | None" = None,
                      state: tuple | None = None) -> FePeriodicOrbit:
    """The corotational FE model's periodic orbit at (omega, w0) by shooting from ``init``.

    Parameters
    ----------
    case : Case
    omega, w0 : float
        Excitation frequency (rad/s) and base amplitude (m).
    init : InitialState
        Start (beam fields, e.g. a ROM orbit's, :func:`validate.runs.fe_start_state`) at its t0.
    overrides : dict, optional
        ``[fem]`` keys (``time_step``, ``elements_per_beam``, ...); the element is corotational.
    warmup_periods : int
        Periods integrated from the start before Newton: the fast transients (the start's axial
        and high-mode content) die out there, so Newton has only the slow directions to correct.
    tol, amp_tol : float
        Newton stops when the slow modes' part of P(x) - x (scaled as the integrator scales its
        increments) is below ``tol`` and the amplitude changed by less than ``amp_tol`` (relative)
        in the last iteration -- or, next to a fold, when the last :data:`FOLD_ITERATES` amplitudes
        lie within :data:`AMP_TOL_FOLD`.
    max_iter : int
    start_orbit : FePeriodicOrbit, optional
        A solved orbit of the same model (same mesh) at a neighbouring (omega, w0): its state, at
        the same phase of the base motion, is the start instead of ``init``'s fields -- a
        continuation step. Next to a fold, where J - I is nearly singular, Newton from a ROM orbit
        a few per cent off can wander or step where the steps fail; from the neighbour's orbit it
        starts within the basin.
    state : (q, v), optional
        The free coordinates and their rates at t = 0 (e.g. of the FE's harmonic-balance orbit, at
        the phase 0 of the base motion) as the start instead of ``init``.

    Raises
    ------
    ShootingError
        If a period's steps fail or Newton does not reach ``tol`` in ``max_iter`` iterations.
    """
    t_wall = time.perf_counter()
    settings = resolve_settings(case, {**(overrides or {}), "element": "corotational"})
    model = build_corotational(case, settings)
    if state is not None:
        t0 = 0.0
    elif start_orbit is None:
        t0 = float(init.t0)
    else:
        # the neighbour's state belongs to its phase Omega_n t0_n of the base motion
        t0 = float(start_orbit.info.get("t0", init.t0)) * start_orbit.omega / omega
    P = _PeriodMap(model, settings, omega, w0, t0, settings.time_step)
    if state is not None:
        x = P.state(*state)
    elif start_orbit is None:
        x = P.state(*coordinates_from_state(model, init))
    else:
        x = np.asarray(start_orbit.x, float)
        if x.shape != (4 * P.n,):
            raise ValueError(f"start_orbit: a state of {x.size} values, expected {4 * P.n} (4 x the model's "
                             f"{P.n} coordinates: an orbit of the same mesh)")
    a_start, _ = P.amplitude(x, settings.steady_periods)
    if warmup_periods:
        r = P.run(x, warmup_periods)
        x = np.concatenate([r.q, r.v, r.x, r.a])
    M, D = band_to_dense(model.asm.Mb), band_to_dense(model.asm.Db)
    n = P.n
    it, amp_prev, change, amps = 0, None, np.inf, []
    while True:
        lam, Phi = slow_modes(model, x[:n], P.h)
        m = Phi.shape[1]
        MiDPhi = np.linalg.solve(M, D @ Phi)

        def lift(d, lam=lam, Phi=Phi, MiDPhi=MiDPhi, m=m):
            # the scheme's acceleration moved with the state, linearized (M a + D v + K_T q = F):
            # a perturbation of a mode's q with a left as it was starts a transient of the scheme
            da = -(Phi @ (lam * d[:m])) - MiDPhi @ d[m:]
            return np.concatenate([Phi @ d[:m], Phi @ d[m:], da, da])

        def proj(y, Phi=Phi):
            return np.concatenate([Phi.T @ (M @ y[:n]), Phi.T @ (M @ y[n:2 * n])])

        L = P.scale[0]
        unit = FD_STEP * L / np.max(np.abs(Phi), axis=0)
        scales = np.concatenate([unit, omega * unit])
        Px = P(x)
        r = Px - x
        slow = float(np.max(np.abs(lift(proj(r))[:2 * n]) / P.scale[:2 * n]))
        amp, mean = P.amplitude(x, settings.steady_periods)
        amps.append(amp)
        if amp_prev is not None:
            change = abs(amp / amp_prev - 1)
        J = reduced_monodromy(P, x, Px, lift, proj, scales)
        if slow < tol and change < amp_tol:
            break
        last = np.array(amps[-FOLD_ITERATES:])
        if (slow < tol and last.size == FOLD_ITERATES and np.max(np.abs(np.linalg.eigvals(J))) > 1 - FOLD_GAP
                and (last.max() - last.min()) / last.mean() < AMP_TOL_FOLD):
            change = float((last.max() - last.min()) / last.mean())
            break
        if it >= max_iter:
            raise ShootingError(f"shooting at Omega={omega:g}, w0={w0:g}: slow residual {slow:.2e} (tol {tol:g}), "
                                f"amplitude change {change:.2e} (tol {amp_tol:g}) after {it} Newton iterations")
        # Newton on the slow modes, then one period of the scheme: it relaxes the rest (the fast
        # modes, and the axial stretch slaved to the new slow state) onto the orbit, while the slow
        # part keeps its (Newton-reduced) error times |mu| < 1
        d = np.linalg.solve(J - np.eye(J.shape[0]), -proj(r))
        size = float(np.max(np.abs(lift(d)[:2 * n]) / P.scale[:2 * n]))
        if size > STEP_CAP:
            d = d * (STEP_CAP / size)
        for _ in range(6):
            try:
                x = P(x + lift(d))
                break
            except ShootingError:
                # a long step stretches the turned elements to second order (an axial shock the
                # step's Newton cannot follow): halve it
                d = 0.5 * d
        else:
            raise ShootingError(f"shooting at Omega={omega:g}, w0={w0:g}: no step of the period map succeeded "
                                f"after the Newton update of iteration {it + 1}, even at 1/32 of it")
        amp_prev = amp
        it += 1
    mu = np.linalg.eigvals(J)
    mu = mu[np.argsort(-np.abs(mu))]
    return FePeriodicOrbit(omega=float(omega), w0=float(w0), amplitude=amp, mean=mean, multipliers=mu, residual=slow, amplitude_change=float(change), slow_modes=int(Phi.shape[1]),
                           iterations=it, h=P.h, steps_per_period=P.N, start_amplitude=a_start,
                           warmup_periods=int(warmup_periods), wall_time=time.perf_counter() - t_wall, x=x,
                           info={**model.info(), "spectral_radius": settings.spectral_radius,
                                 "step_newton_tol": STEP_NEWTON_TOL, "fd_step": FD_STEP, "tol": tol,
                                 "amp_tol": amp_tol, "t0": P.t0,
                                 "continued_from": None if start_orbit is None else {
                                     "omega": start_orbit.omega, "w0": start_orbit.w0,
                                     "amplitude": start_orbit.amplitude}})
