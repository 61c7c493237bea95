"""The executor layer (validate.executor): independent runs serially or on dask.distributed.

Default run (~25 s): a small FE sweep of the T-beam with the corotational element (4 runs of
3 simulated seconds far above the first resonance, ~0.5 s each) computed serially, on a
LocalCluster of 1 worker process and on one of 2 gives identical numbers -- the table and every
sample of every stored time series; a task that kills its worker process mid-run becomes a
failed row while the rest of the sweep completes and is cached; Ctrl-C cancels what is
outstanding and leaves in the cache exactly the runs that completed; a failing task in a serial
run is a failed outcome, not a lost batch.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest

from validate.cache import Cache
from validate.executor import Executor, Failed, Job, WorkerLost
from validate.results import ResponseResult
from validate.runs import Runs, rom_start

from .conftest import TBEAM

COROT = ['fem.element="corotational"']
W0 = 8e-4
#: 24-37 half-power half-bandwidths above omega_1 = 32.063: one LAGRANGE orbit each (a
#: "single" start), so the sweep has exactly one run per Omega
OMEGAS = [32.5, 32.66, 32.8, 33.0]
T_MAX = 2.5            # the steady window (10 periods) is 1.9-2.0 s here
TIMES = ("wall_time", "cpu_time")


@pytest.fixture(scope="module")
def case():
    from validate.case import load_case

    return load_case(TBEAM, COROT)


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 worker processes for the module (a worker process takes seconds to
    import the models and load the compiled corotational kernels). Its scheduler gives up on a
    task at the first death of its worker (production reruns it once,
    :data:`validate.executor.SCHEDULER_CONFIG`): one kill shows a lost task."""
    import validate.executor

    mp = pytest.MonkeyPatch()
    mp.setitem(validate.executor.SCHEDULER_CONFIG, "distributed.scheduler.allowed-failures", 0)
    with Executor(workers=2, progress=False) as ex:
        ex.client()
        mp.undo()
        yield ex


def _workers(ex, n: int) -> Executor:
    """``ex`` with its LocalCluster scaled to ``n`` worker processes."""
    client = ex.client()
    client.cluster.scale(n)
    deadline = time.time() + 60
    while len(client.scheduler_info()["workers"]) != n and time.time() < deadline:
        time.sleep(0.1)
    assert len(client.scheduler_info()["workers"]) == n
    return ex


_STARTS: dict = {}


def _start(case, omega: float) -> ResponseResult:
    """The LAGRANGE orbit that starts the FE run at omega, found once for the module (on the
    client, identically for every executor)."""
    key = (case.hash(), omega)
    if key not in _STARTS:
        _STARTS[key] = rom_start(case, "LAGRANGE", omega, W0)[1]
    return _STARTS[key]


def _sweep(case, cache, executor) -> pd.DataFrame:
    """Steady FE runs at OMEGAS from the LAGRANGE orbits, computed together on ``executor`` (the
    report's way, :meth:`Runs.prefetch`): a row per Omega with ended ("failed: <error>" for a run
    that gave no result), fe_amplitude and the run's times."""
    runs = Runs(case, cache)
    jobs = [runs.fe_job(om, W0, _start(case, om), T_MAX) for om in OMEGAS]
    rows = []
    for om, o in zip(OMEGAS, runs.prefetch(jobs, executor)):
        if isinstance(o, Failed):
            rows.append({"omega": om, "ended": f"failed: {type(o.exception).__name__}: {o.error}",
                         "fe_amplitude": np.nan, "wall_time": np.nan, "cpu_time": np.nan})
        else:
            rows.append({"omega": om, "ended": o.ended, "fe_amplitude": o.amplitude, "wall_time": o.wall_time,
                         "cpu_time": o.info.get("cpu_time", np.nan)})
    return pd.DataFrame(rows)


def _stored(case, cache, runs) -> list[ResponseResult]:
    """The cached FE results of a sweep's rows (the keys the sweep used)."""
    r = Runs(case, cache, compute=False)
    return [r.resolve(r.fe_job(om, W0, _start(case, om), T_MAX)) for om in runs["omega"]]


# --------------------------------------------------------------------------- cheap tasks


@dataclass
class Value:
    """A result with ``to_dict`` (what a task returns)."""

    x: float

    def to_dict(self) -> dict:
        return {"x": self.x}


@dataclass(frozen=True)
class Square:
    x: float
    sleep: float = 0.0

    def __call__(self) -> Value:
        time.sleep(self.sleep)
        if self.x < 0:
            raise ValueError(f"negative x {self.x}")
        return Value(self.x ** 2)


@dataclass(frozen=True)
class Interrupt:
    """Ctrl-C arriving while this task runs (serially, in the client)."""

    def __call__(self):
        raise KeyboardInterrupt


