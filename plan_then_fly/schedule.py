"""The jobs of one batch run and the order they are queued in.

Per scenario: one plan job; when it is done, one calm flight job per candidate; when a
candidate's calm flight is done, its Monte Carlo flights (they start from that flight's trim);
when every flight of the scenario is done (or it has none to fly), one report job.  A failed job
ends its scenario (an error row) and no other.  Jobs finish in any order; every job is seeded, so
the output does not depend on that order.

Jobs that are ready wait here, not in the pool, which holds only a couple more than it has
workers: the next one is the first by :data:`RANK` (plans, which make the most work, then calm
flights, which release Monte Carlo runs, then reports, then Monte Carlo runs) and, within a rank,
the longest flight first.  Longest first lets the workers end together: queued in arrival order,
the run ended with one worker writing the last report while the other had nothing to do.

Every finished flight goes to its scenario's journal (:mod:`plan_then_fly.journal`) as it
arrives; a flight the journal already holds (``--resume``) is read back instead of flown, and
goes through the same steps as one just flown, so the output does not depend on which it was.
"""

from __future__ import annotations

import heapq
import itertools
import math
import sys
import traceback
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from plan_then_fly import montecarlo
from plan_then_fly.journal import job_key
from plan_then_fly.output import error_row, write_scenario
from plan_then_fly.pipeline import (RunOptions, ScenarioOutcome, envelope_key, flight_config, flown_paths, fly_stage,
                                    plan_stage)
from plan_then_fly.progress import Bars
from plan_then_fly.workers import executor_for

#: How long the loop waits for a job before it looks at the pool and the progress queue again.
POLL_S = 0.2
#: The order ready jobs are handed to the pool in (lower first).
RANK = {"plan": 0, "fly": 1, "report": 2, "mc": 3, "mcs": 3}   # mcs: several runs in one job
#: Jobs in the pool beyond one per worker, so that a worker that finishes has its next job at once.
EXTRA_IN_POOL = 2


@dataclass(frozen=True)
class Stages:
    """The job functions (a pool pickles them by name, so its workers import them)."""

    plan: Callable = plan_stage
    fly: Callable = fly_stage
    mc: Callable = montecarlo.mc_stage
    report: Callable = write_scenario


