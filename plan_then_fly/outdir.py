"""The ``--out`` folder: which of its entries are ours, which names can be created, one run at a time.

The tool replaces a ``<out>/<name>`` folder only when it is a report this tool wrote (its
``run.json`` carries the tool signature), deletes only temporary folders whose names it made
(matched exactly, never by a glob over user text), and holds an exclusive ``flock`` on the
``--out`` folder for the whole run, so that a second run into the same folder is refused instead
of deleting the first one's temporary folders.  The lock is released by the kernel when the
process ends, however it ends, so a killed run never blocks the next one.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import re
import unicodedata
from pathlib import Path

#: The tool signature in every report's ``run.json`` (``"tool"``; older reports: their
#: ``versions`` table names the distribution).
TOOL = "uav-plan-then-fly"
#: Files the run itself writes into ``--out``: no scenario may be called like them.
RUN_FILES = ("summary.csv", "index.html")
#: ``<out>/.<name><TMP|OLD><random>``: a report being written / an old one being replaced.
TMP, OLD = ".tmp-", ".old-"
#: tempfile.mkdtemp's random part: 8 characters of this alphabet.
_RANDOM = re.compile(r"[a-z0-9_]{8}")
#: Longest file name on the common Linux/macOS file systems, in bytes.
NAME_MAX_BYTES = 255


class OutDirError(Exception):
    """``--out`` or a report name cannot be used (a user error: one line, exit 2)."""


def name_problem(name: str) -> str | None:
    """Why ``name`` cannot be a report folder name (None: it can).  Checks what the scenario
    loader does not know about: the run's own files, characters a terminal or file system
    mangles, and the length in bytes of the longest temporary name made from it."""
    if name in RUN_FILES:
        return f"{name!r} is the name of a file the run writes into --out"
    bad = [c for c in name if unicodedata.category(c) in ("Cc", "Cf", "Cs", "Zl", "Zp")]
    if bad:
        return f"{name!r} contains a control, format or bidirectional character ({ascii(bad[0])})"
    try:
        size = len(f".{name}{TMP}xxxxxxxx".encode("utf-8"))
    except UnicodeEncodeError:
        return f"{name!r} cannot be encoded as UTF-8"
    if size > NAME_MAX_BYTES:
        return (f"{name!r} is too long: its temporary folder name has {size} bytes, "
                f"the limit is {NAME_MAX_BYTES}")
    return None


def is_report(folder: Path, name: str) -> bool:
    """True when ``folder`` (not a symlink) holds a ``run.json`` this tool wrote for ``name``."""
    folder = Path(folder)
    if folder.is_symlink() or not folder.is_dir():
        return False
    try:
        meta = json.loads((folder / "run.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    if not isinstance(meta, dict) or meta.get("scenario") != name:
        return False
    versions = meta.get("versions")
    return meta.get("tool") == TOOL or (isinstance(versions, dict) and TOOL in versions)


def target_problem(out_dir: Path, name: str) -> str | None:
    """Why ``<out>/<name>`` may not be (re)placed by this run's report (None: it may)."""
    target = Path(out_dir) / name
    if not os.path.lexists(target) or is_report(target, name):
        return None
    return (f"{target} exists and is not a plan-then-fly report; "
            "move it away or choose another --out")


def out_problem(out_dir: Path) -> str | None:
    """Why ``--out`` cannot be written (None: it can), found without writing anything: it
    or its nearest existing ancestor must be a searchable, writable folder."""
    probe = Path(out_dir)  # (an empty --out is refused by the argument parser: Path("") is ".")
    while not os.path.lexists(probe):
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.is_symlink() and not probe.exists():
        return f"{probe} is a dangling symbolic link"
    if not probe.is_dir():
        return f"{probe} exists and is not a folder"
    if not os.access(probe, os.W_OK | os.X_OK):
        return f"{probe} is not writable"
    return None


def temp_names(out_dir: Path, name: str) -> list[Path]:
    """The temporary folders of ``name`` in ``out_dir``: exactly ``.<name>.tmp-XXXXXXXX`` or
    ``.<name>.old-XXXXXXXX`` (another scenario's ``.<name>.tmp-x.tmp-XXXXXXXX`` never matches)."""
    found = []
    try:
        entries = os.listdir(out_dir)
    except FileNotFoundError:
        return found
    for entry in entries:
        for mark in (TMP, OLD):
            head = f".{name}{mark}"
            if entry.startswith(head) and _RANDOM.fullmatch(entry[len(head):]):
                found.append(Path(out_dir) / entry)
    return sorted(found)


class RunLock:
    """An exclusive ``flock`` on the ``--out`` folder for one run (``with RunLock(out):``).

    Raises :class:`OutDirError` when another live process holds it."""

    def __init__(self, out_dir: Path):
        self.out_dir, self.fd = Path(out_dir), None

    def __enter__(self) -> "RunLock":
        if self.fd is not None:  # already acquired
            return self
        fd = os.open(self.out_dir, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise OutDirError(f"--out: {self.out_dir} is in use by another plan-then-fly "
                                  "run; wait for it or choose another --out") from None
            raise
        self.fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the last descriptor releases the lock
            self.fd = None