def _job(case, cache, task, name="square") -> Job:
    return Job(cache.key(case, "test", name, {"task": repr(task)}), task, lambda d: Value(d["x"]), repr(task))


def test_serial_failure_is_an_outcome_and_interrupt_keeps_cache(case, tmp_path):
    cache = Cache(tmp_path)
    ex = Executor(progress=False)
    jobs = [_job(case, cache, Square(2.0)), _job(case, cache, Square(-1.0)), _job(case, cache, Square(3.0)),
            _job(case, cache, Square(2.0))]
    out = ex.run(cache, jobs)
    assert [o.x for o in (out[0], out[2], out[3])] == [4.0, 9.0, 4.0]
    assert isinstance(out[1], Failed) and out[1].error == "ValueError: negative x -1.0"
    # the duplicate job is computed once; the failure is not cached
    assert cache.stats.computed == 2 and len(list(tmp_path.rglob("*.entry"))) == 2
    # Ctrl-C in the middle: raised, the completed run stored, nothing after it run
    jobs = [_job(case, cache, Square(5.0)), _job(case, cache, Interrupt(), "interrupt"), _job(case, cache, Square(6.0))]
    with pytest.raises(KeyboardInterrupt):
        ex.run(cache, jobs)
    assert cache.get(jobs[0].key, jobs[0].decode) == Value(25.0)
    assert cache.get(jobs[2].key, jobs[2].decode) is None
    assert not list(tmp_path.rglob("*.tmp"))


@dataclass(frozen=True)
class NoOrbit:
    """A task whose failure is its outcome (validate.executor.Deterministic), counting its calls
    in a file."""

    calls: str

    def __call__(self):
        from pathlib import Path

        from validate.executor import Deterministic

        p = Path(self.calls)
        p.write_text(str(int(p.read_text() or 0) + 1) if p.exists() else "1")
        raise Deterministic("ShootingError: slow residual 3e-04 (tol 1e-08)")


def test_a_deterministic_failure_is_cached_as_a_failure(case, tmp_path):
    """A task raising Deterministic (the shooting's Newton failing from its start) is a Failed
    outcome whose one-line error is cached: the next run reads it back as the same Failed without
    calling the task; any other failure is not cached (test above)."""
    cache = Cache(tmp_path / "cache")
    calls = tmp_path / "calls"
    job = _job(case, cache, NoOrbit(str(calls)), "no-orbit")
    for _ in range(2):
        out = Executor(progress=False).run(cache, [job, _job(case, cache, Square(2.0))])
        assert isinstance(out[0], Failed) and out[0].error == "ShootingError: slow residual 3e-04 (tol 1e-08)"
        assert out[1] == Value(4.0)
    assert calls.read_text() == "1" and cache.stats.hits == 2 and cache.stats.computed == 1


