"""Run profiles: how much computation a report or check spends on a case.

``fast`` is what CI runs on a clean clone (well under 10 minutes on 2 cores): a coarse but
converged FE mesh and step, FE transients started on a ROM orbit, ROM sweeps and response curves
only at the w0 of the steady points, and Beam2D (~500x the corotational model's cost) over the
overlay's short window only. ``full`` converges everything. Every field that changes a number is
in the cache key of what it produces, so switching profiles never reads the other's results.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any, Iterable, Mapping

from .case import ELEMENTS, MODELS, parse_value
from .errors import UserError


@dataclass(frozen=True)
class Profile:
    """Settings of one profile (every field that changes a number is in its results' cache keys)."""

    name: str
    description: str
    #: global modes in every ROM (the paper: at least 4, section 6)
    rom_modes: int = 4
    #: sample points per beam for mode shapes (MAC)
    shape_points: int = 41
    #: keyword overrides for ``fem.modal.fem_modal`` and ``fem.transient.fem_response`` (empty: ``[fem]``)
    fe_modal: Mapping[str, Any] = field(default_factory=dict)
    fe_response: Mapping[str, Any] = field(default_factory=dict)
    #: excitation periods an FE steady-state run simulates after starting on the ROM orbit
    fe_periods: int = 40
    #: the ROM whose orbit starts the FE runs (the Lagrangian model's state maps onto the FE nodes without a jump)
    fe_start: str = "LAGRANGE"
    #: frequencies per ROM frequency sweep (each direction)
    sweep_points: int = 41
    #: the ROM sweeps by harmonic balance with continuation ("hb") or by shooting along the grid (the cross-check)
    sweep_method: str = "hb"
    #: the ROM sweeps at the w0 of the steady points only ("points") or at every ``[excitation] w0`` ("all")
    sweep_w0: str = "points"
    #: run each formulation again with twice the elements and half the step (its own error)
    fe_refine: bool = False
    #: the FE formulations compared side by side with the case's own (:mod:`validate.formulations`)
    fe_formulations: tuple[str, ...] = ELEMENTS
    #: excitation periods of every formulation's run from the same ROM orbit (the overlay)
    fe_formulation_window: int = 2
    #: formulations that get only their frequencies and the window run (the expensive ones)
    fe_formulation_window_only: tuple[str, ...] = ()
    #: points of the FE curve where transients from the ROM orbit verify which stable orbit attracts (0: none)
    fe_verify_points: int = 5
    #: of those, the first where exudyn's ANCF transient runs too (~20x the corotational cost)
    fe_verify_ancf: int = 5
    tweaks: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """The name, with the ``--profile-set`` tweaks if any."""
        return self.name + (f" ({', '.join(self.tweaks)})" if self.tweaks else "")


PROFILES = {
    "fast": Profile(
        name="fast",
        description="CI profile: the case's points, the response curves at their w0, the FE formulations' "
                    "transients from the ROM orbit side by side (Beam2D over a two-period window only), the FE "
                    "curve verified by transients at 5 points (ANCF at the peak)",
        fe_periods=40, sweep_points=41, sweep_w0="points", fe_refine=True,
        fe_formulation_window=2, fe_formulation_window_only=("beam2d",), fe_verify_ancf=1),
    "full": Profile(
        name="full",
        description="converged everything: longer FE transients, ROM sweeps and response curves at every w0 "
                    "of the case, every FE formulation run to its steady state with its refinement",
        fe_periods=120, sweep_points=81, sweep_w0="all", fe_refine=True,
        fe_formulation_window=4, fe_formulation_window_only=()),
}


def _check_tweak(item: str, key: str, value: Any) -> Any:
    # the integer fields' ceilings: beyond them a report runs for hours (ROM modes: the ROMs' own 1..8)
    high = {"rom_modes": 8, "shape_points": 10001, "sweep_points": 10000, "fe_periods": 10000,
            "fe_formulation_window": 1000, "fe_verify_points": 50, "fe_verify_ancf": 50}.get(key)
    if high is not None:
        low = 2 if key == "sweep_points" else 0 if key.startswith("fe_verify") else 1
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise UserError(f"--profile-set {item!r}: {key} must be an integer >= {low} and <= {high}")
    elif key == "fe_start":
        if value not in MODELS:
            raise UserError(f"--profile-set {item!r}: {key} must be one of {', '.join(MODELS)}")
    elif key in ("sweep_method", "sweep_w0"):
        choices = ("hb", "shooting") if key == "sweep_method" else ("points", "all")
        if value not in choices:
            raise UserError(f"--profile-set {item!r}: {key} must be {choices[0]!r} or {choices[1]!r}")
    elif key in ("fe_formulations", "fe_formulation_window_only"):
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or any(v not in ELEMENTS for v in value):
            raise UserError(f"--profile-set {item!r}: {key} must be a list of {', '.join(ELEMENTS)}, "
                            f"e.g. {key}=['corotational']")
        return tuple(dict.fromkeys(value))
    elif key == "fe_refine":
        if not isinstance(value, bool):
            raise UserError(f"--profile-set {item!r}: {key} must be true or false")
    elif key in ("fe_modal", "fe_response"):
        raise UserError(f"--profile-set {item!r}: set one keyword at a time, e.g. {key}.time_step=2e-4")
    return value


def get_profile(name: str, tweaks: Iterable[str] = ()) -> Profile:
    """The profile ``name`` with ``--profile-set KEY=VALUE`` tweaks (KEY a field of :class:`Profile`
    or ``fe_modal.<kw>`` / ``fe_response.<kw>``, VALUE a TOML value), listed in its label."""
    try:
        prof = PROFILES[name]
    except KeyError:
        raise UserError(f"--profile {name!r}: unknown profile; expected one of {', '.join(PROFILES)}") from None
    tweaks = list(tweaks)
    if not tweaks:
        return prof
    names = {f.name: f for f in fields(Profile)}
    changes: dict[str, Any] = {}
    for item in tweaks:
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise UserError(f"--profile-set {item!r}: expected KEY=VALUE, e.g. sweep_points=9")
        value = parse_value(text.strip())
        head, dot, sub = key.partition(".")
        if head in ("fe_modal", "fe_response") and dot and sub:
            changes[head] = {**changes.get(head, dict(getattr(prof, head))), sub: value}
            continue
        fixed = ("name", "description", "tweaks")
        if head not in names or head in fixed or dot:
            raise UserError(f"--profile-set {item!r}: unknown profile key {key!r}; expected one of "
                            + ", ".join(k for k in names if k not in fixed)
                            + " (or fe_modal.<kw>, fe_response.<kw>)")
        changes[head] = _check_tweak(item, head, value)
    return replace(prof, tweaks=tuple(tweaks), **changes)
