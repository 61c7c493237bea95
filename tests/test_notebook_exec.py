"""`gmmval report` executes the comparison notebook it writes: the written compare.ipynb holds
the outputs of every code cell (tables, figures), none of them an error."""
import nbformat
import pytest

from .report_support import TBEAM, cheap_args, gmmval, shared_cache


@pytest.mark.slow
def test_report_writes_an_executed_notebook(tmp_path, tmp_path_factory):
    cache = shared_cache(tmp_path_factory)
    run = gmmval(["report", TBEAM, "--out", tmp_path / "reports", *cheap_args(cache)], cwd=tmp_path, timeout=1200)
    assert run.returncode == 0, run.stderr
    assert "notebook" not in run.stderr                   # no "notebook cell failed" warning
    nb = nbformat.read(tmp_path / "reports" / "tbeam_chen2022" / "compare.ipynb", as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.get("execution_count") for c in code)
    outputs = [o for c in code for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if o.output_type == "display_data" and "image/png" in o.data]
    tables = [o for o in outputs if o.output_type == "display_data" and "text/html" in o.data]
    assert len(images) >= 6 and len(tables) >= 4
    # the other-case cell says why its FE columns are empty
    assert "not in the cache" in "".join(o.get("text", "") for o in code[-1].outputs)
    print(f"{len(code)} code cells run: {len(images)} figures, {len(tables)} tables")

    bare = gmmval(["report", TBEAM, "--out", tmp_path / "bare", "--no-execute", *cheap_args(cache)],
                  cwd=tmp_path, timeout=1200)
    assert bare.returncode == 0, bare.stderr
    nb = nbformat.read(tmp_path / "bare" / "tbeam_chen2022" / "compare.ipynb", as_version=4)
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code")
