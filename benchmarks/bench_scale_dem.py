"""Plan time and peak memory against DEM size, and a 100 km route (run by hand; long).

    python benchmarks/bench_scale_dem.py [factor ...]      (default: 1 4 10, then the 100 km route)
    python benchmarks/bench_scale_dem.py --tile              (a 1 x 1 degree lon/lat tile, read in part)
    python benchmarks/bench_scale_dem.py --write DIR [factor ...]   (keep the cases' DEMs and .toml
                                                              files in DIR, default factor 10: for
                                                              benchmarks/profile_plan.py)

The Jacksboro DEM as shipped (344 x 403 nodes, 74 x 92 m) and resampled ``factor`` times finer
(scipy.ndimage.zoom, bilinear: 4x = 2.2M nodes, 10x = 13.9M nodes at 7 x 9 m) is written as a
GeoTIFF in its tangent-plane CRS and planned at full resolution through the normal loader
(``kind = "geotiff"``, no decimation, no flyable area: the whole DEM is read) with the built-in
jacksboro scenario's crossing and optimiser settings (seed 5).  Then a 104 km serpentine through
four via points over the 10x-finer DEM (n_line and the dense samples left to follow the route).
Each case runs in its own process (NUMBA_NUM_THREADS=2): the aircraft envelope is measured and
the limits derived first (not timed), then ``planner.plan.plan`` is timed; peak memory is the
process's maximum resident set (ru_maxrss), printed with the resident set before the terrain was
loaded.  Baseline for the ratios: the shipped DEM in the same run.  The largest factor is also
planned with f2's per-node kernel forced (``risk_wide.is_wide`` patched to False: the kernel every
grid used before the four-row one), the ratio of the two being the kernel's gain in one run.

``--tile``: the Jacksboro heights stretched (bilinear) over a 1 x 1 degree lon/lat tile at 1
arc-second (3601 x 3601 pixels, SRTM's layout, float32), read whole (load only: 16M nodes on the
tangent plane) and with a 24 x 20 km flyable area (the nodes of area + risk radius + 2 km, from a
window of the pixels), the crossing planned on the latter.
"""
from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SCENARIO = """
name = "{name}"
[terrain]
kind = "geotiff"
file = "{file}"
[path]
start_m = {start}
goal_m = {goal}
{via}free_control_points = {free}
order = 5
r_safe_m = 100.0
risk_radius_m = 500.0
[constraints]
ceiling_m = {ceiling}
clearance_margin_m = 50.0
min_segment_angle_deg = 150.0
[aircraft]
name = "aerosonde"
cruise_speed_mps = 25.0
bank_limit_deg = 40.0
[optimizer]
seed = 5
"""


def write_dem(folder: Path, factor: int) -> tuple[Path, object]:
    """The Jacksboro DEM ``factor`` times finer as a GeoTIFF; returns (path, the shipped terrain)."""
    import rasterio
    from affine import Affine
    from scipy.ndimage import zoom

    from planner.terrain.dem import jacksboro_terrain

    t = jacksboro_terrain()
    z = zoom(t.z_m, factor, order=1) if factor > 1 else t.z_m
    ny, nx = z.shape
    dx, dy = (t.x_m[-1] - t.x_m[0]) / (nx - 1), (t.y_m[-1] - t.y_m[0]) / (ny - 1)
    west = t.crs.offset_x_m + t.x_m[0] - dx / 2
    north = t.crs.offset_y_m + t.y_m[-1] + dy / 2
    path = folder / f"jacksboro-x{factor}.tif"
    with rasterio.open(path, "w", driver="GTiff", width=nx, height=ny, count=1, dtype="float64",
                       crs=t.crs.definition, transform=Affine(dx, 0, west, 0, -dy, north),
                       tiled=True, blockxsize=256, blockysize=256) as dst:
        dst.write(z[::-1], 1)
    return path, t


