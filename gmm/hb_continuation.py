"""Response curves of the polynomial ROMs by harmonic balance: the ROM's balance equations
(:mod:`gmm.hb`) traced by the shared pseudo-arclength continuation of :mod:`validate.continuation`
(steps through folds, exact folds by a bordered solve, Neimark-Sacker / period-doubling detection,
the peak located on the curve), with the number of harmonics adapted along the curve by the energy
test, and the up and down sweeps of :mod:`gmm.sweep` read off the traced curve.

The unknowns x are the HB coefficients c (2H+1, n) flattened harmonic-major and the parameter lam
(Omega or w0); :class:`RomProblem` is the ROM's side of the continuation's problem protocol.

A sweep (what a slow experiment sees) follows one stable stretch of the curve until it ends at a
fold or a loss of stability, then jumps to the stable orbit at the next value (if several coexist,
the one the ROM settles on in time, by :func:`gmm.dynamics.settle_and_shoot`) -- the rules of
:mod:`gmm.sweep`, whose shooting results these reproduce (``tests/test_hb.py``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from tqdm.auto import tqdm

from validate import continuation as cn
from validate import fourier
from validate.case import RomSettings
from validate.continuation import ContinuationSettings, Curve
from validate.continuation import lam_of as _lam
from validate.continuation import omega_w0 as _ow
from validate.results import PeriodDoubling, Provenance, ResponseCurve, SweepResult

from . import hb
from .dynamics import scaled_norm, settle_and_shoot
from .hb import HbPoint, HbSettings
from .models import build_rom
from .rom import PolyRom

__all__ = ["ContinuationSettings", "Curve", "RomProblem", "trace", "response_curve", "hb_sweeps", "solutions_at",
           "start_by_homotopy", "switch_branch", "frequency_response", "force_response", "period_doubling"]


@dataclass
class _Evaluation:
    R: np.ndarray
    J: np.ndarray | None
    R_lam: np.ndarray | None
    hb: hb.Evaluation


class RomProblem:
    """A ROM's harmonic balance as a continuation problem in one parameter (the protocol of
    :class:`validate.continuation.Problem`); H is read off the length of x."""

    def __init__(self, rom: PolyRom, parameter: str, fixed: float, lam_scale: float,
                 settings: HbSettings | None = None, nu: int = 1):
        self.rom, self.parameter, self.fixed, self.lam_scale = rom, parameter, float(fixed), float(lam_scale)
        self.settings = settings or HbSettings()
        self.nu = int(nu)                          # harmonics of Omega / nu (gmm.hb.HbSystem)

    def _H(self, x) -> int:
        return (len(x) // self.rom.n - 1) // 2

    def _c(self, x) -> np.ndarray:
        return np.asarray(x, float).reshape(-1, self.rom.n)

    def evaluate(self, x, lam, jacobian: bool = True) -> _Evaluation:
        om, w0 = _ow(self.parameter, lam, self.fixed)
        ev = hb.system(self.rom, self._H(x), self.nu).evaluate(self._c(x), om, w0, jacobian=jacobian)
        if not jacobian:
            return _Evaluation(ev.R.ravel(), None, None, ev)
        R_lam = ev.R_omega if self.parameter == "omega" else ev.R_w0
        return _Evaluation(ev.R.ravel(), ev.J, R_lam.ravel(), ev)

    def newton(self, x, lam, max_it: int | None = None, tol: float | None = None):
        om, w0 = _ow(self.parameter, lam, self.fixed)
        s = self.settings if max_it is None else HbSettings(max_newton=max_it, tol=tol)
        c, ok, res, it = hb.newton(self.rom, self._c(x), om, w0, s, nu=self.nu)
        return c.ravel(), ok, res, it

    def make_point(self, x, lam, iterations: int = 0, residual: float = 0.0) -> HbPoint:
        om, w0 = _ow(self.parameter, lam, self.fixed)
        c = self._c(x).copy()
        return HbPoint(om, w0, c, True, residual, iterations, hb.energy_ratio(self.rom, c, om / self.nu), nu=self.nu)

    def vector(self, p: HbPoint) -> np.ndarray:
        return p.c.ravel()

    def assess(self, p: HbPoint, ev: _Evaluation | None = None) -> HbPoint:
        return hb.stability(self.rom, p, self.settings, None if ev is None else ev.hb)

    def amplitude(self, x) -> float:
        return hb.tip_amplitude(self.rom, self._c(x))[0]

    def adapt(self, p: HbPoint) -> int | None:
        """More harmonics where the energy test fails, one fewer where the top one carries nothing
        (the curve left the resonance); the fixed H of ``settings.harmonics`` is kept."""
        s, H = self.settings, p.H
        if s.harmonics:
            return None
        if p.energy_ratio > s.energy_tol and H < s.h_max:
            return self.rom.n * (2 * min(H + max(1, H // 4), s.h_max) + 1)
        if H > s.h_min and _energy_fraction(self.rom, p, H - 1) < 1e-3 * s.energy_tol:
            return self.rom.n * (2 * (H - 1) + 1)
        return None

    def resize(self, x, size: int) -> np.ndarray:
        return hb.resize(self._c(x), (size // self.rom.n - 1) // 2).ravel()

    def subharmonic(self, x) -> np.ndarray:
        return fourier.subharmonic(self._c(x), self.nu).ravel()


def _energy_fraction(rom, p: HbPoint, H: int) -> float:
    """:func:`gmm.hb.energy_ratio` of the point's orbit truncated to H harmonics."""
    return hb.energy_ratio(rom, hb.resize(p.c, H), p.omega / p.nu)


