"""The architecture's two rules (ARCHITECTURE.md), checked on the source itself.

1. The import rule: gmm and fem import nothing of each other, and of validate only the shared
   layer (:data:`validate.cache.SHARED_LAYER`); the shared layer imports neither gmm nor fem nor
   the rest of validate. Every import statement counts, also those inside functions.
2. The cache key digests only the source that determines the numbers
   (:data:`validate.cache.MODEL_SOURCES`): editing a presentation module keeps a cached result,
   editing a model module does not.
"""
import ast
import os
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


def imports_of(text: str, module: str, is_package: bool) -> set[str]:
    """Absolute names of every project module a source imports (``import x.y``, ``from x import y``
    with y a module or a name, relative imports resolved)."""
    tree = ast.parse(text)
    package = module.split(".") if is_package else module.split(".")[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            # "from . import x" / "from validate import results": x may be a module
            out.update(f"{mod}.{a.name}" for a in node.names if _exists(f"{mod}.{a.name}"))
    return {m for m in out if m.split(".")[0] in PACKAGES}


def _exists(module: str) -> bool:
    p = ROOT.joinpath(*module.split("."))
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


def _shared(module: str) -> bool:
    """Is ``module`` in the shared layer? (``validate`` itself holds only the version.)"""
    if module == "validate":
        return True
    for s in SHARED_LAYER:
        name = s.removesuffix(".py").replace("/", ".")
        if module == name or module.startswith(name + "."):
            return True
    return False


def violations(sources) -> list[str]:
    """The broken rules of ``sources``: (module name, source text, is a package) triples."""
    bad = []
    for me, text, is_package in sources:
        side = me.split(".")[0]
        for m in sorted(imports_of(text, me, is_package)):
            top = m.split(".")[0]
            if side in ("gmm", "fem"):
                other = "fem" if side == "gmm" else "gmm"
                if top == other or (top == "validate" and not _shared(m)):
                    bad.append(f"{me} imports {m}")
            elif _shared(me) and me != "validate" and not _shared(m):
                bad.append(f"{me} (shared layer) imports {m}")
    return bad


def project_sources():
    files = sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))
    return [(_module_name(f), f.read_text(), f.name == "__init__.py") for f in files]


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
    ("validate/case/load.py", "    from gmm.modes import modes_from_case",
     "validate.case.load (shared layer) imports gmm"),
])
def test_the_import_rule_test_fails_when_the_rule_is_broken(where, line, words):
    """The check is not vacuous: one forbidden import (at module level or inside a function)
    added to a module's source is reported."""
    src = ROOT / where
    text = src.read_text()
    text += f"\n\ndef _probe():\n{line}\n" if line.startswith("    ") else f"\n{line}\n"
    found = violations([(_module_name(src), text, src.name == "__init__.py")])
    assert any(words in v for v in found), found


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
    import json

    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", PROBE, str(cache), str(ROOT / "cases" / "tbeam_chen2022.toml")],
                         cwd=tree, env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_cache_key_covers_model_source_only(tmp_path):
    """In a copy of the packages: an entry written once is hit again after an edit of the report,
    the figures, the comparison and a command, and recomputed after an edit of a model module."""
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
        f.write("\n# an edit of a model module\n")
    assert _run_probe(tree, cache) == {"hits": 0, "computed": 1, "corrupt": 0}


def test_model_sources_exist():
    """Every entry of the digest names real source (a renamed module must not drop out of it)."""
    for s in MODEL_SOURCES:
        assert (ROOT / s).exists(), s
