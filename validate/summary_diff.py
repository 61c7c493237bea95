"""Compare the numbers of two report summaries (``summary.json``): what a refactoring must keep.

``python3 -m validate.summary_diff A B [--rtol 1e-9]`` walks two ``summary.json`` files (or every ``*/summary.json`` of
two report folders, matched by case) in parallel and prints every number that differs by more than ``rtol`` relative,
every key only one side has, and a one-line verdict; exit 0 when all agree. What is not a result (times, dates,
versions, provenance) is skipped (:data:`SKIP`).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Iterator

#: keys whose values are not results of the models (timing, dates, versions, cache statistics)
SKIP = {"created", "wall_time_s", "wall_time", "cpu_time", "cache", "version", "provenance", "profile_tweaks",
        "wall_per_sim_second", "cpu_per_sim_second", "case_file"}


def _walk(a: Any, b: Any, path: str) -> Iterator[tuple[str, Any, Any]]:
    """(path, a, b) for every leaf pair, ("path", a, MISSING) where one side lacks it."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in SKIP:
                continue
            p = f"{path}.{k}" if path else k
            if k not in a or k not in b:
                yield p, a.get(k, _MISSING), b.get(k, _MISSING)
            else:
                yield from _walk(a[k], b[k], p)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield f"{path} (length)", len(a), len(b)
        for i, (x, y) in enumerate(zip(a, b)):
            yield from _walk(x, y, f"{path}[{i}]")
    else:
        yield path, a, b


_MISSING = object()      # the side of a pair that lacks the key


def differences(a: dict, b: dict, rtol: float = 1e-9) -> tuple[list[str], int]:
    """Lines describing every difference, and how many numbers were compared."""
    out, compared = [], 0
    for path, x, y in _walk(a, b, ""):
        if x is _MISSING or y is _MISSING:
            out.append(f"{path}: only in {'B' if x is _MISSING else 'A'}")
        elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (x, y)):
            compared += 1
            fx, fy = float(x), float(y)
            if math.isnan(fx) and math.isnan(fy):
                continue
            scale = max(abs(fx), abs(fy))
            if scale != 0.0 and not abs(fx - fy) <= rtol * scale:
                out.append(f"{path}: {fx!r} -> {fy!r} (relative {abs(fx - fy) / scale:.2e})")
        elif x != y and not (isinstance(x, str) and isinstance(y, str)):
            out.append(f"{path}: {x!r} -> {y!r}")
    return out, compared


def _summaries(p: Path) -> dict[str, Path]:
    if p.is_file():
        return {p.parent.name: p}
    if (p / "summary.json").is_file():
        return {p.name: p / "summary.json"}
    return {s.parent.name: s for s in sorted(p.glob("*/summary.json"))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m validate.summary_diff", description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rtol", type=float, default=1e-9)
    args = ap.parse_args(argv)
    sa, sb = _summaries(Path(args.a)), _summaries(Path(args.b))
    if not sa or not sb:
        print(f"summary_diff: no summary.json under {args.a if not sa else args.b}", file=sys.stderr)
        return 2
    status = 0
    for name in sorted(set(sa) | set(sb)):
        if name not in sa or name not in sb:
            print(f"{name}: only in {'A' if name in sa else 'B'}")
            status = 1
            continue
        lines, n = differences(json.loads(sa[name].read_text()), json.loads(sb[name].read_text()), args.rtol)
        for ln in lines:
            print(f"{name}: {ln}")
        print(f"{name}: {n} numbers compared, {len(lines)} differences (rtol {args.rtol:g})")
        status = status or bool(lines)
    return int(status)


if __name__ == "__main__":
    sys.exit(main())