def start_by_homotopy(rom: PolyRom, omega: float, w0: float, settings: HbSettings | None = None,
                      cont: ContinuationSettings | None = None) -> HbPoint:
    """The orbit at (Omega, w0) reached by continuation in the base amplitude from w0 / 1000
    (where the linear orbit is a good start): for a start inside a resonance, where Newton from
    the linear orbit diverges. On a force-response curve with folds this is the orbit reached
    first from small amplitudes."""
    settings = settings or HbSettings()
    curve = trace(rom, "w0", omega, 1e-3 * w0, w0 * (1 + 1e-9), settings=settings, cont=cont,
                  lam_scale=w0, peaks=False)
    lam = curve.lam
    for i in range(len(lam) - 1):
        if (lam[i] - w0) * (lam[i + 1] - w0) <= 0:
            f = (w0 - lam[i]) / (lam[i + 1] - lam[i]) if lam[i + 1] != lam[i] else 0.0
            H = max(curve.points[i].H, curve.points[i + 1].H)
            c = (1 - f) * hb.resize(curve.points[i].c, H) + f * hb.resize(curve.points[i + 1].c, H)
            return hb.solve(rom, omega, w0, c, replace(settings, harmonics=settings.harmonics or 0))
    return HbPoint(omega, w0, hb.linear_coefficients(rom, omega, w0, settings.h_min), False, np.inf, 0)


def trace(rom: PolyRom, parameter: str, fixed: float, lam_start: float, lam_end: float, *,
          grid=None, c0=None, settings: HbSettings | None = None, cont: ContinuationSettings | None = None,
          lam_scale: float | None = None, progress=None, peaks: bool = True, nu: int = 1) -> Curve:
    """Trace the HB response curve from lam_start towards lam_end (either order) until lam
    leaves the interval between them, through folds (:func:`validate.continuation.trace`): the
    stability of every point, folds located exactly and inserted into the curve, other stability
    changes located and classified, and (``peaks``) the peaks located on the curve.

    Parameters
    ----------
    parameter : "omega" (w0 = ``fixed``) or "w0" (Omega = ``fixed``).
    grid : array_like, optional
        Parameter values (a sweep's) where the curve gets a point every time it passes them
        (``Curve.on_grid``).
    c0 : ndarray (2H+1, n), optional
        Start coefficients at lam_start (default the linear orbit, H by the energy test).
    progress : object with ``update(k)`` (a tqdm bar), optional
        Told of every grid point reached.
    nu : int
        2: a branch of period-doubled orbits (harmonics of Omega / 2), from ``c0`` on it.
    """
    settings = settings or HbSettings()
    lo, hi = min(lam_start, lam_end), max(lam_start, lam_end)
    problem = RomProblem(rom, parameter, fixed, lam_scale or (hi - lo), settings, nu)
    with hb.single_threaded():
        t0 = time.perf_counter()
        om, w0 = _ow(parameter, lam_start, fixed)
        p = hb.solve(rom, om, w0, c0, settings, nu=nu)
        if not p.converged and c0 is None:
            p = start_by_homotopy(rom, om, w0, settings, cont)
        if not p.converged:
            curve = Curve(parameter, fixed, ended="no orbit at the start")
            curve.wall_time = time.perf_counter() - t0
            return curve
        return cn.trace(problem, p.c.ravel(), lam_start, lam_end, grid=grid, cont=cont, progress=progress,
                        peaks=peaks, start_point=p)


