"""Solver settings of a case, one definition each: ``[gmm]``, ``[rom]`` and ``[fem]``."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .metrics import ELEMENTS
from .reader import Table, key, read_keys

#: most global modes the GMM root finder is asked for: its Wittrick-Williams counts evaluate
#: cosh(beta l), which overflows at beta l ~ 710, beyond ~ 700 / pi ~ 222 modes for the least
#: favourable structure (one beam carrying the whole length); 100 keeps a margin
GMM_MAX_MODES = 100
#: most global modes of a ROM: its cubic tensors grow as n^4 and the shooting Newton iterates on
#: 2n states with a 2n x 2n monodromy matrix; 8 is the paper's largest model
ROM_MAX_MODES = 8
#: fewest time steps per excitation period an FE run accepts: fewer do not resolve the
#: excitation (the generalized-alpha scheme's period error grows as (h Omega)^2)
MIN_STEPS_PER_PERIOD = 20
#: fewest time steps per excitation period without a warning: the period error of the trapezoidal
#: rule, (2 pi / N)^2 / 12, is 0.033 % at N = 100 (near a resonance the amplitude moves by that
#: times its sensitivity d ln A / d ln Omega, often ~100)
WARN_STEPS_PER_PERIOD = 100
#: fewest FE elements per bending wavelength 2 pi / beta(Omega) without a warning: the dispersion error of cubic beam
#: elements, (k h)^4 / 1440 with k h = 2 pi / N, is 0.08 % at N = 6 (the linear elements of beam2d need more)
WARN_ELEMENTS_PER_WAVELENGTH = 6
#: most FE elements per beam (beyond, a transient run takes hours and the modal mesh-doubling table runs out of memory)
MAX_ELEMENTS_PER_BEAM = 10000


@dataclass(frozen=True)
class GmmSettings:
    """Settings of the global mode method: ``scan_points_per_root`` grid points per expected root
    spacing in the bracketing scan of |H(omega)|, ``quadrature_points`` Gauss points per panel,
    ``panels`` panels per beam for the modal integrals."""

    modes: int = key(8, minimum=1, maximum=GMM_MAX_MODES,
                     why="the root finder's verified range; cosh(beta l) overflows beyond ~222 modes")
    scan_points_per_root: int = key(64, minimum=4, maximum=4096)
    quadrature_points: int = key(24, minimum=4, maximum=128)
    panels: int = key(4, minimum=1, maximum=256)


#: truncation orders of the Lagrangian ROM ([rom] order)
ROM_ORDERS = (3, 5, "exact")


@dataclass(frozen=True)
class RomSettings:
    """ROM settings (the ``[rom]`` table, read by :mod:`gmm.dynamics` and :mod:`gmm.sweep`; defaults in parentheses).

    - ``modes`` (4): global modes of a ROM when a command is not told (the paper: "at least 4").
    - ``steps_per_period`` (256): fixed RK4 steps per excitation period (raised to keep h omega_max <= 0.5).
    - ``shooting_tol`` (1e-10), ``max_newton`` (20): Newton on the period map stops at |P(x) - x| <= tol |x|
      (norm of (q, q'/Omega)), or after that many iterations per orbit.
    - ``settle_periods`` (200), ``max_settle_periods`` (4000): time integration per attempt, and in all, when no
      stable orbit is found from the start or a sweep jumps to another attractor.
    - ``output_periods`` (4): whole excitation periods in a returned time history.
    - ``credible_slope`` (0.5 rad): beam slopes above it flag a response as beyond the ROM's credible cubic truncation.
    - ``order`` (3): the truncation order of LAGRANGE in the amplitude: 3, the cubic forces of the energies expanded to
      fourth order; 5, the inextensible kinematics one order further (quintic forces, :mod:`gmm.lagrange`); "exact",
      untruncated (:mod:`gmm.kinematic`, energies by quadrature: slow). CNDM, INDM cubic, LINEAR linear.
    """

    modes: int = key(4, minimum=1, maximum=ROM_MAX_MODES,
                     why="the ROMs' cubic tensors grow as n^4; 8 is the paper's largest")
    steps_per_period: int = key(256, minimum=16, maximum=65536)
    shooting_tol: float = key(1e-10, positive=True, below=1.0)
    max_newton: int = key(20, minimum=1, maximum=1000)
    settle_periods: int = key(200, minimum=1, maximum=100000)
    max_settle_periods: int = key(4000, minimum=1, maximum=100000)
    output_periods: int = key(4, minimum=1, maximum=1000)
    credible_slope: float = key(0.5, positive=True)
    order: int | str = key(3, check=lambda v: None if v in ROM_ORDERS and not isinstance(v, bool) else
                           "3, 5 or \"exact\" (the truncation order of the Lagrangian ROM, or its exact inextensible "
                           "kinematics)")


@dataclass(frozen=True)
class FemSettings:
    """Finite-element settings (read by :mod:`fem`; the ``[fem]`` table, defaults in parentheses).

    Model (:mod:`fem.build`):

    - ``element`` ("ancf"): "ancf", ``ObjectANCFCable2D`` (Euler-Bernoulli, extensible, geometrically exact, C1 cubic
      elements; 4th order in the element size); "beam2d", ``ObjectBeamGeometricallyExact2D`` (Simo-Reissner: shear
      deformable with rotary inertia, shear stiffness kappa G A with kappa = 5/6 for the rectangle and G from nu; 2nd
      order); "corotational", the planar corotational Euler-Bernoulli beam of :mod:`fem.corotational` (its own compiled
      solver; 4th order in the frequencies).
    - ``elements_per_beam`` (from ``element_length``): one count for every beam, or one per ``[[beams]]`` entry.
    - ``element_length`` (0.3/16 m for "ancf" and "corotational", 0.3/320 m for "beam2d"): target element length without
      ``elements_per_beam``: n_i = ceil(l_i / length).
    - ``axial_stiffness_factor`` (1): multiplies EA; 100 approaches the GMM's inextensible beams (7).
    - ``shear_stiffness_factor``, ``rotary_inertia_factor`` (1, 1; "beam2d" only): multiply kappa G A and rho I; 100 and
      0.01 approach Euler-Bernoulli.
    - ``damping_matrix`` ("consistent"): the damping (13) by the element's interpolation ("consistent", converges with
      it) or by nodal dampers ("lumped", trapezoid rule, 2nd order).

    Transient (:mod:`fem.transient`):

    - ``base_motion`` ("prescribed"): the clamped end moves by ws(t) = w0 cos(Omega t) in the
      inertial frame, or ("inertial") the base is fixed and every element carries -rho A ws''(t).
    - ``time_step`` (2.5e-4 s), ``spectral_radius`` (0.9): fixed step and rho_infinity of exudyn's generalized-alpha.
    - ``newton_residual`` ("increment"), ``newton_tolerance`` (1e-9), ``newton_max_iterations`` (12): Newton's test on
      the coordinates' increment (exudyn residualMode 1) or on the residual (0), at this relative tolerance (the
      absolute one is 1e-3 of it).
    - ``steady_periods`` (10), ``steady_tol`` (1e-3), ``t_max`` (60 s): the steady state is measured over the last
      ``steady_periods`` excitation periods; the run stops once converged to ``steady_tol`` or at ``t_max`` simulated.

    Modal (:mod:`fem.modal`): ``mesh_tolerance`` (1e-5), the relative change of every omega at which the
    mesh-convergence table stops doubling the element counts.
    """

    element: str = "ancf"
    elements_per_beam: tuple[int, ...] = ()
    element_length: float | None = key(None, positive=True)
    axial_stiffness_factor: float = key(1.0, positive=True)
    shear_stiffness_factor: float = key(1.0, positive=True)
    rotary_inertia_factor: float = key(1.0, positive=True)
    damping_matrix: str = key("consistent", choices=("consistent", "lumped"))
    base_motion: str = key("prescribed", choices=("prescribed", "inertial"))
    time_step: float = key(2.5e-4, positive=True, within=(1e-7, 1.0, "s"),
                           check=lambda h: "a step <= 0.01 s (the first period is ~0.2 s)" if h > 0.01 else None)
    # exudyn's generalized-alpha needs rho_inf < 1 with position-level (index 3) constraints
    spectral_radius: float = key(0.9, nonnegative=True, check=lambda r: None if r < 1.0 else
                                 "a number in [0, 1) (1 is not allowed with the clamp constraints)")
    newton_residual: str = key("increment", choices=("increment", "residual"))
    newton_tolerance: float = key(1e-9, positive=True, below=0.1)
    newton_max_iterations: int = key(12, minimum=2, maximum=1000)
    steady_periods: int = key(10, minimum=1, maximum=10000)
    steady_tol: float = key(1e-3, positive=True, below=1.0)
    t_max: float = key(60.0, positive=True, within=(1e-3, 1e5, "s"))
    mesh_tolerance: float = key(1e-5, positive=True, below=0.1)

    def replace(self, file: str = "<fem overrides>", nbeams: int | tuple[int, ...] | None = None,
                **changes) -> "FemSettings":
        """A copy with ``changes`` (the ``[fem]`` key names), validated like the case file: an unknown key or an invalid
        value raises :class:`CaseError` (one line, naming ``file`` and the key)."""
        raw = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}
        if not raw["elements_per_beam"]:
            del raw["elements_per_beam"]
        if raw["element_length"] is None:
            del raw["element_length"]
        raw.update({k: (list(v) if isinstance(v, tuple) else v) for k, v in changes.items()})
        if nbeams is None:
            nbeams = len(raw.get("elements_per_beam") or []) or 0
        return read_fem(Table({"fem": raw}, "", file), nbeams)


def fe_run_problem(fem: FemSettings, omega: float, duration: float, duration_name: str = "fem.t_max",
                   omega_name: str = "Omega", require_window: bool = False) -> str | None:
    """Why an FE transient at ``omega`` (rad/s) over ``duration`` (s) is refused, or None: an excitation period shorter
    than :data:`MIN_STEPS_PER_PERIOD` time steps (far fewer make exudyn's Newton fail with a message of its own) or,
    with ``require_window``, a run shorter than its steady window of ``steady_periods`` periods (without it a shorter
    run, a look at the transient, is allowed and reported as not settled: :func:`window_shortfall`)."""
    T = 2.0 * math.pi / omega
    h = fem.time_step
    if T < MIN_STEPS_PER_PERIOD * h:
        return (f"{omega_name} {omega:g}: the excitation period {T:.3g} s is shorter than {MIN_STEPS_PER_PERIOD} "
                f"time steps (fem.time_step = {h:g} s); expected Omega <= "
                f"{2.0 * math.pi / (MIN_STEPS_PER_PERIOD * h):.4g} rad/s, or a smaller fem.time_step")
    if require_window:
        return window_shortfall(fem, omega, duration, duration_name)
    return None


def fe_resolution(case, omega: float, counts, time_step: float, omega_name: str = "Omega") -> list[str]:
    """Why an FE run at ``omega`` resolves the excitation poorly (warnings, not refusals): fewer than
    :data:`WARN_STEPS_PER_PERIOD` steps of ``time_step`` per period, or a beam of ``counts`` elements
    with fewer than :data:`WARN_ELEMENTS_PER_WAVELENGTH` per bending wavelength at ``omega``."""
    out = []
    steps = 2.0 * math.pi / (omega * time_step)
    if steps < WARN_STEPS_PER_PERIOD:
        out.append(f"{omega_name} {omega:g}: {steps:.3g} time steps per excitation period (fem.time_step = "
                   f"{time_step:g} s), fewer than {WARN_STEPS_PER_PERIOD}: a period error of about "
                   f"{100 * (2 * math.pi / steps) ** 2 / 12:.2g} %; expected fem.time_step <= "
                   f"{2.0 * math.pi / (WARN_STEPS_PER_PERIOD * omega):.3g} s")
    coarse = []
    for beam, n in zip(case.beams, counts):
        wavelength = 2.0 * math.pi * (beam.EI / (beam.rhoA * omega**2)) ** 0.25
        per = wavelength / (beam.length / n)
        if per < WARN_ELEMENTS_PER_WAVELENGTH:
            coarse.append((beam.name, n, per, math.ceil(WARN_ELEMENTS_PER_WAVELENGTH * beam.length / wavelength)))
    if coarse:
        worst = min(coarse, key=lambda c: c[2])
        out.append(f"{omega_name} {omega:g}: the bending wavelength is resolved by {worst[2]:.2g} elements on beam "
                   f"{worst[0]!r} ({worst[1]} elements; {len(coarse)} beam(s) below "
                   f"{WARN_ELEMENTS_PER_WAVELENGTH} per wavelength); expected at least {worst[3]} elements on it "
                   "(fem.elements_per_beam or fem.element_length)")
    return out


def window_shortfall(fem: FemSettings, omega: float, duration: float, duration_name: str = "fem.t_max") -> str | None:
    """Why a run of ``duration`` s at ``omega`` cannot fill its steady window, or None."""
    T = 2.0 * math.pi / omega
    window = fem.steady_periods * T
    if not duration >= window:
        return (f"{duration_name} {duration:g}: shorter than the steady window (fem.steady_periods = "
                f"{fem.steady_periods} periods = {window:.4g} s at Omega = {omega:g} rad/s); expected a "
                f"simulated time >= {window:.4g} s, or a smaller fem.steady_periods")
    return None


def read_fem(top: Table, nbeams: int | tuple[int, ...]) -> FemSettings:
    """The ``[fem]`` table (see :class:`FemSettings` for keys and defaults); ``nbeams`` 0 skips
    the length check of a list of element counts, a tuple allows several lengths (the beams of
    the case file, and the segments of the beams it split at interior junctions)."""
    allowed = tuple(nbeams) if isinstance(nbeams, tuple) else (nbeams,)
    nbeams = allowed[0]
    t = top.table("fem", {})
    element = t.str("element", FemSettings.element, choices=ELEMENTS)
    if t.has("elements_per_beam") and isinstance(t.data["elements_per_beam"], int) \
            and not isinstance(t.data["elements_per_beam"], bool):
        n = t.int("elements_per_beam", minimum=1, maximum=MAX_ELEMENTS_PER_BEAM)
        per_beam = (n,) * nbeams if nbeams else (n,)
    else:
        raw = t.raw("elements_per_beam", [])
        if not isinstance(raw, list) or any(isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= MAX_ELEMENTS_PER_BEAM for v in raw):
            raise t.error("elements_per_beam", raw, f"an integer in 1..{MAX_ELEMENTS_PER_BEAM} or a list of them, one per beam")
        if raw and nbeams and len(raw) not in allowed:
            raise t.error("elements_per_beam", raw, f"a list of {nbeams} integers (one per beam)")
        per_beam = tuple(raw)
    return read_keys(t, FemSettings, element=element, elements_per_beam=per_beam)


def read_rom(top: Table) -> RomSettings:
    return read_keys(top.table("rom", {}), RomSettings)


def read_gmm(top: Table) -> GmmSettings:
    return read_keys(top.table("gmm", {}), GmmSettings)
