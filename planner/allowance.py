"""The tracking allowance and flight corridor that the declared turbulence needs (issue 9 item 4).

A scenario that leaves ``constraints.tracking_allowance_m`` out gets it from its ``[wind]``
turbulence: in calm air :data:`CALM_ALLOWANCE_M`; in turbulence the measured vertical dispersion
of flights (:data:`VERTICAL_DISPERSION_M`) plus the waypoint legs' share
(:data:`WAYPOINT_SHARE_M`, the legs may deviate this much from the curve; :mod:`planner.waypoints`).
JSBSim keys its MIL-spec turbulence to the height above sea level, and the dispersion grows
with it, so the table is read at the height where each side binds (linear between the measured
heights, the nearest measured height outside them): ``tracking_allowance_m`` below the ceiling
at the ceiling; ``clearance_allowance_m`` above terrain + margin at the highest such a path
flies (the highest terrain + margin + allowance, at most the ceiling): a path that rides the
margin along a low valley keeps this larger allowance too (conservative).  The corridor left out
is 5 x the horizontal need: the calm allowance or the measured cross-track dispersion, whichever
is larger (:data:`CROSS_TRACK_DISPERSION_M`).

Measured (load average 4-6 on 2 cores; 60 flights a cell: five ~3 km curves x 12 seeded runs in
5 m/s from any direction; per flight the largest |vertical| / cross-track error against the
curve; p95 over the flights) with
``python benchmarks/bench_dispersion.py --runs 12 --heights 300 400 600 1000`` (about 12 min
at that load) on the TECS
autopilot of 2026-12-14 (re-measure when the autopilot changes)::

    level     h ASL  ok     |v| max p50/p95/p99 m   xt max p50/p95/p99 m   max bank
    none       400    5/5      0.1/1.0/1.2            3.9/5.1/5.2          33.3   (steady 5 m/s)
    light      300   60/60     0.7/1.5/1.7            4.0/5.3/5.4          36.5
    light      400   60/60     1.0/5.7/7.1            4.0/5.3/5.4          36.4
    light      600   60/60     2.0/15.4/21.3          4.0/5.3/5.5          35.9
    light     1000   60/60     2.4/17.5/27.3          4.0/5.4/5.5          36.0
    moderate   300   60/60     1.4/12.0/13.1          4.0/5.3/5.5          36.0
    moderate   400   60/60     1.9/21.6/23.7          4.0/5.3/5.5          36.0
    moderate   600   54/60    11.0/48.0/54.8          4.0/5.4/5.6          35.5
    moderate  1000   55/60    14.1/56.4/75.2          4.0/5.4/5.6          35.6
    severe     300   60/60     5.2/43.6/47.6          4.0/5.4/5.6          35.5
    severe     400   51/60    19.1/68.8/91.4          4.0/5.6/7.3          37.6
    severe     600   36/60    73.7/173.9/220.8        4.7/8.3/12.6         38.8
    severe    1000   28/60   111.4/309.7/394.2        5.1/11.4/29.0        56.2   (path lost)

The dispersion rises steeply from 300 to 600 m because JSBSim's MIL-F-8785C model blends its
low-altitude form (below 1000 ft) into the high-altitude one (above 2000 ft).  Severe
turbulence leaves allowances of 46-312 m that no built-in scenario can hold: loading one with it
fails, naming the derived allowance (it is not flyable with today's autopilot).
"""

from __future__ import annotations

import numpy as np

