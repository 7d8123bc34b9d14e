"""Run the batch's jobs on a Dask distributed cluster (``plan-then-fly --dask ADDRESS|local``).

:class:`DaskPool` has the executor interface of :class:`plan_then_fly.executor.RetryingPool`
(``submit(fn, *args) -> concurrent.futures.Future``, ``poll``, ``shutdown``, ``terminate``,
``restarts``), so the batch loop waits on the same futures whatever runs the jobs.  Every job is a
module-level function of its arguments and carries its own seeds, so a job's result does not
depend on the worker it ran on.  A worker that dies mid-job is Dask's to handle: the scheduler
reruns its tasks on another worker (up to ``distributed.scheduler.allowed-failures`` times, then
the job fails with ``KilledWorker``, that scenario only); a job that raises is not rerun (the same
inputs would raise again).

Jobs whose function is in ``here`` (the report writer: it writes files under ``--out``) run in
this process, on one thread, when the scheduler is remote: its workers may have other disks.

Progress messages from workers travel as Dask events on a topic of this client
(``Worker.log_event`` -> ``Client.subscribe_topic``) onto a local queue that the bars drain.

Dask is an optional dependency (``pip install 'uav-plan-then-fly[dask]'``): this module imports
it only inside :func:`connect`.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib.util
import os
import queue
import signal
import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from importlib import metadata

from plan_then_fly.dask_worker import EventProgress, cores, run_job

#: How often :meth:`DaskPool.poll` asks the scheduler how often our tasks lost their worker.
POLL_PERIOD_S = 0.5
#: How long to try to reach a scheduler before the run is refused (a typo should fail fast).
CONNECT_TIMEOUT_S = 5.0
#: No-op jobs timed one after another at connect: their median is ``task_overhead_s``.
OVERHEAD_PROBES = 9
INSTALL_HINT = "Dask is not installed: pip install 'uav-plan-then-fly[dask]'"


class DaskError(Exception):
    """``--dask`` cannot be used: Dask missing, scheduler unreachable, mismatched workers."""


def _package_version() -> str | None:
    try:
        return metadata.version("uav-plan-then-fly")
    except metadata.PackageNotFoundError:
        return None


class DaskPool:
    """The executor over a connected ``distributed.Client`` (and the ``LocalCluster`` it owns, if
    any).  ``scatter``: send each terrain to the cluster once and pass a reference to its jobs
    (otherwise every job carries its terrain).  ``progress`` and ``queue`` are what the batch's
    progress bars need; ``dashboard`` is the dashboard's address or None."""

    #: what the batch says when ``restarts`` grows
    died_note = ("plan-then-fly: a Dask worker died (killed or out of memory); the scheduler "
                 "reruns its jobs elsewhere")

    def __init__(self, client, cluster=None, scatter: bool = False, numba_threads: int | None = None,
                 here: frozenset = frozenset(), costs_s: tuple = (0.0, 0.0)):
        self.client, self.cluster, self.scatter = client, cluster, scatter
        # what one job costs beyond its work: its round trip, and the scheduler's time per job
        # when many are queued (Monte Carlo runs are batched against both: montecarlo.runs_per_job)
        self.task_overhead_s, self.hand_out_s = costs_s
        self.here = here
        self.threads = ThreadPoolExecutor(1, thread_name_prefix="plan-then-fly-here")
        self.numba_threads = numba_threads  # per task; None: each worker shares its own cores
        self.inner: dict = {}   # outer future -> Dask future (kept: a dropped Dask future is cancelled)
        self.shared: dict = {}  # id(object) -> (object, its scattered future)
        self.queue: queue.Queue = queue.Queue()
        self.progress = EventProgress(f"plan-then-fly-progress-{client.id}")
        client.subscribe_topic(self.progress.topic, lambda event: self.queue.put(tuple(event[1])))
        self.restarts = 0  # workers lost while running our jobs (the scheduler reruns them)
        self.deaths: dict = {}  # task key -> times a worker died running it
        self.recent: list = []  # Dask futures finished since the last look
        self.next_look = 0.0
        self.dashboard = _dashboard(client)
        self.closed = False

    @property
    def worker_threads(self) -> int:
        """Task threads of every worker the scheduler has now."""
        try:
            return max(1, sum(self.client.nthreads().values()))
        except Exception:  # noqa: BLE001 - a closing client: batching then assumes one
            return 1

    def _ref(self, arg):
        from planner.terrain.grid import Terrain

        if not (self.scatter and isinstance(arg, Terrain)):
            return arg
        if id(arg) not in self.shared:  # the object is kept, so its id is not reused
            self.shared[id(arg)] = (arg, self.client.scatter(arg, hash=False, broadcast=True))
        return self.shared[id(arg)][1]

    def submit(self, fn, *args) -> Future:
        if fn in self.here:
            return self.threads.submit(fn, *args)
        outer = Future()
        inner = self.client.submit(run_job, self.numba_threads, fn, *(self._ref(a) for a in args),
                                   pure=False)
        self.inner[outer] = inner
        inner.add_done_callback(lambda f: self._done(outer, f))
        return outer

    def _done(self, outer: Future, inner) -> None:
        """Runs on a Dask callback thread: hand the outcome to the outer future."""
        self.inner.pop(outer, None)
        self.recent.append(inner)
        if inner.status == "finished":
            try:
                outer.set_result(inner.result())
            except Exception as exc:  # noqa: BLE001 - the result could not be fetched
                outer.set_exception(exc)
        elif inner.status == "cancelled":
            outer.cancel()
        else:  # "error", or "lost" with the scheduler
            try:
                exc = inner.exception()
            except Exception as lost:  # noqa: BLE001 - no exception to fetch: this one says why
                exc = lost
            outer.set_exception(exc or RuntimeError(f"Dask task {inner.key} ended {inner.status}"))

    def poll(self) -> None:
        """Count how often a worker died while running one of our jobs (the scheduler's
        ``suspicious`` count of each task, read at most every :data:`POLL_PERIOD_S`); Dask reruns
        those jobs by itself.  Jobs finished since the last look are looked at once more.  (Not
        from the scheduler's event stream: some of its events cannot be serialised and break the
        connection.)"""
        if time.monotonic() < self.next_look:
            return
        self.next_look = time.monotonic() + POLL_PERIOD_S
        futures, self.recent = list(self.inner.values()) + self.recent, []  # list(): one step
        if not futures:
            return

        def suspicious(dask_scheduler, keys):  # runs on the scheduler (pickled by value)
            return {k: dask_scheduler.tasks[k].suspicious for k in keys if k in dask_scheduler.tasks}

        try:
            counts = self.client.run_on_scheduler(suspicious, keys=[f.key for f in futures])
        except Exception:  # noqa: BLE001 - a slow or closing scheduler: look again later
            return
        for key, n in counts.items():
            self.deaths[key] = max(n, self.deaths.get(key, 0))
        self.restarts = sum(self.deaths.values())

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        """Close the client and any own cluster (again: nothing)."""
        if self.closed:
            return
        if cancel_futures:
            self.client.cancel(list(self.inner.values()))
        self._close(timeout_s=None)

    def terminate(self, grace_s: float = 2.0) -> None:
        """Stop now (Ctrl-C, a signal): cancel every job, close the client and any own cluster;
        SIGKILL that cluster's worker processes still alive after ``grace_s``."""
        if self.closed:
            return
        workers = [] if self.cluster is None else [w.pid for w in self.cluster.workers.values()]
        try:
            self.client.cancel(list(self.inner.values()), force=True)
            self._close(timeout_s=grace_s)
        except Exception:  # noqa: BLE001 - a busy worker did not stop in time: killed below
            pass
        for pid in workers:
            _kill_own_child(pid)

    def _close(self, timeout_s) -> None:
        self.closed = True
        self.inner.clear()
        self.recent = []
        # a report being written finishes (atomically), the ones not started are dropped
        self.threads.shutdown(wait=True, cancel_futures=True)
        try:
            self.client.unsubscribe_topic(self.progress.topic)
            self.client.close(**({} if timeout_s is None else {"timeout": timeout_s}))
        finally:
            if self.cluster is not None:
                self.cluster.close(**({} if timeout_s is None else {"timeout": timeout_s}))


