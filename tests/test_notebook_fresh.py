"""The committed comparison notebooks run from a fresh clone, on an empty cache.

The tracked files are copied to a new directory (no ``.gmmval-cache``), the kernel imports the
packages of that copy (PYTHONPATH), and every cell of ``reports/<case>/compare.ipynb`` executes
without an error; the cells whose results are not cached say so and name the ``gmmval report``
command that computes them. Nothing long is computed (only the sub-second GMM modal analysis).
"""
from __future__ import annotations

import shutil
import subprocess
import time

import nbformat
import pytest

from .conftest import ROOT


def fresh_clone(dest):
    """The tracked files of the work tree (with their current content) under ``dest``."""
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for rel in filter(None, files.decode().split("\0")):
        src = ROOT / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    return dest


@pytest.mark.parametrize("case", ["tbeam_chen2022", "slewing_balthazar_null"])
def test_committed_notebook_runs_on_empty_cache(tmp_path, monkeypatch, case):
    from jupyter_client.kernelspec import NATIVE_KERNEL_NAME
    from nbclient import NotebookClient

    clone = fresh_clone(tmp_path / "clone")
    assert not (clone / ".gmmval-cache").exists()
    monkeypatch.setenv("PYTHONPATH", str(clone))        # the kernel imports this tree, not an installed one
    monkeypatch.delenv("GMMVAL_CACHE", raising=False)
    nb_dir = clone / "reports" / case
    nb = nbformat.read(nb_dir / "compare.ipynb", as_version=4)
    t0 = time.perf_counter()
    NotebookClient(nb, timeout=120, kernel_name=NATIVE_KERNEL_NAME, allow_errors=False,
                   resources={"metadata": {"path": str(nb_dir)}}).execute()
    wall = time.perf_counter() - t0
    outputs = [(i, o) for i, c in enumerate(nb.cells) if c.cell_type == "code" for o in c.outputs]
    assert not [o for _, o in outputs if o.output_type == "error"]
    stderr = [o.text for _, o in outputs if o.output_type == "stream" and o.name == "stderr"]
    assert not stderr, stderr                             # no foreign warnings in the notebook either
    text = "\n".join(o.text for _, o in outputs if o.output_type == "stream")
    assert "not in the cache" in text and f"gmmval report cases/{case}.toml --profile fast" in text
    assert wall < 90, f"the notebook took {wall:.0f} s on an empty cache: it must not compute long runs"