def test_interrupt_cancels_outstanding_on_cluster(case, cluster, tmp_path, monkeypatch):
    """Ctrl-C (here: raised in the main thread once the first result is stored) cancels every
    outstanding future on the cluster; the cache holds exactly the completed run. The
    KeyboardInterrupt is raised where a Ctrl-C during the write would surface, not by
    ``_thread.interrupt_main``: a simulated signal is handled at whatever bytecode runs next, which
    on a loaded machine can be a finalizer, where Python prints and drops the exception."""
    cache = Cache(tmp_path)
    jobs = [_job(case, cache, Square(7.0)), _job(case, cache, Square(8.0, sleep=3.0)),
            _job(case, cache, Square(9.0, sleep=3.0))]
    put = cache.put

    def put_then_interrupt(*args, **kwargs):
        put(*args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(cache, "put", put_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        cluster.run(cache, jobs)
    assert cache.get(jobs[0].key, jobs[0].decode) == Value(49.0)
    assert [cache.get(j.key, j.decode) for j in jobs[1:]] == [None, None]
    assert len(list(tmp_path.rglob("*.entry"))) == 1 and not list(tmp_path.rglob("*.tmp"))
    client = cluster.client()
    deadline = time.time() + 10
    while client.run_on_scheduler(_task_count) and time.time() < deadline:
        time.sleep(0.1)
    assert client.run_on_scheduler(_task_count) == 0       # nothing left on the scheduler


def _task_count(dask_scheduler=None) -> int:
    return len(dask_scheduler.tasks)


def test_code_mismatch_is_refused(case, tmp_path):
    """A worker whose model code differs from the client's would file its numbers under a key
    that does not describe them: it refuses the task."""
    from dataclasses import replace

    from validate.executor import CodeMismatch, execute

    cache = Cache(tmp_path)
    job = _job(case, cache, Square(2.0))
    with pytest.raises(CodeMismatch, match="install the client's code"):
        execute(job.task, job.key.version + "-other")
    out = Executor(progress=False).run(cache, [replace(job, key=replace(job.key, version="0.0.0+src.other"))])
    assert isinstance(out[0], Failed) and out[0].error.startswith("CodeMismatch")


def test_worker_lost_is_reported_by_pipeline():
    """A lost worker is a run that did not succeed (a Missing in a report), not a bug."""
    from validate.pipeline import SOLVER_ERRORS

    assert issubclass(WorkerLost, SOLVER_ERRORS)


# --------------------------------------------------------------------------- FE sweeps


def test_serial_one_and_two_workers_identical(case, cluster, tmp_path):
    """The same sweep serially, on 1 worker process and on 2: the same table (but for the wall
    and CPU times) and, bit for bit, the same stored time series -- the workers compute with the
    client's code and one BLAS thread, the client stores what they return."""
    tables, caches = {}, {}
    # 2 workers first, then the same (warm) cluster scaled down to 1
    for name in ("serial", "2 workers", "1 worker"):
        ex = Executor(progress=False) if name == "serial" else _workers(cluster, int(name[0]))
        caches[name] = Cache(tmp_path / name.replace(" ", "-"))
        tables[name] = _sweep(case, caches[name], ex)
        assert caches[name].stats.computed == len(OMEGAS) and caches[name].stats.hits == 0, name
    ref = tables["serial"]
    assert len(ref) == len(OMEGAS) and not ref["ended"].str.startswith("failed").any()
    assert np.all(ref["fe_amplitude"] > 1e-3)          # real runs: mm-size orbits
    for name in ("1 worker", "2 workers"):
        pd.testing.assert_frame_equal(tables[name].drop(columns=list(TIMES)), ref.drop(columns=list(TIMES)),
                                      check_exact=True)
    stored = {name: _stored(case, c, ref) for name, c in caches.items()}
    for name in ("1 worker", "2 workers"):
        for a, b in zip(stored["serial"], stored[name]):
            assert np.array_equal(a.t, b.t) and len(a.t) > 100
            for ch in a.channels:
                assert np.array_equal(a.channels[ch], b.channels[ch]), (name, ch)
    # a rerun on the cluster reads every run from the cache it was written to
    again = Cache(caches["2 workers"].root)
    _sweep(case, again, cluster)
    assert again.stats.hits == len(OMEGAS) and again.stats.computed == 0


@dataclass(frozen=True)
class KillAt:
    """A test-only task: the FE run ``task``, except at ``omega`` where it kills its own process
    mid-run (after its first steps: as a crash in compiled code or the OOM killer would)."""

    task: object
    omega: float

    def __call__(self):
        if self.task.omega == self.omega:
            time.sleep(0.3)
            os._exit(3)
        return self.task()


def test_killed_worker_is_a_failed_row_rest_completes(case, cluster, tmp_path, monkeypatch):
    """The task of one Omega kills its worker process; that row says so, the other runs complete
    (on the other worker and the restarted one) and are cached, the failed one is not."""
    from dataclasses import replace

    killed = OMEGAS[1]
    fe_job = Runs.fe_job

    def with_killer(self, *args, **kwargs):
        job = fe_job(self, *args, **kwargs)
        return replace(job, task=KillAt(job.task, killed))

    monkeypatch.setattr(Runs, "fe_job", with_killer)
    cache = Cache(tmp_path / "c")
    two_workers = _workers(cluster, 2)
    runs = _sweep(case, cache, two_workers)
    bad = runs[runs["omega"] == killed]
    assert len(bad) == 1 and bad["ended"].iloc[0].startswith("failed: WorkerLost")
    assert np.isnan(bad["fe_amplitude"].iloc[0])
    good = runs[runs["omega"] != killed]
    assert len(good) == len(OMEGAS) - 1 and set(good["ended"]) <= {"converged", "max_time"}
    assert np.all(good["fe_amplitude"] > 1e-3)
    assert cache.stats.computed == len(OMEGAS) - 1
    assert len(list(cache.root.rglob("*.entry"))) == len(OMEGAS) - 1
    # the cluster is whole again: the nannies restart the killed workers
    two_workers.client().wait_for_workers(2, timeout=60)


def test_a_cluster_with_no_worker_left_fails_the_waiting_runs(case, cluster, tmp_path, monkeypatch):
    """Every worker gone (the cluster scaled to none): after NO_WORKER_S each run still waiting is
    a failed outcome naming why, and nothing is cached; the client does not wait for ever."""
    import validate.executor

    monkeypatch.setattr(validate.executor, "WATCH_S", 0.2)
    monkeypatch.setattr(validate.executor, "NO_WORKER_S", 1.0)
    cache = Cache(tmp_path)
    try:
        t0 = time.time()
        out = _workers(cluster, 0).run(cache, [_job(case, cache, Square(x)) for x in (2.0, 3.0, 4.0)])
        assert time.time() - t0 < 30
        assert all(isinstance(o, Failed) and isinstance(o.exception, WorkerLost) for o in out)
        assert all("no dask worker left for 1 s" in o.error for o in out)
        assert cache.stats.computed == 0 and not list(cache.root.rglob("*.entry"))
    finally:
        _workers(cluster, 2)


# --------------------------------------------------------------------------- command line


@pytest.mark.parametrize("args, words", [
    (["--workers", "0"], ["--workers 0", "worker processes in 1..", "the cores"]),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], ["not allowed with argument"]),
    (["--scheduler", "nowhere"], ["--scheduler nowhere", "tcp://HOST:PORT"]),
    (["--scheduler", "tcp://127.0.0.1:9"], ["--scheduler tcp://127.0.0.1:9", "cannot connect",
                                            "running dask scheduler"]),
])
def test_bad_executor_options_are_one_line(capsys, monkeypatch, args, words):
    """Bad --workers / --scheduler: one line naming the option, before any run (port 9: nothing
    listens there; the connection gives up after CONNECT_TIMEOUT, shortened here)."""
    import validate.executor
    from validate.cli import main

    monkeypatch.setattr(validate.executor, "CONNECT_TIMEOUT", 1)
    monkeypatch.delenv("GMMVAL_SCHEDULER", raising=False)
    try:
        rc = main(["check", str(TBEAM), "--no-progress", *args])
    except SystemExit as exc:          # argparse's own one-line error (validate.cli._Parser)
        rc = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and all(w in err[0] for w in words), err


