"""Case files: one TOML description of a structure for every model.

A case file is read with :mod:`tomllib`, optionally modified by ``--set KEY=VALUE``
overrides, validated, and returned as a frozen :class:`Case` in SI units. Every
problem raises :class:`CaseError` whose one-line message names the file, the key
path, the value found and what was expected.

This module is a leaf: it imports neither :mod:`gmm` nor :mod:`fem`, so both sides
build their models from the same :class:`Case`.

Schema (keys in brackets are optional, defaults in parentheses)::

    [case]        name, [title], [description], [source]
    [materials.<name>]  E (Pa), density (kg/m^3), [nu] (0.3)
    [sections.<name>]   shape = "rectangle", b (m, out of plane), h (m, in the bending plane)
    [[beams]]     name, length (m), material, section, start ("base" | "<beam>.end"),
                  direction_deg (angle of the beam axis from +x, counter-clockwise)
    [damping]     model = "distributed_viscous" (eq. 13), c (N s/m^2)
    [excitation]  kind = "base_displacement", along (beam name), w0 (m, list), omega (rad/s, list),
                  [[excitation.points]] omega, w0, [label]
    [response]    beam, point = "end", component = "transverse"
    [reference]   source, [frequencies_gmm], [frequencies_fem] (rad/s), [notes],
                  [steady_state] table of named paper figures
    [gmm]         modes (8), scan_points_per_root (64), quadrature_points (48)
    [rom]         see :class:`RomSettings` (ROM dynamics, sweeps)
    [fem]         see :class:`FemSettings`
    [thresholds]  see :class:`Thresholds`

Slewing cases (issue 6; all four tables or none, one beam with start = "hub")::

    [hub]         inertia (I_shaft, kg m^2), [radius] (0 m), [gear_ratios] ([1])
    [motor]       resistance, inductance, torque_constant, back_emf_constant, rotor_inertia,
                  [viscous_friction] (0), see :class:`Motor`
    [voltage]     kind = "trapezoid": u_max, [delay] (0), ramp_up, [hold] (0), ramp_down (s);
                  kind = "piecewise_linear": times, values (0 V at both ends)
    [slewing]     [beam], [rom_rtol], [fem_spectral_radius], [fem_newton_tolerance], [null_check];
                  [slewing.full] t_end, [output_step], [rom_modes], [fem_elements], [fem_step];
                  [slewing.fast] the same keys (defaults: those of full); [slewing.paper] see
                  :class:`PaperReading`
    [assumptions] one labeled string per value the source leaves open (any case)

Every table any part of the project reads is declared here, so that an unknown
key anywhere is an error; a new section gets a frozen dataclass and a reader here.
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Iterable, Mapping


class CaseError(ValueError):
    """A case file (or an override of it) is not valid.

    The message is one line: ``<file>: <key path>: <what was found>; expected <what>``.
    """


# --------------------------------------------------------------------------- helpers


_MISSING = object()


def _describe(value: Any) -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    return repr(value)


class _Table:
    """Read keys of one TOML table, remembering which were used.

    ``finish()`` raises on every key that no reader asked for, so misspelled keys
    never pass silently.
    """

    def __init__(self, data: Any, path: str, file: str):
        self.file = file
        self.path = path
        if not isinstance(data, Mapping):
            raise self.error_at(path, f"found {_describe(data)}", "a table")
        self.data = data
        self.used: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def error_at(self, keypath: str, found: str, expected: str) -> CaseError:
        return CaseError(f"{self.file}: {keypath}: {found}; expected {expected}")

    def error(self, name: str, value: Any, expected: str) -> CaseError:
        return self.error_at(self.key(name), f"found {_describe(value)}", expected)

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        self.used.add(name)
        if name not in self.data:
            if default is _MISSING:
                raise self.error_at(self.key(name), "missing", "this key to be given")
            return default
        return self.data[name]

    def str(self, name: str, default: Any = _MISSING, choices: Iterable[str] | None = None) -> str:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        if not isinstance(value, str):
            raise self.error(name, value, "a string")
        if choices is not None and value not in choices:
            raise self.error(name, value, "one of " + ", ".join(repr(c) for c in choices))
        return value

    def float(self, name: str, default: Any = _MISSING, positive: bool = False,
              nonnegative: bool = False, below: float | None = None) -> float:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        return self._check_number(self.key(name), value, positive, nonnegative, below)

    def int(self, name: str, default: Any = _MISSING, minimum: int | None = None) -> int:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, value, "an integer")
        if minimum is not None and value < minimum:
            raise self.error(name, value, f"an integer >= {minimum}")
        return value

    def bool(self, name: str, default: Any = _MISSING) -> bool:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        if not isinstance(value, bool):
            raise self.error(name, value, "true or false")
        return value

    def floats(self, name: str, default: Any = _MISSING, positive: bool = False,
               nonnegative: bool = False, length: int | None = None) -> tuple[float, ...]:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        if not isinstance(value, list):
            raise self.error(name, value, "a list of numbers")
        if length is not None and len(value) != length:
            raise self.error(name, value, f"a list of {length} numbers")
        return tuple(self._check_number(f"{self.key(name)}.{i}", v, positive, nonnegative, None)
                     for i, v in enumerate(value))

    def table(self, name: str, default: Any = _MISSING) -> "_Table":
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            value = {}
        return _Table(value, self.key(name), self.file)

    def tables(self, name: str, default: Any = _MISSING) -> list["_Table"]:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            value = []
        if not isinstance(value, list):
            raise self.error(name, value, "an array of tables ([[...]])")
        return [_Table(v, f"{self.key(name)}.{i}", self.file) for i, v in enumerate(value)]

    def _check_number(self, keypath, value, positive, nonnegative, below) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error_at(keypath, f"found {_describe(value)}", "a number")
        value = float(value)
        if not math.isfinite(value):
            raise self.error_at(keypath, f"found {value!r}", "a finite number")
        if positive and value <= 0:
            raise self.error_at(keypath, f"found {value!r}", "a positive number")
        if nonnegative and value < 0:
            raise self.error_at(keypath, f"found {value!r}", "a number >= 0")
        if below is not None and value >= below:
            raise self.error_at(keypath, f"found {value!r}", f"a number < {below}")
        return value

    def finish(self) -> None:
        unknown = [k for k in self.data if k not in self.used]
        if unknown:
            k = unknown[0]
            raise self.error_at(self.key(k), f"unknown key (value {_describe(self.data[k])})",
                                "one of " + ", ".join(sorted(self.used)) if self.used else
                                "no keys in this table")


# --------------------------------------------------------------------------- dataclasses


@dataclass(frozen=True)
class Material:
    """Isotropic elastic material. ``E`` in Pa, ``density`` in kg/m^3."""

    name: str
    E: float
    density: float
    nu: float = 0.3

    @property
    def G(self) -> float:
        """Shear modulus E / (2 (1 + nu))."""
        return self.E / (2.0 * (1.0 + self.nu))


@dataclass(frozen=True)
class Section:
    """Rectangular cross-section; ``h`` lies in the plane of bending, ``b`` out of it."""

    name: str
    shape: str
    b: float
    h: float

    @property
    def A(self) -> float:
        return self.b * self.h

    @property
    def I(self) -> float:
        """Second moment of area about the out-of-plane axis, b h^3 / 12."""
        return self.b * self.h**3 / 12.0

    @property
    def shear_factor(self) -> float:
        """Timoshenko shear correction factor of a rectangle (5/6)."""
        return 5.0 / 6.0


@dataclass(frozen=True)
class Beam:
    """One straight beam of the structure, in its undeformed position.

    ``start`` is ``"base"`` (clamped to the moving base) or ``"<beam>.end"``;
    ``direction_deg`` is the angle of the beam axis from +x, counter-clockwise.
    """

    name: str
    length: float
    material: Material
    section: Section
    start: str
    direction_deg: float

    @property
    def rhoA(self) -> float:
        """Mass per unit length rho*A (the paper's rho_i), kg/m."""
        return self.material.density * self.section.A

    @property
    def EI(self) -> float:
        return self.material.E * self.section.I

    @property
    def EA(self) -> float:
        return self.material.E * self.section.A

    @property
    def GA(self) -> float:
        """Shear stiffness kappa G A with the section's correction factor."""
        return self.section.shear_factor * self.material.G * self.section.A

    @property
    def parent(self) -> str | None:
        return None if self.start in ("base", "hub") else self.start[: -len(".end")]


@dataclass(frozen=True)
class Damping:
    """Damping model. ``distributed_viscous`` is the paper's (13): a force -c v_dot per
    unit length on the transverse velocity of every beam relative to the base."""

    model: str
    c: float


@dataclass(frozen=True)
class SteadyPoint:
    omega: float
    w0: float
    label: str = ""


@dataclass(frozen=True)
class Excitation:
    """Harmonic base motion ws(t) = w0 cos(Omega t) along the axis of beam ``along``."""

    kind: str
    along: str
    w0: tuple[float, ...]
    omega: tuple[float, ...]
    points: tuple[SteadyPoint, ...] = ()
    sweep: tuple[float, float] | None = None


@dataclass(frozen=True)
class Response:
    beam: str
    point: str = "end"
    component: str = "transverse"


@dataclass(frozen=True)
class Reference:
    """Numbers the paper reports, kept with their source so every comparison can cite it."""

    source: str = ""
    frequencies_gmm: tuple[float, ...] = ()
    frequencies_fem: tuple[float, ...] = ()
    notes: str = ""
    steady_state: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class GmmSettings:
    """Settings of the global mode method.

    ``scan_points_per_root``: grid points per expected root spacing in the bracketing
    scan of |H(omega)|; ``quadrature_points``: Gauss points per panel; ``panels``:
    panels per beam for the modal integrals.
    """

    modes: int = 8
    scan_points_per_root: int = 64
    quadrature_points: int = 24
    panels: int = 4


@dataclass(frozen=True)
class RomSettings:
    """Settings of the reduced-order-model dynamics (the ``[rom]`` table, read by
    :mod:`gmm.dynamics` and :mod:`gmm.sweep`; defaults in parentheses).

    ``modes`` (4)
        Global modes of a ROM when a command is not told (the paper: "at least 4").
    ``steps_per_period`` (256)
        Fixed RK4 steps per excitation period (raised automatically to keep h omega_max <= 0.5).
    ``shooting_tol`` (1e-10)
        Newton on the period map stops at |P(x) - x| <= tol |x| (norm of (q, q'/Omega)).
    ``max_newton`` (20)
        Newton iterations per periodic orbit.
    ``settle_periods`` (200), ``max_settle_periods`` (4000)
        Time integration per attempt, and in all, when no stable orbit is found from the start
        or a sweep jumps to another attractor.
    ``output_periods`` (4)
        Whole excitation periods in a returned time history.
    ``credible_slope`` (0.5 rad)
        A response whose beam slopes exceed it is flagged as outside the range where the cubic
        truncation of the ROM is credible.
    """

    modes: int = 4
    steps_per_period: int = 256
    shooting_tol: float = 1e-10
    max_newton: int = 20
    settle_periods: int = 200
    max_settle_periods: int = 4000
    output_periods: int = 4
    credible_slope: float = 0.5


@dataclass(frozen=True)
class FemSettings:
    """Finite-element settings (read by :mod:`fem`; the ``[fem]`` table, defaults in parentheses).

    Model (:mod:`fem.build`):

    ``element`` ("ancf")
        "ancf": ``ObjectANCFCable2D`` (Euler-Bernoulli, extensible, geometrically exact, C1 cubic
        elements; converges at 4th order in the element size); "beam2d":
        ``ObjectBeamGeometricallyExact2D`` (Simo-Reissner: shear deformable with rotary inertia,
        shear stiffness kappa G A with kappa = 5/6 for the rectangle and G from nu; 2nd order);
        "corotational": planar corotational Euler-Bernoulli beam (:mod:`fem.corotational`, its own
        compiled solver; 4th order in the frequencies).
    ``elements_per_beam`` (derived from ``element_length``)
        One count for every beam, or a list with one count per ``[[beams]]`` entry.
    ``element_length`` (0.3/16 m for "ancf" and "corotational", 0.3/320 m for "beam2d")
        Target element length when ``elements_per_beam`` is not given: n_i = ceil(l_i / length).
    ``axial_stiffness_factor`` (1)
        EA is multiplied by it; 100 approaches the GMM's inextensible beams (7).
    ``shear_stiffness_factor``, ``rotary_inertia_factor`` (1, 1; "beam2d" only)
        kappa G A and rho I are multiplied by them; 100 and 0.01 approach Euler-Bernoulli.
    ``damping_matrix`` ("consistent")
        Discretization of the damping (13): "consistent" (the element's interpolation,
        converges with the element) or "lumped" (nodal dampers, trapezoid rule, 2nd order).

    Transient (:mod:`fem.transient`):

    ``base_motion`` ("prescribed")
        "prescribed": the clamped end moves by ws(t) = w0 cos(Omega t) in the inertial frame;
        "inertial": the base is fixed and every element carries the load -rho A ws''(t).
    ``time_step`` (2.5e-4 s), ``spectral_radius`` (0.9)
        Fixed step and rho_infinity of exudyn's generalized-alpha integrator.
    ``newton_residual`` ("increment"), ``newton_tolerance`` (1e-9), ``newton_max_iterations`` (12)
        Newton convergence test on the increment of the coordinates (exudyn residualMode 1) or on
        the residual (0), with this relative tolerance (the absolute one is 1e-3 of it).
    ``steady_periods`` (10), ``steady_tol`` (1e-3), ``t_max`` (60 s)
        The steady state is measured over the last ``steady_periods`` excitation periods; the
        run stops when it has converged to ``steady_tol`` or at ``t_max`` of simulated time.

    Modal (:mod:`fem.modal`):

    ``mesh_tolerance`` (1e-5)
        Mesh-convergence table: element counts are doubled until no omega changes by more
        than this relative amount.
    """

    element: str = "ancf"
    elements_per_beam: tuple[int, ...] = ()
    element_length: float | None = None
    axial_stiffness_factor: float = 1.0
    shear_stiffness_factor: float = 1.0
    rotary_inertia_factor: float = 1.0
    damping_matrix: str = "consistent"
    base_motion: str = "prescribed"
    time_step: float = 2.5e-4
    spectral_radius: float = 0.9
    newton_residual: str = "increment"
    newton_tolerance: float = 1e-9
    newton_max_iterations: int = 12
    steady_periods: int = 10
    steady_tol: float = 1e-3
    t_max: float = 60.0
    mesh_tolerance: float = 1e-5

    def replace(self, file: str = "<fem overrides>", nbeams: int | None = None, **changes) -> "FemSettings":
        """A copy with ``changes`` (the ``[fem]`` key names), validated like the case file.

        Raises
        ------
        CaseError
            On an unknown key or an invalid value (one line, naming ``file`` and the key).
        """
        raw = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}
        if not raw["elements_per_beam"]:
            del raw["elements_per_beam"]
        if raw["element_length"] is None:
            del raw["element_length"]
        raw.update({k: (list(v) if isinstance(v, tuple) else v) for k, v in changes.items()})
        if nbeams is None:
            nbeams = len(raw.get("elements_per_beam") or []) or 0
        return _read_fem(_Table({"fem": raw}, "", file), nbeams)


