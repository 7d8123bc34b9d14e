"""dispersion.png: what the Monte Carlo flights in wind did, per candidate.

Top: the fan of flown tracks over the terrain (every run, thin, in the candidate's colour), in
map.png's style (km, the same terrain colours and no-fly shading, :mod:`.terrain_map`).
Below, one panel per candidate: the 5-95 % band of the flown altitude over the runs against the
distance along the planned path (km), with terrain + clearance margin under the planned path and
the ceiling, all as heights above the planned path (metres of dispersion beside hundreds of
relief), titled with the success fraction.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.lines import Line2D

from plan_then_fly.report.phases import along_offsets_m
from plan_then_fly.report.figures import KM, colours, figure, horizontal_distance_m, save_png
from plan_then_fly.report.terrain_map import ends, no_fly, terrain_image

FILE = "dispersion.png"
BAND = (5.0, 95.0)       # percentiles of the flown altitude over the runs
GRID_M = 20.0            # along-track spacing of the band


def altitude_band(runs, length_m: float, offset_m: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(along-track grid, low, high) of the flown altitude over `runs` (BAND percentiles of the
    runs' altitudes interpolated onto a GRID_M grid over [0, length_m]), each run only up to
    where it ended: held beyond, a capture 30 m before the goal read as a climb of metres above
    the plan's final descent.  Grid points beyond every run's end are left out.  ``offset_m``:
    the runs' along-track less the planned path's (a whole mission, :func:`.phases.along_offset_m`)."""
    s = np.arange(0.0, length_m + GRID_M, GRID_M)
    z = []
    left = np.nan if offset_m else None     # a climb-out before the path: no band there
    for r in runs:
        order = np.argsort(r.track_along_m, kind="stable")
        z.append(np.interp(s, r.track_along_m[order] - offset_m, r.track_xyz_m[order, 2], left=left, right=np.nan))
    z = np.array(z)
    flown = ~np.isnan(z).all(axis=0)
    lo, hi = np.nanpercentile(z[:, flown], BAND, axis=0)
    return s[flown], lo, hi


def write(outcome, folder: Path) -> str:
    """Draw dispersion.png into `folder`; returns its file name."""
    s, p = outcome.scenario, outcome.plan
    labels = list(p.labels)
    colour_of = colours(labels)
    # opaque 60 % tints, kept exact in the palette: a translucent fill was dithered into dots
    tint = {lab: tuple(0.6 * np.asarray(c[:3]) + 0.4) for lab, c in colour_of.items()}
    by_label = {label: [r for r in outcome.montecarlo if r.label == label] for label in labels}
    offsets = along_offsets_m(outcome)
    n = len(labels)
    fig = figure(9.0, 4.0 + 1.6 * n)
    grid = fig.add_gridspec(n + 2, 1)
    fan_plot(fig.add_subplot(grid[:2, 0]), s, by_label, colour_of)
    t = s.terrain
    margin, ceiling = s.constraints.clearance_margin_m, s.constraints.ceiling_m
    for k, label in enumerate(labels):
        ax = fig.add_subplot(grid[k + 2, 0])
        track = p.track[k]
        along = horizontal_distance_m(track)
        # Heights relative to the plan, so metres of dispersion show beside hundreds of relief.
        floor = t.height_m(track[:, 0], track[:, 1]) + margin - track[:, 2]
        ax.plot(along / KM, floor, color="saddlebrown", lw=1.0, label="terrain + margin")
        ax.plot(along / KM, ceiling - track[:, 2], color="red", lw=1.0, ls="--", label="ceiling")
        ax.axhline(0.0, color="black", lw=0.8, label="planned", zorder=3)   # over the band
        runs, span = by_label[label], 10.0
        if runs:
            g, lo, hi = altitude_band(runs, along[-1], offsets.get(label, 0.0))
            z_plan = np.interp(g, along, track[:, 2])
            ax.fill_between(g / KM, lo - z_plan, hi - z_plan, color=tint[label], lw=0,
                            label="flown 5-95 %")
            span = max(span, 2.0 * float(np.max(np.abs(np.r_[lo - z_plan, hi - z_plan]))))
            ok = sum(r.flown_feasible for r in runs)
            ax.set_title(f"{label}: {ok}/{len(runs)} runs flown-feasible", fontsize=9, loc="left")
        ax.set_ylim(-span, span)
        ax.set_ylabel("z - planned (m)", fontsize=8)
    ax.set_xlabel("distance along the planned path (km)")
    # below the panels: inside the first one the legend covered its band's and ceiling's top right
    handles, names = fig.axes[-len(labels)].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=4, fontsize=8)
    save_png(fig, Path(folder) / FILE, keep=[*colour_of.values(), *tint.values()])
    return FILE


def fan_plot(ax, scenario, by_label: dict, colour_of: dict) -> None:
    """The flown tracks of every run (``by_label``: label -> runs) over map.png's terrain, in km."""
    fig = ax.figure
    fig.colorbar(terrain_image(ax, scenario.terrain), ax=ax, label="terrain elevation (m ASL)",
                 shrink=0.9, pad=0.01)
    handles = no_fly(ax, scenario)
    for label, runs in by_label.items():
        for r in runs:
            ax.plot(r.track_xyz_m[:, 0] / KM, r.track_xyz_m[:, 1] / KM, color=colour_of[label], lw=0.6,
                    alpha=0.8)
    ends(ax, scenario)
    handles += [Line2D([], [], color=colour_of[label], lw=2, label=label) for label in by_label]
    handles += ax.get_legend_handles_labels()[0]
    ax.legend(handles=handles, loc="upper right", bbox_to_anchor=(-0.3, 1.0), fontsize=8)  # the empty left
    ax.set(aspect="equal", xlabel="x east (km)", ylabel="y north (km)")
    runs = "sequentially stopped" if scenario.wind.runs == "auto" else scenario.wind.runs
    fig.suptitle(f"{scenario.name}: {runs} flights per candidate in wind "
                 f"({scenario.wind.turbulence} turbulence)")   # over the figure: the legend shifts the map
