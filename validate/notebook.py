"""The case-comparison notebook: ``reports/<case>/compare.ipynb``.

It holds no results: it loads them from the cache ``gmmval report`` filled (:func:`load_comparison`,
cached results only unless ``COMPUTE``) and draws the report's comparisons, plus two cells that put
two ROM variants, or two cases, side by side. Its paths are relative to the directory ``gmmval``
was run in (``ROOT``, itself relative to the notebook), so the committed notebook works from a clone.
"""
from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Iterable

import nbformat
from nbformat import v4

from .cache import Cache
from .case import Case, load_case
from .compare import compare
from .paths import write_file
from .pipeline import collect
from .profiles import get_profile
from .text import TEMPLATES


def load_comparison(case_file: str | Path, overrides: Iterable[str] = (), profile: str = "fast",
                    cache_dir: str | Path | None = None, compute: bool = False, root: str | Path = ".",
                    profile_set: Iterable[str] = ()):
    """(case, results, comparison) of a case file from the cache (paths relative to ``root``); what
    is not cached is computed with ``compute`` (FE runs take minutes), else reported as missing."""
    root = Path(root)
    case = load_case(root / case_file, list(overrides))
    cache = Cache(root / cache_dir if cache_dir is not None else None)
    results = collect(case, get_profile(profile, profile_set), cache, compute=compute, progress=False)
    return case, results, compare(results)


def _rel(path: Path, start: Path) -> str:
    """``path`` relative to ``start`` when one lies inside the other (the notebook in
    reports/<case>/ under the run directory, the cache under it), else absolute."""
    path, start = path.resolve(), start.resolve()
    inside = path.is_relative_to(start) or start.is_relative_to(path)
    return os.path.relpath(path, start) if inside else str(path)


def other_case(case: Case, case_rel: str, overrides: list[str]) -> tuple[str, list[str]]:
    """What the two-cases cell compares with by default: a T-beam with a longer beam 2 (its GMM
    modal analysis is computed in a second; the rest shows as not cached), or for a slewing
    case the other shipped slewing case beside it (cached by its own report run)."""
    if case.slewing is None:
        return case_rel, list(overrides) + ["beams.1.length=0.35"]
    here = Path(case.path)
    others = sorted(p for p in here.parent.glob("slewing_*.toml") if p.resolve() != here.resolve())
    return (str(Path(case_rel).parent / others[0].name), []) if others else (case_rel, list(overrides))


def build_notebook(case: Case, profile, *, notebook_dir: str | Path, cache: Cache,
                   overrides: Iterable[str] = ()) -> nbformat.NotebookNode:
    """The comparison notebook of ``case`` to live in ``notebook_dir`` (relative to the working directory)."""
    root = Path.cwd()
    case_path = Path(case.path)
    case_rel = _rel(case_path if case_path.is_absolute() else Path.cwd() / case_path, root)
    oc, oo = other_case(case, case_rel, list(overrides))
    text = TEMPLATES.get_template("compare.ipynb.j2").render(
        case=case, profile=profile, root=_rel(root, Path(notebook_dir)), case_rel=case_rel, overrides=list(overrides),
        cache_rel=_rel(cache.root, root), other_case=oc, other_overrides=oo)
    parts = re.split(r"^# %%( \[markdown\])?\n", text, flags=re.M)[1:]
    nb = v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    nb.cells = [(v4.new_markdown_cell if md else v4.new_code_cell)(src.rstrip("\n"))
                for md, src in zip(parts[::2], parts[1::2])]
    for i, c in enumerate(nb.cells):
        c["id"] = f"cell-{i}"          # stable ids: regenerating an unchanged notebook changes nothing
    return nb


def write_notebook(nb: nbformat.NotebookNode, path: str | Path) -> Path:
    """Validate and write a notebook atomically (temporary file, then rename)."""
    nbformat.validate(nb)
    return write_file(path, lambda f: nbformat.write(nb, f))