@dataclass(frozen=True)
class Thresholds:
    """Regression limits checked by ``gmmval check``; ``None`` means not checked."""

    values: Mapping[str, float] = field(default_factory=dict)

    def get(self, key: str, default: float | None = None) -> float | None:
        return self.values.get(key, default)


# --------------------------------------------------------------------------- slewing cases (issue 6)


@dataclass(frozen=True)
class Hub:
    """``[hub]`` of a slewing case: the rigid slewing axis the beam is clamped to.

    ``inertia`` is the paper's I_shaft (kg m^2, about the axis, without the motor rotor);
    ``radius`` the distance from the axis to the clamped root (m); ``gear_ratios`` the values of
    Ng to run (the rotor turns Ng theta).
    """

    inertia: float
    radius: float = 0.0
    gear_ratios: tuple[float, ...] = (1.0,)


@dataclass(frozen=True)
class Motor:
    """``[motor]``: armature-controlled DC motor (Table 1 of balthazar2004), SI units.

    resistance R_a (ohm), inductance L_m (H), torque_constant K_t (N m/A), back_emf_constant
    K_b (V s/rad), rotor_inertia I_motor (kg m^2), viscous_friction C_m (N m s/rad, on the
    motor shaft: Ng^2 C_m on the hub).
    """

    resistance: float
    inductance: float
    torque_constant: float
    back_emf_constant: float
    rotor_inertia: float
    viscous_friction: float


