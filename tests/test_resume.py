"""The flight journal and ``--resume``: a run stopped after k flights and resumed writes the same
CSVs, byte for byte, as an uninterrupted run, flying only the flights it had not finished; a
journal written for other settings is refused (one line, exit 2, untouched); a torn last record
is dropped; the fingerprint is the same in another process (other hash seed) and changes with
what the flights depend on."""

import os
import subprocess
import sys
from functools import partial
from pathlib import Path

import numpy as np
import pytest

from plan_then_fly import journal, montecarlo
from plan_then_fly.cli import main, run
from plan_then_fly.journal import FRAME, Journal, JournalError, job_key, journal_path, open_all, read

TINY = Path(__file__).parent / "scenarios" / "tiny.toml"
# 2 candidates: 2 calm flights and 4 Monte Carlo runs
WIND = '\n[wind]\nspeed_mps = [2.0, 5.0]\nfrom_deg = "any"\nturbulence = "light"\nruns = 2\n'


def csvs(folder: Path) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*.csv"))}


@pytest.fixture(scope="module")
def windy(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("resume") / "windy.toml"
    text = TINY.read_text().replace('name = "tiny"', 'name = "windy"').replace("n_clusters = 4", "n_clusters = 2")
    assert "n_clusters = 2" in text
    path.write_text(text + WIND)
    return path


class Flights:
    """Monte Carlo stand-in around the real flight: counts what is flown, and raises
    KeyboardInterrupt (as Ctrl-C would) instead of the flight after ``stop_after`` flights."""

    def __init__(self, stop_after=None):
        self.flown, self.stop_after = [], stop_after

    def __call__(self, label, run, *args):
        if self.stop_after is not None and len(self.flown) == self.stop_after:
            raise KeyboardInterrupt
        self.flown.append((label, run))
        return montecarlo.mc_stage(label, run, *args)


def _measured_once_and_no_figures(monkeypatch) -> None:
    """The three runs below share one measurement of the aircraft (deterministic: the same numbers
    each time, so the same fingerprint) and write no figures (only the CSVs are compared)."""
    from plan_then_fly.cli import scenarios
    from plan_then_fly.report import plots

    memo = {}

    def once(function, key):
        return lambda s, *rest: memo.setdefault((function.__name__, key(s)), function(s, *rest))

    monkeypatch.setattr(scenarios, "envelope", once(scenarios.envelope, scenarios.envelope_key))
    monkeypatch.setattr(scenarios, "power_model", once(scenarios.power_model, scenarios.power_model_key))
    monkeypatch.setattr(plots, "write_plots", lambda *args, **kwargs: [])


def test_a_stopped_run_resumed_writes_the_uninterrupted_csvs(windy, tmp_path, monkeypatch, capsys):
    reference, out = tmp_path / "reference", tmp_path / "out"
    _measured_once_and_no_figures(monkeypatch)
    assert main([str(windy), "--out", str(reference), "--quick", "--workers", "1"]) == 0
    assert not [p for p in reference.iterdir() if p.name.startswith(".")]   # journal removed
    first = Flights(stop_after=3)
    monkeypatch.setattr(run, "Stages", partial(run.Stages, mc=first))
    assert main([str(windy), "--out", str(out), "--quick", "--workers", "1"]) == 130
    path = journal_path(out, "windy")
    _, records, _ = read(path)
    kept = {(k[1], k[2]) for k in records if k[0] == "mc"}   # the third may still have been unread
    assert sum(k[0] == "fly" for k in records) == 2 and 1 <= len(kept) <= 3 and kept <= set(first.flown)
    assert not (out / "windy").exists()
    capsys.readouterr()

    # another seed: refused before anything runs, the journal as it was
    before = path.read_bytes()
    assert main([str(windy), "--out", str(out), "--quick", "--workers", "1", "--resume", "--seed", "8"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--resume: {path} was written for other settings" in err
    assert path.read_bytes() == before

    second = Flights()
    monkeypatch.setattr(run, "Stages", partial(run.Stages, mc=second))
    assert main([str(windy), "--out", str(out), "--quick", "--workers", "1", "--resume"]) == 0
    assert f"windy: {2 + len(kept)} finished flight(s) read back" in capsys.readouterr().err
    assert len(second.flown) == 4 - len(kept) and not set(second.flown) & kept   # only the rest flown
    assert csvs(out / "windy") == csvs(reference / "windy") and len(csvs(reference / "windy")) >= 8
    assert not path.exists()


def test_a_torn_last_record_is_dropped_and_appending_goes_on_after_the_good_ones(tmp_path):
    path = tmp_path / ".s.journal"
    j = Journal.start(path, "s", "print", resume=False)
    keys = [job_key("mc", "A", r, np.zeros((3, 3))) for r in range(3)]
    for r, key in enumerate(keys[:2]):
        j.add(key, {"run": r, "track": np.arange(5.0) * r})
    j.close()
    whole = path.read_bytes()
    path.write_bytes(whole + FRAME.pack(1000, 0) + b"half a record")   # killed mid-write
    fp, records, end = read(path)
    assert fp == "print" and list(records) == keys[:2] and end == len(whole)
    np.testing.assert_array_equal(records[keys[1]]["track"], np.arange(5.0))
    j = Journal.start(path, "s", "print", resume=True)
    assert list(j.reused) == keys[:2]
    j.add(keys[2], {"run": 2})
    j.close()
    assert list(read(path)[1]) == keys and path.stat().st_size > len(whole)
    assert job_key("mc", "A", 0, np.ones((3, 3))) != keys[0]   # other waypoints, another flight


def test_without_resume_a_journal_is_started_afresh_and_a_foreign_file_is_refused(tmp_path):
    path = journal_path(tmp_path, "s")
    path.write_bytes(b"not a journal")
    with pytest.raises(JournalError, match="is not a journal"):
        open_all(tmp_path, {"s": "print"}, resume=True)
    assert path.read_bytes() == b"not a journal"
    open_all(tmp_path, {"s": "print"}, resume=False)["s"].close()
    assert read(path) == ("print", {}, path.stat().st_size)
    # a missing journal with --resume: a fresh one (nothing was flown yet)
    assert open_all(tmp_path, {"t": "x"}, resume=True)["t"].reused == {}


FINGERPRINT = ("import sys; from planner.scenario.load import load_scenario; from plan_then_fly.journal import "
               "fingerprint; from plan_then_fly.options import RunOptions; "
               "print(fingerprint(load_scenario(sys.argv[1]), RunOptions(quick=True), ({'b', 'a', 'c'},)))")


def test_the_fingerprint_is_the_same_in_another_process_and_follows_what_is_flown(windy):
    from planner.scenario.load import load_scenario
    from plan_then_fly.options import RunOptions

    env = dict(os.environ, PYTHONHASHSEED="123")   # set order differs between hash seeds
    other = subprocess.run([sys.executable, "-c", FINGERPRINT, str(windy)], capture_output=True, text=True,
                           env=env, check=True).stdout.strip()
    s, quick = load_scenario(windy), RunOptions(quick=True)
    assert journal.fingerprint(s, quick, ({"c", "b", "a"},)) == other
    assert journal.fingerprint(s.with_optimizer(seed=8), quick, ({"a", "b", "c"},)) != other
    assert journal.fingerprint(s, RunOptions(), ({"a", "b", "c"},)) != other


def test_the_source_digest_follows_an_edit_of_the_code_not_its_compiled_caches(tmp_path, monkeypatch):
    # an editable install keeps its version number while its files change: the journal's
    # fingerprint holds the packages' files (plan_then_fly.journal.source_digest)
    import importlib

    package = tmp_path / "probe_pkg"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("X = 1\n")
    (package / "sub" / "model.xml").write_text("<model/>\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    before = journal.source_digest(("probe_pkg",))
    (package / "__pycache__").mkdir()
    (package / "__pycache__" / "x.cpython-311.pyc").write_bytes(b"compiled")
    (package / "kernels.nbi").write_bytes(b"numba cache")
    assert journal.source_digest(("probe_pkg",)) == before
    (package / "sub" / "model.xml").write_text("<model mass='2'/>\n")
    edited = journal.source_digest(("probe_pkg",))
    assert edited != before
    (package / "sub" / "model.xml").write_text("<model/>\n")
    assert journal.source_digest(("probe_pkg",)) == before
    assert journal.source_digest() == journal.source_digest() and journal.SOURCE_PACKAGES[0] == "planner"


def test_the_source_digest_holds_the_aircraft_models_from_any_folder(tmp_path):
    # Installed, the repo's aircraft/ is the package flightcheck.aircraft: there is no top-level
    # "aircraft" outside the repo's folder, and the digest (every run that flies) must still work
    # there and follow an aircraft file.
    import subprocess
    import sys

    code = ("import importlib.util, pathlib; from plan_then_fly import journal; "
            "d = journal.source_digest(); "
            "root = pathlib.Path(importlib.util.find_spec('flightcheck.aircraft').submodule_search_locations[0]); "
            "print(d, (root / 'aerosonde' / 'aerosonde.xml').is_file())")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    digest, found = out.stdout.split()
    assert len(digest) == 64 and found == "True"
    assert "flightcheck.aircraft" in journal.SOURCE_PACKAGES
