"""The DEM loaders' boundary: every way a height file can be wrong becomes one TerrainError.

Checks run in the cheapest order: the file's size and container (magic bytes) before anything is
parsed, the declared shape against the node cap before the data is read, then dtype, rank,
finiteness and the spacing values.  Whatever the parsing libraries still raise is caught by
category (:func:`reading`), so a malformed file never ends in a traceback.
"""

from __future__ import annotations

import contextlib
import os
import tokenize
import zipfile
from pathlib import Path

import numpy as np

from planner.terrain.grid import TerrainError

#: Largest DEM file read at all: a 16-million-node float64 grid is 128 MB, its ESRI ASCII text
#: about twice that; anything bigger is refused before parsing (a 200 MB file of NUL bytes took
#: 5.2 GB to turn into an error).
MAX_DEM_FILE_BYTES = 256 * 2**20
#: Largest grid in a file (before ``decimate``): 16e6 nodes = 4000 x 4000, 128 MB per float64 copy.
MAX_DEM_FILE_NODES = 16_000_000
#: Bytes per terrain node the planner holds while planning: the heights, the clearance check's
#: per-cell highest node and slope bound, the risk grid's arrays and the read's masked copies
#: (float64 each), and on a fine grid f2's float32 heights (4 B).  Measured: 34 B/node (peak
#: memory of planning the Jacksboro DEM at 139k and 2.2M nodes, benchmarks/bench_scale.py); 64
#: leaves room for the report's and flights' copies.
PLAN_BYTES_PER_NODE = 64
#: ``[terrain] max_memory_mb`` when the file leaves it out: 2048 MB = 33.5M nodes at 64 B/node
#: (a 1 x 1 degree 1-arc-second tile is 13M, a 5 m lidar grid over 30 km x 25 km 30M).
DEFAULT_MAX_MEMORY_MB = 2048.0
#: Longest message text quoted from a parsing library.
_QUOTE_CHARS = 200

NPY_MAGIC, ZIP_MAGIC = b"\x93NUMPY", b"PK\x03\x04"