@dataclass(frozen=True)
class Voltage:
    """``[voltage]``: the prescribed terminal voltage U(t), piecewise linear through
    (``times``, ``values``) and 0 V outside them (the paper's Fig. 2 is missing).

    ``kind = "trapezoid"`` builds the breakpoints from ``u_max``, ``delay``, ``ramp_up``,
    ``hold``, ``ramp_down``; ``kind = "piecewise_linear"`` takes ``times`` and ``values``.
    """

    kind: str
    times: tuple[float, ...]
    values: tuple[float, ...]

    @property
    def u_max(self) -> float:
        return max(abs(v) for v in self.values)

    @property
    def t_off(self) -> float:
        """End of the last breakpoint: U = 0 from here on."""
        return self.times[-1]


@dataclass(frozen=True)
class SlewingRun:
    """One run profile of ``[slewing.full]`` / ``[slewing.fast]``.

    t_end : simulated time (s); output_step : sampling of every channel (s); rom_modes : n of
    the derived ROM (b); fem_elements : Beam2D elements along the beam; fem_step : fixed step
    of exudyn's generalized-alpha integrator (s).
    """

    t_end: float
    output_step: float = 1e-3
    rom_modes: int = 3
    fem_elements: int = 16
    fem_step: float = 2.5e-4


