"""A process pool that survives a dead worker and leaves no orphan.

:class:`ProcessPoolExecutor` fails *every* pending job with ``BrokenProcessPool`` when one worker
dies (the OOM killer's SIGKILL, a segfault in a native library).  :class:`RetryingPool` hands out
its own futures instead: when the pool breaks it builds a new one and resubmits every unfinished
job; only the job that was running on the dead worker is charged an attempt, and a job that has
killed its worker ``1 + retries`` times fails with :class:`WorkerDied` (that scenario only).

The culprit is found from two facts: each job reports ``(job id, pid)`` on a pipe before it
starts, and a broken pool SIGTERMs the surviving workers, so the dead one is the worker whose exit
code is anything but -SIGTERM (when that is ambiguous every job that had started is charged).

Workers ignore SIGINT (the parent decides what Ctrl-C stops) and exit on their own within a
second when the parent is gone (a watchdog thread), so even a SIGKILLed parent leaves no orphan.
"""

from __future__ import annotations

import itertools
import os
import signal
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

#: How often a worker checks that its parent still lives.
WATCHDOG_PERIOD_S = 0.5


class WorkerDied(RuntimeError):
    """A job whose worker process died (killed or crashed) on every attempt."""


def watch_parent(parent_pid: int) -> None:
    """Start a daemon thread that ends this process when ``parent_pid`` is no longer its parent
    (the parent died and this process was re-parented)."""

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(WATCHDOG_PERIOD_S)
        os._exit(1)  # no cleanup: the parent, which owned the run, is gone

    threading.Thread(target=watch, name="watch-parent", daemon=True).start()


def _worker_start(channel, parent_pid, initializer, initargs) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    watch_parent(parent_pid)
    globals()["_CHANNEL"] = channel  # this worker process's own start-report pipe
    if initializer is not None:
        initializer(*initargs)


def _run_job(job_id: int, fn, args):
    """Runs in a worker: report (job id, pid), then run the job."""
    globals()["_CHANNEL"].put((job_id, os.getpid()))
    return fn(*args)


class RetryingPool:
    """``submit(fn, *args) -> Future`` over a spawn-context process pool that is rebuilt when a
    worker dies.  Call :meth:`poll` regularly (it resubmits after a break); :meth:`shutdown` at
    the end, :meth:`terminate` to stop everything now."""

    def __init__(self, workers: int, mp_context, initializer=None, initargs=(), retries: int = 1):
        self.workers, self.ctx, self.retries = workers, mp_context, retries
        self.init = (initializer, initargs)
        self.ids = itertools.count()
        self.jobs: dict[int, list] = {}  # id -> [outer future, fn, args, inner future, attempts]
        self.started: dict[int, int] = {}  # id -> pid it started on
        self.processes: dict = {}  # pid -> multiprocessing.Process, every worker ever started
        self.broken = False
        self.restarts = 0
        self.pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        # a new pipe per pool: a worker killed inside put() would hold the old one's lock forever
        self.channel = self.ctx.SimpleQueue()
        return ProcessPoolExecutor(self.workers, mp_context=self.ctx, initializer=_worker_start,
                                   initargs=(self.channel, os.getpid(), *self.init))

    def submit(self, fn, *args) -> Future:
        job_id, outer = next(self.ids), Future()
        self.jobs[job_id] = [outer, fn, args, None, 0]
        self._send(job_id)
        return outer

    def _send(self, job_id: int) -> None:
        job = self.jobs[job_id]
        try:
            job[3] = inner = self.pool.submit(_run_job, job_id, job[1], job[2])
        except BrokenProcessPool:  # broke since the last poll: the next poll resubmits this job
            job[3], self.broken = None, True
            return
        self.processes.update(getattr(self.pool, "_processes", None) or {})  # for exit codes
        inner.add_done_callback(lambda f, i=job_id: self._done(i, f))

    def _done(self, job_id: int, inner: Future) -> None:
        """Runs on the pool's thread: pass a result on, or note that the pool broke."""
        job = self.jobs.get(job_id)
        if job is None or job[3] is not inner:
            return
        exc = inner.exception()
        if isinstance(exc, BrokenProcessPool):
            self.broken = True
            return
        del self.jobs[job_id]
        self.started.pop(job_id, None)
        if exc is None:
            job[0].set_result(inner.result())
        else:
            job[0].set_exception(exc)

    def poll(self) -> None:
        """After a break: charge the job of the dead worker, rebuild the pool, resubmit."""
        self._read_starts()
        if not self.broken:
            return
        self.pool.shutdown(wait=True)  # the broken pool has already stopped its workers
        self._read_starts()  # a start reported just before the death
        self.broken, self.restarts = False, self.restarts + 1
        culprits = {pid for pid, p in self.processes.items()
                    if p.exitcode not in (None, 0, -signal.SIGTERM)}
        hit = [i for i in self.jobs if self.started.get(i) in culprits]
        if not hit:  # ambiguous: every job that had started is charged
            hit = [i for i in self.jobs if i in self.started] or list(self.jobs)
        self.processes.clear()
        self.pool = self._new_pool()
        for job_id in list(self.jobs):
            self.started.pop(job_id, None)
            job = self.jobs[job_id]
            job[4] += job_id in hit
            if job[4] > self.retries:
                del self.jobs[job_id]
                job[0].set_exception(WorkerDied(f"its worker process died {job[4]} time(s) "
                                                "(killed, out of memory or crashed)"))
            else:
                self._send(job_id)

    def _read_starts(self) -> None:
        while not self.channel.empty():
            job_id, pid = self.channel.get()
            self.started[job_id] = pid

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        self.pool.shutdown(wait=wait, cancel_futures=cancel_futures)

    def terminate(self, grace_s: float = 2.0) -> None:
        """Stop now: SIGTERM every worker, SIGKILL what is left after ``grace_s``."""
        self.processes.update(getattr(self.pool, "_processes", None) or {})
        live = [p for p in self.processes.values() if p.exitcode is None]
        for p in live:
            p.terminate()
        deadline = time.monotonic() + grace_s
        for p in live:
            p.join(max(0.0, deadline - time.monotonic()))
            if p.exitcode is None:
                p.kill()
                p.join(1.0)
        self.pool.shutdown(wait=False, cancel_futures=True)
