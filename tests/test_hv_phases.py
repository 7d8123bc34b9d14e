"""The hypervolume local search in phases (planner.select.hv_search.phased_hv_search, HybridSettings.ls_phases)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from planner.optimize.archive import Archive
from planner.hybrid import DEFAULT_HYBRID, PAPER_HYBRID, HybridSettings
from planner.plan import plan
from planner.select.hv_search import phased_hv_search
from planner.scenario.load import load_scenario
from planner.select.front import hypervolume_subset
from planner.select.hv_search import HypervolumeSearchSettings, hypervolume_local_search

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _concave(X):
    # front f2 = 1 - f1^2 at x1 = 0; feasible where x0 <= 0.9
    return np.c_[X[:, 0], 1.0 - X[:, 0] ** 2 + X[:, 1]], X[:, :1] - 0.9


def _archived():
    """An archive holding six feasible starts and an evaluate that records every batch: its size
    and the archive's objectives just before it."""
    archive, seen = Archive(2, 1), []
    X0 = np.c_[np.linspace(0.1, 0.8, 6), np.full(6, 0.3)]
    archive.add(X0, *_concave(X0))

    def evaluate(T):
        seen.append((len(T), archive.F.copy()))
        F, G = _concave(T)
        archive.add(T, F, G)
        return F, G

    return archive, seen, evaluate


def test_each_phase_starts_from_the_archive_pick_of_that_moment_and_the_budget_is_exact():
    archive, seen, evaluate = _archived()
    settings = HypervolumeSearchSettings(max_evaluations=1000, batch=10)
    r = phased_hv_search(evaluate, np.zeros(2), np.ones(2), archive, 4, settings, 3, np.random.default_rng(3))
    # parts of 333, 333 and 334 evaluations, nothing beyond the budget
    assert r.n_evaluations == 1000 == sum(n for n, _ in seen)
    done = np.cumsum([0] + [n for n, _ in seen])[:-1]
    assert 333 in done and 666 in done   # no batch straddles a part's end
    # the last part started from the hypervolume pick of the archive as it was after 666 evaluations
    F_then = seen[int(np.flatnonzero(done == 666)[0])][1]
    np.testing.assert_array_equal(r.F_start, F_then[hypervolume_subset(F_then, 4)])
    F_first = seen[0][1]
    assert not np.array_equal(r.F_start, F_first[hypervolume_subset(F_first, 4)])   # re-picked
    assert np.all(r.G_end <= 0.0) and np.all(r.X_end[:, 1] < 0.05)   # the members reach the front
    # deterministic
    archive2, _, evaluate2 = _archived()
    again = phased_hv_search(evaluate2, np.zeros(2), np.ones(2), archive2, 4, settings, 3, np.random.default_rng(3))
    np.testing.assert_array_equal(again.X_end, r.X_end)


def test_one_phase_is_the_plain_hypervolume_search():
    archive, _, evaluate = _archived()
    settings = HypervolumeSearchSettings(max_evaluations=400, batch=10)
    i = hypervolume_subset(archive.F, 4)
    X, F, G = archive.X[i], archive.F[i], archive.G[i]
    r = phased_hv_search(evaluate, np.zeros(2), np.ones(2), archive, 4, settings, 1, np.random.default_rng(5))
    plain = hypervolume_local_search(_concave, np.zeros(2), np.ones(2), X, F, G, settings, np.random.default_rng(5))
    np.testing.assert_array_equal(r.X_end, plain.X_end)
    assert r.n_evaluations == plain.n_evaluations == 400


def test_plan_honours_ls_phases():
    small = load_scenario(SCENARIOS / "paper-p1.toml").with_optimizer(pop_size=40, generations=25, local_search_h=20)
    assert DEFAULT_HYBRID.ls_phases == 5 and HybridSettings().ls_phases == PAPER_HYBRID.ls_phases == 1
    one = plan(small, hybrid=dataclasses.replace(DEFAULT_HYBRID, ls_phases=1))
    five = plan(small, hybrid=dataclasses.replace(DEFAULT_HYBRID, ls_phases=5))
    np.testing.assert_array_equal(one.nsga2.F, five.nsga2.F)                  # NSGA-II untouched
    assert one.n_evaluations == five.n_evaluations == 2 * 40 * 25             # the same total budget
    assert one.success and five.success and np.all(five.G <= 0.0)
    assert not np.array_equal(one.F, five.F)
    with pytest.raises(ValueError, match="ls_phases"):
        HybridSettings(ls_phases=0)
