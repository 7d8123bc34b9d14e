"""Scenario files (TOML) -> a validated, frozen :class:`Scenario`.

Every table maps onto a frozen dataclass; unknown keys, wrong types, NaN and out-of-range
values raise :class:`ScenarioError` naming the file and the field.  Defaults are the paper's
values where it gives them (section 6.1).  See docs/scenario.md.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.scenario.run_tables import OptimizerSettings, SelectionSpec, ExportSpec
from planner.scenario.sky_tables import AircraftSpec, WindSpec, NavigationSpec
from planner.scenario.tables import ConstraintSpec, PathSpec, ScenarioError, TerrainSpec
from planner.limits import BatteryInputs, EnvelopeInputs, Limits, PlannedLimits, SkyInputs, derive_limits, planned_limits
from planner.path.area import bounds_m, closed_open, point_signed_distance_m
from planner.scenario.fields import build as _build, coerce as _coerce
from planner.scenario import airspace as airspace_tables
from planner.scenario.latlon import resolve_lla
from planner.scenario.mission import MissionSpec, check_mission
from planner.scenario.caps import MAX_SCENARIO_BYTES, check_ceiling, check_terrain, polyline_length_m
from planner.path.bspline import line_sample_count
from planner.terrain.grid import Terrain, TerrainError
from planner.terrain.reach import reach_box_m

__all__ = [
    "Scenario", "ScenarioError", "load_scenario", "scenario_from_dict",
    "AircraftSpec", "ConstraintSpec", "OptimizerSettings", "PathSpec", "TerrainSpec", "WindSpec",
    "SelectionSpec", "ExportSpec", "NavigationSpec",
]


@dataclass(frozen=True, eq=False)
class Scenario:
    """A planning problem: terrain, end points, constraints, aircraft and optimiser settings."""

    name: str
    terrain_spec: TerrainSpec
    path: PathSpec
    constraints: ConstraintSpec
    aircraft: AircraftSpec
    optimizer: OptimizerSettings
    terrain: Terrain
    description: str = ""
    source: Path | None = None
    wind: WindSpec = WindSpec()
    #: what the autopilot flies on and its servos (flightcheck.sensors.flight_settings)
    navigation: NavigationSpec = NavigationSpec()
    selection: SelectionSpec = SelectionSpec()
    export: ExportSpec = ExportSpec()
    #: what the workflow measured for the limits: the aircraft's envelope (None: not measured; the
    #: envelope limits the file leaves out are then off) and the declared sky's numbers
    envelope: EnvelopeInputs | None = None
    sky: SkyInputs = SkyInputs()
    #: every limit (planner.limits), derived from the fields above when the scenario is made
    limits: Limits = dataclasses.field(init=False, repr=False)
    #: the whole mission around the planned path (planner.scenario.mission)
    mission: MissionSpec = MissionSpec()
    #: no-fly volumes and obstacles (planner.path.airspace.Volume / Obstacle), local metres
    airspace: tuple = ()
    obstacles: tuple = ()
    #: the aircraft's power model measured by the workflow (a planner.evaluate.energy.PowerModel,
    #: :meth:`with_power_model`); None: no energy is predicted
    power_model: object = None
    #: what the battery may give (planner.limits.BatteryInputs; None: not known, e.g. fuel tanks
    #: read at the flight's start): with a power model, the energy limit derived from it
    battery: BatteryInputs | None = None

    def __post_init__(self):
        # Derived here, once per copy: a copy with other tables (dataclasses.replace) re-derives.
        object.__setattr__(self, "limits", derive_limits(self.constraints, self.aircraft, self.wind, self.export,
                                                         self.terrain, self.flyable_extent_m, self.flyable_polygon_m,
                                                         self.envelope, self.sky,
                                                         self.battery if self.power_model is not None else None))

    # Short names used across the pipeline.
    n_clusters = property(lambda self: self.optimizer.n_clusters)
    local_search_h = property(lambda self: self.optimizer.local_search_h)
    seed = property(lambda self: self.optimizer.seed)
    is_type_ii = property(lambda self: len(self.path.via_points_m) > 0)

    @property
    def flyable_extent_m(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` (m) of the flyable area (see :func:`flyable_extent`):
        the flight check's ``left_map`` limit and the missions' geofence."""
        return flyable_extent(self.path, self.terrain)

    @property
    def flyable_polygon_m(self) -> tuple[tuple[float, float], ...] | None:
        """The flyable polygon's vertices (m, as given, without a closing copy of the first), or
        None when the area is a box (:attr:`flyable_extent_m`)."""
        return flyable_polygon(self.path)

    @property
    def planned_extent_m(self) -> tuple[float, float, float, float]:
        """The flyable area inset by the flight corridor (``limits.planned.corridor_m``): the
        planner keeps its paths in it, so a flight that stays in its corridor never leaves the
        flyable area (as the tracking allowance does for the clearance margin and the ceiling)."""
        return _inset(self.flyable_extent_m, self.limits.planned.corridor_m)

    def risk_terrain(self) -> Terrain:
        """The mesh whose nodes enter f2 (optionally decimated; clearance always uses all)."""
        step = self.terrain_spec.risk_decimate
        return self.terrain.decimated(step) if step > 1 else self.terrain

    def with_measured(self, envelope: EnvelopeInputs | None, sky: SkyInputs = SkyInputs()) -> "Scenario":
        """A copy whose limits follow the aircraft's measured ``envelope`` and the declared sky's
        numbers ``sky`` (planner.limits; limits given in the file stay)."""
        return dataclasses.replace(self, envelope=envelope, sky=sky)

    def with_power_model(self, model, battery: BatteryInputs | None = None) -> "Scenario":
        """A copy that predicts energy with ``model`` (planner.evaluate.energy.PowerModel) and,
        given the ``battery``, holds each path's prediction to it (planner.limit_terms.energy_limit)."""
        return dataclasses.replace(self, power_model=model, battery=battery)

    def with_optimizer(self, **changes) -> "Scenario":
        """A copy with some optimiser settings replaced (validated again)."""
        return dataclasses.replace(self, optimizer=dataclasses.replace(self.optimizer, **changes))


