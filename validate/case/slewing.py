"""The schema of the slewing-beam cases (balthazar2004): ``[hub]``, ``[motor]``, ``[voltage]``,
``[slewing]`` (with ``[slewing.full]``, ``[slewing.fast]``, ``[slewing.paper]``) and
``[assumptions]`` (all four of the first tables or none; one beam with ``start = "hub"``).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from .reader import Table, key, read_keys
from .structure import Beam, Damping


# plausible ranges of the drive (cases/README.md), laboratory motors to industrial drives
VOLTAGE_RANGE = (-1e4, 1e4, "V")
TIME_RANGE = (0.0, 1e4, "s")
INERTIA_RANGE = (1e-9, 1e6, "kg m^2")

@dataclass(frozen=True)
class Hub:
    """``[hub]`` of a slewing case, the rigid slewing axis the beam is clamped to: ``inertia`` the paper's I_shaft
    (kg m^2, about the axis, without the motor rotor), ``radius`` the distance from the axis to the clamped root (m),
    ``gear_ratios`` the values of Ng to run (the rotor turns Ng theta)."""

    inertia: float = key(positive=True, within=INERTIA_RANGE)
    radius: float = key(0.0, nonnegative=True, within=(0.0, 100.0, "m"))
    gear_ratios: tuple[float, ...] = (1.0,)


@dataclass(frozen=True)
class Motor:
    """``[motor]``: armature-controlled DC motor (Table 1 of balthazar2004): resistance R_a (ohm),
    inductance L_m (H), torque_constant K_t (N m/A), back_emf_constant K_b (V s/rad), rotor_inertia
    I_motor (kg m^2), viscous_friction C_m (N m s/rad, on the motor shaft: Ng^2 C_m on the hub)."""

    resistance: float = key(positive=True, within=(1e-6, 1e6, "ohm"))
    inductance: float = key(positive=True, within=(1e-9, 10.0, "H"))
    torque_constant: float = key(positive=True, within=(1e-6, 1e3, "N m/A"))
    back_emf_constant: float = key(positive=True, within=(1e-6, 1e3, "V s/rad"))
    rotor_inertia: float = key(nonnegative=True, within=(0.0, 1e6, "kg m^2"))
    viscous_friction: float = key(0.0, nonnegative=True, within=(0.0, 1e6, "N m s/rad"))


@dataclass(frozen=True)
class Voltage:
    """``[voltage]``: the prescribed terminal voltage U(t), piecewise linear through (``times``, ``values``) and 0 V
    outside them (the paper's Fig. 2 is missing): built from ``u_max``, ``delay``, ``ramp_up``, ``hold``, ``ramp_down``
    with ``kind = "trapezoid"``, given as ``times`` and ``values`` with ``kind = "piecewise_linear"``."""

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
    """One run profile of ``[slewing.full]`` / ``[slewing.fast]``: ``t_end`` simulated time (s), ``output_step``
    sampling of every channel (s), ``rom_modes`` n of the derived ROM (b), ``fem_elements`` Beam2D elements along the
    beam, ``fem_step`` fixed step of exudyn's generalized-alpha integrator (s)."""

    t_end: float = key(positive=True, within=(1e-3, 1e4, "s"))
    output_step: float = key(1e-3, positive=True, within=(1e-7, 1e3, "s"))
    rom_modes: int = key(3, minimum=1, check=lambda n: "an integer from 1 to 8" if n > 8 else None)
    fem_elements: int = key(16, minimum=2, maximum=10000)
    fem_step: float = key(2.5e-4, positive=True, within=(1e-7, 1.0, "s"))


@dataclass(frozen=True)
class PaperReading:
    """``[slewing.paper]``: how ROM (a) reads what balthazar2004 leaves open or misprints: ``epsilon`` bookkeeping
    parameter of the cubic terms (1: they count fully), ``beta1_time_scale`` the 1.8780 of the printed T, ``f2``
    "analogy" (f1 with c -> d, the only reading available), ``x8`` "theta_dot" (the x8 of f1 is the hub rate x6),
    ``moment_modes`` which phi_k''(0) build G and H ((1, 2); the print has (1, 1)), ``voltage_gain`` the coefficient of
    U in the x7 equation, "T/Kb" (dimensionally consistent with g1, g2, g4) or "c1" (as printed, 0.570157)."""

    epsilon: float = key(1.0, nonnegative=True)
    beta1_time_scale: float = key(1.8780, positive=True)
    f2: str = key("analogy", choices=("analogy",))
    x8: str = key("theta_dot", choices=("theta_dot",))
    moment_modes: tuple[int, int] = key((1, 2), check=lambda mm: None if isinstance(mm, (list, tuple)) and len(mm) == 2
                                        and all(v in (1, 2) and not isinstance(v, bool) for v in mm) else
                                        "two mode numbers (1 or 2) for G and H, e.g. [1, 2] (the print has [1, 1])")
    voltage_gain: str = key("T/Kb", choices=("T/Kb", "c1"))


@dataclass(frozen=True)
class Slewing:
    """``[slewing]``: which beam slews, run profiles and the reading of the printed model."""

    beam: str
    full: SlewingRun
    fast: SlewingRun
    paper: PaperReading
    rom_rtol: float = key(1e-10, positive=True, below=1e-3)
    fem_spectral_radius: float = key(0.9, nonnegative=True,
                                     check=lambda r: "a number in [0, 1]" if r > 1.0 else None)
    fem_newton_tolerance: float = key(1e-12, positive=True, below=1e-3)
    null_check: bool = key(False)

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
    run = read_keys(t, SlewingRun, base, finish=False)
    out, step = run.output_step, run.fem_step
    if out > run.t_end:
        raise t.error("output_step", out, f"a step <= t_end = {run.t_end:g} s")
    ratio = out / step
    if step > out or abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise t.error("fem_step", step, f"a step that divides output_step = {out:g} s")
    t.finish()
    return run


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
    paper = read_keys(t, PaperReading)
    return replace(paper, moment_modes=tuple(int(v) for v in paper.moment_modes))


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
    hub = read_keys(h, Hub, gear_ratios=ratios)

    motor = read_keys(top.table("motor"), Motor)
    voltage = _read_voltage(top.table("voltage"))

    s = top.table("slewing")
    beam = s.str("beam", beams[0].name)
    if beam != beams[0].name:
        raise s.error("beam", beam, f"the name of the beam clamped to the hub ({beams[0].name!r})")
    full = _read_run(s.table("full"), None)
    fast = _read_run(s.table("fast", {}), full)
    paper = _read_paper_reading(s.table("paper", {}))
    slewing = read_keys(s, Slewing, beam=beam, full=full, fast=fast, paper=paper)
    return {"hub": hub, "motor": motor, "voltage": voltage, "slewing": slewing, "assumptions": assumptions}