def switch_branch(rom: PolyRom, curve: Curve, bifurcation: dict, settings: HbSettings | None = None,
                  cont: ContinuationSettings | None = None) -> HbPoint | None:
    """An orbit on the other branch through a branch point of the curve (a pitchfork, e.g. the
    coupled-mode branch of a symmetry-breaking bifurcation), to trace with ``trace(..., c0=...)``:
    :func:`validate.continuation.switch_branch`, along the null vector of J = dR/dc there (None
    where the corrector does not converge)."""
    p = curve.points[bifurcation["index"]]
    problem = RomProblem(rom, curve.parameter, curve.fixed, float(np.ptp(curve.lam)) or abs(_lam(curve.parameter, p)),
                         settings, p.nu)
    with hb.single_threaded():
        return cn.switch_branch(problem, p, cont)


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
    om, w0 = _ow(parameter, value, fixed)
    orbit, periods = settle_and_shoot(rom, om, w0, last.point.x0, first_shot=False)
    return min(stable, key=lambda s: scaled_norm(s.point.x0 - orbit.x, om)), periods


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
            "peaks": [{k: pk[k] for k in ("at", "amplitude", "exact")} for pk in curve.peaks],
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


def response_curve(rom: PolyRom, parameter: str, fixed: float, lam_range: tuple[float, float], *,
                   settings: HbSettings | None = None, cont: ContinuationSettings | None = None,
                   provenance: Provenance | None = None) -> ResponseCurve:
    """The ROM's response curve over ``lam_range`` by continuation (:func:`trace`) as the shared
    :class:`validate.results.ResponseCurve` (the FE's curves are the same type: one comparison)."""
    t0 = time.perf_counter()
    curve = trace(rom, parameter, fixed, *lam_range, settings=settings, cont=cont)
    return _curve_result(rom, curve, lam_range, provenance, t0)


def period_doubling(rom: PolyRom, parameter: str, fixed: float, lam_range: tuple[float, float], *,
                    settings: HbSettings | None = None, cont: ContinuationSettings | None = None,
                    provenance: Provenance | None = None) -> PeriodDoubling:
    """The ROM's Omega-periodic curve over ``lam_range`` traced on harmonics of Omega / 2, where a
    period doubling is a real crossing located exactly, and the period-2 branch born at each
    (:func:`validate.continuation.subharmonic_branches`), as the shared
    :class:`validate.results.PeriodDoubling`."""
    settings = settings or HbSettings()
    t0 = time.perf_counter()
    lo, hi = lam_range
    om, w0 = _ow(parameter, lo, fixed)
    with hb.single_threaded():
        p = hb.solve(rom, om, w0, None, settings)
        if not p.converged:
            p = start_by_homotopy(rom, om, w0, settings, cont)
    curve = trace(rom, parameter, fixed, lo, hi, c0=fourier.embed(p.c, 2), settings=settings, cont=cont, nu=2)
    problem = RomProblem(rom, parameter, fixed, hi - lo, settings, nu=2)
    with hb.single_threaded():
        branches = cn.subharmonic_branches(problem, curve, (lo, hi), cont)
    return PeriodDoubling(_curve_result(rom, curve, lam_range, provenance, t0),
                          tuple(_curve_result(rom, b, lam_range, provenance, t0) for b in branches))


def components(rom: PolyRom, c: np.ndarray, nu: int) -> dict[str, float]:
    """The response point's amplitudes at Omega / 2 ("half", for nu = 2) and at Omega ("one")
    of the orbit c (harmonics of Omega / nu), from its values over the orbit's period."""
    z = 2 * np.abs(np.fft.rfft(hb.tip_signal(rom, c))) / 512
    return {"one": float(z[nu])} | ({"half": float(z[1])} if nu == 2 else {})


