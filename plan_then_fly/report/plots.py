"""The report's figures for one scenario: pareto.png (in the manner of the paper's Fig. 5),
map.png, paths3d.png here; profiles.png and tracking.png in :mod:`.profiles`.

Every function takes the data it draws and the output path and keeps no state.  A candidate has
the same colour in every figure (:func:`figures.colours`); the recommended one is drawn thicker.
A scenario without a feasible path gets NSGA-II's final population on pareto.png and the
least-violating path evaluated on the others, with where it breaks which limit on map.png and
profiles.png (:mod:`.infeasible`).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.patheffects as pe
import numpy as np
from matplotlib.lines import Line2D

from plan_then_fly.report import airspace, profiles
from plan_then_fly.report.figures import (
    KM, annotate_labels, colours, figure, fix_layout, place_labels, point_at, save_png, thumbnail,
)
from plan_then_fly.report.terrain_map import TERRAIN_CMAP, ends, no_fly, terrain_image


def pareto_plot(plan, path: Path, colour_of: dict, recommended=None, least_F=None) -> None:
    """NSGA-II front (circles), the local-search starts (boxes: the clustered paths in the paper's
    procedure, the archive's hypervolume pick in the default), its moves (arrows) to the final
    candidates (triangles in their colours), final front dashed; without a feasible path, the
    final population coloured by its constraint violation and ``least_F`` (2,), the objectives
    of the least-violating path evaluated, as a star."""
    fig = figure(7.5, 5.0)
    ax = fig.add_subplot()
    ga, ls = plan.nsga2, plan.local
    if not plan.success:
        sc = ax.scatter(ga.F[:, 0], ga.F[:, 1], c=ga.cv, cmap="viridis", s=18)
        fig.colorbar(sc, ax=ax, label="constraint violation (sum of positive G)")
        if least_F is not None:
            ax.plot(*least_F, "*", color=next(iter(colour_of.values())), mec="k", ms=16, zorder=5,
                    label="least-violating path evaluated")
            ax.legend(loc="best", fontsize=8)
        ax.set_title(f"{plan.scenario_name}: no feasible path - NSGA-II's final population\n"
                     + "\n".join(_wrap(plan.message, 90)), fontsize=9)
    else:
        Ff, Fc = ga.F[ga.front], ls.F_start      # where the arrows start, whichever procedure
        ax.plot(Ff[:, 0], Ff[:, 1], "o", mfc="none", mec="0.6", ms=5, label="NSGA-II front")
        ax.plot(Fc[:, 0], Fc[:, 1], "s", mfc="none", mec="0.2", ms=10, mew=1.2, label="local-search starts")
        for a, b in zip(ls.F_start, ls.F_end):
            if np.any(a != b):
                ax.annotate("", xy=b, xytext=a, arrowprops=dict(arrowstyle="->", color="0.35", lw=0.9))
        order = np.argsort(plan.F[:, 0])
        ax.plot(plan.F[order, 0], plan.F[order, 1], "k--", lw=1.0, label="final front")
        for label, f in zip(plan.labels, plan.F):
            big = label == recommended
            ax.plot(f[0], f[1], "^", color=colour_of[label], mec="k", ms=12 if big else 9,
                    mew=1.8 if big else 0.6, zorder=5)
        ax.plot([], [], "^", color="0.5", mec="k", ms=9, label="final candidates")
        ax.set_title(f"{plan.scenario_name}: Pareto front and local search")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_xlabel("f1: path length (m)")
    ax.set_ylabel("f2: terrain risk (dimensionless)")
    ax.ticklabel_format(useOffset=False, style="plain")   # not 0.1 ... 0.4 "+1.4e3" on a narrow range
    ax.grid(alpha=0.3)
    if plan.success:        # labels last, in the final layout (everything else is in it)
        fix_layout(fig)
        placed = place_labels(ax, {lab: [f] for lab, f in zip(plan.labels, plan.F)}, 11,
                              avoid=np.concatenate([plan.F, Ff, Fc]))
        annotate_labels(ax, placed, colour_of, 11)
    save_png(fig, path, colour_of.values())


def _wrap(text: str, width: int) -> list[str]:
    import textwrap

    return textwrap.wrap(text, width) or [""]


def map_plot(scenario, labels, samples, tables: dict, path: Path, colour_of: dict,
             recommended=None, closest: dict | None = None, title: str = "") -> None:
    """Terrain from above (elevation colourbar) with every path: planned solid, flown dashed,
    the closest terrain approach en route (``closest``: label -> along-track m) as a dot."""
    fig = figure(10.0, 6.6)
    ax = fig.add_subplot()
    mappable = terrain_image(ax, scenario.terrain)
    fig.colorbar(mappable, ax=ax, label="terrain elevation (m ASL)", shrink=0.8, pad=0.01)
    handles = no_fly(ax, scenario)
    white = [pe.Stroke(linewidth=3.6, foreground="white"), pe.Normal()]
    for label, xyz in zip(labels, samples):
        c, big = colour_of[label], label == recommended
        ax.plot(xyz[:, 0] / KM, xyz[:, 1] / KM, "-", color=c, lw=3.2 if big else 2.0,
                path_effects=[pe.Stroke(linewidth=5.5 if big else 3.6, foreground="k" if big else "white"),
                              pe.Normal()], zorder=2.5 if big else 3)  # thin ones stay visible on it
        if label in tables:
            t = tables[label]
            ax.plot(t["x_m"] / KM, t["y_m"] / KM, "--", color="k", lw=0.9, dashes=(3, 2), zorder=4)
        if closest and np.isfinite(closest.get(label, np.nan)):
            q = point_at(xyz, closest[label])
            ax.plot(q[0] / KM, q[1] / KM, "o", color=c, mec="k", ms=6, zorder=5, path_effects=white)
    ends(ax, scenario)
    handles += [Line2D([], [], color=colour_of[lab], lw=3.2 if lab == recommended else 2,
                       label=f"{lab} (recommended)" if lab == recommended else lab) for lab in labels]
    handles += [Line2D([], [], color="0.3", lw=2, label="planned (solid)")]
    if tables:
        handles.append(Line2D([], [], color="k", lw=0.9, ls="--", label="flown in JSBSim (dashed)"))
    if closest:
        handles.append(Line2D([], [], ls="", marker="o", color="0.6", mec="k",
                              label="closest terrain approach\nen route"))
    handles += ax.get_legend_handles_labels()[0]
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_title(title or f"{scenario.name}: candidates planned and flown")
    fix_layout(fig)             # labels last, in the final layout (everything else is in it)
    _map_labels(ax, scenario, labels, samples, colour_of, closest)
    save_png(fig, path, colour_of.values())


def _map_labels(ax, scenario, labels, samples, colour_of: dict, closest: dict | None) -> None:
    """Candidate labels, each near its path, clear of the markers and of every path."""
    fractions = (0.5, 0.35, 0.65, 0.2, 0.8)
    anchors = {lab: [xyz[int(f * (len(xyz) - 1))] / KM for f in np.roll(fractions, -i)]
               for i, (lab, xyz) in enumerate(zip(labels, samples))}
    p = scenario.path
    avoid = [p.start_m[:2], p.goal_m[:2]] + [v[:2] for v in p.via_points_m]
    avoid += [point_at(xyz, closest[lab])[:2] for lab, xyz in zip(labels, samples)
              if closest and np.isfinite(closest.get(lab, np.nan))]
    avoid = np.concatenate([np.array(avoid, float).reshape(-1, 2)] + [xyz[::4, :2] for xyz in samples])
    annotate_labels(ax, place_labels(ax, anchors, 11, avoid=avoid / KM), colour_of, 11)


def _exaggeration(terrain, zs: np.ndarray) -> float:
    """A round vertical exaggeration that makes the relief about a third of the map's width."""
    width = max(terrain.x_max_m - terrain.x_min_m, terrain.y_max_m - terrain.y_min_m)
    relief = max(float(np.nanmax(zs) - np.nanmin(zs)), 1.0)
    raw = width / 3.0 / relief
    steps = [1, 2, 3, 5, 10, 15, 20, 30, 50, 100]
    return float(min(steps, key=lambda s: abs(math.log(s / raw))))


def paths3d_plot(scenario, labels, samples, tables: dict, path: Path, colour_of: dict,
                 recommended=None, title: str = "") -> None:
    """Opaque terrain and the paths drawn over it (never hidden under it), the vertical
    exaggeration stated, start/goal/via marked."""
    t = scenario.terrain
    step = max(1, math.ceil(max(t.z_m.shape) / 70))
    X, Y = np.meshgrid(t.x_m[::step] / KM, t.y_m[::step] / KM)
    Z = t.z_m[::step, ::step]
    fig = figure(8.5, 6.5)
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    ax.plot_surface(X, Y, Z, cmap=TERRAIN_CMAP, linewidth=0, antialiased=False, rstride=1,
                    cstride=1, zorder=1, alpha=1.0)
    for label, xyz in zip(labels, samples):
        ax.plot(xyz[:, 0] / KM, xyz[:, 1] / KM, xyz[:, 2], color=colour_of[label],
                lw=3.5 if label == recommended else 2, zorder=3, label=label,
                path_effects=[pe.Stroke(linewidth=5 if label == recommended else 3.5,
                                        foreground="k" if label == recommended else "white"),
                              pe.Normal()])
    airspace.marks_3d(ax, scenario)
    p = scenario.path
    pts = [("start", p.start_m, "^", "lime"), ("goal", p.goal_m, "*", "red")] + [
        ("via point" if i == 0 else None, v, "D", "yellow") for i, v in enumerate(p.via_points_m)]
    for name, q, marker, colour in pts:
        ax.scatter([q[0] / KM], [q[1] / KM], [q[2]], marker=marker, s=120, color=colour,
                   edgecolors="k", zorder=4, depthshade=False, label=name)
    zs = np.concatenate([Z.ravel()] + [s[:, 2] for s in samples])
    exag = _exaggeration(t, zs)
    xr, yr = (t.x_max_m - t.x_min_m), (t.y_max_m - t.y_min_m)
    ax.set_box_aspect((xr, yr, exag * (zs.max() - zs.min())))
    ax.set_xlabel("x east (km)")
    ax.set_ylabel("y north (km)")
    ax.set_zlabel("altitude (m ASL)")
    ax.view_init(elev=35, azim=-60)
    ax.set_title((title or f"{scenario.name}: paths over the terrain")
                 + f"\nvertical exaggeration {exag:g}x (paths drawn on top of the terrain)")
    handles, names = ax.get_legend_handles_labels()
    lines = {lab: Line2D([], [], color=colour_of[lab], lw=3.5 if lab == recommended else 2)
             for lab in labels}  # plain lines: the drawn ones carry outline effects
    handles = [lines.get(n, h) for h, n in zip(handles, names)]
    names = [f"{n} (recommended)" if n == recommended else n for n in names]
    fig.legend(handles, names, loc="outside right upper", fontsize=8)
    save_png(fig, path, colour_of.values())


def _closest(candidates) -> dict:
    """label -> along-track distance (m) of the closest approach en route, flown where known."""
    out = {}
    if candidates is None:
        return out
    for r in candidates.to_dict("records"):
        v = r.get("flown_min_clearance_along_m")
        v = r.get("planned_min_clearance_along_m") if v is None or v != v else v
        out[r["label"]] = float("nan") if v is None else float(v)
    return out


LEAST = "least-violating"


def write_plots(outcome, tables: dict, folder: Path, candidates=None, violations=None) -> list[str]:
    """All figures of one report into ``folder``; returns the file names written.  ``candidates``
    (candidates.csv as a DataFrame) gives the recommended candidate and the closest approaches;
    ``violations`` (:class:`.violations.Violations` of the least-violating path) is drawn when
    the plan has no feasible path."""
    from plan_then_fly.report.decision import recommended_label
    from plan_then_fly.report.phases import along_offsets_m

    folder = Path(folder)
    s, p = outcome.scenario, outcome.plan
    if not p.success:
        return _infeasible_plots(s, p, violations, folder)
    labels, samples = list(p.labels), p.samples
    colour_of = colours(labels)
    rec = recommended_label(candidates) if candidates is not None else None
    pareto_plot(p, folder / "pareto.png", colour_of, rec)
    map_plot(s, labels, samples, tables, folder / "map.png", colour_of, rec, _closest(candidates))
    thumbnail(folder / "map.png", folder / "thumb.png")  # the index page's picture of it
    paths3d_plot(s, labels, samples, tables, folder / "paths3d.png", colour_of, rec)
    store = outcome.flights[0].flight.energy_store if outcome.flights else None
    profiles.profiles_plot(s, labels, samples, tables, folder / "profiles.png", colour_of, rec,
                           _closest(candidates), store=store, offsets_m=along_offsets_m(outcome))
    names = ["pareto.png", "map.png", "paths3d.png", "profiles.png"]
    if p.F.shape[1] == 3:       # a three-objective run: its front in 3-D and projected
        from plan_then_fly.report.front3 import front3_plot

        front3_plot(p, s.optimizer.objectives, folder / "front3.png", colour_of, rec)
        names.insert(1, "front3.png")
    if tables:
        profiles.tracking_plot(s, labels, tables, folder / "tracking.png", colour_of, rec)
        names.append("tracking.png")
    return names


def _infeasible_plots(scenario, plan, violations, folder: Path) -> list[str]:
    """The figures of a plan without a feasible path (nothing was flown)."""
    from plan_then_fly.report import infeasible

    colour_of = {LEAST: infeasible.PATH_COLOUR}
    title = f"{scenario.name}: no feasible path - the least-violating path evaluated"
    pareto_plot(plan, folder / "pareto.png", colour_of, least_F=violations.F)
    infeasible.violation_map(scenario, violations, folder / "map.png", title)
    thumbnail(folder / "map.png", folder / "thumb.png")
    paths3d_plot(scenario, [LEAST], violations.xyz_m[None], {}, folder / "paths3d.png", colour_of,
                 title=title)
    infeasible.violation_profile(scenario, violations, folder / "profiles.png", title)
    return ["map.png", "profiles.png", "pareto.png", "paths3d.png"]  # where it violates, first
