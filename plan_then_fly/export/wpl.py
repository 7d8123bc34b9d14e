"""Plain-text ``QGC WPL 110`` mission files (QGroundControl, Mission Planner, MAVProxy).

One line per MAVLink ``MISSION_ITEM``, tab-separated: index, current, frame, command,
param1-4, latitude, longitude, altitude, autocontinue.  Item 0 is the home position (the start's
latitude/longitude at the ground height there), as ArduPilot ground stations expect; the
waypoints follow as ``MAV_CMD_NAV_WAYPOINT`` in ``MAV_FRAME_GLOBAL`` (altitude above mean sea
level).  Degrees are written with 9 decimals (0.1 mm), altitudes with 3.
"""

from __future__ import annotations

import numpy as np

from plan_then_fly.export.qgc_plan import MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL

HEADER = "QGC WPL 110"


def _line(index: int, current: int, lat: float, lon: float, alt: float) -> str:
    fields = [str(index), str(current), str(MAV_FRAME_GLOBAL), str(MAV_CMD_NAV_WAYPOINT),
              "0", "0", "0", "0", f"{lat:.9f}", f"{lon:.9f}", f"{alt:.3f}", "1"]
    return "\t".join(fields)


def wpl_text(points: np.ndarray, home: np.ndarray) -> str:
    """``points (k, 3)`` and ``home (3,)``: latitude, longitude (deg), altitude AMSL (m)."""
    lines = [HEADER, _line(0, 1, *(float(v) for v in home))]
    lines += [_line(i + 1, 0, float(la), float(lo), float(al)) for i, (la, lo, al) in enumerate(points)]
    return "\n".join(lines) + "\n"
