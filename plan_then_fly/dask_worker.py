"""What runs on a Dask worker for ``plan-then-fly --dask``: the job wrapper and the progress
callable (imported by the worker through the pickled job, so it needs only this package)."""

from __future__ import annotations

import os


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on every platform
        return os.cpu_count() or 1


def _share_cores(threads: int | None) -> None:
    """On a worker: numba threads for this task, ``threads`` or (None) an equal share of the
    worker machine's cores per task thread of this worker (results do not depend on it)."""
    import numba
    from distributed import get_worker

    if threads is None:
        threads = max(1, cores() // max(1, get_worker().state.nthreads))
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))  # per calling thread


def run_job(threads, fn, *args):
    """Runs on a worker: one job of the batch."""
    _share_cores(threads)
    return fn(*args)


class EventProgress:
    """A picklable ``progress(scenario, stage, done, total)`` for jobs on Dask workers: each call
    is an event on ``topic``, which the client forwards to its queue."""

    def __init__(self, topic: str):
        self.topic = topic

    def __call__(self, name: str, stage: str, done: int, total: int) -> None:
        from distributed import get_worker

        get_worker().log_event(self.topic, [name, stage, int(done), int(total)])
