"""Result types shared by the GMM and FE sides (a leaf module: numpy and pandas only).

Every result carries its :class:`Provenance` (case hash, model, settings, package version),
so a report can say what produced each number and the cache can key on it.

Mode shapes are sampled in the GMM's coordinates: for each beam, the transverse displacement
v_i(x_i) along the beam's left normal (the beam axis turned by +90 deg). For the T-beam this is
the paper's convention: v1 up, v2 along +x, v3 along -x, so that all slopes agree at the junction.
"""
from __future__ import annotations

import collections.abc
import datetime as _dt
import types
import typing
from dataclasses import dataclass, field, fields
from typing import Any, Mapping

import numpy as np
import pandas as pd

from . import __version__


class Record:
    """A result dataclass as a plain dict and back (what the cache stores and ``--json`` prints), driven by the field
    annotations: the dict has one key per field, in field order; an array is a nested list, read back as a float array
    (or of the dtype ``field(metadata={"as": ...})`` names, which also converts a scalar); a nested record is its dict;
    a tuple is a list; a mapping with int keys has string keys; any other value is kept as it is."""

    def to_dict(self) -> dict:
        hints = typing.get_type_hints(type(self))
        return {f.name: _convert(hints[f.name], getattr(self, f.name), False) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]):
        """The record of a :meth:`to_dict` dict; a field missing from it takes its default."""
        hints = typing.get_type_hints(cls)
        return cls(**{f.name: _convert(hints[f.name], d[f.name], True, f.metadata.get("as"))
                      for f in fields(cls) if f.name in d})


def _convert(hint, value, reading: bool, as_: type | None = None):
    """``value`` of the annotation ``hint`` as :meth:`Record.to_dict` writes it or, ``reading``,
    as :meth:`Record.from_dict` reads it back (``X | None`` is read as X)."""
    cls, args = typing.get_origin(hint) or hint, typing.get_args(hint)
    if cls in (typing.Union, types.UnionType):
        return _convert(next(a for a in args if a is not type(None)), value, reading, as_)
    if value is None:
        return None
    if cls is np.ndarray:
        return np.asarray(value, as_ or float) if reading else np.asarray(value).tolist()
    if isinstance(cls, type) and issubclass(cls, Record):
        return cls.from_dict(value) if reading else value.to_dict()
    if cls is tuple:
        items = [_convert(args[0] if args else Any, v, reading) for v in value]
        return tuple(items) if reading else items
    if cls is collections.abc.Mapping:
        key = (int if reading else str) if args[0] is int else (lambda k: k)
        return {key(k): _convert(args[1], v, reading) for k, v in value.items()}
    return as_(value) if reading and as_ is not None else value


@dataclass(frozen=True)
class Provenance(Record):
    """What produced a result."""

    case_name: str
    case_hash: str
    model: str
    settings: Mapping[str, Any] = field(default_factory=dict)
    version: str = __version__
    created: str = field(default_factory=lambda: _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"))


@dataclass(frozen=True)
class BeamShape(Record):
    """Mode shapes v (n_modes, m) of one beam at positions x (m,), along its left normal."""

    beam: str
    x: np.ndarray
    v: np.ndarray


@dataclass(frozen=True)
class ModalResult(Record):
    """Natural frequencies (rad/s) and sampled mode shapes of one model of a case."""

    omega: np.ndarray
    shapes: tuple[BeamShape, ...]
    provenance: Provenance
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.omega)

    def shape_vector(self, beams: tuple[str, ...] | None = None) -> np.ndarray:
        """All beams' samples concatenated, shape (n_modes, total points)."""
        shapes = self.shapes if beams is None else [s for b in beams for s in self.shapes if s.beam == b]
        return np.concatenate([s.v for s in shapes], axis=1)


def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion matrix MAC_ij = |a_i . b_j|^2 / ((a_i . a_i)(b_j . b_j)) of the
    mode shapes a (na, m) and b (nb, m), sampled at the same m points."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    num = (a @ b.T) ** 2
    return num / np.outer(np.einsum("ij,ij->i", a, a), np.einsum("ij,ij->i", b, b))


