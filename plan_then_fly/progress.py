"""Progress bars for the batch command: one per scenario and stage (plan, local search, flights).

Workers cannot draw on the terminal, so in a pool they put ``(scenario, stage, done, total)`` on a
queue (:class:`QueueProgress`) and the main process draws (:meth:`Bars.drain`).  Bars draw only on
a terminal (tqdm ``disable=None``), so logs and tests stay clean.
"""

from __future__ import annotations

import os
import queue as queue_module
import sys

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


class Bars:
    """The bars of one run, each on the line of its scenario."""

    def __init__(self, names: list[str], stream=None, enabled: bool | None = None):
        self.enabled = enabled  # None: draw only when the stream is a terminal
        self.position = {n: i for i, n in enumerate(names)}
        self.width = max((len(n) for n in names), default=8)
        self.stream = stream if stream is not None else sys.stderr
        self.bars: dict[str, tuple[str, tqdm]] = {}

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
