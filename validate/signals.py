"""Signals both sides need: the base motion and steady-state measures of a periodic response (a
leaf module, numpy only, so that gmm and fem compute them the same way).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class BaseMotion:
    """ws(t) = w0 cos(Omega t) and its derivatives (section 6 of chen2022)."""

    w0: float
    omega: float

    def ws(self, t):
        return self.w0 * np.cos(self.omega * t)

    def ws_dot(self, t):
        return -self.w0 * self.omega * np.sin(self.omega * t)

    def ws_ddot(self, t):
        return -self.w0 * self.omega**2 * np.cos(self.omega * t)

    @property
    def period(self) -> float:
        return 2 * np.pi / self.omega


@dataclass(frozen=True)
class SteadyState:
    """Over the last ``periods`` whole excitation periods: ``amplitude`` half of peak-to-peak, ``mean`` the offset,
    ``change`` the amplitude's relative change between the last two such windows (``nan`` for too short a record)."""

    amplitude: float
    mean: float
    change: float
    periods: int


def last_periods(t: np.ndarray, y: np.ndarray, omega: float, periods: int, offset: int = 0):
    """Samples in the window of ``periods`` whole excitation periods that ends ``offset``
    periods before the end of the record."""
    T = 2 * np.pi / omega
    t_end = t[-1] - offset * T
    sel = (t >= t_end - periods * T - 1e-12 * T) & (t <= t_end + 1e-12 * T)
    return t[sel], y[sel]


def extrema(y, periodic: bool = False) -> tuple[float, float]:
    """(min, max) of a smooth signal given by uniform samples, each refined by the parabola through the extreme sample
    and its two neighbours: the project's one amplitude estimator (ROM orbits and FE records alike).

    The samples alone miss a peak by up to ~(pi / N)^2 / 2 of the amplitude (N samples per period), the parabola by ~(2
    pi / N)^4 / 96. ``periodic``: the samples are one whole period without its end point (an extremum at the ends uses
    the wrapped neighbour); otherwise an extremum at an end of the record is taken as sampled.
    """
    y = np.asarray(y, float)
    return -_peak(-y, periodic), _peak(y, periodic)


def _peak(y: np.ndarray, periodic: bool) -> float:
    k = int(np.argmax(y))
    n = len(y)
    if periodic:
        a, b, c = y[(k - 1) % n], y[k], y[(k + 1) % n]
    elif 0 < k < n - 1:
        a, b, c = y[k - 1], y[k], y[k + 1]
    else:
        return float(y[k])
    den = a - 2 * b + c
    return float(b - 0.125 * (c - a) ** 2 / den) if den < 0 else float(b)


def steady_state(t, y, omega: float, periods: int = 4) -> SteadyState:
    """Amplitude (half peak-to-peak), mean (mid-range) and convergence of y over the last periods
    (extremes by :func:`extrema`)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    _, w = last_periods(t, y, omega, periods)
    lo, hi = extrema(w)
    amp, mean = 0.5 * (hi - lo), 0.5 * (hi + lo)
    T = 2 * np.pi / omega
    change = np.nan
    if t[-1] - t[0] >= 2 * periods * T * (1 - 1e-9):
        _, w_prev = last_periods(t, y, omega, periods, offset=periods)
        lo_p, hi_p = extrema(w_prev)
        change = abs(amp - 0.5 * (hi_p - lo_p)) / max(abs(amp), 1e-300)
    return SteadyState(amplitude=float(amp), mean=float(mean), change=float(change), periods=periods)


def poincare(t, channels, omega: float) -> np.ndarray:
    """Stroboscopic samples of ``channels`` (arrays over ``t``) once per period at the last sample's phase, oldest
    first, shape (periods + 1, len(channels)): a T-periodic orbit is one point, drift an unsettled run."""
    t = np.asarray(t, float)
    T = 2 * np.pi / omega
    k = int(np.floor((t[-1] - t[0]) / T + 1e-9))
    ts = t[-1] - T * np.arange(k + 1)[::-1]
    return np.column_stack([np.interp(ts, t, np.asarray(y, float)) for y in channels])


def harmonics(t, y, omega: float, periods: int = 4, orders=(0, 1, 2, 3)) -> dict[int, float]:
    """Amplitudes of the harmonics k Omega of y over the last whole periods (order 0: the mean), by projection onto
    cos/sin of k Omega t on a uniform grid (exact for a trigonometric polynomial so sampled)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    tw, w = last_periods(t, y, omega, periods)
    # drop the duplicated end point so the rectangle rule over whole periods is exact
    tw, w = tw[:-1], w[:-1]
    out = {}
    for k in orders:
        if k == 0:
            out[0] = float(abs(w.mean()))
        else:
            c = 2 * np.mean(w * np.cos(k * omega * tw))
            s = 2 * np.mean(w * np.sin(k * omega * tw))
            out[k] = float(np.hypot(c, s))
    return out