def short(exc: BaseException) -> str:
    """A library's message on one short line."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= _QUOTE_CHARS else text[:_QUOTE_CHARS] + "..."


@contextlib.contextmanager
def reading(path: Path, what: str):
    """Turn whatever a parser raises on a malformed file into ``TerrainError("<path>: cannot read
    as <what> (...)")``; TerrainErrors pass through."""
    try:
        yield
    except TerrainError:
        raise
    except (OSError, EOFError, ValueError, TypeError, KeyError, IndexError, OverflowError,
            MemoryError, UnicodeError, SyntaxError, tokenize.TokenError, zipfile.BadZipFile,
            zipfile.LargeZipFile) as exc:  # (numpy parses a .npy header as Python source)
        raise TerrainError(f"{path}: cannot read as {what} ({short(exc)})") from None


def check_file(path: Path, what: str, magic: bytes | None = None) -> None:
    """Size within the cap, not empty, and (when ``magic`` is given) the right container."""
    size = os.stat(path).st_size
    if size == 0:
        raise TerrainError(f"{path}: the file is empty")
    if size > MAX_DEM_FILE_BYTES:
        raise TerrainError(f"{path}: {size} bytes, more than the cap of {MAX_DEM_FILE_BYTES} bytes "
                           "for a DEM file (crop it first)")
    if magic is None:
        return
    with open(path, "rb") as fh:
        head = fh.read(8)
    if head.startswith(magic):
        return
    if head.startswith(NPY_MAGIC):
        raise TerrainError(f"{path}: is a bare .npy array, not {what} (use kind = \"npy\")")
    if head.startswith(ZIP_MAGIC):
        raise TerrainError(f"{path}: is a zip (.npz) archive, not {what} (use kind = \"npz\")")
    raise TerrainError(f"{path}: is not {what} (its first bytes are {head[:6]!r})")


def check_nodes(shape, path: Path, cap: bool = True) -> None:
    """The declared grid shape: 2-D, at least 2 x 2, at most the node cap (``cap``: a file read
    whole; a raster window is held to :func:`check_budget` instead)."""
    shape = tuple(int(n) for n in shape)
    if len(shape) != 2:
        raise TerrainError(f"{path}: heights must be a 2-D array, got {len(shape)}-D shape {shape}")
    if min(shape) < 2:
        raise TerrainError(f"{path}: heights must have at least 2 x 2 nodes, got {shape[0]} x {shape[1]}")
    nodes = shape[0] * shape[1]
    if cap and nodes > MAX_DEM_FILE_NODES:
        raise TerrainError(f"{path}: {shape[0]} x {shape[1]} = {nodes} nodes, more than the cap of "
                           f"{MAX_DEM_FILE_NODES} (crop or decimate the file first)")


def memory_mb(n_nodes: int) -> float:
    """The planner's memory for ``n_nodes`` terrain nodes (MB, :data:`PLAN_BYTES_PER_NODE`)."""
    return n_nodes * PLAN_BYTES_PER_NODE / 2**20


def check_budget(shape, max_memory_mb: float, what) -> None:
    """Refuse a grid of ``shape`` (rows, columns) whose :func:`memory_mb` is above the budget,
    naming what to change."""
    nodes = int(shape[0]) * int(shape[1])
    need = memory_mb(nodes)
    if need > max_memory_mb:
        raise TerrainError(f"{what}: {shape[0]} x {shape[1]} = {nodes} nodes need ~{need:.0f} MB "
                           f"({PLAN_BYTES_PER_NODE} B/node), above terrain.max_memory_mb = {max_memory_mb:g} "
                           "(raise it, or read less: path.flyable_area, terrain.bounds, terrain.decimate)")


def heights(z, path: Path, field: str = "heights") -> np.ndarray:
    """Real-valued 2-D finite heights as float64 (integers are fine; bool, complex, text not)."""
    z = np.asarray(z)
    if z.dtype.kind not in "iuf":
        raise TerrainError(f"{path}: {field} must be real numbers, got dtype {z.dtype}")
    check_nodes(z.shape, path)
    z = z.astype(np.float64)
    if not np.all(np.isfinite(z)):
        raise TerrainError(f"{path}: {field} contain {int(np.sum(~np.isfinite(z)))} NaN or "
                           "infinite values (fill them first)")
    return z


def spacing(value, path: Path, field: str) -> float:
    """One finite positive real number (a 0-d or one-element array)."""
    a = np.asarray(value)
    if a.dtype.kind not in "iuf" or a.size != 1:
        raise TerrainError(f"{path}: {field} must be one real number (m), got shape {a.shape} "
                           f"dtype {a.dtype}")
    v = float(a.reshape(()))
    if not (np.isfinite(v) and v > 0):
        raise TerrainError(f"{path}: {field} must be a finite number > 0 (m), got {v:g}")
    return v


def npy_shape(path: Path) -> tuple:
    """The shape and dtype a ``.npy`` file declares, read from its header only."""
    with reading(path, "a .npy array"), open(path, "rb") as fh:
        version = np.lib.format.read_magic(fh)
        read = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
            np.lib.format.read_array_header_2_0
        shape, _, dtype = read(fh)
    return shape, dtype


def npz_member_bytes(path: Path) -> int:
    """Uncompressed size of the largest member of an ``.npz`` (a zip bomb is refused unread)."""
    with reading(path, "an .npz archive"), zipfile.ZipFile(path) as zf:
        biggest = max((i.file_size for i in zf.infolist()), default=0)
    if biggest > 8 * MAX_DEM_FILE_NODES + 4096:
        raise TerrainError(f"{path}: a member unpacks to {biggest} bytes, more than "
                           f"{MAX_DEM_FILE_NODES} float64 heights")
    return biggest
