"""benchmarks/bench_moea.py: its hypervolumes against hand-worked values, pymoo and brute force,
and the whole script on a reduced budget (the tiny test scenario, two algorithms; not its times)."""

import dataclasses
import importlib.util
import itertools
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def bench():
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))    # as when run: its moea_report sits beside it
    spec = importlib.util.spec_from_file_location("bench_moea", ROOT / "benchmarks" / "bench_moea.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_hypervolume_hand_worked_and_against_pymoo(bench):
    from pymoo.indicators.hv import HV

    assert bench.hv2d(np.array([[0.0, 0.0]])) == pytest.approx(1.21)
    # (0, 0.5) and (0.5, 0): 1.1 x 0.6 + 0.6 x 0.5; a dominated point and one beyond 1.1 add nothing
    two = np.array([[0.0, 0.5], [0.5, 0.0], [0.6, 0.6], [1.2, -1.0]])
    assert bench.hv2d(two) == pytest.approx(0.96)
    rng = np.random.default_rng(3)
    for _ in range(10):
        F = rng.random((25, 2))
        assert bench.hv2d(F) == pytest.approx(HV(ref_point=np.array([1.1, 1.1]))(F), abs=1e-12)


def test_feasible_front_keeps_feasible_non_dominated_rows_and_takes_an_empty_plan(bench):
    F = np.array([[3.0, 3.0], [2.0, 1.0], [1.0, 2.0], [0.5, 0.5]])
    G = np.array([[0.0, -1.0], [-2.0, 0.0], [-1.0, -1.0], [0.1, -1.0]])   # the last breaks a constraint
    assert np.array_equal(bench.feasible_front(F, G), [[1.0, 2.0], [2.0, 1.0]])
    # a plan without a feasible path has no candidates at all: no rows, not an error
    assert bench.feasible_front(np.zeros((0, 2)), np.zeros((0, 8))).shape == (0, 2)


def test_best_subset_is_the_exact_optimum(bench):
    rng = np.random.default_rng(4)
    for n, k in ((8, 3), (10, 4), (6, 6), (9, 1)):
        F = rng.random((n, 2))
        F[:, 1] = 1.0 - F[:, 0] ** 2 + 0.05 * rng.random(n)      # a concave-ish front with noise
        brute = max(bench.hv2d(F[list(c)]) for c in itertools.combinations(range(n), k))
        assert bench.best_subset_hv(F, k) == pytest.approx(brute, abs=1e-12)
    F = rng.random((12, 2))
    assert bench.best_subset_hv(F, 20) == pytest.approx(bench.hv2d(F))   # k >= n: the whole set


@pytest.fixture(scope="module")
def reduced(bench, tmp_path_factory):
    """The script on the tiny scenario, --quick, one seed, two algorithms: (results, its folder)."""
    out = tmp_path_factory.mktemp("moea")
    tiny = ROOT / "tests" / "scenarios" / "tiny.toml"
    return bench.main([str(tiny), "--seeds", "1", "--quick", "--reference-factor", "1.5",
                       "--algorithms", "NSGA2", "GDE3", "--docs", str(out), "--save", str(out / "tiny.pkl")]), out


def test_the_script_runs_on_a_reduced_budget(bench, reduced):
    results, tmp_path = reduced
    (res,) = results
    row = res["rows"][0]
    assert row["n_eval"] > 0 and res["long_eval"] == round(1.5 * row["n_eval"])
    # the reference merges every archive, each final front's points among them: it covers them all
    for key in ("hv_hybrid", "hv_NSGA2", "hv_GDE3"):
        assert 0.0 <= row[key] <= row["hv_reference"] + 1e-12
    for a in ("NSGA2", "GDE3"):          # a subset of a front covers no more than the front
        assert row[f"hv10_{a}"] <= row[f"hv_{a}"] + 1e-12
    assert 0.0 < row["hyb_ref"] <= 1.0 + 1e-12
    # each candidate is in the hybrid's archive, each archive point under the reference front: n
    # candidates cover no more than the best n of either, and those no more than the whole
    eps = 1e-12
    assert row["hv_hybrid"] <= row["hvn_hybrid_archive"] + eps <= row["hv_hybrid_archive"] + 2 * eps
    assert row["hv_hybrid"] <= row["hvn_reference"] + eps <= row["hv_reference"] + 2 * eps
    assert row["hv_hybrid_archive"] <= row["hv_reference"] + eps
    assert row["ratio_NSGA2"] == pytest.approx(row["hv_hybrid"] / row["hv_NSGA2"])
    page = (tmp_path / "moea-benchmark.md").read_text()
    assert "| tiny |" in page and "NSGA2" in page and "GDE3" in page and "SMS-EMOA" not in page
    assert (tmp_path / "moea-benchmark.png").stat().st_size > 10_000
    # its commands run from the repository's root: no scratch folder named, the scenario relative
    assert str(tmp_path) not in page and "/tmp" not in page
    assert "`python benchmarks/bench_moea.py tests/scenarios/tiny.toml --seeds 1 --quick" in page
    assert "--save tiny.pkl` (code at " in page and res["code"] in page    # the commit it ran at
    # results saved apart and merged give the same tables
    (tmp_path / "merged").mkdir()
    bench.main(["--merge", str(tmp_path / "tiny.pkl"), "--algorithms", "NSGA2", "GDE3",
                "--docs", str(tmp_path / "merged")])
    merged = (tmp_path / "merged" / "moea-benchmark.md").read_text()
    assert merged.split("## Hypervolume")[1] == page.split("## Hypervolume")[1]


def test_the_shortfall_reading_names_where_the_hypervolume_is_lost(bench):
    from moea_report import reading

    row = {"n_candidates": 10, "hyb_ref": 0.962, "refn_ref": 0.991, "arch_ref": 0.975, "archn_ref": 0.966}
    assert "in the search" in reading(row) and "best 10: 0.966" in reading(row)
    assert "either" not in reading(row) and "either (the best: 0.931)" in reading(dict(row, other_ref=0.931))
    assert "in the pick" in reading(dict(row, archn_ref=0.985))
    assert "needs more than 10 candidates" in reading(dict(row, refn_ref=0.975))
    assert reading(dict(row, hyb_ref=0.981)) == "met (0.981)"
    # a miss that rounds up to the target shows a fourth decimal, never "0.980" as missed
    assert "keeps 0.9797:" in reading(dict(row, hyb_ref=0.9797, archn_ref=0.9811))


def test_a_missed_target_never_reads_as_the_target(bench):
    from moea_report import below

    assert below(0.9797, 0.98) == "0.9797" and below(0.964, 0.98) == "0.964" and below(0.97949, 0.98) == "0.979"


def test_the_hybrid_split_script_runs_against_a_saved_reference(bench, reduced):
    import importlib

    tiny = ROOT / "tests" / "scenarios" / "tiny.toml"
    split = importlib.import_module("bench_hybrid_split")
    rows = split.main([str(reduced[1] / "tiny.pkl"), "--seeds", "1"])
    assert list(rows) == list(split.variants(bench.load(tiny, 0, True)))
    for (cand, whole, best_n, ref_n, n_eval, _), in rows.values():
        assert 0.0 < cand <= best_n + 1e-12 <= whole + 2e-12          # n candidates within the archive
        assert 0.0 < ref_n <= 1.0 + 1e-12
    (default,), (tenth,), (half,), (three_quarters,), (five,), (ten,), (longer,) = rows.values()
    assert default[4] == tenth[4] == half[4] == three_quarters[4] == five[4] == ten[4]   # one total budget
    assert longer[4] > 2.5 * default[4]


def test_a_saved_reference_front_is_merged_into_the_reference(bench, reduced):
    import moea_report

    results, out = reduced
    saved = bench._saved_references([out / "tiny.pkl"], quick=True)
    np.testing.assert_array_equal(saved["tiny"][0], results[0]["reference"])
    assert saved["tiny"][1] == 1.5
    with pytest.raises(SystemExit, match="--quick"):
        bench._saved_references([out / "tiny.pkl"], quick=False)
    # a saved front below every path of this run's: it becomes the whole reference front
    better = results[0]["reference"] - np.abs(results[0]["reference"]).max(axis=0)
    tiny = ROOT / "tests" / "scenarios" / "tiny.toml"
    res = bench.bench_scenario(tiny, 1, 1.0, True, ("GDE3",), log=lambda _: None, saved=(better, 10.0))
    np.testing.assert_array_equal(np.sort(res["reference"], axis=0), np.sort(better, axis=0))
    assert moea_report.reference_label(res) == "1x + saved 10x"
    assert moea_report.reference_label(results[0]) == "1.5x"


def test_where_lost_splits_the_missing_hypervolume_by_band_hand_worked(bench):
    from moea_report import BANDS, staircase_area, where_lost

    # reference (0, 1), (1, 0) under (1.1, 1.1): 0.1 x 1.1 + 1 x 0.1 = 0.21 in all
    R = np.array([[0.0, 1.0], [1.0, 0.0]])
    assert staircase_area(R, 0.0, 1.1) == pytest.approx(0.21)
    assert staircase_area(R, 0.0, 0.5) == pytest.approx(0.05) and staircase_area(R, 1.0, 1.1) == pytest.approx(0.11)
    assert staircase_area(R, 0.0, 1.1) == pytest.approx(bench.hv2d(R))
    # the candidates hold only the short end: all of the safe end's 0.11 - 0.01 is lost in f1 0.6-1.1
    res = {"reference": R * [1000.0, 10.0] + [3000.0, 200.0],
           "fronts": {"hybrid": np.array([[3000.0, 210.0]]), "NSGA2": np.array([[3500.0, 205.0]])}}
    w = where_lost(res)
    assert BANDS[-1] == 1.1 and len(w["bands"]) == len(BANDS) - 1
    np.testing.assert_allclose(w["bands"], [0.0, 0.0, 0.0, 0.10 / 0.21], atol=1e-12)
    assert w["short_m"] == 0.0 and w["safe"] == pytest.approx(210.0 / 200.0)
    rng = np.random.default_rng(0)
    for _ in range(20):   # the bands always sum to 1 - HV(candidates) / HV(reference)
        P = rng.random((12, 2))
        res = {"reference": P, "fronts": {"hybrid": P[rng.choice(12, 4, replace=False)] + 0.05}}
        every = np.vstack([P, res["fronts"]["hybrid"]])
        Z = (every - every.min(0)) / np.ptp(every, 0)
        assert sum(where_lost(res)["bands"]) == pytest.approx(1.0 - bench.hv2d(Z[12:]) / bench.hv2d(Z[:12]))


def test_ls_phases_reaches_the_hybrid(bench):
    # --ls-phases N plans with the scenario's hybrid, its local search in N parts; the default's
    # number of parts is the default itself, bit for bit
    from planner.hybrid import hybrid_settings

    tiny = bench.load(ROOT / "tests" / "scenarios" / "tiny.toml", 0, True)
    parts = hybrid_settings(tiny).ls_phases
    plain, same = bench.run_hybrid(tiny), bench.run_hybrid(tiny, parts)
    np.testing.assert_array_equal(plain["front"], same["front"])
    assert plain["n_eval"] == same["n_eval"]
    assert not np.array_equal(plain["front"], bench.run_hybrid(tiny, 1)["front"])
    seen = []
    real = bench.plan
    try:
        bench.plan = lambda scenario, **kw: seen.append(kw["hybrid"]) or real(scenario, **kw)
        bench.run_hybrid(tiny, 3)
    finally:
        bench.plan = real
    assert seen == [dataclasses.replace(hybrid_settings(tiny), ls_phases=3)]
