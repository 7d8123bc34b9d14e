"""Monte Carlo flights: each candidate flown ``[wind].runs`` times in sampled wind and turbulence,
and the robust verdict made from them.

Run r of candidate i draws its mean wind (speed in ``speed_mps``'s range, direction uniform when
``from_deg = "any"``) and its turbulence seed from ``SeedSequence(scenario seed, spawn_key=(i, r))``,
so every run is the same whatever the worker count or the order jobs finish in.  Each run is a
job of its own (:func:`mc_stage`), started from the candidate's trimmed start (one trim per
candidate: its calm flight's); :func:`summary` turns a candidate's runs into the ``mc_*``
columns of candidates.csv, :func:`runs_table` into montecarlo.csv (one row per run), from which
every ``mc_*`` value can be recomputed (tested).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np
import pandas as pd

from planner.scenario.sky_tables import WindSpec

#: per-run flight metrics kept in montecarlo.csv
RUN_METRICS = ("reached_goal", "xtrack_rms_m", "xtrack_max_m", "vertical_rms_m", "vertical_max_m",
               "flown_min_clearance_m", "flown_max_altitude_m", "max_bank_deg", "max_load_factor",
               "min_airspeed_mps", "flight_time_s", "energy_used_wh", "fuel_used_kg", "energy_left_wh")
RUN_COLUMNS = ("label", "run", "seed", "wind_from_deg", "wind_speed_mps", "turbulence", "flown_feasible",
               "flown_reasons") + RUN_METRICS
#: candidates.csv columns; each is a statistic over the candidate's rows of montecarlo.csv
MC_COLUMNS = ("mc_runs", "mc_success_fraction", "mc_success_lower95", "mc_min_clearance_p05_m",
              "mc_max_altitude_p95_m", "mc_xtrack_p95_m", "mc_vertical_p95_m", "mc_max_bank_p95_deg",
              "mc_energy_mean_wh", "mc_energy_p95_wh", "mc_energy_left_p05_wh", "mc_reasons", "robust_feasible")
#: mc column -> (montecarlo.csv column, percentile over the runs)
PERCENTILES = {"mc_min_clearance_p05_m": ("flown_min_clearance_m", 5.0),
               "mc_max_altitude_p95_m": ("flown_max_altitude_m", 95.0),
               "mc_xtrack_p95_m": ("xtrack_max_m", 95.0), "mc_vertical_p95_m": ("vertical_max_m", 95.0),
               "mc_max_bank_p95_deg": ("max_bank_deg", 95.0), "mc_energy_p95_wh": ("energy_used_wh", 95.0),
               "mc_energy_left_p05_wh": ("energy_left_wh", 5.0)}
TRACK_EVERY = 10          # keep every 10th recorded sample (1 s at 10 Hz) of a run for the plots
Z95 = 1.959963984540054   # two-sided 95 % normal quantile
#: ``runs = "auto"``: runs per batch, and the most runs per candidate (all 300 flown-feasible:
#: mc_success_lower95 = 0.987; a candidate at exactly required_success is never decided sooner)
AUTO_BATCH_RUNS = 10
AUTO_MAX_RUNS = 300
#: Several runs go in one job when the executor's cost per job would otherwise exceed this
#: fraction of the flight time (a Dask scheduler's few milliseconds against short flights)
MAX_OVERHEAD_FRACTION = 0.02
#: ... and when the jobs of all workers would keep the scheduler busier than this fraction of the
#: time (a large cluster of short flights: the scheduler, not the workers, would be the limit)
MAX_SCHEDULER_LOAD = 0.5


def conditions(wind: WindSpec, scenario_seed: int, candidate: int, runs=None):
    """The ``WindCondition`` of every run of candidate number ``candidate`` (0-based): runs
    ``runs`` (a range; None: all ``wind.runs``, or the first batch for ``"auto"``).  Run r's
    weather depends on (seed, candidate, r) only, so batches extend a candidate's runs."""
    from flightcheck.wind import MAX_SEED, WindCondition

    lo, hi = wind.speed_range_mps
    out = []
    for run in first_runs(wind) if runs is None else runs:
        rng = np.random.default_rng(np.random.SeedSequence(scenario_seed, spawn_key=(candidate, run)))
        speed = float(rng.uniform(lo, hi)) if hi > lo else lo
        from_deg = float(rng.uniform(0.0, 360.0)) if wind.from_deg == "any" else float(wind.from_deg)
        seed = int(rng.integers(1, MAX_SEED, endpoint=True))
        out.append(WindCondition(speed, from_deg % 360.0, wind.turbulence, seed, wind.turbulence_model))
    return out


