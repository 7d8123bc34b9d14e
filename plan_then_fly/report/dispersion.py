"""dispersion.png: what the Monte Carlo flights in wind did, per candidate.

Top: the fan of flown tracks over the terrain (every run, thin, in the candidate's colour).
Below, one panel per candidate: the 5-95 % band of the flown altitude over the runs against the
distance along the planned path, with terrain + clearance margin under the planned path and the
ceiling, all as heights above the planned path (metres of dispersion beside hundreds of relief),
titled with the success fraction.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from plan_then_fly.report.figures import colours, figure, horizontal_distance_m, save_png

FILE = "dispersion.png"
BAND = (5.0, 95.0)       # percentiles of the flown altitude over the runs
GRID_M = 20.0            # along-track spacing of the band


def altitude_band(runs, length_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(along-track grid, low, high) of the flown altitude over `runs` (BAND percentiles of the
    runs' altitudes interpolated onto a GRID_M grid over [0, length_m])."""
    s = np.arange(0.0, length_m + GRID_M, GRID_M)
    z = []
    for r in runs:
        order = np.argsort(r.track_along_m, kind="stable")
        z.append(np.interp(s, r.track_along_m[order], r.track_xyz_m[order, 2]))
    lo, hi = np.percentile(np.array(z), BAND, axis=0)
    return s, lo, hi


def write(outcome, folder: Path) -> str:
    """Draw dispersion.png into `folder`; returns its file name."""
    s, p = outcome.scenario, outcome.plan
    labels = list(p.labels)
    colour_of = colours(labels)
    by_label = {label: [r for r in outcome.montecarlo if r.label == label] for label in labels}
    n = len(labels)
    fig = figure(9.0, 4.0 + 1.6 * n)
    grid = fig.add_gridspec(n + 2, 1)
    ax = fig.add_subplot(grid[:2, 0])
    t = s.terrain
    ax.contourf(t.x_m, t.y_m, t.z_m, levels=15, cmap="Greys", alpha=0.5)
    for label in labels:
        for r in by_label[label]:
            ax.plot(r.track_xyz_m[:, 0], r.track_xyz_m[:, 1], color=colour_of[label], lw=0.5, alpha=0.6)
    ax.set(aspect="equal", xlabel="x east (m)", ylabel="y north (m)",
           title=f"{s.name}: {s.wind.runs} flights per candidate in wind "
                 f"({s.wind.turbulence} turbulence)")
    margin, ceiling = s.constraints.clearance_margin_m, s.constraints.ceiling_m
    for k, label in enumerate(labels):
        ax = fig.add_subplot(grid[k + 2, 0])
        track = p.track[k]
        along = horizontal_distance_m(track)
        # Heights relative to the plan, so metres of dispersion show beside hundreds of relief.
        floor = t.height_m(track[:, 0], track[:, 1]) + margin - track[:, 2]
        ax.plot(along, floor, color="saddlebrown", lw=1.0, label="terrain + margin")
        ax.plot(along, ceiling - track[:, 2], color="red", lw=1.0, ls="--", label="ceiling")
        ax.axhline(0.0, color="black", lw=0.8, label="planned")
        runs, span = by_label[label], 10.0
        if runs:
            g, lo, hi = altitude_band(runs, along[-1])
            z_plan = np.interp(g, along, track[:, 2])
            ax.fill_between(g, lo - z_plan, hi - z_plan, color=colour_of[label], alpha=0.6,
                            label="flown 5-95 %")
            span = max(span, 2.0 * float(np.max(np.abs(np.r_[lo - z_plan, hi - z_plan]))))
            ok = sum(r.flown_feasible for r in runs)
            ax.set_title(f"{label}: {ok}/{len(runs)} runs flown-feasible", fontsize=9, loc="left")
        ax.set_ylim(-span, span)
        ax.set_ylabel("z - planned (m)", fontsize=8)
        if k == 0:
            ax.legend(fontsize=7, loc="upper right", ncol=4)
    ax.set_xlabel("distance along the planned path (m)")
    save_png(fig, Path(folder) / FILE, keep=list(colour_of.values()))
    return FILE
