"""Response curves by harmonic balance: pseudo-arclength continuation in Omega or w0 through folds,
Hill stability of every point, exact folds by a bordered solve, Neimark-Sacker / period-doubling
detection, and the up and down sweeps of :mod:`gmm.sweep` read off the traced curve.

The unknowns z = (c, lam) are the HB coefficients (:mod:`gmm.hb`) and the parameter lam (Omega or
w0). A step predicts z + ds tau along the unit tangent tau and corrects by Newton on
R(c; lam) = 0, tau . W^2 (z - z_pred) = 0 (metric W: c relative to |c|, lam relative to the
curve's range). The step grows after quick corrections and shrinks after slow ones or when the
tangent turns by more than ``max_turn``; a fold is where the lam-component of tau changes sign.

Fold (jump) points are then located exactly by Newton on the minimally extended system
(Govaerts, *Numerical methods for bifurcations of dynamical equilibria*, SIAM 2000):
R(c; lam) = 0 and g(c; lam) = 0, where g comes from the bordered system

    [ J   b ] [v]   [0]
    [ d^T 0 ] [g] = [1]

and vanishes exactly where J = dR/dc is singular; dg/dz = -w^T (dJ/dz) v with the left vector w
of the transposed system, evaluated as a central difference of the analytic Jacobian along v.

Stability changes that are not folds (an exponent pair crossing the imaginary axis: a
Neimark-Sacker bifurcation; an exponent with Im lambda = Omega/2, i.e. a multiplier through -1:
period doubling) are located by regula falsi on the largest real part of the Floquet exponents
along the branch between the two points that bracket them.

A sweep (what a slow experiment sees) follows one stable stretch of the curve until it ends at a
fold or a loss of stability, then jumps to the stable orbit at the next value (if several coexist,
the one the ROM settles on in time, by :func:`gmm.dynamics.settle_and_shoot`) -- the rules of
:mod:`gmm.sweep`, whose shooting results these reproduce (``tests/test_hb.py``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from validate.results import Provenance, SweepResult

from . import hb
from .hb import HbPoint, HbSettings
from .rom import PolyRom


@dataclass(frozen=True)
class ContinuationSettings:
    """Step control of the pseudo-arclength continuation (metric units: c relative to |c|, the
    parameter relative to the traced range).

    ds, ds_min, ds_max : first, smallest and largest step.
    max_turn : largest angle (rad) between consecutive tangents; a larger turn halves the step
        (keeps the polyline fine at folds so every crossing of a sweep value is seen).
    max_corrector : Newton iterations per corrector.
    natural_error : largest distance (metric) of a fixed-parameter Newton step's result from its
        tangent predictor; farther, the step is redone by arclength (Newton may have converged to
        a coexisting branch near a fold).
    max_points : points per curve.
    """

    ds: float = 0.02
    ds_min: float = 1e-6
    ds_max: float = 0.12
    max_turn: float = 0.25
    max_corrector: int = 8
    natural_error: float = 0.02
    max_points: int = 3000


@dataclass
class Curve:
    """A traced response curve: points in the order traced (``points``), the lam-component of
    the unit tangent at each, whether each sits on a grid value (``on_grid``), folds and other
    bifurcations (each a dict with "at", "kind" and the index of the curve point inserted
    there), and why the trace ``ended``."""

    parameter: str
    fixed: float
    points: list = field(default_factory=list)
    tangent_lam: list = field(default_factory=list)
    on_grid: list = field(default_factory=list)
    folds: list = field(default_factory=list)
    bifurcations: list = field(default_factory=list)
    ended: str = ""
    wall_time: float = 0.0

    @property
    def lam(self) -> np.ndarray:
        return np.array([_lam(self.parameter, p) for p in self.points])

    @property
    def stable(self) -> np.ndarray:
        return np.array([bool(p.stable) for p in self.points])

    @property
    def H(self) -> int:
        return max(p.H for p in self.points)


def _lam(parameter: str, p: HbPoint) -> float:
    return p.omega if parameter == "omega" else p.w0


def _ow(parameter: str, lam: float, fixed: float) -> tuple[float, float]:
    return (lam, fixed) if parameter == "omega" else (fixed, lam)


class _Problem:
    """R(z), its Jacobian and the metric for one parameter at a given H."""

    def __init__(self, rom: PolyRom, parameter: str, fixed: float, lam_scale: float):
        self.rom, self.parameter, self.fixed, self.lam_scale = rom, parameter, fixed, lam_scale

    def eval(self, c, lam, H, jacobian=True):
        om, w0 = _ow(self.parameter, lam, self.fixed)
        ev = hb.system(self.rom, H).evaluate(c.reshape(2 * H + 1, self.rom.n), om, w0, jacobian=jacobian)
        if jacobian:
            ev.R_lam = ev.R_omega if self.parameter == "omega" else ev.R_w0
        return ev

    def weights(self, c) -> np.ndarray:
        wc = 1.0 / max(float(np.linalg.norm(c)), 1e-300)
        return np.concatenate([np.full(c.size, wc), [1.0 / self.lam_scale]])

    def point(self, c, lam, H, ok=True, it=0, res=0.0) -> HbPoint:
        om, w0 = _ow(self.parameter, lam, self.fixed)
        c = np.asarray(c, float).reshape(2 * H + 1, self.rom.n)
        return HbPoint(om, w0, c, ok, res, it, hb.energy_ratio(self.rom, c, om))


def _tangent(ev, tau_prev, W) -> np.ndarray:
    m = ev.J.shape[0]
    A = np.zeros((m + 1, m + 1))
    A[:m, :m] = ev.J
    A[:m, m] = ev.R_lam.ravel()
    A[m] = tau_prev * W * W
    t = np.linalg.solve(A, np.concatenate([np.zeros(m), [1.0]]))
    return t / np.linalg.norm(t * W)


def _correct(prob: _Problem, z_pred, tau, W, H, max_it, tol=1e-9):
    """Newton on R = 0 with the arclength condition through z_pred; (z, ev, iterations) or None."""
    z = z_pred.copy()
    m = z.size - 1
    A = np.zeros((m + 1, m + 1))
    prev = np.inf
    for it in range(1, max_it + 1):
        ev = prob.eval(z[:-1], z[-1], H)
        A[:m, :m] = ev.J
        A[:m, m] = ev.R_lam.ravel()
        A[m] = tau * W * W
        G = np.concatenate([ev.R.ravel(), [np.dot(tau * W * W, z - z_pred)]])
        try:
            dz = np.linalg.solve(A, -G)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(dz)):
            return None
        z = z + dz
        step = float(np.linalg.norm(dz * W))
        if min(step, hb.newton_error(step, prev)) < tol:
            ev = prob.eval(z[:-1], z[-1], H)
            return z, ev, it
        prev = step
    return None


# --------------------------------------------------------------------------- folds (bordered solve)


def locate_fold(rom: PolyRom, parameter: str, fixed: float, c, lam: float, *, tol: float = 1e-12,
                max_it: int = 30):
    """The fold (turning point of lam) near (c, lam) by Newton on the minimally extended system
    R(c; lam) = 0, g(c; lam) = 0 (see the module docstring).

    Returns (c, lam, converged, iterations)."""
    H = (len(c) - 1) // 2
    prob = _Problem(rom, parameter, fixed, 1.0)
    c = np.asarray(c, float).ravel().copy()
    m = c.size
    ev = prob.eval(c, lam, H)
    U, _, Vt = np.linalg.svd(ev.J)
    b, d = U[:, -1], Vt[-1]
    Bm = np.zeros((m + 1, m + 1))
    Bm[:m, m], Bm[m, :m] = b, d
    Nm = np.zeros((m + 1, m + 1))
    rhs = np.concatenate([np.zeros(m), [1.0]])
    for it in range(1, max_it + 1):
        Bm[:m, :m] = ev.J
        vg = np.linalg.solve(Bm, rhs)
        wg = np.linalg.solve(Bm.T, rhs)
        v, g, w = vg[:m], vg[m], wg[:m]
        eps = 1e-6 * max(np.linalg.norm(c), 1e-300) / np.linalg.norm(v)
        ep, em = prob.eval(c + eps * v, lam, H), prob.eval(c - eps * v, lam, H)
        g_c = -((ep.J - em.J).T @ w) / (2 * eps)
        g_l = -float(w @ (ep.R_lam - em.R_lam).ravel()) / (2 * eps)
        Nm[:m, :m] = ev.J
        Nm[:m, m] = ev.R_lam.ravel()
        Nm[m, :m], Nm[m, m] = g_c, g_l
        dz = np.linalg.solve(Nm, -np.concatenate([ev.R.ravel(), [g]]))
        c, lam = c + dz[:m], lam + dz[m]
        ev = prob.eval(c, lam, H)
        if abs(dz[m]) <= tol * max(abs(lam), 1e-300) and np.linalg.norm(dz[:m]) <= 1e3 * tol * np.linalg.norm(c):
            return c.reshape(2 * H + 1, rom.n), float(lam), True, it
    return c.reshape(2 * H + 1, rom.n), float(lam), False, max_it


# --------------------------------------------------------------------------- other bifurcations


def _critical_exponent(p: HbPoint) -> complex:
    return complex(p.exponents[int(np.argmax(p.exponents.real))])


def classify(p_stable: HbPoint, p_unstable: HbPoint) -> str:
    """Kind of the stability change between two points, from the exponent that crossed:
    "period-doubling" (Im lambda = Omega/2: a multiplier through -1), "neimark-sacker" (a complex
    pair), or "branch point" (a real exponent, i.e. a multiplier through +1, without a fold)."""
    lam = _critical_exponent(p_unstable)
    half = 0.5 * p_unstable.omega
    if abs(abs(lam.imag) - half) < 1e-6 * half:
        return "period-doubling"
    if abs(lam.imag) > 1e-8 * p_unstable.omega:
        return "neimark-sacker"
    return "branch point"


def _locate_crossing(rom, prob: _Problem, pa: HbPoint, pb: HbPoint, settings: HbSettings, it_max: int = 12):
    """Where max Re(lambda) crosses 0 between curve points pa and pb (regula falsi along the chord,
    each trial point corrected onto the curve). Returns the HbPoint there, or None."""
    H = max(pa.H, pb.H)
    za = np.concatenate([hb.resize(pa.c, H).ravel(), [_lam(prob.parameter, pa)]])
    zb = np.concatenate([hb.resize(pb.c, H).ravel(), [_lam(prob.parameter, pb)]])
    chord = zb - za
    W = prob.weights(za[:-1])
    fa, fb = float(np.max(pa.exponents.real)), float(np.max(pb.exponents.real))
    sa, sb, side = 0.0, 1.0, 0
    best = None
    for _ in range(it_max):
        s = (sa * fb - sb * fa) / (fb - fa)
        out = _correct(prob, za + s * chord, chord / np.linalg.norm(chord * W), W, H, 8)
        if out is None:
            return best
        z, ev, it = out
        p = prob.point(z[:-1], z[-1], H, True, it)
        hb.stability(rom, p, settings, ev)
        f = float(np.max(p.exponents.real))
        best = p
        if abs(f) * 2 * np.pi / p.omega < 1e-10:
            return p
        if (f > 0) == (fb > 0):
            sb, fb = s, f
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            sa, fa = s, f
            if side == -1:
                fb *= 0.5
            side = -1
    return best


# --------------------------------------------------------------------------- tracing


def start_by_homotopy(rom: PolyRom, omega: float, w0: float, settings: HbSettings | None = None,
                      cont: ContinuationSettings | None = None) -> HbPoint:
    """The orbit at (Omega, w0) reached by continuation in the base amplitude from w0 / 1000
    (where the linear orbit is a good start): for a start inside a resonance, where Newton from
    the linear orbit diverges. On a force-response curve with folds this is the orbit reached
    first from small amplitudes."""
    settings = settings or HbSettings()
    curve = trace(rom, "w0", omega, 1e-3 * w0, w0 * (1 + 1e-9), settings=settings, cont=cont,
                  lam_scale=w0)
    lam = curve.lam
    for i in range(len(lam) - 1):
        if (lam[i] - w0) * (lam[i + 1] - w0) <= 0:
            f = (w0 - lam[i]) / (lam[i + 1] - lam[i]) if lam[i + 1] != lam[i] else 0.0
            H = max(curve.points[i].H, curve.points[i + 1].H)
            c = (1 - f) * hb.resize(curve.points[i].c, H) + f * hb.resize(curve.points[i + 1].c, H)
            return hb.solve(rom, omega, w0, c, replace(settings, harmonics=settings.harmonics or 0))
    return HbPoint(omega, w0, hb.linear_coefficients(rom, omega, w0, settings.h_min), False, np.inf, 0)


def _natural(prob: _Problem, z, tau, W, H, v, cont: ContinuationSettings):
    """Step to the parameter value v along the tangent and correct at fixed parameter (the cheap
    step between sweep values); (z, ev, iterations) or None when the predicted step is longer
    than ``ds_max`` in the metric (near a fold) or Newton lands far from the predictor."""
    if tau[-1] == 0:
        return None
    dv = v - z[-1]
    if abs(dv * W[-1]) / max(abs(tau[-1] * W[-1]), 1e-300) > cont.ds_max:
        return None
    zp = z + tau * (dv / tau[-1])
    om, w0 = _ow(prob.parameter, v, prob.fixed)
    H_ = H
    c, ok, _, it = hb.newton(prob.rom, zp[:-1].reshape(2 * H_ + 1, -1), om, w0,
                             HbSettings(max_newton=cont.max_corrector, tol=1e-10))
    if not ok or np.linalg.norm((c.ravel() - zp[:-1]) * W[:-1]) > cont.natural_error:
        return None
    z_new = np.concatenate([c.ravel(), [v]])
    return z_new, prob.eval(z_new[:-1], v, H), it


def _grid_between(grid, a: float, b: float) -> np.ndarray:
    """Grid values strictly between a and b, ordered from a to b."""
    if grid is None:
        return np.empty(0)
    tol = 1e-12 * max(abs(a), abs(b), 1.0)
    sel = grid[(grid > min(a, b) + tol) & (grid < max(a, b) - tol)]
    return sel if a < b else sel[::-1]


def _next_grid(grid, lam: float, sign: float):
    if grid is None:
        return None
    tol = 1e-12 * max(abs(lam), 1.0)
    ahead = grid[grid > lam + tol] if sign > 0 else grid[grid < lam - tol]
    if len(ahead) == 0:
        return None
    return float(ahead.min() if sign > 0 else ahead.max())


def trace(rom: PolyRom, parameter: str, fixed: float, lam_start: float, lam_end: float, *,
          grid=None, c0=None, settings: HbSettings | None = None, cont: ContinuationSettings | None = None,
          lam_scale: float | None = None, progress=None) -> Curve:
    """Trace the HB response curve from lam_start towards lam_end (either order) until lam
    leaves the interval between them, through folds; Hill stability at every point, folds
    located exactly and inserted into the curve, and other stability changes located and
    classified.

    Parameters
    ----------
    parameter : "omega" (w0 = ``fixed``) or "w0" (Omega = ``fixed``).
    grid : array_like, optional
        Parameter values (a sweep's) where the curve gets a point every time it passes them: the
        curve steps from one to the next at fixed parameter while the branch is gently sloped,
        by pseudo-arclength elsewhere, and a grid value passed by an arclength step gets its
        point by Newton from the interpolated coefficients. Those points are flagged in
        ``Curve.on_grid``.
    c0 : ndarray (2H+1, n), optional
        Start coefficients at lam_start (default the linear orbit, H by the energy test).
    progress : object with ``update(k)`` (a tqdm bar), optional
        Told of every grid point reached.
    """
    with hb.single_threaded():
        return _trace(rom, parameter, fixed, lam_start, lam_end, grid, c0, settings or HbSettings(),
                      cont or ContinuationSettings(), lam_scale, progress)


def _trace(rom, parameter, fixed, lam_start, lam_end, grid, c0, settings, cont, lam_scale, progress) -> Curve:
    t_start = time.perf_counter()
    grid = None if grid is None else np.sort(np.asarray(grid, float))
    lo, hi = min(lam_start, lam_end), max(lam_start, lam_end)
    direction = 1.0 if lam_end >= lam_start else -1.0
    prob = _Problem(rom, parameter, fixed, lam_scale or (hi - lo))
    curve = Curve(parameter, fixed)
    om, w0 = _ow(parameter, lam_start, fixed)
    p = hb.solve(rom, om, w0, c0, settings)
    if not p.converged and c0 is None:
        p = start_by_homotopy(rom, om, w0, settings, cont)
    if not p.converged:
        curve.ended = "no orbit at the start"
        return curve
    H = p.H
    z = np.concatenate([p.c.ravel(), [lam_start]])
    W = prob.weights(z[:-1])
    ev = prob.eval(z[:-1], z[-1], H)
    dcdl = np.linalg.solve(ev.J, -ev.R_lam.ravel())
    tau = np.concatenate([dcdl, [1.0]]) * direction
    tau /= np.linalg.norm(tau * W)
    hb.stability(rom, p, settings, ev)
    _append(curve, p, tau, grid is not None and np.any(np.abs(grid - lam_start) <= 1e-12 * abs(lam_start)))
    ds = cont.ds
    while len(curve.points) < cont.max_points:
        W = prob.weights(z[:-1])
        tau = tau / np.linalg.norm(tau * W)          # unit length in the metric of this point
        v = _next_grid(grid, z[-1], np.sign(tau[-1]))
        out = None if v is None else _natural(prob, z, tau, W, H, v, cont)
        natural = False
        if out is not None:
            t_new = _tangent(out[1], tau, W)
            natural = _turn(t_new, tau, W) <= cont.max_turn
        if not natural:
            out, t_new = _arclength(prob, z, tau, W, H, ds, cont)
            if out is None:
                curve.ended = "step too small"
                break
        z_new, ev, it = out
        step = float(np.linalg.norm((z_new - z) * W))
        pn = prob.point(z_new[:-1], z_new[-1], H, True, it)
        if not settings.harmonics and pn.energy_ratio > settings.energy_tol and H < settings.h_max:
            # more harmonics needed here: refine H and redo the step from the last point
            H = min(H + max(1, H // 4), settings.h_max)
            z = np.concatenate([hb.resize(curve.points[-1].c, H).ravel(), [z[-1]]])
            tau = np.concatenate([hb.resize(tau[:-1].reshape(-1, rom.n), H).ravel(), [tau[-1]]])
            continue
        if (not settings.harmonics and H > settings.h_min
                and _energy_fraction(rom, pn, H - 1) < 1e-3 * settings.energy_tol):
            # the top harmonic carries nothing here (the curve left the resonance): drop it
            H -= 1
            pn = prob.point(hb.resize(pn.c, H).ravel(), z_new[-1], H, True, it)
            z_new = np.concatenate([pn.c.ravel(), [z_new[-1]]])
            ev = prob.eval(z_new[:-1], z_new[-1], H)
            t_new = np.concatenate([hb.resize(t_new[:-1].reshape(-1, rom.n), H).ravel(), [t_new[-1]]])
            # the last point and its tangent on the new basis too: the grid points between them
            # are interpolated along the chord z -> z_new
            z = np.concatenate([hb.resize(z[:-1].reshape(-1, rom.n), H).ravel(), [z[-1]]])
            tau = np.concatenate([hb.resize(tau[:-1].reshape(-1, rom.n), H).ravel(), [tau[-1]]])
            W = prob.weights(z[:-1])
        if not natural:
            # the grid values this arclength step passed: a point at each, from the chord
            for v in _grid_between(grid, z[-1], z_new[-1]):
                f = (v - z[-1]) / (z_new[-1] - z[-1])
                zg = z + f * (z_new - z)
                om, w0 = _ow(parameter, v, fixed)
                c, ok, res, itg = hb.newton(rom, zg[:-1].reshape(2 * H + 1, -1), om, w0, settings)
                if not ok:
                    continue
                pg = HbPoint(om, w0, c, ok, res, itg, hb.energy_ratio(rom, c, om))
                zg = np.concatenate([c.ravel(), [v]])
                evg = prob.eval(zg[:-1], v, H)
                tg = _tangent(evg, tau, W)
                hb.stability(rom, pg, settings, evg)
                _accept(rom, prob, curve, pg, tg, settings, True)
                if progress is not None:
                    progress.update(1)
        hb.stability(rom, pn, settings, ev)
        _accept(rom, prob, curve, pn, t_new, settings, natural)
        if natural and progress is not None:
            progress.update(1)
        tau = t_new
        z = z_new
        ds = min((step if natural else ds) * (2.0 if it <= 2 else 1.3 if it <= 3 else 0.6), cont.ds_max)
        if not lo <= z[-1] <= hi:
            curve.ended = "left the range"
            break
    else:
        curve.ended = "max_points"
    curve.wall_time = time.perf_counter() - t_start
    return curve


def _energy_fraction(rom, p: HbPoint, H: int) -> float:
    """:func:`gmm.hb.energy_ratio` of the point's orbit truncated to H harmonics."""
    return hb.energy_ratio(rom, hb.resize(p.c, H), p.omega)


def _turn(t_new, tau, W) -> float:
    return float(np.arccos(np.clip(np.dot(t_new * W, tau * W) / np.linalg.norm(t_new * W)
                                   / np.linalg.norm(tau * W), -1.0, 1.0)))


def _arclength(prob, z, tau, W, H, ds, cont):
    """One pseudo-arclength step, halved until the corrector converges and the tangent turns by
    at most ``max_turn``: ((z, ev, iterations), new tangent) or (None, None)."""
    while ds >= cont.ds_min:
        out = _correct(prob, z + ds * tau, tau, W, H, cont.max_corrector)
        if out is not None:
            t_new = _tangent(out[1], tau, W)
            if _turn(t_new, tau, W) <= cont.max_turn or ds <= 4 * cont.ds_min:
                return out, t_new
        ds *= 0.5
    return None, None


def _append(curve: Curve, p: HbPoint, tau, on_grid: bool):
    curve.points.append(p)
    curve.tangent_lam.append(float(tau[-1]))
    curve.on_grid.append(bool(on_grid))


def _accept(rom, prob, curve: Curve, pn: HbPoint, t_new, settings, on_grid: bool):
    """Append a point, after locating the fold or stability change between it and the last."""
    prev = curve.points[-1]
    if t_new[-1] * curve.tangent_lam[-1] < 0:
        _add_fold(rom, prob, curve, prev, pn, settings)
    elif bool(prev.stable) != bool(pn.stable):
        _add_bifurcation(rom, prob, curve, prev, pn, settings)
    _append(curve, pn, t_new, on_grid)


def _add_fold(rom, prob, curve: Curve, pa: HbPoint, pb: HbPoint, settings):
    """Locate the fold between pa and pb exactly and insert it into the curve."""
    H = max(pa.H, pb.H)
    lam_a, lam_b = _lam(prob.parameter, pa), _lam(prob.parameter, pb)
    c_mid = 0.5 * (hb.resize(pa.c, H) + hb.resize(pb.c, H))
    c, lam, ok, it = locate_fold(rom, prob.parameter, prob.fixed, c_mid, 0.5 * (lam_a + lam_b))
    if not ok:
        # fall back on the chord's midpoint; the fold is still bracketed by pa, pb
        c, lam = c_mid, 0.5 * (lam_a + lam_b)
    pf = prob.point(c, lam, H, True, it)
    hb.stability(rom, pf, settings)
    amp, _ = hb.tip_amplitude(rom, pf.c)
    _append(curve, pf, np.zeros(1), False)
    curve.folds.append({"at": float(lam), "kind": "fold", "index": len(curve.points) - 1, "amplitude": amp,
                        "exact": bool(ok), "iterations": it})


def _add_bifurcation(rom, prob, curve: Curve, pa: HbPoint, pb: HbPoint, settings):
    st, un = (pa, pb) if pa.stable else (pb, pa)
    kind = classify(st, un)
    pc = _locate_crossing(rom, prob, pa, pb, settings)
    located = pc is not None
    if located:
        _append(curve, pc, np.array([curve.tangent_lam[-1]]), False)
    else:                                    # not located: marked at pb, the first point past it
        pc = pb
    amp, _ = hb.tip_amplitude(rom, pc.c)
    curve.bifurcations.append({"at": float(_lam(prob.parameter, pc)), "kind": kind,
                               "index": len(curve.points) - (1 if located else 0), "amplitude": amp,
                               "located": located, "exponent": [float(_critical_exponent(un).real),
                                                                float(_critical_exponent(un).imag)]})


def switch_branch(rom: PolyRom, curve: Curve, bifurcation: dict, settings: HbSettings | None = None,
                  offsets=(3e-3, 1e-3, 1e-2)) -> HbPoint | None:
    """An orbit on the other branch through a branch point of the curve (a pitchfork, e.g. the
    coupled-mode branch of a symmetry-breaking bifurcation), to trace with ``trace(..., c0=...)``.

    The new branch leaves the branch point along the null vector phi of J = dR/dc there; Newton at
    the parameter ``offsets`` away (relative to the curve's range) to either side is started from
    c + s |c| phi (s = +-0.1, +-0.3) and the first orbit that converges away from the curve is
    returned (None if none does)."""
    settings = settings or HbSettings()
    p = curve.points[bifurcation["index"]]
    lam0 = _lam(curve.parameter, p)
    ev = hb.system(rom, p.H).evaluate(p.c, p.omega, p.w0)
    phi = np.linalg.svd(ev.J)[2][-1].reshape(p.c.shape)
    span = np.ptp(curve.lam) or abs(lam0)
    for dl in [sign * f * span for f in offsets for sign in (1, -1)]:
        lam = lam0 + dl
        om, w0 = _ow(curve.parameter, lam, curve.fixed)
        base = solutions_at(rom, curve, lam, settings)
        for s in (0.3, -0.3, 0.1, -0.1):
            c, ok, res, it = hb.newton(rom, p.c + s * np.linalg.norm(p.c) * phi, om, w0, settings)
            if not ok:
                continue
            if all(np.linalg.norm(hb.resize(b.point.c, p.H) - c) > 1e-3 * np.linalg.norm(c) for b in base):
                q = HbPoint(om, w0, c, ok, res, it, hb.energy_ratio(rom, c, om))
                return hb.stability(rom, q, settings)
    return None


# --------------------------------------------------------------------------- sweeps from the curve


@dataclass
class _Solution:
    value: float
    point: HbPoint
    position: float          # position along the curve: segment index + fraction
    amplitude: float
    mean: float
    slope: float


def solutions_at(rom: PolyRom, curve: Curve, value: float, settings: HbSettings | None = None) -> list:
    """Every orbit of the curve at parameter ``value``: the crossings of the traced polyline,
    corrected by Newton at fixed parameter, with Hill stability."""
    settings = settings or HbSettings()
    lam = curve.lam
    out = []
    for i in range(len(lam) - 1):
        a, b = lam[i] - value, lam[i + 1] - value
        if a == 0 or a * b < 0 or (b == 0 and i == len(lam) - 2):
            f = 0.0 if a == 0 else (1.0 if b == 0 else a / (a - b))
            pa, pb = curve.points[i], curve.points[i + 1]
            H = max(pa.H, pb.H)
            c = (1 - f) * hb.resize(pa.c, H) + f * hb.resize(pb.c, H)
            om, w0 = _ow(curve.parameter, value, curve.fixed)
            c, ok, res, it = hb.newton(rom, c, om, w0, settings)
            if not ok:
                continue
            p = HbPoint(om, w0, c, ok, res, it, hb.energy_ratio(rom, c, om))
            hb.stability(rom, p, settings)
            if any(np.linalg.norm(hb.resize(s.point.c, H) - c) < 1e-7 * np.linalg.norm(c) for s in out):
                continue
            amp, mean = hb.tip_amplitude(rom, c)
            out.append(_Solution(value, p, i + f, amp, mean, hb.max_slope(rom, c)))
    return out


def grid_solutions(rom: PolyRom, curve: Curve, value: float, settings: HbSettings | None = None) -> list:
    """The curve's points at a grid value (``trace(..., grid=...)``), or, for a value the trace
    was not given, :func:`solutions_at`."""
    tol = 1e-12 * max(abs(value), 1.0)
    out = []
    for i, (p, g) in enumerate(zip(curve.points, curve.on_grid)):
        if g and abs(_lam(curve.parameter, p) - value) <= tol:
            amp, mean = hb.tip_amplitude(rom, p.c)
            out.append(_Solution(value, p, float(i), amp, mean, hb.max_slope(rom, p.c)))
    return out or solutions_at(rom, curve, value, settings)


def _events(curve: Curve) -> list[tuple[float, float, str]]:
    """(position, parameter value, reason) where a stable stretch of the curve ends: the folds and
    the located bifurcations (points inserted into the curve), and any other change of stability
    between consecutive points (position i + 1/2)."""
    ev = [(float(f["index"]), f["at"], "fold") for f in curve.folds]
    ev += [(float(b["index"]), b["at"], "loss of stability") for b in curve.bifurcations]
    marked = {int(e[0]) for e in ev}
    st, lam = curve.stable, curve.lam
    for i in range(len(st) - 1):
        if st[i] != st[i + 1] and i not in marked and i + 1 not in marked:
            ev.append((i + 0.5, float(0.5 * (lam[i] + lam[i + 1])), "loss of stability"))
    return sorted(ev)


def _connected(curve: Curve, events, s0: float, s1: float) -> bool:
    """No event and no unstable point of the curve between positions s0 and s1."""
    a, b = min(s0, s1), max(s0, s1)
    if any(a < e[0] < b for e in events):
        return False
    st = curve.stable
    return all(st[k] for k in range(int(np.ceil(a)), int(np.floor(b)) + 1))


def _pick_start(rom, sols, value, parameter, fixed):
    """The stable orbit a sweep starts on: nearest the linear orbit (as shooting from the linear
    orbit picks it)."""
    stable = [s for s in sols if s.point.stable]
    if not stable:
        return None
    om, w0 = _ow(parameter, value, fixed)
    lin = hb.linear_coefficients(rom, om, w0, 1)
    return min(stable, key=lambda s: np.linalg.norm(hb.resize(s.point.c, 1) - lin))


def _settled_choice(rom, last: _Solution, stable: list, value, parameter, fixed):
    """Of several stable orbits at ``value``, the one the ROM settles on in time from the last
    orbit of the sweep (time integration with shooting, :func:`gmm.dynamics.settle_and_shoot`)."""
    from .dynamics import _scaled_norm, settle_and_shoot

    om, w0 = _ow(parameter, value, fixed)
    orbit, periods = settle_and_shoot(rom, om, w0, last.point.x0, first_shot=False)
    return min(stable, key=lambda s: _scaled_norm(s.point.x0 - orbit.x, om)), periods


def sweep_from_curve(rom: PolyRom, curve: Curve, values, direction: str, grid: dict | None = None,
                     settings: HbSettings | None = None):
    """The sweep along ``values`` (in the order given) that follows a stable stretch of the curve
    and jumps where it ends.

    Returns (points, jump details, warnings); ``grid`` caches :func:`solutions_at` per value
    (the up and the down sweep share it)."""
    grid = {} if grid is None else grid
    events = _events(curve)
    tl = np.array(curve.tangent_lam)
    pts, details, warnings = [], [], []
    cur = None
    for k, v in enumerate(values):
        if v not in grid:
            grid[v] = grid_solutions(rom, curve, v, settings)
        sols = grid[v]
        stable = [s for s in sols if s.point.stable]
        if cur is None:
            cur = _pick_start(rom, sols, v, curve.parameter, curve.fixed)
            if cur is None:
                warnings.append(f"{rom.name}: no stable HB orbit at {curve.parameter} = {v:g} to start from")
                return pts, details, warnings
            pts.append((cur, "start"))
            continue
        conn = [s for s in stable if _connected(curve, events, cur.position, s.position)]
        if conn:
            cur = min(conn, key=lambda s: abs(s.position - cur.position))
            pts.append((cur, "continuation"))
            continue
        # the stretch ends between the last value and v: the first event from cur towards v
        i = int(np.clip(round(cur.position), 0, len(tl) - 1))
        sign = np.sign(tl[i]) if tl[i] != 0 else 1.0
        forward = sign * np.sign(v - cur.value) >= 0
        ahead = [e for e in events if (e[0] > cur.position if forward else e[0] < cur.position)]
        ev = (min(ahead, key=lambda e: abs(e[0] - cur.position)) if ahead else (cur.position, cur.value,
                                                                                 "end of the traced curve"))
        if not stable:
            warnings.append(f"{rom.name}: no stable HB orbit at {curve.parameter} = {v:g} after the "
                            f"{ev[2]} at {ev[1]:.6g}")
            return pts, details, warnings
        settled = 0
        if ev[2] != "fold":
            warnings.append(f"{rom.name}: the followed branch loses stability at {curve.parameter} = {ev[1]:.6g} "
                            "without a fold (branch point, period doubling or Neimark-Sacker): the attractor "
                            "beyond may lie off the traced curve; the sweep jumps to a stable orbit of the curve "
                            "(check with --method shooting)")
        if len(stable) == 1:
            new = stable[0]
        else:
            new, settled = _settled_choice(rom, cur, stable, v, curve.parameter, curve.fixed)
        details.append({"at": float(ev[1]), "next": float(v), "reason": ev[2], "amplitude_before": cur.amplitude,
                        "amplitude_after": new.amplitude, "kind": "down" if new.amplitude < cur.amplitude else "up",
                        "settle_periods": settled})
        cur = new
        pts.append((cur, "jump"))
    return pts, details, warnings


def _result(rom, curve: Curve, values, direction, pts, details, warnings, wall, provenance, settings,
            credible_slope) -> SweepResult:
    sols = [p for p, _ in pts]
    slopes = np.array([s.slope for s in sols])
    n = rom.n
    lam = curve.lam
    amp_curve = [hb.tip_amplitude(rom, p.c) for p in curve.points]
    info = {"method": "hb", "stable": [bool(s.point.stable) for s in sols], "max_slope": slopes.tolist(),
            "credible": (slopes <= credible_slope).tolist(), "credible_slope": credible_slope,
            "max_floquet_modulus": [s.point.max_multiplier for s in sols], "how": [h for _, h in pts],
            "x0": [s.point.x0.tolist() for s in sols], "jump_details": details, "modes": n, "wall_time": wall,
            "harmonics": curve.H, "harmonics_per_point": [s.point.H for s in sols],
            "energy_ratio": [s.point.energy_ratio for s in sols], "energy_tol": settings.energy_tol,
            "folds": [{k: f[k] for k in ("at", "kind", "amplitude", "exact")} for f in curve.folds],
            "bifurcations": [{k: b[k] for k in ("at", "kind", "amplitude", "located", "exponent")}
                             for b in curve.bifurcations],
            "curve": {"values": lam.tolist(), "amplitude": [a for a, _ in amp_curve],
                      "mean": [m for _, m in amp_curve], "stable": curve.stable.tolist(),
                      "harmonics": [p.H for p in curve.points], "ended": curve.ended}}
    if np.any(slopes > credible_slope):
        bad = np.asarray(values)[: len(slopes)][slopes > credible_slope]
        warnings = list(warnings) + [
            f"{rom.name}: slopes reach {slopes.max():.2f} rad (> {credible_slope:g} rad) at {curve.parameter} = "
            f"{bad.min():g}..{bad.max():g}: outside the range where the cubic truncation of the ROM is credible"]
    prov = provenance or Provenance(case_name=str(rom.info.get("case", "")),
                                    case_hash=str(rom.info.get("case_hash", "")), model=rom.name)
    prov = Provenance(case_name=prov.case_name, case_hash=prov.case_hash, model=prov.model,
                      settings={**prov.settings, "parameter": curve.parameter, "modes": n, "method": "hb",
                                "harmonics": curve.H, "energy_tol": settings.energy_tol})
    vals = np.asarray(values, float)[: len(sols)]
    return SweepResult(parameter=curve.parameter, direction=direction, values=vals,
                       amplitude=np.array([s.amplitude for s in sols]), mean=np.array([s.mean for s in sols]),
                       fixed=float(curve.fixed), provenance=prov, jumps=tuple(d["at"] for d in details),
                       warnings=tuple(warnings), info=info)


def hb_sweeps(rom: PolyRom, parameter: str, fixed: float, lo: float, hi: float, points: int,
              directions=("up", "down"), *, settings: HbSettings | None = None,
              cont: ContinuationSettings | None = None, provenance: Provenance | None = None,
              credible_slope: float | None = None, progress: bool = False,
              desc: str | None = None) -> tuple[dict, Curve]:
    """Up and/or down sweeps over ``points`` equally spaced values of ``parameter`` in [lo, hi]
    from one traced HB curve (padded by half a step on each side).

    Returns ({direction: SweepResult}, Curve). Each SweepResult has the fields and ``info`` keys of
    :func:`gmm.sweep.sweep` (``jump_details`` with "reason" "fold" / "loss of stability") plus
    "method" = "hb", "harmonics", "energy_ratio", "folds", "bifurcations" and "curve" (the whole
    traced curve: values, amplitude, mean, stable), so either method can draw a response curve.
    """
    from validate.case import RomSettings

    settings = settings or HbSettings()
    credible_slope = RomSettings().credible_slope if credible_slope is None else credible_slope
    values = np.linspace(lo, hi, points)
    pad = 0.5 * (hi - lo) / max(points - 1, 1)
    with hb.single_threaded():
        t0 = time.perf_counter()
        lo_pad = lo - pad if parameter == "omega" or lo - pad > 0 else 0.5 * lo
        from tqdm.auto import tqdm

        bar = tqdm(total=points, desc=desc or f"{rom.name} {parameter} sweep {'/'.join(directions)} (HB)",
                   disable=not progress, leave=False, unit="pt")
        curve = trace(rom, parameter, fixed, lo_pad, hi + pad, grid=values, settings=settings, cont=cont,
                      progress=bar)
        bar.close()
        t_curve = time.perf_counter() - t0
        grid: dict = {}
        out = {}
        for d in directions:
            t1 = time.perf_counter()
            vals = values if d == "up" else values[::-1]
            pts, details, warns = sweep_from_curve(rom, curve, vals, d, grid, settings)
            if curve.ended not in ("left the range",):
                warns = list(warns) + [f"{rom.name}: HB continuation ended early ({curve.ended}) at "
                                       f"{parameter} = {curve.lam[-1]:g}" if curve.points else
                                       f"{rom.name}: HB continuation found no orbit at the start"]
            share = t_curve / len(directions)
            out[d] = _result(rom, curve, vals, d, pts, details, warns, share + time.perf_counter() - t1,
                             provenance, settings, credible_slope)
    return out, curve


def orbits_at(rom: PolyRom, parameter: str, fixed: float, lo: float, hi: float, points: int, value: float, *,
              settings: HbSettings | None = None, cont: ContinuationSettings | None = None) -> dict:
    """Every periodic orbit at ``parameter = value`` on the response curve traced over [lo, hi] as
    :func:`hb_sweeps` traces it (``points`` grid values, padded by half a step), each corrected by
    Newton at exactly ``value`` with its Hill stability: inside a hysteresis zone two stable orbits
    and the unstable one between them.

    Returns {"amplitude", "mean", "max_slope", "stable"}: lists over the orbits, by amplitude."""
    settings = settings or HbSettings()
    values = np.linspace(lo, hi, points)
    pad = 0.5 * (hi - lo) / max(points - 1, 1)
    lo_pad = lo - pad if parameter == "omega" or lo - pad > 0 else 0.5 * lo
    with hb.single_threaded():
        curve = trace(rom, parameter, fixed, lo_pad, hi + pad, grid=values, settings=settings, cont=cont)
        sols = sorted(solutions_at(rom, curve, value, settings), key=lambda s: s.amplitude)
    return {"amplitude": [float(s.amplitude) for s in sols], "mean": [float(s.mean) for s in sols],
            "max_slope": [float(s.slope) for s in sols], "stable": [bool(s.point.stable) for s in sols]}


def frequency_response(case, model: str, w0: float, omega_range: tuple[float, float], points: int = 100, *,
                       direction: str = "up", modes: int | None = None, terms: str = "both",
                       settings: HbSettings | None = None) -> SweepResult:
    """The frequency sweep of a case's ROM by harmonic balance: case, model, w0 and Omega range in,
    :class:`validate.results.SweepResult` out (``info["curve"]`` the whole curve with its unstable
    branches, ``info["folds"]`` the exact folds). ``direction`` "up" or "down"."""
    from .models import build_rom

    rom = build_rom(case, model, modes, terms)
    lo, hi = omega_range
    res, _ = hb_sweeps(rom, "omega", w0, lo, hi, points, (direction,), settings=settings,
                       credible_slope=getattr(getattr(case, "rom", None), "credible_slope", None))
    return res[direction]


def force_response(case, model: str, omega: float, w0_range: tuple[float, float], points: int = 50, *,
                   direction: str = "up", modes: int | None = None, terms: str = "both",
                   settings: HbSettings | None = None) -> SweepResult:
    """The force-response sweep (w0 at fixed Omega, Fig. 7) of a case's ROM by harmonic balance;
    see :func:`frequency_response`."""
    from .models import build_rom

    rom = build_rom(case, model, modes, terms)
    lo, hi = w0_range
    res, _ = hb_sweeps(rom, "w0", omega, lo, hi, points, (direction,), settings=settings,
                       credible_slope=getattr(getattr(case, "rom", None), "credible_slope", None))
    return res[direction]
