"""Ctrl-C, SIGTERM and SIGHUP during a run: one line on stderr and exit 128 + the signal number.

Standard library only: :func:`plan_then_fly.cli.main` installs :func:`stop` before any heavy
import, so that a signal in the first second of a run is that line, not a traceback.
"""

from __future__ import annotations

import signal
import threading


class Stopped(BaseException):
    """SIGTERM or SIGHUP reached the parent: stop the run, exit 128 + the signal number."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def stop(signum, _frame):
    """The handler of SIGTERM and SIGHUP (SIGINT keeps Python's: KeyboardInterrupt)."""
    raise Stopped(signum)


def stop_line(code: int) -> str:
    """What a stopped run prints on stderr."""
    return (f"plan-then-fly: stopped (exit {code}); finished scenario folders are complete, "
            "summary.csv not updated; the same command with --resume continues it")


def deferred_signals(fn):
    """``fn()`` with SIGINT, SIGTERM and SIGHUP held until it returns, then raised as usual: a
    KeyboardInterrupt inside a C extension's import (numpy's, importing datetime) comes out as
    that library's ImportError with a traceback, not as our stop line."""
    if threading.current_thread() is not threading.main_thread():
        return fn()
    caught = []
    before = {sig: signal.signal(sig, lambda signum, _frame: caught.append(signum))
              for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    try:
        return fn()
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)
        if caught:
            if caught[0] == signal.SIGINT:
                raise KeyboardInterrupt
            raise Stopped(caught[0])