def _curve_result(rom: PolyRom, curve: Curve, lam_range, provenance: Provenance | None, t0: float) -> ResponseCurve:
    """A traced curve as the shared :class:`validate.results.ResponseCurve`."""
    parameter, fixed = curve.parameter, curve.fixed
    lo, hi = lam_range
    pts = curve.points
    amps = [hb.tip_amplitude(rom, p.c) for p in pts]
    prov = provenance or Provenance(case_name=str(rom.info.get("case", "")),
                                    case_hash=str(rom.info.get("case_hash", "")), model=rom.name)
    prov = Provenance(case_name=prov.case_name, case_hash=prov.case_hash, model=prov.model,
                      settings={**prov.settings, "parameter": parameter, "fixed": float(fixed),
                                "range": [float(lo), float(hi)], "modes": rom.n, "method": "hb"})
    nu = pts[0].nu if pts else 1
    info = {} if nu == 1 else {"nu": nu, "components": {k: [components(rom, p.c, nu)[k] for p in pts]
                                                        for k in ("half", "one")}}
    pk = curve.peak
    amplitude = np.array([a for a, _ in amps])
    return ResponseCurve(
        parameter=parameter, fixed=float(fixed), values=curve.lam, amplitude=amplitude,
        mean=np.array([m for _, m in amps]), stable=curve.stable if pts else np.zeros(0, bool), provenance=prov,
        max_multiplier=np.array([p.max_multiplier for p in pts]),
        max_slope=np.array([hb.max_slope(rom, p.c) for p in pts]), harmonics=np.array([p.H for p in pts], int),
        sensitivity=cn.sensitivity(curve, amplitude),
        folds=tuple({"at": float(f["at"]), "amplitude": float(f["amplitude"]), "kind": "fold", "exact": bool(f["exact"])}
                    for f in curve.folds),
        bifurcations=tuple({"at": float(b["at"]), "amplitude": float(b["amplitude"]),
                            "kind": b["kind"].replace("-", "_").replace(" ", "_"), "located": bool(b["located"])}
                           for b in curve.bifurcations),
        peak=None if pk is None else {"at": float(pk["at"]), "amplitude": float(pk["amplitude"]), "exact": bool(pk["exact"])},
        ended=curve.ended, wall_time=time.perf_counter() - t0, info=info,
        messages=() if curve.ended in ("left the range", cn.BACK_ON_PERIOD_ONE)
        else (f"{rom.name}: the HB curve ended early ({curve.ended})",))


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
    settings = settings or HbSettings()
    credible_slope = RomSettings().credible_slope if credible_slope is None else credible_slope
    values = np.linspace(lo, hi, points)
    pad = 0.5 * (hi - lo) / max(points - 1, 1)
    with hb.single_threaded():
        t0 = time.perf_counter()
        lo_pad = lo - pad if parameter == "omega" or lo - pad > 0 else 0.5 * lo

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


def frequency_response(case, model: str, w0: float, omega_range: tuple[float, float], points: int = 100, *,
                       direction: str = "up", modes: int | None = None, terms: str = "both",
                       settings: HbSettings | None = None) -> SweepResult:
    """The frequency sweep of a case's ROM by harmonic balance: case, model, w0 and Omega range in,
    :class:`validate.results.SweepResult` out (``info["curve"]`` the whole curve with its unstable
    branches, ``info["folds"]`` the exact folds). ``direction`` "up" or "down"."""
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
    rom = build_rom(case, model, modes, terms)
    lo, hi = w0_range
    res, _ = hb_sweeps(rom, "w0", omega, lo, hi, points, (direction,), settings=settings,
                       credible_slope=getattr(getattr(case, "rom", None), "credible_slope", None))
    return res[direction]


def sweep_peak(s) -> tuple[float, float]:
    """(Omega, amplitude) of the largest amplitude of a sweep: on the stable branches of its traced
    harmonic-balance curve when it has one (the continuation's step control resolves the peak),
    else on the sweep grid; (nan, nan) without a point."""
    curve = s.info.get("curve")
    if curve is not None and len(curve["values"]):
        amp = np.where(np.asarray(curve["stable"], bool), np.asarray(curve["amplitude"], float), np.nan)
        om = np.asarray(curve["values"], float)
    else:
        amp, om = np.asarray(s.amplitude, float), np.asarray(s.values, float)
    if not np.isfinite(amp).any():
        return float("nan"), float("nan")
    k = int(np.nanargmax(amp))
    return float(om[k]), float(amp[k])