@dataclass(frozen=True, eq=False)
class MonteCarloRun:
    """One Monte Carlo flight: its weather, verdict, metrics and a thinned flown track
    (``track_xyz_m`` (n, 3), ``track_along_m`` (n,)) for the report's dispersion plots."""

    label: str
    run: int
    condition: object              # flightcheck.wind.WindCondition
    flown_feasible: bool
    flown_reasons: tuple[str, ...]
    metrics: dict
    track_xyz_m: np.ndarray
    track_along_m: np.ndarray
    wall_time_s: float


def mc_stage(label: str, run: int, condition, path_xyz_m, terrain, config, env=None,
             reference_xyz_m=None, start=None) -> MonteCarloRun:
    """Fly one candidate in one sampled weather (a pool job).  ``start``: the candidate's
    trimmed start (its calm flight's ``FlightResult.start``, shared by all its runs); None trims
    here.  The run is the same either way (flightcheck.start)."""
    from flightcheck import fly

    t0 = time.perf_counter()
    r = fly(np.asarray(path_xyz_m, float), terrain, config, env, wind=condition, start=start,
            reference_xyz_m=None if reference_xyz_m is None else np.asarray(reference_xyz_m, float))
    keep = slice(None, None, TRACK_EVERY)
    xyz = np.c_[r.x_m, r.y_m, r.z_m]
    idx = np.r_[np.arange(len(xyz))[keep], len(xyz) - 1] if len(xyz) else np.zeros(0, int)
    return MonteCarloRun(label, run, condition, bool(r.flown_feasible), tuple(str(x) for x in r.flown_reasons),
                         {m: getattr(r, m) for m in RUN_METRICS}, xyz[idx], np.asarray(r.along_track_m)[idx],
                         time.perf_counter() - t0)


def mc_batch(fly, jobs) -> tuple:
    """Several Monte Carlo runs in one job: ``fly(*args)`` (:func:`mc_stage`) for each argument
    tuple of ``jobs``, in order.  Each run carries its own seed, so the runs are the same in
    one job as in one job each; the shared terrain is pickled once for the job."""
    return tuple(fly(*args) for args in jobs)


def runs_per_job(overhead_s: float, flight_s: float, limit: int = AUTO_BATCH_RUNS, workers: int = 1,
                 hand_out_s: float = 0.0) -> int:
    """How many runs one job carries: enough that the executor's ``overhead_s`` per job (its
    round trip) is at most :data:`MAX_OVERHEAD_FRACTION` of the job's flight time (``flight_s``
    per run, as measured) and that ``workers`` task threads, each ending a job every k flights,
    keep a scheduler that spends ``hand_out_s`` per job at most :data:`MAX_SCHEDULER_LOAD` busy;
    at most ``limit`` (the workers should end together), at least 1."""
    if not flight_s > 0.0:
        return 1
    need = max(overhead_s / MAX_OVERHEAD_FRACTION, workers * hand_out_s / MAX_SCHEDULER_LOAD) / flight_s
    return int(max(1, min(limit, math.ceil(need - 1e-9))))


def wilson_lower95(successes: int, n: int) -> float:
    """Lower end of the Wilson score interval (95 %) of a success fraction."""
    if n == 0:
        return math.nan
    p, z2 = successes / n, Z95 * Z95
    centre = p + z2 / (2 * n)
    spread = Z95 * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return max(0.0, (centre - spread) / (1 + z2 / n))


def wilson_upper95(successes: int, n: int) -> float:
    """Upper end of the Wilson score interval (95 %): one minus the failures' lower end."""
    return math.nan if n == 0 else 1.0 - wilson_lower95(n - successes, n)


def first_runs(wind: WindSpec) -> range:
    """The runs flown first: all of them, or the first batch for ``runs = "auto"``."""
    return range(AUTO_BATCH_RUNS if wind.runs == "auto" else wind.runs)


