"""Pseudo-arclength continuation of periodic orbits R(x; lam) = 0, shared by the ROM's
(:mod:`gmm.hb_continuation`) and the FE's (:mod:`fem.corotational.frc`) harmonic balance.

A :class:`Problem` supplies R, dR/dx (dense or scipy sparse) and dR/dlam, and turns solutions into
the model's points (with their Floquet stability). This module traces the curve through folds:

- a step predicts z = (x, lam) by the cubic Hermite extrapolation through the last two points and
  their unit tangents tau, and corrects by Newton on R = 0, tau . W^2 (z - z_pred) = 0 (metric W:
  x relative to |x|, lam relative to ``lam_scale``). The cubic matters near a lightly damped
  resonance, where Newton's quadratic constant is ~1/damping: each order the predictor loses costs
  an iteration. The step grows after quick corrections and shrinks after slow ones or when the
  tangent turns by more than ``max_turn``;
- folds (sign changes of tau's lam-component) are that component's root by regula falsi (Illinois)
  on the chord between the bracketing points, each trial corrected onto the curve: R and J only, as
  the minimally extended system (Govaerts, SIAM 2000) needs R's second derivative along the null
  vector, which finite differences of an FE Jacobian (axial stiffness ~1e8 N/m) cannot resolve;
- other stability changes (Neimark-Sacker, period doubling, branch point): regula falsi on the
  largest real part of the Floquet exponents along the bracketing chord;
- the peak (the largest ``Problem.amplitude``): the root of dA/ds on the chord next to each local
  maximum of the traced points, a solution of R = 0, not a grid maximum.

A curve may pass a grid of parameter values (a sweep's), stepping between them at fixed parameter
where the branch is gently sloped, and a problem may resize its unknowns on the way
(:meth:`Problem.adapt`: the ROM's number of harmonics).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spl


@dataclass(frozen=True)
class ContinuationSettings:
    """Step control of the continuation (distances in the metric of :func:`weights`).

    ds, ds_min, ds_max : first, smallest and largest step; max_points : points per curve.
    max_turn : largest angle (rad) between consecutive tangents; a larger turn halves the step (a
        fine polyline at folds: every crossing of a sweep value is seen).
    max_corrector, tol : Newton iterations per corrector and its tolerance (metric).
    natural_error : largest distance of a fixed-parameter Newton result from its tangent predictor
        (farther, it may be on a coexisting branch near a fold: redone by arclength).
    peak_tol : the peak's trials stop moving by less than this fraction of the neighbours' distance.
    resolve_on_resize : solve the last point again on a bigger basis before redoing the step.
    fold_tol : a fold is located where the tangent's lam-component, or its bracket (a fraction of
        the chord; below an FE tangent's noise regula falsi only bisects), is below this: its lam
        is then off by ~fold_tol^2.
    """

    ds: float = 0.02
    ds_min: float = 1e-6
    ds_max: float = 0.12
    max_turn: float = 0.25
    max_corrector: int = 8
    natural_error: float = 0.02
    max_points: int = 3000
    peak_tol: float = 1e-5
    resolve_on_resize: bool = False
    tol: float = 1e-9
    fold_tol: float = 1e-11


class Problem(Protocol):
    """What the continuation needs of a model's balance equations.

    ``parameter`` is "omega" or "w0", ``fixed`` the other one, ``lam_scale`` the parameter's metric
    unit. Points are the model's own objects, with ``omega``, ``w0``, ``stable`` and ``exponents``
    (Floquet exponents, complex; None before :meth:`assess`).
    """

    parameter: str
    fixed: float
    lam_scale: float

    def evaluate(self, x, lam, jacobian: bool = True) -> Any:
        """An object with R (m,) and, with ``jacobian``, J (m, m), R_lam (m,)."""

    def newton(self, x, lam, max_it: int | None = None, tol: float | None = None):
        """(x, converged, residual, iterations) of Newton at fixed lam."""

    def make_point(self, x, lam, iterations: int = 0, residual: float = 0.0):
        """The model's point at (x, lam), without its stability."""

    def vector(self, point) -> np.ndarray:
        """x of a point."""

    def assess(self, point, ev=None):
        """Fill in the point's stability (``ev`` the evaluation at it, if at hand); returns it."""

    def amplitude(self, x) -> float:
        """The response measure whose largest value is the curve's peak."""

    def adapt(self, point) -> int | None:
        """A new size (harmonics) for the unknowns at this point, or None to keep them."""

    def resize(self, x, size: int) -> np.ndarray:
        """x brought to ``size`` (the problem's sizes are those :meth:`adapt` returns)."""

    # optional: accepts(ev) -> bool, is the residual of a converged step small enough; nu and
    # subharmonic(x), x's part at harmonics of Omega / nu that are not multiples of nu


