"""The architecture (ARCHITECTURE.md), checked on the source itself.

1. The layers: every module of gmm, fem and validate sits in exactly one row of ARCHITECTURE.md's
   layer table (read from the file, so that the map stays true) and imports only its own layer
   and the layers above it; gmm and fem import nothing of each other and of validate only the
   shared layer (:data:`validate.cache.SHARED_LAYER`, the same modules as the table's first row).
2. No import cycles, no private name (``_x``) imported from another module, and every import
   at module level: one inside a function carries a comment with its reason (on its line, or on
   the line above its block of imports).
3. The cache key digests only the source that determines the numbers
   (:data:`validate.cache.MODEL_SOURCES`): editing a presentation module keeps a cached result,
   editing a model module does not.
"""
import ast
import fnmatch
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from validate.cache import MODEL_SOURCES, SHARED_LAYER

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("gmm", "fem", "validate")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _exists(module: str) -> bool:
    p = ROOT.joinpath(*module.split("."))
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


def _type_checking(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def import_nodes(tree: ast.Module):
    """(import statement, the function it sits in or None) of a module, without the imports
    under ``if TYPE_CHECKING:`` (annotations only: they run at no time)."""
    out = []

    def walk(node, func):
        for child in ast.iter_child_nodes(node):
            if _type_checking(child):
                continue
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                out.append((child, func))
            inner = child if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) else func
            walk(child, inner)

    walk(tree, None)
    return out


