"""The executor: independent cached runs, one after another or on a dask.distributed cluster.

A :class:`Job` is one run of :mod:`validate.runs` as plain data (cache key, picklable task, decoder).
:meth:`Executor.run` reads the cached jobs, computes the others by :func:`execute` (here, or on a ``LocalCluster`` of
single-threaded workers, or an existing scheduler) and writes each payload into the cache on the client as it arrives: a
worker needs the same code, never the cache. Serial and distributed runs share every step, so they give the same
numbers. A task that raises, or whose worker dies, becomes a :class:`Failed` outcome while the others complete; Ctrl-C
cancels the outstanding futures and leaves in the cache exactly the completed runs.
"""
from __future__ import annotations

import importlib.util
import logging
import os
import socket
import sys
import uuid
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Sequence

from threadpoolctl import threadpool_limits
from tqdm.auto import tqdm

from .cache import Cache, CacheKey, code_version, encode, pack
from .errors import UserError

#: environment variable naming a dask scheduler to submit to when no --workers/--scheduler is given
ENV_SCHEDULER = "GMMVAL_SCHEDULER"
#: seconds to wait for an existing scheduler before giving up with a one-line error
CONNECT_TIMEOUT = 10
#: the end of every one-line error about a scheduler address
EXPECTED_SCHEDULER = "expected the address of a running dask scheduler (`dask scheduler` prints it)"
#: the LocalCluster's scheduler settings: a task whose worker died is rerun once before it is lost
#: (a worker killed from outside gets a second chance; a crash that repeats takes down no third)
SCHEDULER_CONFIG = {"distributed.scheduler.allowed-failures": 1, "distributed.worker.profile.enabled": False}
#: no worker for NO_WORKER_S s (checked every WATCH_S) fails the runs still waiting (a nanny restarts one in seconds)
WATCH_S, NO_WORKER_S = 5.0, 120.0
#: the environment of LocalCluster workers: one thread for BLAS, OpenMP and numba in every
#: process (N processes on N cores; :func:`execute` also limits the BLAS pools of a remote worker)
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1"}


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity; the machine's count where unknown)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def probe_scheduler(address: str) -> None:
    """Raise :class:`validate.errors.UserError` unless ``address`` (``[tcp://]HOST:PORT``; other
    schemes are left to the client) sends the dask handshake within :data:`CONNECT_TIMEOUT` s: a
    server of another protocol accepts and waits, and ``distributed.Client`` with it."""
    timeout = CONNECT_TIMEOUT
    scheme, _, rest = address.rpartition("://")
    if scheme not in ("", "tcp"):
        return
    host, _, port = rest.rpartition(":")
    try:
        port_number = int(port)
    except ValueError:
        raise UserError(f"--scheduler {address}: expected a dask scheduler address tcp://HOST:PORT") from None
    try:
        with socket.create_connection((host.strip("[]") or "127.0.0.1", port_number), timeout=timeout) as s:
            s.settimeout(timeout)
            first = s.recv(8)
    except socket.timeout:
        raise UserError(f"--scheduler {address}: accepts connections but sent no dask handshake within {timeout:g} s "
                        f"(another kind of server?); {EXPECTED_SCHEDULER}") from None
    except OSError as exc:
        raise UserError(f"--scheduler {address}: cannot connect ({describe(exc)}); {EXPECTED_SCHEDULER}") from None
    if not first:
        raise UserError(f"--scheduler {address}: closed the connection without a dask handshake; {EXPECTED_SCHEDULER}")


@dataclass(frozen=True)
class Job:
    """One independent run: its cache ``key``; ``task``, a picklable callable without arguments
    returning a result with ``to_dict()``; ``decode``, the stored payload back into the result."""

    key: CacheKey
    task: Callable[[], Any]
    decode: Callable[[dict], Any]
    label: str = ""


class ExecutorFailure(RuntimeError):
    """A run that did not complete for a reason outside its own numerics."""


