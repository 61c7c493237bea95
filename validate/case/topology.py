"""The planar tree of a case: point masses at beam ends and the checks that make it a tree.

Read by :func:`validate.case.build_case` (and shared by gmm and fem): ``[[masses]]`` entries, the
geometric checks of ``[[beams]]`` that go beyond one key (two beams leaving one point in the same
direction), and the parent-first order of the beams.

Schema::

    [[masses]]
    at = "<beam>.end"          # a beam end: a junction or a free tip (the base is clamped)
    mass = 0.02                # kg, >= 0
    rotary_inertia = 0.0       # kg m^2 about the out-of-plane axis, >= 0 (default 0)

Several entries at one end add up. Names of beams, cycles, dangling ``start`` and zero lengths
are checked by the beam reader itself. Of the rest of :mod:`validate.case` (which imports it) this
module imports only the table reader (:mod:`.reader`); the beams are passed in.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from .reader import key, read_keys

#: two directions closer than this (deg) at one point count as the same direction
SAME_DIRECTION_DEG = 1e-6


@dataclass(frozen=True)
class PointMass:
    """A rigid point mass at the end of beam ``beam`` (kg) with rotary inertia about the out-of-plane axis (kg m^2)."""

    beam: str
    mass: float = key(check=lambda m: "a mass >= 0 (kg)" if m < 0 else None)
    rotary_inertia: float = key(0.0, check=lambda j: "a rotary inertia >= 0 (kg m^2)" if j < 0 else None)

    @property
    def at(self) -> str:
        return f"{self.beam}.end"


def angle_diff(a: float, b: float) -> float:
    """a - b wrapped into (-180, 180] (degrees)."""
    d = (a - b) % 360.0
    return d - 360.0 if d > 180.0 else d


def cos_sin_deg(deg: float) -> tuple[float, float]:
    """cos and sin of an angle in degrees, exact (0, +-1) at multiples of 90 deg, so that a
    right-angled junction couples exactly nothing along the directions it should not."""
    q = deg / 90.0
    if abs(q - round(q)) < 1e-12:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(round(q)) % 4]
    a = math.radians(deg)
    return math.cos(a), math.sin(a)


def tree_order(beams: Sequence) -> list[int]:
    """Indices of ``beams`` with every parent before its children, otherwise in file order."""
    order: list[int] = []
    placed: set[str] = set()
    while len(order) < len(beams):
        before = len(order)
        for i, b in enumerate(beams):
            if i not in order and (b.parent is None or b.parent in placed):
                order.append(i)
                placed.add(b.name)
        if len(order) == before:          # the beam reader rejects cycles first
            raise ValueError("beams do not form a tree")
    return order


def check_directions(top, beams: Sequence) -> None:
    """Reject two of ``beams`` leaving one point in the same direction (they would lie on top of
    each other), the error raised by ``top``, the case's top-level table. At a junction the parent
    leaves the point backwards, at direction + 180 deg."""
    names = [b.name for b in beams]
    points: dict[str, list[tuple[float, str, str]]] = {}
    for i, b in enumerate(beams):
        key = b.start
        point = interior_point(b.start, beams)
        if point is not None:            # an interior point: the beam it lies on passes through it
            key = f"{point[0]}@{point[1]:.12g}"
            if key not in points:
                j = names.index(point[0])
                d = beams[j].direction_deg
                points[key] = [(d, f"beams.{j}.direction_deg", point[0]),
                               (d + 180.0, f"beams.{j}.direction_deg", f"{point[0]} (backwards)")]
        points.setdefault(key, []).append((b.direction_deg, f"beams.{i}.direction_deg", b.name))
    for i, b in enumerate(beams):
        end = f"{b.name}.end"
        if end in points:
            points[end].append((b.direction_deg + 180.0, f"beams.{i}.direction_deg", f"{b.name} (backwards)"))
    for point, leaving in points.items():
        for j in range(len(leaving)):
            for k in range(j):
                if abs(angle_diff(leaving[j][0], leaving[k][0])) < SAME_DIRECTION_DEG:
                    key = leaving[j][1] if leaving[j][2] in names else leaving[k][1]
                    raise top.error_at(key, f"{leaving[j][2]} and {leaving[k][2]} leave {point!r} in the "
                                            f"same direction ({leaving[k][0] % 360.0:g} deg)",
                                       "distinct directions of the beams meeting at one point")


def read_masses(top, beams: Sequence) -> tuple[PointMass, ...]:
    """The ``[[masses]]`` entries of the top-level table ``top`` at the ends of ``beams`` (see the module docstring)."""
    names = [b.name for b in beams]
    out = []
    for t in top.tables("masses", []):
        at = t.str("at")
        beam = at[: -len(".end")] if at.endswith(".end") else None
        if beam not in names:
            raise t.error("at", at, "'<beam>.end' naming an existing beam (" + ", ".join(names) + ")")
        out.append(read_keys(t, PointMass, beam=beam))
    return tuple(out)


def end_masses(case_beams: Sequence, masses: Sequence[PointMass]) -> tuple[list[float], list[float]]:
    """Total point mass and rotary inertia at every beam's end, in the order of ``case_beams``."""
    names = [b.name for b in case_beams]
    m, J = [0.0] * len(names), [0.0] * len(names)
    for pm in masses:
        i = names.index(pm.beam)
        m[i] += pm.mass
        J[i] += pm.rotary_inertia
    return m, J


def interior_point(start: str, beams) -> tuple[str, float] | None:
    """(parent, arc length s in m) of ``start = "<beam>@<s>"`` (s in m or ``"<f>%"``), None for
    any other start; ValueError with what is expected when the point is not inside the beam."""
    if "@" not in start:
        return None
    parent, _, where = start.partition("@")
    b = next((b for b in beams if b.name == parent), None)
    if b is None:
        raise ValueError("'<beam>@<s>' naming an existing beam (" + ", ".join(b.name for b in beams) + ")")
    try:
        s = float(where[:-1]) / 100.0 * b.length if where.endswith("%") else float(where)
    except ValueError:
        raise ValueError(f"'{parent}@<s>' with s an arc length in m or a percentage of its length") from None
    if not (math.isfinite(s) and 0.0 < s < b.length * (1 - 1e-9)):
        raise ValueError(f"'{parent}@<s>' with 0 < s < {b.length:g} m, its length (at its end: '{parent}.end')")
    return parent, s
