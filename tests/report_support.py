"""Shared pieces of the report, check and notebook tests (not a test module)."""
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TBEAM = ROOT / "cases" / "tbeam_chen2022.toml"

#: --profile-set tweaks of these tests: none. The fast profile itself is what they run (it is
#: what CI runs): shortening the ROM sweeps would make them slower, not faster (coarse steps send
#: the continuation into arclength traces), and every result is computed once per session.
CHEAP: tuple[str, ...] = ()

_SHARED: dict = {}


def shared_cache(tmp_path_factory) -> Path:
    """One cache directory for the whole session: each result is computed once by whichever
    test needs it first."""
    if "cache" not in _SHARED:
        # GMMVAL_TEST_CACHE: a cache directory of the caller's (a developer's warm cache; .ci/run's,
        # CI leaves it unset and starts cold)
        env = os.environ.get("GMMVAL_TEST_CACHE")
        _SHARED["cache"] = Path(env) if env else tmp_path_factory.mktemp("gmmval-cache")
    return _SHARED["cache"]


class Raises:
    """A run's task that fails with ``exc`` (picklable: it would fail the same way on a worker)."""

    def __init__(self, exc: Exception):
        self.exc = exc

    def __call__(self):
        raise self.exc


def failing_runs(monkeypatch, method: str, exc: Exception) -> None:
    """Make every job of ``validate.runs.Runs.<method>`` (``fe_job``, ``fe_modal_job``) fail with
    ``exc`` when it is run, under a key of its own (a cached result of the real run is not
    read): the solver giving up, as the pipeline and the executor see it."""
    from dataclasses import replace

    from validate.runs import Runs

    make = getattr(Runs, method)

    def failing(self, *args, **kwargs):
        job = make(self, *args, **kwargs)
        return replace(job, key=replace(job.key, model=f"{job.key.model} (test: fails)"), task=Raises(exc))

    monkeypatch.setattr(Runs, method, failing)


def cheap_args(cache: Path) -> list[str]:
    out = ["--cache", str(cache), "--no-progress"]
    for t in CHEAP:
        out += ["--profile-set", t]
    return out


def gmmval(args, cwd, **kw) -> subprocess.CompletedProcess:
    """Run the gmmval command line in a fresh interpreter."""
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "validate.cli", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, **kw)