@dataclass
class Curve:
    """A traced response curve: points in the order traced, the lam-component of the unit tangent
    at each, whether each sits on a grid value (``on_grid``), folds and other bifurcations (each a
    dict with "at", "kind" and the index of the curve point inserted there), the peaks (local
    maxima of the amplitude located on the curve, each {"at", "amplitude", "index"}), and why the
    trace ``ended``."""

    parameter: str
    fixed: float
    points: list = field(default_factory=list)
    tangent_lam: list = field(default_factory=list)
    amplitude_slope: list = field(default_factory=list)
    on_grid: list = field(default_factory=list)
    folds: list = field(default_factory=list)
    bifurcations: list = field(default_factory=list)
    peaks: list = field(default_factory=list)
    ended: str = ""
    wall_time: float = 0.0

    @property
    def lam(self) -> np.ndarray:
        return np.array([lam_of(self.parameter, p) for p in self.points])

    @property
    def stable(self) -> np.ndarray:
        return np.array([bool(p.stable) for p in self.points])

    @property
    def H(self) -> int:
        return max(p.H for p in self.points)

    @property
    def peak(self) -> dict | None:
        """The highest of :attr:`peaks`."""
        return max(self.peaks, key=lambda p: p["amplitude"]) if self.peaks else None


def lam_of(parameter: str, p) -> float:
    return p.omega if parameter == "omega" else p.w0


def omega_w0(parameter: str, lam: float, fixed: float) -> tuple[float, float]:
    """(Omega, w0) of the parameter value lam."""
    return (lam, fixed) if parameter == "omega" else (fixed, lam)


#: a sparse Jacobian without a block plan is numbered banded: factored in its order, pivoting in the band
SPARSE_LU = {"permc_spec": "NATURAL", "diag_pivot_thresh": 0.1}


class Factor:
    """LU factors of a dense or sparse square matrix, ``solve(b)``; a matrix with a ``block_plan``
    (the FE balance's node tree, and its :func:`bordered` matrix) is factored by that plan."""

    def __init__(self, A):
        plan, self._dense = getattr(A, "block_plan", None), None
        if plan is not None:
            self._lu = plan.factor(A)
        elif sp.issparse(A):
            self._lu = spl.splu(A if A.format == "csc" else sp.csc_matrix(A), **SPARSE_LU)
        else:
            self._dense = sla.lu_factor(A, check_finite=False)

    def solve(self, b) -> np.ndarray:
        b = np.asarray(b, float)
        return self._lu.solve(b) if self._dense is None else sla.lu_solve(self._dense, b, check_finite=False)


def border_layout(indices: np.ndarray, indptr: np.ndarray):
    """Where the entries of a CSC pattern (indices, indptr) go in its bordered matrix: (place of
    J's entries, place of the border row's, indices, indptr) of :func:`bordered`'s layout. A
    problem whose Jacobian keeps one pattern attaches this as ``J.border_layout`` once."""
    m = len(indptr) - 1
    nnz = int(indptr[-1])
    counts = np.diff(indptr) + 1
    new_ptr = np.concatenate([[0], np.cumsum(counts)])
    row_at = new_ptr[1:] - 1                                    # each column's last entry
    keep = np.ones(nnz + m, dtype=bool)
    keep[row_at] = False
    idx = np.empty(nnz + m, dtype=np.int32)
    idx[keep] = indices
    idx[row_at] = m
    indices_b = np.concatenate([idx, np.arange(m + 1, dtype=np.int32)])
    indptr_b = np.append(new_ptr, nnz + m + m + 1).astype(np.int32)
    return np.nonzero(keep)[0], row_at, indices_b, indptr_b


def bordered(J, col, row, corner: float = 0.0):
    """[[J, col], [row^T, corner]] (dense, or sparse CSC as J: row as each column's last entry,
    col as a dense last column; its ``block_plan``'s bordered matrix for a J with one)."""
    m = J.shape[0]
    if getattr(J, "block_plan", None) is not None:
        return J.block_plan.bordered(J, col, row, corner)
    if sp.issparse(J):
        layout = getattr(J, "border_layout", None)
        if layout is None:
            J = sp.csc_matrix(J)
            J.sort_indices()
            layout = border_layout(J.indices, J.indptr)
        at_J, at_row, indices, indptr = layout
        data = np.empty(len(indices))
        data[at_J] = J.data
        data[at_row] = row
        data[len(at_J) + m:-1] = col
        data[-1] = corner
        B = sp.csc_matrix((data, indices, indptr), shape=(m + 1, m + 1))
        B.has_canonical_format = True          # the layout's rows are sorted: SuperLU need not check
        return B
    A = np.empty((m + 1, m + 1))
    A[:m, :m] = J
    A[:m, m] = col
    A[m, :m] = row
    A[m, m] = corner
    return A


def newton_error(step: float, prev: float) -> float:
    """Error left after a Newton update of size ``step`` that followed one of size ``prev``,
    assuming quadratic convergence (e_k+1 = C e_k^2, C from the two steps): step^3 / prev^2.
    Stopping on it saves the last, confirming iteration."""
    if not np.isfinite(prev) or prev <= 0 or step >= 0.5 * prev:
        return np.inf
    return step**3 / prev**2


def weights(problem: Problem, x) -> np.ndarray:
    """The metric: x relative to |x|, lam relative to the problem's scale."""
    wx = 1.0 / max(float(np.linalg.norm(x)), 1e-300)
    return np.concatenate([np.full(len(x), wx), [1.0 / problem.lam_scale]])