_TABLES = {
    "terrain": TerrainSpec, "path": PathSpec, "constraints": ConstraintSpec,
    "aircraft": AircraftSpec, "optimizer": OptimizerSettings, "wind": WindSpec,
    "selection": SelectionSpec, "export": ExportSpec, "navigation": NavigationSpec, "mission": MissionSpec,
}


def scenario_from_dict(data: dict, source: Path | None = None) -> Scenario:
    """Validate a parsed scenario; errors name the field (the file is added by the loader)."""
    allowed = {"name", "description", "airspace", "obstacle", *_TABLES}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ScenarioError(unknown[0], f"unknown key (allowed: {', '.join(sorted(allowed))})")
    name = _coerce(data.get("name", source.stem if source else "scenario"), str, "name")
    if not name or any(c in name for c in '/\\:*?"<>|') or name.startswith("."):
        raise ScenarioError("name", f"{name!r} cannot be used as a folder name")
    for k in ("terrain", "path"):  # first, so an empty file names the missing tables
        if k not in data:
            raise ScenarioError(k, "table is required")
    parts = {k: _build(cls, data.get(k, {}), k) for k, cls in _TABLES.items()
             if k != "terrain" and k != "path"}
    parts["terrain"] = _build(_TABLES["terrain"], data["terrain"], "terrain")
    base = source.parent if source else Path.cwd()
    try:
        path_table = data["path"] if isinstance(data["path"], dict) else {}
        terrain = parts["terrain"].build(base, name, reach=lambda crs: reach_box_m(path_table, crs))
    except TerrainError as exc:
        raise ScenarioError("terrain", str(exc)) from None
    check_terrain(terrain, parts["terrain"].max_memory_mb)
    check_mission(parts["mission"], terrain)
    check_ceiling(parts["constraints"].ceiling_m)
    planned = planned_limits(parts["constraints"], parts["aircraft"], parts["wind"], terrain)
    # After the terrain: [lat, lon, alt] points need its CRS.
    parts["path"] = _build(_TABLES["path"], resolve_lla(data["path"], terrain), "path")
    if "n_line" not in data["path"]:  # a long route gets more curve points (line_sample_count)
        parts["path"] = _with_route_n_line(parts["path"])
    try:
        _check_geometry(parts["path"], planned, terrain)
    except ScenarioError as exc:
        derived = "tracking_allowance_m" not in data.get("constraints", {}) and parts["wind"].turbulence != "none"
        if derived and "tracking allowance" in exc.problem:
            raise ScenarioError(exc.field, f"{exc.problem}; the allowance is derived from [wind] turbulence = "
                                f"{parts['wind'].turbulence!r} (planner.allowance): set "
                                "constraints.tracking_allowance_m to choose it") from None
        # A box given in lat/lon is named as the user wrote it.
        if exc.field != "path.flyable_area" or "flyable_area_lla" not in data["path"]:
            raise
        x0, x1, y0, y1 = flyable_extent(parts["path"], terrain)
        raise ScenarioError("path.flyable_area_lla", f"on the map x [{x0:.1f}, {x1:.1f}], y [{y0:.1f}, "
                            f"{y1:.1f}] m: {exc.problem}") from None
    parts["airspace"], parts["obstacles"] = airspace_tables.parse(data, terrain, _build)
    scenario = Scenario(name=name, terrain_spec=parts.pop("terrain"), terrain=terrain,
                        description=_coerce(data.get("description", ""), str, "description"),
                        source=source, **parts)
    airspace_tables.check_clear_of_points(scenario)
    return scenario