def decided(successes: int, n: int, required_success: float) -> bool:
    """Whether ``runs = "auto"`` stops after ``n`` runs (checked after each whole batch): the
    Wilson 95 % interval lies at or above ``required_success`` (robust with 95 % confidence) or
    below it (not robust), or :data:`AUTO_MAX_RUNS` are flown.  Looking after every batch makes
    the confidence nominal (each look is a 95 % interval, not the whole sequence)."""
    if n >= AUTO_MAX_RUNS:
        return True
    return wilson_lower95(successes, n) >= required_success or wilson_upper95(successes, n) < required_success


def next_batch(wind: WindSpec, scenario_seed: int, candidate: int, runs) -> list:
    """``(run, condition)`` of the next batch of ``runs = "auto"`` for a candidate whose runs so
    far are ``runs`` (MonteCarloRun, any order), or [] when it is decided (or not auto)."""
    n = len(runs)
    if wind.runs != "auto" or n % AUTO_BATCH_RUNS or decided(sum(r.flown_feasible for r in runs), n,
                                                              wind.required_success):
        return []
    batch = range(n, min(n + AUTO_BATCH_RUNS, AUTO_MAX_RUNS))
    return list(zip(batch, conditions(wind, scenario_seed, candidate, batch)))


def summary(runs, required_success: float) -> dict:
    """The ``mc_*`` columns and ``robust_feasible`` of one candidate from its runs (any order).
    Percentiles are numpy's (linear) over the runs with a finite value."""
    if not runs:
        return {c: None for c in MC_COLUMNS}
    n, ok = len(runs), sum(r.flown_feasible for r in runs)
    out = {"mc_runs": n, "mc_success_fraction": ok / n, "mc_success_lower95": wilson_lower95(ok, n)}
    for col, (metric, q) in PERCENTILES.items():
        v = np.array([r.metrics[metric] for r in runs], float)
        v = v[np.isfinite(v)]
        out[col] = float(np.percentile(v, q)) if len(v) else math.nan
    energy = np.array([r.metrics["energy_used_wh"] for r in runs], float)
    out["mc_energy_mean_wh"] = float(np.mean(energy)) if len(energy) else math.nan
    counts = Counter(reason for r in runs for reason in r.flown_reasons)
    out["mc_reasons"] = ";".join(f"{k}:{counts[k]}" for k in sorted(counts))
    out["robust_feasible"] = bool(ok / n >= required_success)
    return out


def runs_table(runs, labels) -> pd.DataFrame:
    """montecarlo.csv: one row per run in candidate (``labels``) then run order, columns
    :data:`RUN_COLUMNS`."""
    order = {label: i for i, label in enumerate(labels)}
    rows = [{"label": r.label, "run": r.run, "seed": r.condition.seed,
             "wind_from_deg": r.condition.from_deg, "wind_speed_mps": r.condition.speed_mps,
             "turbulence": r.condition.turbulence, "flown_feasible": r.flown_feasible,
             "flown_reasons": ";".join(r.flown_reasons), **{m: r.metrics[m] for m in RUN_METRICS}}
            for r in sorted(runs, key=lambda r: (order[r.label], r.run))]
    df = pd.DataFrame(rows, columns=list(RUN_COLUMNS))
    return df.astype({"reached_goal": bool, "flown_feasible": bool}) if len(df) else df


def jobs(scenario, tracks):
    """``(label, run, condition, track)`` of every Monte Carlo flight of a planned scenario;
    ``tracks`` maps each label, in candidate order, to its flown track."""
    for i, (label, xyz) in enumerate(tracks.items()):
        for run, condition in enumerate(conditions(scenario.wind, scenario.seed, i)):
            yield label, run, condition, xyz


def candidate_columns(outcome) -> dict:
    """The :data:`MC_COLUMNS` of candidates.csv, one value per candidate in label order (None
    for every candidate when the scenario has no Monte Carlo runs)."""
    by_label = {}
    for r in outcome.montecarlo:
        by_label.setdefault(r.label, []).append(r)
    required = outcome.scenario.wind.required_success
    rows = [summary(by_label.get(label, []), required) for label in outcome.plan.labels]
    return {c: [row[c] for row in rows] for c in MC_COLUMNS}
