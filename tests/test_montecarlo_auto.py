"""``[wind] runs = "auto"``: batches of Monte Carlo runs until the Wilson 95 % interval decides the
success fraction against required_success; the stop is hand-worked, and the runs flown are the
same whatever order the jobs finish in (the flights are stand-ins; the schedule is real)."""

from concurrent.futures import Future
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from plan_then_fly import montecarlo, schedule
from plan_then_fly.montecarlo import MonteCarloRun, conditions, decided, next_batch, wilson_upper95
from plan_then_fly.pipeline import RunOptions, plan_stage
from plan_then_fly.progress import Bars
from planner.scenario.load import load_scenario
from planner.scenario.sky_tables import WindSpec
from planner.scenario.tables import ScenarioError

TINY = Path(__file__).parent / "scenarios" / "tiny.toml"


def test_the_stop_is_the_wilson_interval_against_required_success():
    # all flown-feasible: lower end n / (n + z^2) = 70 / 73.84 = 0.948 < 0.95, 80 / 83.84 = 0.954
    assert not decided(70, 70, 0.95) and decided(80, 80, 0.95)
    # all failed: the upper end is z^2 / (n + z^2) = 3.84 / 13.84 = 0.278 < 0.95 after one batch
    assert wilson_upper95(0, 10) == pytest.approx(3.8415 / 13.8415, rel=1e-4) and decided(0, 10, 0.95)
    # 9 of 10: [0.596, 0.982] holds 0.95: undecided; at the cap it stops whatever the count
    assert not decided(9, 10, 0.95) and decided(285, 300, 0.95)
    with pytest.raises(ScenarioError, match="wind.runs: must be a number of runs or \"auto\""):
        WindSpec(runs="many")


def test_batches_extend_the_runs_of_a_fixed_count():
    wind = WindSpec(speed_mps=(2.0, 6.0), turbulence="light", runs="auto")
    fixed = conditions(WindSpec(speed_mps=(2.0, 6.0), turbulence="light", runs=20), 7, 1)
    first = conditions(wind, 7, 1)
    runs = [SimpleNamespace(flown_feasible=True)] * len(first)
    batch = next_batch(wind, 7, 1, runs)
    assert [r for r, _ in batch] == list(range(10, 20))
    assert [c.seed for c in first] + [c.seed for _, c in batch] == [c.seed for c in fixed]
    assert next_batch(wind, 7, 1, runs[:5]) == []  # a batch still flying: nothing yet


class DeferredPool:
    """Runs nothing until the test finishes a job: completion order is the test's."""

    def __init__(self, task_overhead_s=0.0):
        self.jobs, self.task_overhead_s = [], task_overhead_s

    def submit(self, fn, *args):
        future = Future()
        self.jobs.append((future, fn, args))
        return future


def fake_mc(label, run, condition, *rest):
    """A stand-in flight: A always flown-feasible, B never, C when its turbulence seed says so."""
    ok = {"A": True, "B": False}.get(label, condition.seed % 10 != 0)
    metrics = {m: 0.0 for m in montecarlo.RUN_METRICS}
    return MonteCarloRun(label, run, condition, ok, () if ok else ("crashed",), metrics, np.zeros((0, 3)),
                         np.zeros(0), 1.0)   # measured: 1 s of flight


def run_in_order(stage, order_seed: int, task_overhead_s: float = 0.0, jobs: list | None = None,
                 journal=None, stop_after: int | None = None) -> dict:
    """Every job of one scenario, finished in a shuffled order; the Monte Carlo runs by label.
    ``task_overhead_s``: the pool's cost per job (over 2 % of the 1 s flights batches the runs);
    ``jobs``: gets the number of runs of each Monte Carlo job; ``journal``: the scenario's
    (flights read back from it are not flown); ``stop_after``: stop (as if killed) after that
    many jobs."""
    got = {}

    def report(outcome, out_dir):
        got.update({lab: sorted((r.run, r.condition.seed) for r in outcome.montecarlo if r.label == lab)
                    for lab in outcome.plan.labels})
        return {"status": "ok", "candidates": 0, "planner_feasible": 0, "flown_feasible": None}

    calm = SimpleNamespace(flight=SimpleNamespace(start=None), wall_time_s=1.0)
    stages = schedule.Stages(plan=lambda s, p: stage, fly=lambda *a: calm, mc=fake_mc, report=report)
    pool, rng = DeferredPool(task_overhead_s), np.random.default_rng(order_seed)
    run = schedule._Run(pool, None, Bars([]), {schedule.envelope_key(stage.scenario): None}, RunOptions(),
                        Path("."), stages, journals=None if journal is None else {stage.scenario.name: journal})
    run.submit("plan", stage.scenario.name, None, stages.plan, stage.scenario, None)
    run.dispatch()
    while pool.jobs or run.pending:
        if stop_after is not None and not stop_after:
            return got
        stop_after = None if stop_after is None else stop_after - 1
        if not pool.jobs:   # only flights read back are pending
            for future in [f for f in run.pending if f.done()]:
                run.finished(future)
            run.dispatch()
            continue
        future, fn, args = pool.jobs.pop(int(rng.integers(len(pool.jobs))))
        if jobs is not None and fn in (fake_mc, montecarlo.mc_batch):
            jobs.append(1 if fn is fake_mc else len(args[1]))
        future.set_result(fn(*args))
        run.finished(future)
        run.dispatch()
    return got