def _imported(node, module: str, is_package: bool) -> list[tuple[str, str | None]]:
    """(absolute module, name imported from it or None) of one import statement."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    if isinstance(node, ast.Import):
        return [(a.name, None) for a in node.names]
    if node.level:
        base = package[: len(package) - (node.level - 1)]
        mod = ".".join(base + ([node.module] if node.module else []))
    else:
        mod = node.module or ""
    out = []
    for a in node.names:
        # "from . import x" / "from validate import results": x may be a module
        out.append((f"{mod}.{a.name}", None) if _exists(f"{mod}.{a.name}") else (mod, a.name))
    return out


def imports_of(text: str, module: str, is_package: bool) -> set[str]:
    """Absolute names of every project module a source imports, at module level or inside a
    function (relative imports resolved)."""
    out = set()
    for node, _ in import_nodes(ast.parse(text)):
        out.update(m for m, _ in _imported(node, module, is_package))
    return {m for m in out if m.split(".")[0] in PACKAGES}


# --------------------------------------------------------------------------- the layer table


def layer_table(text: str | None = None) -> list[tuple[str, list[str]]]:
    """(layer, module patterns) of ARCHITECTURE.md's layer table, top layer first. A pattern is a
    path under the repository: a name without a package is one of validate/."""
    text = (ROOT / "ARCHITECTURE.md").read_text() if text is None else text
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    rows = [r for r in section.splitlines() if r.startswith("| ") and not r.startswith("| layer") and "---" not in r]
    out = []
    for r in rows:
        layer, modules = (c.strip() for c in r.strip("|").split("|")[:2])
        pats = [m if m.split("/")[0] in PACKAGES else f"validate/{m}" for m in re.findall(r"`([^`]+)`", modules)]
        out.append((layer, pats))
    return out


def layer_of(module: str, table) -> int | None:
    """Row of ``module`` (dotted name) in the table; a package pattern (``gmm/``) holds every
    module under it, the most specific pattern wins."""
    path = module.replace(".", "/")
    best, best_len = None, -1
    for i, (_, pats) in enumerate(table):
        for pat in pats:
            if pat.endswith("/"):
                hit = path == pat[:-1] or path.startswith(pat)
            else:
                hit = fnmatch.fnmatch(path + ".py", pat) or fnmatch.fnmatch(path + "/__init__.py", pat)
            if hit and len(pat) > best_len:
                best, best_len = i, len(pat)
    return best


def _shared(module: str) -> bool:
    """Is ``module`` in the shared layer? (``validate`` itself holds only the version.)"""
    if module == "validate":
        return True
    for s in SHARED_LAYER:
        name = s.removesuffix(".py").replace("/", ".")
        if module == name or module.startswith(name + "."):
            return True
    return False


def violations(sources, table=None) -> list[str]:
    """The broken rules of ``sources``: (module name, source text, is a package) triples."""
    table = layer_table() if table is None else table
    names = {me for me, _, _ in sources}
    bad, graph = [], {}
    for me, text, is_package in sources:
        side = me.split(".")[0]
        mine = 0 if me == "validate" else layer_of(me, table)
        if mine is None:
            bad.append(f"{me} is in no row of ARCHITECTURE.md's layer table")
        tree = ast.parse(text)
        lines = text.splitlines()
        deps = set()
        for node, func in import_nodes(tree):
            for m, name in _imported(node, me, is_package):
                if m.split(".")[0] not in PACKAGES:
                    continue
                top = m.split(".")[0]
                if name and name.startswith("_") and not name.startswith("__"):
                    bad.append(f"{me} imports the private name {m}.{name}")
                if side in ("gmm", "fem"):
                    other = "fem" if side == "gmm" else "gmm"
                    if top == other or (top == "validate" and not _shared(m)):
                        bad.append(f"{me} imports {m}")
                elif _shared(me) and me != "validate" and not _shared(m):
                    bad.append(f"{me} (shared layer) imports {m}")
                theirs = 0 if m == "validate" else layer_of(m, table)
                if mine is not None and theirs is not None and theirs > mine:
                    bad.append(f"{me} ({table[mine][0]}) imports {m} ({table[theirs][0]}), a layer below it")
                if m in names and m != me and not me.startswith(m + "."):
                    deps.add(m)
            if func is not None and not _has_reason(lines, node.lineno):
                bad.append(f"{me}:{node.lineno} imports inside {func.name}() without a comment saying why")
        graph[me] = deps
    bad += [f"import cycle: {' -> '.join(c)}" for c in cycles(graph)]
    return bad


def _has_reason(lines: list[str], lineno: int) -> bool:
    """A comment on the import's line, or on the line above its block of import lines."""
    if "#" in lines[lineno - 1]:
        return True
    k = lineno - 2
    while k >= 0 and re.match(r"\s*(from\s+\S+\s+)?import\s", lines[k]):
        k -= 1
    return k >= 0 and lines[k].strip().startswith("#")


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component of more than one module (Tarjan), each as a closed
    path through it."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp) + [sorted(comp)[0]])

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def project_sources():
    files = sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))
    return [(_module_name(f), f.read_text(), f.name == "__init__.py") for f in files]


def test_the_layer_table_is_the_shared_layer_and_the_packages():
    """The table's first row is :data:`validate.cache.SHARED_LAYER`, and every package that
    pyproject.toml installs is a package on disk and the other way round (a package missing
    there is missing from a wheel)."""
    table = layer_table()
    assert {p.removeprefix("validate/") for p in table[0][1]} == \
        {s.removeprefix("validate/") + ("/" if not s.endswith(".py") else "") for s in SHARED_LAYER}
    listed = re.search(r"^packages = \[(.*)\]", (ROOT / "pyproject.toml").read_text(), re.M).group(1)
    on_disk = {_module_name(p.parent / "__init__.py") for pkg in PACKAGES for p in (ROOT / pkg).rglob("__init__.py")}
    assert set(re.findall(r'"([\w.]+)"', listed)) == on_disk


def test_the_import_rule_holds():
    sources = project_sources()
    assert len(sources) > 40
    assert violations(sources) == []


