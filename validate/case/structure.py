"""The structure of a case: materials, sections, beams (a planar tree: :class:`Beam`), damping, excitation, the response
point and the paper's reference numbers; :func:`tee_roles` recognises the T topology of chen2022.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Mapping

from .reader import REQUIRED, CaseError, CaseWarning, Table, key, read_keys
from .topology import angle_diff, cos_sin_deg, interior_point

if TYPE_CHECKING:
    from .load import Case


# --------------------------------------------------------------------------- plausibility ranges
# Wide but sane: a value outside is a typo or a unit slip, and the models' arithmetic (cosh of
# beta l, det H, exudyn's Newton) breaks down long before the edges of the double range.

#: Young's modulus: soft elastomers (~1e6 Pa) to beyond diamond (1.2e12 Pa)
E_RANGE = (1e5, 1e13, "Pa")
#: density: foams (~10 kg/m^3) to beyond osmium (22590 kg/m^3)
DENSITY_RANGE = (1.0, 1e5, "kg/m^3")
#: section dimensions b, h
SECTION_RANGE = (1e-6, 10.0, "m")
#: beam length: micro-machined cantilevers (3e-6 m in the L-frame's limit tests) to long booms
LENGTH_RANGE = (1e-6, 100.0, "m")
#: the bar wave speed sqrt(E / density) of solid materials, m/s: soft elastomers (30 m/s) to
#: diamond (18500 m/s); outside it the pair E, density is a unit slip, e.g. E = 200e3 (MPa meant:
#: 5 m/s with steel's density) or density = 7.85 (g/cm^3 meant: 160000 m/s)
WAVE_SPEED_RANGE = (10.0, 2.0e4, "m/s")
#: the usual wave speed of structural metals, the target of a suggested unit correction
TYPICAL_WAVE_SPEED = 4000.0
#: distributed viscous damping coefficient c of (13)
DAMPING_RANGE = (0.0, 1e6, "N s/m^2")
#: excitation frequency Omega (also --omega)
OMEGA_RANGE = (1e-3, 1e6, "rad/s")
#: base displacement amplitude w0 (also --w0)
W0_RANGE = (1e-9, 1.0, "m")
#: force level F of a force-driven case (also --w0 there): a micro-newton to a kilonewton
FORCE_RANGE = (1e-9, 1e3, "N")
#: the excitation kinds: base motion, or harmonic point forces
EXCITATION_KINDS = ("base_displacement", "force")
#: beams of a case at most: the GMM's frequency scan, mode count and null spaces grow with them
MAX_BEAMS = 1000
#: below this length-to-height ratio Euler-Bernoulli theory (no shear, no rotary inertia) loses
#: its footing: the first bending frequency's shear correction is ~10 (h / l)^2, 10 % at l / h = 10
SLENDERNESS_MIN = 10.0


# --------------------------------------------------------------------------- dataclasses

@dataclass(frozen=True)
class Material:
    """Isotropic elastic material. ``E`` in Pa, ``density`` in kg/m^3."""

    name: str
    E: float = key(positive=True, within=E_RANGE)
    density: float = key(positive=True, within=DENSITY_RANGE)
    nu: float = key(0.3, nonnegative=True, below=0.5)

    @property
    def G(self) -> float:
        """Shear modulus E / (2 (1 + nu))."""
        return self.E / (2.0 * (1.0 + self.nu))


@dataclass(frozen=True)
class Section:
    """Rectangular cross-section; ``h`` lies in the plane of bending, ``b`` out of it."""

    name: str
    shape: str
    b: float = key(positive=True, within=SECTION_RANGE)
    h: float = key(positive=True, within=SECTION_RANGE)

    @property
    def A(self) -> float:
        return self.b * self.h

    @property
    def I(self) -> float:
        """Second moment of area about the out-of-plane axis, b h^3 / 12."""
        return self.b * self.h**3 / 12.0


@dataclass(frozen=True)
class Beam:
    """One straight beam of the structure, undeformed, its axis at ``direction_deg`` from +x (counter-clockwise).
    ``start`` is ``"base"`` (clamped to the moving base), ``"<beam>.end"`` or, in a case file, ``"<beam>@<s>"``: a point
    of another beam at arc length s (m, or ``"<f>%"`` of its length), which the reader turns into a junction by
    splitting that beam (:func:`split_at_junctions`)."""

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
        """Shear stiffness kappa G A with the rectangle's Timoshenko factor kappa = 5/6."""
        return 5.0 / 6.0 * self.material.G * self.section.A

    @property
    def parent(self) -> str | None:
        if self.start in ("base", "hub"):
            return None
        return self.start.split("@")[0] if "@" in self.start else self.start[: -len(".end")]