def _risk_buffer_m(path: PathSpec) -> float:
    """How far inside the terrain a path must stay for f2 to see complete terrain."""
    return path.risk_radius_m if path.risk_model == "radius" else 0.0


def _with_route_n_line(path: PathSpec) -> PathSpec:
    """``path`` with :func:`planner.path.bspline.line_sample_count` curve points (the same 100 for
    every route up to 99 risk radii long, which holds for all built-ins)."""
    length = polyline_length_m([path.start_m, *path.via_points_m, path.goal_m])
    n = line_sample_count(length, path.risk_radius_m)
    return path if n == path.n_line else dataclasses.replace(path, n_line=n)


def flyable_extent(path: PathSpec, terrain: Terrain) -> tuple[float, float, float, float]:
    """``path.flyable_area``, or the terrain extent inset by the risk radius (radius model) or
    the whole terrain (paper model): every point inside sees all nodes within its risk radius."""
    if path.flyable_area:
        polygon = flyable_polygon(path)
        return bounds_m(polygon) if polygon else tuple(float(v) for v in path.flyable_area)
    b = _risk_buffer_m(path)
    return (terrain.x_min_m + b, terrain.x_max_m - b, terrain.y_min_m + b, terrain.y_max_m - b)


def flyable_polygon(path: PathSpec) -> tuple[tuple[float, float], ...] | None:
    """``path.flyable_area`` given as a polygon: its vertices (a closing copy dropped); else None."""
    a = path.flyable_area
    if not a or not isinstance(a[0], tuple):
        return None
    return tuple((float(x), float(y)) for x, y in closed_open(np.asarray(a, float)))


