"""What every FE formulation of a tree is set up from: the case's ``[fem]`` settings, the element
count of each beam, the nodes of one beam (:class:`BeamMesh`, one type for the exudyn models of
:mod:`fem.build` and the corotational frame of :mod:`fem.corotational.mesh`) and the time grid of
a transient."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from validate.case import Case, FemSettings
from validate.results import InitialState

#: default element length per element type (m), used when ``[fem] elements_per_beam`` is not set:
#: 16 cubic ANCF elements per 0.3 m put all 8 frequencies of the T-beam within 4e-5 of the
#: converged ones; the linear Simo-Reissner element needs 320 for 1e-4 (see fem.modal)
DEFAULT_ELEMENT_LENGTH = {"ancf": 0.3 / 16, "beam2d": 0.3 / 320, "corotational": 0.3 / 16}


@dataclass(frozen=True)
class BeamMesh:
    """Nodes and elements of one beam.

    Attributes
    ----------
    name : str
    origin, axis, normal : ndarray (2,)
        Reference start point, unit axis and left normal (axis turned by +90 deg).
    length : float
    s : ndarray (n+1,)
        Arc length of the nodes from the start, m.
    nodes, elements : tuple of int
        Exudyn node and object numbers, start to end.
    parent : str or None
        Beam whose end this beam starts from (None: the base, or not recorded).
    tied : bool
        The start node is the beam's own and tied to the parent's end node (ANCF; the
        corotational frame and Beam2D share the junction node).
    """

    name: str
    origin: np.ndarray
    axis: np.ndarray
    normal: np.ndarray
    length: float
    s: np.ndarray
    nodes: tuple[int, ...]
    elements: tuple[int, ...]
    parent: str | None = None
    tied: bool = False

    @property
    def n_elements(self) -> int:
        return len(self.elements)


def resolve_settings(case: Case, overrides: dict | None = None, base: FemSettings | None = None) -> FemSettings:
    """``base`` (default: the case's ``[fem]`` settings) with keyword ``overrides`` (same key
    names), validated."""
    base = case.fem if base is None else base
    if not overrides:
        return base
    # element counts per beam of the case file, or per segment (what the run layer passes on)
    nbeams = (len(case.user_beams), len(case.beams))
    return base.replace(file=f"{case.path} (fem overrides)", nbeams=nbeams, **overrides)


def element_counts(case: Case, settings: FemSettings) -> tuple[int, ...]:
    """Elements of every beam: ``elements_per_beam`` (per beam of the case file: a beam split at
    an interior junction shares its count among its segments by length, at least one each), or
    ceil(l_i / element_length)."""
    if settings.elements_per_beam:
        n = settings.elements_per_beam
        if len(n) == len(case.beams) and (case.parts or len(n) > 1):
            return tuple(n)                                   # one count per segment
        names = case.user_beams
        per_user = dict(zip(names, n * len(names) if len(n) == 1 else n))
        out = []
        for b in case.beams:
            user, _ = case.user_beam(b.name)
            length = sum(case.beam(seg).length for seg, _ in case.parts[user]) if user in case.parts else b.length
            # the small tolerance keeps a half of 16 elements at 8, not 9
            out.append(max(1, math.ceil(per_user[user] * b.length / length * (1 - 1e-9))))
        return tuple(out)
    h = settings.element_length or DEFAULT_ELEMENT_LENGTH[settings.element]
    # the small tolerance keeps 0.3 / (0.3 / 16) at 16, not 17
    return tuple(max(1, math.ceil(b.length / h * (1 - 1e-9))) for b in case.beams)


def time_grid(settings, initial_state: InitialState | None, t_max: float | None) -> tuple[float, float, int, float]:
    """(t0, t_end, steps, h) of a transient: from the start state's t0 (0 without one) to ``t_max``
    (default t0 + ``[fem] t_max``) in whole steps of about ``[fem] time_step``."""
    t0 = float(initial_state.t0) if initial_state is not None else 0.0
    t_end = t0 + settings.t_max if t_max is None else float(t_max)
    if not t_end > t0:
        raise ValueError(f"t_max = {t_end} is not after the start time t0 = {t0}")
    steps = max(1, int(round((t_end - t0) / settings.time_step)))
    return t0, t_end, steps, (t_end - t0) / steps