#: the separator of a split beam's segment names, "post#1": no user's beam name has it
SEGMENT = "#"


def split_at_junctions(beams, points=()) -> tuple[tuple[Beam, ...], dict[str, tuple[tuple[str, float], ...]],
                                                 dict[str, str]]:
    """The beams with every beam that carries another (or one of ``points``, "<beam>@<s>": a
    point force) at an interior point split there, the segments of each split beam: {beam:
    ((segment, offset of its start along the beam, m), ...)}, and the end "<segment>.end" that
    stands for each of ``points`` (or the ValueError that says why it is not inside its beam).

    The segments of beam P, split at s_1 < ... < s_k, are P#1, ..., P#k, P: collinear beams joined end to end (a rigid
    joint of zero angle: the global modes and the FE see one straight beam with a junction node), the last keeping P's
    name, so that ``"P.end"``, a point mass at it and ``[response] beam = "P"`` keep their meaning. A beam starting at
    ``"P@s_j"`` starts at ``"P#j.end"``.
    """
    cuts: dict[str, list[float]] = {}
    for b in beams:
        point = interior_point(b.start, beams)
        if point is not None:
            cuts.setdefault(point[0], []).append(point[1])
    located, bad = {}, {}
    for p in points:
        try:
            located[p] = interior_point(p, beams)
        except ValueError as exc:            # read_forces reports it under its key
            bad[p] = exc
            continue
        cuts.setdefault(located[p][0], []).append(located[p][1])
    if not cuts:
        return tuple(beams), {}, bad
    rename: dict[tuple[str, float], str] = {}
    out, parts = [], {}
    for b in beams:
        if b.name not in cuts:
            out.append(b)
            continue
        s = sorted(set(cuts[b.name]))
        edges = [0.0, *s, b.length]
        names = [f"{b.name}{SEGMENT}{k + 1}" for k in range(len(s))] + [b.name]
        start = b.start
        for k, name in enumerate(names):
            out.append(replace(b, name=name, length=edges[k + 1] - edges[k], start=start))
            start = f"{name}.end"
        for k, sk in enumerate(s):
            rename[(b.name, sk)] = names[k]
        parts[b.name] = tuple(zip(names, edges[:-1]))
    final = []
    for b in out:
        point = interior_point(b.start, beams)
        final.append(b if point is None else replace(b, start=f"{rename[point]}.end"))
    return tuple(final), parts, {**bad, **{p: f"{rename[pt]}.end" for p, pt in located.items()}}


@dataclass(frozen=True)
class Damping:
    """Damping model: ``distributed_viscous``, the paper's (13), a force -c v_dot per unit length on every beam's
    transverse velocity relative to the base, or ``none``, c = 0 (a non-zero c is rejected: every model uses c)."""

    model: str = key("distributed_viscous", choices=("distributed_viscous", "none"))
    c: float = key(0.0, nonnegative=True, within=DAMPING_RANGE)


@dataclass(frozen=True)
class SteadyPoint:
    omega: float
    w0: float
    label: str = ""


@dataclass(frozen=True)
class PeriodDoublingStudy:
    """``[excitation.period_doubling]``: where a report traces the Omega-periodic orbits on
    harmonics of Omega / 2 with their period doublings and the period-2 branches (a 2:1 internal
    resonance): the force-response curve at ``omega`` over the levels ``level_range``, and the
    frequency-response curve at the level ``level`` over ``omega_range`` (default the sweep)."""

    omega: float
    level: float
    level_range: tuple[float, float]
    omega_range: tuple[float, float]


