"""benchmarks/profile_plan.py: the plan's time by kernel (a contract, not its timings)."""

import importlib.util
from pathlib import Path

from planner.evaluate import kernels, objectives

ROOT = Path(__file__).resolve().parents[1]


def _module():
    spec = importlib.util.spec_from_file_location("profile_plan", ROOT / "benchmarks" / "profile_plan.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_profile_plan_splits_the_plan_by_kernel_and_unwraps_them(capsys):
    real = (kernels.inverse_square_sums_within, kernels.dense_evaluate, objectives.Evaluator.evaluate)
    out = _module().main([str(ROOT / "tests" / "scenarios" / "tiny.toml"), "--quick"])
    assert capsys.readouterr().out.strip().startswith("{")
    assert out["candidates"] >= 1 and out["evaluations"] > 0
    calls = out["calls"]
    assert calls["evaluate"] == calls["dense"] == calls["line"] >= 1
    assert calls["f2"] + calls.get("f2_every_node", 0) == calls["evaluate"]      # one f2 per evaluation
    kernel_s = out["f2_s"] + out["f2_every_node_s"] + out["dense_s"] + out["line_s"]
    assert 0.0 < kernel_s <= out["evaluate_s"] <= out["plan_s"]
    assert abs(out["rest_s"] - (out["plan_s"] - out["evaluate_s"])) < 2e-3
    assert (kernels.inverse_square_sums_within, kernels.dense_evaluate, objectives.Evaluator.evaluate) == real
