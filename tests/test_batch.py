"""The plan-then-fly command: exit codes, one-line user errors, isolation of failing scenarios,
atomic replacement of a scenario folder."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from plan_then_fly import output
from plan_then_fly.report import interactive
from plan_then_fly.cli import main, run
from plan_then_fly.cli.scenarios import scenario_files
from plan_then_fly.pipeline import QUICK_OPTIMIZER, RunOptions, ScenarioOutcome, plan_stage, prepare
from planner.scenario.load import load_scenario

TINY = Path(__file__).parent / "scenarios" / "tiny.toml"


def bad_copy(tmp_path: Path, old: str, new: str, name: str = "bad.toml") -> Path:
    text = TINY.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


def test_bad_scenario_file_is_one_line_exit_2_and_nothing_written(tmp_path, capsys):
    bad = bad_copy(tmp_path, "ceiling_m = 420.0", "ceiling_m = -5.0")
    out = tmp_path / "reports"
    assert main([str(TINY), str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert str(bad) in err and "constraints.ceiling_m" in err and "Traceback" not in err
    assert not out.exists()  # the good scenario did not run either


@pytest.mark.parametrize("argv, words", [
    (["--workers", "0"], "--workers"),
    (["--seed", "-3"], "--seed"),
    (["--bogus"], "unrecognized arguments"),
    (["no/such/file.toml"], "no such file"),
    (["--out", __file__], "not a folder"),
])
def test_bad_arguments_exit_2(tmp_path, capsys, argv, words):
    assert main(["--out", str(tmp_path / "r")] + argv) == 2  # a later --out wins
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
    assert not (tmp_path / "r").exists()


def test_unknown_aircraft_is_a_user_error_naming_the_file(tmp_path, capsys):
    bad = bad_copy(tmp_path, 'name = "aerosonde"', 'name = "no-such-plane"')
    assert main([str(bad), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and "aircraft" in err
    assert not (tmp_path / "r").exists()


def test_two_scenarios_with_one_name_is_a_user_error(tmp_path, capsys):
    copy = bad_copy(tmp_path, "seed = 7", "seed = 8", "copy.toml")
    assert main([str(TINY), str(copy), "--out", str(tmp_path / "r")]) == 2
    assert "'tiny'" in capsys.readouterr().err


def test_cli_subprocess_reports_the_field_and_exits_2(tmp_path):
    bad = bad_copy(tmp_path, "pop_size = 16", "pop_size = 15")
    proc = subprocess.run([sys.executable, "-m", "plan_then_fly.cli", str(bad), "--out",
                           str(tmp_path / "r")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "optimizer.pop_size" in lines[0] and str(bad) in lines[0]
    assert not (tmp_path / "r").exists()


HEAVY = ("numpy", "pandas", "numba", "scipy", "pymoo", "jsbsim", "tqdm", "planner", "flightcheck",
         "multiprocessing")


@pytest.mark.parametrize("argv, code", [(["--help"], 0), (["--workers", "0"], 2), (["--bogus"], 2)])
def test_help_and_argument_errors_answer_before_the_heavy_imports(argv, code):
    # --help took 1.3 s when QUICK_OPTIMIZER came from the pipeline (numpy, numba, JSBSim)
    run = ("import sys\nfrom plan_then_fly.cli import main\ntry:\n    code = main(%r)\n"
           "except SystemExit as exc:\n    code = exc.code\n"
           "print(code, sorted({m.split('.')[0] for m in sys.modules if m.split('.')[0] in %r}))") % (argv, HEAVY)
    done = subprocess.run([sys.executable, "-c", run], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == f"{code} []"
    if code == 0:
        assert "--quick" in done.stdout and "pop_size 20" in done.stdout
    else:
        assert done.stderr.startswith("plan-then-fly: error: ") and done.stderr.count("\n") == 1


def test_scenario_files_expand_folders_sorted(tmp_path):
    for name in ("b.toml", "a.toml", "notes.txt"):
        (tmp_path / name).write_text("")
    assert [p.name for p in scenario_files([tmp_path])] == ["a.toml", "b.toml"]
    assert len(scenario_files([])) >= 5  # the built-ins


def test_prepare_applies_quick_budget_and_seed():
    s = prepare(load_scenario(TINY), RunOptions(seed=123, quick=True))
    assert s.optimizer.seed == 123
    for key, value in QUICK_OPTIMIZER.items():
        assert getattr(s.optimizer, key) == value
    assert prepare(load_scenario(TINY), RunOptions()).optimizer.seed == 7


def test_internal_failure_of_one_scenario_does_not_stop_the_others(tmp_path, monkeypatch, capsys):
    other = bad_copy(tmp_path, 'name = "tiny"', 'name = "tiny-broken"', "broken.toml")
    real = run.plan_stage

    def flaky(scenario, progress=None):
        if scenario.name == "tiny-broken":
            raise RuntimeError("simulated planner bug")
        return real(scenario, progress)

    monkeypatch.setattr(run, "plan_stage", flaky)
    out = tmp_path / "r"
    assert main([str(other), str(TINY), "--out", str(out), "--workers", "1", "--plan-only"]) == 1
    summary = pd.read_csv(out / "summary.csv", keep_default_na=False)
    assert list(summary["scenario"]) == ["tiny-broken", "tiny"]
    assert list(summary["status"]) == ["error", "ok"]
    assert "simulated planner bug" in summary["error"][0]
    assert (out / "tiny" / "candidates.csv").is_file() and not (out / "tiny-broken").exists()
    assert not (out / "tiny" / "flights").exists()  # --plan-only
    assert "plan only" in (out / "tiny" / "report.html").read_text()


@pytest.fixture(scope="module")
def plan_only_outcome():
    s = prepare(load_scenario(TINY), RunOptions(quick=True, plan_only=True))
    return ScenarioOutcome(plan_stage(s), (), RunOptions(quick=True, plan_only=True), {})


def test_a_failed_rewrite_leaves_the_previous_report_untouched(tmp_path, monkeypatch,
                                                               plan_only_outcome):
    output.write_scenario(plan_only_outcome, tmp_path)
    before = {p.name: p.read_bytes() for p in (tmp_path / "tiny").iterdir() if p.is_file()}

    def broken(outcome, folder):
        (Path(folder) / "candidates.csv").write_text("half a report")
        raise OSError("disk full")

    monkeypatch.setattr(output, "write_report", broken)
    with pytest.raises(OSError):
        output.write_scenario(plan_only_outcome, tmp_path)
    after = {p.name: p.read_bytes() for p in (tmp_path / "tiny").iterdir() if p.is_file()}
    assert after == before
    # no temp folders left; the shared plotly.js of every page stays beside the reports
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["tiny", interactive.plotly_js_name()])


def test_rewrite_replaces_the_whole_folder(tmp_path, plan_only_outcome):
    output.write_scenario(plan_only_outcome, tmp_path)
    (tmp_path / "tiny" / "stale.csv").write_text("from an older run")
    row = output.write_scenario(plan_only_outcome, tmp_path)
    assert not (tmp_path / "tiny" / "stale.csv").exists()
    assert (tmp_path / "tiny" / "run.json").is_file()
    assert row["status"] == "ok" and row["flown_feasible"] is None
    assert "quick run (reduced budget)" in (tmp_path / "tiny" / "report.html").read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["tiny", interactive.plotly_js_name()])


def test_leftovers_of_a_killed_run_are_removed(tmp_path, plan_only_outcome):
    # a run killed mid-write leaves its hidden temp folder (and maybe the renamed-away old one)
    # (names matched exactly: the temp folders of "tiny.tmp-x" or "tiny*" are not tiny's)
    keep = [".other.tmp-keep0000", ".tiny.tmp-x.tmp-abcd1234", ".tiny*.tmp-abcd1234",
            ".tiny.tmp-abc", ".tiny.tmp-abcd12345"]
    for stale in [".tiny.tmp-dead1234", ".tiny.old-dead5678"] + keep:
        (tmp_path / stale).mkdir()
        (tmp_path / stale / "candidates.csv").write_text("half a report")
    output.write_scenario(plan_only_outcome, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(keep + ["tiny", interactive.plotly_js_name()])


def test_progress_bars_draw_one_line_per_scenario_and_stage():
    import io

    from plan_then_fly.progress import Bars

    stream = io.StringIO()
    bars = Bars(["p1", "jacksboro"], stream=stream, enabled=True)
    for gen in range(1, 4):
        bars.update("p1", "plan", gen, 3)
    bars.update("p1", "flights", 1, 2)
    bars.update("jacksboro", "plan", 1, 150)
    bars.close()
    text = stream.getvalue()
    assert "p1        plan" in text and "3/3" in text and "1/2" in text and "1/150" in text


def test_plan_stage_reports_every_generation_and_local_search_batches():
    messages = []
    s = load_scenario(TINY)
    stage = plan_stage(s, lambda *m: messages.append(m))
    plan = [m for m in messages if m[1] == "plan"]
    gens = [m[2] for m in plan]
    # the default hybrid's NSGA-II runs a quarter of the paper's budget: half its generations
    assert gens == list(range(1, s.optimizer.generations // 2 + 1)) and {m[3] for m in plan} == {gens[-1]}
    local = [m for m in messages if m[1] == "local search"]
    # the local search gets the rest of the paper's total (2 x pop_size x generations): what it used
    budget = stage.plan.n_evaluations_local_search
    assert budget + stage.plan.n_evaluations_nsga2 <= 2 * s.optimizer.pop_size * s.optimizer.generations
    assert local[0][2:] == (0, budget) and local[-1][2:] == (budget, budget)
    done = [m[2] for m in local[1:-1]]
    assert done == sorted(done) and done[-1] == stage.plan.n_evaluations_local_search


def test_ready_jobs_go_to_the_pool_by_rank_then_longest_flight_first():
    # plans make the most work, calm flights release Monte Carlo runs, a report beats a flight;
    # within a rank the longest flight goes first (so the workers end together), and the pool
    # holds only ``in_pool`` jobs: the rest wait in this order
    from concurrent.futures import Future

    from plan_then_fly import schedule
    from plan_then_fly.progress import Bars

    class Pool:
        def __init__(self):
            self.got = []

        def submit(self, fn, name):
            self.got.append(name)
            return Future()

    pool = Pool()
    run = schedule._Run(pool, None, Bars([]), {}, RunOptions(), Path("."), schedule.Stages(), in_pool=3)
    for kind, name, length_m in [("mc", "mc 1 km", 1e3), ("mc", "mc 9 km", 9e3), ("report", "report", 0.0),
                                 ("fly", "fly 2 km", 2e3), ("mc", "mc 9 km later", 9e3),
                                 ("fly", "fly 5 km", 5e3), ("plan", "plan", 0.0)]:
        run.submit(kind, "s", None, None, name, length_m=length_m)
    run.dispatch()
    assert pool.got == ["plan", "fly 5 km", "fly 2 km"]
    run.pending.popitem()
    run.dispatch()
    assert pool.got[3:] == ["report"]
    run.pending.clear()
    run.dispatch()
    assert pool.got[4:] == ["mc 9 km", "mc 9 km later", "mc 1 km"]
    run.rows["s"] = {}  # the scenario failed: its waiting jobs are dropped
    run.submit("mc", "s", None, None, "mc of a failed scenario")
    run.pending.clear()
    run.dispatch()
    assert pool.got[7:] == [] and not run.ready
