"""Strict JSON for every ``--json`` output: no bare ``NaN`` / ``Infinity`` (which jq, JavaScript
and most strict parsers reject).

A value that is not finite becomes ``null``, and the top-level key ``"null_reasons"`` says for
each such path why it is missing (the reason given by the command, else what the value was).
"""
from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np


def strict(obj: Any, reasons: Mapping[str, str] | None = None) -> tuple[Any, dict[str, str]]:
    """(``obj`` with numpy scalars and arrays as plain Python and non-finite floats as None, ``{dotted path: reason}``
    for every value replaced by None); ``reasons`` maps a path (or a last key) to the command's own reason."""
    reasons = dict(reasons or {})
    nulls: dict[str, str] = {}

    def walk(v, path):
        if isinstance(v, Mapping):
            return {str(k): walk(x, f"{path}.{k}" if path else str(k)) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [walk(x, f"{path}.{i}") for i, x in enumerate(v)]
        if isinstance(v, np.ndarray):
            return walk(v.tolist(), path)
        if isinstance(v, (bool, np.bool_)):
            return bool(v)
        if isinstance(v, (int, np.integer)):
            return int(v)
        if isinstance(v, (float, np.floating)):
            v = float(v)
            if math.isfinite(v):
                return v
            last = path.rsplit(".", 1)[-1]
            nulls[path] = reasons.get(path) or reasons.get(last) or f"not a finite number ({v!r})"
            return None
        return v if v is None or isinstance(v, str) else str(v)

    return walk(obj, ""), nulls


def dumps(obj: Any, reasons: Mapping[str, str] | None = None, **kw) -> str:
    """``json.dumps`` of :func:`strict` (``allow_nan=False``); adds ``"null_reasons"`` to a dict
    when any value had to become null."""
    clean, nulls = strict(obj, reasons)
    if nulls and isinstance(clean, dict):
        clean["null_reasons"] = nulls
    return json.dumps(clean, allow_nan=False, **kw)
