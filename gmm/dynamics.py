"""ROM dynamics: periodic orbits by shooting, Floquet stability, time integration, and the
response measures of the paper's section 6 for the response point v2(l2, t).

The damping of chen2022 is very light (zeta1 ~ 8e-4: an envelope time constant ~ 40 s, i.e.
~ 200 excitation periods), so steady states are computed as periodic orbits, not by
integrating until transients die: shooting solves P(x) = x for the period map P (the state
x = (q, q') at t = 0 mod T, T = 2 pi / Omega, ws = w0 cos(Omega t)) by Newton's method with the
monodromy matrix Phi = dP/dx from the variational equations; the eigenvalues of Phi are the
Floquet multipliers (stable when all lie inside the unit circle). Time integration
(``method="transient"``) is kept for transients, jumps between attractors and as a cross-check.

Both use the fixed-step RK4 of :mod:`gmm.odekernel` with a whole number of steps per period
(default 256, more if the highest mode needs h omega_max <= 0.5), so the orbit is sampled
uniformly over whole periods, as :func:`validate.signals.harmonics` needs.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from validate.case import RomSettings
from validate.results import Provenance, ResponseResult
from validate.signals import extrema, harmonics, poincare, steady_state

from .kinematic import KinematicRom
from .kinematic import integrate_rk4 as kinematic_rk4
from .odekernel import CompiledRom, compile_rom, integrate_rk4
from .rom import PolyRom, drive, linear_steady
from .state import initial_state


def settings_of(case) -> RomSettings:
    """The ROM dynamics settings of a case (its ``[rom]`` table), defaults without a case."""
    return getattr(case, "rom", None) or RomSettings()


_COMPILED: dict[int, tuple[PolyRom, CompiledRom]] = {}


def compiled(rom: PolyRom) -> CompiledRom:
    """The rom's compiled tensors (cached per ROM object)."""
    hit = _COMPILED.get(id(rom))
    if hit is not None and hit[0] is rom:
        return hit[1]
    crom = compile_rom(rom)
    if len(_COMPILED) > 64:
        _COMPILED.clear()
    _COMPILED[id(rom)] = (rom, crom)
    return crom


def steps_per_period(rom: PolyRom, omega: float, settings: RomSettings) -> int:
    """RK4 steps per period: the setting, or more so that h * omega_max <= 0.5.

    RK4 damps a mode numerically by ~(h omega)^6 / 144 per step: for mode 4 of chen2022 at 256
    steps per period (h omega_4 = 0.44) about 1 % of its amplitude per period, more than (13)
    does. Such modes are driven quasi-statically near the first resonance, so the response is
    unaffected (256 vs 1024 steps: 5e-5 in amplitude at the peak), but their Floquet
    multipliers come out slightly smaller in modulus than the physical ones.
    """
    T = 2 * np.pi / omega
    need = int(np.ceil(T * float(np.max(rom.omega)) / 0.5))
    return int(max(settings.steps_per_period, need, 16))


# --------------------------------------------------------------------------- integration


def integrate(rom: PolyRom, omega: float, w0: float, y0, t0: float, periods: int, steps: int,
              *, store: bool = True, variational: bool = False):
    """Integrate ``periods`` excitation periods from (t0, y0) with ``steps`` RK4 steps per period.

    Returns
    -------
    t : ndarray (periods * steps + 1,) or None
    Y : ndarray (periods * steps + 1, 2n) or None
        States (q, q') at every step (``store=True``).
    y_end : ndarray (2n,)
    Phi : ndarray (2n, 2n)
        d y_end / d y0 (``variational=True``; identity otherwise).
    """
    T = 2 * np.pi / omega
    h = T / steps
    N = periods * steps
    out = np.empty((N + 1 if store else 1, 2 * rom.n))

    if isinstance(rom, KinematicRom):
        # a non-polynomial model: the same RK4 in numpy, no compiled kernel
        y_end, Phi = kinematic_rk4(rom, y0, float(t0), h, N, float(w0), float(omega), bool(variational), out)
    else:
        crom = compiled(rom)
        # base motion as (-w0 Omega) Omega, the product the kernel formed itself (the same floats)
        amp = drive(rom, omega, w0)[0] if rom.drive == "force" else -w0 * omega * omega
        y_end, Phi = integrate_rk4(np.ascontiguousarray(y0, float), float(t0), h, N, float(amp), float(omega),
                                   bool(variational), out, *crom.args(), *crom.channel_args())
    if not store:
        return None, None, y_end, Phi
    return t0 + h * np.arange(N + 1), out, y_end, Phi


