"""The flight journal: every finished flight of a scenario on disk as it arrives, for ``--resume``.

``<out>/.<name>.journal`` is append-only: a header record with the scenario's
:func:`fingerprint`, then one record per finished flight (calm or Monte Carlo), keyed by
:func:`job_key` (kind, candidate label, run, digest of the waypoints flown).  A record is a
length and a CRC-32 followed by the pickled ``(key, result)``; each is flushed to the operating
system when it is written (a killed process loses none) and fsynced at most every
:data:`FSYNC_PERIOD_S` and at the end (a machine that loses power loses at most that much).  A
record torn by a kill mid-write fails its length or CRC and is dropped, with everything after it.

With ``--resume`` a journal whose fingerprint matches is read back and its flights are not flown
again; one written for another scenario, seed, option, package version or package source
(:func:`source_digest`: an edited editable install) is refused (:class:`JournalError`).  Without ``--resume`` a journal is started afresh (temp file + rename).
The batch removes a scenario's journal once the whole run has written its report.  Records are
pickles: resume only from an output folder you trust, as with any file you run.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import os
import pickle
import struct
import tempfile
import time
import zlib
from pathlib import Path

import numpy as np

MAGIC = b"plan-then-fly journal 1\n"
FRAME = struct.Struct("<II")   # payload length, CRC-32 of the payload
#: Longest time a written record waits for its fsync (the next record or the end syncs it).
FSYNC_PERIOD_S = 1.0


class JournalError(Exception):
    """``--resume`` cannot use a journal (a user error: one line, exit 2)."""


def journal_path(out_dir: Path, name: str) -> Path:
    return Path(out_dir) / f".{name}.journal"


def fingerprint(scenario, options, extra: tuple = ()) -> str:
    """SHA-256 of everything a scenario's flights depend on: the scenario as it runs (every field,
    the terrain heights included; file locations are not, their content is), ``options`` and
    ``extra`` (package versions, mission files' bytes)."""
    h = hashlib.sha256()
    _digest(h, (scenario, options, extra))
    return h.hexdigest()


#: The packages whose files a flight's result depends on (code, and the aircraft models' data:
#: the repo's top-level aircraft/ is installed as ``flightcheck.aircraft``, pyproject's package-dir).
SOURCE_PACKAGES = ("planner", "flightcheck", "flightcheck.aircraft", "plan_then_fly")


def source_digest(packages=SOURCE_PACKAGES) -> str:
    """SHA-256 of every file of the installed ``packages`` (relative path and bytes; compiled
    caches left out).  In an editable install the version number stays the same while the code
    changes: this makes a journal written before an edit of the code or of an aircraft model
    refused by ``--resume`` (the flights it holds may differ from what the code now flies)."""
    import importlib.util

    h = hashlib.sha256()
    for name in packages:
        spec = importlib.util.find_spec(name)
        if spec is None:                # not installed: say so in the digest rather than fail
            h.update(f"{name}\0missing\0".encode())
            continue
        for root in sorted(spec.submodule_search_locations or ()):
            base = Path(root)
            for path in sorted(p for p in base.rglob("*") if p.is_file() and "__pycache__" not in p.parts
                               and p.suffix not in (".pyc", ".nbi", ".nbc")):
                h.update(f"{name}/{path.relative_to(base).as_posix()}\0{path.stat().st_size}\0".encode())
                h.update(path.read_bytes())
    return h.hexdigest()


def _digest(h, obj) -> None:
    """Feed ``obj`` to ``h`` canonically: the same value gives the same bytes in any process
    (sets and dicts sorted, no ``id``-dependent reprs of the types a scenario holds)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        h.update(f"<{type(obj).__qualname__}".encode())
        for f in dataclasses.fields(obj):
            if f.name != "source":   # where the scenario file lies, not what it says
                h.update(f.name.encode())
                _digest(h, getattr(obj, f.name))
        h.update(b">")
    elif isinstance(obj, np.ndarray):
        h.update(f"a{obj.dtype.str}{obj.shape}".encode())
        h.update(np.ascontiguousarray(obj).tobytes())
    elif isinstance(obj, (list, tuple)):
        h.update(f"[{len(obj)}".encode())
        for x in obj:
            _digest(h, x)
    elif isinstance(obj, (set, frozenset, dict)):
        items = sorted(_sub(x) for x in (obj.items() if isinstance(obj, dict) else obj))
        h.update(f"{{{len(items)}".encode() + b"".join(items))
    elif isinstance(obj, float):
        h.update(f"f{obj.hex()}".encode())
    elif isinstance(obj, (bool, int, str, bytes, type(None), np.generic, enum.Enum)):
        h.update(f"{type(obj).__name__}:{obj!r}".encode())
    elif isinstance(obj, Path):
        h.update(b"path")
    elif hasattr(obj, "__dict__"):
        _digest(h, (type(obj).__qualname__, dict(vars(obj))))
    else:
        h.update(repr(obj).encode())


def _sub(obj) -> bytes:
    h = hashlib.sha256()
    _digest(h, obj)
    return h.digest()


def job_key(kind: str, label: str, run: int, legs_xyz_m) -> tuple:
    """A flight's key: ``kind`` "fly" (calm, ``run`` -1) or "mc", its candidate and run, and a
    digest of the waypoints it flies (a re-plan that came out otherwise flies again)."""
    legs = np.ascontiguousarray(legs_xyz_m, dtype=float)
    return kind, str(label), int(run), hashlib.sha256(legs.tobytes()).hexdigest()[:32]


def read(path: Path) -> tuple[str | None, dict, int]:
    """``(fingerprint, {key: result}, end)`` of a journal: ``end`` is the byte after its last
    whole record (a torn tail is ignored); ``(None, {}, 0)`` for a file that is not one."""
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        return None, {}, 0
    if not data.startswith(MAGIC):
        return None, {}, 0
    pos, records = len(MAGIC), []
    while pos + FRAME.size <= len(data):
        size, crc = FRAME.unpack_from(data, pos)
        payload = data[pos + FRAME.size:pos + FRAME.size + size]
        if len(payload) < size or zlib.crc32(payload) != crc:
            break
        try:
            records.append(pickle.loads(payload))
        except Exception:  # noqa: BLE001 - a record this version cannot read ends the journal
            break
        pos += FRAME.size + size
    if not records or not isinstance(records[0], dict) or "fingerprint" not in records[0]:
        return None, {}, 0
    return records[0]["fingerprint"], dict(records[1:]), pos


def header(path: Path) -> str | None:
    """The fingerprint in a journal's header (None: not a journal)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(MAGIC) + FRAME.size)
            if head[:len(MAGIC)] != MAGIC or len(head) < len(MAGIC) + FRAME.size:
                return None
            size, crc = FRAME.unpack_from(head, len(MAGIC))
            payload = fh.read(size)
        record = pickle.loads(payload) if len(payload) == size and zlib.crc32(payload) == crc else None
    except Exception:  # noqa: BLE001 - unreadable, truncated or not ours: not a journal
        return None
    return record.get("fingerprint") if isinstance(record, dict) else None


def open_all(out_dir: Path, fingerprints: dict, resume: bool) -> dict:
    """``{name: Journal}`` for every scenario of a run (``fingerprints``: name -> fingerprint).
    With ``resume`` every existing journal is checked before any is opened, so a refusal
    (:class:`JournalError`) changes nothing."""
    paths = {name: journal_path(out_dir, name) for name in fingerprints}
    for name, path in paths.items():
        if resume and path.exists():
            found = header(path)
            if found != fingerprints[name]:
                what = "is not a journal" if found is None else "was written for other settings"
                raise JournalError(f"--resume: {path} {what} (the scenario, its terrain, --seed, --quick, "
                                   "a mission file or a package version differs); run without --resume "
                                   "to start afresh")
    journals = {}
    try:
        for name, path in paths.items():
            journals[name] = Journal.start(path, name, fingerprints[name], resume)
    except BaseException:
        for journal in journals.values():
            journal.close()
        raise
    return journals


def _frame(obj) -> bytes:
    payload = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    return FRAME.pack(len(payload), zlib.crc32(payload)) + payload


class Journal:
    """One scenario's journal, open for appending.  :meth:`start` opens it; ``reused`` holds the
    flights read back (``{key: result}``), :meth:`add` appends one."""

    def __init__(self, path: Path, reused: dict, clock=time.monotonic):
        self.path, self.reused, self.clock = Path(path), reused, clock
        self.fh = open(self.path, "ab")
        self.synced_at, self.dirty = clock(), False

    @classmethod
    def start(cls, path: Path, name: str, fp: str, resume: bool) -> "Journal":
        """A fresh journal for fingerprint ``fp``, or with ``resume`` the existing one's flights
        (it must match ``fp``; a missing one starts afresh).  Raises :class:`JournalError`."""
        path = Path(path)
        if resume and path.exists():
            found, records, end = read(path)
            if found != fp:
                raise JournalError(f"--resume: {path} was written for other settings; run without --resume "
                                   "to start afresh")
            with open(path, "r+b") as fh:   # drop a torn tail before appending after it
                fh.truncate(end)
            return cls(path, records)
        # as short as the report's own temporary names (plan_then_fly.outdir.name_problem)
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.j", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(MAGIC + _frame({"fingerprint": fp, "scenario": name}))
                fh.flush()
                os.fsync(fh.fileno())
            os.chmod(tmp, 0o644)   # as the report's files (mkstemp makes it 0600)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return cls(path, {})

    def add(self, key: tuple, result) -> None:
        """Append one finished flight: written through at once, fsynced at most every
        :data:`FSYNC_PERIOD_S`."""
        self.fh.write(_frame((key, result)))
        self.fh.flush()
        self.dirty = True
        if self.clock() - self.synced_at >= FSYNC_PERIOD_S:
            self.sync()

    def sync(self) -> None:
        if self.dirty and not self.fh.closed:
            os.fsync(self.fh.fileno())
            self.dirty = False
        self.synced_at = self.clock()

    def close(self) -> None:
        if not self.fh.closed:
            self.sync()
            self.fh.close()

    def remove(self) -> None:
        self.close()
        self.path.unlink(missing_ok=True)