class BorderedInverse:
    """Solves J x = r with the factors of B = [[J, b], [c^T, d]]: with B [x1; y1] = [r; 0] and
    B [x2; y2] = [0; 1], J (x1 - (y1 / y2) x2) = r (y2 = 0 only where J is singular), so the
    tangent's factorization serves the point's stability; ``xy2`` = B^-1 [0; 1] if already known."""

    def __init__(self, F: Factor, m: int, xy2: np.ndarray | None = None):
        self.F, self.m = F, m
        self._xy2 = F.solve(np.concatenate([np.zeros(m), [1.0]])) if xy2 is None else xy2

    def solve(self, r) -> np.ndarray:
        xy1 = self.F.solve(np.append(np.asarray(r, float), 0.0))
        return xy1[:self.m] - (xy1[self.m] / self._xy2[self.m]) * self._xy2[:self.m]


def tangent(ev, tau_prev, W) -> np.ndarray:
    """Unit tangent (metric W) at the evaluated point, oriented along tau_prev, with the corrector's
    factorization of the same bordered matrix where it kept one (``ev.factor``); the factorization
    is kept on ``ev.solve_J`` (:class:`BorderedInverse`) for the point's stability."""
    m = len(ev.R)
    try:
        F = getattr(ev, "factor", None) or Factor(bordered(ev.J, ev.R_lam, tau_prev[:m] * W[:m] ** 2,
                                                           tau_prev[m] * W[m] ** 2))
        t = F.solve(np.concatenate([np.zeros(m), [1.0]]))
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        t = None
    if t is None or not np.all(np.isfinite(t)):
        raise np.linalg.LinAlgError("singular bordered Jacobian")
    ev.solve_J = BorderedInverse(F, m, t)
    return t / np.linalg.norm(t * W)


def turn(t_new, tau, W) -> float:
    """Angle between two tangents in the metric."""
    return float(np.arccos(np.clip(np.dot(t_new * W, tau * W) / np.linalg.norm(t_new * W)
                                   / np.linalg.norm(tau * W), -1.0, 1.0)))


def correct(problem: Problem, z_pred, tau, W, max_it: int, tol: float = 1e-9):
    """Newton on R = 0 with the arclength condition through z_pred; (z, ev, iterations) or None.

    Converged when the update (metric W) is below ``tol``; then one more update with the bordered
    matrix at that point (the tangent system of :func:`tangent`, its factorization kept as
    ``ev.factor``), and the problem must accept the residual there (:meth:`Problem.accepts`, if it
    has one: a step small in the metric can leave a large force in a stiff direction)."""
    z = z_pred.copy()
    m = z.size - 1
    tw = tau * W * W
    prev = np.inf
    accepts = getattr(problem, "accepts", None)
    ev = problem.evaluate(z[:-1], z[-1])
    for it in range(1, max_it + 1):
        try:
            F = Factor(bordered(ev.J, ev.R_lam, tw[:m], tw[m]))
            dz = F.solve(-np.concatenate([ev.R, [np.dot(tw, z - z_pred)]]))
        except (np.linalg.LinAlgError, RuntimeError, ValueError):
            return None
        if not np.all(np.isfinite(dz)):
            return None
        z = z + dz
        step = float(np.linalg.norm(dz * W))
        converged = min(step, newton_error(step, prev)) < tol
        prev = step
        ev = problem.evaluate(z[:-1], z[-1])
        if converged and step < 1e-3 * tol:
            if accepts is None or accepts(ev):
                ev.factor = F
                return z, ev, it
        elif converged:
            # the confirming update with this point's own bordered matrix (the tangent's)
            try:
                F = Factor(bordered(ev.J, ev.R_lam, tw[:m], tw[m]))
                dz = F.solve(-np.concatenate([ev.R, [np.dot(tw, z - z_pred)]]))
            except (np.linalg.LinAlgError, RuntimeError, ValueError):
                return None
            z = z + dz
            fin = problem.evaluate(z[:-1], z[-1], jacobian=False)
            if accepts is None or accepts(fin):
                ev.factor = F                 # J one update of ~tol^2 away from z
                return z, ev, it
            ev = problem.evaluate(z[:-1], z[-1])
    return None


def hermite(z_prev, tau_prev, z, tau, W):
    """(a, b) of the cubic z(s) = z + s tau + s^2 a + s^3 b through the point before (z_prev with
    its tangent tau_prev, a metric distance h back) and z with its unit tangent tau: the Hermite
    extrapolation of the curve in its arclength s; None without a point before of the same size."""
    if z_prev is None or tau_prev is None or len(z_prev) != len(z) or len(tau_prev) != len(z):
        return None
    h = float(np.linalg.norm((z - z_prev) * W))
    if h <= 0:
        return None
    A = (z_prev - z + h * tau) / h**2                        # a - b h
    B = (tau - tau_prev / np.linalg.norm(tau_prev * W)) / h  # 2 a - 3 b h
    return 3 * A - B, (2 * A - B) / h


def arclength_step(problem: Problem, z, tau, W, ds: float, cont: ContinuationSettings, cubic=None):
    """One pseudo-arclength step, halved until the corrector converges and the tangent turns by
    at most ``max_turn``: ((z, ev, iterations), new tangent) or (None, None). The predictor is
    z + ds tau + ds^2 a + ds^3 b with ``cubic`` = (a, b) (:func:`hermite`; the tangent's if None)."""
    while ds >= cont.ds_min:
        zp = z + ds * tau if cubic is None else z + ds * tau + ds**2 * cubic[0] + ds**3 * cubic[1]
        out = correct(problem, zp, tau, W, cont.max_corrector, cont.tol)
        if out is not None:
            try:
                t_new = tangent(out[1], tau, W)
            except np.linalg.LinAlgError:
                t_new = None
            if t_new is not None and (turn(t_new, tau, W) <= cont.max_turn or ds <= 4 * cont.ds_min):
                return out, t_new
        ds *= 0.5
    return None, None


