"""The case-comparison notebook: ``reports/<case>/compare.ipynb``.

It holds no results: it loads them from the cache ``gmmval report`` filled (:func:`load_comparison`,
cached results only unless ``COMPUTE``) and draws the report's comparisons, plus two cells that put
two ROM variants, or two cases, side by side. Its paths are relative to the directory ``gmmval``
was run in (``ROOT``, itself relative to the notebook), so the committed notebook works from a clone.
"""
from __future__ import annotations

import os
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


PARAMS = """\
# Parameters (paths relative to ROOT, the directory gmmval was run in; ROOT relative to this notebook)
ROOT = {root!r}
CASE = {case!r}
OVERRIDES = {overrides!r}
PROFILE = {profile!r}
PROFILE_SET = {tweaks!r}   # --profile-set tweaks of the report run
CACHE_DIR = {cache!r}
COMPUTE = False   # True: compute whatever is not cached (FE runs take minutes)"""

LOAD = """\
%matplotlib inline
import warnings
warnings.filterwarnings("ignore", message="IProgress not found")   # tqdm without ipywidgets
from pathlib import Path
from IPython.display import Markdown, display
import pandas as pd
from validate import figures
from validate.check import evaluate, format_table
from validate.compare import side_by_side_cases, side_by_side_variants
from validate.notebook import load_comparison

pd.set_option("display.precision", 5)
root = Path(ROOT) if Path(ROOT).is_absolute() else (Path.cwd() / ROOT).resolve()

def load(case_file, overrides=(), profile=PROFILE, compute=COMPUTE, profile_set=PROFILE_SET):
    return load_comparison(case_file, overrides, profile, CACHE_DIR, compute, root, profile_set)

def missing(what, tbeam=False):
    \"\"\"Say what the cache lacks and how to compute it (nothing long runs here unless COMPUTE).\"\"\"
    if tbeam and case.slewing is not None:
        print(f"{what}: not part of a slewing case's comparison (its runs are in the slewing cell)")
        return
    tweaks = "".join(f" --profile-set {t}" for t in PROFILE_SET)
    print(f"{what}: not in the cache {CACHE_DIR!r}. Compute it with "
          f"`gmmval report {CASE} --profile {PROFILE}{tweaks} --cache {CACHE_DIR}` (run in ROOT), "
          "or set COMPUTE = True above and run again.")

case, results, cmp = load(CASE, OVERRIDES)
print(format_table(evaluate(cmp.metrics, case.thresholds.values)))
for m in cmp.missing:
    print(f"not computed: {m.section}: {m.reason}")"""

FREQ = """\
ft = cmp.tables.get("frequencies")
if ft is not None and len(ft):
    display(ft)
    display(figures.frequency_errors(ft))
else:
    missing("natural frequencies", tbeam=True)
if "mac" in cmp.extra:
    display(figures.mac_matrix(cmp.extra["mac"]))
else:
    missing("FE mode shapes (MAC against the GMM)", tbeam=True)
if results.gmm_modal is not None:
    display(figures.mode_shapes(case, results.gmm_modal, results.fe_modal))"""

STEADY = """\
st, ht = cmp.tables.get("steady_state"), cmp.tables.get("harmonics")
if st is not None and len(st):
    display(st)
    for point in results.steady:
        if point.rom or point.fe is not None:
            display(figures.time_overlay(point))
            display(figures.poincare(point))
else:
    missing("steady states (ROM and FE orbits)", tbeam=True)
if ht is not None and len(ht):
    display(ht)
    display(figures.spectra(ht))
elif st is not None and len(st):
    missing("harmonics of the steady states")"""

FRC = """\
if results.sweeps:
    for w0 in sorted({p.w0 for p in results.steady}):
        display(figures.frc(results.sweeps, results.linear_frc, results.steady, w0))
else:
    missing("ROM frequency sweeps", tbeam=True)
if "jumps" in cmp.tables:
    display(cmp.tables["jumps"])"""

VARIANTS = """\
# Two ROM variants side by side: their metrics against FE and their orbits
A, B = "CNDM", "INDM"
if not any(A in point.rom or B in point.rom for point in results.steady):
    missing(f"steady states of {A} and {B}", tbeam=True)
display(side_by_side_variants(cmp, A, B))
for point in results.steady:
    if A in point.rom or B in point.rom:
        display(figures.time_overlay(point, models=(A, B, "FE")))"""

SLEWING = """\
if (results.slewing is None or not results.slewing.responses) and case.slewing is not None:
    missing("slewing runs")
elif results.slewing is not None:
    if cmp.missing:
        missing("some slewing runs (listed above as not computed; the figures show the others)")
    for g in results.slewing.gear_ratios:
        display(figures.slewing_histories(results.slewing, g))
    for name in ("slewing_runs", "slewing_metrics", "slewing_coefficients"):
        if name in cmp.tables:
            display(cmp.tables[name])
else:
    print("not a slewing case")"""

CASES = """\
# Two cases side by side: another case file, or the same one with --set overrides
OTHER_CASE, OTHER_OVERRIDES = {other_case!r}, {other_overrides!r}
case_b, results_b, cmp_b = load(OTHER_CASE, OTHER_OVERRIDES)
display(side_by_side_cases(cmp, cmp_b, ("this case", "other case")))
if cmp_b.missing:
    # an empty (NaN) column is a result the cache does not hold for the other case, never a zero
    print("other case, not in the cache (NaN above):", "; ".join(sorted({{m.section for m in cmp_b.missing}})))
    missing("the other case's runs")"""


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
    """The comparison notebook of ``case`` that will live in ``notebook_dir`` (paths relative to the
    working directory)."""
    root = Path.cwd()
    case_path = Path(case.path)
    case_rel = _rel(case_path if case_path.is_absolute() else Path.cwd() / case_path, root)
    cache_rel = _rel(cache.root, root)
    oc, oo = other_case(case, case_rel, list(overrides))
    nb = v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    nb.cells = [
        v4.new_markdown_cell(
            f"# {case.title or case.name}: model comparison\n\n"
            f"Generated by `gmmval notebook` for case `{case.name}` (profile `{profile.name}`). "
            "It loads the results `gmmval report` cached and draws the comparisons of the report; "
            "the last two cells put two ROM variants, and two cases, side by side. Set `COMPUTE = True` "
            "to compute whatever the cache lacks."),
        v4.new_code_cell(PARAMS.format(root=_rel(root, Path(notebook_dir)), case=case_rel, overrides=list(overrides),
                                       profile=profile.name, tweaks=list(profile.tweaks), cache=cache_rel)),
        v4.new_code_cell(LOAD),
    ]
    for title, code in (("Natural frequencies, MAC and mode shapes", FREQ),
                        ("Steady state of the response point: overlays, Poincaré sections, spectra", STEADY),
                        ("Frequency response curves", FRC), ("Slewing runs (slewing cases)", SLEWING),
                        ("Two ROM variants side by side", VARIANTS),
                        ("Two cases side by side", CASES.format(other_case=oc, other_overrides=oo))):
        nb.cells += [v4.new_markdown_cell(f"## {title}"), v4.new_code_cell(code)]
    for i, c in enumerate(nb.cells):
        c["id"] = f"cell-{i}"          # stable ids: regenerating an unchanged notebook changes nothing
    return nb


def write_notebook(nb: nbformat.NotebookNode, path: str | Path) -> Path:
    """Validate and write a notebook atomically (temporary file, then rename)."""
    nbformat.validate(nb)
    return write_file(path, lambda f: nbformat.write(nb, f))
