"""Report tables and files: contents against the planner's own numbers, formats, infeasible
scenarios, atomic writes.  Plan-only (no JSBSim) so these stay fast; flights are covered in
test_end_to_end.py."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from plan_then_fly import output
from plan_then_fly.report import index, write as report
from plan_then_fly.cli import main
from plan_then_fly.pipeline import RunOptions, ScenarioOutcome, plan_stage, prepare
from planner.evaluate.objectives import Evaluator
from planner.scenario.load import load_scenario

HERE = Path(__file__).parent / "scenarios"
OPTIONS = RunOptions(plan_only=True)


def outcome_of(name: str) -> ScenarioOutcome:
    s = prepare(load_scenario(HERE / f"{name}.toml"), OPTIONS)
    return ScenarioOutcome(plan_stage(s), (), OPTIONS, {"numpy": np.__version__})


@pytest.fixture(scope="module")
def tiny():
    return outcome_of("tiny")


@pytest.fixture(scope="module")
def walled():
    return outcome_of("walled")


def test_candidate_rows_carry_the_planners_numbers(tiny):
    c = report.candidates_table(tiny)
    assert tuple(c.columns) == report.CANDIDATE_COLUMNS + report.EXTRA_CANDIDATE_COLUMNS
    assert list(c["label"]) == list(tiny.plan.labels)
    ev = Evaluator(tiny.scenario).evaluate(tiny.plan.X)  # independent re-evaluation
    np.testing.assert_allclose(c[["f1_length_m", "f2_risk"]].to_numpy(), ev.F)
    np.testing.assert_allclose(c["planned_min_clearance_m"], ev.min_clearance_m)
    assert list(c["planner_feasible"]) == list(ev.feasible)
    assert c["flown_feasible"].isna().all() and (c["flown_reasons"] == "").all()


def test_front_table_has_one_row_per_solution_of_each_step(tiny):
    p = tiny.plan
    f = report.front_table(tiny)
    counts = f["stage"].value_counts().to_dict()
    assert counts == {"nsga2": len(p.nsga2.front), "local_search_start": len(p.local.F_start),
                      "local_search": len(p.local.F_end), "final": len(p.labels)}
    np.testing.assert_array_equal(f.loc[f["stage"] == "local_search_start", ["f1_length_m", "f2_risk"]],
                                  p.local.F_start)
    assert (f.loc[f["stage"] != "final", "label"] == "").all()
    np.testing.assert_allclose(f.loc[f["stage"] == "nsga2", ["f1_length_m", "f2_risk"]],
                               p.nsga2.F[p.nsga2.front])


def test_csv_float_format_is_fixed(tmp_path):
    df = pd.DataFrame({"a": [1.0, 1 / 3, 12345.6789012], "b": ["x", "", "z"]})
    report.write_csv(df, tmp_path / "t.csv")
    assert (tmp_path / "t.csv").read_bytes() == b"a,b\n1.000000,x\n0.333333,\n12345.678901,z\n"


def test_plan_only_report_folder(tmp_path, tiny):
    meta = report.write_report(tiny, tmp_path)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(["candidates.csv", "front.csv", "map.png", "paths", "paths3d.png",
                            "pareto.png", "profiles.png", "report.html", "run.json", "scenario.toml",
                            "thumb.png"])
    assert sorted(p.name for p in (tmp_path / "paths").iterdir()) == [f"{l}.csv" for l in tiny.plan.labels]
    run = json.loads((tmp_path / "run.json").read_text())
    assert run == json.loads(json.dumps(meta))
    assert run["seed"] == 7 and run["plan_only"] and not run["quick"]
    assert run["settings"]["optimizer"]["pop_size"] == 16
    # the default hybrid: NSGA-II a quarter of the paper's total (2 x 16 x 10), the local search the rest
    assert run["n_evaluations"]["nsga2"] == 16 * 5
    assert run["n_evaluations"]["nsga2"] + run["n_evaluations"]["local_search"] <= 2 * 16 * 10


def test_infeasible_scenario_is_a_result_not_an_error(tmp_path, walled):
    assert not walled.plan.success and len(walled.plan.labels) == 0
    row = output.write_scenario(walled, tmp_path)
    assert row["status"] == "infeasible" and row["candidates"] == 0
    assert "no feasible path" in row["error"]
    folder = tmp_path / "walled"
    assert pd.read_csv(folder / "candidates.csv").empty
    assert "no feasible path" in (folder / "report.html").read_text()
    assert (folder / "pareto.png").stat().st_size > 1000


def test_cli_exits_0_on_an_infeasible_scenario(tmp_path):
    assert main([str(HERE / "walled.toml"), "--out", str(tmp_path), "--workers", "1"]) == 0
    summary = pd.read_csv(tmp_path / "summary.csv", keep_default_na=False)
    assert list(summary["status"]) == ["infeasible"]


def test_atomic_write_text_replaces_and_leaves_no_temp_files(tmp_path):
    target = tmp_path / "summary.csv"
    target.write_text("old")
    output.atomic_write_text(target, "new\n")
    assert target.read_text() == "new\n" and [p.name for p in tmp_path.iterdir()] == ["summary.csv"]


def test_index_links_only_scenarios_with_a_report(tmp_path):
    (tmp_path / "fine").mkdir()
    (tmp_path / "fine" / "report.html").write_text("<html></html>")
    rows = [output.error_row("broken", "RuntimeError: x"),
            dict(output.error_row("fine", ""), status="ok")]
    page = index.index_page(pd.DataFrame(rows, columns=list(index.INDEX_COLUMNS)), tmp_path)
    assert "href='fine/report.html'" in page and "broken/report.html" not in page


def test_index_links_are_url_encoded(tmp_path):
    # 'a#b c' as an unencoded href is the page 'a' with the fragment 'b c'.
    (tmp_path / "a#b c").mkdir()
    (tmp_path / "a#b c" / "report.html").write_text("<html></html>")
    rows = [dict(output.error_row("a#b c", ""), status="ok")]
    page = index.index_page(pd.DataFrame(rows, columns=list(index.INDEX_COLUMNS)), tmp_path)
    assert "href='a%23b%20c/report.html'" in page and ">a#b c</a>" in page


def test_a_different_seed_gives_a_different_front(tmp_path):
    for seed in ("7", "8"):
        assert main([str(HERE / "tiny.toml"), "--out", str(tmp_path / seed), "--workers", "1",
                     "--plan-only", "--seed", seed]) == 0
    seven, eight = ((tmp_path / s / "tiny" / "front.csv").read_bytes() for s in ("7", "8"))
    assert seven != eight
    assert json.loads((tmp_path / "8" / "tiny" / "run.json").read_text())["seed"] == 8


def test_exactly_one_candidate_is_recommended(tiny, walled):
    from planner.select.clustering import recommend
    c = report.candidates_table(tiny)
    assert c["recommended"].dtype == bool and c["recommended"].sum() == 1
    # plan-only: chosen among the planner-feasible candidates, as recommend() chooses
    p = tiny.plan
    assert list(c["recommended"]).index(True) == recommend(p.F, np.all(p.G <= 0, axis=1))
    assert report.candidates_table(walled)["recommended"].sum() == 0  # nothing feasible