def natural_step(problem: Problem, z, tau, W, v: float, cont: ContinuationSettings):
    """Step to the parameter value v along the tangent and correct at fixed parameter (the cheap
    step between grid values); (z, ev, iterations) or None when the predicted step is longer than
    ``ds_max`` in the metric (near a fold) or Newton lands far from the predictor."""
    if tau[-1] == 0:
        return None
    dv = v - z[-1]
    if abs(dv * W[-1]) / max(abs(tau[-1] * W[-1]), 1e-300) > cont.ds_max:
        return None
    zp = z + tau * (dv / tau[-1])
    x, ok, _, it = problem.newton(zp[:-1], v, max_it=cont.max_corrector, tol=1e-10)
    if not ok or np.linalg.norm((x - zp[:-1]) * W[:-1]) > cont.natural_error:
        return None
    return np.concatenate([x, [v]]), problem.evaluate(x, v), it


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
    return float(ahead.min() if sign > 0 else ahead.max()) if len(ahead) else None


#: the largest |d ln A / d ln lam| where amplitudes at equal parameter are compared: a shift d lam of
#: the curve (a period error, a truncation's or a mesh's shift of a resonance) moves them by that
#: times d lam / lam; steeper (the bent sides of a peak, near a fold), the shift is the measure
MAX_SENSITIVITY = 100.0