def _kill_own_child(pid: int | None) -> None:
    """SIGKILL ``pid`` if it is still a child of this process (then its pid cannot have been
    reused by another process: a child holds it until this process reaps it)."""
    import psutil  # a dependency of distributed

    try:
        if pid is not None and psutil.Process(pid).ppid() == os.getpid():
            os.kill(pid, signal.SIGKILL)
    except (psutil.Error, OSError):  # already gone
        pass


@contextlib.contextmanager
def _sigint_deferred():
    """Hold Ctrl-C while a cluster and its client are being made: interrupted half-way, a
    LocalCluster's close asserts on workers still starting and prints a traceback.  Yields a list
    that holds the signal if one came (the caller then stops cleanly)."""
    if threading.current_thread() is not threading.main_thread():
        yield []
        return
    hits: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: hits.append(signum))
    try:
        yield hits
    finally:
        signal.signal(signal.SIGINT, previous)


def connect(address: str, workers: int, scatter: bool = False, here=()) -> DaskPool:
    """See :func:`_connect`; a Ctrl-C while the cluster starts stops once it has started (the
    cluster closed again), as KeyboardInterrupt."""
    with _sigint_deferred() as interrupted:
        pool = _connect(address, workers, scatter, here)
    if interrupted:
        pool.terminate()
        raise KeyboardInterrupt
    return pool


