"""`gmmval notebook`: the generated comparison notebook executes headless without cell errors."""
import json
import os
from pathlib import Path

import nbformat
import pytest

from validate.cache import Cache
from validate.case import load_case
from validate.cli import main
from validate.profiles import get_profile

from .report_support import CHEAP, TBEAM, shared_cache


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return shared_cache(tmp_path_factory)


def _kernel_name() -> str:
    """The current interpreter's kernel: jupyter_client falls back to ipykernel's native spec
    ("python3", this sys.executable) when none is installed, so this needs no kernelspec."""
    from jupyter_client.kernelspec import NATIVE_KERNEL_NAME

    return NATIVE_KERNEL_NAME


def test_notebook_command_writes_valid_notebook(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["notebook", str(TBEAM), "--out", "out", "--cache", "c"]) == 0
    path = tmp_path / "out" / "tbeam_chen2022" / "compare.ipynb"
    assert str(path.relative_to(tmp_path)) in capsys.readouterr().out
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    src = "\n".join(c.source for c in nb.cells)
    assert "ROOT = '../..'" in src and "CACHE_DIR = 'c'" in src
    assert "side_by_side_variants" in src and "side_by_side_cases" in src
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code")


def test_generated_notebook_executes_headless(tmp_path, cache, monkeypatch):
    """Fill the cache with a report run, generate the notebook beside it and execute every
    cell with nbclient: no cell may raise; the results come from the cache (nothing computed
    except the sub-second GMM modal analysis of the second case)."""
    from nbclient import NotebookClient

    from validate.report import write_report

    monkeypatch.chdir(tmp_path)
    path, summ = write_report(load_case(TBEAM), get_profile("fast", CHEAP), "reports", Cache(cache),
                              progress=False)
    nb_path = path / "compare.ipynb"
    nb = nbformat.read(nb_path, as_version=4)
    assert f"CACHE_DIR = {str(cache)!r}" in nb.cells[1].source
    assert f"PROFILE_SET = {list(CHEAP)!r}" in nb.cells[1].source
    client = NotebookClient(nb, timeout=300, kernel_name=_kernel_name(), allow_errors=False,
                            resources={"metadata": {"path": str(path)}})
    # the kernel imports this checkout's code (as validate.notebook_exec does), not an installed copy
    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    client.execute(env=env)     # raises CellExecutionError on the first failing cell
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "\n".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    # the metrics the notebook prints are the report's (same cached results)
    first = next(m for m in summ["metrics"] if m["value"] is not None)
    assert first["key"] in text
    images = [o for o in outputs if o.output_type == "display_data" and "image/png" in o.data]
    assert len(images) >= 3            # frequency errors, mode shapes, FRC at least
    tables = [o for o in outputs if o.output_type in ("display_data", "execute_result") and "text/html" in o.data]
    assert len(tables) >= 2            # frequency table and the side-by-side tables
    # nothing that changes from run to run (the committed notebook stays as it is when regenerated)
    assert not any("wall_time" in json.dumps(o.get("data", {})) for o in tables)
    assert json.dumps(nb.cells[-1].outputs).count("omega_1") >= 1
