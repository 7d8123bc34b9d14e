"""Every scenario of a run, loaded and checked before anything runs: a user error stops the
run with one line and nothing written."""

from __future__ import annotations

from pathlib import Path

from flightcheck.errors import FlightCheckError
from plan_then_fly import outdir
from plan_then_fly.cli.args import UsageError, builtin_scenarios
from plan_then_fly.flight_csv_cap import check_flight_csv
from plan_then_fly.pipeline import (battery, envelope, envelope_key, flight_config, power_model, power_model_key,
                                    prepare, with_derived_limits)
from plan_then_fly.report.write import FLIGHT_COLUMNS
from planner.scenario.load import ScenarioError, load_scenario


def scenario_files(paths: list[Path]) -> list[Path]:
    """Files as given; folders expand to their ``*.toml`` (sorted); none given: the built-ins."""
    files = []
    for path in paths or [builtin_scenarios()]:
        if path.is_dir():
            found = sorted(path.glob("*.toml"))
            if not found:
                raise UsageError(f"{path}: folder holds no .toml scenario files")
            files += found
        elif path.is_file():
            files.append(path)
        else:
            raise UsageError(f"{path}: no such file or folder")
    return files


def load_all(files: list[Path], options) -> tuple[list, dict]:
    """Load and validate every scenario before anything runs (a user error stops the run), and
    measure the flight envelope of each aircraft setting (which checks that its model loads and
    gives the envelope limits a scenario leaves to the aircraft).
    Returns the scenarios and ``{envelope_key: FlightEnvelope}``."""
    scenarios, seen, envelopes, powers = [], {}, {}, {}
    for f in files:
        try:
            s = prepare(load_scenario(f), options)
        except ScenarioError as exc:  # --quick / --seed are validated again
            raise exc if exc.file else exc.in_file(f) from None
        problem = outdir.name_problem(s.name)
        if problem:
            raise UsageError(f"{f}: name: {problem}")
        if s.name in seen:
            raise UsageError(f"{f}: name: {s.name!r} is also the name of {seen[s.name]}")
        seen[s.name] = f
        try:
            key = envelope_key(s)
            if key not in envelopes:
                envelopes[key] = envelope(s)
            if power_model_key(s) not in powers:    # the energy prediction's (and store check)
                powers[power_model_key(s)] = power_model(s, envelopes[key])
        except FlightCheckError as exc:
            raise UsageError(f"{f}: aircraft: {exc}") from None
        try:
            scenarios.append(with_derived_limits(s, envelopes[key]).with_power_model(powers[power_model_key(s)],
                                                                                     battery(s)))
        except ScenarioError as exc:  # limits derived from the aircraft are validated again
            a = s.aircraft
            raise ScenarioError(exc.field, f"{exc.problem} (derived from the measured envelope of "
                                f"{a.name} at {a.cruise_speed_mps:g} m/s, bank limit "
                                f"{a.bank_limit_deg:g} deg)", f) from None
        if not options.plan_only:
            check_flight_csv(scenarios[-1], flight_config(scenarios[-1]), len(FLIGHT_COLUMNS))
    return scenarios, envelopes


def targets_free(scenarios: list, out: Path) -> None:
    """Refuse before anything runs when ``<out>/<name>`` is something this tool did not write."""
    for s in scenarios:
        problem = outdir.target_problem(out, s.name)
        if problem:
            raise UsageError(f"{s.source or s.name}: name: {problem}")