def _connect(address: str, workers: int, scatter: bool = False, here=()) -> DaskPool:
    """A :class:`DaskPool` on the scheduler at ``address`` (e.g. ``tcp://10.0.0.5:8786``), or on a
    new ``LocalCluster`` of ``workers`` processes on 127.0.0.1 for ``address == "local"`` (closed
    by :meth:`DaskPool.shutdown`); with a remote scheduler, jobs of the functions in ``here`` run
    in this process.  Raises :class:`DaskError` (one line) when Dask is missing, the
    scheduler cannot be reached within :data:`CONNECT_TIMEOUT_S`, it has no worker, or a worker
    runs another version of this package."""
    try:
        import dask
        import distributed
    except ImportError:
        raise DaskError(INSTALL_HINT) from None
    cluster = _local_cluster(workers) if address == "local" else None
    try:
        if cluster is None:  # a failed Client() leaves an object whose __del__ hangs 10 s and prints
            asyncio.run(_probe(address))
        with dask.config.set({"distributed.comm.timeouts.connect": f"{CONNECT_TIMEOUT_S}s"}):
            client = distributed.Client(cluster or address, timeout=CONNECT_TIMEOUT_S,
                                        set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError (bad address)
        if cluster is not None:
            cluster.close()
        raise DaskError(f"--dask: cannot reach a Dask scheduler at {address} within "
                        f"{CONNECT_TIMEOUT_S:g} s ({_first_line(exc)})") from None
    try:
        _check_workers(client, address)
    except BaseException:
        client.close()
        if cluster is not None:
            cluster.close()
        raise
    # a LocalCluster's workers share this machine's cores, as the local pool's do
    threads = max(1, cores() // workers) if cluster is not None else None
    return DaskPool(client, cluster, scatter, threads, frozenset(here) if cluster is None else frozenset(),
                    job_costs_s(client))


def job_costs_s(client, probes: int = OVERHEAD_PROBES) -> tuple[float, float]:
    """``(round trip, hand-out)`` of a no-op job: the median time through the scheduler and back
    of ``probes`` sent one at a time (the latency a job pays), and the time per job of
    ``5 * probes`` queued at once (the scheduler's and workers' share; the workers run in
    parallel, so it is the scheduler's cost when it is the limit)."""
    times = []
    for _ in range(probes):
        t0 = time.perf_counter()
        client.submit(len, "x", pure=False).result()
        times.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    client.gather([client.submit(len, "x", pure=False) for _ in range(5 * probes)])
    return float(sorted(times)[len(times) // 2]), (time.perf_counter() - t0) / (5 * probes)


async def _probe(address: str) -> None:
    """Open and close one connection to the scheduler (raises when it cannot be reached)."""
    from distributed.comm import connect as open_comm

    comm = await open_comm(address, timeout=CONNECT_TIMEOUT_S)
    await comm.close()


def _local_cluster(workers: int):
    """``workers`` single-threaded worker processes on the loopback interface; a worker that dies
    has its job rerun once (``allowed-failures`` 1, as the local pool), then the job fails."""
    import logging

    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                            dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)


def _check_workers(client, address: str) -> None:
    try:
        client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
    except Exception:  # noqa: BLE001 - TimeoutError (its type differs between versions)
        raise DaskError(f"--dask: the scheduler at {address} has no worker "
                        f"(start one with: dask worker {client.scheduler.address})") from None
    mine = _package_version()
    for worker, theirs in sorted(client.run(_package_version).items()):
        if theirs != mine:
            raise DaskError(f"--dask: worker {worker} has uav-plan-then-fly {theirs}, this machine "
                            f"{mine} (install the same version on every worker)")


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]


def _has_bokeh() -> bool:
    return importlib.util.find_spec("bokeh") is not None


def _dashboard(client) -> str | None:
    """The dashboard's address, when the scheduler serves one (it needs bokeh there; without,
    its web server only has a page that says so)."""
    try:
        services = client.scheduler_info().get("services", {})
        if "dashboard" not in services or not client.run_on_scheduler(_has_bokeh):
            return None
        return client.dashboard_link
    except Exception:  # noqa: BLE001 - an address we cannot form is simply not printed
        return None