def linear_guess(rom: PolyRom, omega: float, w0: float) -> np.ndarray:
    """(q, q') at t = 0 of the steady orbit of the linearized ROM
    M0 q'' + C q' + K q = -ws'' g, ws = w0 cos(Omega t)."""
    g = rom.phasor_g() if isinstance(rom, PolyRom) else rom.g
    Q = linear_steady(rom.K, rom.M0, rom.C, g, omega, w0, forced=getattr(rom, "drive", "base") == "force")
    return np.concatenate([Q.real, -omega * Q.imag])


# --------------------------------------------------------------------------- shooting


@dataclass(frozen=True)
class Orbit:
    """A periodic orbit of period T = 2 pi / Omega through x = (q, q') at t = 0.

    ``converged``: Newton met the tolerance; ``residual``: |P(x) - x| / |x| in the (q, q'/Omega)
    norm; ``multipliers``: Floquet multipliers (eigenvalues of the monodromy matrix);
    ``t``, ``Y``: one period of states at the RK4 steps (t from 0 to T inclusive).
    """

    omega: float
    w0: float
    x: np.ndarray
    converged: bool
    residual: float
    iterations: int
    multipliers: np.ndarray
    t: np.ndarray
    Y: np.ndarray
    steps: int

    @property
    def n(self) -> int:
        return len(self.x) // 2

    @property
    def max_multiplier(self) -> float:
        return float(np.max(np.abs(self.multipliers))) if len(self.multipliers) else np.nan

    @property
    def stable(self) -> bool:
        """All Floquet multipliers inside the unit circle (a margin of 1e-9 for round-off)."""
        return bool(self.converged and self.max_multiplier < 1.0 + 1e-9)

    @property
    def q(self) -> np.ndarray:
        return self.Y[:, :self.n]

    @property
    def qd(self) -> np.ndarray:
        return self.Y[:, self.n:]


def scaled_norm(v: np.ndarray, omega: float) -> float:
    n = len(v) // 2
    return float(np.sqrt(np.sum(v[:n] ** 2) + np.sum((v[n:] / omega) ** 2)))


def shoot(rom: PolyRom, omega: float, w0: float, x0, settings: RomSettings | None = None,
          *, max_step: float = 0.5) -> Orbit:
    """Newton's method on P(x) - x = 0 from x0, with the monodromy matrix from the variational
    equations. A Newton step longer than ``max_step`` times |x| (scaled norm) is shortened, so
    the iteration stays near the branch it starts on.
    """
    settings = settings or RomSettings()
    steps = steps_per_period(rom, omega, settings)
    x = np.array(x0, dtype=float)
    res = np.inf
    I = np.eye(2 * rom.n)
    it = 0
    for it in range(1, settings.max_newton + 1):
        t, Y, y_end, Phi = integrate(rom, omega, w0, x, 0.0, 1, steps, variational=True)
        R = y_end - x
        scale = max(scaled_norm(x, omega), 1e-300)
        res = scaled_norm(R, omega) / scale
        if not np.all(np.isfinite(R)):
            break
        if res <= settings.shooting_tol or scaled_norm(R, omega) < 1e-15:
            return Orbit(omega, w0, x, True, res, it, np.linalg.eigvals(Phi), t, Y, steps)
        try:
            dx = np.linalg.solve(Phi - I, -R)
        except np.linalg.LinAlgError:
            break
        step = scaled_norm(dx, omega)
        limit = max_step * max(scale, 1e-6)
        if step > limit:
            dx *= limit / step
        x = x + dx
    t, Y, _, Phi = integrate(rom, omega, w0, x, 0.0, 1, steps, variational=True) if np.all(np.isfinite(x)) \
        else (np.zeros(1), np.full((1, 2 * rom.n), np.nan), None, np.full((2 * rom.n,) * 2, np.nan))
    mult = np.linalg.eigvals(Phi) if np.all(np.isfinite(Phi)) else np.full(2 * rom.n, np.nan)
    return Orbit(omega, w0, x, False, float(res), it, mult, t, Y, steps)


