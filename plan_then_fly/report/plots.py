"""The report's figures for one scenario (matplotlib, Agg canvas, every figure closed).

pareto.png (in the manner of the paper's Fig. 5), map.png, paths3d.png, profiles.png and
tracking.png.  Each function takes the data it draws and the output path; none keeps state.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.colors import LightSource
from matplotlib.figure import Figure

DPI = 110


def _figure(w_in: float, h_in: float) -> Figure:
    # A bare Figure draws on its own Agg canvas: no pyplot state, nothing to close globally.
    return Figure(figsize=(w_in, h_in), dpi=DPI, layout="constrained")


def _colour(i: int):
    from matplotlib import colormaps

    return colormaps["tab10"](i % 10)


def horizontal_distance_m(xyz: np.ndarray) -> np.ndarray:
    """Cumulative horizontal arc length of a polyline ``(n, 3)`` -> ``(n,)``, from 0."""
    d = np.hypot(np.diff(xyz[:, 0]), np.diff(xyz[:, 1]))
    return np.concatenate([[0.0], np.cumsum(d)])


def densify(xyz: np.ndarray, n: int = 1500) -> tuple[np.ndarray, np.ndarray]:
    """``n`` points evenly spaced in horizontal distance along the polyline, and that distance."""
    s = horizontal_distance_m(xyz)
    q = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(q, s, xyz[:, k]) for k in range(3)]), q


def pareto_plot(plan, path: Path) -> None:
    """NSGA-II front (circles), clustered (boxes), local-search moves (arrows to triangles),
    final front (dashed) with the candidate labels."""
    fig = _figure(7.0, 5.0)
    ax = fig.add_subplot()
    ga, ls = plan.nsga2, plan.local
    Ff, Fc = ga.F[ga.front], ga.F[plan.clustered]
    ax.plot(Ff[:, 0], Ff[:, 1], "o", mfc="none", mec="0.45", ms=6, label="NSGA-II front")
    ax.plot(Fc[:, 0], Fc[:, 1], "s", mfc="none", mec="tab:blue", ms=10, mew=1.5, label="clustered")
    for a, b in zip(ls.F_start, ls.F_end):
        if np.any(a != b):
            ax.annotate("", xy=b, xytext=a, arrowprops=dict(arrowstyle="->", color="tab:red", lw=1))
    ax.plot(ls.F_end[:, 0], ls.F_end[:, 1], "^", color="tab:red", ms=7, label="local search")
    order = np.argsort(plan.F[:, 0])
    ax.plot(plan.F[order, 0], plan.F[order, 1], "k--", lw=1.2, label="final front")
    for i, (label, f) in enumerate(zip(plan.labels, plan.F)):
        # alternate sides so that neighbouring candidates' labels do not overlap
        offset = (7, 5) if i % 2 == 0 else (-16, -14)
        ax.annotate(label, f, xytext=offset, textcoords="offset points", fontsize=11, weight="bold")
    if not plan.success:
        ax.text(0.5, 0.5, "no feasible path\n" + plan.message, transform=ax.transAxes, ha="center",
                va="center", wrap=True)
    ax.set_xlabel("f1: path length (m)")
    ax.set_ylabel("f2: terrain risk (dimensionless)")
    ax.set_title(f"{plan.scenario_name}: Pareto front and local search")
    ax.grid(alpha=0.3)
    if plan.success:
        ax.legend(loc="upper right")
    fig.savefig(path)


def _hillshade(ax, terrain, km: float = 1000.0):
    z = terrain.z_m
    dx = float(np.mean(np.diff(terrain.x_m)))
    dy = float(np.mean(np.diff(terrain.y_m)))
    from matplotlib import colormaps

    rgb = LightSource(azdeg=315, altdeg=45).shade(z, cmap=colormaps["gist_earth"], blend_mode="soft",
                                                   vert_exag=1.0, dx=dx, dy=dy)
    extent = [terrain.x_min_m / km, terrain.x_max_m / km, terrain.y_min_m / km, terrain.y_max_m / km]
    ax.imshow(rgb, origin="lower", extent=extent, aspect="equal", interpolation="bilinear")
    cs = ax.contour(terrain.x_m / km, terrain.y_m / km, z, levels=10, colors="k", linewidths=0.4,
                    alpha=0.5)
    ax.clabel(cs, fontsize=6, fmt="%.0f m")


def map_plot(scenario, plan, tables: dict, path: Path) -> None:
    """Shaded terrain from above, every candidate (planned solid, flown dotted), start/goal/via."""
    km = 1000.0
    fig = _figure(7.5, 6.5)
    ax = fig.add_subplot()
    _hillshade(ax, scenario.terrain, km)
    for i, (label, xyz) in enumerate(zip(plan.labels, plan.samples)):
        c = _colour(i)
        ax.plot(xyz[:, 0] / km, xyz[:, 1] / km, "-", color=c, lw=1.8, label=f"{label} planned")
        if label in tables:
            t = tables[label]
            ax.plot(t["x_m"] / km, t["y_m"] / km, ":", color=c, lw=1.2)
        # labels spread along the paths so that overlapping candidates stay readable
        at = xyz[int((0.25 + 0.5 * (i + 0.5) / len(plan.labels)) * (len(xyz) - 1))]
        ax.annotate(label, (at[0] / km, at[1] / km), color=c, weight="bold", fontsize=11,
                    xytext=(4, 4), textcoords="offset points")
    p = scenario.path
    ax.plot(p.start_m[0] / km, p.start_m[1] / km, "^", color="lime", mec="k", ms=11, label="start")
    ax.plot(p.goal_m[0] / km, p.goal_m[1] / km, "*", color="red", mec="k", ms=15, label="goal")
    if p.via_points_m:
        v = np.array(p.via_points_m)
        ax.plot(v[:, 0] / km, v[:, 1] / km, "D", color="yellow", mec="k", ms=9, label="via point")
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_title(f"{scenario.name}: candidates (solid planned, dotted flown)")
    ax.legend(loc="best", fontsize=7, ncol=2, framealpha=0.8)
    fig.savefig(path)


def paths3d_plot(scenario, plan, tables: dict, path: Path) -> None:
    """Terrain surface with the planned paths (and flown tracks) in 3-D."""
    km = 1000.0
    t = scenario.terrain
    step = max(1, math.ceil(max(t.z_m.shape) / 80))
    X, Y = np.meshgrid(t.x_m[::step] / km, t.y_m[::step] / km)
    fig = _figure(8.0, 6.0)
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(X, Y, t.z_m[::step, ::step], cmap="gist_earth", alpha=0.6, linewidth=0,
                    antialiased=False, rstride=1, cstride=1)
    for i, (label, xyz) in enumerate(zip(plan.labels, plan.samples)):
        ax.plot(xyz[:, 0] / km, xyz[:, 1] / km, xyz[:, 2], color=_colour(i), lw=2, label=label)
        if label in tables:
            f = tables[label]
            ax.plot(f["x_m"] / km, f["y_m"] / km, f["z_m"], ":", color=_colour(i), lw=1)
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_zlabel("altitude (m ASL)")
    ax.set_title(f"{scenario.name}: paths over terrain")
    if len(plan.labels):
        ax.legend(loc="upper left", fontsize=8)
    fig.savefig(path)


def _grid(n: int) -> tuple[int, int]:
    cols = 1 if n <= 1 else 2 if n <= 4 else 3
    return max(1, math.ceil(n / cols)), cols


def profiles_plot(scenario, plan, tables: dict, path: Path) -> None:
    """Per candidate: planned and flown altitude, the terrain under the path and terrain + margin
    against horizontal along-track distance."""
    n = max(len(plan.labels), 1)
    rows, cols = _grid(n)
    fig = _figure(4.2 * cols, 2.8 * rows)
    axes = fig.subplots(rows, cols, squeeze=False)
    margin, ceiling = scenario.constraints.clearance_margin_m, scenario.constraints.ceiling_m
    for ax in axes.flat[len(plan.labels):]:
        ax.set_axis_off()
    for i, (label, xyz) in enumerate(zip(plan.labels, plan.samples)):
        ax = axes.flat[i]
        dense, s = densify(xyz)
        ground = scenario.terrain.height_m(dense[:, 0], dense[:, 1])
        ax.fill_between(s, ground.min() - 20, ground, color="tan", alpha=0.7, label="terrain")
        ax.plot(s, ground + margin, "--", color="saddlebrown", lw=1, label=f"terrain + {margin:g} m")
        ax.axhline(ceiling, color="0.4", ls=":", lw=1, label="ceiling")
        ax.plot(horizontal_distance_m(xyz), xyz[:, 2], "-", color=_colour(i), lw=2, label="planned")
        if label in tables:
            f = tables[label]
            ax.plot(f["along_track_m"], f["z_m"], "k-", lw=0.9, label="flown")
        ax.set_title(f"candidate {label}")
        ax.set_xlabel("along-track distance (m)")
        ax.set_ylabel("altitude (m ASL)")
        ax.grid(alpha=0.3)
    if len(plan.labels):
        axes.flat[0].legend(fontsize=7, loc="lower left")
    fig.suptitle(f"{scenario.name}: altitude profiles")
    fig.savefig(path)


def _robust_ylim(ax, maxima: np.ndarray) -> None:
    """Keep a wild flight (a crash, a guidance blow-up) from flattening every other curve: when a
    flight's largest |error| (``maxima``, one per flight) exceeds 20x the median flight's, clip the
    axis to 1.2x the largest of the others, and say so on the plot."""
    m = maxima[np.isfinite(maxima)]
    if m.size < 2 or np.median(m) <= 0:
        return
    normal = m[m <= 20.0 * np.median(m)]
    if normal.size < m.size:
        lim = 1.2 * float(normal.max())
        ax.set_ylim(-lim, lim)
        ax.text(0.01, 0.03, f"axis clipped at +/-{lim:.0f} m (largest |error| {m.max():.0f} m)",
                transform=ax.transAxes, va="bottom", fontsize=8, color="tab:red")


def tracking_plot(scenario, plan, tables: dict, path: Path) -> None:
    """Cross-track and vertical tracking error of every flight against along-track distance."""
    fig = _figure(8.0, 6.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for i, label in enumerate(plan.labels):
        if label not in tables:
            continue
        f = tables[label]
        ax1.plot(f["along_track_m"], f["xtrack_m"], color=_colour(i), lw=1, label=label)
        ax2.plot(f["along_track_m"], f["vertical_err_m"], color=_colour(i), lw=1, label=label)
    for ax, col in ((ax1, "xtrack_m"), (ax2, "vertical_err_m")):
        _robust_ylim(ax, np.array([t[col].abs().max() for t in tables.values()]))
    ax1.set_ylabel("cross-track error (m, + right)")
    ax2.set_ylabel("vertical error (m, flown - planned)")
    ax2.set_xlabel("along-track distance (m)")
    for ax in (ax1, ax2):
        ax.axhline(0.0, color="k", lw=0.6)
        ax.grid(alpha=0.3)
    if tables:
        ax1.legend(fontsize=8, ncol=min(len(tables), 6), loc="upper right")
    fig.suptitle(f"{scenario.name}: tracking errors in JSBSim")
    fig.savefig(path)


def write_plots(outcome, tables: dict, folder: Path) -> list[str]:
    """All figures of one report into ``folder``; returns the file names written."""
    folder = Path(folder)
    s, p = outcome.scenario, outcome.plan
    pareto_plot(p, folder / "pareto.png")
    map_plot(s, p, tables, folder / "map.png")
    paths3d_plot(s, p, tables, folder / "paths3d.png")
    profiles_plot(s, p, tables, folder / "profiles.png")
    names = ["pareto.png", "map.png", "paths3d.png", "profiles.png"]
    if tables:
        tracking_plot(s, p, tables, folder / "tracking.png")
        names.append("tracking.png")
    return names
