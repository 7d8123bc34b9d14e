"""map.png and profiles.png of a scenario without a feasible path: the least-violating path the
planner evaluated, with the stretches that break each limit drawn over it in that limit's colour
(:mod:`.violations` finds them) and the worst value of each violated limit marked."""

from __future__ import annotations

from pathlib import Path

import matplotlib.patheffects as pe
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from plan_then_fly.report.figures import KM, along_of, figure, point_at, save_png
from plan_then_fly.report.fmt import number
from plan_then_fly.report.terrain_map import ends, no_fly, terrain_image

PATH_COLOUR = "#1f77b4"
#: constraint -> (colour, legend text of a stretch breaking it)
STRETCH = {
    "clearance": ("red", "below terrain + margin + allowance"),
    "ceiling": ("darkviolet", "above ceiling - allowance"),
    "extent": ("darkorange", "outside the flyable area (less the corridor)"),
    "turn_radius": ("magenta", "turn tighter than the least radius"),
    "climb_angle": ("deepskyblue", "climb steeper than the limit"),
    "descent_angle": ("teal", "descent steeper than the limit"),
}
SHARP = ("black", "segment angle below the limit")
CROSSING = ("black", "ground track crosses itself")
KEEP = (PATH_COLOUR, "darkviolet", "darkorange", "magenta", "deepskyblue", "teal")