def settle_and_shoot(rom: PolyRom, omega: float, w0: float, x0, settings: RomSettings | None = None,
                     *, first_shot: bool = True):
    """The attractor reached from x0: integrate in time in chunks of ``settle_periods`` and try
    shooting after each, until a stable orbit is found (or ``max_settle_periods`` run out).

    Returns (orbit, periods integrated); the orbit is the last one tried if none was stable.
    """
    settings = settings or RomSettings()
    steps = steps_per_period(rom, omega, settings)
    x = np.array(x0, dtype=float)
    orbit = shoot(rom, omega, w0, x, settings) if first_shot else None
    done = 0
    while (orbit is None or not orbit.stable) and done < settings.max_settle_periods:
        chunk = min(settings.settle_periods, settings.max_settle_periods - done)
        _, _, x, _ = integrate(rom, omega, w0, x, 0.0, chunk, steps, store=False)
        done += chunk
        if not np.all(np.isfinite(x)):
            break
        orbit = shoot(rom, omega, w0, x, settings)
    return orbit, done


# --------------------------------------------------------------------------- measures


def spectrum(t, y, omega: float, periods: int | None = None, orders: int = 10) -> dict[str, list]:
    """Amplitudes of y at k Omega, k = 0..orders, from uniform samples over whole periods
    (the last ``periods``, default all): {"order", "frequency" (rad/s), "amplitude"}."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    T = 2 * np.pi / omega
    if periods is None:
        periods = max(int(np.floor((t[-1] - t[0]) / T + 1e-9)), 1)
    h = harmonics(t, y, omega, periods, orders=tuple(range(orders + 1)))
    return {"order": list(h), "frequency": [k * omega for k in h], "amplitude": list(h.values())}


def poincare_section(response: ResponseResult, channels=("tip", "tip_vel")) -> np.ndarray:
    """Stroboscopic samples of the given channels once per period (:func:`validate.signals.poincare`)."""
    return poincare(response.t, [response.channels[c] for c in channels], response.omega)


def _channels(rom: PolyRom, Y: np.ndarray) -> dict[str, np.ndarray]:
    n = rom.n
    q, qd = Y[:, :n], Y[:, n:]
    ch = {"tip": rom.tip(q), "tip_vel": rom.tip_velocity(q, qd)}
    for j in range(n):
        ch[f"q{j + 1}"] = q[:, j]
    for j in range(n):
        ch[f"q{j + 1}_dot"] = qd[:, j]
    return ch


#: above this multiple of the ROM's highest retained natural frequency the excitation is outside
#: what its modes describe: at sqrt(2) omega_n every retained mode's dynamic amplification
#: |1 / (1 - (Omega / omega_r)^2)| has fallen to 1 or below, so the response belongs to the modes
#: the ROM leaves out (at Omega = 1e5 rad/s with 2 modes the mean offset changed sign and size
#: with the mode count)
FREQUENCY_CREDIBLE = np.sqrt(2.0)


def frequency_credibility(rom: PolyRom, omega: float) -> str | None:
    """Why the ROM is not credible at excitation frequency ``omega`` (above
    :data:`FREQUENCY_CREDIBLE` times its highest retained mode), or None."""
    top = float(np.max(rom.omega))
    if omega > FREQUENCY_CREDIBLE * top:
        return (f"{rom.name}: Omega = {omega:g} rad/s is {omega / top:.3g} x the highest of its {rom.n} mode{'s' if rom.n > 1 else ''} "
                f"({top:.6g} rad/s; credible up to {FREQUENCY_CREDIBLE:.3g} x): the response there belongs to "
                "modes the ROM leaves out (add modes)")
    return None


def _credibility(rom: PolyRom, q: np.ndarray, settings: RomSettings, omega: float) -> tuple[float, bool, tuple[str, ...]]:
    """(largest slope, credible, warnings): the slopes within ``credible_slope`` (the truncation of
    the kinematics) and ``omega`` within the retained modes (:func:`frequency_credibility`)."""
    slope = rom.max_slope(q)
    warns = ()
    if slope > settings.credible_slope:
        warns += (f"{rom.name}: slopes reach {slope:.2f} rad (> {settings.credible_slope:g} rad): outside "
                  "the range where the cubic truncation of the ROM is credible",)
    beyond = frequency_credibility(rom, omega)
    if beyond:
        warns += (beyond,)
    return slope, not warns, warns


def _provenance(rom: PolyRom, provenance: Provenance | None, method: str, settings: RomSettings,
                steps: int) -> Provenance:
    extra = {"method": method, "steps_per_period": steps, "shooting_tol": settings.shooting_tol,
             "modes": rom.n, "rom": rom.name}
    if provenance is None:
        return Provenance(case_name=str(rom.info.get("case", "")), case_hash=str(rom.info.get("case_hash", "")),
                          model=rom.name, settings=extra)
    return Provenance(case_name=provenance.case_name, case_hash=provenance.case_hash, model=provenance.model,
                      settings={**provenance.settings, **extra})


def orbit_response(rom: PolyRom, orbit: Orbit, settings: RomSettings | None = None, *,
                   provenance: Provenance | None = None, wall_time: float = float("nan"),
                   sim_time: float = float("nan"), extra_info: Mapping[str, Any] | None = None,
                   warnings: tuple[str, ...] = ()) -> ResponseResult:
    """The :class:`validate.results.ResponseResult` of a periodic orbit (tiled over
    ``output_periods`` whole periods)."""
    settings = settings or RomSettings()
    P = settings.output_periods
    steps = orbit.steps
    one = orbit.Y[:-1]
    Y = np.vstack([np.tile(one, (P, 1)), orbit.Y[-1:]])
    T = 2 * np.pi / orbit.omega
    t = np.arange(P * steps + 1) * (T / steps)
    ch = _channels(rom, Y)
    lo, hi = extrema(ch["tip"][:steps], periodic=True)
    slope, credible, warn = _credibility(rom, orbit.q, settings, orbit.omega)
    warns = tuple(warnings) + warn
    if not orbit.converged:
        warns += (f"{rom.name}: shooting did not converge at Omega = {orbit.omega:g} rad/s "
                  f"(residual {orbit.residual:.1e})",)
    elif not orbit.stable:
        warns += (f"{rom.name}: the periodic orbit at Omega = {orbit.omega:g} rad/s is unstable "
                  f"(max |Floquet multiplier| {orbit.max_multiplier:.6f})",)
    n = rom.n
    info = {"method": "shooting", "t0": 0.0, "q0": orbit.x[:n].tolist(), "qd0": orbit.x[n:].tolist(),
            "floquet_multipliers": [[float(z.real), float(z.imag)] for z in orbit.multipliers],
            "max_floquet_modulus": orbit.max_multiplier, "stable": orbit.stable, "max_slope": slope,
            "credible": credible, "credible_slope": settings.credible_slope,
            "highest_mode": float(np.max(rom.omega)),
            "newton_iterations": orbit.iterations, "residual": orbit.residual, "steps_per_period": steps,
            "poincare": [[float(ch["tip"][0]), float(ch["tip_vel"][0])]],
            "spectrum": spectrum(t[:steps + 1], ch["tip"][:steps + 1], orbit.omega, 1),
            "junction_shift": bool(rom.info.get("junction_shift", False))}
    if extra_info:
        info.update(extra_info)
    return ResponseResult(omega=orbit.omega, w0=orbit.w0, t=t, channels=ch, amplitude=0.5 * (hi - lo),
                          mean=0.5 * (hi + lo), change=orbit.residual, periods=P,
                          ended="converged" if orbit.converged else "not_converged",
                          provenance=_provenance(rom, provenance, "shooting", settings, steps),
                          harmonics=harmonics(t, ch["tip"], orbit.omega, P), wall_time=wall_time,
                          sim_time=sim_time, warnings=warns, info=info)


# --------------------------------------------------------------------------- the API


def rom_response(rom: PolyRom, omega: float, w0: float, *, q0=None, qd0=None, method: str = "shooting",
                 settings: RomSettings | None = None, provenance: Provenance | None = None,
                 max_time: float | None = None, steady_tol: float = 1e-6) -> ResponseResult:
    """Steady response of a ROM to ws = w0 cos(Omega t) at the response point v2(l2, t).

    Parameters
    ----------
    rom : PolyRom
    omega, w0 : float
        Excitation frequency (rad/s) and amplitude (m).
    q0, qd0 : array_like (n,), optional
        Initial state at t = 0. Shooting starts from it (default: the steady orbit of the
        linearized ROM); in a hysteresis zone this picks the branch. Time integration starts
        from it (default: rest).
    method : {"shooting", "transient"}
        ``"shooting"``: the periodic orbit by Newton on the period map with Floquet multipliers;
        if Newton does not reach a stable orbit from the start, the ROM is integrated in time
        from the start in chunks and shooting retried (the attractor reached from there).
        ``"transient"``: time integration only, until the amplitude changes by less than
        ``steady_tol`` between consecutive windows of ``output_periods`` periods, or
        ``max_time`` (default ``max_settle_periods`` periods).

    Returns
    -------
    ResponseResult
        Channels "tip", "tip_vel", "q1".."qn", "q1_dot".. sampled uniformly over whole
        periods; amplitude (half peak-to-peak) and mean of "tip"; harmonics at 0..3 x Omega;
        info with the orbit's state at t0 ("q0", "qd0", "t0"), Floquet multipliers, stability,
        "max_slope", "credible" (max_slope <= ``credible_slope``), "poincare" (stroboscopic
        points), "spectrum". A response whose slopes exceed ``credible_slope`` says so in
        ``warnings`` too.
    """
    settings = settings or RomSettings()
    n = rom.n
    start = time.perf_counter()
    if method == "shooting":
        given = q0 is not None or qd0 is not None
        if given:
            x0 = np.concatenate([np.zeros(n) if q0 is None else np.asarray(q0, float),
                                 np.zeros(n) if qd0 is None else np.asarray(qd0, float)])
        else:
            x0 = linear_guess(rom, omega, w0)
        orbit = shoot(rom, omega, w0, x0, settings)
        settled = 0
        how = "given start" if given else "linear orbit"
        if not orbit.stable:
            x_from = x0 if given else np.zeros(2 * n)
            orbit2, settled = settle_and_shoot(rom, omega, w0, x_from, settings, first_shot=False)
            if orbit2 is not None and (orbit2.stable or not orbit.converged):
                orbit = orbit2
                how = f"{'given start' if given else 'rest'} + {settled} periods of time integration"
        T = 2 * np.pi / omega
        return orbit_response(rom, orbit, settings, provenance=provenance, wall_time=time.perf_counter() - start,
                              sim_time=(orbit.iterations + settled) * T, extra_info={"start": how})
    if method == "transient":
        return _integrate_response(rom, omega, w0, q0, qd0, settings, provenance, max_time, steady_tol, start)
    raise ValueError(f"method {method!r}; expected 'shooting' or 'transient'")


def _integrate_response(rom, omega, w0, q0, qd0, settings, provenance, max_time, steady_tol, start):
    n = rom.n
    steps = steps_per_period(rom, omega, settings)
    T = 2 * np.pi / omega
    P = settings.output_periods
    max_periods = settings.max_settle_periods if max_time is None else int(np.ceil(max_time / T))
    y = np.concatenate([np.zeros(n) if q0 is None else np.asarray(q0, float),
                        np.zeros(n) if qd0 is None else np.asarray(qd0, float)])
    t0, done, prev_amp, change = 0.0, 0, None, np.nan
    ended = "max_time"
    while done < max_periods:
        t, Y, y, _ = integrate(rom, omega, w0, y, t0, P, steps)
        done += P
        t0 = done * T
        tip = rom.tip(Y[:, :n])
        lo, hi = extrema(tip)
        amp = 0.5 * (hi - lo)
        if prev_amp is not None:
            change = abs(amp - prev_amp) / max(amp, 1e-300)
            if change < steady_tol:
                ended = "converged"
                break
        prev_amp = amp
        if not np.all(np.isfinite(y)):
            ended = "diverged"
            break
    ch = _channels(rom, Y)
    lo, hi = extrema(ch["tip"][-steps - 1:-1], periodic=True)
    ss = steady_state(t, ch["tip"], omega, P)
    slope, credible, warns = _credibility(rom, Y[:, :n], settings, omega)
    if ended != "converged":
        warns += (f"{rom.name}: time integration {ended} after {done} periods (amplitude change {change:.1e} "
                  f"per {P} periods; light damping needs ~ hundreds of periods: prefer shooting)",)
    pc = np.column_stack([ch["tip"][::steps], ch["tip_vel"][::steps]])
    info = {"method": "transient", "t0": float(t[0]), "q0": Y[0, :n].tolist(), "qd0": Y[0, n:].tolist(),
            "t_end": float(t[-1]), "q_end": Y[-1, :n].tolist(), "qd_end": Y[-1, n:].tolist(),
            "max_slope": slope, "credible": credible, "highest_mode": float(np.max(rom.omega)),
            "credible_slope": settings.credible_slope, "steps_per_period": steps, "poincare": pc.tolist(),
            "spectrum": spectrum(t, ch["tip"], omega, P), "periods_integrated": done,
            "junction_shift": bool(rom.info.get("junction_shift", False))}
    return ResponseResult(omega=omega, w0=w0, t=t, channels=ch, amplitude=0.5 * (hi - lo), mean=0.5 * (hi + lo),
                          change=float(change if np.isfinite(change) else ss.change), periods=P, ended=ended,
                          provenance=_provenance(rom, provenance, "transient", settings, steps),
                          harmonics=harmonics(t, ch["tip"], omega, P), wall_time=time.perf_counter() - start,
                          sim_time=done * T, warnings=warns, info=info)


def orbit_state(modes, response: ResponseResult, points: int = 201, shift: bool = True,
                kinematics: str = "exact"):
    """The :class:`validate.results.InitialState` of the structure at the start of a ROM
    response (the orbit's q, q' at t0 = ``info["t0"]``), for starting an FE run on the orbit
    (:func:`gmm.state.initial_state`). The junction shift (22) is included by default: it is
    what inextensible kinematics demand, whichever ROM produced q; the foreshortening is exact
    by default (no axial shock at the FE's start; see :mod:`gmm.state`), sampled at ``points``
    positions per beam, fine enough that the FE nodes' interpolated slopes keep |r'| = 1 to ~1e-9."""
    info = response.info
    return initial_state(modes, np.asarray(info["q0"], float), np.asarray(info["qd0"], float),
                         float(info.get("t0", 0.0)), points, shift=shift, kinematics=kinematics)
