"""Reading TOML tables key by key, with one-line errors (:class:`CaseError`); ``--set`` overrides.

:class:`Table` remembers which keys were read, so a misspelled key is an error, never silently ignored.
"""
from __future__ import annotations

import copy
import hashlib
import json
import math
import tomllib
import types
import typing
from dataclasses import MISSING, field, fields
from typing import Any, Callable, Iterable, Mapping


class CaseError(ValueError):
    """A case file (or an override of it) is not valid; the message is one line:
    ``<file>: <key path>: <what was found>; expected <what>``."""


class CaseWarning(UserWarning):
    """A valid but questionable case value (e.g. a beam that is not slender): one line on
    stderr, prefixed ``gmmval: warning:``, the run goes on."""


# --------------------------------------------------------------------------- helpers

#: a default meaning "this key must be given"
REQUIRED = object()


def describe(value: Any) -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list):
        if len(value) <= 8 and not any(isinstance(v, (Mapping, list)) for v in value):
            return "[" + ", ".join(describe(v) for v in value) + "]"
        return f"a list of {len(value)}"
    return repr(value)


class Table:
    """Read keys of one TOML table, remembering which were used: ``finish()`` raises on the first
    key that no reader asked for."""

    def __init__(self, data: Any, path: str, file: str):
        self.file = file
        self.path = path
        if not isinstance(data, Mapping):
            raise self.error_at(path, f"found {describe(data)}", "a table")
        self.data = data
        self.used: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def error_at(self, keypath: str, found: str, expected: str) -> CaseError:
        exc = CaseError(f"{self.file}: {keypath}: {found}; expected {expected}")
        exc.key = keypath            # lets load_case say when the key came from --set
        return exc

    def error(self, name: str, value: Any, expected: str) -> CaseError:
        return self.error_at(self.key(name), f"found {describe(value)}", expected)

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = REQUIRED) -> Any:
        self.used.add(name)
        if name not in self.data:
            if default is REQUIRED:
                raise self.error_at(self.key(name), "missing", "this key to be given")
            return default
        return self.data[name]

    def str(self, name: str, default: Any = REQUIRED, choices: Iterable[str] | None = None) -> str:
        value = self.raw(name, default)
        if value is default and default is not REQUIRED:
            return value
        if not isinstance(value, str):
            raise self.error(name, value, "a string")
        if choices is not None and value not in choices:
            raise self.error(name, value, "one of " + ", ".join(repr(c) for c in choices))
        return value

    def float(self, name: str, default: Any = REQUIRED, positive: bool = False,
              nonnegative: bool = False, below: float | None = None,
              within: tuple[float, float, str] | None = None) -> float:
        """A finite number; ``within = (low, high, unit)`` is a plausibility range (inclusive)."""
        value = self.raw(name, default)
        if value is default and default is not REQUIRED:
            return value
        return self._check_number(self.key(name), value, positive, nonnegative, below, within)

    def int(self, name: str, default: Any = REQUIRED, minimum: int | None = None,
            maximum: int | None = None, why: str = "") -> int:
        """An integer in ``minimum..maximum``; ``why`` (the reason for the bounds) ends the message."""
        value = self.raw(name, default)
        if value is default and default is not REQUIRED:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, value, "an integer")
        if minimum is not None and value < minimum:
            raise self.error(name, value, f"an integer >= {minimum}" if maximum is None
                             else f"an integer in {minimum}..{maximum}")
        if maximum is not None and value > maximum:
            raise self.error(name, value, f"an integer in {minimum if minimum is not None else ''}..{maximum}"
                             + (f" ({why})" if why else ""))
        return value

    def bool(self, name: str, default: Any = REQUIRED) -> bool:
        value = self.raw(name, default)
        if value is default and default is not REQUIRED:
            return value
        if not isinstance(value, bool):
            raise self.error(name, value, "true or false")
        return value

    def floats(self, name: str, default: Any = REQUIRED, positive: bool = False,
               nonnegative: bool = False, length: int | None = None,
               within: tuple[float, float, str] | None = None) -> tuple[float, ...]:
        value = self.raw(name, default)
        if value is default and default is not REQUIRED:
            return value
        if not isinstance(value, list):
            raise self.error(name, value, "a list of numbers")
        if length is not None and len(value) != length:
            raise self.error(name, value, f"a list of {length} numbers")
        return tuple(self._check_number(f"{self.key(name)}.{i}", v, positive, nonnegative, None, within)
                     for i, v in enumerate(value))

    def table(self, name: str, default: Any = REQUIRED) -> "Table":
        """The sub-table ``name``; ``default`` (a mapping, e.g. ``{}``) where it is not given."""
        return Table(self.raw(name, default), self.key(name), self.file)

    def tables(self, name: str, default: Any = REQUIRED) -> list["Table"]:
        """The array of tables ``name``; ``default`` (a list, e.g. ``[]``) where it is not given."""
        value = self.raw(name, default)
        if not isinstance(value, list):
            raise self.error(name, value, "an array of tables ([[...]])")
        return [Table(v, f"{self.key(name)}.{i}", self.file) for i, v in enumerate(value)]

    def _check_number(self, keypath, value, positive, nonnegative, below, within=None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error_at(keypath, f"found {describe(value)}", "a number")
        value = float(value)
        if not math.isfinite(value):
            raise self.error_at(keypath, f"found {value!r}", "a finite number")
        if positive and value <= 0:
            raise self.error_at(keypath, f"found {value!r}", "a positive number")
        if nonnegative and value < 0:
            raise self.error_at(keypath, f"found {value!r}", "a number >= 0")
        if below is not None and value >= below:
            raise self.error_at(keypath, f"found {value!r}", f"a number < {below}")
        if within is not None and not within[0] <= value <= within[1]:
            low, high, unit = within
            raise self.error_at(keypath, f"found {value!r}",
                                f"a value in [{low:g}, {high:g}] {unit} (the plausible range)".replace("  ", " "))
        return value

    def finish(self) -> None:
        unknown = [k for k in self.data if k not in self.used]
        if unknown:
            k = unknown[0]
            raise self.error_at(self.key(k), f"unknown key (value {describe(self.data[k])})",
                                "one of " + ", ".join(sorted(self.used)) if self.used else
                                "no keys in this table")


def key(default: Any = REQUIRED, check: Callable[[Any], str | None] | None = None, **checks) -> Any:
    """A dataclass field that :func:`read_keys` reads from the case-file key of its name, by the :class:`Table` reader
    of its annotation (float, int, str, bool, tuple[float, ...]; any other raw) with ``checks`` (``positive``,
    ``within``, ``minimum``, ``choices``, ...); ``default`` where the key is not given (:data:`REQUIRED`: it must be);
    ``check(value)``, what a read value was expected to be where it breaks a rule of the case's own, else None."""
    meta = {"checks": checks, "check": check}
    return field(metadata=meta) if default is REQUIRED else field(default=default, metadata=meta)


#: the Table reader of each annotation of a :func:`key` field (``X | None`` read as X)
READERS = {float: Table.float, int: Table.int, str: Table.str, bool: Table.bool, tuple[float, ...]: Table.floats}


def read_keys(t: Table, cls: type, base: Any = None, finish: bool = True, **given):
    """``cls`` from the table ``t``: its :func:`key` fields read in field order (the defaults those
    of ``base`` where given), its other fields ``given``; ``finish``: then reject any other key."""
    hints = typing.get_type_hints(cls)
    values = dict(given)
    for f in fields(cls):
        if "checks" not in f.metadata:
            continue
        hint = hints[f.name]
        if isinstance(hint, types.UnionType) and type(None) in hint.__args__:
            hint = next(a for a in hint.__args__ if a is not type(None))
        default = getattr(base, f.name) if base is not None else REQUIRED if f.default is MISSING else f.default
        value = values[f.name] = READERS.get(hint, Table.raw)(t, f.name, default, **f.metadata["checks"])
        problem = f.metadata["check"] and f.metadata["check"](value)
        if problem:
            raise t.error(f.name, value, problem)
    if finish:
        t.finish()
    return cls(**values)


# --------------------------------------------------------------------------- overrides

def parse_value(text: str) -> Any:
    """A TOML value (number, bool, string, array); bare words are strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict, overrides: Iterable[str], file: str) -> dict:
    """A deep copy of a raw case dict with ``KEY=VALUE`` overrides applied: KEY a dotted path,
    integers indexing arrays of tables from 0 (``beams.1.length=0.35``). A new key may be created
    in an existing table; the schema decides afterwards whether it is valid."""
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
                raise CaseError(f"{file}: {here}: found {describe(node)} (from --set); expected a table")
        last = parts[-1]
        value = parse_value(text.strip())
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise CaseError(f"{file}: {key}: index {last!r} (from --set); expected an index 0..{len(node) - 1}")
            node[int(last)] = value
        elif isinstance(node, dict):
            node[last] = value
        else:
            raise CaseError(f"{file}: {key}: parent is {describe(node)} (from --set); expected a table")
    return data


def content_hash(obj: Any) -> str:
    blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()