def _masked(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``values`` with NaN outside ``mask`` (matplotlib breaks the line there)."""
    return np.where(mask, values, np.nan)


#: constraint -> its worst value in words
WORST = {"clearance": "least clearance", "ceiling": "highest altitude", "extent": "farthest outside",
         "turn_angle": "least segment angle", "turn_radius": "least turn radius",
         "climb_angle": "steepest climb", "descent_angle": "steepest descent",
         "end_turn": "goal's loiter circle farthest outside", "airspace": "deepest into a volume",
         "energy": "predicted energy"}


def _worst_text(check) -> str:
    # two lines: one long line widened the legend until the map's axis labels fell off the figure
    return (f"{WORST.get(check.name, check.name)}:\n{number(check.worst)} {check.unit} "
            f"at {number(check.along_m / KM, 3, 2)} km")


def violation_map(scenario, v, path: Path, title: str) -> None:
    """Plan view: terrain (contours, no-fly shading), start/goal/via points, the path, its
    violating stretches and the place of each violated limit's worst value."""
    save_png(violation_figure(scenario, v, title), path, KEEP)


def violation_figure(scenario, v, title: str):
    """The Figure of :func:`violation_map`."""
    fig = figure(10.6, 6.6)   # the map, its colourbar and the two-line legend side by side
    ax = fig.add_subplot()
    fig.colorbar(terrain_image(ax, scenario.terrain), ax=ax, label="terrain elevation (m ASL)",
                 shrink=0.8, pad=0.01)
    handles = no_fly(ax, scenario)
    x, y = v.xyz_m[:, 0] / KM, v.xyz_m[:, 1] / KM
    ax.plot(x, y, "-", color=PATH_COLOUR, lw=2.2, zorder=3,
            path_effects=[pe.Stroke(linewidth=4, foreground="white"), pe.Normal()])
    handles.append(Line2D([], [], color=PATH_COLOUR, lw=2.2, label="least-violating path"))
    drawn = [name for name, mask in v.bad.items() if mask.any()]
    for i, name in enumerate(drawn):  # each narrower than the one before: overlaps stay visible
        colour, text = STRETCH[name]
        width = 4.0 + 3.0 * (len(drawn) - 1 - i)
        ax.plot(_masked(x, v.bad[name]), _masked(y, v.bad[name]), "-", color=colour, lw=width,
                zorder=3.5 + 0.01 * i, solid_capstyle="butt")
        handles.append(Line2D([], [], color=colour, lw=4, label=text))
    if len(v.sharp_m):
        ax.plot(v.sharp_m[:, 0] / KM, v.sharp_m[:, 1] / KM, "X", color=SHARP[0], mec="white", ms=9,
                zorder=5)
        handles.append(Line2D([], [], ls="", marker="X", color=SHARP[0], mec="white", label=SHARP[1]))
    if len(v.crossings_m):
        ax.plot(v.crossings_m[:, 0] / KM, v.crossings_m[:, 1] / KM, "P", color=CROSSING[0],
                mec="white", ms=10, zorder=5)
        handles.append(Line2D([], [], ls="", marker="P", color=CROSSING[0], mec="white",
                              label=CROSSING[1]))
    for check in v.checks:
        if check.violated and np.isfinite(check.along_m) and check.name != "self_crossing":
            q = point_at(v.xyz_m, check.along_m)
            colour = STRETCH.get(check.name, SHARP)[0]
            ax.plot(q[0] / KM, q[1] / KM, "o", color=colour, mec="k", ms=9, mew=1.5, zorder=6)
            handles.append(Line2D([], [], ls="", marker="o", color=colour, mec="k", mew=1.5,
                                  label=_worst_text(check)))
    ends(ax, scenario)
    handles += ax.get_legend_handles_labels()[0]
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_title(title)
    return fig


def _limit_lines(ax, scenario, s_km, ground) -> None:
    c = scenario.limits.planned
    a = c.planned_clearance_m - c.clearance_margin_m  # the tracking allowance
    ax.fill_between(s_km, ground.min() - 1e3, ground, color="tan", alpha=0.8, lw=0, label="terrain")
    ax.plot(s_km, ground + c.clearance_margin_m, "--", color="saddlebrown", lw=1,
            label=f"terrain + margin ({c.clearance_margin_m:g} m)")
    if a > 0:
        ax.plot(s_km, ground + c.planned_clearance_m, ":", color="saddlebrown", lw=1.3,
                label=f"terrain + margin + allowance ({c.planned_clearance_m:g} m)")
        ax.axhline(c.planned_ceiling_m, color="crimson", ls=":", lw=1.3, zorder=5,
                   label=f"ceiling - allowance ({c.planned_ceiling_m:g} m)")
    ax.axhline(c.ceiling_m, color="crimson", lw=1.6, zorder=5, label=f"ceiling {c.ceiling_m:g} m")


def violation_profile(scenario, v, path: Path, title: str) -> None:
    """Altitude against along-track distance: terrain, terrain + margin (+ allowance), ceiling
    (- allowance), the path, the gaps below the clearance limit and above the ceiling limit
    filled, other violating stretches drawn over the path, each worst value marked."""
    c = scenario.limits.planned
    s, z, ground = v.along_m / KM, v.xyz_m[:, 2], v.ground_m
    fig = figure(10.0, 4.4)
    ax = fig.add_subplot()
    _limit_lines(ax, scenario, s, ground)
    ax.plot(s, z, "-", color=PATH_COLOUR, lw=2, zorder=4, label="least-violating path")
    if "clearance" in v.bad and v.bad["clearance"].any():
        ax.fill_between(s, z, ground + c.planned_clearance_m, where=v.bad["clearance"], color="red",
                        alpha=0.35, lw=0, label=STRETCH["clearance"][1])
    if v.bad.get("ceiling", np.zeros(1, bool)).any():
        ax.fill_between(s, c.planned_ceiling_m, z, where=v.bad["ceiling"], color="darkviolet",
                        alpha=0.35, lw=0, label=STRETCH["ceiling"][1])
    for name, mask in v.bad.items():
        if name not in ("clearance", "ceiling") and mask.any():
            ax.plot(s, _masked(z, mask), "-", color=STRETCH[name][0], lw=5, alpha=0.75, zorder=4.5,
                    label=STRETCH[name][1])
    if len(v.sharp_m):
        ax.plot(v.sharp_along_m / KM, v.sharp_m[:, 2], "X", color=SHARP[0], mec="white", ms=9,
                zorder=6, label=SHARP[1])
    for via in scenario.path.via_points_m:
        ax.plot(along_of(v.xyz_m, via) / KM, via[2], "D", color="yellow", mec="k", ms=7, zorder=6,
                label="via point")
    if len(v.crossings_m):
        ax.plot(v.crossings_along_m / KM, np.interp(v.crossings_along_m, v.along_m, z), "P",
                color=CROSSING[0], mec="white", ms=10, zorder=6, label=CROSSING[1])
    for check in v.checks:
        if check.violated and np.isfinite(check.along_m) and check.name != "self_crossing":
            ax.plot(check.along_m / KM, np.interp(check.along_m, v.along_m, z), "o",
                    color=STRETCH.get(check.name, SHARP)[0], mec="k", ms=8, mew=1.5, zorder=7,
                    label=_worst_text(check))
    lo = min(ground.min(), z.min()) - 20.0
    hi = max(c.ceiling_m, z.max(), ground.max() + c.planned_clearance_m)
    ax.set_ylim(lo, hi + 0.08 * (hi - lo))
    ax.set_xlim(s[0], s[-1])
    ax.xaxis.set_major_locator(MaxNLocator(8))
    ax.grid(alpha=0.3)
    ax.set_xlabel("along track (km)")
    ax.set_ylabel("altitude (m ASL)")
    handles, names = ax.get_legend_handles_labels()
    seen = dict(zip(names, handles))
    fig.legend(seen.values(), seen.keys(), loc="outside right upper", fontsize=8)
    ax.set_title(title, fontsize=10)
    save_png(fig, path, KEEP)