def scenario(folder: Path, dem: Path, t, name: str, long_route: bool) -> Path:
    """The built-in crossing, or the 104 km serpentine, in the GeoTIFF's frame (south-west node at 0)."""
    ox, oy = -float(t.x_m[0]), -float(t.y_m[0])
    top = float(t.z_m.max())
    alt = top + 150.0
    if long_route:
        pts = [(-13000, 13000), (13000, 13000), (13000, 0), (-13000, 0), (-13000, -13000), (13000, -13000)]
        pts = [[x + ox, y + oy, alt] for x, y in pts]
        start, via, goal, free = pts[0], pts[1:-1], pts[-1], 8
        via_text = f"via_points_m = {via}\n"
        ceiling = top + 300.0
    else:
        start, goal, via_text, free = [-12000 + ox, 10000 + oy, 700.0], [12000 + ox, -10000 + oy, 420.0], "", 7
        ceiling = 1150.0
    p = folder / f"{name}.toml"
    p.write_text(SCENARIO.format(name=name, file=dem, start=start, goal=goal, via=via_text, free=free,
                                 ceiling=ceiling))
    return p


def write_tile(folder: Path) -> Path:
    """The shipped Jacksboro heights stretched over n36w085 at 1 arc-second (3601 x 3601, lon/lat)."""
    import rasterio
    from affine import Affine
    from matplotlib import cbook
    from scipy.ndimage import zoom

    with np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)) as d:
        elev = d["elevation"].astype(np.float64)
    z = zoom(elev, (3601 / elev.shape[0], 3601 / elev.shape[1]), order=1).astype("float32")
    px = 1.0 / 3600.0
    path = folder / "n36w085.tif"
    with rasterio.open(path, "w", driver="GTiff", width=3601, height=3601, count=1, dtype="float32",
                       crs="EPSG:4326", transform=Affine(px, 0, -85.0 - px / 2, 0, -px, 37.0 + px / 2),
                       tiled=True, blockxsize=256, blockysize=256) as dst:
        dst.write(z, 1)
    return path


def tile_scenario(folder: Path, tif: Path, area: bool) -> Path:
    """The crossing on the tile's tangent plane (local (0, 0) = its centre), with or without a
    24 x 20 km flyable area."""
    flyable = "flyable_area = [-12000.0, 12000.0, -10000.0, 10000.0]\n" if area else ""
    p = folder / f"tile{'-area' if area else ''}.toml"
    p.write_text(SCENARIO.format(name=p.stem, file=tif, start=[-10000.0, 8000.0, 1230.0],
                                 goal=[10000.0, -8000.0, 1230.0], via=flyable, free=7, ceiling=1380.0))
    return p


def child(toml: str, narrow: bool = False, load_only: bool = False) -> None:
    """One case: envelope and limits (untimed), then the timed plan; one JSON line on stdout.
    ``narrow``: f2 by the per-node kernel on every grid; ``load_only``: no plan."""
    from plan_then_fly.pipeline import envelope, with_derived_limits
    from planner.evaluate import risk_wide
    from planner.plan import plan
    from planner.scenario.load import load_scenario

    if narrow:
        risk_wide.is_wide = lambda *args: False

    peak = lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # noqa: E731 (kB -> MB)
    before_mb = peak()
    t0 = time.perf_counter()
    s = load_scenario(toml)
    load_s = time.perf_counter() - t0
    if load_only:
        print(json.dumps({"nodes": s.terrain.n_nodes, "cell": [float(np.diff(s.terrain.x_m[:2])[0])] * 2,
                          "load_s": load_s, "plan_s": float("nan"), "before_mb": before_mb, "peak_mb": peak(),
                          "n_line": 0, "n_dense": 0, "candidates": 0, "success": True}))
        return
    s = with_derived_limits(s, envelope(s))
    t0 = time.perf_counter()
    result = plan(s)
    plan_s = time.perf_counter() - t0
    from planner.path.bspline import PathEncoding
    enc = PathEncoding.from_scenario(s)
    print(json.dumps({"nodes": s.terrain.n_nodes, "cell": [float(np.diff(s.terrain.x_m[:2])[0]),
                      float(np.diff(s.terrain.y_m[:2])[0])], "load_s": load_s, "plan_s": plan_s,
                      "before_mb": before_mb, "peak_mb": peak(), "n_line": enc.n_line, "n_dense": enc.n_dense,
                      "candidates": len(result.X), "success": bool(result.success)}))


