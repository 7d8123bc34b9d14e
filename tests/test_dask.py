"""plan-then-fly on Dask distributed: the same CSVs, byte for byte, as the local run, on a
LocalCluster of 2 workers on the loopback interface and with ``--dask local``; a worker killed
mid-job costs a rerun, not a result; Ctrl-C stops everything; an unreachable scheduler and a
missing Dask are one-line errors (exit 2) before anything is written."""

import logging
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from concurrent.futures import wait
from pathlib import Path

import distributed  # in the test extra, so CI runs these tests
import numpy as np
import pandas as pd
import pytest

from plan_then_fly.cli import main
from test_faults import alive, cpu_s, default_sigint, descendants

TINY = Path(__file__).parent / "scenarios" / "tiny.toml"
# A second scenario with Monte Carlo flights (2 per candidate in light turbulence).
WIND = '\n[wind]\nspeed_mps = [2.0, 5.0]\nfrom_deg = "any"\nturbulence = "light"\nruns = 2\n'


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory) -> list[str]:
    folder = tmp_path_factory.mktemp("scenarios")
    windy = folder / "windy.toml"
    windy.write_text(TINY.read_text().replace('name = "tiny"', 'name = "windy"') + WIND)
    return [str(TINY), str(windy)]


def csvs(out: Path, name: str) -> dict:
    folder = out / name
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*.csv"))}


@pytest.fixture(scope="module")
def reference(scenarios, tmp_path_factory) -> Path:
    """Both scenarios run locally (in this process; the pool gives the same bytes,
    test_end_to_end)."""
    out = tmp_path_factory.mktemp("local")
    assert main([*scenarios, "--out", str(out), "--quick", "--workers", "1"]) == 0
    assert len(csvs(out, "windy")) > len(csvs(out, "tiny"))  # montecarlo.csv
    return out


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, silence_logs=logging.ERROR) as c:
        yield c


def test_a_two_worker_cluster_writes_the_same_csvs_with_its_runs_batched(scenarios, reference, cluster, tmp_path,
                                                                         monkeypatch):
    from plan_then_fly import dask_executor, schedule

    assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
    # a scheduler as slow as a second per job: each candidate's 2 runs go in one job
    monkeypatch.setattr(dask_executor, "job_costs_s", lambda client: (1.0, 0.0))
    batches = []
    after = schedule._Run._after_mcs
    monkeypatch.setattr(schedule._Run, "_after_mcs", lambda run, *a: (batches.append(len(a[2])), after(run, *a)))
    assert main([*scenarios, "--out", str(tmp_path), "--quick", "--dask", cluster.scheduler_address]) == 0
    for name in ("tiny", "windy"):
        assert csvs(tmp_path, name) == csvs(reference, name), name
    assert batches and set(batches) == {2}
    runs = pd.read_csv(tmp_path / "windy" / "montecarlo.csv")
    labels = pd.read_csv(tmp_path / "windy" / "candidates.csv")["label"]
    assert len(labels) >= 2 and sorted(runs["label"]) == sorted(list(labels) * 2)


def test_dask_local_writes_the_same_csvs(scenarios, reference, tmp_path, capsys):
    assert main([scenarios[1], "--out", str(tmp_path), "--quick", "--dask", "local", "--workers", "2"]) == 0
    assert csvs(tmp_path, "windy") == csvs(reference, "windy")


def test_scattered_terrain_flies_the_same_progress_reaches_the_client_reports_stay_here(cluster):
    from flightcheck import FlightConfig, flight_envelope
    from plan_then_fly.dask_executor import connect
    from plan_then_fly.montecarlo import conditions, mc_stage
    from plan_then_fly.pipeline import RunOptions, plan_stage, prepare
    from planner.scenario.sky_tables import WindSpec
    from planner.scenario.load import load_scenario
    from planner.terrain.grid import flat_terrain

    s = np.linspace(0.0, 600.0, 40)
    path, terrain = np.c_[s, 0.3 * s, np.full_like(s, 300.0)], flat_terrain(0.0, 5_000.0, 11)
    config, env = FlightConfig(clearance_margin_m=20.0), flight_envelope("aerosonde", 25.0, 40.0)
    conds = conditions(WindSpec(speed_mps=4.0, turbulence="light", runs=2), 3, 0)
    scenario = prepare(load_scenario(TINY), RunOptions(quick=True))
    pool = connect(cluster.scheduler_address, 2, scatter=True)
    try:
        flown = [pool.submit(mc_stage, "A", i, c, path, terrain, config, env) for i, c in enumerate(conds)]
        planned = pool.submit(plan_stage, scenario, pool.progress)
        wait(flown + [planned], timeout=120)
        assert len(pool.shared) == 1  # the terrain went once for both flights
        here = [mc_stage("A", i, c, path, terrain, config, env) for i, c in enumerate(conds)]
        assert [f.result().metrics for f in flown] == [r.metrics for r in here]
        assert planned.result().plan.labels
        # NSGA-II's own generation count (the hybrid gives it a share of the budget): its last one
        seen, deadline = set(), time.monotonic() + 30
        while not any(m[:2] == ("tiny", "plan") and m[2] == m[3] > 0 for m in seen) or not any(
                m[1] == "local search" for m in seen):
            assert time.monotonic() < deadline, seen
            try:
                seen.add(pool.queue.get(timeout=1.0))
            except queue.Empty:
                pass
        assert pool.submit(os.getpid).result() != os.getpid()  # on a worker
        with pytest.raises(ValueError, match="invalid literal"):  # a job's exception, as raised
            pool.submit(int, "x").result(timeout=60)
    finally:
        pool.shutdown()
    # the report writer of a remote cluster's run: in this process (--out is on this machine)
    pool = connect(cluster.scheduler_address, 2, here=(os.getpid,))
    try:
        assert pool.submit(os.getpid).result() == os.getpid()
    finally:
        pool.shutdown()