# --------------------------------------------------------------------------- time responses

#: Channel names every time response uses (more may be present):
#:   "tip"      transverse displacement of the case's response point relative to the base
#:              (for chen2022: v2(l2, t), horizontal, +x), m
#:   "tip_vel"  its time derivative, m/s
RESPONSE_CHANNELS = ("tip", "tip_vel")


@dataclass(frozen=True)
class ResponseResult(Record):
    """A time response of one model at one base excitation ws = w0 cos(Omega t) (``omega`` in rad/s, ``w0`` in m): time
    ``t`` (s) and ``channels`` over it, at least :data:`RESPONSE_CHANNELS` (a model may add its own: "q1", "junction_v",
    ...); ``amplitude`` and ``mean``, half peak-to-peak and mean offset of "tip" over the last ``periods`` excitation
    periods, ``change`` the relative change of the amplitude between the last two such windows; ``ended`` "converged"
    (change below the tolerance) or "max_time"; ``harmonics`` the amplitudes of "tip" at 0, 1, 2, 3 x Omega over the
    steady window; ``wall_time``, ``sim_time`` seconds of computation and of simulated time; ``warnings``, e.g. a ROM
    whose slopes leave the range where its truncation is credible."""

    omega: float
    w0: float
    amplitude: float
    mean: float
    change: float
    periods: int
    ended: str
    wall_time: float = field(default=float("nan"), kw_only=True)
    sim_time: float = field(default=float("nan"), kw_only=True)
    t: np.ndarray
    channels: Mapping[str, np.ndarray]
    provenance: Provenance
    harmonics: Mapping[int, float] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    info: Mapping[str, Any] = field(default_factory=dict)

    def frame(self):
        """The time history as a pandas DataFrame with column "t" and one per channel."""
        return pd.DataFrame({"t": self.t, **{k: np.asarray(v) for k, v in self.channels.items()}})


@dataclass(frozen=True)
class SweepResult(Record):
    """Steady states along a sweep of Omega (frequency response) or of w0 (force response), the
    state carried from one point to the next: ``parameter`` "omega" or "w0", ``values`` the swept
    values in the order run, ``direction`` "up" or "down", ``amplitude``/``mean`` of "tip" at each
    point, ``jumps`` the parameter values where the amplitude jumps between consecutive points."""

    parameter: str
    direction: str
    values: np.ndarray
    amplitude: np.ndarray
    mean: np.ndarray
    fixed: float
    provenance: Provenance
    jumps: tuple[float, ...] = ()
    warnings: tuple[str, ...] = ()
    info: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ResponseCurve(Record):
    """A response curve of periodic orbits traced by continuation (ROM or FE alike): every branch
    with its stability, its folds and bifurcations, and its peak located on the curve.

    ``parameter`` "omega" (frequency response at w0 = ``fixed``) or "w0" (force response at Omega = ``fixed``); per
    point in the order traced ``values``, ``amplitude`` (half peak-to-peak of the response point,
    :func:`validate.signals.extrema`), ``mean``, ``stable``, ``max_multiplier`` (the largest |Floquet multiplier|),
    ``max_slope`` (largest beam slope, rad), ``harmonics`` and ``sensitivity`` (|d ln A / d ln lam|, inf at a fold:
    :func:`validate.continuation.sensitivity`); ``folds`` and ``bifurcations`` lists of {"at", "amplitude", "kind"};
    ``peak`` {"at", "amplitude"} (None without a local maximum inside the range); ``ended`` why the trace stopped ("left
    the range" when it covered it); ``messages`` what went wrong, if anything.
    """

    parameter: str
    fixed: float
    values: np.ndarray
    amplitude: np.ndarray
    mean: np.ndarray
    stable: np.ndarray = field(metadata={"as": bool})
    provenance: Provenance
    max_multiplier: np.ndarray | None = None
    max_slope: np.ndarray | None = None
    harmonics: np.ndarray | None = field(default=None, metadata={"as": int})
    sensitivity: np.ndarray | None = None
    folds: tuple = ()
    bifurcations: tuple = ()
    peak: Mapping[str, Any] | None = None
    ended: str = ""
    wall_time: float = 0.0
    messages: tuple[str, ...] = ()
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def hysteresis(self) -> tuple[float, float] | None:
        """The parameter interval between the outermost folds (None with fewer than two)."""
        at = sorted(f["at"] for f in self.folds)
        return (at[0], at[-1]) if len(at) >= 2 else None

    @property
    def complete(self) -> bool:
        return self.ended == "left the range"

    def at(self, value: float) -> list[dict]:
        """Every orbit of the curve at parameter ``value``, linearly interpolated between the
        traced points that bracket it: [{"amplitude", "stable", "index"}], by amplitude."""
        v = self.values
        out = []
        for i in range(len(v) - 1):
            a, b = v[i] - value, v[i + 1] - value
            if a == 0 or a * b < 0:
                f = 0.0 if a == 0 else a / (a - b)
                out.append({"amplitude": float((1 - f) * self.amplitude[i] + f * self.amplitude[i + 1]),
                            "stable": bool(self.stable[i] and self.stable[i + 1]), "index": i + f})
        if len(v) and v[-1] == value:
            out.append({"amplitude": float(self.amplitude[-1]), "stable": bool(self.stable[-1]),
                        "index": float(len(v) - 1)})
        return sorted(out, key=lambda d: d["amplitude"])


