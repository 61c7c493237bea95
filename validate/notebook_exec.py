"""Execute the comparison notebook when the report is written, so a viewer of the committed
``compare.ipynb`` sees its tables and figures, not only its code.

The kernel is the current interpreter's and imports this tree's packages; it runs in the
notebook's directory, so its relative paths resolve as for a reader. The cells read the cache: seconds.
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import nbformat

#: seconds a cell may take (they read the cache; the other-case cell computes a GMM modal analysis, under a second)
CELL_TIMEOUT = 300


def execute(nb: nbformat.NotebookNode, cwd: str | Path) -> str:
    """Run every cell of ``nb`` in place (outputs kept, also those of a failing cell): ``""`` when every
    cell ran, else one line saying which cell failed and why (the notebook keeps the error output)."""
    # the Jupyter stack (~0.5 s) is loaded only when a notebook is executed
    from jupyter_client.kernelspec import NATIVE_KERNEL_NAME
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    here = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "PYDEVD_DISABLE_FILE_VALIDATION": "1",
           "PYTHONPATH": os.pathsep.join([here] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name=NATIVE_KERNEL_NAME, allow_errors=False,
                            record_timing=False, resources={"metadata": {"path": str(cwd)}})
    try:
        # the kernel's own stderr (its transport notice) is not the report's
        client.execute(env=env, stderr=subprocess.DEVNULL)
    except CellExecutionError as exc:
        first = str(exc).strip().splitlines()
        return f"notebook cell failed: {first[-1] if first else exc}"
    except Exception as exc:        # no kernel (ipykernel missing, a sandbox without sockets)
        return f"notebook not executed: {type(exc).__name__}: {exc}"
    return ""
