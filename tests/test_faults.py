"""Faults: a worker killed mid-job costs only that job's attempt; a job that keeps killing its
worker fails alone; SIGTERM/SIGHUP/SIGKILL of the parent leave no process behind."""

import multiprocessing
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from plan_then_fly.report import interactive
from plan_then_fly.cli import signals
from plan_then_fly.executor import RetryingPool, WorkerDied

TINY = Path(__file__).parent / "scenarios" / "tiny.toml"
SPAWN = multiprocessing.get_context("spawn")


def square_later(x, delay_s):
    time.sleep(delay_s)
    return x * x


def die(_):
    os.kill(os.getpid(), signal.SIGKILL)  # what the OOM killer does


def drive(pool, futures, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while not all(f.done() for f in futures):
        assert time.monotonic() < deadline, "jobs did not finish"
        pool.poll()
        time.sleep(0.05)


def test_a_worker_killed_by_pid_mid_job_costs_only_a_retry():
    pool = RetryingPool(2, SPAWN)
    try:
        futures = [pool.submit(square_later, x, 1.5) for x in range(4)]
        deadline = time.monotonic() + 60
        while not pool.started:  # wait for a job to report its worker
            assert time.monotonic() < deadline
            pool.poll()
            time.sleep(0.05)
        victim_job, victim_pid = next(iter(pool.started.items()))
        os.kill(victim_pid, signal.SIGKILL)
        drive(pool, futures)
        assert [f.result() for f in futures] == [0, 1, 4, 9]
        assert pool.restarts == 1
        assert pool.jobs == {}
    finally:
        pool.shutdown()


def test_a_job_that_always_kills_its_worker_fails_alone_after_one_retry():
    pool = RetryingPool(2, SPAWN, retries=1)
    try:
        futures = [pool.submit(square_later, x, 0.3) for x in range(3)]
        futures.insert(1, pool.submit(die, None))
        drive(pool, futures)
        with pytest.raises(WorkerDied, match="died 2 time"):
            futures[1].result()
        assert [futures[i].result() for i in (0, 2, 3)] == [0, 1, 4]
        assert pool.restarts == 2
    finally:
        pool.shutdown()


# -- the command ---------------------------------------------------------------------------
def descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (Linux /proc)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            children.setdefault(ppid, []).append(int(entry))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


def alive(pids) -> set[int]:
    out = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            out.add(pid)
    return out


def pool_workers(pid: int) -> list[int]:
    """The pool workers of a running plan-then-fly: spawned children other than the manager
    (the first one started) and the resource tracker."""
    spawned = []
    for child in descendants(pid):
        try:
            cmd = Path(f"/proc/{child}/cmdline").read_bytes()
            start = int(Path(f"/proc/{child}/stat").read_text().rsplit(")", 1)[1].split()[19])
        except OSError:
            continue
        if b"spawn_main" in cmd:
            spawned.append((start, child))
    return [c for _, c in sorted(spawned)[1:]]


def start_run(tmp_path, names, generations=400, *extra):
    files = []
    for name in names:
        f = tmp_path / f"{name}.toml"
        text = TINY.read_text().replace('name = "tiny"', f'name = "{name}"')
        f.write_text(text.replace("generations = 10", f"generations = {generations}"))
        files.append(str(f))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "plan_then_fly.cli", *files, "--out", str(out),
                             "--workers", "2", "--plan-only", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint)
    return proc, out


