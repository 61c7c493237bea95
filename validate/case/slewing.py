"""The schema of the slewing-beam cases (balthazar2004): ``[hub]``, ``[motor]``, ``[voltage]``,
``[slewing]`` (with ``[slewing.full]``, ``[slewing.fast]``, ``[slewing.paper]``) and
``[assumptions]`` (all four of the first tables or none; one beam with ``start = "hub"``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .reader import REQUIRED, Table
from .structure import Beam, Damping


# plausible ranges of the drive (cases/README.md), laboratory motors to industrial drives
VOLTAGE_RANGE = (-1e4, 1e4, "V")
TIME_RANGE = (0.0, 1e4, "s")
INERTIA_RANGE = (1e-9, 1e6, "kg m^2")

@dataclass(frozen=True)
class Hub:
    """``[hub]`` of a slewing case, the rigid slewing axis the beam is clamped to: ``inertia`` the
    paper's I_shaft (kg m^2, about the axis, without the motor rotor), ``radius`` the distance from
    the axis to the clamped root (m), ``gear_ratios`` the values of Ng to run (the rotor turns Ng
    theta)."""

    inertia: float
    radius: float = 0.0
    gear_ratios: tuple[float, ...] = (1.0,)


@dataclass(frozen=True)
class Motor:
    """``[motor]``: armature-controlled DC motor (Table 1 of balthazar2004): resistance R_a (ohm),
    inductance L_m (H), torque_constant K_t (N m/A), back_emf_constant K_b (V s/rad), rotor_inertia
    I_motor (kg m^2), viscous_friction C_m (N m s/rad, on the motor shaft: Ng^2 C_m on the hub)."""

    resistance: float
    inductance: float
    torque_constant: float
    back_emf_constant: float
    rotor_inertia: float
    viscous_friction: float


@dataclass(frozen=True)
class Voltage:
    """``[voltage]``: the prescribed terminal voltage U(t), piecewise linear through
    (``times``, ``values``) and 0 V outside them (the paper's Fig. 2 is missing): built from
    ``u_max``, ``delay``, ``ramp_up``, ``hold``, ``ramp_down`` with ``kind = "trapezoid"``, given
    as ``times`` and ``values`` with ``kind = "piecewise_linear"``."""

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
    """One run profile of ``[slewing.full]`` / ``[slewing.fast]``: ``t_end`` simulated time (s),
    ``output_step`` sampling of every channel (s), ``rom_modes`` n of the derived ROM (b),
    ``fem_elements`` Beam2D elements along the beam, ``fem_step`` fixed step of exudyn's
    generalized-alpha integrator (s)."""

    t_end: float
    output_step: float = 1e-3
    rom_modes: int = 3
    fem_elements: int = 16
    fem_step: float = 2.5e-4


@dataclass(frozen=True)
class PaperReading:
    """``[slewing.paper]``: how ROM (a) reads what balthazar2004 leaves open or misprints:
    ``epsilon`` bookkeeping parameter of the cubic terms (1: they count fully), ``beta1_time_scale``
    the 1.8780 of the printed T, ``f2`` "analogy" (f1 with c -> d, the only reading available),
    ``x8`` "theta_dot" (the x8 of f1 is the hub rate x6), ``moment_modes`` which phi_k''(0) build
    G and H ((1, 2); the print has (1, 1)), ``voltage_gain`` the coefficient of U in the x7
    equation, "T/Kb" (dimensionally consistent with g1, g2, g4) or "c1" (as printed, 0.570157)."""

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


_SLEWING_TABLES = ("hub", "motor", "voltage", "slewing")


def _read_assumptions(top: Table) -> dict[str, str]:
    """``[assumptions]``: one labeled string per value the source leaves open."""
    t = top.table("assumptions", {})
    out = {k: t.str(k) for k in list(t.data)}
    t.finish()
    return out


def _read_run(t: Table, base: SlewingRun | None) -> SlewingRun:
    d = base or SlewingRun(t_end=float("nan"))
    t_end = t.float("t_end", d.t_end if base else REQUIRED, positive=True, within=(1e-3, 1e4, "s"))
    out = t.float("output_step", d.output_step, positive=True, within=(1e-7, 1e3, "s"))
    modes = t.int("rom_modes", d.rom_modes, minimum=1)
    if modes > 8:
        raise t.error("rom_modes", modes, "an integer from 1 to 8")
    nel = t.int("fem_elements", d.fem_elements, minimum=2, maximum=10000)
    step = t.float("fem_step", d.fem_step, positive=True, within=(1e-7, 1.0, "s"))
    if out > t_end:
        raise t.error("output_step", out, f"a step <= t_end = {t_end:g} s")
    ratio = out / step
    if step > out or abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise t.error("fem_step", step, f"a step that divides output_step = {out:g} s")
    t.finish()
    return SlewingRun(t_end=t_end, output_step=out, rom_modes=modes, fem_elements=nel, fem_step=step)


def _read_voltage(t: Table) -> Voltage:
    kind = t.str("kind", "trapezoid", choices=("trapezoid", "piecewise_linear"))
    if kind == "trapezoid":
        u = t.float("u_max", within=VOLTAGE_RANGE)
        if u == 0.0:
            raise t.error("u_max", u, "a non-zero voltage (V)")
        delay = t.float("delay", 0.0, nonnegative=True, within=TIME_RANGE)
        up, hold = (t.float("ramp_up", positive=True, within=TIME_RANGE),
                    t.float("hold", 0.0, nonnegative=True, within=TIME_RANGE))
        down = t.float("ramp_down", positive=True, within=TIME_RANGE)
        times = [delay, delay + up] + ([delay + up + hold] if hold > 0 else []) + [delay + up + hold + down]
        values = [0.0, u] + ([u] if hold > 0 else []) + [0.0]
    else:
        times = list(t.floats("times", nonnegative=True, within=TIME_RANGE))
        values = list(t.floats("values", within=VOLTAGE_RANGE))
        if len(times) < 2 or len(values) != len(times):
            raise t.error("values", values, f"as many values as times ({len(times)} >= 2)")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise t.error("times", times, "strictly increasing times (s)")
        if values[0] != 0.0 or values[-1] != 0.0:
            raise t.error("values", values, "a profile that starts and ends at 0 V (U must be continuous)")
    t.finish()
    return Voltage(kind=kind, times=tuple(times), values=tuple(values))


def _read_paper_reading(t: Table) -> PaperReading:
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


def read_slewing(top: Table, beams: tuple[Beam, ...], damping: Damping) -> dict[str, Any]:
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
    ratios = h.floats("gear_ratios", (1.0,), positive=True, within=(1e-3, 1e4, ""))
    if not ratios:
        raise h.error("gear_ratios", [], "at least one gear ratio")
    hub = Hub(inertia=h.float("inertia", positive=True, within=INERTIA_RANGE),
              radius=h.float("radius", 0.0, nonnegative=True, within=(0.0, 100.0, "m")),
              gear_ratios=ratios)
    h.finish()

    m = top.table("motor")
    motor = Motor(resistance=m.float("resistance", positive=True, within=(1e-6, 1e6, "ohm")),
                  inductance=m.float("inductance", positive=True, within=(1e-9, 10.0, "H")),
                  torque_constant=m.float("torque_constant", positive=True, within=(1e-6, 1e3, "N m/A")),
                  back_emf_constant=m.float("back_emf_constant", positive=True, within=(1e-6, 1e3, "V s/rad")),
                  rotor_inertia=m.float("rotor_inertia", nonnegative=True, within=(0.0, 1e6, "kg m^2")),
                  viscous_friction=m.float("viscous_friction", 0.0, nonnegative=True, within=(0.0, 1e6, "N m s/rad")))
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