class WorkerLost(ExecutorFailure):
    """The worker process running a task died (killed, out of memory, a crash in compiled code)."""


class CodeMismatch(ExecutorFailure):
    """A worker runs other model code than the client (its results would be filed under the wrong key)."""


class Deterministic(RuntimeError):
    """A task's failure that is its outcome (the same code on the same input fails alike: a shooting
    Newton that does not converge): :meth:`Executor.run` caches it as a :class:`Failed`."""


#: the payload key of a cached :class:`Deterministic` failure
FAILED_ENTRY = "failed"


def _decoder(job: "Job") -> Callable[[dict], Any]:
    """The job's decoder, with a cached deterministic failure read back as a :class:`Failed`."""
    def decode(payload: dict):
        if set(payload) == {FAILED_ENTRY}:
            return Failed(job.label, payload[FAILED_ENTRY], Deterministic(payload[FAILED_ENTRY]))
        return job.decode(payload)
    return decode


@dataclass(frozen=True)
class Failed:
    """The outcome of a job that did not produce a result: ``error`` is one line, ``exception``
    the task's own exception (re-raised by :func:`unwrap`)."""

    label: str
    error: str
    exception: BaseException

    def __str__(self) -> str:
        return self.error


def unwrap(outcome):
    """The result of an outcome of :meth:`Executor.run`; raises the task's exception if it failed."""
    if isinstance(outcome, Failed):
        raise outcome.exception
    return outcome


def one_line(text) -> str:
    """A message on one line (a solver's multi-line text joined)."""
    return " ".join(part.strip() for part in str(text).splitlines() if part.strip())


def describe(exc: BaseException) -> str:
    """``Type: message`` on one line."""
    text = one_line(exc)
    if isinstance(exc, Deterministic):
        return text
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def execute(task: Callable[[], Any], version: str, packed: bool = False) -> tuple[Any, bytes | None]:
    """Run one task as every worker does, with one BLAS / OpenMP thread: its result and, with
    ``packed``, the cache entry's body (:func:`validate.cache.pack`, made on the worker).

    ``version`` is the client's :func:`validate.cache.code_version`: a worker with other model
    code raises :class:`CodeMismatch` rather than compute a result its key does not describe."""
    here = code_version()
    if here != version:
        raise CodeMismatch(f"this worker runs gmmval {here}, the client {version}: install the client's code on "
                           "every worker (same commit, same working tree)")
    with threadpool_limits(1):
        result = task()
    return result, (pack(encode(result)) if packed else None)


