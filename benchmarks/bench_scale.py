"""Monte Carlo flights per second on the local pool and on Dask, and what a cluster would do (by hand).

    python benchmarks/bench_scale.py [flights] [noops] [runs_per_job]

Flies ``flights`` (default 8) Monte Carlo runs of a 2 km level leg over the Jacksboro DEM (light
turbulence, wind drawn as the workflow draws it) as the batch does, one job each carrying the
terrain: on the local pool (2 processes, the baseline), on ``--dask local`` with 1 and 2 workers,
with 2 workers and the terrain scattered once, and with 2 workers and ``runs_per_job`` (default
4) runs per job (``montecarlo.mc_batch``, as the batch does when a job's cost would exceed 2 % of
a flight); every executor first flies one warm-up flight per worker (imports, JSBSim model) that
is not timed, each held until all have started.  Prints flights/s and the ratio to the pool,
checks that every executor flew the same flights (equal metrics), then the cost per task of the
executor itself: ``noops`` (default 200) trivial jobs queued at once, without data and with the
1.1 MB terrain (scattered in that row), the no-op round trip one at a time (what a Dask pool
measures at connect) and that cost as a percentage of the mean flight's own time.  Every
executor runs twice, in the listed order and then reversed, and the means are printed, so that a
drifting load on a shared machine favours none.  Last, the projection for N machines that
follows from the measured numbers (a projection: no cluster was measured).
Plan time and peak memory against DEM size, and a 100 km route: benchmarks/bench_scale_dem.py.
"""
from __future__ import annotations

import multiprocessing
import sys
import time
from concurrent.futures import FIRST_COMPLETED, wait

import numpy as np

from flightcheck import FlightConfig, flight_envelope
from plan_then_fly.workers import _worker_init
from plan_then_fly.dask_executor import connect, job_costs_s
from plan_then_fly.executor import RetryingPool
from plan_then_fly.montecarlo import MAX_OVERHEAD_FRACTION, conditions, mc_batch, mc_stage, runs_per_job
from planner.scenario.sky_tables import WindSpec
from planner.terrain.dem import jacksboro_terrain


def drive(pool, futures) -> list:
    """Wait as the batch command does (the local pool needs its poll)."""
    pending = set(futures)
    while pending:
        _, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
        pool.poll()
    return [f.result() for f in futures]


def executors(k: int):
    """(name, workers, factory, runs per job) of every executor compared, the baseline first."""
    spawn = multiprocessing.get_context("spawn")
    yield "local pool, 2 processes", 2, lambda: RetryingPool(2, spawn, _worker_init, (1,)), 1
    yield "dask local, 1 worker", 1, lambda: connect("local", 1), 1
    yield "dask local, 2 workers", 2, lambda: connect("local", 2), 1
    yield "dask local, 2 workers, scatter", 2, lambda: connect("local", 2, scatter=True), 1
    yield f"dask local, 2 workers, {k} per job", 2, lambda: connect("local", 2), k


def flights(n: int):
    terrain = jacksboro_terrain()
    x = np.linspace(-1000.0, 1000.0, 201)
    path = np.c_[x, 0.0 * x, np.full_like(x, float(terrain.z_m.max()) + 150.0)]
    env = flight_envelope("aerosonde", 25.0, 40.0)
    conds = conditions(WindSpec(speed_mps=(2.0, 6.0), from_deg="any", turbulence="light", runs=n), 1, 0)
    return terrain, [("A", i, c, path, terrain, FlightConfig(clearance_margin_m=50.0), env)
                     for i, c in enumerate(conds)]


def warm(deadline_s: float, *job):
    """A warm-up job: one flight (imports, JSBSim model), then wait until ``deadline_s`` (wall
    clock) so that no worker takes two warm-ups while another is still starting."""
    mc_stage(*job)
    time.sleep(max(0.0, deadline_s - time.time()))


def per_task_s(pool, n: int, fn, *args) -> float:
    t0 = time.perf_counter()
    drive(pool, [pool.submit(fn, *args) for _ in range(n)])
    return (time.perf_counter() - t0) / n