def worker_pids(client) -> dict:
    return client.run(os.getpid)


def test_a_worker_killed_mid_job_has_its_job_rerun(reference, cluster, tmp_path, capsys):
    client = distributed.Client(cluster, set_as_default=False)
    try:
        before = worker_pids(client)
        result = {}
        run = threading.Thread(target=lambda: result.setdefault("code", main(
            [str(TINY), "--out", str(tmp_path), "--quick", "--dask", cluster.scheduler_address])))
        run.start()
        deadline = time.monotonic() + 120
        while True:  # the plan job, on one of the workers (not the no-op probes that time a job at connect)
            assert run.is_alive() and time.monotonic() < deadline, "no job started"
            busy = [w for w, keys in client.processing().items() if any(str(k).startswith("run_job") for k in keys)]
            if busy:
                break
            time.sleep(0.05)
        os.kill(before[busy[0]], signal.SIGKILL)
        run.join(300)
        assert result.get("code") == 0
        assert "a Dask worker died" in capsys.readouterr().err
        assert csvs(tmp_path, "tiny") == csvs(reference, "tiny")
        client.wait_for_workers(2, timeout=60)  # the nanny restarted the worker
        assert before[busy[0]] not in worker_pids(client).values()
    finally:
        client.close()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # closed again: nothing listens there


def test_an_unreachable_scheduler_is_one_line_exit_2_nothing_written(tmp_path):
    # a whole process: a half-made Client once printed a traceback from __del__ at exit (10 s late)
    out = tmp_path / "out"
    for address in (f"tcp://127.0.0.1:{free_port()}", "no-port"):
        t0 = time.monotonic()
        done = subprocess.run([sys.executable, "-m", "plan_then_fly.cli", str(TINY), "--out", str(out),
                               "--dask", address], capture_output=True, text=True, timeout=120)
        assert done.returncode == 2 and time.monotonic() - t0 < 60
        assert done.stderr.startswith(f"plan-then-fly: error: --dask: cannot reach a Dask scheduler at {address}")
        assert done.stderr.count("\n") == 1 and done.stdout == "" and not out.exists()


def test_a_scheduler_without_workers_is_one_line_exit_2(tmp_path, capsys):
    with distributed.LocalCluster(n_workers=0, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                  silence_logs=logging.ERROR) as empty:
        code = main([str(TINY), "--out", str(tmp_path / "out"), "--dask", empty.scheduler_address])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and not (tmp_path / "out").exists()
    assert err.startswith(f"plan-then-fly: error: --dask: the scheduler at {empty.scheduler_address} has no "
                          f"worker (start one with: dask worker {empty.scheduler_address})")


def test_without_dask_the_option_is_a_user_error_with_the_install_hint(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    out = tmp_path / "out"
    assert main([str(TINY), "--out", str(out), "--dask", "local"]) == 2
    err = capsys.readouterr().err
    assert err == "plan-then-fly: error: Dask is not installed: pip install 'uav-plan-then-fly[dask]'\n"
    assert not out.exists()


def busy(pid: int) -> bool:
    try:
        return cpu_s(pid) > 2.0
    except OSError:  # gone meanwhile
        return False


def test_ctrl_c_cancels_the_jobs_and_leaves_no_half_report(scenarios, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "plan_then_fly.cli", *scenarios, "--out", str(out),
                             "--dask", "local", "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint)
    deadline = time.monotonic() + 120
    while not any(busy(p) for p in descendants(proc.pid)):  # a worker at work
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.1)
    children = descendants(proc.pid)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert stderr.splitlines()[-1].startswith("plan-then-fly: stopped (exit 130)")
    deadline = time.monotonic() + 10
    while alive(children) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert alive(children) == set()
    assert not (out / "summary.csv").exists()
    # a Ctrl-C while the cluster still starts stops before --out is made (then there is no folder);
    # the flight journals stay, for --resume
    assert not out.exists() or not [p for p in out.iterdir() if p.name.startswith(".")
                                    and p.name not in (".tiny.journal", ".windy.journal")]  # no half report