#: The allowance in calm air: half for the waypoint legs, half for the autopilot.
CALM_ALLOWANCE_M = 5.0
#: The legs' share of the allowance: the waypoint tolerance is at most this (ExportSpec).
WAYPOINT_SHARE_M = 0.5 * CALM_ALLOWANCE_M
#: level -> ((height above the terrain m, p95 of the per-flight largest |vertical error| m), ...):
#: the default turbulence ([wind] turbulence_model = "agl", flightcheck.turbulence)
VERTICAL_DISPERSION_M = {
    "light": ((50.0, 1.3), (150.0, 1.3), (300.0, 3.1), (600.0, 37.6)),
    "moderate": ((50.0, 3.6), (150.0, 5.1), (300.0, 18.9), (600.0, 87.0)),
    "severe": ((50.0, 43.6), (150.0, 68.8), (300.0, 173.9), (600.0, 309.7)),
}
#: the same for JSBSim's own turbulence (turbulence_model = "jsbsim"), keyed to the height above
#: sea level (measured on the TECS autopilot of 2026-12-14 with --model jsbsim --runs 12)
VERTICAL_DISPERSION_ASL_M = {
    "light": ((300.0, 1.5), (400.0, 5.7), (600.0, 15.4), (1000.0, 17.5)),
    "moderate": ((300.0, 12.0), (400.0, 21.6), (600.0, 48.0), (1000.0, 56.4)),
    "severe": ((300.0, 43.6), (400.0, 68.8), (600.0, 173.9), (1000.0, 309.7)),
}
#: level -> p95 of the per-flight largest cross-track error (m), the largest over the heights
#: and both models
CROSS_TRACK_DISPERSION_M = {"light": 5.4, "moderate": 5.4, "severe": 11.4}


def vertical_dispersion_m(turbulence: str, height_m: float, model: str = "agl") -> float:
    """The measured p95 vertical dispersion of ``turbulence`` at ``height_m`` (above the
    terrain for ``model`` "agl", above sea level for "jsbsim"; 0 when calm)."""
    if turbulence == "none":
        return 0.0
    table = VERTICAL_DISPERSION_M if model == "agl" else VERTICAL_DISPERSION_ASL_M
    h, d = np.array(table[turbulence]).T
    return float(np.interp(height_m, h, d))


def tracking_allowance_m(turbulence: str, height_m: float, model: str = "agl") -> float:
    """The allowance a path flying at ``height_m`` needs: the calm value, or the dispersion
    there + the legs' share, whichever is larger."""
    if turbulence == "none":
        return CALM_ALLOWANCE_M
    return max(CALM_ALLOWANCE_M, round(vertical_dispersion_m(turbulence, height_m, model) + WAYPOINT_SHARE_M, 1))


def ceiling_allowance_m(turbulence: str, ceiling_m: float, terrain_min_m: float, model: str = "agl") -> float:
    """The derived ``tracking_allowance_m`` below the ceiling: at the ceiling's largest height
    above the terrain, ceiling - the lowest terrain (conservative: the path may never cross it),
    or at the ceiling above sea level for JSBSim's model."""
    return tracking_allowance_m(turbulence, ceiling_m - terrain_min_m if model == "agl" else ceiling_m, model)


def clearance_allowance_m(turbulence: str, ceiling_m: float, margin_m: float, terrain_min_m: float,
                          terrain_max_m: float, model: str = "agl") -> float:
    """The derived allowance above terrain + margin: the dispersion where a path at the clearance
    limit flies, margin + this allowance above the ground (JSBSim's model: terrain max + margin +
    allowance above sea level), at most the ceiling; solved by iterating (the table rises slower
    than 1:1)."""
    def height(a):
        if model == "agl":
            return min(ceiling_m - terrain_min_m, margin_m + a)
        return min(ceiling_m, terrain_max_m + margin_m + a)

    a = tracking_allowance_m(turbulence, height(0.0), model)
    for _ in range(4):
        a = tracking_allowance_m(turbulence, height(a), model)
    return a


def corridor_half_width_m(turbulence: str, explicit_allowance_m: float | None) -> float:
    """The derived corridor: 5 x the horizontal need, at least 10 m.  The need is an explicit
    allowance when the file gives one (as before turbulence was declared), else the calm
    allowance or the measured cross-track dispersion, the larger (25 m in calm air)."""
    if explicit_allowance_m is not None:
        need = explicit_allowance_m
    else:
        need = max(CALM_ALLOWANCE_M, CROSS_TRACK_DISPERSION_M.get(turbulence, 0.0))
    return max(5.0 * need, 10.0)
