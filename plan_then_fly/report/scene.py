"""The data of the report's interactive views (:mod:`.interactive`), as one JSON-ready dict.

Everything the 3-D view, the map and the altitude profile draw comes from here, once, rounded
to what a screen shows (0.1 m, 0.1 deg, 0.01 s), so that a page with its data stays light; the
page's script (``views.js``) builds the three plots from it.  Pure functions of the scenario,
the plan and the flight tables: nothing is written.

Weight: the terrain is decimated to at most :data:`TERRAIN_NODES` nodes a side (the step is
stated on the page), a flown track to at most :data:`FLOWN_POINTS` rows of its flight CSV (every
k-th row, the last one, and the rows of its lowest clearance and largest bank: the extremes are
never thinned away), and the Monte Carlo tracks of a candidate to :data:`MC_POINTS` points; with
more than ten candidates the totals :data:`FLOWN_TOTAL` and :data:`MC_TOTAL` are shared out.
"""

from __future__ import annotations

import math

import numpy as np

from plan_then_fly.report.decision import G_MPS2
from plan_then_fly.report.figures import KM, densify, horizontal_distance_m

TERRAIN_NODES = 120      # most terrain nodes along a side of the decimated surface
FLOWN_POINTS = 600       # most rows of a flight CSV drawn per candidate
FLOWN_TOTAL = 6000       # ... and over all candidates (more than 10: fewer each)
MC_POINTS = 1500         # most Monte Carlo track points drawn per candidate (all its runs)
MC_TOTAL = 15000         # ... and over all candidates
GROUND_POINTS = 400      # samples of the terrain under a planned path in the profile
AIRSPACE_BISECTIONS = 30  # halvings of a footprint crossing's sample interval (2^-30 of ~60 m)


def _r(values, decimals: int) -> list:
    """``values`` rounded, as a JSON list (NaN -> None)."""
    a = np.round(np.asarray(values, float), decimals)
    return [None if not math.isfinite(v) else v for v in a.tolist()]


def terrain_step(shape: tuple[int, int], nodes: int = TERRAIN_NODES) -> int:
    """The decimation step that leaves at most ``nodes`` terrain nodes along either side."""
    return max(1, math.ceil((max(shape) - 1) / (nodes - 1)))


def terrain_data(terrain, nodes: int = TERRAIN_NODES) -> dict:
    """The decimated surface: x, y in km, z (ny, nx) in m, the step and both cell sizes."""
    step = terrain_step(terrain.z_m.shape, nodes)
    d = terrain.decimated(step)
    cell = [float(np.mean(np.diff(terrain.x_m))), float(np.mean(np.diff(terrain.y_m)))]
    return {"x_km": _r(d.x_m / KM, 4), "y_km": _r(d.y_m / KM, 4),
            "z_m": [_r(row, 1) for row in d.z_m], "step": step, "cell_m": cell,
            "shown_cell_m": [c * step for c in cell],
            "nodes": [int(terrain.z_m.shape[1]), int(terrain.z_m.shape[0])],
            "shown_nodes": [int(d.z_m.shape[1]), int(d.z_m.shape[0])]}


def planned_bank_deg(xyz: np.ndarray, speed_mps: float) -> np.ndarray:
    """Bank of the level coordinated turn the horizontal curvature of a polyline ``(n, 3)`` asks
    for at ``speed_mps``: the curvature at each inner vertex is that of the circle through it and
    its neighbours (4 area / product of the sides); signed, + right (clockwise seen from above,
    as the flight CSV's roll).  The end points repeat their neighbour's value."""
    p = np.asarray(xyz, float)[:, :2]
    n = len(p)
    bank = np.zeros(n)
    if n >= 3:
        a, b, c = p[:-2], p[1:-1], p[2:]
        cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        sides = (np.linalg.norm(b - a, axis=1) * np.linalg.norm(c - b, axis=1)
                 * np.linalg.norm(c - a, axis=1))
        kappa = np.divide(2.0 * cross, sides, out=np.zeros(n - 2), where=sides > 0)
        bank[1:-1] = -np.degrees(np.arctan(speed_mps**2 * kappa / G_MPS2))  # left turn: cross > 0
        bank[0], bank[-1] = bank[1], bank[-2]
    return bank


def planned_data(xyz: np.ndarray, terrain, speed_mps: float) -> dict:
    """A planned curve (its paths/<label>.csv rows) with what the hover shows: along-track km,
    clearance above the terrain, the bank its turns ask for and the time, both at cruise speed."""
    s = horizontal_distance_m(xyz)
    clear = xyz[:, 2] - terrain.height_m(xyz[:, 0], xyz[:, 1])
    return {"x_km": _r(xyz[:, 0] / KM, 4), "y_km": _r(xyz[:, 1] / KM, 4), "z_m": _r(xyz[:, 2], 1),
            "s_km": _r(s / KM, 3), "clear_m": _r(clear, 1),
            "bank_deg": _r(planned_bank_deg(xyz, speed_mps), 1), "t_s": _r(s / speed_mps, 1)}