@pytest.mark.parametrize("where, line, words", [
    ("gmm/modes.py", "from fem.build import build_model", "gmm.modes imports fem.build"),
    ("fem/modal.py", "import gmm.linear", "fem.modal imports gmm.linear"),
    ("gmm/rom.py", "from validate.pipeline import Runner", "gmm.rom imports validate.pipeline"),
    ("fem/fields.py", "from validate import compare", "fem.fields imports validate.compare"),
    ("validate/signals.py", "from .runs import Runs", "validate.signals (shared layer) imports validate.runs"),
    ("validate/case/load.py", "    from gmm.modes import modes_from_case  # a reason",
     "validate.case.load (shared layer) imports gmm"),
    ("validate/runs.py", "from .pipeline import Runner", "validate.runs (run) imports validate.pipeline (application)"),
    ("validate/profiles.py", "from .cli import UserError", "validate.profiles (application) imports validate.cli"),
    ("validate/runs.py", "from .cache import _json_default", "private name validate.cache._json_default"),
    ("validate/compare.py", "    from .report import write_report",
     "imports inside _probe() without a comment saying why"),
    ("validate/mass_mac.py", "from .compare import compare", "import cycle: validate.compare -> validate.mass_mac"),
])
def test_the_import_rule_test_fails_when_the_rule_is_broken(where, line, words):
    """The check is not vacuous: one forbidden import (at module level or inside a function)
    added to a module's source is reported, with every other module as it is."""
    src = ROOT / where
    text = src.read_text()
    text += f"\n\ndef _probe():\n{line}\n" if line.startswith("    ") else f"\n{line}\n"
    me = _module_name(src)
    sources = [(m, text if m == me else t, pkg) for m, t, pkg in project_sources()]
    found = violations(sources)
    assert any(words in v for v in found), found


def test_a_module_missing_from_the_table_is_reported():
    table = [(layer, [p for p in pats if p != "validate/studies.py"]) for layer, pats in layer_table()]
    assert "validate.studies is in no row of ARCHITECTURE.md's layer table" in violations(project_sources(), table)


# --------------------------------------------------------------------------- the cache key


PROBE = textwrap.dedent("""
    import json, sys
    from validate.cache import Cache
    from validate.case import load_case

    class R:
        def __init__(self, d): self.d = d
        def to_dict(self): return self.d

    cache = Cache(sys.argv[1])
    case = load_case(sys.argv[2])
    key = cache.key(case, "probe", "none", {"x": 1})
    cache.get_or_compute(key, lambda: R({"value": 42}), lambda d: d)
    print(json.dumps(cache.stats.as_dict()))
""")


def _run_probe(tree: Path, cache: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", PROBE, str(cache), str(ROOT / "cases" / "tbeam_chen2022.toml")],
                         cwd=tree, env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_cache_key_covers_model_source_only(tmp_path):
    """In a copy of the packages: an entry written once is hit again after an edit of the report,
    the figures, the comparison and a command, or a comment in a model module, and recomputed
    after an edit of a model module's code."""
    tree = tmp_path / "tree"
    for pkg in PACKAGES:
        shutil.copytree(ROOT / pkg, tree / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    assert _run_probe(tree, cache) == {"hits": 0, "computed": 1, "corrupt": 0}
    for presentation in ("validate/report.py", "validate/figures.py", "validate/compare.py",
                         "validate/commands/modal.py", "validate/notebook.py"):
        with open(tree / presentation, "a") as f:
            f.write("\n# an edit that changes no number\n")
    assert _run_probe(tree, cache) == {"hits": 1, "computed": 0, "corrupt": 0}
    with open(tree / "gmm" / "modes.py", "a") as f:
        f.write("\n# a comment in a model module: not its code\n")
    assert _run_probe(tree, cache) == {"hits": 1, "computed": 0, "corrupt": 0}
    with open(tree / "gmm" / "modes.py", "a") as f:
        f.write("\nMODEL_EDIT = 1\n")
    assert _run_probe(tree, cache) == {"hits": 0, "computed": 1, "corrupt": 0}


def test_model_sources_exist():
    """Every entry of the digest names real source (a renamed module must not drop out of it)."""
    for s in MODEL_SOURCES:
        assert (ROOT / s).exists(), s
