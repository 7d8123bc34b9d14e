"""Progress bars for the batch command: one per scenario and stage (plan, local search, flights).

Workers cannot draw on the terminal, so in a pool they put ``(scenario, stage, done, total)`` on a
queue (:class:`QueueProgress`) and the main process draws (:meth:`Bars.drain`).  Bars draw only on
a terminal (tqdm ``disable=None``), so logs and tests stay clean.  Below them one line for the
whole run: flights done / queued, flights/s and the ETA (:class:`FlightMeter`).
"""

from __future__ import annotations

import collections
import math
import os
import queue as queue_module
import sys
import time

from tqdm import tqdm


def silence_stdout() -> None:
    """Point stdout at /dev/null after the reader went away (``plan-then-fly | head -1``), so
    that the run goes on quietly and the interpreter's final flush does not fail."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a real file (e.g. captured in tests)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


class QueueProgress:
    """A picklable ``progress(scenario, stage, done, total)`` that forwards to a queue."""

    def __init__(self, queue):
        self.queue = queue

    def __call__(self, name: str, stage: str, done: int, total: int) -> None:
        self.queue.put((name, stage, done, total))


def duration(seconds: float) -> str:
    """``seconds`` for a person: "45 s", "6 min 20 s", "3 h 05 min"."""
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class FlightMeter:
    """Flights per second and the time left, from the flights measured as they finish.

    The rate is over the last ``window`` flights flown (so it follows a load that changes),
    counted from the first flight queued; flights read back from a journal are done but not
    measured (they take no time).  ``clock``: seconds, monotonic (a fake one in tests)."""

    def __init__(self, clock=time.monotonic, window: int = 100, period_s: float = 1.0):
        self.clock, self.period_s = clock, period_s
        self.times: collections.deque = collections.deque(maxlen=window + 1)
        self.drawn_at = -math.inf

    def start(self) -> None:
        """The first flight is queued: the rate counts from now (once)."""
        if not self.times:
            self.times.append(self.clock())

    def flown(self) -> None:
        """One flight finished (flown, not read back)."""
        self.start()
        self.times.append(self.clock())

    def rate(self) -> float | None:
        """Flights per second over the window; None before the first one."""
        span = self.times[-1] - self.times[0] if len(self.times) > 1 else 0.0
        return (len(self.times) - 1) / span if span > 0 else None

    def eta_s(self, remaining: int) -> float | None:
        rate = self.rate()
        return None if rate is None else remaining / rate

    def line(self, done: int, total: int, planning: int = 0) -> str:
        """``flights 12/40, 0.50/s, ETA 56 s`` (and how many scenarios are still planning: their
        flights are not in ``total`` yet)."""
        rate, eta = self.rate(), self.eta_s(total - done)
        text = f"flights {done}/{total}"
        text += ", -/s, ETA -" if rate is None else f", {rate:.2f}/s, ETA {duration(eta)}"
        return text + (f" (+ {planning} scenario(s) planning)" if planning else "")

    def due(self, final: bool = False) -> bool:
        """Whether to draw now: at most once per ``period_s``, and always the ``final`` line."""
        now = self.clock()
        if final or now - self.drawn_at >= self.period_s:
            self.drawn_at = now
            return True
        return False


class Bars:
    """The bars of one run, each on the line of its scenario, and the run's flight line."""

    def __init__(self, names: list[str], stream=None, enabled: bool | None = None, meter: FlightMeter | None = None):
        self.enabled = enabled  # None: draw only when the stream is a terminal
        self.position = {n: i for i, n in enumerate(names)}
        self.width = max((len(n) for n in names), default=8)
        self.stream = stream if stream is not None else sys.stderr
        self.bars: dict[str, tuple[str, tqdm]] = {}
        self.meter = meter or FlightMeter()
        self.total_line = None

    def flights(self, done: int, total: int, planning: int = 0) -> None:
        """Redraw the run's flight line (throttled by the meter; the last one always)."""
        if not self.meter.due(final=done == total and not planning):
            return
        if self.total_line is None:
            self.total_line = tqdm(total=1, bar_format="{desc}", position=len(self.position), leave=False,
                                   disable=None if self.enabled is None else not self.enabled,
                                   file=self.stream, dynamic_ncols=True)
        self.total_line.set_description_str(self.meter.line(done, total, planning))

    def update(self, name: str, stage: str, done: int, total: int) -> None:
        current = self.bars.get(name)
        if current is None or current[0] != stage:
            if current is not None:
                current[1].close()
            unit = {"plan": "gen", "local search": "eval", "flights": "flight"}.get(stage, "step")
            bar = tqdm(total=total, desc=f"{name:<{self.width}} {stage:<12}", unit=unit,
                       position=self.position.get(name, 0), leave=False,
                       disable=None if self.enabled is None else not self.enabled,
                       file=self.stream, dynamic_ncols=True)
            current = self.bars[name] = (stage, bar)
        bar = current[1]
        bar.total = total
        bar.n = done
        bar.refresh()

    def drain(self, queue) -> None:
        """Apply every progress message waiting on ``queue`` (None: nothing to do)."""
        while queue is not None:
            try:
                self.update(*queue.get_nowait())
            except queue_module.Empty:
                return

    def write(self, text: str, err: bool = False) -> None:
        try:
            tqdm.write(text, file=sys.stderr if err else sys.stdout)
        except BrokenPipeError:
            silence_stdout()

    def close(self) -> None:
        for _, bar in self.bars.values():
            bar.close()
        self.bars.clear()
        if self.total_line is not None:
            self.total_line.close()
            self.total_line = None
