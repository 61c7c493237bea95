"""Run profiles: how much computation a report or check spends on a case.

``fast`` is what CI runs on a clean clone (well under 10 minutes on 2 cores): a coarse but converged FE mesh and step,
FE transients started on a ROM orbit, ROM sweeps and response curves only at the w0 of the steady points, and Beam2D
(~500x the corotational model's cost) over the overlay's short window only. ``full`` converges everything. Every field
that changes a number is in the cache key of what it produces, so switching profiles never reads the other's results.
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


#: the integer fields' bounds: beyond them a report runs for hours (ROM modes: the ROMs' own 1..8)
INTEGER_BOUNDS = {"rom_modes": (1, 8), "shape_points": (1, 10001), "sweep_points": (2, 10000), "fe_periods": (1, 10000),
                  "fe_formulation_window": (1, 1000), "fe_verify_points": (0, 50), "fe_verify_ancf": (0, 50)}
#: the fields that take one of a few words, and the two lists of formulations
WORDS = {"fe_start": MODELS, "sweep_method": ("hb", "shooting"), "sweep_w0": ("points", "all")}
FORMULATION_LISTS = ("fe_formulations", "fe_formulation_window_only")


def _check_tweak(item: str, key: str, value: Any) -> Any:
    """A ``--profile-set`` value of ``key``, checked (a list of formulations as a tuple, once each)."""
    if key in FORMULATION_LISTS:
        value = [value] if isinstance(value, str) else value
        ok = isinstance(value, list) and all(v in ELEMENTS for v in value)
        expected = f"a list of {', '.join(ELEMENTS)}, e.g. {key}=['corotational']"
    elif key in INTEGER_BOUNDS:
        low, high = INTEGER_BOUNDS[key]
        ok = not isinstance(value, bool) and isinstance(value, int) and low <= value <= high
        expected = f"an integer >= {low} and <= {high}"
    elif key in WORDS:
        ok = value in WORDS[key]
        expected = f"one of {', '.join(MODELS)}" if key == "fe_start" else " or ".join(map(repr, WORDS[key]))
    elif key == "fe_refine":
        ok, expected = isinstance(value, bool), "true or false"
    elif key in ("fe_modal", "fe_response"):
        raise UserError(f"--profile-set {item!r}: set one keyword at a time, e.g. {key}.time_step=2e-4")
    else:
        return value
    if not ok:
        raise UserError(f"--profile-set {item!r}: {key} must be {expected}")
    return tuple(dict.fromkeys(value)) if key in FORMULATION_LISTS else value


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
