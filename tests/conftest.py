import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parents[1]
TBEAM = ROOT / "cases" / "tbeam_chen2022.toml"

#: the modules that read and fill the one session cache of tests/report_support.py
#: (``shared_cache``): under pytest-xdist they run in one worker, so each result in it is
#: computed once, as in a serial run
REPORT_CACHE = {"test_check", "test_findings", "test_mass_mac", "test_notebook", "test_notebook_exec",
                "test_report", "test_report_screen"}


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Each test's xdist group (``--dist loadgroup``, pyproject.toml): its module, or
    ``report-cache`` for the modules of :data:`REPORT_CACHE`. Before xdist's own hook, which
    reads the mark."""
    for item in items:
        mod = item.module.__name__.rsplit(".", 1)[-1] if getattr(item, "module", None) else item.nodeid
        item.add_marker(pytest.mark.xdist_group("report-cache" if mod in REPORT_CACHE else mod))


@pytest.fixture(scope="session")
def tbeam_case():
    from validate.case import load_case

    return load_case(TBEAM)


@pytest.fixture(scope="session")
def tbeam_modes(tbeam_case):
    from gmm.modes import modes_from_case

    return modes_from_case(tbeam_case, 8)