def log_slope(lam, amplitude) -> np.ndarray:
    """|d ln A / d ln lam| at the traced points of a curve (central differences between neighbours;
    inf where lam turns between them)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.abs(np.gradient(np.log(np.asarray(amplitude, float)), np.log(np.asarray(lam, float))))
    return np.where(np.isfinite(g), g, np.inf)


def regula_falsi(trial, fa: float, fb: float, converged, max_it: int):
    """The root in s of a function with values fa at s = 0 and fb at s = 1 of opposite signs, by
    regula falsi with the Illinois modification (halving the retained end's value when the same
    end moves twice keeps the convergence superlinear).

    ``trial(s)`` returns (f(s), *payload) or None (which ends the search); ``converged(f, moved,
    width)`` gets f at the new trial, how far s moved from the last one and the bracket's width.
    Returns (the last successful trial or None, converged, trials)."""
    sa, sb, side, s_prev, best = 0.0, 1.0, 0, np.inf, None
    for it in range(1, max_it + 1):
        s = (sa * fb - sb * fa) / (fb - fa)
        hit = trial(s)
        if hit is None:
            return best, False, it
        best, f = hit, hit[0]
        if converged(f, abs(s - s_prev), abs(sb - sa)):
            return best, True, it
        s_prev = s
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
    return best, False, max_it


def chord_trials(problem: Problem, za, zb, tol: float = 1e-12):
    """``trial(s)``: the curve point corrected (to ``tol``) from the chord point za + s (zb - za) moved by the
    offset of the nearest trial so far from its own chord point (the curve's sagitta, which varies
    smoothly along the chord), with its tangent there: (z, ev, tangent, iterations) or None."""
    chord = zb - za
    W = weights(problem, za[:-1])
    tau = chord / np.linalg.norm(chord * W)
    offsets = {0.0: np.zeros_like(za), 1.0: np.zeros_like(za)}

    def trial(s):
        near = min(offsets, key=lambda v: abs(v - s))
        out = correct(problem, za + s * chord + offsets[near], tau, W, 12, tol=tol)
        if out is None:
            return None
        try:
            t = tangent(out[1], tau, W)
        except np.linalg.LinAlgError:
            return None
        offsets[s] = out[0] - (za + s * chord)
        return out[0], out[1], t, out[2]

    return trial


def locate_fold(problem: Problem, za, zb, *, tol: float = 1e-11, max_it: int = 40, ends=None):
    """The fold (turning point of lam) between curve points za and zb whose tangents' lam-components
    differ in sign: that component's root along the chord (trials by :func:`chord_trials`). Returns
    (z, ev, t, converged, evaluations): z the last trial, a curve point even when not converged, t its
    tangent (None if only an end was evaluated); ``ends``: known lam-components at za, zb (not corrected again)."""
    on_chord = chord_trials(problem, za, zb)

    def at(s):
        hit = on_chord(s)
        return None if hit is None else (float(hit[2][-1]), hit[0], hit[1], hit[2])

    if ends is not None and ends[0] * ends[1] < 0:
        a, b = (float(ends[0]), za, None, None), (float(ends[1]), zb, None, None)
    else:
        a, b = at(0.0), at(1.0)
    if a is None or b is None or a[0] * b[0] > 0:
        hit = a or b
        return (*hit[1:], False, 2) if hit else (za, None, None, False, 2)
    hit, ok, it = regula_falsi(at, a[0], b[0], lambda f, moved, width: abs(f) < tol or width < tol, max_it)
    hit = hit or min(a, b, key=lambda h: abs(h[0]))
    return (*hit[1:], ok, it)


def _on_one_basis(problem: Problem, pa, pb) -> list[np.ndarray]:
    """z = (x, lam) of the points pa and pb, x brought to the larger of their sizes."""
    size = max(len(problem.vector(pa)), len(problem.vector(pb)))
    return [np.concatenate([problem.resize(problem.vector(p), size), [lam_of(problem.parameter, p)]]) for p in (pa, pb)]


def critical_exponent(p) -> complex:
    return complex(p.exponents[int(np.argmax(np.real(p.exponents)))])


def classify(p_unstable) -> str:
    """Kind of the stability change next to the point ``p_unstable``, from the exponent that crossed:
    "period-doubling" (Im lambda = Omega/2: a multiplier through -1), "neimark-sacker" (a complex
    pair), or "branch point" (a real exponent, i.e. a multiplier through +1, without a fold)."""
    lam = critical_exponent(p_unstable)
    half = 0.5 * p_unstable.omega / getattr(p_unstable, "nu", 1)     # the edge of the basis' strip
    if abs(abs(lam.imag) - half) < 1e-6 * half:
        return "period-doubling"
    if abs(lam.imag) > 1e-8 * p_unstable.omega:
        return "neimark-sacker"
    return "branch point"


def locate_crossing(problem: Problem, pa, pb, it_max: int = 12):
    """Where max Re(lambda) crosses 0 between curve points pa and pb (regula falsi along the chord,
    each trial point corrected onto the curve). Returns the point there, or None."""
    za, zb = _on_one_basis(problem, pa, pb)
    chord = zb - za
    W = weights(problem, za[:-1])
    tau = chord / np.linalg.norm(chord * W)

    def trial(s):
        out = correct(problem, za + s * chord, tau, W, 8)
        if out is None:
            return None
        z, ev, it = out
        p = problem.assess(problem.make_point(z[:-1], z[-1], it), ev)
        return float(np.max(np.real(p.exponents))), p

    hit, _, _ = regula_falsi(trial, float(np.max(np.real(pa.exponents))), float(np.max(np.real(pb.exponents))),
                             lambda f, moved, width: abs(f) * 2 * np.pi / pa.omega < 1e-10, it_max)
    return None if hit is None else hit[1]


def locate_peaks(problem: Problem, curve: Curve, cont: ContinuationSettings | None = None) -> list[dict]:
    """The local maxima of the amplitude along the traced curve, each located on the curve itself
    (module docstring); fills ``curve.peaks`` (the located points are not inserted into
    ``curve.points``: {"at", "amplitude", "point", "index" of the nearest curve point, "exact"})."""
    cont = cont or ContinuationSettings()
    A = np.array([problem.amplitude(problem.vector(p)) for p in curve.points])
    out = []
    for i in range(1, len(A) - 1):               # a maximum at an end of the traced range is not a vertex
        if A[i] > A[i - 1] and A[i] >= A[i + 1]:
            out.append(_peak_near(problem, curve, A, i, cont))
    curve.peaks = out
    return out


def _peak_near(problem: Problem, curve: Curve, A, i: int, cont: ContinuationSettings) -> dict:
    """The vertex next to the sampled maximum i: the root of dA/ds (:func:`amplitude_slope`, along
    each trial's own tangent) by :func:`regula_falsi` over :func:`chord_trials` between i and the
    neighbour whose stored slope has the other sign. The sampled point i itself ("exact": False)
    where no neighbour does, or the search fails."""
    pts = curve.points
    size = len(problem.vector(pts[i]))
    g = curve.amplitude_slope
    ends = (i, i + 1) if g[i] > 0 > g[i + 1] else (i - 1, i) if g[i - 1] > 0 >= g[i] else None
    sampled = {"at": lam_of(problem.parameter, pts[i]), "amplitude": float(A[i]), "point": pts[i], "index": i,
               "exact": False}
    if ends is None:
        return sampled
    za, zb = (np.concatenate([problem.resize(problem.vector(pts[k]), size), [lam_of(problem.parameter, pts[k])]])
              for k in ends)
    on_chord = chord_trials(problem, za, zb, cont.tol)

    def trial(s):
        hit = on_chord(s)
        if hit is None:
            return None
        p = problem.make_point(hit[0][:-1], hit[0][-1], hit[3])
        return amplitude_slope(problem, p, hit[2]), p, hit[1]

    hit, ok, _ = regula_falsi(trial, g[ends[0]], g[ends[1]], lambda f, moved, width: moved < cont.peak_tol, 30)
    amp = problem.amplitude(problem.vector(hit[1])) if ok else -np.inf
    if amp < A[i]:
        return sampled
    p = problem.assess(hit[1], hit[2])
    return {"at": float(lam_of(problem.parameter, p)), "amplitude": float(amp), "point": p, "index": i, "exact": True}


def trace(problem: Problem, x0, lam_start: float, lam_end: float, *, grid=None, cont: ContinuationSettings | None = None,
          progress=None, peaks: bool = True, start_point=None, stop=None) -> Curve:
    """Trace the curve from the solution x0 at lam_start towards lam_end (either order) through
    folds until lam leaves the interval between them: every point's stability, folds located and
    inserted, other stability changes located and classified, and (``peaks``) the peaks.

    Parameters
    ----------
    x0 : the converged solution at lam_start (its point ``start_point`` if at hand).
    grid : array_like, optional
        Parameter values (a sweep's) that get a point every time the curve passes them: it steps
        between them at fixed parameter while the branch is gently sloped, by pseudo-arclength
        elsewhere (a grid value passed by an arclength step gets its point by Newton from the
        chord). Those points are flagged in ``Curve.on_grid``.
    progress : a tqdm bar (``update(k)``), optional: told of every grid point reached (every point
        without a grid).
    stop : callable, optional: ``stop(x)`` of every new point; a reason (str) ends the trace before
        it, as ``Curve.ended`` (a period-2 branch back at the period-1 branch).
    """
    cont = cont or ContinuationSettings()
    t_start = time.perf_counter()
    grid = None if grid is None else np.sort(np.asarray(grid, float))
    lo, hi = min(lam_start, lam_end), max(lam_start, lam_end)
    direction = 1.0 if lam_end >= lam_start else -1.0
    curve = Curve(problem.parameter, problem.fixed)
    x0 = np.asarray(x0, float)
    z = np.concatenate([x0, [lam_start]])
    W = weights(problem, x0)
    ev = problem.evaluate(x0, lam_start)
    try:
        dxdl = Factor(ev.J).solve(-ev.R_lam)
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        curve.ended = "singular Jacobian at the start"
        return curve
    tau = np.concatenate([dxdl, [1.0]]) * direction
    tau /= np.linalg.norm(tau * W)
    p = start_point if start_point is not None else problem.make_point(x0, lam_start)
    problem.assess(p, ev)
    _append(curve, p, tau, grid is not None and np.any(np.abs(grid - lam_start) <= 1e-12 * abs(lam_start)), problem)
    ds = cont.ds
    z_prev = tau_prev = None
    while len(curve.points) < cont.max_points:
        W = weights(problem, z[:-1])
        tau = tau / np.linalg.norm(tau * W)          # unit length in the metric of this point
        v = _next_grid(grid, z[-1], np.sign(tau[-1]))
        out = None if v is None else natural_step(problem, z, tau, W, v, cont)
        natural = False
        if out is not None:
            try:
                t_new = tangent(out[1], tau, W)
                natural = turn(t_new, tau, W) <= cont.max_turn
            except np.linalg.LinAlgError:
                natural = False
        if not natural:
            out, t_new = arclength_step(problem, z, tau, W, ds, cont, cubic=hermite(z_prev, tau_prev, z, tau, W))
            if out is None:
                curve.ended = "step too small"
                break
        z_new, ev, it = out
        step = float(np.linalg.norm((z_new - z) * W))
        pn = problem.make_point(z_new[:-1], z_new[-1], it)
        size = problem.adapt(pn)
        if size is not None and size > len(z) - 1:
            # a bigger basis needed here: redo the step from the last point, solved on it (where
            # the basis was too small the last point is off the better curve already)
            x_last = problem.resize(problem.vector(curve.points[-1]), size)
            tau = np.concatenate([problem.resize(tau[:-1], size), [tau[-1]]])
            if cont.resolve_on_resize:
                x_new, ok, _, _ = problem.newton(x_last, z[-1])
                if ok:
                    x_last = x_new
                    ev_last = problem.evaluate(x_last, z[-1])
                    try:
                        tau = tangent(ev_last, tau, weights(problem, x_last))
                    except np.linalg.LinAlgError:
                        pass
            z = np.concatenate([x_last, [z[-1]]])
            continue
        if size is not None and size < len(z) - 1:
            # the basis can shrink here; the last point and its tangent too: the grid points
            # between them are interpolated along the chord z -> z_new
            pn = problem.make_point(problem.resize(z_new[:-1], size), z_new[-1], it)
            z_new = np.concatenate([problem.vector(pn), [z_new[-1]]])
            ev = problem.evaluate(z_new[:-1], z_new[-1])
            t_new = np.concatenate([problem.resize(t_new[:-1], size), [t_new[-1]]])
            z = np.concatenate([problem.resize(z[:-1], size), [z[-1]]])
            tau = np.concatenate([problem.resize(tau[:-1], size), [tau[-1]]])
            W = weights(problem, z[:-1])
        if not natural:
            for v in _grid_between(grid, z[-1], z_new[-1]):
                f = (v - z[-1]) / (z_new[-1] - z[-1])
                zg = z + f * (z_new - z)
                x, ok, res, itg = problem.newton(zg[:-1], v)
                if not ok:
                    continue
                pg = problem.make_point(x, v, itg, res)
                evg = problem.evaluate(x, v)
                try:
                    tg = tangent(evg, tau, W)
                except np.linalg.LinAlgError:
                    continue
                problem.assess(pg, evg)
                _accept(problem, curve, pg, tg, True, cont.fold_tol)
                if progress is not None:
                    progress.update(1)
        why = None if stop is None else stop(z_new[:-1])
        if why:
            curve.ended = why
            break
        problem.assess(pn, ev)
        _accept(problem, curve, pn, t_new, natural, cont.fold_tol)
        if progress is not None and (natural or grid is None):
            progress.update(1)
        z_prev, tau_prev = z, tau
        tau = t_new
        z = z_new
        ds = min((step if natural else ds) * (2.0 if it <= 2 else 1.3 if it <= 3 else 0.6), cont.ds_max)
        if not lo <= z[-1] <= hi:
            curve.ended = "left the range"
            break
    else:
        curve.ended = "max_points"
    if peaks:
        locate_peaks(problem, curve, cont)
    curve.wall_time = time.perf_counter() - t_start
    return curve


def _append(curve: Curve, p, tau, on_grid: bool, problem: Problem | None = None):
    curve.points.append(p)
    curve.tangent_lam.append(float(tau[-1]))
    curve.on_grid.append(bool(on_grid))
    curve.amplitude_slope.append(np.nan if problem is None or len(tau) < 2 else amplitude_slope(problem, p, tau))


#: the step (metric) of the central difference of the amplitude along the tangent
SLOPE_STEP = 1e-5


def amplitude_slope(problem: Problem, p, tau) -> float:
    """dA/ds: the derivative of ``problem.amplitude`` at the point p along the tangent tau as
    given (a unit tangent in the metric), by a central difference: the same s as tau's own
    lam-component dlam/ds, so their ratio is dA/dlam (:func:`sensitivity`)."""
    x = problem.vector(p)
    h = SLOPE_STEP
    return float((problem.amplitude(x + h * tau[:-1]) - problem.amplitude(x - h * tau[:-1])) / (2 * h))


def sensitivity(curve: Curve, amplitudes) -> np.ndarray:
    """|d ln A / d ln lam| = |lam| / A |dA/ds| / |dlam/ds| at every traced point along its own tangent
    (dlam/ds its lam-component, dA/ds by :func:`amplitude_slope`): inf at a fold and at a point
    inserted without a tangent, zero at a peak, exact beside a fold (where the slope grows as the
    inverse square root of the distance, which neighbour differences miss)."""
    lam = curve.lam
    t = np.abs(np.asarray(curve.tangent_lam, float))
    dA = np.abs(np.asarray(curve.amplitude_slope, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.abs(lam) / np.asarray(amplitudes, float) * dA / t
    return np.where(np.isnan(g), np.inf, g)


def _accept(problem: Problem, curve: Curve, pn, t_new, on_grid: bool, fold_tol: float = 1e-11):
    """Append a point, after locating the fold or stability change between it and the last."""
    prev = curve.points[-1]
    if t_new[-1] * curve.tangent_lam[-1] < 0:
        _add_fold(problem, curve, prev, pn, (curve.tangent_lam[-1], float(t_new[-1])), fold_tol)
    elif bool(prev.stable) != bool(pn.stable) and prev.exponents is not None and pn.exponents is not None:
        _add_bifurcation(problem, curve, prev, pn)
    _append(curve, pn, t_new, on_grid, problem)


def _add_fold(problem: Problem, curve: Curve, pa, pb, ends=None, tol: float = 1e-11):
    """Locate the fold between pa and pb (:func:`locate_fold`) and insert it; where that does not
    converge, the last trial (a curve point between them) stands in, flagged not exact."""
    za, zb = _on_one_basis(problem, pa, pb)
    same = len(problem.vector(pa)) == len(problem.vector(pb))    # both on one basis' curve: not corrected again
    z, ev, t, ok, it = locate_fold(problem, za, zb, tol=tol, ends=ends if same else None)
    pf = problem.assess(problem.make_point(z[:-1], z[-1], it), ev)
    # the fold's tangent (for its amplitude slope), its lam-component 0 at the fold
    t = np.zeros(1) if t is None else np.concatenate([t[:-1], [0.0]])
    _append(curve, pf, t, False, problem)
    curve.folds.append({"at": float(z[-1]), "kind": "fold", "index": len(curve.points) - 1,
                        "amplitude": problem.amplitude(problem.vector(pf)), "exact": bool(ok), "iterations": it})


def _add_bifurcation(problem: Problem, curve: Curve, pa, pb):
    un = pb if pa.stable else pa
    kind = classify(un)
    pc = locate_crossing(problem, pa, pb)
    located = pc is not None
    if located and kind == "branch point" and is_period_doubling(problem, pc):
        kind = "period-doubling"
    if located:
        _append(curve, pc, np.array([curve.tangent_lam[-1]]), False)
    else:                                    # not located: marked at pb, the first point past it
        pc = pb
    crit = critical_exponent(un)
    curve.bifurcations.append({"at": float(lam_of(problem.parameter, pc)), "kind": kind,
                               "index": len(curve.points) - (1 if located else 0),
                               "amplitude": problem.amplitude(problem.vector(pc)), "located": located,
                               "exponent": [float(crit.real), float(crit.imag)]})


def null_vector(problem: Problem, point, iterations: int = 3) -> np.ndarray:
    """The unit direction phi in which J = dR/dx is singular at a branch point: inverse iteration
    J phi_k+1 = phi_k from a fixed start (quick: J's smallest eigenvalue is ~0 at a crossing)."""
    x = problem.vector(point)
    F = Factor(problem.evaluate(x, lam_of(problem.parameter, point)).J)
    phi = np.random.default_rng(0).standard_normal(len(x))
    for _ in range(iterations):
        phi = F.solve(phi)
        phi /= np.linalg.norm(phi)
    return phi


#: on the Omega / nu basis a crossing is a period doubling when its null vector lies in the
#: subharmonic rows (more than this share of its norm) at an orbit whose own share is below
#: PERIOD_ONE_SHARE: an Omega-periodic orbit's subharmonic rows are round-off grown along the null
#: vector at the located crossing, a period-2 orbit's are of the order of its Omega rows
SUBHARMONIC_SHARE, PERIOD_ONE_SHARE = 0.5, 1e-3


def subharmonic_share(problem: Problem, x) -> float:
    """|x's subharmonic part| / |x| (``problem.subharmonic``; 0 for a problem without one)."""
    part = getattr(problem, "subharmonic", None)
    if part is None or getattr(problem, "nu", 1) == 1:
        return 0.0
    return float(np.linalg.norm(part(x)) / max(np.linalg.norm(x), 1e-300))


def is_period_doubling(problem: Problem, point) -> bool:
    """On the Omega / nu basis (nu > 1) the multiplier -1 of an Omega-periodic orbit is a real
    exponent through 0 (a pitchfork of the basis' balance, its null vector at Omega / nu): a
    real crossing at an Omega-periodic orbit whose null vector lies in the subharmonic rows."""
    if getattr(problem, "nu", 1) == 1 or subharmonic_share(problem, problem.vector(point)) > PERIOD_ONE_SHARE:
        return False
    return subharmonic_share(problem, null_vector(problem, point)) > SUBHARMONIC_SHARE


def switch_branch(problem: Problem, point, cont: ContinuationSettings | None = None, sizes=(1e-2, 3e-3, 3e-2)):
    """A point (with its stability) of the branch crossing the curve at the branch point ``point``
    (the period-2 branch born at a period doubling: a pitchfork on the Omega / 2 basis); None if no
    step of ``sizes`` (metric) converges. The new branch leaves along J's null vector phi: predicted
    at z0 + s phi and corrected with direction phi, the point keeps the component s along phi, which
    the old branch lacks."""
    cont = cont or ContinuationSettings()
    x0 = problem.vector(point)
    z0 = np.concatenate([x0, [lam_of(problem.parameter, point)]])
    W = weights(problem, x0)
    tau = np.concatenate([null_vector(problem, point), [0.0]])
    tau /= np.linalg.norm(tau * W)
    for s in sizes:
        out = correct(problem, z0 + s * tau, tau, W, cont.max_corrector, cont.tol)
        if out is not None:
            z, ev, it = out
            return problem.assess(problem.make_point(z[:-1], z[-1], it), ev)
    return None


def subharmonic_branches(problem: Problem, curve: Curve, lam_range: tuple[float, float],
                         cont: ContinuationSettings | None = None) -> list[Curve]:
    """The period-nu branch born at every period doubling of the Omega-periodic ``curve`` (traced
    on the Omega / nu basis of ``problem``), traced over ``lam_range``.

    From each period doubling (:func:`switch_branch`) the branch goes first to the side where the
    Omega-periodic orbit is unstable (where a supercritical branch lives), else to the other. One
    that comes back to the Omega-periodic curve (its subharmonic part through zero: it would go on
    as its own mirror image, shifted by a period) ends there; the period doubling it reaches is not
    switched from again."""
    lo, hi = lam_range
    pts = curve.points
    out: list[Curve] = []
    for b in curve.bifurcations:
        if b["kind"] != "period-doubling" or not b.get("located", True):
            continue
        if any(br.ended == BACK_ON_PERIOD_ONE and abs(br.lam[-1] - b["at"]) <= 1e-3 * (hi - lo) for br in out):
            continue
        start = switch_branch(problem, pts[b["index"]], cont)
        if start is None:
            continue
        x0 = problem.vector(start)
        sub0 = problem.subharmonic(x0)

        def stop(x, size=len(x0), sub0=sub0):
            return BACK_ON_PERIOD_ONE if float(np.dot(problem.subharmonic(problem.resize(x, size)), sub0)) <= 0 else None

        i = b["index"]
        neighbours = [pts[k] for k in (i - 1, i + 1) if 0 <= k < len(pts)]
        unstable = [lam_of(curve.parameter, p) for p in neighbours if not p.stable]
        first = hi if not unstable or unstable[0] >= b["at"] else lo
        branch = None
        for end in (first, lo if first == hi else hi):
            branch = trace(problem, x0, lam_of(problem.parameter, start), end, cont=cont, start_point=start, stop=stop)
            if len(branch.points) > 2:
                break
        _close(problem, branch, pts[i], curve, lam_range)
        out.append(branch)
    return out


def _close(problem: Problem, branch: Curve, born: object, curve: Curve, lam_range) -> None:
    """The branch drawn from the period doubling it is born at to the one it ends at: those
    points of the Omega-periodic curve put at its ends (indices of its folds, bifurcations and
    peaks moved along)."""
    ends = [p for p in (curve.points[b["index"]] for b in curve.bifurcations if b["kind"] == "period-doubling")
            if p is not born]
    _insert(branch, 0, born)
    if branch.ended == BACK_ON_PERIOD_ONE and ends:
        last = branch.lam[-1]
        meet = min(ends, key=lambda p: abs(lam_of(curve.parameter, p) - last))
        if abs(lam_of(curve.parameter, meet) - last) <= 1e-2 * abs(lam_range[1] - lam_range[0]):
            _insert(branch, len(branch.points), meet)


def _insert(curve: Curve, k: int, p) -> None:
    curve.points.insert(k, p)
    curve.tangent_lam.insert(k, 0.0)
    curve.on_grid.insert(k, False)
    curve.amplitude_slope.insert(k, np.nan)
    for event in curve.folds + curve.bifurcations + curve.peaks:
        if event["index"] >= k:
            event["index"] += 1


#: why a period-2 branch ends where it reaches the Omega-periodic curve again
BACK_ON_PERIOD_ONE = "back on the period-1 branch"