def default_sigint() -> None:
    """In the child before it runs: SIGINT at its default.  A suite started in the background of a
    non-interactive shell (``.ci/run &``) has SIGINT ignored, which every child inherits; Python
    then keeps it ignored and a Ctrl-C test sees the run finish instead of stop."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def busy_worker(proc, cpu_s_min=2.5, timeout_s=120.0) -> int:
    """A pool worker that has used ``cpu_s_min`` of CPU, i.e. is past its imports and planning."""
    deadline = time.monotonic() + timeout_s
    while True:
        assert proc.poll() is None and time.monotonic() < deadline, "no busy worker"
        for pid in pool_workers(proc.pid):
            try:
                if cpu_s(pid) >= cpu_s_min:
                    return pid
            except OSError:
                pass
        time.sleep(0.1)


def test_killing_one_worker_of_the_command_by_pid_the_batch_completes(tmp_path):
    proc, out = start_run(tmp_path, ["one", "two"], 250)
    os.kill(busy_worker(proc), signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "worker process died" in stderr
    summary = pd.read_csv(out / "summary.csv", keep_default_na=False)
    assert list(summary["status"]) == ["ok", "ok"]
    assert sorted(p.name for p in out.iterdir()) == sorted(["index.html", "one", "summary.csv", "two",
                                                            interactive.plotly_js_name()])


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129),
                                       (signal.SIGINT, 130)])
def test_a_signal_to_the_parent_stops_every_child_promptly(tmp_path, sig, code):
    proc, out = start_run(tmp_path, ["one", "two"])
    busy_worker(proc, 1.0)
    children = descendants(proc.pid)
    t0 = time.monotonic()
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=30)
    assert time.monotonic() - t0 < 10
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and stderr.count("\n") == 1
    time.sleep(0.5)
    assert alive(children) == set()
    assert not (out / "summary.csv").exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no half report left


def test_sigkill_of_the_parent_leaves_no_orphan(tmp_path, capsys):
    from plan_then_fly.cli import main

    proc, out = start_run(tmp_path, ["one", "two"])
    busy_worker(proc, 1.0)
    # meanwhile a second run into the same --out is refused (instead of racing the first)
    assert main([str(TINY), "--out", str(out), "--plan-only", "--workers", "1"]) == 2
    assert "in use by another plan-then-fly run" in capsys.readouterr().err
    assert not (out / "tiny").exists()
    children = descendants(proc.pid)
    proc.kill()
    proc.communicate(timeout=30)
    deadline = time.monotonic() + 10
    while alive(children) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert alive(children) == set()


def test_a_closed_stdout_ends_quietly_with_exit_0(tmp_path):
    # plan-then-fly ... | head -1: the reader leaves after the first line
    proc = subprocess.Popen([sys.executable, "-m", "plan_then_fly.cli", str(TINY), "--out",
                             str(tmp_path / "out"), "--quick", "--plan-only", "--workers", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = proc.stdout.readline()
    proc.stdout.close()
    stderr = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == 0, stderr
    assert first.startswith(b"tiny: ok") and stderr == ""
    assert (tmp_path / "out" / "summary.csv").is_file()  # the run still finished its work


def test_a_job_submitted_after_the_pool_broke_is_sent_to_the_new_pool():
    pool = RetryingPool(1, SPAWN)
    try:
        victim = pool.submit(die, None)
        deadline = time.monotonic() + 60
        while not pool.broken:  # the worker died; nobody has polled yet
            assert time.monotonic() < deadline
            time.sleep(0.05)
        late = pool.submit(square_later, 7, 0.0)  # e.g. the next stage of a finished scenario
        drive(pool, [victim, late])
        assert late.result() == 49
        with pytest.raises(WorkerDied):
            victim.result()
    finally:
        pool.shutdown()


def plan_or_die(scenario, progress=None):
    """plan_stage, except that planning "doomed" kills its worker (as the OOM killer would)."""
    from plan_then_fly.pipeline import plan_stage

    if scenario.name == "doomed":
        os.kill(os.getpid(), signal.SIGKILL)
    return plan_stage(scenario, progress)


def test_a_scenario_that_keeps_killing_its_worker_is_the_only_error(tmp_path, monkeypatch, capsys):
    from plan_then_fly.cli import main, run

    files = []
    for name in ("doomed", "fine"):
        f = tmp_path / f"{name}.toml"
        f.write_text(TINY.read_text().replace('name = "tiny"', f'name = "{name}"'))
        files.append(str(f))
    monkeypatch.setattr(run, "plan_stage", plan_or_die)  # pickled by name: workers import it too
    out = tmp_path / "out"
    assert main(files + ["--out", str(out), "--workers", "2", "--plan-only", "--quick"]) == 1
    summary = pd.read_csv(out / "summary.csv", keep_default_na=False)
    assert list(summary["status"]) == ["error", "ok"]
    assert "WorkerDied" in summary["error"][0] and "died 2 time(s)" in summary["error"][0]
    assert (out / "fine" / "run.json").is_file() and not (out / "doomed").exists()
    assert capsys.readouterr().err.count("a worker process died") == 2


# -- a signal in the first second: the heavy imports -------------------------------------------
STOP_LINE = ("plan-then-fly: stopped (exit {}); finished scenario folders are complete, summary.csv not updated; "
             "the same command with --resume continues it")


def test_importing_the_command_loads_nothing_heavy():
    # main() installs its signal handlers first and only then imports these (~1.3 s); imported with
    # the module, a Ctrl-C in that second would end in a traceback from an import
    code = ("import sys, plan_then_fly.cli; print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('numpy', 'pandas', 'numba', 'scipy', 'pymoo', 'jsbsim', 'tqdm', 'planner', 'flightcheck') "
            "or m in ('argparse', 'multiprocessing', 'plan_then_fly.pipeline')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def console_script() -> str:
    """The installed ``plan-then-fly`` script of this interpreter (not a pyenv/venv shim)."""
    script = Path(sys.executable).parent / "plan-then-fly"
    if not script.is_file():
        pytest.skip(f"no plan-then-fly script next to {sys.executable}")
    return str(script)


@pytest.mark.parametrize("sig, code, delay_s", [(signal.SIGINT, 130, 0.05), (signal.SIGINT, 130, 0.2),
                                                (signal.SIGINT, 130, 0.5), (signal.SIGTERM, 143, 0.2)])
def test_a_signal_during_the_start_up_is_the_stop_line_without_a_traceback(tmp_path, sig, code, delay_s):
    # The delay counts from the end of the interpreter's own start-up (site, .pth files: not ours,
    # and a KeyboardInterrupt there is Python's traceback), marked by its import-time log of "site";
    # from there the console script reaches main() in a few ms, then come the heavy imports.
    env = dict(os.environ, PYTHONPROFILEIMPORTTIME="1")
    out = tmp_path / "out"
    proc = subprocess.Popen([console_script(), str(TINY), "--out", str(out), "--quick", "--plan-only",
                             "--workers", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, env=env, preexec_fn=default_sigint)
    lines, started = [], threading.Event()

    def read():
        for line in proc.stderr:
            lines.append(line)
            if line.rstrip().endswith("| site"):
                started.set()
        started.set()  # the process ended (or closed stderr) first

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    assert started.wait(60), "no start-up"
    time.sleep(delay_s)
    if proc.poll() is None:
        proc.send_signal(sig)
    proc.wait(timeout=120)
    reader.join(10)
    messages = [line for line in lines if not line.startswith("import time:")]
    assert "Traceback" not in "".join(messages), "".join(messages)
    if proc.returncode == 0:  # finished before the signal came: fine
        assert (out / "summary.csv").is_file()
        return
    assert proc.returncode == code, "".join(messages)
    assert messages == [STOP_LINE.format(code) + "\n"]
    assert not (out / "summary.csv").exists()


@pytest.mark.parametrize("sig, raised", [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, signals.Stopped)])
def test_a_signal_during_the_heavy_imports_is_held_until_they_are_done(sig, raised):
    # a KeyboardInterrupt inside numpy's C-extension import came out as numpy's ImportError with a
    # traceback (CI, SIGINT 0.05 s into the start-up): the imports finish, then the signal acts
    done = []

    def imports():
        os.kill(os.getpid(), sig)
        time.sleep(0.05)             # the handler runs here: it must not raise into this code
        done.append(True)
        return "imported"

    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(raised):
        signals.deferred_signals(imports)
    assert done == [True] and signal.getsignal(signal.SIGINT) is before
