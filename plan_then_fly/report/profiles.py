"""profiles.png (altitude along each path) and tracking.png (flown minus planned, per candidate).

One panel per candidate on shared axes (km along track, one terrain baseline), so that panels
compare at a glance; each panel is titled in its candidate's colour.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.ticker import MaxNLocator

from plan_then_fly.report import airspace
from plan_then_fly.report.fmt import number
from plan_then_fly.report.figures import (
    KM, along_of, densify, figure, horizontal_distance_m, save_png,
)


def grid(n: int) -> tuple[int, int]:
    """(rows, columns) of a panel grid for ``n`` panels."""
    cols = 1 if n <= 1 else 2 if n <= 4 else 3
    return max(1, math.ceil(n / cols)), cols


def _panels(n: int, w_in: float, h_in: float, sharey: bool = True):
    rows, cols = grid(max(n, 1))
    fig = figure(w_in * cols, h_in * rows + 0.6)
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=sharey)
    for ax in axes.flat[n:]:
        ax.set_axis_off()
    return fig, list(axes.flat)


def _panel_title(ax, label, colour, recommended, extra: str = "", size: float = 10,
                 noun: bool = True) -> None:
    star = " (recommended)" if label == recommended else ""
    word = "candidate " if noun else ""
    ax.set_title(f"{word}{label}{star}{extra}", color=colour, fontsize=size, weight="bold")


def _profile_panel(ax, scenario, label, xyz, s, ground, base, colour, big, flown, at, offset_m=0.0) -> None:
    """One candidate's profile (see :func:`profiles_plot`); ``at``: closest approach, m along;
    ``offset_m``: the flight's along-track less the planned curve's (:func:`.phases.along_offset_m`)."""
    c = scenario.constraints
    ax.fill_between(s / KM, base, ground, color="tan", alpha=0.8, lw=0, label="terrain")
    ax.plot(s / KM, ground + c.clearance_margin_m, "--", color="saddlebrown", lw=1,
            label=f"terrain + margin ({c.clearance_margin_m:g} m)")
    along = horizontal_distance_m(xyz)
    ax.plot(along / KM, xyz[:, 2], "-", color=colour, lw=3 if big else 2, label="planned", zorder=3)
    if flown is not None:
        ax.plot((flown["along_track_m"] - offset_m) / KM, flown["z_m"], "--", color="k", lw=0.9, dashes=(3, 2),
                label="flown (JSBSim)", zorder=4)
    # the ceiling on top of everything: paths that fly at it must not hide it
    ax.axhline(c.ceiling_m, color="crimson", lw=1.6, zorder=5, label=f"ceiling {c.ceiling_m:.0f} m")
    for v in scenario.path.via_points_m:
        ax.plot(along_of(xyz, v) / KM, v[2], "D", color="yellow", mec="k", ms=7, zorder=6,
                label="via point")
    if np.isfinite(at):
        ax.plot(at / KM, np.interp(at, along, xyz[:, 2]), "o", color=colour, mec="k", ms=7,
                zorder=6, label="closest approach en route")
    ax.xaxis.set_major_locator(MaxNLocator(6))
    ax.grid(alpha=0.3)
    ax.set_ylim(base, c.ceiling_m + 0.08 * (c.ceiling_m - base))


def _charge_axis(ax, flown, store, offset_m: float = 0.0) -> None:
    """The flight's state of charge (%) against along-track distance on a twin axis of ``ax``."""
    soc = 100.0 * (1.0 - flown["energy_drawn_wh"] / store.capacity_wh)
    twin = ax.twinx()
    twin.plot((flown["along_track_m"] - offset_m) / KM, soc, "-", color="seagreen", lw=1.2, label="state of charge (flown)")
    floor = 100.0 * (1.0 - store.usable_fraction + store.reserve_fraction)
    twin.axhline(floor, color="seagreen", ls=":", lw=1.2, label=f"lowest charge at the end ({floor:.0f} %)")
    twin.set_ylim(0.0, 105.0)
    twin.set_ylabel("charge (%)", color="seagreen", fontsize=8)
    twin.tick_params(axis="y", colors="seagreen", labelsize=7)
    handles, names = twin.get_legend_handles_labels()
    for h, n in zip(handles, names):     # into the figure legend, gathered from the main axes
        ax.plot([], [], color=h.get_color(), ls=h.get_linestyle(), lw=h.get_linewidth(), label=n)