class Executor:
    """Where independent runs are computed.

    Parameters
    ----------
    workers : int, optional
        Start a ``dask.distributed.LocalCluster`` of this many single-threaded workers on first use (:meth:`close`).
    scheduler : str, optional
        Address of a running dask scheduler (``tcp://HOST:PORT``) to submit to instead.
    progress : bool
        A tqdm bar of runs done / total with an ETA, on stderr.

    With neither, runs are computed one after another here. A context manager (closes a cluster).
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None, *, progress: bool = True):
        if workers is not None and scheduler:
            raise ValueError("give workers or scheduler, not both")
        if workers is not None and workers < 1:
            raise ValueError(f"workers {workers}: expected >= 1")
        self.workers, self.scheduler, self.progress = workers, scheduler or None, progress
        self._client = self._cluster = None
        self.dashboard: str | None = None

    @classmethod
    def from_options(cls, workers: int | None = None, scheduler: str | None = None, *,
                     progress: bool = True) -> "Executor":
        """``--workers`` / ``--scheduler`` of a command, the scheduler defaulting to ``$GMMVAL_SCHEDULER``."""
        if workers is not None and scheduler:
            raise UserError(f"--workers {workers} and --scheduler {scheduler}: expected one of them, not both")
        cores = available_cores()
        if workers is not None and not 1 <= workers <= cores:
            raise UserError(f"--workers {workers}: expected a number of worker processes in 1..{cores}, the cores "
                            "this process may use (each worker is one single-threaded process; more than the cores "
                            "only share them, with a worker's memory each)")
        if workers is None and not scheduler:
            scheduler = os.environ.get(ENV_SCHEDULER) or None
        if scheduler is not None and "://" not in scheduler and ":" not in scheduler:
            raise UserError(f"--scheduler {scheduler}: expected a dask scheduler address tcp://HOST:PORT")
        return cls(workers, scheduler, progress=progress)

    @property
    def distributed(self) -> bool:
        return self.workers is not None or self.scheduler is not None

    def describe(self) -> str:
        if self.workers is not None:
            return f"a dask LocalCluster of {self.workers} worker process{'es' if self.workers > 1 else ''}"
        if self.scheduler is not None:
            return f"the dask scheduler at {self.scheduler}"
        return "this process, one run after another"

    def __enter__(self) -> "Executor":
        if self.scheduler is not None:
            self.client()            # a wrong address fails now, not after the runs' preparation
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Disconnect; shut down a LocalCluster this executor started."""
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        if cluster is not None:
            # the workers first, while their scheduler is up (the other order has them log its loss)
            cluster.close()
        if client is not None:
            client.close()

    def client(self):
        """The dask client, connected (and its LocalCluster started) on first use; prints where the
        runs go and the dashboard address when there is one."""
        if self._client is not None:
            return self._client
        # dask and distributed (~1 s to import) are loaded only when runs go to a cluster
        import dask
        from distributed import Client, LocalCluster

        if self.workers is not None:
            with dask.config.set(SCHEDULER_CONFIG):
                # ":0": a free port for the dashboard (another user's cluster may hold 8787)
                # silence_logs: dask's own log lines (a run cancelled on Ctrl-C, a lost heartbeat) are
                # not the user's business; what matters reaches them as a failed row or a note
                self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                             dashboard_address=":0", env=dict(WORKER_ENV),
                                             silence_logs=logging.CRITICAL)
            self._client = Client(self._cluster)
        else:
            probe_scheduler(self.scheduler)
            try:
                self._client = Client(self.scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as exc:
                raise UserError(f"--scheduler {self.scheduler}: cannot connect ({describe(exc)}); "
                                f"{EXPECTED_SCHEDULER}") from None
        services = self._client.scheduler_info().get("services", {})
        self.dashboard = self._client.dashboard_link if "dashboard" in services else None
        where = self.describe() + (f" (scheduler {self._client.scheduler.address})" if self.workers else "")
        # the scheduler runs here: without bokeh its /status page is only a notice
        note = (" (the plots need bokeh, not installed here; the task and worker tables are under /info)"
                if self.dashboard and self.workers is not None and importlib.util.find_spec("bokeh") is None else "")
        print(f"gmmval: runs on {where}; dask dashboard " + (self.dashboard or "not served") + note, file=sys.stderr)
        return self._client

    def warm(self, fn: Callable[[], Any]) -> None:
        """Run ``fn`` once on every worker (or here, when serial) outside a timed region."""
        if self.distributed:
            self.client().run(fn)
        else:
            fn()

    def run(self, cache: Cache, jobs: Sequence[Job], desc: str = "runs") -> list:
        """Every job's outcome, in order: its decoded result, or a :class:`Failed`. Cached jobs are
        read here, the others computed (once per key) and written into ``cache`` here as they arrive."""
        out: list = [None] * len(jobs)
        todo: dict[str, list[int]] = {}
        for i, job in enumerate(jobs):
            d = job.key.digest
            if d in todo:
                todo[d].append(i)
                continue
            hit = cache.get(job.key, _decoder(job))
            if hit is not None:
                cache.stats.hits += 1
                out[i] = hit
            else:
                todo[d] = [i]
        first = [jobs[idx[0]] for idx in todo.values()]
        if not first:
            return out
        compute = self._dask(first, cache.enabled) if self.distributed else self._serial(first, cache.enabled)
        bar = tqdm(total=len(first), desc=desc, unit="run", disable=not self.progress, dynamic_ncols=True,
                   leave=False)
        try:
            for k, outcome in compute:
                job = first[k]
                if isinstance(outcome, Failed):
                    value = outcome
                    if isinstance(outcome.exception, Deterministic) and cache.enabled:
                        cache.write(job.key, {FAILED_ENTRY: outcome.error})
                else:
                    result, body = outcome
                    value = cache.put(job.key, encode(result), job.decode, body=body)
                for i in todo[job.key.digest]:
                    out[i] = value
                bar.set_postfix_str(job.label + (" FAILED" if isinstance(outcome, Failed) else ""), refresh=False)
                bar.update()
        finally:
            compute.close()          # Ctrl-C or an error here: cancel what is still outstanding
            bar.close()
        return out

    def _serial(self, jobs: Sequence[Job], packed: bool) -> Iterator[tuple[int, Any]]:
        for k, job in enumerate(jobs):
            try:
                yield k, execute(job.task, job.key.version, packed)
            except Exception as exc:        # noqa: BLE001 -- one failed run must not lose the others
                yield k, Failed(job.label, describe(exc), exc)

    def _dask(self, jobs: Sequence[Job], packed: bool) -> Iterator[tuple[int, Any]]:
        """Futures on the cluster, at most one per worker thread at a time: a worker handed several
        runs takes them all down when it dies, and holds runs another worker could have started."""
        from distributed import wait        # loaded with the cluster (see client)

        client = self.client()
        index: dict[str, int] = {}
        live: set = set()
        waiting = iter(range(len(jobs)))

        def fill() -> None:
            # re-read the cluster's size each time: workers may join or leave during a sweep
            while len(live) < max(1, sum(client.nthreads().values())):
                k = next(waiting, None)
                if k is None:
                    return
                job = jobs[k]
                fut = client.submit(execute, job.task, job.key.version, packed, pure=False,
                                    key=f"{job.key.kind}-{job.key.model}-{job.key.digest[:12]}-{uuid.uuid4().hex[:8]}")
                index[fut.key] = k
                live.add(fut)

        try:
            fill()
            alone = 0.0                    # seconds the cluster has had no worker
            while live:
                try:
                    finished = wait(list(live), timeout=WATCH_S, return_when="FIRST_COMPLETED").done
                except TimeoutError:
                    alone = 0.0 if client.nthreads() else alone + WATCH_S
                    if alone < NO_WORKER_S:
                        continue
                    client.cancel(list(live))
                    lost = WorkerLost(f"no dask worker left for {alone:g} s: the run was never computed")
                    for k in [index.pop(f.key) for f in live] + list(waiting):
                        yield k, Failed(jobs[k].label, describe(lost), lost)
                    return
                for fut in finished:
                    live.discard(fut)
                    fill()
                    k = index.pop(fut.key)
                    try:
                        outcome = fut.result() if fut.status == "finished" else _failure(jobs[k], fut)
                    except Exception as exc:   # noqa: BLE001 -- e.g. a result that does not unpickle
                        outcome = Failed(jobs[k].label, describe(exc), exc)
                    fut.release()              # off the scheduler before the consumer may stop
                    yield k, outcome
        except BaseException:
            # Ctrl-C, or the consumer stopped: the outstanding runs are cancelled on the cluster
            # (the ones not yet submitted never will be); the completed ones are in the cache
            client.cancel(list(live))
            raise


def _failure(job: Job, fut) -> Failed:
    """A dask future that did not finish, as a Failed outcome."""
    from distributed import KilledWorker       # loaded with the cluster (see Executor.client)

    exc = fut.exception() if fut.status == "error" else None
    if isinstance(exc, KilledWorker) or exc is None:
        why = "its worker process died while running it (killed, out of memory or a crash in compiled code)"
        exc = WorkerLost(f"{job.label}: " + (why if exc is not None else f"the task was {fut.status}"))
    return Failed(job.label, describe(exc), exc)