def spectrum(t, y, omega: float, periods: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of y over its last ``periods`` excitation periods on a uniform
    grid: (frequencies in rad/s, amplitudes in y's units: a cosine of amplitude a reads a).

    The window is the last N = round(periods T / dt) samples, so its bins are spaced Omega / ``periods``; ``periods``
    must be an even whole number (``ValueError`` otherwise, or for a record shorter than the window), which puts
    Omega / 2 on a bin, where a response of period 2T (a period doubling) shows its subharmonic line. When T is a whole
    number of steps every line of a 2T-periodic signal falls on its bin; otherwise the window misses whole periods by up
    to half a step, a line on bin k lies up to k / (2N) of a bin off it and leaks about that fraction.
    """
    if periods < 2 or periods % 2 or int(periods) != periods:
        raise ValueError(f"periods = {periods}: expected an even whole number >= 2 (Omega / 2 on a bin)")
    t, y = np.asarray(t, float), np.asarray(y, float)
    dt = (t[-1] - t[0]) / max(len(t) - 1, 1)
    n = int(round(periods * 2 * np.pi / omega / dt)) if dt > 0 else 0
    if not 0 < n <= len(y):
        raise ValueError(f"the record of {t[-1] - t[0]:.4g} s is shorter than {periods} periods of Omega = {omega:g}")
    amp = np.abs(np.fft.rfft(y[-n:])) / n
    amp[1:(n + 1) // 2] *= 2               # every bin but the mean and (n even) the Nyquist one
    return 2 * np.pi * np.fft.rfftfreq(n, dt), amp


# --------------------------------------------------------------------------- settling of a lightly damped response

def period_coefficients(t, y, omega: float, periods: int | None = None) -> np.ndarray:
    """First-harmonic complex Fourier coefficients c_n = (2 / N) sum_k y_k exp(-i Omega t_k) of y
    over each of its last ``periods`` (None: all) whole excitation periods of N samples (a uniform
    grid; oldest first). For y = steady + free damped oscillations, c_n = c* + d lambda^n + ...
    with lambda the per-period multiplier of the slowest free motion."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    T = 2 * np.pi / omega
    dt = (t[-1] - t[0]) / max(len(t) - 1, 1)
    per = int(round(T / dt))
    total = int((t[-1] - t[0]) / T * (1 + 1e-9))
    n = total if periods is None else min(periods, total)
    if n < 1 or per < 4:
        return np.empty(0, complex)
    end = len(t) - 1
    # samples of period j: [end - (n - j) per, end - (n - j - 1) per), uniform grid assumed
    idx = end - (n - np.arange(n))[:, None] * per + np.arange(per)[None, :]
    return 2.0 * np.mean(y[idx] * np.exp(-1j * omega * t[idx]), axis=1)


@dataclass(frozen=True)
class Settling:
    """How far a response is from its periodic steady state: ``converged`` when ``change`` (of the amplitude between the
    last two windows of ``periods`` periods) and ``remaining`` (the predicted distance |c_last - c*| / |c*| of the
    first-harmonic coefficient from its limit, ``inf`` if it cannot be predicted) are both below ``tol`` and the fit is
    trustworthy; ``harmonic1`` |c1| over the last period, ``harmonic1_limit`` |c*|, its extrapolated steady value;
    ``multiplier`` |lambda|, the fitted per-period decay of the slowest free motion, ``beat`` arg(lambda) / T, its
    frequency relative to Omega (rad/s); ``fit_periods`` the periods fitted, ``fit_residual`` the fit's rms misfit
    relative to the rms increment."""

    converged: bool
    change: float
    remaining: float
    harmonic1: float
    harmonic1_limit: float
    multiplier: float
    beat: float
    fit_periods: int
    fit_residual: float
    periods: int
    tol: float

    def to_dict(self) -> dict:
        return asdict(self)


def extrapolate_coefficients(c: np.ndarray) -> tuple[complex, complex, float]:
    """Fit c_{n+1} = lambda c_n + beta by least squares: (c*, lambda, relative misfit), c* = beta / (1 - lambda) the
    fixed point the sequence spirals into (exact for one free damped motion on a periodic steady state), the misfit the
    rms residual over the rms increment |c_{n+1} - c_n|: well below 1 when one free motion explains the settling."""
    c = np.asarray(c, complex)
    if len(c) < 4:
        return complex(np.nan), complex(np.nan), float("inf")
    A = np.stack([c[:-1], np.ones(len(c) - 1)], axis=1)
    sol, *_ = np.linalg.lstsq(A, c[1:], rcond=None)
    lam, beta = sol
    res = c[1:] - A @ sol
    inc = np.diff(c)
    scale = np.sqrt(np.mean(np.abs(inc) ** 2))
    misfit = float(np.sqrt(np.mean(np.abs(res) ** 2)) / scale) if scale > 0 else 0.0
    if abs(1 - lam) < 1e-14:
        return complex(np.nan), lam, float("inf")
    return beta / (1 - lam), lam, misfit


def settled(t, y, omega: float, periods: int = 10, tol: float = 1e-3, fit_periods: int | None = None) -> Settling:
    """Has y settled onto its periodic steady state to the relative tolerance ``tol``?

    A lightly damped response beats at |Omega - omega_1| while its envelope decays over ~1 / (zeta omega_1), so a small
    change between two windows of ``periods`` periods (:func:`steady_state`) can be a turning point of the beating. The
    first-harmonic coefficients c_n of the last ``fit_periods`` periods (default 6 ``periods``, at least 8; at most all)
    are therefore also fitted by c_{n+1} - c* = lambda (c_n - c*) (:func:`extrapolate_coefficients`), and the predicted
    remaining distance |c_last - c*| / |c*| must be below ``tol`` too. Where the increments themselves are below
    ``tol`` * (1 - |lambda|) the sequence has stopped moving and the fit is not needed.
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    ss = steady_state(t, y, omega, periods)
    n_fit = fit_periods or max(8, 6 * periods)
    c = period_coefficients(t, y, omega, n_fit)
    nan = float("nan")
    if len(c) < 4:
        return Settling(False, ss.change, float("inf"), nan, nan, nan, nan, len(c), float("inf"), periods, tol)
    cstar, lam, misfit = extrapolate_coefficients(c)
    last = c[-1]
    T = 2 * np.pi / omega
    mult = float(abs(lam)) if np.isfinite(lam) else nan
    beat = float(np.angle(lam) / T) if np.isfinite(lam) else nan
    step = float(abs(c[-1] - c[-2]) / max(abs(last), 1e-300))
    if np.isfinite(cstar) and mult < 1 and misfit < 0.5:
        remaining = float(abs(last - cstar) / max(abs(cstar), 1e-300))
    elif np.isfinite(mult) and mult < 1:
        # the fit does not explain the increments: bound the rest by a geometric series
        remaining = step / (1 - mult) if misfit < 1.5 else float("inf")
    else:
        remaining = float("inf")
    if step < 0.1 * tol * (1 - min(mult, 0.999) if np.isfinite(mult) else 0.001):
        remaining = min(remaining, step / 0.001)
    converged = bool(np.isfinite(ss.change) and ss.change < tol and remaining < tol)
    return Settling(converged, float(ss.change), remaining, float(abs(last)),
                    float(abs(cstar)) if np.isfinite(cstar) else nan, mult, beat, len(c), misfit, periods, tol)