@dataclass(frozen=True)
class PeriodDoubling(Record):
    """The Omega-periodic response curve of one model traced on harmonics of Omega / 2, where its period doublings are
    real crossings (ROM or FE alike), and the period-2 branch born at each: ``period_1`` and each of ``period_2`` are
    :class:`ResponseCurve`, their ``info["components"]`` per point the response point's amplitude at Omega / 2
    (``"half"``, mode 1 near a 2:1 resonance) and at Omega (``"one"``), m."""

    period_1: ResponseCurve
    period_2: tuple[ResponseCurve, ...] = ()

    @property
    def bifurcations(self) -> list[dict]:
        """The period doublings of ``period_1``: [{"type": "period_doubling", "omega", "w0",
        "amplitude"}] (amplitude: the response point's, m)."""
        c = self.period_1
        out = []
        for b in c.bifurcations:
            if b["kind"] == "period_doubling":
                om, w0 = (b["at"], c.fixed) if c.parameter == "omega" else (c.fixed, b["at"])
                out.append({"type": "period_doubling", "omega": float(om), "w0": float(w0),
                            "amplitude": float(b["amplitude"])})
        return out


@dataclass(frozen=True)
class BeamState:
    """Deformation state of one beam in the base frame at positions x: transverse displacement v
    (along the left normal), its velocity v_dot, optionally axial displacement u and velocity u_dot
    (inextensible: u(x) = u(0) - 1/2 int_0^x v'^2). An FE run from a ROM's orbit starts from it."""

    beam: str
    x: np.ndarray
    v: np.ndarray
    v_dot: np.ndarray
    u: np.ndarray | None = None
    u_dot: np.ndarray | None = None


@dataclass(frozen=True)
class InitialState:
    """State of the whole structure at time ``t0`` (phase of the excitation included)."""

    t0: float
    beams: tuple[BeamState, ...]


# --------------------------------------------------------------------------- slewing runs