@dataclass(frozen=True)
class PaperReading:
    """``[slewing.paper]``: how ROM (a) reads what balthazar2004 leaves open or misprints.

    epsilon : bookkeeping parameter of the cubic terms (1: they count fully); beta1_time_scale :
    the 1.8780 of the printed T; f2 : "analogy" (f1 with c -> d, the only reading available);
    x8 : "theta_dot" (the x8 of f1 is the hub rate x6); moment_modes : which phi_k''(0) build
    G and H ((1, 2); the print has (1, 1)); voltage_gain : coefficient of U in the x7 equation,
    "T/Kb" (dimensionally consistent with g1, g2, g4) or "c1" (as printed, 0.570157).
    """

    epsilon: float = 1.0
    beta1_time_scale: float = 1.8780
    f2: str = "analogy"
    x8: str = "theta_dot"
    moment_modes: tuple[int, int] = (1, 2)
    voltage_gain: str = "T/Kb"


@dataclass(frozen=True)
class Slewing:
    """``[slewing]``: which beam slews, run profiles and the reading of the printed model."""

    beam: str
    full: SlewingRun
    fast: SlewingRun
    paper: PaperReading
    rom_rtol: float = 1e-10
    fem_spectral_radius: float = 0.9
    fem_newton_tolerance: float = 1e-12
    null_check: bool = False

    def run(self, profile: str) -> SlewingRun:
        if profile not in ("full", "fast"):
            raise ValueError(f"profile {profile!r}; expected 'full' or 'fast'")
        return self.full if profile == "full" else self.fast


@dataclass(frozen=True)
class Case:
    """A validated case. Lengths in m, forces in N, times in s, angles in rad unless
    a name says otherwise."""

    name: str
    path: str
    title: str
    description: str
    source: str
    materials: Mapping[str, Material]
    sections: Mapping[str, Section]
    beams: tuple[Beam, ...]
    damping: Damping
    excitation: Excitation | None
    response: Response | None
    reference: Reference
    gmm: GmmSettings
    fem: FemSettings
    thresholds: Thresholds
    raw: Mapping[str, Any] = field(repr=False, compare=False, default_factory=dict)
    rom: RomSettings = field(default_factory=RomSettings)
    # slewing cases (issue 6); None for the T-beam
    hub: Hub | None = None
    motor: Motor | None = None
    voltage: Voltage | None = None
    slewing: Slewing | None = None
    assumptions: Mapping[str, str] = field(default_factory=dict)

    def beam(self, name: str) -> Beam:
        for b in self.beams:
            if b.name == name:
                return b
        raise KeyError(name)

    def beam_index(self, name: str) -> int:
        return [b.name for b in self.beams].index(name)

    def children(self, name: str) -> tuple[Beam, ...]:
        return tuple(b for b in self.beams if b.parent == name)

    def hash(self) -> str:
        """SHA-256 of the validated case content (after overrides), independent of
        key order and of the file path: the cache key of every result."""
        return content_hash(self.raw)


def content_hash(obj: Any) -> str:
    blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


# --------------------------------------------------------------------------- topology


@dataclass(frozen=True)
class TeeRoles:
    """The T topology of chen2022: ``trunk`` (beam 1, clamped to the base), ``down``
    (beam 2, at trunk direction - 90 deg) and ``up`` (beam 3, at + 90 deg), both
    leaving the far end of the trunk. Indices into ``case.beams``."""

    trunk: int
    down: int
    up: int

    @property
    def order(self) -> tuple[int, int, int]:
        """Beam indices in the paper's numbering (beam 1, beam 2, beam 3)."""
        return (self.trunk, self.down, self.up)


def _angle_diff(a: float, b: float) -> float:
    """a - b wrapped into (-180, 180]."""
    d = (a - b) % 360.0
    return d - 360.0 if d > 180.0 else d


def tee_roles(case: Case) -> TeeRoles:
    """Identify the T topology, or raise :class:`CaseError` ("not supported yet")."""
    where = f"{case.path}: beams"
    roots = [i for i, b in enumerate(case.beams) if b.start == "base"]
    shape = "; ".join(f"{b.name} from {b.start} at {b.direction_deg:g} deg" for b in case.beams)
    unsupported = CaseError(
        f"{where}: topology not supported yet ({shape}); expected a T: one beam from 'base' "
        "and two beams leaving its end at -90 and +90 deg to it")
    if len(case.beams) != 3 or len(roots) != 1:
        raise unsupported
    trunk = roots[0]
    kids = [i for i, b in enumerate(case.beams) if b.parent == case.beams[trunk].name]
    if len(kids) != 2:
        raise unsupported
    rel = {i: _angle_diff(case.beams[i].direction_deg, case.beams[trunk].direction_deg) for i in kids}
    down = [i for i in kids if abs(rel[i] + 90.0) < 1e-9]
    up = [i for i in kids if abs(rel[i] - 90.0) < 1e-9]
    if len(down) != 1 or len(up) != 1:
        raise unsupported
    return TeeRoles(trunk=trunk, down=down[0], up=up[0])


# --------------------------------------------------------------------------- overrides