def _check_flyable(path: PathSpec, terrain: Terrain) -> tuple[float, float, float, float]:
    b = _risk_buffer_m(path)
    inner = (terrain.x_min_m + b, terrain.x_max_m - b, terrain.y_min_m + b, terrain.y_max_m - b)
    if inner[0] >= inner[1] or inner[2] >= inner[3]:
        raise ScenarioError("path.risk_radius_m", f"{path.risk_radius_m:g} m leaves no flyable area "
                            f"inside the terrain ({terrain.x_max_m - terrain.x_min_m:g} x "
                            f"{terrain.y_max_m - terrain.y_min_m:g} m)")
    box = flyable_extent(path, terrain)
    if box[0] < inner[0] or box[1] > inner[1] or box[2] < inner[2] or box[3] > inner[3]:
        raise ScenarioError("path.flyable_area", f"must lie inside the terrain inset by the risk radius "
                            f"({b:g} m): x [{inner[0]:g}, {inner[1]:g}], y [{inner[2]:g}, {inner[3]:g}] m")
    return box


def _inset(box, d: float) -> tuple[float, float, float, float]:
    x0, x1, y0, y1 = box
    return (x0 + d, x1 - d, y0 + d, y1 - d)


def _check_geometry(path: PathSpec, con: PlannedLimits, terrain: Terrain) -> None:
    """Cross-field checks that need the terrain and the planned limits ``con``: end and via
    points in the flyable area, above ground."""
    points = [("path.start_m", path.start_m), ("path.goal_m", path.goal_m)]
    points += [(f"path.via_points_m[{i}]", p) for i, p in enumerate(path.via_points_m)]
    if con.ceiling_m <= terrain.z_min_m:
        raise ScenarioError("constraints.ceiling_m", f"{con.ceiling_m:g} m is below the lowest terrain "
                            f"({terrain.z_min_m:.1f} m)")
    box = _check_flyable(path, terrain)
    corridor = con.corridor_m
    x0, x1, y0, y1 = _inset(box, corridor)
    if not (x0 < x1 and y0 < y1):
        raise ScenarioError("constraints.corridor_half_width_m", f"{corridor:g} m leaves no room inside the "
                            f"flyable area x [{box[0]:g}, {box[1]:g}], y [{box[2]:g}, {box[3]:g}] m")
    polygon = flyable_polygon(path)
    for where, (x, y, z) in points:
        sd = point_signed_distance_m(x, y, polygon) if polygon else -math.inf
        if sd > -corridor:
            raise ScenarioError(where, f"({x:g}, {y:g}) is not {corridor:g} m (the flight corridor) inside the "
                                f"flyable polygon (path.flyable_area): {abs(sd):.1f} m "
                                f"{'inside' if sd < 0 else 'outside'} its boundary")
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise ScenarioError(where, f"({x:g}, {y:g}) is not {corridor:g} m (the flight corridor) inside the "
                                f"flyable area x [{box[0]:g}, {box[1]:g}], y [{box[2]:g}, {box[3]:g}] m "
                                "(path.flyable_area)")
        ground = float(terrain.height_m(x, y))
        if z < ground + con.planned_clearance_m:
            raise ScenarioError(where, f"altitude {z:g} m is below terrain + margin + tracking allowance "
                                f"({ground:.1f} + {con.clearance_margin_m:g} + {con.ground_allowance_m:g} m)")
        if z > con.planned_ceiling_m:
            raise ScenarioError(where, f"altitude {z:g} m is above the ceiling - tracking allowance "
                                f"({con.ceiling_m:g} - {con.tracking_allowance_m:g} m)")


def load_scenario(path) -> Scenario:
    """Read and validate one scenario file; any problem raises a one-line :class:`ScenarioError`."""
    path = Path(path)
    try:
        if path.stat().st_size > MAX_SCENARIO_BYTES:
            raise ScenarioError(None, f"{path.stat().st_size} bytes, above the cap of "
                                f"{MAX_SCENARIO_BYTES} bytes for a scenario file", path)
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(None, "file not found", path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(None, f"cannot read ({exc})", path) from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(None, f"not valid TOML ({exc})", path) from None
    except RecursionError:  # tomllib recurses once per level of [[[...]]] or {a={b=...}}
        raise ScenarioError(None, "not valid TOML (nested too deeply)", path) from None
    try:
        return scenario_from_dict(data, path)
    except ScenarioError as exc:
        raise exc.in_file(path) from None