#: A :class:`SlewingResponse` is one model (``"rom_a"``, ``"rom_b"``, ``"fem"``) driven one way
#: (``"ideal"``: theta(t) of the motor alone prescribed; ``"nonideal"``: the beam's root moment acts
#: back on the motor) at one gear ratio, sampled on a uniform time grid. Its channels (SI units;
#: :data:`SLEWING_CHANNELS` always present, energies where the model has them):
#:
#:     theta, theta_dot, theta_ddot  hub angle (rad) and its rates
#:     current, voltage              armature current (A) and terminal voltage (V)
#:     tip                           transverse tip deflection v(L) in the hub frame (m)
#:     root_moment                   moment of the beam on the hub (N m)
#:     q1 .. qn                      modal amplitudes on the unit-mean-square cantilever modes (m):
#:                                   v(s) = sum phi_k(s/L) q_k (FE: the deflection projected on them)
#:     e_input                       int U i dt
#:     e_resistive, e_friction       int R i^2 dt, int Ng^2 Cm theta'^2 dt
#:     e_magnetic, e_hub             L i^2 / 2, J theta'^2 / 2 (J = I_shaft + Ng^2 I_motor)
#:     e_beam_kinetic, e_strain      kinetic energy of the beam (rigid rotation included), strain energy
#:     e_drive                       int (-M_root) theta' dt: work of the hub on the beam
SLEWING_CHANNELS = ("theta", "theta_dot", "theta_ddot", "current", "voltage", "tip", "root_moment")
ENERGY_CHANNELS = ("e_input", "e_resistive", "e_friction", "e_magnetic", "e_hub", "e_beam_kinetic",
                   "e_strain", "e_drive")
SLEWING_MODELS = ("rom_a", "rom_b", "fem")
DRIVES = ("ideal", "nonideal")


@dataclass(frozen=True)
class SlewingResponse(Record):
    """One slewing run (see :data:`SLEWING_CHANNELS`)."""

    model: str
    drive: str
    gear_ratio: float = field(metadata={"as": float})
    t: np.ndarray
    channels: Mapping[str, np.ndarray]
    provenance: Provenance
    wall_time: float = float("nan")
    warnings: tuple[str, ...] = ()
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"{self.model}/{self.drive}/Ng={self.gear_ratio:g}"

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]

    def modal(self) -> np.ndarray:
        """(m, n) modal amplitudes q1..qn."""
        keys = sorted((k for k in self.channels if k[0] == "q" and k[1:].isdigit()), key=lambda k: int(k[1:]))
        return np.stack([self.channels[k] for k in keys], axis=1) if keys else np.zeros((len(self.t), 0))

    def has_energy(self) -> bool:
        return all(k in self.channels for k in ENERGY_CHANNELS)

    def energy_residual(self) -> np.ndarray:
        """E_in - (E_R + E_friction + E_magnetic + E_hub + E_beam,kin + E_strain) over time (J); for
        the ideal drive the beam's own balance, e_drive - (E_beam,kin + E_strain)."""
        c = self.channels
        if self.drive == "ideal":
            return c["e_drive"] - (c["e_beam_kinetic"] + c["e_strain"])
        return c["e_input"] - (c["e_resistive"] + c["e_friction"] + c["e_magnetic"] + c["e_hub"]
                               + c["e_beam_kinetic"] + c["e_strain"])

    def energy_closure(self) -> float:
        """max |energy_residual| / max of the supplied energy (e_input; e_drive for the ideal
        drive); nan where the model has no energy channels."""
        if not self.has_energy():
            return float("nan")
        ref = self.channels["e_drive" if self.drive == "ideal" else "e_input"]
        scale = float(np.max(np.abs(ref)))
        return float(np.max(np.abs(self.energy_residual())) / scale) if scale > 0 else float("nan")

    def beam_energy_closure(self) -> float:
        """The beam's own balance (either drive), the hub's work on it = its kinetic + strain energy: max
        |e_drive - e_beam_kinetic - e_strain| / max (e_beam_kinetic + e_strain). In the null case the beam holds a tiny
        share of the input energy: the whole-system closure says nothing about the beam, this one does."""
        if not self.has_energy():
            return float("nan")
        c = self.channels
        stored = c["e_beam_kinetic"] + c["e_strain"]
        scale = float(np.max(np.abs(stored)))
        return float(np.max(np.abs(c["e_drive"] - stored)) / scale) if scale > 0 else float("nan")

    def frame(self):
        """The time history as a pandas DataFrame (column "t" and one per channel)."""
        return pd.DataFrame({"t": self.t, **{k: np.asarray(v) for k, v in self.channels.items()}})