@pytest.fixture(scope="module")
def stage(tmp_path_factory):
    path = tmp_path_factory.mktemp("auto") / "tiny-auto.toml"
    path.write_text(TINY.read_text() + '\n[wind]\nspeed_mps = [2.0, 6.0]\nturbulence = "light"\nruns = "auto"\n')
    return plan_stage(load_scenario(path))


def test_auto_runs_stop_when_decided_and_do_not_depend_on_completion_order(stage):
    labels = stage.plan.labels
    assert len(labels) >= 3
    a = run_in_order(stage, 1)
    b = run_in_order(stage, 2)
    assert a == b  # the same runs, the same weather, whatever order the jobs finished in
    assert len(a["A"]) == 80 and len(a["B"]) == 10  # decided at the first batch where it can be
    for label in labels:
        n = len(a[label])
        assert n % montecarlo.AUTO_BATCH_RUNS == 0 and [r for r, _ in a[label]] == list(range(n))
        assert [s for _, s in a[label]] == [c.seed for c in conditions(stage.scenario.wind, stage.scenario.seed,
                                                                      labels.index(label), range(n))]
        flown = [fake_mc(label, r, c).flown_feasible for r, c in
                 enumerate(conditions(stage.scenario.wind, stage.scenario.seed, labels.index(label), range(n)))]
        assert decided(sum(flown), n, 0.95)  # it stopped decided, and not one batch earlier
        k = n - montecarlo.AUTO_BATCH_RUNS
        assert k == 0 or not decided(sum(flown[:k]), k, 0.95)


def test_runs_per_job_keeps_the_cost_per_job_under_2_percent_of_the_flights():
    # 10 ms per job: a 0.25 s flight needs 2 runs per job (10 / (0.02 * 250) = 2), a 0.5 s one 1
    assert montecarlo.runs_per_job(0.010, 0.25) == 2 and montecarlo.runs_per_job(0.010, 0.5) == 1
    assert montecarlo.runs_per_job(0.010, 0.26) == 2 and montecarlo.runs_per_job(0.011, 0.25) == 3
    assert montecarlo.runs_per_job(0.010, 0.001) == montecarlo.AUTO_BATCH_RUNS   # at most a batch
    assert montecarlo.runs_per_job(0.0, 0.1) == 1 and montecarlo.runs_per_job(0.01, 0.0) == 1
    # 100 worker threads ending a 0.25 s job each: 400 jobs/s x 4 ms = 160 % of a scheduler; 4 runs
    # per job make it 100 jobs/s x 4 ms = 40 % (3: 53 %, over the half it may be busy)
    assert montecarlo.runs_per_job(0.0, 0.25, workers=100, hand_out_s=0.004) == 4
    assert montecarlo.runs_per_job(0.010, 0.25, workers=10, hand_out_s=0.004) == 2   # the 2 % rule wins


def test_batched_runs_are_the_runs_of_one_job_each(stage):
    # 60 ms per job against 1 s flights: 3 runs per job (the auto batches of 10: 3 + 3 + 3 + 1)
    sizes = []
    assert run_in_order(stage, 3, task_overhead_s=0.06, jobs=sizes) == run_in_order(stage, 1)
    assert sizes.count(3) == 3 * sizes.count(1) and set(sizes) == {1, 3}


def test_a_batched_run_stopped_and_resumed_flies_the_same_runs(stage, tmp_path):
    from plan_then_fly.journal import Journal, read

    path = tmp_path / ".tiny.journal"
    sizes, again = [], []
    first = Journal.start(path, "tiny", "print", resume=False)
    assert run_in_order(stage, 5, task_overhead_s=0.06, jobs=sizes, journal=first, stop_after=40) == {}
    first.close()
    second = Journal.start(path, "tiny", "print", resume=True)
    kept = list(second.reused)
    assert len(kept) > 40 and 3 in sizes   # batches of 3 runs kept run by run, the calm flights too
    got = run_in_order(stage, 6, task_overhead_s=0.06, jobs=again, journal=second)
    assert got == run_in_order(stage, 1)
    second.close()
    # every run read back, every other one flown once and kept: the journal holds each flight once
    calm_kept = sum(k[0] == "fly" for k in kept)
    everything = read(path)[1]
    assert not second.reused and len(kept) - calm_kept + sum(again) == sum(len(v) for v in got.values())
    assert len(everything) == len(stage.plan.labels) + sum(len(v) for v in got.values())