@dataclass(frozen=True)
class PointForce:
    """One harmonic point force F a cos(Omega t + phase) along the fixed in-plane unit vector at
    ``direction_deg`` from +x, at the end of beam (or segment) ``beam``; F is the case's force
    level (points, sweeps, ``--w0``), ``amplitude`` a its weight. ``at`` is the case file's text."""

    beam: str
    amplitude: float
    direction_deg: float
    phase_deg: float
    at: str

    @property
    def direction(self) -> tuple[float, float]:
        return cos_sin_deg(self.direction_deg)

    @property
    def phasor(self) -> complex:
        """a exp(i phase): the force is Re(F a exp(i phase) exp(i Omega t)) along ``direction``."""
        c, s = cos_sin_deg(self.phase_deg)
        return self.amplitude * complex(c, s)


@dataclass(frozen=True)
class Excitation:
    """Harmonic base motion ws(t) = w0 cos(Omega t) along the in-plane unit vector at ``direction_deg`` from +x (the
    axis of beam ``along``, or any direction the case gives as an angle or a vector; ``along`` is then None); or, for
    ``kind = "force"``, the point forces ``forces`` (the base held), whose level F takes w0's place in ``w0`` and in the
    points: the level, w0 (m) or F (N), is the one amplitude parameter of every point, curve and ``--w0``."""

    kind: str
    along: str | None
    w0: tuple[float, ...]
    omega: tuple[float, ...]
    points: tuple[SteadyPoint, ...] = ()
    sweep: tuple[float, float] | None = None
    direction_deg: float = 0.0
    forces: tuple[PointForce, ...] = ()
    period_doubling: PeriodDoublingStudy | None = None

    @property
    def direction(self) -> tuple[float, float]:
        """The unit vector of the base motion in the base frame (exact at multiples of 90 deg)."""
        return cos_sin_deg(self.direction_deg)

    @property
    def is_force(self) -> bool:
        return self.kind == "force"

    @property
    def level(self) -> tuple[str, str]:
        """(name, unit) of the excitation level: ("w0", "m") or ("F", "N")."""
        return ("F", "N") if self.is_force else ("w0", "m")


def level_text(value, force: bool = False, mm: bool = False) -> str:
    """The excitation level as a person reads it: "w0 = 0.8 mm" (``mm``) or "w0 = 0.0008 m" of
    base motion, "F = 0.004 N" of point forces (:attr:`Excitation.level`)."""
    if force:
        return f"F = {float(value):g} N"
    return f"w0 = {1e3 * float(value):g} mm" if mm else f"w0 = {float(value):g} m"


@dataclass(frozen=True)
class Response:
    beam: str = key()
    point: str = key("end", choices=("end",))
    component: str = key("transverse", choices=("transverse",))

    @property
    def label(self) -> str:
        """The response point as the report names it, e.g. "the beam2 tip (transverse)"."""
        return f"the {self.beam} {'tip' if self.point == 'end' else self.point} ({self.component})"


@dataclass(frozen=True)
class Reference:
    """Numbers the paper reports, kept with their source so every comparison can cite it."""

    source: str = key("")
    frequencies_gmm: tuple[float, ...] = key((), positive=True)
    frequencies_fem: tuple[float, ...] = key((), positive=True)
    notes: str = key("")
    steady_state: Mapping[str, float] = field(default_factory=dict)


# --------------------------------------------------------------------------- topology

@dataclass(frozen=True)
class TeeRoles:
    """The T topology of chen2022 as indices into ``case.beams``: ``trunk`` (beam 1, clamped to the base), ``down``
    (beam 2, at trunk direction - 90 deg) and ``up`` (beam 3, at + 90 deg), both leaving the trunk's far end."""

    trunk: int
    down: int
    up: int

    @property
    def order(self) -> tuple[int, int, int]:
        """Beam indices in the paper's numbering (beam 1, beam 2, beam 3)."""
        return (self.trunk, self.down, self.up)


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
    rel = {i: angle_diff(case.beams[i].direction_deg, case.beams[trunk].direction_deg) for i in kids}
    down = [i for i in kids if abs(rel[i] + 90.0) < 1e-9]
    up = [i for i in kids if abs(rel[i] - 90.0) < 1e-9]
    if len(down) != 1 or len(up) != 1:
        raise unsupported
    return TeeRoles(trunk=trunk, down=down[0], up=up[0])