def measure(make, workers: int, jobs: list, terrain, n_noops: int, k: int = 1) -> tuple:
    """(flights/s, no-op s, no-op-with-terrain s, round trip s, mean flight s, flight metrics)
    of one executor; ``k`` runs per job."""
    pool = make()
    try:
        deadline = time.time() + 20.0
        drive(pool, [pool.submit(warm, deadline, *jobs[i % len(jobs)]) for i in range(workers)])
        t0 = time.perf_counter()
        if k == 1:
            runs = drive(pool, [pool.submit(mc_stage, *job) for job in jobs])
        else:
            groups = [tuple(jobs[i:i + k]) for i in range(0, len(jobs), k)]
            runs = [r for batch in drive(pool, [pool.submit(mc_batch, mc_stage, g) for g in groups]) for r in batch]
        rate = len(jobs) / (time.perf_counter() - t0)
        noop = per_task_s(pool, n_noops, len, "x")
        heavy = per_task_s(pool, n_noops, getattr, terrain, "name")
        trip = job_costs_s(pool.client)[0] if hasattr(pool, "client") else float("nan")
    finally:
        pool.shutdown()
    return rate, noop, heavy, trip, float(np.mean([r.wall_time_s for r in runs])), [r.metrics for r in runs]


def main(n_flights: int = 8, n_noops: int = 200, k: int = 4) -> None:
    terrain, jobs = flights(n_flights)
    print(f"{n_flights} Monte Carlo flights of a 2 km leg over Jacksboro ({terrain.z_m.shape} nodes), "
          f"light turbulence; {n_noops} no-op tasks for the overhead; executors run in the order "
          "listed, then reversed (a shared machine's load drifts), means of the two")
    print(f"{'executor':34s} {'flights/s':>9s} {'x pool':>6s} {'noop ms':>8s} {'+terrain ms':>11s} "
          f"{'trip ms':>8s} {'flight s':>8s} {'noop/flight':>11s}")
    order = list(executors(k))
    results = {name: [] for name, *_ in order}
    for name, workers, make, per_job in order + order[::-1]:
        results[name].append(measure(make, workers, jobs, terrain, n_noops, per_job))
    reference = results[order[0][0]][0][-1]
    base = np.mean([r[0] for r in results[order[0][0]]])
    means = {}
    for name, runs in results.items():
        means[name] = rate, noop, heavy, trip, flight = [float(np.mean([r[i] for r in runs])) for i in range(5)]
        same = "same flights" if all(r[-1] == reference for r in runs) else "DIFFERENT FLIGHTS"
        print(f"{name:34s} {rate:9.3f} {rate / base:6.2f} {1e3 * noop:8.2f} {1e3 * heavy:11.2f} "
              f"{1e3 * trip:8.2f} {flight:8.3f} {100 * noop / flight:10.2f}%  {same}")
    project(means, order, k)


def project(means: dict, order: list, k: int) -> None:
    """What N machines would do, from the 2-worker numbers: a projection, not a measurement.
    Flights/s = min(cores x the measured rate per worker core, runs per job / the measured cost
    of a job with its terrain (what one scheduler can hand out)); runs per job by the batch's rule
    (montecarlo.runs_per_job) for that many worker threads, or 1."""
    one, two = means[order[1][0]][0], means[order[2][0]][0]
    _, noop, heavy, trip, flight = means[order[2][0]]
    print(f"\nprojection (not measured): per worker core {two / 2:.3f} flights/s (1 worker: {one:.3f}); "
          f"a job with its terrain costs {1e3 * heavy:.2f} ms, so one scheduler hands out at most "
          f"{1 / heavy:.0f} jobs/s; the rule's inputs: round trip {1e3 * trip:.1f} ms, hand-out "
          f"{1e3 * heavy:.1f} ms, flight {flight:.2f} s ({k} per job measured above)")
    print(f"{'machines x 2 cores':>18s} {'1 per job: flights/s':>21s} {'1e4 runs':>8s} "
          f"{'rule: per job':>13s} {'flights/s':>12s} {'1e4 runs':>8s}")
    for machines in (1, 4, 16, 64, 256):
        cells = []
        rule = runs_per_job(trip, flight, workers=2 * machines, hand_out_s=heavy)
        for per_job in (1, rule):
            limit = per_job / heavy
            rate = min(2 * machines * two / 2, limit)
            cells.append(f"{rate:9.1f}{'(s)' if rate == limit else '   '} {10_000 / rate / 60:7.1f}m")
        print(f"{machines:18d} {cells[0]:>30s} {rule:13d} {cells[1]:>21s}")
    print("(s): the scheduler is the limit; 1e4 runs: 10 candidates x 1000 Monte Carlo runs of these flights")

if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:]))