def _parse_value(text: str) -> Any:
    """A TOML value (number, bool, string, array); bare words are strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict, overrides: Iterable[str], file: str) -> dict:
    """Apply ``KEY=VALUE`` overrides to a raw case dict (a deep copy is returned).

    KEY is a dotted path; integers index arrays of tables counting from 0
    (``beams.1.length=0.35``). A new key may be created in an existing table;
    whether it is valid is decided by the schema afterwards.
    """
    data = copy.deepcopy(data)
    for item in overrides:
        if "=" not in item:
            raise CaseError(f"{file}: --set {item!r}: no '='; expected KEY=VALUE, e.g. damping.c=0.01")
        key, text = item.split("=", 1)
        key = key.strip()
        parts = key.split(".")
        if not key or any(p == "" for p in parts):
            raise CaseError(f"{file}: --set {item!r}: empty key part; expected a dotted key like beams.1.length")
        node: Any = data
        for depth, part in enumerate(parts[:-1]):
            here = ".".join(parts[: depth + 1])
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise CaseError(f"{file}: {here}: index {part!r} (from --set); expected an index "
                                    f"0..{len(node) - 1}")
                node = node[int(part)]
            elif isinstance(node, dict):
                if part not in node:
                    node[part] = {}
                node = node[part]
            else:
                raise CaseError(f"{file}: {here}: found {_describe(node)} (from --set); expected a table")
        last = parts[-1]
        value = _parse_value(text.strip())
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise CaseError(f"{file}: {key}: index {last!r} (from --set); expected an index 0..{len(node) - 1}")
            node[int(last)] = value
        elif isinstance(node, dict):
            node[last] = value
        else:
            raise CaseError(f"{file}: {key}: parent is {_describe(node)} (from --set); expected a table")
    return data


# --------------------------------------------------------------------------- parsing


def _read_material(t: _Table, name: str) -> Material:
    m = Material(name=name, E=t.float("E", positive=True), density=t.float("density", positive=True),
                 nu=t.float("nu", 0.3, nonnegative=True, below=0.5))
    t.finish()
    return m


def _read_section(t: _Table, name: str) -> Section:
    s = Section(name=name, shape=t.str("shape", "rectangle", choices=("rectangle",)),
                b=t.float("b", positive=True), h=t.float("h", positive=True))
    t.finish()
    return s


def _read_beams(top: _Table, materials, sections) -> tuple[Beam, ...]:
    beams: list[Beam] = []
    for t in top.tables("beams"):
        name = t.str("name")
        if not name or not name.replace("_", "").replace("-", "").isalnum():
            raise t.error("name", name, "a non-empty name of letters, digits, '_' or '-'")
        if name in [b.name for b in beams]:
            raise t.error("name", name, "a name not used by another beam")
        length = t.float("length", positive=True)
        mat = t.str("material")
        if mat not in materials:
            raise t.error("material", mat, "one of the [materials] tables: " + ", ".join(materials))
        sec = t.str("section")
        if sec not in sections:
            raise t.error("section", sec, "one of the [sections] tables: " + ", ".join(sections))
        start = t.str("start")
        direction = t.float("direction_deg")
        t.finish()
        beams.append(Beam(name=name, length=length, material=materials[mat], section=sections[sec],
                          start=start, direction_deg=direction))
    if not beams:
        raise top.error_at("beams", "no [[beams]] entries", "at least one beam")
    names = [b.name for b in beams]
    for i, b in enumerate(beams):
        key = f"beams.{i}.start"
        if b.start == "base" or b.start == "hub":
            continue
        if not b.start.endswith(".end"):
            raise top.error_at(key, f"found {b.start!r}", "'base' or '<beam>.end'")
        parent = b.start[: -len(".end")]
        if parent not in names:
            raise top.error_at(key, f"found {b.start!r}",
                               "'base' or '<beam>.end' naming an existing beam (" + ", ".join(names) + ")")
        if parent == b.name:
            raise top.error_at(key, f"found {b.start!r}", "a beam other than itself")
    # cycles: follow parents
    for i, b in enumerate(beams):
        seen, cur = set(), b
        while cur.parent is not None:
            if cur.name in seen:
                raise top.error_at(f"beams.{i}.start", f"found {b.start!r} (a cycle)", "a tree of beams")
            seen.add(cur.name)
            cur = beams[names.index(cur.parent)]
    return tuple(beams)


def _read_excitation(top: _Table, beams) -> Excitation | None:
    if not top.has("excitation"):
        top.raw("excitation", None)
        return None
    t = top.table("excitation")
    kind = t.str("kind", "base_displacement", choices=("base_displacement",))
    along = t.str("along", beams[0].name)
    if along not in [b.name for b in beams]:
        raise t.error("along", along, "the name of a beam")
    w0 = t.floats("w0", (), positive=True)
    omega = t.floats("omega", (), positive=True)
    points = []
    for p in t.tables("points", []):
        points.append(SteadyPoint(omega=p.float("omega", positive=True), w0=p.float("w0", positive=True),
                                  label=p.str("label", "")))
        p.finish()
    sweep = t.floats("sweep", None, positive=True, length=2)
    if sweep is not None and not sweep[0] < sweep[1]:
        raise t.error("sweep", list(sweep), "[low, high] with low < high (rad/s)")
    t.finish()
    return Excitation(kind=kind, along=along, w0=w0, omega=omega, points=tuple(points), sweep=sweep)


def _read_reference(top: _Table) -> Reference:
    t = top.table("reference", {})
    ss_t = t.table("steady_state", {})
    steady = {k: ss_t.float(k) for k in list(ss_t.data)}
    ss_t.finish()
    ref = Reference(source=t.str("source", ""), frequencies_gmm=t.floats("frequencies_gmm", (), positive=True),
                    frequencies_fem=t.floats("frequencies_fem", (), positive=True), notes=t.str("notes", ""),
                    steady_state=steady)
    t.finish()
    return ref


def _read_fem(top: _Table, nbeams: int) -> FemSettings:
    """The ``[fem]`` table (see :class:`FemSettings` for keys and defaults); ``nbeams`` 0 skips
    the length check of a list of element counts."""
    t = top.table("fem", {})
    d = FemSettings()
    element = t.str("element", d.element, choices=("ancf", "beam2d", "corotational"))
    if t.has("elements_per_beam") and isinstance(t.data["elements_per_beam"], int) \
            and not isinstance(t.data["elements_per_beam"], bool):
        n = t.int("elements_per_beam", minimum=1)
        per_beam = (n,) * nbeams if nbeams else (n,)
    else:
        raw = t.raw("elements_per_beam", [])
        if not isinstance(raw, list) or any(isinstance(v, bool) or not isinstance(v, int) or v < 1 for v in raw):
            raise t.error("elements_per_beam", raw, "a positive integer or a list of positive integers, one per beam")
        if raw and nbeams and len(raw) != nbeams:
            raise t.error("elements_per_beam", raw, f"a list of {nbeams} integers (one per beam)")
        per_beam = tuple(raw)
    element_length = t.float("element_length", None, positive=True)
    factors = {k: t.float(k, 1.0, positive=True)
               for k in ("axial_stiffness_factor", "shear_stiffness_factor", "rotary_inertia_factor")}
    damping_matrix = t.str("damping_matrix", d.damping_matrix, choices=("consistent", "lumped"))
    base_motion = t.str("base_motion", d.base_motion, choices=("prescribed", "inertial"))
    time_step = t.float("time_step", d.time_step, positive=True)
    if time_step > 0.01:
        raise t.error("time_step", time_step, "a step <= 0.01 s (the first period is ~0.2 s)")
    rho_inf = t.float("spectral_radius", d.spectral_radius, nonnegative=True)
    if rho_inf >= 1.0:
        # exudyn's generalized-alpha needs rho_inf < 1 with position-level (index 3) constraints
        raise t.error("spectral_radius", rho_inf, "a number in [0, 1) (1 is not allowed with the clamp constraints)")
    residual = t.str("newton_residual", d.newton_residual, choices=("increment", "residual"))
    tol = t.float("newton_tolerance", d.newton_tolerance, positive=True, below=0.1)
    iters = t.int("newton_max_iterations", d.newton_max_iterations, minimum=2)
    periods = t.int("steady_periods", d.steady_periods, minimum=1)
    steady_tol = t.float("steady_tol", d.steady_tol, positive=True, below=1.0)
    t_max = t.float("t_max", d.t_max, positive=True)
    mesh_tol = t.float("mesh_tolerance", d.mesh_tolerance, positive=True, below=0.1)
    t.finish()
    return FemSettings(element=element, elements_per_beam=per_beam, element_length=element_length,
                       base_motion=base_motion, time_step=time_step, spectral_radius=rho_inf,
                       newton_residual=residual, newton_tolerance=tol, newton_max_iterations=iters,
                       steady_periods=periods, steady_tol=steady_tol, t_max=t_max,
                       mesh_tolerance=mesh_tol, damping_matrix=damping_matrix, **factors)


#: Threshold keys ``gmmval check`` knows; any other key in [thresholds] is an error
#: (a misspelled limit must not silently go unchecked).
THRESHOLD_KEYS = {
    "freq_re_pct_max": "max |Re| % of GMM vs FE natural frequencies",
    "paper_freq_re_pct_max": "max |Re| % of GMM vs the paper's GMM column",
    "paper_fem_freq_re_pct_max": "max |Re| % of GMM vs the paper's FEM (ANSYS) column",
    "fe_paper_fem_freq_re_pct_max": "max |Re| % of this project's FE vs the paper's FEM column",
    "mac_min": "min diagonal MAC of GMM vs FE mode shapes",
    "mac_offdiag_max": "max off-diagonal MAC of GMM vs FE mode shapes",
    "fe_settling_remaining_pct_max": "max predicted distance % of an FE steady run from its steady state",
    "fe_start_spread_pct_max": "max change % of the FE steady first harmonic when started on another ROM's orbit",
    "fe_refinement_change_pct_max": "max change % of the FE steady first harmonic with 2x elements and h/2",
}
#: ROM variants with per-variant thresholds (validate.profiles.ROM_VARIANTS)
THRESHOLD_VARIANTS = ("LINEAR", "LAGRANGE", "CNDM", "INDM")
#: per-variant steady-state limits (validate.compare.STEADY_METRICS), key = <prefix>_<VARIANT>
_VARIANT_THRESHOLDS = {
    "steady_amp_rel_err_pct_max": "max |A - A_FE| / A_FE %, beam-2 tip displacement amplitude",
    "steady_vel_rel_err_pct_max": "max |A' - A'_FE| / A'_FE %, beam-2 tip velocity amplitude",
    "steady_h1_rel_err_pct_max": "max |H1 - H1_FE*| / H1_FE* %, first harmonic vs the FE's extrapolated limit",
    "steady_mean_err_pct_max": "max |mean - mean_FE| / A_FE %, beam-2 tip mean offset",
    "orbit_err_pct_max": "max |u - u_FE| / A_FE % over a period at equal excitation phase",
}
THRESHOLD_KEYS.update({f"{k}_{m}": f"{d} ({m})" for k, d in _VARIANT_THRESHOLDS.items()
                       for m in THRESHOLD_VARIANTS})
#: slewing cases (issue 6): the aggregates of validate.slewing.AGGREGATES (same keys, kept in step by a test)
THRESHOLD_KEYS.update({
    "slewing_null_rel_max": "null case: max ideal vs nonideal difference (theta, tip; ROM (b), FE; every Ng)",
    "slewing_rom_fe_tip_peak_rel_max": "|peak tip ROM (b) - FE| / FE, nonideal, first gear ratio",
    "slewing_rom_fe_theta_rel_max": "max |theta ROM (b) - FE| / max |theta FE|, nonideal, first gear ratio",
    "slewing_energy_closure_max": "max energy-balance residual, ROM (b) and FE, every run",
    "slewing_interaction_trend_max": "ideal-vs-nonideal tip difference, last Ng over first Ng",
})


def _read_thresholds(top: _Table) -> Thresholds:
    t = top.table("thresholds", {})
    values = {}
    for k in list(t.data):
        if k not in THRESHOLD_KEYS:
            raise t.error_at(t.key(k), f"unknown threshold (value {_describe(t.data[k])})",
                             "one of " + ", ".join(sorted(THRESHOLD_KEYS)))
        values[k] = t.float(k)
    t.finish()
    return Thresholds(values=values)


# --------------------------------------------------------------------------- slewing cases (issue 6)

_SLEWING_TABLES = ("hub", "motor", "voltage", "slewing")


def _read_assumptions(top: _Table) -> dict[str, str]:
    """``[assumptions]``: one labeled string per value the source leaves open."""
    t = top.table("assumptions", {})
    out = {k: t.str(k) for k in list(t.data)}
    t.finish()
    return out


def _read_run(t: _Table, base: SlewingRun | None) -> SlewingRun:
    d = base or SlewingRun(t_end=float("nan"))
    t_end = t.float("t_end", d.t_end if base else _MISSING, positive=True)
    out = t.float("output_step", d.output_step, positive=True)
    modes = t.int("rom_modes", d.rom_modes, minimum=1)
    if modes > 8:
        raise t.error("rom_modes", modes, "an integer from 1 to 8")
    nel = t.int("fem_elements", d.fem_elements, minimum=2)
    step = t.float("fem_step", d.fem_step, positive=True)
    if out > t_end:
        raise t.error("output_step", out, f"a step <= t_end = {t_end:g} s")
    ratio = out / step
    if step > out or abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise t.error("fem_step", step, f"a step that divides output_step = {out:g} s")
    t.finish()
    return SlewingRun(t_end=t_end, output_step=out, rom_modes=modes, fem_elements=nel, fem_step=step)


def _read_voltage(t: _Table) -> Voltage:
    kind = t.str("kind", "trapezoid", choices=("trapezoid", "piecewise_linear"))
    if kind == "trapezoid":
        u = t.float("u_max")
        if u == 0.0:
            raise t.error("u_max", u, "a non-zero voltage (V)")
        delay = t.float("delay", 0.0, nonnegative=True)
        up, hold = t.float("ramp_up", positive=True), t.float("hold", 0.0, nonnegative=True)
        down = t.float("ramp_down", positive=True)
        times = [delay, delay + up] + ([delay + up + hold] if hold > 0 else []) + [delay + up + hold + down]
        values = [0.0, u] + ([u] if hold > 0 else []) + [0.0]
    else:
        times = list(t.floats("times", nonnegative=True))
        values = list(t.floats("values"))
        if len(times) < 2 or len(values) != len(times):
            raise t.error("values", values, f"as many values as times ({len(times)} >= 2)")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise t.error("times", times, "strictly increasing times (s)")
        if values[0] != 0.0 or values[-1] != 0.0:
            raise t.error("values", values, "a profile that starts and ends at 0 V (U must be continuous)")
    t.finish()
    return Voltage(kind=kind, times=tuple(times), values=tuple(values))


def _read_paper_reading(t: _Table) -> PaperReading:
    d = PaperReading()
    eps = t.float("epsilon", d.epsilon, nonnegative=True)
    b1 = t.float("beta1_time_scale", d.beta1_time_scale, positive=True)
    f2 = t.str("f2", d.f2, choices=("analogy",))
    x8 = t.str("x8", d.x8, choices=("theta_dot",))
    mm = t.raw("moment_modes", list(d.moment_modes))
    if not (isinstance(mm, (list, tuple)) and len(mm) == 2 and all(v in (1, 2) and not isinstance(v, bool) for v in mm)):
        raise t.error("moment_modes", mm, "two mode numbers (1 or 2) for G and H, e.g. [1, 2] (the print has [1, 1])")
    gain = t.str("voltage_gain", d.voltage_gain, choices=("T/Kb", "c1"))
    t.finish()
    return PaperReading(epsilon=eps, beta1_time_scale=b1, f2=f2, x8=x8, moment_modes=(int(mm[0]), int(mm[1])),
                        voltage_gain=gain)


def _read_slewing(top: _Table, beams: tuple[Beam, ...], damping: Damping) -> dict[str, Any]:
    """The slewing tables, all or none; returns the matching keyword arguments of :class:`Case`."""
    assumptions = _read_assumptions(top)
    present = [k for k in _SLEWING_TABLES if top.has(k)]
    hub_beams = [i for i, b in enumerate(beams) if b.start == "hub"]
    if not present:
        if hub_beams:
            raise top.error_at(f"beams.{hub_beams[0]}.start", "found 'hub'",
                               "'base' or '<beam>.end' (start = 'hub' needs the [hub], [motor], [voltage] and "
                               "[slewing] tables of a slewing case)")
        return {"assumptions": assumptions}
    for k in _SLEWING_TABLES:
        if k not in present:
            raise top.error_at(k, "missing", f"a [{k}] table (a slewing case has [" + "], [".join(_SLEWING_TABLES) + "])")
    if len(beams) != 1 or len(hub_beams) != 1:
        shape = "; ".join(f"{b.name} from {b.start!r}" for b in beams)
        raise top.error_at("beams", f"found {shape}", "exactly one beam with start = 'hub' in a slewing case")
    if damping.model != "none" and damping.c != 0.0:
        raise top.error_at("damping.c", f"found {damping.c!r}",
                           "0 in a slewing case (Table 1: mu = 0; structural damping is not modelled there)")

    h = top.table("hub")
    ratios = h.floats("gear_ratios", (1.0,), positive=True)
    if not ratios:
        raise h.error("gear_ratios", [], "at least one gear ratio")
    hub = Hub(inertia=h.float("inertia", positive=True), radius=h.float("radius", 0.0, nonnegative=True),
              gear_ratios=ratios)
    h.finish()

    m = top.table("motor")
    motor = Motor(resistance=m.float("resistance", positive=True), inductance=m.float("inductance", positive=True),
                  torque_constant=m.float("torque_constant", positive=True),
                  back_emf_constant=m.float("back_emf_constant", positive=True),
                  rotor_inertia=m.float("rotor_inertia", nonnegative=True),
                  viscous_friction=m.float("viscous_friction", 0.0, nonnegative=True))
    m.finish()

    voltage = _read_voltage(top.table("voltage"))

    s = top.table("slewing")
    beam = s.str("beam", beams[0].name)
    if beam != beams[0].name:
        raise s.error("beam", beam, f"the name of the beam clamped to the hub ({beams[0].name!r})")
    full = _read_run(s.table("full"), None)
    fast = _read_run(s.table("fast", {}), full)
    paper = _read_paper_reading(s.table("paper", {}))
    d = Slewing(beam=beam, full=full, fast=fast, paper=paper)
    rtol = s.float("rom_rtol", d.rom_rtol, positive=True, below=1e-3)
    rho = s.float("fem_spectral_radius", d.fem_spectral_radius, nonnegative=True)
    if rho > 1.0:
        raise s.error("fem_spectral_radius", rho, "a number in [0, 1]")
    newton = s.float("fem_newton_tolerance", d.fem_newton_tolerance, positive=True, below=1e-3)
    null = s.bool("null_check", False)
    s.finish()
    slewing = Slewing(beam=beam, full=full, fast=fast, paper=paper, rom_rtol=rtol, fem_spectral_radius=rho,
                      fem_newton_tolerance=newton, null_check=null)
    return {"hub": hub, "motor": motor, "voltage": voltage, "slewing": slewing, "assumptions": assumptions}


def _read_rom(top: _Table) -> RomSettings:
    t = top.table("rom", {})
    d = RomSettings()
    rom = RomSettings(modes=t.int("modes", d.modes, minimum=1),
                      steps_per_period=t.int("steps_per_period", d.steps_per_period, minimum=16),
                      shooting_tol=t.float("shooting_tol", d.shooting_tol, positive=True, below=1.0),
                      max_newton=t.int("max_newton", d.max_newton, minimum=1),
                      settle_periods=t.int("settle_periods", d.settle_periods, minimum=1),
                      max_settle_periods=t.int("max_settle_periods", d.max_settle_periods, minimum=1),
                      output_periods=t.int("output_periods", d.output_periods, minimum=1),
                      credible_slope=t.float("credible_slope", d.credible_slope, positive=True))
    t.finish()
    return rom


def build_case(data: Mapping[str, Any], file: str) -> Case:
    """Validate a raw case dict (already overridden) and return the :class:`Case`."""
    top = _Table(data, "", file)
    head = top.table("case")
    name = head.str("name")
    title = head.str("title", "")
    description = head.str("description", "")
    source = head.str("source", "")
    head.finish()

    mats_t = top.table("materials")
    materials = {k: _read_material(mats_t.table(k), k) for k in list(mats_t.data)}
    mats_t.finish()
    if not materials:
        raise top.error_at("materials", "no material tables", "at least one [materials.<name>] table")
    secs_t = top.table("sections")
    sections = {k: _read_section(secs_t.table(k), k) for k in list(secs_t.data)}
    secs_t.finish()
    if not sections:
        raise top.error_at("sections", "no section tables", "at least one [sections.<name>] table")
    beams = _read_beams(top, materials, sections)

    d = top.table("damping", {})
    damping = Damping(model=d.str("model", "distributed_viscous", choices=("distributed_viscous", "none")),
                      c=d.float("c", 0.0, nonnegative=True))
    d.finish()

    excitation = _read_excitation(top, beams)

    response = None
    if top.has("response"):
        r = top.table("response")
        response = Response(beam=r.str("beam"), point=r.str("point", "end", choices=("end",)),
                            component=r.str("component", "transverse", choices=("transverse",)))
        if response.beam not in [b.name for b in beams]:
            raise r.error("beam", response.beam, "the name of a beam (" + ", ".join(b.name for b in beams) + ")")
        r.finish()
    else:
        top.raw("response", None)

    reference = _read_reference(top)

    g = top.table("gmm", {})
    gmm = GmmSettings(modes=g.int("modes", 8, minimum=1),
                      scan_points_per_root=g.int("scan_points_per_root", 64, minimum=4),
                      quadrature_points=g.int("quadrature_points", 24, minimum=4),
                      panels=g.int("panels", 4, minimum=1))
    g.finish()
    rom = _read_rom(top)

    fem = _read_fem(top, len(beams))
    thresholds = _read_thresholds(top)
    slewing = _read_slewing(top, beams, damping)

    top.finish()

    return Case(name=name, path=file, title=title, description=description, source=source,
                materials=materials, sections=sections, beams=beams, damping=damping,
                excitation=excitation, response=response, reference=reference, gmm=gmm, fem=fem,
                thresholds=thresholds, rom=rom, raw=copy.deepcopy(dict(data)), **slewing)


def load_case(path: str | Path, overrides: Iterable[str] = ()) -> Case:
    """Read, override and validate a case file.

    Parameters
    ----------
    path : str or Path
        The TOML case file.
    overrides : iterable of str
        ``KEY=VALUE`` strings as given to ``--set``.

    Raises
    ------
    CaseError
        On an unreadable file, a TOML syntax error, or any invalid value.
    """
    file = str(path)
    try:
        text = Path(path).read_bytes()
    except OSError as exc:
        raise CaseError(f"{file}: cannot read the case file ({exc.strerror}); expected a readable TOML file") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise CaseError(f"{file}: not UTF-8 text; expected a TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{file}: TOML syntax error ({exc}); expected valid TOML") from None
    data = apply_overrides(data, overrides, file)
    return build_case(data, file)