def read_material(t: Table, name: str) -> Material:
    m = read_keys(t, Material, name=name)
    slip = unit_slip(m)
    if slip:
        warnings.warn(CaseWarning(f"{t.file}: {t.key('E')}, {t.key('density')}: {slip}"), stacklevel=3)
    return m


def unit_slip(m: Material) -> str | None:
    """The likely unit slip of a material whose bar wave speed sqrt(E / density) is outside
    :data:`WAVE_SPEED_RANGE`, or None: E in kPa, MPa or GPa, or density in g/cm^3, whichever
    correction brings the wave speed nearest :data:`TYPICAL_WAVE_SPEED`."""
    c = math.sqrt(m.E / m.density)
    low, high, unit = WAVE_SPEED_RANGE
    if low <= c <= high:
        return None
    fixes = [(f"E in {u}? ({m.E:g} {u} = {m.E * f:g} Pa)", c * math.sqrt(f)) for u, f in
             (("kPa", 1e3), ("MPa", 1e6), ("GPa", 1e9))]
    fixes.append((f"density in g/cm^3? ({m.density:g} g/cm^3 = {m.density * 1e3:g} kg/m^3)", c / math.sqrt(1e3)))
    plausible = [(text, v) for text, v in fixes if low <= v <= high]
    guess = min(plausible, key=lambda p: abs(math.log(p[1] / TYPICAL_WAVE_SPEED)))[0] if plausible else \
        "check the units of both (Pa, kg/m^3)"
    return (f"E = {m.E:g} Pa and density = {m.density:g} kg/m^3 give a bar wave speed sqrt(E/density) = "
            f"{c:.3g} m/s, outside the {low:g}..{high:g} {unit} of solid materials: {guess}")


def read_section(t: Table, name: str) -> Section:
    return read_keys(t, Section, name=name, shape=t.str("shape", "rectangle", choices=("rectangle",)))


def read_beams(top: Table, materials, sections) -> tuple[Beam, ...]:
    beams: list[Beam] = []
    stubby: list[tuple[str, str, float]] = []        # (key, beam, l / h) of beams that are not slender
    tables = top.tables("beams")
    if len(tables) > MAX_BEAMS:
        raise top.error_at("beams", f"{len(tables)} [[beams]] entries",
                           f"at most {MAX_BEAMS} beams (the global mode method's scan and null spaces grow "
                           "with the number of beams: the modal analysis of a 1000-beam chain takes 100 s)")
    for t in tables:
        name = t.str("name")
        if not name or not name.replace("_", "").replace("-", "").isalnum():
            raise t.error("name", name, "a non-empty name of letters, digits, '_' or '-'")
        if name in [b.name for b in beams]:
            raise t.error("name", name, "a name not used by another beam")
        length = t.float("length", positive=True, within=LENGTH_RANGE)
        mat = t.str("material")
        if mat not in materials:
            raise t.error("material", mat, "one of the [materials] tables: " + ", ".join(materials))
        sec = t.str("section")
        if sec not in sections:
            raise t.error("section", sec, "one of the [sections] tables: " + ", ".join(sections))
        start = t.str("start")
        direction = t.float("direction_deg", within=(-360.0, 360.0, "deg"))
        t.finish()
        if length / sections[sec].h < SLENDERNESS_MIN:
            stubby.append((t.key("length"), name, length / sections[sec].h))
        beams.append(Beam(name=name, length=length, material=materials[mat], section=sections[sec],
                          start=start, direction_deg=direction))
    if not beams:
        raise top.error_at("beams", "no [[beams]] entries", "at least one beam")
    if stubby:
        which = ", ".join(f"{key} ({name!r}): length / h = {ratio:.3g}" for key, name, ratio in stubby)
        warnings.warn(CaseWarning(
            f"{top.file}: {which} < {SLENDERNESS_MIN:g}: not slender; Euler-Bernoulli theory (the GMM, fem "
            "element 'ancf') neglects shear and rotary inertia, which matter here (fem element 'beam2d' "
            "includes them)"), stacklevel=2)
    names = [b.name for b in beams]
    for i, b in enumerate(beams):
        key = f"beams.{i}.start"
        if b.start == "base" or b.start == "hub":
            continue
        if "@" in b.start:
            try:
                interior_point(b.start, beams)
            except ValueError as exc:
                raise top.error_at(key, f"found {b.start!r}", str(exc)) from None
        elif not b.start.endswith(".end"):
            raise top.error_at(key, f"found {b.start!r}", "'base', '<beam>.end' or '<beam>@<s>'")
        parent = b.parent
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