def profiles_plot(scenario, labels, samples, tables: dict, path: Path, colour_of: dict,
                  recommended=None, closest: dict | None = None, title: str = "", store=None,
                  offsets_m: dict | None = None) -> None:
    """Per path: planned and flown altitude, terrain under the planned path (one baseline for all
    panels), terrain + margin, the ceiling drawn above the paths, via points and the closest
    terrain approach en route, against along-track distance in km; with a finite energy
    ``store`` (flightcheck.energy.EnergyStore) the flight's state of charge on a right-hand axis
    (100 % x (1 - energy drawn / capacity)) and the lowest it may end at (unusable + reserve).
    ``offsets_m`` (label -> m, :func:`.phases.along_offsets_m`) puts a whole mission's flight on the
    planned curve's distance: the climb-out before the join, the end beyond the goal."""
    offsets_m = offsets_m or {}
    grounds = [(s, scenario.terrain.height_m(d[:, 0], d[:, 1])) for d, s in map(densify, samples)]
    base = min((g.min() for _, g in grounds), default=0.0) - 20.0
    fig, axes = _panels(len(labels), 4.4, 2.7)
    for ax, label, xyz, (s, ground) in zip(axes, labels, samples, grounds):
        _profile_panel(ax, scenario, label, xyz, s, ground, base, colour_of[label],
                       label == recommended, tables.get(label), (closest or {}).get(label, math.nan),
                       offsets_m.get(label, 0.0))
        airspace.profile_marks(ax, scenario, xyz)
        _panel_title(ax, label, colour_of[label], recommended)
        if store is not None and math.isfinite(store.capacity_wh) and label in tables:
            _charge_axis(ax, tables[label], store, offsets_m.get(label, 0.0))
    for ax in list(axes)[:len(labels)]:
        ax.set_xlabel("along track (km)")
        ax.set_ylabel("altitude (m ASL)")
        ax.label_outer()
        ax.tick_params(labelbottom=True)  # km ticks on every panel, not only the bottom row
    if labels:
        handles, names = list(axes)[0].get_legend_handles_labels()
        seen = dict(zip(names, handles))
        fig.legend(seen.values(), seen.keys(), loc="outside lower center",
                   ncol=min(len(seen), 4), fontsize=8)
    fig.suptitle(title or f"{scenario.name}: altitude profiles")
    save_png(fig, path, colour_of.values())


def tracking_plot(scenario, labels, tables: dict, path: Path, colour_of: dict,
                  recommended=None) -> None:
    """Per flown candidate: cross-track and vertical error against along-track distance, with the
    tracking allowances the planner kept inside the ceiling (above the plan, ``allowance_m``) and
    above terrain + margin (below it, ``ground_allowance_m``; the two differ where the allowance
    is derived from turbulence, which grows with height) shaded, and the flight check's corridor
    half-width, the cross-track limit, dotted."""
    allowance, below = scenario.limits.planned.allowance_m, scenario.limits.planned.ground_allowance_m
    flown = [lab for lab in labels if lab in tables]
    worst = max(float(max(tables[l]["xtrack_m"].abs().max(), tables[l]["vertical_err_m"].abs().max()))
                for l in flown)
    scale = allowance if allowance > 0 else 1.0  # an allowance of 0 still needs an axis
    corridor = scenario.limits.planned.corridor_m   # the cross-track limit of the flight check
    lim = max(2.0 * scale, min(1.1 * worst, 10.0 * scale))  # beyond: clipped
    # the axis stretches to the corridor only for errors of at least about half of it: always
    # stretched, a calm flight's sub-metre errors became a line (+-28.75 m for a 25 m corridor);
    # off the axis the corridor is named in the legend
    corridor_on_axis = corridor <= 2.0 * lim
    if corridor_on_axis:
        lim = max(lim, 1.15 * corridor)
    fig, axes = _panels(len(flown), 4.4, 2.4)
    for ax, label in zip(axes, flown):
        f = tables[label]
        s = f["along_track_m"] / KM
        if allowance > 0 or below > 0:
            band = (f"vertical allowance +-{allowance:g} m" if below == allowance
                    else f"vertical allowance -{below:g} / +{allowance:g} m")
            ax.axhspan(-below, allowance, color="0.88", lw=0, label=band)
        # the band is the vertical error's; the cross-track one is judged against the corridor
        for sign in (1.0, -1.0) if corridor_on_axis else ():
            ax.axhline(sign * corridor, color=colour_of[label], ls=":", lw=1.0,
                       label=f"corridor +-{corridor:g} m (cross-track limit)" if sign > 0 else None)
        ax.plot(s, f["xtrack_m"], "-", color=colour_of[label], lw=1.2,
                label="cross-track (+ right)" + ("" if corridor_on_axis else
                                                 f"; limit: corridor +-{corridor:g} m, off the axis"))
        ax.plot(s, f["vertical_err_m"], "--", color="k", lw=1.0, label="vertical (flown - planned)")
        xt, vt = f["xtrack_m"].abs().max(), f["vertical_err_m"].abs().max()
        note = (f": max {number(xt, 2, max_decimals=1)} m across, {number(vt, 2, max_decimals=1)} m "
                "vertical" + (" (clipped)" if max(xt, vt) > lim else ""))
        _panel_title(ax, label, colour_of[label], recommended, note, size=8.5, noun=False)
        ax.set_ylim(-lim, lim)
        ax.xaxis.set_major_locator(MaxNLocator(6))
        ax.grid(alpha=0.3)
        ax.set_xlabel("along track (km)")
        ax.set_ylabel("error (m)")
        ax.label_outer()
        ax.tick_params(labelbottom=True)  # km ticks on every panel, not only the bottom row
    handles, names = list(axes)[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=2, fontsize=8)
    fig.suptitle(f"{scenario.name}: tracking error in JSBSim (the curve's colour is the candidate)")
    save_png(fig, path, colour_of.values())