def versions() -> dict:
    from importlib import metadata

    out = {"python": sys.version.split()[0]}
    for dist in ("uav-plan-then-fly", "numpy", "scipy", "pandas", "matplotlib", "pymoo", "jsbsim", "numba"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


class _Run:
    """The jobs of one batch run and what they produced so far (one instance per run)."""

    def __init__(self, pool, progress, bars: Bars, envelopes: dict, options: RunOptions,
                 out_dir: Path, stages: Stages, in_pool: float = math.inf, journals: dict | None = None):
        self.pool, self.progress, self.bars = pool, progress, bars
        self.in_pool, self.ready, self.order = in_pool, [], itertools.count()
        self.journals = journals or {}   # scenario -> its Journal (none: flights are not kept)
        self.replay = []    # (kind, name, label, key, result) read back from a journal, to hand on
        self.names = []     # every scenario of the run, in the order queued
        self.reused = {}    # scenario -> flights read back
        self.counts = {}    # scenario -> (flights done, flights queued or waiting): the ETA line
        self.envelopes, self.options, self.out_dir, self.stages = envelopes, options, out_dir, stages
        self.info = versions()
        self.rows, self.plans, self.flights, self.pending = {}, {}, {}, {}
        self.mc = {}    # scenario -> its finished Monte Carlo runs
        self.mc_jobs = {}   # scenario -> label -> arguments of its Monte Carlo runs, until it is flown
        self.mc_out = {}    # scenario -> label -> its Monte Carlo runs queued and not yet finished
        self.mc_next = {}   # scenario -> label -> (candidate index, job arguments, start): runs = "auto"

    def submit(self, kind: str, name: str, label, fn, *args, length_m: float = 0.0) -> None:
        """Queue a job; ``length_m``: its flight's length (the longest is handed out first)."""
        journal = self.journals.get(name)
        key = None if journal is None else _flight_key(kind, args)
        if key in (journal.reused if journal is not None else ()):   # flown before: read back, not flown
            self.replay.append((kind, name, label, key, journal.reused.pop(key)))
            self.reused[name] = self.reused.get(name, 0) + 1
            return
        if kind == "plan":
            self.names.append(name)
        order = (RANK[kind], -length_m, next(self.order))  # ties: in the order queued
        heapq.heappush(self.ready, (order, kind, name, label, key, fn, args))

    def dispatch(self) -> None:
        """Hand flights read back on at once (as finished jobs), then ready jobs to the pool,
        first by :data:`RANK` then longest, up to ``in_pool``."""
        for kind, name, label, key, result in self.replay:
            done = Future()
            done.set_result(result)
            self.pending[done] = (kind, name, label, None, False)   # already in the journal, not flown
        self.replay = []
        while self.ready and len(self.pending) < self.in_pool:
            _, kind, name, label, key, fn, args = heapq.heappop(self.ready)
            if name in self.rows:
                continue  # its scenario already failed
            try:  # a broken pool can refuse it
                self.pending[self.pool.submit(fn, *args)] = (kind, name, label, key, True)
            except Exception as exc:  # noqa: BLE001 - one scenario's failure must not stop the rest
                self._failed(name, exc)

    def finished(self, future) -> None:
        """Handle one completed job: journal a flight, queue the next stage of its scenario."""
        kind, name, label, key, flown = self.pending.pop(future)
        if name in self.rows:
            return  # the scenario already failed
        try:
            result = future.result()
            keyed = zip(key or [None] * len(result), result) if kind == "mcs" else [(key, result)]
            for k, flight in keyed:   # each run of a batch is kept on its own
                if flown and kind in ("fly", "mc", "mcs"):
                    self.bars.meter.flown()
                if k is not None and name in self.journals:
                    self.journals[name].add(k, flight)
            getattr(self, f"_after_{kind}")(name, label, result)
        except Exception as exc:  # noqa: BLE001 - one scenario's failure must not stop the rest
            self._failed(name, exc)

    def _failed(self, name, exc) -> None:
        self.rows[name] = error_row(name, f"{type(exc).__name__}: {exc}")
        self.bars.write(f"{name}: internal error\n{''.join(traceback.format_exception(exc))}", err=True)

    def _after_plan(self, name, _, stage) -> None:
        self.plans[name], self.flights[name] = stage, {}
        labels = () if self.options.plan_only else stage.plan.labels
        if not labels:
            return self._report(name)
        config = flight_config(stage.scenario)
        self.bars.update(name, "flights", 0, len(labels))
        self.bars.meter.start()
        flown = flown_paths(stage)    # label -> (the mission's legs, the curve they stand for)
        for label in labels:
            legs, xyz = flown[label]
            self.submit("fly", name, label, self.stages.fly, label, legs, stage.scenario.terrain,
                        config, self.envelopes[envelope_key(stage.scenario)], xyz, length_m=_length_m(xyz))
        # Monte Carlo flights in sampled wind, one job each, flown (like the calm flight) along the
        # mission's legs; they start from the calm flight's trim, so they are queued when it is done.
        self.mc[name], self.mc_jobs[name] = [], {label: [] for label in labels}
        legs = {label: flown[label][0] for label in labels}
        curves = {label: flown[label][1] for label in labels}
        for label, run, cond, xyz in montecarlo.jobs(stage.scenario, legs):
            self.mc_jobs[name][label].append((label, run, cond, xyz, stage.scenario.terrain, config,
                                              self.envelopes[envelope_key(stage.scenario)], curves[label]))
        self.mc_out[name] = {label: len(self.mc_jobs[name][label]) for label in labels}
        self.mc_next[name] = {label: [i, (legs[label], stage.scenario.terrain, config,
                                          self.envelopes[envelope_key(stage.scenario)], curves[label]), None]
                              for i, label in enumerate(labels)}

    def _after_fly(self, name, label, flight) -> None:
        self.flights[name][label] = flight
        self.mc_next[name][label][2] = flight.flight.start
        # one trim per candidate for all its runs
        self._queue_mc(name, label, [(*args, flight.flight.start) for args in self.mc_jobs[name].pop(label)],
                       flight.wall_time_s)
        self._flown(name)

    def _queue_mc(self, name, label, jobs, flight_s) -> None:
        """Queue Monte Carlo runs: one job each, or several per job where the executor's cost per
        job would be over 2 % of a flight (``flight_s``: the candidate's latest measured flight
        time) or its workers would keep its scheduler over half busy (runs_per_job); the runs
        are the same either way.  Runs in the journal are
        read back one by one, whatever the batching was when they were flown."""
        journal, fresh = self.journals.get(name), []
        for args in jobs:
            if journal is not None and _flight_key("mc", args) in journal.reused:
                self.submit("mc", name, label, self.stages.mc, *args)
            else:
                fresh.append(args)
        pool = self.pool   # a Dask pool's measured costs (the local pool's are too small to count)
        k = montecarlo.runs_per_job(getattr(pool, "task_overhead_s", 0.0), flight_s, workers=getattr(
            pool, "worker_threads", 1), hand_out_s=getattr(pool, "hand_out_s", 0.0))
        for i in range(0, len(fresh), k):
            group, length_m = tuple(fresh[i:i + k]), _length_m(fresh[i][3])
            if len(group) == 1:
                self.submit("mc", name, label, self.stages.mc, *group[0], length_m=length_m)
            else:
                self.submit("mcs", name, label, montecarlo.mc_batch, self.stages.mc, group,
                            length_m=length_m * len(group))

    def _after_mcs(self, name, label, runs) -> None:
        for run in runs:
            self._after_mc(name, label, run)

    def _after_mc(self, name, label, run) -> None:
        self.mc[name].append(run)
        self.mc_out[name][label] -= 1
        if not self.mc_out[name][label]:   # a whole batch is in: runs = "auto" may queue the next
            self._next_batch(name, label)
        self._flown(name)

    def _next_batch(self, name, label) -> None:
        scenario = self.plans[name].scenario
        index, (legs, *rest), start = self.mc_next[name][label]
        runs = [r for r in self.mc[name] if r.label == label]
        batch = montecarlo.next_batch(scenario.wind, scenario.seed, index, runs)
        self.mc_out[name][label] += len(batch)
        measured = float(np.mean([r.wall_time_s for r in runs])) if runs else 0.0
        self._queue_mc(name, label, [(label, run, cond, legs, *rest, start) for run, cond in batch], measured)

    def _flown(self, name) -> None:
        """Progress of a scenario's flights (calm and Monte Carlo); report once all are done
        (with ``runs = "auto"``, the total grows as batches are queued)."""
        labels = self.plans[name].plan.labels
        done = len(self.flights[name]) + len(self.mc[name])
        total = len(labels) + len(self.mc[name]) + sum(self.mc_out[name].values())  # queued or waiting
        self.bars.update(name, "flights", done, total)
        self.counts[name] = (done, total)
        planning = sum(n not in self.plans and n not in self.rows for n in self.names)
        self.bars.flights(sum(d for d, _ in self.counts.values()), sum(t for _, t in self.counts.values()), planning)
        if done == total:
            self._report(name)

    def _report(self, name) -> None:
        labels = self.plans[name].plan.labels
        flights = tuple(self.flights[name][k] for k in labels if k in self.flights[name])
        # runs in candidate and run order, not in the order they finished: every figure and page
        # drawn from them is then the same from run to run (the CSVs are sorted when written)
        rank = {k: i for i, k in enumerate(labels)}
        runs = tuple(sorted(self.mc.get(name, ()), key=lambda r: (rank.get(r.label, len(rank)), r.run)))
        outcome = ScenarioOutcome(self.plans[name], flights, self.options, self.info, montecarlo=runs)
        self.submit("report", name, None, self.stages.report, outcome, self.out_dir)

    def _after_report(self, name, _, row) -> None:
        self.rows[name] = row
        flown = "" if row["flown_feasible"] is None else f", {row['flown_feasible']} flown-feasible"
        self.bars.write(f"{name}: {row['status']}, {row['candidates']} candidates, "
                        f"{row['planner_feasible']} planner-feasible{flown} -> {self.out_dir / name}")
        if row.get("robustness_diagnosis"):
            self.bars.write(f"{name}: {row['robustness_diagnosis']}", err=True)


def _flight_key(kind: str, args: tuple) -> tuple | None:
    """The journal key of a flight job (None for plans and reports): calm flights are
    ``(label, legs, ...)``, Monte Carlo runs ``(label, run, condition, legs, ...)``."""
    if kind == "fly":
        return job_key(kind, args[0], -1, args[1])
    if kind == "mc":
        return job_key(kind, args[0], args[1], args[3])
    if kind == "mcs":   # (the flight function, the runs' argument tuples)
        return tuple(_flight_key("mc", a) for a in args[1])
    return None


def _length_m(xyz) -> float:
    """Horizontal length of a polyline ``(n, 3)``: what a flight job's time goes with."""
    return float(np.sum(np.hypot(*np.diff(np.asarray(xyz)[:, :2], axis=0).T)))


def run_all(scenarios: list, envelopes: dict, options: RunOptions, out_dir: Path,
            workers: int, executor=None, stages: Stages = Stages(), journals: dict | None = None) -> list[dict]:
    """Run every scenario through plan -> fly -> report; one summary row each, in input order.
    ``executor``: a connected :class:`~plan_then_fly.dask_executor.DaskPool` (closed here), or
    None for the local pool of ``workers`` processes.  ``journals``: scenario name ->
    :class:`~plan_then_fly.journal.Journal` (flights kept as they finish, flights read back not
    flown again); closed here, and removed for the scenarios whose report was written."""
    journals = journals or {}
    bars = Bars([s.name for s in scenarios])
    try:
        with executor_for(workers, bars, executor) as (pool, progress, queue):
            # a Dask scheduler orders its own queue (and may have any number of workers)
            in_pool = math.inf if executor is not None else workers + EXTRA_IN_POOL
            run = _Run(pool, progress, bars, envelopes, options, out_dir, stages, in_pool, journals)
            for s in scenarios:
                run.submit("plan", s.name, None, stages.plan, s, progress)
            run.dispatch()
            restarts = 0
            while run.pending:
                done, _ = wait(list(run.pending), timeout=POLL_S, return_when=FIRST_COMPLETED)
                pool.poll()  # rebuilds the pool if a worker died
                if pool.restarts > restarts:
                    restarts = pool.restarts
                    bars.write(getattr(pool, "died_note", "plan-then-fly: a worker process died (killed "
                                       "or out of memory); pool restarted, its job retried once"), err=True)
                bars.drain(queue)
                for future in done:
                    run.finished(future)
                run.dispatch()
        for name, journal in journals.items():
            if name in run.reused or journal.reused:   # left in journal.reused: flown otherwise now
                bars.write(f"plan-then-fly: {name}: {run.reused.get(name, 0)} finished flight(s) read back "
                           f"from {journal.path}, {len(journal.reused)} not matching the re-plan", err=True)
    finally:
        bars.close()
        for journal in journals.values():
            journal.close()
    for name, journal in journals.items():   # every flight of a written report is in the report
        if run.rows[name]["status"] != "error":
            journal.remove()
    return [run.rows[s.name] for s in scenarios]