def read_excitation(top: Table, beams, where: Mapping | None = None) -> Excitation | None:
    """``[excitation]``; ``where`` maps an interior force point "<beam>@<s>" to the end of the
    segment the beam was split into there (:func:`split_at_junctions`)."""
    if not top.has("excitation"):
        top.raw("excitation", None)
        return None
    t = top.table("excitation")
    kind = t.str("kind", "base_displacement", choices=EXCITATION_KINDS)
    level, rng = ("F", FORCE_RANGE) if kind == "force" else ("w0", W0_RANGE)
    other = "w0" if kind == "force" else "F"
    along, direction = read_direction(t, beams)
    if t.has(other):
        raise t.error(other, t.raw(other), f"'{level}' for kind = {kind!r} (the excitation level in {rng[2]})")
    w0 = t.floats(level, (), positive=True, within=rng)
    omega = t.floats("omega", (), positive=True, within=OMEGA_RANGE)
    points = []
    for p in t.tables("points", []):
        if p.has(other):
            raise p.error(other, p.raw(other), f"'{level}' for kind = {kind!r} (the excitation level in {rng[2]})")
        points.append(SteadyPoint(omega=p.float("omega", positive=True, within=OMEGA_RANGE),
                                  w0=p.float(level, positive=True, within=rng),
                                  label=p.str("label", "")))
        p.finish()
    sweep = t.floats("sweep", None, positive=True, length=2, within=OMEGA_RANGE)
    if sweep is not None and not sweep[0] < sweep[1]:
        raise t.error("sweep", list(sweep), "[low, high] with low < high (rad/s)")
    forces = read_forces(t, beams, where or {}) if kind == "force" else ()
    if kind != "force" and t.has("forces"):
        raise t.error("forces", "[[excitation.forces]]", "kind = \"force\" for point forces (this case moves its base)")
    study = read_period_doubling(t, level, rng, sweep) if t.has("period_doubling") else None
    t.finish()
    return Excitation(kind=kind, along=along, w0=w0, omega=omega, points=tuple(points), sweep=sweep,
                      direction_deg=direction, forces=forces, period_doubling=study)


def read_period_doubling(t: Table, level: str, rng, sweep) -> PeriodDoublingStudy:
    """``[excitation.period_doubling]``: omega (rad/s), the level (w0 or F) of the frequency
    response, ``<level>_range`` [low, high] of the force response, [omega_range] (the sweep)."""
    p = t.table("period_doubling")
    omega = p.float("omega", positive=True, within=OMEGA_RANGE)
    value = p.float(level, positive=True, within=rng)
    key = f"{level}_range"
    span = p.floats(key, length=2, positive=True, within=rng)
    if not span[0] < span[1]:
        raise p.error(key, list(span), f"[low, high] with low < high ({rng[2]})")
    omega_range = p.floats("omega_range", sweep, length=2, positive=True, within=OMEGA_RANGE)
    if omega_range is None or not omega_range[0] < omega_range[1]:
        raise p.error("omega_range", None if omega_range is None else list(omega_range),
                      "[low, high] with low < high (rad/s), or an [excitation] sweep")
    p.finish()
    return PeriodDoublingStudy(omega=omega, level=value, level_range=tuple(span), omega_range=tuple(omega_range))


def force_points(data: Mapping[str, Any]) -> list[str]:
    """The interior points "<beam>@<s>" of the raw ``[[excitation.forces]]`` (cut there before
    the case is read; a malformed entry is reported by :func:`read_forces`)."""
    ex = data.get("excitation")
    forces = ex.get("forces") if isinstance(ex, Mapping) else None
    if not isinstance(forces, list):
        return []
    return [f["at"] for f in forces if isinstance(f, Mapping) and isinstance(f.get("at"), str) and "@" in f["at"]]