def run_case(toml: Path, *flags: str) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS="2")
    out = subprocess.run([sys.executable, __file__, "--child", str(toml), *flags], capture_output=True, text=True,
                         env=env)
    if out.returncode:
        raise SystemExit(f"{toml.name} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def write_cases(folder: Path, factors) -> list[tuple]:
    """The DEMs and scenario files of :func:`main`'s cases in ``folder``: ``(label, toml, *flags)``."""
    cases = []
    for f in factors:
        dem, t = write_dem(folder, f)
        crossing = scenario(folder, dem, t, f"x{f}", False)
        cases.append((f"crossing, {f}x finer" if f > 1 else "crossing, as shipped", crossing))
        if f == max(factors):
            if f > 1:
                cases.append((f"{f}x finer, per-node f2", crossing, "--narrow"))
            cases.append((f"104 km route, {f}x finer", scenario(folder, dem, t, f"long{f}", True)))
    return cases


def main(factors=(1, 4, 10)) -> None:
    print("Jacksboro DEM, planned at full resolution from a GeoTIFF (plan only, 1 process, numba 2 threads)")
    print(f"{'case':28s} {'nodes':>10s} {'cell m':>11s} {'n_line':>6s} {'n_dense':>7s} {'load s':>7s} "
          f"{'plan s':>7s} {'x base':>6s} {'peak MB':>8s} {'before MB':>9s} {'found':>5s}")
    base = None
    with tempfile.TemporaryDirectory() as tmp:
        for label, toml, *flags in write_cases(Path(tmp), factors):
            r = run_case(toml, *flags)
            base = base or r["plan_s"]
            cell = f"{r['cell'][0]:.1f} x {r['cell'][1]:.1f}"
            print(f"{label:28s} {r['nodes']:10d} {cell:>11s} {r['n_line']:6d} {r['n_dense']:7d} {r['load_s']:7.1f} "
                  f"{r['plan_s']:7.1f} {r['plan_s'] / base:6.1f} {r['peak_mb']:8.0f} {r['before_mb']:9.0f} "
                  f"{r['candidates']:5d}", flush=True)


def main_tile() -> None:
    print("1 x 1 degree lon/lat tile at 1 arc-second (3601 x 3601 pixels), resampled onto its tangent plane")
    print(f"{'case':34s} {'nodes':>10s} {'cell m':>7s} {'load s':>7s} {'plan s':>7s} {'peak MB':>8s} {'before MB':>9s}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        tif = write_tile(folder)
        for label, toml, flags in (("whole tile (load only)", tile_scenario(folder, tif, False), ("--load-only",)),
                                   ("24 x 20 km flyable area", tile_scenario(folder, tif, True), ())):
            r = run_case(toml, *flags)
            print(f"{label:34s} {r['nodes']:10d} {r['cell'][0]:7.1f} {r['load_s']:7.1f} {r['plan_s']:7.1f} "
                  f"{r['peak_mb']:8.0f} {r['before_mb']:9.0f}", flush=True)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        child(sys.argv[2], narrow="--narrow" in sys.argv, load_only="--load-only" in sys.argv)
    elif sys.argv[1:2] == ["--tile"]:
        main_tile()
    elif sys.argv[1:2] == ["--write"]:   # keep the DEMs and scenario files (for profile_plan.py)
        out = Path(sys.argv[2])
        out.mkdir(parents=True, exist_ok=True)
        for label, toml, *flags in write_cases(out, tuple(int(a) for a in sys.argv[3:]) or (10,)):
            if not flags:
                print(toml)
    else:
        main(tuple(int(a) for a in sys.argv[1:]) or (1, 4, 10))
