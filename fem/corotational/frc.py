"""FE response curves: the corotational model's harmonic balance (:mod:`.hb`) traced by the shared
pseudo-arclength continuation (:mod:`validate.continuation`), the ROMs' continuation too.

Every branch, its stability (Hill's exponents at every point), its folds located exactly and its
peak located on the curve -- in seconds, where a time-domain FE response curve takes hours of
transients and still needs a settling judge at every point.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from validate import continuation as cn
from validate.continuation import ContinuationSettings, Curve, omega_w0
from validate.fourier import at_phase, basis, harmonic_amplitudes, resize, subharmonic
from validate.results import PeriodDoubling, Provenance, ResponseCurve, ResponseResult

from .. import FemSolveError

from ..mesh import resolve_settings
from .mesh import prolong
from .hb import (FeHbPoint, FeHbSystem, energy_ratio, hill_exponents, max_slope, newton, tip_amplitude,
                 tip_coefficients)
from .model import CorotationalModel, build_corotational

#: a point counts as unstable when an exponent's growth over one period exceeds this (the
#: ROMs' margin on |mu| - 1, :attr:`gmm.hb.HbSettings.stability_margin`)
STABILITY_MARGIN = 1e-9
#: a converged orbit's largest residual force relative to the base load's (converged points sit
#: near 1e-6: the round-off of the stiff axial terms)
RESIDUAL_TOL = 1e-4
#: the FE's continuation: where the energy test raises H the last point is solved again on it; the
#: corrector's tolerance 1e-8 (the amplitude to ~1e-8; one Newton iteration fewer than 1e-9 often);
#: a fold located to a tangent component of 1e-6 (its Omega to ~1e-12, above the tangent's noise)
CONTINUATION = ContinuationSettings(resolve_on_resize=True, tol=1e-8, fold_tol=1e-6)


@dataclass(frozen=True)
class FeHbSettings:
    """Harmonics of the FE balance: a fixed H (``harmonics``), or 0 to adapt H along the curve by
    the ROMs' energy test (:class:`gmm.hb.HbSettings`): raised where the two highest harmonics
    carry more than ``energy_tol`` of the orbit's energy, lowered where the top one carries less
    than 1e-3 of that. ``samples`` the AFT samples per period (0: :func:`.hb.n_samples`);
    ``audit`` measures the truncation's uncertainty along the curve (:func:`harmonic_audit`),
    ``mesh_audit`` (a factor of elements, 0: none) the mesh's (:func:`mesh_audit`).

    ``energy_tol`` 1e-10 keeps the harmonic audit of the T-beam's curves below 1e-5 (above its
    resonance the 3rd and 6th harmonics are near modes 2 and 3, and a truncation below them bends
    the curve into a spurious fold before the top harmonics hold the ROMs' 1e-7; tests/test_fe_hb.py).
    """

    harmonics: int = 0
    h_min: int = 3
    h_max: int = 30
    energy_tol: float = 1e-10
    samples: int = 0
    audit: bool = True
    mesh_audit: int = 0


class FeProblem:
    """The corotational model's harmonic balance as a continuation problem (the protocol of
    :class:`validate.continuation.Problem`); H is read off the length of x."""

    def __init__(self, model: CorotationalModel, parameter: str, fixed: float, lam_scale: float,
                 settings: FeHbSettings | None = None, nu: int = 1):
        self.model, self.parameter, self.fixed, self.lam_scale = model, parameter, float(fixed), float(lam_scale)
        self.settings = settings or FeHbSettings()
        self.nu = int(nu)                          # harmonics of Omega / nu (.hb.FeHbSystem)
        self._systems: dict[int, FeHbSystem] = {}

    def system(self, H: int) -> FeHbSystem:
        s = self._systems.get(H)
        if s is None:
            s = self._systems[H] = FeHbSystem(self.model, H, self.settings.samples or None, nu=self.nu)
        return s

    def subharmonic(self, x) -> np.ndarray:
        return subharmonic(self._system_of(x).coefficients(x), self.nu).ravel()

    def _system_of(self, x) -> FeHbSystem:
        return self.system((len(x) // self.model.mesh.n - 1) // 2)

    def evaluate(self, x, lam, jacobian: bool = True):
        om, w0 = omega_w0(self.parameter, lam, self.fixed)
        ev = self._system_of(x).evaluate(x, om, w0, jacobian=jacobian)
        if jacobian:
            ev.R_lam = ev.R_omega if self.parameter == "omega" else ev.R_w0
        return ev

    def newton(self, x, lam, max_it: int | None = None, tol: float | None = None):
        om, w0 = omega_w0(self.parameter, lam, self.fixed)
        x, ok, res, it, _ = newton(self._system_of(x), x, om, w0, tol=tol or 1e-10, max_iter=max_it or 25)
        return x, ok, res, it

    def make_point(self, x, lam, iterations: int = 0, residual: float = 0.0) -> FeHbPoint:
        om, w0 = omega_w0(self.parameter, lam, self.fixed)
        return FeHbPoint(om, w0, self._system_of(x).coefficients(x).copy(), True, residual, iterations, nu=self.nu)

    def vector(self, p: FeHbPoint) -> np.ndarray:
        return self.system(p.H).unknowns(p.c)

    def assess(self, p: FeHbPoint, ev=None) -> FeHbPoint:
        system = self.system(p.H)
        solver = getattr(ev, "solve_J", None)
        if solver is None and getattr(ev, "factor", None) is not None:
            solver = cn.BorderedInverse(ev.factor, len(ev.R))
        if solver is None:
            J = ev.J if ev is not None and ev.J is not None else system.evaluate(self.vector(p), p.omega, p.w0).J
            solver = cn.Factor(J)
        lam = hill_exponents(system, p.omega, solver)
        p.exponents = lam
        T = 2 * np.pi * self.nu / p.omega
        p.stable = bool(np.max(lam.real) * T < STABILITY_MARGIN) if len(lam) else True
        return p

    def amplitude(self, x) -> float:
        return tip_amplitude(self.model, self._system_of(x).coefficients(x))[0]

    def accepts(self, ev) -> bool:
        """The residual within :data:`RESIDUAL_TOL` of the base load, w0 Omega^2 max|M T| (a step
        small in the metric can leave a force in the stiff axial directions)."""
        return bool(np.max(np.abs(ev.R)) <= RESIDUAL_TOL * ev.load_scale)

    def adapt(self, p: FeHbPoint) -> int | None:
        s, H = self.settings, p.H
        if s.harmonics:
            return None
        system = self.system(H)
        n = self.model.mesh.n
        wb = p.omega / self.nu                         # the basis' frequency
        if energy_ratio(system, p.c, wb) > s.energy_tol and H < s.h_max:
            return n * (2 * min(H + 1, s.h_max) + 1)
        if H > s.h_min and energy_ratio(system, resize(p.c, H - 1), wb) < 1e-3 * s.energy_tol:
            return n * (2 * (H - 1) + 1)
        return None

    def resize(self, x, size: int) -> np.ndarray:
        n = self.model.mesh.n
        c = self._system_of(x).coefficients(x)
        return self.system((size // n - 1) // 2).unknowns(c)


def solve_orbit(problem: FeProblem, omega: float, w0: float, cont: ContinuationSettings | None = None):
    """The orbit at (Omega, w0): Newton from the linear orbit, or, where that fails (inside a
    resonance), the end of a continuation in w0 from the largest of :data:`HOMOTOPY_STARTS` x w0
    where Newton from the linear orbit converges (the orbit reached first from small amplitudes);
    its H raised until the energy test passes (as :func:`gmm.hb.solve` does). Returns
    (x, converged)."""
    s = problem.settings
    H = s.harmonics or s.h_min
    system = problem.system(H)
    x, ok, _, _, _ = newton(system, system.linear(omega, w0), omega, w0)
    if not ok:
        x, ok = _by_homotopy(problem, omega, w0, H, cont)
    while ok and not s.harmonics:
        system = problem._system_of(x)
        c = system.coefficients(x)
        if system.H >= s.h_max or energy_ratio(system, c, omega) <= s.energy_tol:
            break
        H = min(system.H + max(1, system.H // 4), s.h_max)
        system = problem.system(H)
        x, ok, _, _, _ = newton(system, system.unknowns(c), omega, w0)
        if not ok:
            x, ok = _by_homotopy(problem, omega, w0, H, cont)
    return x, ok


class _Homotopy(FeProblem):
    """A continuation in w0 towards one orbit: its points need no stability."""

    def assess(self, p: FeHbPoint, ev=None) -> FeHbPoint:
        return p


#: the fractions of w0 tried, in turn, as the homotopy's start (Newton from the linear orbit): the
#: largest that converges leaves the shortest continuation
HOMOTOPY_STARTS = (1e-1, 1e-2, 1e-3)


def _by_homotopy(problem: FeProblem, omega: float, w0: float, H: int, cont):
    system = problem.system(H)
    prob = _Homotopy(problem.model, "w0", omega, w0, problem.settings)
    for f in HOMOTOPY_STARTS:
        lo = f * w0
        x0, ok, _, _, _ = newton(system, system.linear(omega, lo), omega, lo)
        if ok:
            break
    if not ok:
        return x0, False
    curve = cn.trace(prob, x0, lo, w0 * (1 + 1e-9), cont=cont or CONTINUATION, peaks=False)
    lam = curve.lam
    for i in range(len(lam) - 1):
        if (lam[i] - w0) * (lam[i + 1] - w0) <= 0:
            f = (w0 - lam[i]) / (lam[i + 1] - lam[i]) if lam[i + 1] != lam[i] else 0.0
            Hs = max(curve.points[i].H, curve.points[i + 1].H)
            c = (1 - f) * resize(curve.points[i].c, Hs) + f * resize(curve.points[i + 1].c, Hs)
            system = problem.system(Hs)
            x, ok, _, _, _ = newton(system, system.unknowns(c), omega, w0)
            return x, ok
    return x0, False


def _kind(kind: str) -> str:
    return kind.replace("-", "_").replace(" ", "_")


def response_curve(model: CorotationalModel, parameter: str, fixed: float, lam_range: tuple[float, float], *,
                   settings: FeHbSettings | None = None, cont: ContinuationSettings | None = None,
                   progress=None) -> ResponseCurve:
    """The FE response curve by continuation over ``lam_range`` (traced from its first end).

    ``parameter`` "omega" (a frequency-response curve at w0 = ``fixed``) or "w0" (a force-response
    curve at Omega = ``fixed``). A point where the continuation cannot go on ends the curve with a
    message naming Omega, w0 and the residual there; the points traced are kept.
    """
    t0 = time.perf_counter()
    settings = settings or FeHbSettings()
    cont = cont or CONTINUATION
    lo, hi = lam_range
    problem = FeProblem(model, parameter, fixed, abs(hi - lo), settings)
    om, w0 = omega_w0(parameter, lo, fixed)
    x0, ok = solve_orbit(problem, om, w0, cont)
    messages = []
    if not ok:
        curve = Curve(parameter, fixed, ended="no orbit at the start")
        messages.append(_no_start(om, w0))
    else:
        curve = cn.trace(problem, x0, lo, hi, cont=cont, progress=progress)
        messages += _ended(problem, curve)
    return _result(problem, curve, lam_range, settings, t0, messages)


def period_doubling(model: CorotationalModel, parameter: str, fixed: float, lam_range: tuple[float, float], *,
                    settings: FeHbSettings | None = None, cont: ContinuationSettings | None = None) -> PeriodDoubling:
    """The FE's Omega-periodic curve over ``lam_range`` traced on harmonics of Omega / 2 (H from
    ``2 h_min``), where a period doubling is a real Hill exponent through 0 located exactly (on
    harmonics of Omega it would sit on the edge of Hill's strip), and the period-2 branch born at
    each (:func:`validate.continuation.subharmonic_branches`): the shared
    :class:`validate.results.PeriodDoubling`."""
    t0 = time.perf_counter()
    settings = settings or FeHbSettings()
    settings = replace(settings, h_min=2 * settings.h_min, harmonics=2 * settings.harmonics)
    cont = cont or CONTINUATION
    lo, hi = lam_range
    problem = FeProblem(model, parameter, fixed, abs(hi - lo), settings, nu=2)
    om, w0 = omega_w0(parameter, lo, fixed)
    x0, ok = solve_orbit(problem, om, w0, cont)
    if not ok:
        curve = Curve(parameter, fixed, ended="no orbit at the start")
        return PeriodDoubling(_result(problem, curve, lam_range, settings, t0, [_no_start(om, w0)]))
    curve = cn.trace(problem, x0, lo, hi, cont=cont)
    branches = cn.subharmonic_branches(problem, curve, (lo, hi), cont)
    return PeriodDoubling(_result(problem, curve, lam_range, settings, t0, _ended(problem, curve)),
                          tuple(_result(problem, b, lam_range, settings, t0, _ended(problem, b)) for b in branches))


def _no_start(om: float, w0: float) -> str:
    return (f"no FE harmonic-balance orbit at Omega = {om:.6g} rad/s, w0 = {w0:.6g} m: Newton from the "
            "linear orbit and the continuation in w0 from w0/1000 failed")


def _ended(problem: FeProblem, curve: Curve) -> list[str]:
    """Why a traced curve ended before its range did, naming the residual at its last point."""
    if curve.ended in ("left the range", cn.BACK_ON_PERIOD_ONE) or not curve.points:
        return []
    p = curve.points[-1]
    res = float(np.max(np.abs(problem.evaluate(problem.vector(p), cn.lam_of(curve.parameter, p), False).R)))
    return [f"the FE curve ends at Omega = {p.omega:.6g} rad/s, w0 = {p.w0:.6g} m ({curve.ended}; "
            f"largest residual force {res:.2e} N there); the points traced up to it are kept"]


def _result(problem: FeProblem, curve: Curve, lam_range, settings: FeHbSettings, t0: float,
            messages: list[str]) -> ResponseCurve:
    """A traced FE curve as the shared :class:`validate.results.ResponseCurve`, with the harmonic
    audit (``settings.audit``), every orbit's start state and multipliers, and the whole orbits at
    the peak and the folds in ``info``; on the Omega / 2 basis also the response point's
    amplitude at Omega / 2 and Omega of every orbit (``info["components"]``)."""
    model, parameter, fixed = problem.model, curve.parameter, curve.fixed
    lo, hi = lam_range
    pts = curve.points
    amps = [tip_amplitude(model, p.c) for p in pts]
    audit = harmonic_audit(problem, curve, [a for a, _ in amps]) if settings.audit else None
    meshed = mesh_audit(problem, curve, [a for a, _ in amps], settings.mesh_audit) if settings.mesh_audit else None
    mu = [float(np.max(np.abs(p.multipliers))) if p.multipliers is not None and len(p.multipliers) else np.nan
          for p in pts]
    pk = curve.peak
    case = model.case
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model="fem-corotational-hb",
                      settings={"parameter": parameter, "fixed": float(fixed), "range": [float(lo), float(hi)],
                                "element": "corotational", "elements_per_beam": list(model.counts),
                                "axial_stiffness_factor": model.settings.axial_stiffness_factor,
                                "harmonics": settings.harmonics, "energy_tol": settings.energy_tol,
                                "samples": settings.samples})
    return ResponseCurve(
        parameter=parameter, fixed=float(fixed), values=curve.lam, amplitude=np.array([a for a, _ in amps]),
        mean=np.array([m for _, m in amps]), stable=curve.stable if pts else np.zeros(0, bool), provenance=prov,
        max_multiplier=np.array(mu), max_slope=np.array([max_slope(model, p.c) for p in pts]),
        harmonics=np.array([p.H for p in pts], int),
        sensitivity=cn.sensitivity(curve, [a for a, _ in amps]),
        folds=tuple({"at": float(f["at"]), "amplitude": float(f["amplitude"]), "kind": "fold", "exact": bool(f["exact"])}
                    for f in curve.folds),
        bifurcations=tuple({"at": float(b["at"]), "amplitude": float(b["amplitude"]), "kind": _kind(b["kind"]),
                            "located": bool(b["located"])} for b in curve.bifurcations),
        peak=None if pk is None else {"at": float(pk["at"]), "amplitude": float(pk["amplitude"]),
                                      "exact": bool(pk["exact"])},
        ended=curve.ended, wall_time=time.perf_counter() - t0, messages=tuple(messages),
        info={"coordinates": int(model.mesh.n), "model": model.info(),
              # each orbit's state at the phase 0 of the base motion (a start for the time domain)
              # and its largest Floquet multipliers
              "states": [np.concatenate(_state(p)).tolist() for p in pts],
              "multipliers": [_largest(p.multipliers) for p in pts],
              # the whole orbits at the peak, at the folds and at the points traced just before them
              # (for their harmonic-convergence tables)
              "orbits": {"peak": None if pk is None else _orbit(pk["point"]),
                         "folds": [_orbit(pts[f["index"]]) for f in curve.folds],
                         "next_to_folds": [_orbit(pts[f["index"] - 1]) for f in curve.folds]},
              "harmonic_audit": audit, "mesh_audit": meshed, **_components(model, pts)})


def _components(model: CorotationalModel, pts) -> dict:
    """On the Omega / 2 basis: {"nu": 2, "components": the response point's amplitudes at Omega / 2
    ("half") and at Omega ("one") per orbit}; nothing on the Omega basis."""
    if not pts or pts[0].nu == 1:
        return {}
    amp = [harmonic_amplitudes(tip_coefficients(model, p.c)) for p in pts]
    return {"nu": pts[0].nu, "components": {"half": [float(a[1]) for a in amp], "one": [float(a[2]) for a in amp]}}


#: the harmonic audit: every AUDIT_EVERY-th point solved again with AUDIT_EXTRA more harmonics
AUDIT_EVERY, AUDIT_EXTRA = 4, 3
#: the mesh audit: every MESH_AUDIT_EVERY-th point solved again on MESH_AUDIT_FACTOR times the
#: elements (the run layer's curves; the full study of 2x and 4x is validate.fe_hb.mesh_study)
MESH_AUDIT_EVERY, MESH_AUDIT_FACTOR = 8, 2


def _audit(problem: FeProblem, curve: cn.Curve, amplitudes, every: int, solve) -> dict:
    """Every ``every``-th point of the curve (and the last) solved again on a refined
    discretization, ``solve(point)`` -> its amplitude there (None where it fails): {"points",
    "every", "max_change": the largest relative change of the amplitude where the curve is well
    posed (|d ln A / d ln lam| along the tangent, :func:`validate.continuation.sensitivity`, up to
    :data:`validate.continuation.MAX_SENSITIVITY`), "at"; "steep": {"points", "max_shift": the
    largest change divided by dA/dlam there (the parameter shift it amounts to), "at"}; "failed":
    the points whose refined solve did not converge, [{"omega", "w0", "H"}] -- unaudited, never
    counted as unchanged}."""
    pts = curve.points
    lam = curve.lam
    slope = cn.sensitivity(curve, amplitudes)
    worst, at, n, failed = 0.0, None, 0, []
    steep = {"points": 0, "max_shift": 0.0, "at": None}
    for i in sorted(set(range(0, len(pts), every)) | {len(pts) - 1} if pts else set()):
        p = pts[i]
        a = solve(p)
        where = {"omega": p.omega, "w0": p.w0, "H": p.H}
        if a is None:
            failed.append(where)
            continue
        change = abs(a / amplitudes[i] - 1)
        if slope[i] > cn.MAX_SENSITIVITY:
            steep["points"] += 1
            shift = change * lam[i] / slope[i]
            if shift >= steep["max_shift"]:
                steep["max_shift"], steep["at"] = shift, where
            continue
        n += 1
        if change >= worst:
            worst, at = change, where
    return {"points": n, "every": every, "max_change": worst, "at": at, "steep": steep, "failed": failed}


def harmonic_audit(problem: FeProblem, curve: cn.Curve, amplitudes) -> dict:
    """The truncation's own uncertainty along the curve (:func:`_audit`): every
    :data:`AUDIT_EVERY`-th point solved again at the same parameter with :data:`AUDIT_EXTRA`
    harmonics more (one Newton update from the padded orbit, :func:`audit_orbit`)."""

    def solve(p):
        system = problem.system(p.H + AUDIT_EXTRA)
        x, ok = audit_orbit(system, system.unknowns(p.c), p)
        return tip_amplitude(problem.model, system.coefficients(x))[0] if ok else None

    return {**_audit(problem, curve, amplitudes, AUDIT_EVERY, solve), "extra_harmonics": AUDIT_EXTRA}


def mesh_audit(problem: FeProblem, curve: cn.Curve, amplitudes, factor: int) -> dict:
    """The mesh's uncertainty along the curve (:func:`_audit`): every :data:`MESH_AUDIT_EVERY`-th
    point solved again at the same parameter and H on ``factor`` times the elements of every beam,
    by Newton from the orbit carried onto the refined mesh sample by sample (:func:`.mesh.prolong`)."""
    model = problem.model
    case = model.case
    fine = build_corotational(case, resolve_settings(case, {"elements_per_beam": [factor * n for n in model.counts]},
                                                     base=model.settings))
    fine_problem = FeProblem(fine, problem.parameter, problem.fixed, problem.lam_scale, problem.settings, problem.nu)

    def solve(p):
        system = fine_problem.system(p.H)
        c = system.P @ prolong(model.mesh, fine.mesh, problem.system(p.H).E @ p.c)
        x, ok = audit_orbit(system, system.unknowns(c), p)
        return tip_amplitude(fine, system.coefficients(x))[0] if ok else None

    return {**_audit(problem, curve, amplitudes, MESH_AUDIT_EVERY, solve), "factor": int(factor),
            "elements_per_beam": [factor * n for n in model.counts]}


#: the largest first Newton update (relative to |x|) taken as the audit's orbit as it is: the error
#: left is of the update's square (quadratic convergence), well below the changes the audit reports
AUDIT_ONE_STEP = 1e-4


def audit_orbit(system: FeHbSystem, x: np.ndarray, p: FeHbPoint) -> tuple[np.ndarray, bool]:
    """(x, converged) of the orbit p at its parameter on ``system`` (more harmonics, or a finer
    mesh) from x (p's orbit padded or prolonged onto it): x and one Newton update where that update
    is below :data:`AUDIT_ONE_STEP` of |x|, Newton to convergence otherwise."""
    ev = system.evaluate(x, p.omega, p.w0)
    try:
        dx = cn.Factor(ev.J).solve(-ev.R)
    except RuntimeError:
        return x, False
    if np.all(np.isfinite(dx)) and np.linalg.norm(dx) <= AUDIT_ONE_STEP * np.linalg.norm(x):
        return x + dx, True
    x, ok, *_ = newton(system, x, p.omega, p.w0)
    return x, ok


def _state(p: FeHbPoint) -> tuple[np.ndarray, np.ndarray]:
    """(q, dq/dt) of the orbit at t = 0 (tau = 0, ws = w0)."""
    q, dq = at_phase(p.c, 0.0)
    return q, p.omega / p.nu * dq


def _orbit(p: FeHbPoint) -> dict:
    return {"omega": p.omega, "w0": p.w0, "c": p.c.tolist()}


def _largest(mu, k: int = 6) -> list:
    """The k largest multipliers by modulus as [re, im] pairs."""
    if mu is None or not len(mu):
        return []
    mu = np.asarray(mu)[np.argsort(-np.abs(mu))][:k]
    return [[float(m.real), float(m.imag)] for m in mu]


def case_model(case, overrides: dict | None = None) -> CorotationalModel:
    """The case's corotational model (``[fem]`` with ``overrides``; the element is corotational
    whatever the case's ``[fem] element``: the balance is this model's)."""
    return build_corotational(case, resolve_settings(case, {**(overrides or {}), "element": "corotational"}))


@dataclass
class FeOrbit:
    """One FE orbit by harmonic balance: the response point's amplitude and mean, its harmonics
    (amplitude per harmonic, m), the Floquet multipliers, the residual (relative to the base
    load), H and the wall time."""

    omega: float
    w0: float
    converged: bool
    amplitude: float
    mean: float
    harmonics: np.ndarray
    multipliers: np.ndarray
    stable: bool | None
    residual: float
    H: int
    wall_time: float
    c: np.ndarray = field(repr=False)


def orbit(model: CorotationalModel, omega: float, w0: float, settings: FeHbSettings | None = None) -> FeOrbit:
    """The FE orbit at (Omega, w0) (:func:`solve_orbit`) with its stability."""
    t0 = time.perf_counter()
    settings = settings or FeHbSettings()
    problem = FeProblem(model, "omega", w0, 1.0, settings)
    x, ok = solve_orbit(problem, omega, w0)
    system = problem._system_of(x)
    c = system.coefficients(x)
    ev = system.evaluate(x, omega, w0, jacobian=False)
    res = float(np.max(np.abs(ev.R)) / ev.load_scale)
    p = problem.make_point(x, omega)
    if ok:
        problem.assess(p)
    amp, mean = tip_amplitude(model, c)
    return FeOrbit(omega=float(omega), w0=float(w0), converged=bool(ok), amplitude=amp, mean=mean,
                   harmonics=harmonic_amplitudes(tip_coefficients(model, c)), stable=p.stable if ok else None,
                   multipliers=p.multipliers if ok else np.zeros(0, complex), residual=res, H=system.H,
                   wall_time=time.perf_counter() - t0, c=c)


#: the response of :func:`orbit_response`: whole periods of the orbit, samples per period
ORBIT_PERIODS, ORBIT_SAMPLES = 2, 256


def orbit_response(case, omega: float, w0: float, overrides: dict | None = None) -> ResponseResult:
    """The FE steady state at (Omega, w0) as the shared :class:`validate.results.ResponseResult`:
    the corotational orbit by harmonic balance (:func:`orbit`), exact in time, with its Floquet
    multipliers; the response point ("tip", "tip_vel") over :data:`ORBIT_PERIODS` periods.

    ``ended`` is "converged" for a stable orbit, "unstable" for one that no transient settles
    on (the attracting response is on another branch there).

    Raises
    ------
    fem.FemSolveError
        If Newton finds no orbit (its residual named).
    """
    model = case_model(case, overrides)
    o = orbit(model, omega, w0)
    if not o.converged:
        raise FemSolveError(f"no FE orbit by harmonic balance at Omega = {omega:g} rad/s, w0 = {w0:g}: "
                            f"Newton stopped at residual {o.residual:.2e} of the load")
    T = 2 * np.pi / omega
    E, E1 = basis(o.H, ORBIT_SAMPLES)[:2]
    y = tip_coefficients(model, o.c)
    t = np.arange(ORBIT_PERIODS * ORBIT_SAMPLES + 1) * (T / ORBIT_SAMPLES)
    tip = np.append(np.tile(E @ y, ORBIT_PERIODS), E[0] @ y)
    vel = np.append(np.tile(E1 @ y, ORBIT_PERIODS), E1[0] @ y) * omega
    mu = float(np.max(np.abs(o.multipliers))) if len(o.multipliers) else float("nan")
    warnings = () if o.stable else (f"the FE orbit is unstable (largest |mu| = {mu:.6g}): no transient settles "
                                    "on it",)
    prov = Provenance(case_name=case.name, case_hash=case.hash(), model="fem-corotational-hb",
                      settings={"omega": float(omega), "w0": float(w0), "element": "corotational",
                                "elements_per_beam": list(model.counts),
                                "axial_stiffness_factor": model.settings.axial_stiffness_factor,
                                "harmonics": int(o.H), "start": "linear orbit (harmonic balance)"})
    h = harmonic_amplitudes(y)
    return ResponseResult(
        omega=float(omega), w0=float(w0), t=t, channels={"tip": tip, "tip_vel": vel}, amplitude=o.amplitude,
        mean=o.mean, change=0.0, periods=ORBIT_PERIODS, ended="converged" if o.stable else "unstable",
        provenance=prov, harmonics={k: float(h[k]) if k < len(h) else 0.0 for k in range(4)},
        wall_time=o.wall_time, sim_time=0.0, warnings=warnings,
        info={"method": "hb", "H": int(o.H), "stable": bool(o.stable), "max_multiplier": mu,
              "residual": o.residual, "max_slope": max_slope(model, o.c),
              "elements_per_beam": model.info()["elements_per_beam"]})


def harmonic_table(model: CorotationalModel, orbit_dict: dict, harmonics) -> list[dict]:
    """The orbit ``{"omega", "w0", "c"}`` (one of a curve's ``info["orbits"]``) solved again by Newton
    at each H of ``harmonics`` from its own coefficients: [{"H", "converged", "amplitude", "mean",
    "energy_ratio", "residual"}]."""
    c0 = np.asarray(orbit_dict["c"], float)
    om, w0 = orbit_dict["omega"], orbit_dict["w0"]
    rows = []
    for H in harmonics:
        system = FeHbSystem(model, int(H))
        x, ok, res, it, _ = newton(system, system.unknowns(c0), om, w0)
        c = system.coefficients(x)
        a, m = tip_amplitude(model, c)
        rows.append({"H": int(H), "converged": bool(ok), "amplitude": a, "mean": m,
                     "energy_ratio": energy_ratio(system, c, om), "residual": res, "iterations": it})
    return rows