def read_forces(t: Table, beams, where: Mapping) -> tuple[PointForce, ...]:
    """``[[excitation.forces]]``: ``at`` a beam end "<beam>.end" or an interior point
    "<beam>@<s>" (s in m or "<f>%"), ``direction`` (deg from +x, a vector [x, y] or a beam's
    name: its axis), ``amplitude`` (the weight a, default 1) and ``phase`` (deg, default 0)."""
    names = [b.name for b in beams]
    out = []
    tables = t.tables("forces", [])
    if not tables:
        raise t.error("forces", "none", "at least one [[excitation.forces]] table for kind = \"force\"")
    for f in tables:
        at = f.str("at")
        if "@" in at:
            end = where.get(at, "")
            if isinstance(end, ValueError):
                raise f.error("at", at, str(end))
        else:
            end = at
        beam = end[: -len(".end")] if end.endswith(".end") else None
        if beam not in names:
            raise f.error("at", at, "'<beam>.end' or '<beam>@<s>' naming an existing beam ("
                          + ", ".join(n for n in names if SEGMENT not in n) + ")")
        _, direction = read_direction(f, beams, key="direction")
        amplitude = f.float("amplitude", 1.0, within=(-1e6, 1e6, "(the weight of the force level)"))
        if amplitude == 0:
            raise f.error("amplitude", amplitude, "a weight other than 0 (the force is amplitude x F)")
        phase = f.float("phase", 0.0, within=(-360.0, 360.0, "deg"))
        f.finish()
        out.append(PointForce(beam=beam, amplitude=amplitude, direction_deg=direction, phase_deg=phase, at=at))
    return tuple(out)


def read_direction(t: Table, beams, key: str = "along") -> tuple[str | None, float]:
    """(beam, direction in deg from +x) of ``key``: a beam's name (its axis; ``along`` defaults to the first beam's, any
    other key is required), an angle in deg from +x, or an in-plane vector [x, y] (normalized; beam None for both)."""
    value = t.raw(key, beams[0].name if key == "along" else REQUIRED)
    if isinstance(value, str):
        if value not in [b.name for b in beams]:
            raise t.error(key, value, "the name of a beam, an angle in deg from +x, or a vector [x, y]")
        return value, next(b.direction_deg for b in beams if b.name == value)
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        return None, float(value)
    if (isinstance(value, list) and len(value) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                            and math.isfinite(v) for v in value)
            and math.hypot(*value) > 0):
        x, y = (float(v) for v in value)
        if x == 0 or y == 0:                 # an axis given as a vector is that axis, exactly
            return None, (90.0 if y > 0 else -90.0) if x == 0 else (0.0 if x > 0 else 180.0)
        return None, math.degrees(math.atan2(y, x))
    raise t.error(key, value, "the name of a beam, an angle in deg from +x, or a vector [x, y] that is not zero")


def read_reference(top: Table) -> Reference:
    t = top.table("reference", {})
    ss_t = t.table("steady_state", {})
    steady = {k: ss_t.float(k) for k in list(ss_t.data)}
    ss_t.finish()
    return read_keys(t, Reference, steady_state=steady)


def _read_named(top: Table, key: str, what: str, read) -> dict:
    """The ``[<key>.<name>]`` tables, each by ``read(table, name)``; at least one."""
    t = top.table(key)
    out = {k: read(t.table(k), k) for k in list(t.data)}
    t.finish()
    if not out:
        raise top.error_at(key, f"no {what} tables", f"at least one [{key}.<name>] table")
    return out


def read_materials(top: Table) -> dict[str, Material]:
    return _read_named(top, "materials", "material", read_material)


def read_sections(top: Table) -> dict[str, Section]:
    return _read_named(top, "sections", "section", read_section)


def read_damping(top: Table) -> Damping:
    d = top.table("damping", {})
    damping = read_keys(d, Damping, finish=False)
    if damping.model == "none" and damping.c != 0.0:
        raise d.error("c", damping.c, "0 (or no c) with model = 'none', or model = 'distributed_viscous' for c > 0")
    d.finish()
    return damping


def read_response(top: Table, beams) -> Response | None:
    if not top.has("response"):
        top.raw("response", None)
        return None
    r = top.table("response")
    response = read_keys(r, Response, finish=False)
    if response.beam not in [b.name for b in beams]:
        raise r.error("beam", response.beam, "the name of a beam (" + ", ".join(b.name for b in beams) + ")")
    r.finish()
    return response