def test_scheduler_from_environment(monkeypatch):
    monkeypatch.setenv("GMMVAL_SCHEDULER", "tcp://10.0.0.1:8786")
    assert Executor.from_options().scheduler == "tcp://10.0.0.1:8786"
    assert Executor.from_options(workers=2).scheduler is None          # --workers wins over the environment
    monkeypatch.delenv("GMMVAL_SCHEDULER")
    assert not Executor.from_options().distributed


def test_studies_on_the_cluster_are_the_serial_studies(cluster, tmp_path, capsys):
    """`gmmval study --workers N`: the studies are computed together on the cluster and filed under the
    keys a serial run uses -- the same numbers, read back without computing anything."""
    import json

    from validate.case import load_case
    from validate.runs import Runs
    from validate.studies import run_and_print, run_study

    case = load_case(TBEAM)
    names = ("residuals", "scaling")
    serial = {n: run_study(case, n, runs=Runs(case, Cache(tmp_path / "serial"))) for n in names}
    ex = _workers(cluster, 2)
    assert run_and_print(case, names, runs=Runs(case, Cache(tmp_path / "cluster")), progress=False, executor=ex) == 0
    again = Cache(tmp_path / "cluster")
    read = {n: run_study(case, n, runs=Runs(case, again)) for n in names}
    assert again.stats.computed == 0 and again.stats.hits == len(names)
    assert json.dumps(read, sort_keys=True) == json.dumps(serial, sort_keys=True)
    assert "A/A_linear" in capsys.readouterr().out        # the scaling study printed


def test_rom_sweeps_and_curves_on_the_cluster_are_the_serial_ones(cluster, tmp_path):
    """The report's ROM runs as jobs (Runs.rom_sweep_job: what the pipeline hands the
    executor): computed on 2 workers they are the serial results bit for bit, and the serial
    methods then read them from the cache."""
    from validate.case import load_case
    from validate.runs import Runs

    case = load_case(TBEAM)
    ser, par = Runs(case, Cache(tmp_path / "s")), Runs(case, Cache(tmp_path / "p"))

    def jobs(runs):
        return ([runs.rom_sweep_job(m, 0.0008, 31.8, 32.4, 13, d, 2) for m in ("LAGRANGE", "CNDM") for d in ("up", "down")]
                + [runs.rom_curve_job("LAGRANGE", 0.0008, 31.8, 32.4, 2, 5)])
    a = Executor(progress=False).run(ser.cache, jobs(ser))
    b = _workers(cluster, 2).run(par.cache, jobs(par))
    assert not any(isinstance(o, Failed) for o in a + b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.amplitude, y.amplitude)
        np.testing.assert_array_equal(x.values, y.values)
    for x, y in zip(a[:-1], b[:-1]):
        assert x.info["folds"] == y.info["folds"]
    assert a[-1].folds == b[-1].folds
    again = Cache(tmp_path / "p")
    s = Runs(case, again).rom_sweep("CNDM", 0.0008, 31.8, 32.4, 13, "down", 2)
    np.testing.assert_array_equal(s.amplitude, a[3].amplitude)
    assert again.stats.computed == 0 and again.stats.hits == 1
