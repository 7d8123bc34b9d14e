"""The --out folder: only our own reports are replaced, names that cannot be created are refused,
one run at a time per folder; every refusal is one line, exit 2, before anything runs."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from plan_then_fly import outdir
from plan_then_fly.cli import main

TINY = Path(__file__).parent / "scenarios" / "tiny.toml"


def renamed(tmp_path: Path, name: str, file: str = "s.toml") -> Path:
    path = tmp_path / file
    path.write_text(TINY.read_text().replace('name = "tiny"', f"name = {json.dumps(name)}"))
    return path


def tree(root: Path) -> dict:
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
            for p in sorted(root.rglob("*"))}


def one_line_exit_2(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("plan-then-fly: error: ") and "Traceback" not in err
    return err


@pytest.mark.parametrize("content", ["folder", "file", "symlink", "foreign-run.json"])
def test_a_user_entry_of_the_scenario_name_is_refused_untouched(tmp_path, capsys, content):
    out = tmp_path / "out"
    out.mkdir()
    target = out / "tiny"
    if content == "folder":
        target.mkdir()
        (target / "chapter1.tex").write_text("my thesis")
    elif content == "file":
        target.write_text("my notes")
    elif content == "symlink":
        (tmp_path / "elsewhere").mkdir()
        target.symlink_to(tmp_path / "elsewhere")
    else:  # a run.json, but not ours
        target.mkdir()
        (target / "run.json").write_text(json.dumps({"scenario": "tiny", "versions": {}}))
    before = tree(tmp_path)
    err = one_line_exit_2(capsys, [str(TINY), "--out", str(out), "--plan-only", "--workers", "1"])
    assert "is not a plan-then-fly report" in err and str(TINY) in err
    assert tree(tmp_path) == before


def test_our_report_is_recognised_by_its_signature(tmp_path):
    folder = tmp_path / "tiny"
    folder.mkdir()
    assert not outdir.is_report(folder, "tiny")
    (folder / "run.json").write_text(json.dumps({"tool": outdir.TOOL, "scenario": "tiny"}))
    assert outdir.is_report(folder, "tiny") and not outdir.is_report(folder, "other")
    # reports written before the "tool" key: the versions table names the distribution
    (folder / "run.json").write_text(json.dumps({"scenario": "tiny", "versions": {outdir.TOOL: "0.1"}}))
    assert outdir.is_report(folder, "tiny")
    (folder / "run.json").write_text("[1, 2")
    assert not outdir.is_report(folder, "tiny")


@pytest.mark.parametrize("name, words", [
    ("summary.csv", "file the run writes"),
    ("index.html", "file the run writes"),
    ("a\x00b", "control"),
    ("line\nbreak", "control"),
    ("tab\there", "control"),
    ("evil\u202egnp.exe", "bidirectional"),
    ("x" * 250, "too long"),
    ("\u00e9" * 125, "too long"),  # 125 characters, 250 bytes
])
def test_names_that_cannot_be_created_are_refused(tmp_path, capsys, name, words):
    bad = renamed(tmp_path, name)
    err = one_line_exit_2(capsys, [str(bad), "--out", str(tmp_path / "r"), "--plan-only"])
    assert words in err and "name:" in err
    assert not (tmp_path / "r").exists()


def test_name_length_is_measured_in_bytes_with_the_temporary_prefix():
    limit = outdir.NAME_MAX_BYTES - len(".") - len(outdir.TMP) - 8
    assert outdir.name_problem("x" * limit) is None
    assert "too long" in outdir.name_problem("x" * (limit + 1))
    assert outdir.name_problem("site[1]") is None and outdir.name_problem("caf\u00e9") is None


@pytest.mark.parametrize("make, words", [
    (lambda t: "", "must not be empty"),
    (lambda t: (t / "afile").write_text("") or str(t / "afile" / "sub"), "is not a folder"),
    (lambda t: (t / "dangling").symlink_to(t / "nowhere") or str(t / "dangling" / "x"), "dangling"),
    (lambda t: "/proc/1/no-such-folder", "not writable"),
    # writable by permission bits for root, refused by the kernel at mkdir (still before planning)
    (lambda t: "/proc/no-such-folder", ("not writable", "cannot create")),
])
def test_unusable_out_is_refused_before_planning(tmp_path, capsys, make, words):
    argv = [str(TINY), "--out", make(tmp_path), "--plan-only"]
    before = tree(tmp_path)
    err = one_line_exit_2(capsys, argv)
    assert any(w in err for w in ((words,) if isinstance(words, str) else words))
    assert tree(tmp_path) == before


@pytest.mark.parametrize("workers", ["0", "257", "100000000000000000000"])
def test_workers_out_of_range(tmp_path, capsys, workers):
    err = one_line_exit_2(capsys, [str(TINY), "--out", str(tmp_path / "r"), "--workers", workers])
    assert "--workers: must be in [1, 256]" in err and not (tmp_path / "r").exists()


def test_a_second_run_into_a_locked_out_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    # another process holds the lock (flock is per open file, so a child is the honest test)
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\n"
                               "from plan_then_fly.outdir import RunLock\n"
                               f"with RunLock({str(out)!r}):\n"
                               "    print('locked', flush=True); time.sleep(60)"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        err = one_line_exit_2(capsys, [str(TINY), "--out", str(out), "--plan-only", "--workers", "1"])
        assert "in use by another plan-then-fly run" in err
        assert list(out.iterdir()) == []
    finally:
        holder.kill()
        holder.wait()
    with outdir.RunLock(out):  # released by the kernel when its holder died
        pass


def test_temp_names_match_exactly(tmp_path):
    for entry in (".a.tmp-abcd1234", ".a.old-0000zzzz", ".a.tmp-x.tmp-abcd1234", ".a.tmp-abcd123",
                  ".a[1].tmp-abcd1234", ".ab.tmp-abcd1234", "a.tmp-abcd1234"):
        (tmp_path / entry).mkdir()
    assert [p.name for p in outdir.temp_names(tmp_path, "a")] == [".a.old-0000zzzz", ".a.tmp-abcd1234"]
    assert [p.name for p in outdir.temp_names(tmp_path, "a[1]")] == [".a[1].tmp-abcd1234"]