def flown_rows(table, points: int = FLOWN_POINTS) -> np.ndarray:
    """The row indices of a flight table drawn in the views: every k-th, the last, and the rows of
    the lowest clearance (``agl_m``) and the largest bank (``|roll_deg|``)."""
    n = len(table)
    if n == 0:
        return np.zeros(0, int)
    k = max(1, math.ceil(n / points))
    extremes = [int(np.argmin(table["agl_m"].to_numpy())), int(np.argmax(np.abs(table["roll_deg"].to_numpy())))]
    return np.unique(np.r_[np.arange(0, n, k), n - 1, extremes])


def flown_data(table, points: int = FLOWN_POINTS, offset_m: float = 0.0) -> dict:
    """A flown track: rows of its flight CSV (``flight_table``), values as the CSV has them; with
    ``offset_m`` (a whole mission: :func:`.phases.along_offset_m`) also ``p_km``, where the
    profile draws each row along the planned path."""
    t = table.iloc[flown_rows(table, points)]
    out = {"x_km": _r(t["x_m"] / KM, 4), "y_km": _r(t["y_m"] / KM, 4), "z_m": _r(t["z_m"], 1),
           "s_km": _r(t["along_track_m"] / KM, 3), "clear_m": _r(t["agl_m"], 1),
           "bank_deg": _r(t["roll_deg"], 1), "t_s": _r(t["t_s"], 2)}   # rows 0.05 s apart
    if offset_m:
        out["p_km"] = _r((t["along_track_m"] - offset_m) / KM, 3)
    return out


def montecarlo_data(runs, points: int = MC_POINTS) -> dict | None:
    """Every Monte Carlo track of one candidate as one polyline broken by nulls between runs."""
    if not runs:
        return None
    total = sum(len(r.track_xyz_m) for r in runs)
    k = max(1, math.ceil(total / points))
    xs, ys, zs = [], [], []
    for r in sorted(runs, key=lambda r: r.run):
        xyz = r.track_xyz_m[np.unique(np.r_[np.arange(0, len(r.track_xyz_m), k), len(r.track_xyz_m) - 1])]
        xs += _r(xyz[:, 0] / KM, 4) + [None]
        ys += _r(xyz[:, 1] / KM, 4) + [None]
        zs += _r(xyz[:, 2], 1) + [None]
    ok = sum(bool(r.flown_feasible) for r in runs)
    return {"x_km": xs, "y_km": ys, "z_m": zs, "runs": len(runs), "passed": ok}


def ground_data(xyz: np.ndarray, terrain, points: int = GROUND_POINTS) -> dict:
    """The terrain under a planned path against along-track km (the profile's ground)."""
    d, s = densify(xyz, points)
    return {"s_km": _r(s / KM, 3), "z_m": _r(terrain.height_m(d[:, 0], d[:, 1]), 1)}


def _crossing_m(volume, xyz: np.ndarray, s: np.ndarray, a: float, b: float) -> float:
    """The along-track distance in ``[a, b]`` where the path's ground track crosses the
    footprint's boundary (its signed distance changes sign between a and b), by bisection."""
    at = lambda q: np.array([np.interp(q, s, xyz[:, k]) for k in range(2)])  # noqa: E731
    inside_a = volume.signed_distance_m(at(a)) <= 0.0
    for _ in range(AIRSPACE_BISECTIONS):
        m = 0.5 * (a + b)
        if (volume.signed_distance_m(at(m)) <= 0.0) == inside_a:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def airspace_profile(volumes, xyz: np.ndarray, terrain, points: int = GROUND_POINTS) -> list[dict]:
    """The volumes a planned path ``xyz (n, 3)`` passes through or over, for its altitude profile:
    per volume, each along-track interval where the ground track is over the footprint (the ends
    found by bisection between samples) as ``s_km`` with the floor and top there (m ASL; an AGL
    extent over the terrain under the track, as the flight check judges it; an open floor is the
    ground, an open top None).  Volumes whose footprint the track never crosses are left out."""
    xyz = np.asarray(xyz, float)
    d, q = densify(xyz, points)
    s = horizontal_distance_m(xyz)
    out = []
    for v in volumes:
        inside = v.signed_distance_m(d[:, :2]) <= 0.0
        if not inside.any():
            continue
        change = np.flatnonzero(np.diff(inside.astype(int)))
        starts = np.r_[0 if inside[0] else [], change[~inside[change]] + 1].astype(int)
        ends = np.r_[change[inside[change]], len(d) - 1 if inside[-1] else []].astype(int)
        intervals = []
        for i0, i1 in zip(starts, ends):
            a = q[0] if i0 == 0 else _crossing_m(v, xyz, s, q[i0 - 1], q[i0])
            b = q[-1] if i1 == len(d) - 1 else _crossing_m(v, xyz, s, q[i1], q[i1 + 1])
            sv = np.r_[a, q[i0:i1 + 1], b]
            p = np.column_stack([np.interp(sv, s, xyz[:, k]) for k in range(2)])
            ground = terrain.height_m(p[:, 0], p[:, 1])
            floor = (np.full(len(sv), v.floor_m) if v.floor_m is not None else
                     ground + v.floor_agl_m if v.floor_agl_m is not None else ground)
            top = (np.full(len(sv), v.top_m) if v.top_m is not None else
                   ground + v.top_agl_m if v.top_agl_m is not None else None)
            intervals.append({"s_km": _r(sv / KM, 3), "floor_m": _r(floor, 1),
                              "top_m": None if top is None else _r(top, 1)})
        out.append({"name": str(v.name), "intervals": intervals})
    return out
