"""The validated :class:`Case` and the two ways to get one: :func:`load_case` (a file plus
``--set`` overrides) and :func:`build_case` (a raw dict).
"""
from __future__ import annotations

import copy
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

from .metrics import Thresholds, read_thresholds
from .reader import CaseError, Table, apply_overrides, content_hash
from .settings import FemSettings, GmmSettings, RomSettings, read_fem, read_gmm, read_rom
from .slewing import Hub, Motor, Slewing, Voltage, read_slewing
from .structure import (Beam, Damping, Excitation, Material, Reference, Response, Section,
                        read_beams, read_damping, read_excitation, read_materials, read_reference,
                        read_response, read_sections, split_at_junctions, force_points)
from .topology import PointMass, check_directions, read_masses

#: a case name: it becomes the directory ``<out>/<name>/`` of reports and notebooks, so it is one
#: plain path component (no separator, no "..", not empty)
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-]+")
#: the longest case name: with the fe-frc page's suffix and the temporary name a folder is written
#: under (``.<name>_fe_frc.tmp-<pid>-<random>``) it stays well inside the 255 bytes of a file name
NAME_MAX = 100


@dataclass(frozen=True)
class Case:
    """A validated case. Lengths in m, forces in N, times in s, angles in rad unless a name says otherwise."""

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
    # slewing cases; None for the T-beam
    hub: Hub | None = None
    motor: Motor | None = None
    voltage: Voltage | None = None
    slewing: Slewing | None = None
    assumptions: Mapping[str, str] = field(default_factory=dict)
    #: point masses at beam ends ([[masses]], :mod:`validate.case.topology`)
    masses: tuple[PointMass, ...] = ()
    #: the segments of every beam the case file split at an interior junction ("<beam>@<s>"):
    #: {beam: ((segment, offset of its start, m), ...)}; ``beams`` holds the segments
    parts: Mapping[str, tuple[tuple[str, float], ...]] = field(default_factory=dict)

    @property
    def force_driven(self) -> bool:
        """Driven by point forces on a held base (``[excitation] kind = "force"``), its level F in N."""
        return self.excitation is not None and self.excitation.is_force

    def beam(self, name: str) -> Beam:
        for b in self.beams:
            if b.name == name:
                return b
        raise KeyError(name)

    @property
    def user_beams(self) -> tuple[str, ...]:
        """The beams as the case file names them, in its order (a split beam's segments stand where it stood)."""
        return tuple(dict.fromkeys(self.user_beam(b.name)[0] for b in self.beams))

    def user_beam(self, name: str) -> tuple[str, float]:
        """(the case file's beam, offset along it in m) of the beam or segment ``name``."""
        for beam, segments in self.parts.items():
            for seg, offset in segments:
                if seg == name:
                    return beam, offset
        return name, 0.0

    def per_user_beam(self, values: Mapping[str, float]) -> dict[str, float]:
        """``values`` per beam or segment (e.g. element counts) summed per beam of the case file,
        in its order: what a report or a command shows."""
        out: dict[str, float] = {}
        for name, v in values.items():
            user = self.user_beam(name)[0]
            out[user] = out.get(user, 0) + v
        return {b: out[b] for b in self.user_beams if b in out}

    def beam_index(self, name: str) -> int:
        return [b.name for b in self.beams].index(name)

    def hash(self) -> str:
        """SHA-256 of the validated case content (after overrides), independent of key order and
        of the file path: every result's provenance (the cache keys on the model hash instead)."""
        return content_hash(self.raw)


def build_case(data: Mapping[str, Any], file: str) -> Case:
    """Validate a raw case dict (already overridden) and return the :class:`Case`."""
    top = Table(data, "", file)
    head = top.table("case")
    name = head.str("name")
    if not NAME_PATTERN.fullmatch(name):
        raise head.error("name", name, "a plain name of letters, digits, '_' or '-' (it names the output "
                                       "directory <out>/<name>/)")
    if len(name) > NAME_MAX:
        raise head.error_at(head.key("name"), f"found a name of {len(name)} characters ({name[:20]}...)",
                            f"at most {NAME_MAX} characters (it names the output directory <out>/<name>/)")
    title = head.str("title", "")
    description = head.str("description", "")
    source = head.str("source", "")
    head.finish()

    materials = read_materials(top)
    sections = read_sections(top)
    user_beams = read_beams(top, materials, sections)
    check_directions(top, user_beams)
    beams, parts, where = split_at_junctions(user_beams, force_points(data))
    masses = read_masses(top, beams)
    damping = read_damping(top)
    excitation = read_excitation(top, beams, where)
    response = read_response(top, beams)
    reference = read_reference(top)
    gmm = read_gmm(top)
    rom = read_rom(top)
    fem = read_fem(top, len(user_beams))
    thresholds = read_thresholds(top)
    slewing = read_slewing(top, beams, damping)

    top.finish()

    return Case(name=name, path=file, title=title, description=description, source=source,
                materials=materials, sections=sections, beams=beams, damping=damping,
                excitation=excitation, response=response, reference=reference, gmm=gmm, fem=fem,
                thresholds=thresholds, rom=rom, raw=copy.deepcopy(dict(data)), masses=masses, parts=parts,
                **slewing)


def load_case(path: str | Path, overrides: Iterable[str] = ()) -> Case:
    """Read the TOML case file ``path``, apply ``overrides`` (``KEY=VALUE`` strings as given to ``--set``) and validate
    it; an unreadable file, a TOML syntax error or any invalid value raises :class:`CaseError`."""
    file = str(path)
    try:
        text = Path(path).read_bytes()
    except OSError as exc:
        raise CaseError(f"{file}: cannot read the case file ({exc.strerror}); expected a readable TOML file") from None
    try:
        source = text.decode("utf-8-sig")       # a byte-order mark (Windows editors) is not an error
    except UnicodeDecodeError:
        raise CaseError(f"{file}: not UTF-8 text; expected a TOML file") from None
    minimal = ("a TOML case file with at least [case] name, [materials], [sections] and [[beams]] "
               "(see cases/tbeam_chen2022.toml)")
    if not source.strip():
        raise CaseError(f"{file}: the file is empty; expected {minimal}")
    try:
        data = tomllib.loads(source)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{file}: TOML syntax error ({exc}); expected valid TOML") from None
    if not data:
        raise CaseError(f"{file}: the file has no keys (only comments or blank lines); expected {minimal}")
    overrides = list(overrides)
    data = apply_overrides(data, overrides, file)
    try:
        return build_case(data, file)
    except CaseError as exc:
        raise _from_set(exc, file, overrides) from None


def _from_set(exc: CaseError, file: str, overrides: list[str]) -> CaseError:
    """``exc`` with "(from --set KEY=VALUE)" after its key when that key (or a table it
    created) came from an override, so the user looks at the command line, not the file."""
    key = getattr(exc, "key", None)
    if not key:
        return exc
    for item in reversed(overrides):                  # the last override of a key wins
        okey = item.split("=", 1)[0].strip()
        if okey == key or okey.startswith(key + ".") or key.startswith(okey + "."):
            head = f"{file}: {key}: "
            text = str(exc)
            if text.startswith(head):
                new = CaseError(f"{file}: {key} (from --set {item}): {text[len(head):]}")
                new.key = key
                return new
    return exc
