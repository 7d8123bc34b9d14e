"""Frozen configuration dataclasses, one per scenario table, with their range checks: ``[terrain]``,
``[path]`` and ``[constraints]`` here, the aircraft and the sky in :mod:`planner.scenario.sky_tables`,
the run's own in :mod:`planner.scenario.run_tables`.

Units are in the field names.  Defaults are the paper's (section 6.1) where it gives them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from planner.terrain.grid import Terrain, TerrainError, analytic_terrain
from planner.terrain.dem_checks import DEFAULT_MAX_MEMORY_MB


#: The smallest tracking or clearance allowance other than 0: a millimetre (below it, float noise).
MIN_ALLOWANCE_M = 1e-3


class ScenarioError(ValueError):
    """A user error in a scenario: ``"<file>: <field>: <problem>"`` on one line."""

    def __init__(self, field: str | None, problem: str, file: Path | str | None = None):
        self.field, self.problem, self.file = field, problem, file
        parts = [str(p) for p in (file, field) if p] + [problem]
        super().__init__(": ".join(parts))

    def in_file(self, file) -> "ScenarioError":
        return ScenarioError(self.field, self.problem, file)


def _require(ok: bool, field: str, problem: str) -> None:
    if not ok:
        raise ScenarioError(field, problem)


def _vec3(v, field: str) -> None:
    _require(len(v) == 3, field, f"must have 3 components (x, y, z in m), got {len(v)}")


TERRAIN_KINDS = ("analytic", "jacksboro", "npz", "npy", "esri_ascii", "geotiff")
#: ``radius``: f2 over the nodes within ``risk_radius_m`` (horizontally) of each curve point;
#: ``paper``: eq. (2) over every node of the map.
RISK_MODELS = ("radius", "paper")


@dataclass(frozen=True)
class TerrainSpec:
    """Where the terrain comes from.  ``analytic``: eq. (1) with ``constants`` (a..f) over
    ``u_range x v_range`` (paper units) on an ``ny x nx`` mesh spanning ``extent_x_m x
    extent_y_m``, height = ``vertical_offset_m + vertical_scale_m * z``.  DEMs: ``file``
    (relative to the scenario file), ``spacing_m`` for bare ``.npy``, ``crop`` rows/columns
    (Jacksboro raster), ``decimate`` for every n-th node.  ``risk_decimate`` thins the nodes
    entering f2 only (clearance always uses the full grid).  ``geotiff``
    (:mod:`planner.terrain.geotiff`): ``bounds`` ``[left, bottom, right, top]`` in the DEM's CRS or
    ``bounds_latlon_deg`` ``[lat_min, lon_min, lat_max, lon_max]`` crop it, ``fill_nodata`` fills
    NODATA cells instead of refusing them, ``spacing_m`` is the node spacing of a resampled
    (non-metric) DEM (0: the DEM's own); ``crs`` georeferences an ESRI ASCII grid (or a GeoTIFF
    without one).  ``obstacles_file``: a GeoTIFF surface model (buildings, trees; MSL) the terrain
    is raised to, node by node (:mod:`planner.terrain.surface`).  A ``geotiff`` ``file`` may be a GDAL
    ``.vrt`` or a list of tiles on one grid (:mod:`planner.terrain.mosaic`); a native (projected,
    metre) grid is read only where the route can reach (:mod:`planner.terrain.reach`).
    ``max_memory_mb``: the terrain's memory budget (``dem_checks.PLAN_BYTES_PER_NODE`` per node),
    checked before a GeoTIFF window is read and on the terrain as used."""

    kind: str
    constants: tuple[float, ...] = (0.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    u_range: tuple[float, ...] = (0.0, 10.0)
    v_range: tuple[float, ...] = (0.0, 10.0)
    extent_x_m: float = 5000.0
    extent_y_m: float = 5000.0
    nx: int = 50
    ny: int = 50
    vertical_scale_m: float = 100.0
    vertical_offset_m: float = 0.0
    file: str | tuple[str, ...] = ""
    spacing_m: float = 0.0
    crop: tuple[float, ...] = ()
    decimate: int = 1
    risk_decimate: int = 1
    crs: str = ""
    bounds: tuple[float, ...] = ()
    bounds_latlon_deg: tuple[float, ...] = ()
    fill_nodata: bool = False
    obstacles_file: str = ""
    max_memory_mb: float = DEFAULT_MAX_MEMORY_MB

    def __post_init__(self):
        _require(self.kind in TERRAIN_KINDS, "terrain.kind",
                 f"{self.kind!r} is not one of {', '.join(TERRAIN_KINDS)}")
        _require(len(self.constants) == 6, "terrain.constants", "needs the six constants a, b, c, d, e, f")
        for name in ("u_range", "v_range"):
            r = getattr(self, name)
            _require(len(r) == 2 and r[0] < r[1], f"terrain.{name}", "must be [low, high] with low < high")
        for name in ("extent_x_m", "extent_y_m", "vertical_scale_m"):
            _require(getattr(self, name) > 0, f"terrain.{name}", "must be > 0")
        for name in ("nx", "ny"):
            _require(2 <= getattr(self, name) <= 2000, f"terrain.{name}", "must be in [2, 2000]")
        _require(self.decimate >= 1, "terrain.decimate", "must be >= 1")
        _require(self.risk_decimate >= 1, "terrain.risk_decimate", "must be >= 1")
        _require(len(self.crop) in (0, 4), "terrain.crop", "must be [row0, row1, col0, col1]")
        _check_bounds(self.bounds, self.bounds_latlon_deg, self.spacing_m)
        _require(self.max_memory_mb > 0, "terrain.max_memory_mb", "must be > 0")
        if self.kind in ("npz", "npy", "esri_ascii", "geotiff"):
            _require(bool(self.file), "terrain.file", f"is required for kind {self.kind!r}")
        if isinstance(self.file, tuple):
            _require(self.kind == "geotiff", "terrain.file", "a list of tiles needs kind = \"geotiff\"")
            _require(all(self.file), "terrain.file", "a tile's file name is empty")
        if self.kind == "npy":
            _require(self.spacing_m > 0, "terrain.spacing_m", "must be > 0 for a bare .npy grid")

    def build(self, base: Path, name: str, reach=None) -> Terrain:
        """Load or generate the terrain, raised to the surface model of ``obstacles_file`` when
        given (:mod:`planner.terrain.surface`; raises TerrainError / ScenarioError).  ``reach``:
        ``reach(map_crs) -> box | None``, the part of a GeoTIFF to read (:mod:`planner.terrain.reach`)."""
        t = self._terrain(base, name, reach)
        if not self.obstacles_file:
            return t
        from planner.terrain.surface import with_surface

        path = (base / self.obstacles_file).resolve()
        if not path.is_file():
            problem = "is not a regular file" if path.exists() else "does not exist"
            raise ScenarioError("terrain.obstacles_file", f"surface file {path} {problem}")
        try:
            return with_surface(t, path)
        except TerrainError as exc:
            raise ScenarioError("terrain.obstacles_file", str(exc)) from None

    def _terrain(self, base: Path, name: str, reach=None) -> Terrain:
        from planner.terrain import dem
        if self.kind == "analytic":
            t = analytic_terrain(self.constants, self.u_range, self.v_range, self.extent_x_m,
                                 self.extent_y_m, self.nx, self.ny, self.vertical_scale_m,
                                 self.vertical_offset_m, name)
        elif self.kind == "jacksboro":
            crop = tuple(int(c) for c in self.crop) if self.crop else None
            return dem.jacksboro_terrain(crop, self.decimate)
        else:
            files = self.file if isinstance(self.file, tuple) else (self.file,)
            paths = [(base / f).resolve() for f in files]
            for path in paths:
                if not path.is_file():
                    problem = "is not a regular file" if path.exists() else "does not exist"
                    raise ScenarioError("terrain.file", f"DEM file {path} {problem}")
            t = self._load_file(paths if isinstance(self.file, tuple) else paths[0], reach)
        return t.decimated(self.decimate) if self.decimate > 1 else t

    def _load_file(self, path, reach=None) -> Terrain:
        from planner.terrain import dem, geotiff
        if self.kind == "geotiff":
            return geotiff.load_geotiff(path, self.bounds, self.bounds_latlon_deg, self.fill_nodata,
                                        self.spacing_m, self.crs, reach=reach,
                                        max_memory_mb=self.max_memory_mb)
        if self.kind == "esri_ascii":
            return dem.load_esri_ascii(path, crs=self.crs)
        return dem.load_npz(path) if self.kind == "npz" else dem.load_npy(path, self.spacing_m)


def _check_bounds(bounds, bounds_latlon_deg, spacing_m) -> None:
    _require(spacing_m >= 0, "terrain.spacing_m", "must be >= 0")
    _require(not (bounds and bounds_latlon_deg), "terrain.bounds",
             "give bounds or bounds_latlon_deg, not both")
    _require(len(bounds) in (0, 4) and (not bounds or (bounds[0] < bounds[2] and bounds[1] < bounds[3])),
             "terrain.bounds", "must be [left, bottom, right, top] with left < right, bottom < top")
    b = bounds_latlon_deg
    _require(len(b) in (0, 4) and (not b or (-90 <= b[0] < b[2] <= 90 and -180 <= b[1] < b[3] <= 180)),
             "terrain.bounds_latlon_deg", "must be [lat_min, lon_min, lat_max, lon_max] within "
             "+-90 / +-180 deg, min < max")


@dataclass(frozen=True)
class PathSpec:
    """End points, via points (Type II) and the B-spline.  ``order`` is the B-spline *order*
    K (degree K - 1) as in the appendix; the paper's parameter list calls it a degree.
    ``r_safe_m`` only scales f2 (f2 = r_safe^2 * sum 1/r^2), so it never changes which paths
    are optimal; 100 m (about one mesh cell) keeps f2 values of order 1-1000.
    ``risk_model`` "radius" sums f2 over the nodes within ``risk_radius_m`` (horizontal distance)
    of each curve point, "paper" over every node (eq. 2).  ``flyable_area`` ``[x_min, x_max,
    y_min, y_max]`` (m) bounds the paths; empty = the terrain inset by ``risk_radius_m`` (radius
    model) or the whole terrain (paper model); or a simple polygon ``[[x, y], [x, y], ...]`` (m, >= 3
    vertices, :mod:`planner.path.area`).  In the file it may instead be given as
    ``flyable_area_lla = [[lat_min, lon_min], [lat_max, lon_max]]`` (deg, georeferenced terrain):
    the largest local box inside it (:func:`planner.scenario.latlon.flyable_box_m`); or as a polygon
    ``[[lat, lon], ...]`` (>= 3 vertices), converted vertex by vertex.  ``allow_loops`` lets the
    ground track cross itself."""

    start_m: tuple[float, ...]
    goal_m: tuple[float, ...]
    via_points_m: tuple[tuple[float, ...], ...] = ()
    free_control_points: int = 5
    order: int = 5
    n_line: int = 100
    r_safe_m: float = 100.0
    risk_model: str = "radius"
    risk_radius_m: float = 200.0
    flyable_area: tuple[float, ...] | tuple[tuple[float, ...], ...] = ()
    allow_loops: bool = False

    def __post_init__(self):
        _vec3(self.start_m, "path.start_m")
        _vec3(self.goal_m, "path.goal_m")
        for i, p in enumerate(self.via_points_m):
            _vec3(p, f"path.via_points_m[{i}]")
        _require(self.free_control_points >= 1, "path.free_control_points", "must be >= 1")
        n_ctrl = self.free_control_points + len(self.via_points_m) + 2
        _require(2 <= self.order <= n_ctrl, "path.order",
                 f"must be in [2, number of control points = {n_ctrl}]")
        if self.via_points_m:
            _require(self.order >= 3, "path.order", "must be >= 3 with via points (continuous tangent)")
            _require(self.free_control_points >= len(self.via_points_m), "path.free_control_points",
                     "must be >= the number of via points (each needs free neighbours)")
        _require(10 <= self.n_line <= 5000, "path.n_line", "must be in [10, 5000]")
        _require(self.r_safe_m > 0, "path.r_safe_m", "must be > 0")
        _require(self.risk_model in RISK_MODELS, "path.risk_model",
                 f"{self.risk_model!r} is not one of {', '.join(RISK_MODELS)}")
        _require(self.risk_radius_m > 0, "path.risk_radius_m", "must be > 0")
        if self.flyable_area and isinstance(self.flyable_area[0], tuple):  # a polygon
            from planner.path.area import polygon_problem

            problem = polygon_problem(self.flyable_area)
            _require(problem is None, "path.flyable_area", str(problem))
        elif self.flyable_area:
            a = self.flyable_area
            _require(len(a) == 4 and a[0] < a[1] and a[2] < a[3], "path.flyable_area",
                     "must be [x_min, x_max, y_min, y_max] in m with min < max, or a polygon "
                     "[[x, y], [x, y], ...]")
        _require(math.dist(self.start_m, self.goal_m) > 0, "path.goal_m", "must differ from start_m")
        from planner.scenario.caps import check_path  # caps and derived checks (docs/scenario.md "Caps")

        check_path(self.free_control_points, self.r_safe_m, (self.start_m, *self.via_points_m, self.goal_m))


@dataclass(frozen=True)
class ConstraintSpec:
    """Feasibility limits, planned and flown, as the file gives them: a limit left out (None)
    is derived (:mod:`planner.limits`; every derived number is in ``Scenario.limits``).

    The flight-envelope limits (``min_turn_radius_m``, ``max_climb_angle_deg``,
    ``max_descent_angle_deg``) left out (None) are derived from the aircraft by the workflow:
    its envelope measured by trimming at the scenario's cruise speed and bank limit, keeping
    ``envelope_keep_fraction`` of it for the autopilot (see ``Scenario.with_measured``); an
    explicit 0 turns a limit off.  Not measured, they are off.

    ``tracking_allowance_m``: the planner keeps its paths this much above terrain + margin and
    below the ceiling, so that a flight tracking the plan within it still meets the limits
    themselves (the flight check judges against the limits, with no tolerance).  None = derived
    from the declared ``[wind]`` turbulence (:mod:`planner.allowance`: 5 m in calm air, the
    measured vertical dispersion in turbulence).
    ``clearance_allowance_m``: the allowance kept above terrain + margin when it differs from
    the one kept below the ceiling (None: ``tracking_allowance_m``); derived with it, at the
    highest a path riding terrain + margin flies (turbulence grows with height).
    ``corridor_half_width_m``: the flight check's limit on the horizontal distance from the
    planned path; None = 5 x the tracking allowance given in the file, or with a derived
    allowance 5 x the horizontal need of the turbulence (at least 10 m; 25 m in calm air).
    ``max_energy_wh``: the planner's limit on a path's predicted energy in the declared wind
    (:mod:`planner.evaluate.energy`; None: none).
    """

    ceiling_m: float
    clearance_margin_m: float = 30.0
    tracking_allowance_m: float | None = None
    min_segment_angle_deg: float = 150.0
    min_turn_radius_m: float | None = None
    max_climb_angle_deg: float | None = None
    max_descent_angle_deg: float | None = None
    envelope_keep_fraction: float = 0.8
    corridor_half_width_m: float | None = None
    clearance_allowance_m: float | None = None
    max_energy_wh: float | None = None

    def __post_init__(self):
        _require(self.max_energy_wh is None or self.max_energy_wh > 0, "constraints.max_energy_wh", "must be > 0")
        _require(self.clearance_margin_m >= 0, "constraints.clearance_margin_m", "must be >= 0")
        from planner.scenario.caps import MAX_CEILING_M

        for name in ("tracking_allowance_m", "clearance_allowance_m"):
            v = getattr(self, name)
            # 0 (none) or a height for which the tolerances and the corridor derived from it stay
            # finite and positive (half of 5e-324 m is 0; 1e308 m makes an infinite corridor)
            if v is not None:
                _require(v == 0 or MIN_ALLOWANCE_M <= v <= MAX_CEILING_M, f"constraints.{name}",
                         f"must be 0 or in [{MIN_ALLOWANCE_M:g}, {MAX_CEILING_M:g}] m")
        _require(0 < self.min_segment_angle_deg < 180, "constraints.min_segment_angle_deg",
                 "must be in (0, 180) degrees")
        if self.min_turn_radius_m is not None:
            _require(self.min_turn_radius_m >= 0, "constraints.min_turn_radius_m", "must be >= 0 (0 = off)")
        for name in ("max_climb_angle_deg", "max_descent_angle_deg"):
            if getattr(self, name) is not None:
                _require(0 <= getattr(self, name) < 90, f"constraints.{name}", "must be in [0, 90) (0 = off)")
        _require(0 < self.envelope_keep_fraction <= 1, "constraints.envelope_keep_fraction", "must be in (0, 1]")
        if self.corridor_half_width_m is not None:
            _require(self.corridor_half_width_m > 0, "constraints.corridor_half_width_m", "must be > 0")

    @property
    def envelope_derived(self) -> tuple[str, ...]:
        """The envelope limits left to be derived from the aircraft (None)."""
        return tuple(n for n in ("min_turn_radius_m", "max_climb_angle_deg", "max_descent_angle_deg")
                     if getattr(self, n) is None)
