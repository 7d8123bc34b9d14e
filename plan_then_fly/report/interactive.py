"""The report page's interactive views: a 3-D view, a map and an altitude profile (plotly.js).

The views are drawn in the browser by ``views.js`` (inlined into the page) from the page's own
data (:func:`scene`, a JSON block of :mod:`.scene`).  plotly.js itself is not in the page: one copy,
``<out>/plotly-<version>.min.js``, is written by :func:`write_shared` into the reports folder and
every scenario page loads it as ``../plotly-<version>.min.js``; nothing is fetched from a network.
The views stay hidden until the script runs, so a page read without JavaScript (or printed)
shows the PNG figures only, which are always on the page.

Selecting a candidate (a decision-table row, the candidate list, or a click on its curve in the
3-D view or the map) highlights it in the 3-D view and the map, marks its table rows, and draws
its altitude profile.  The recommended candidate is selected first.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from plan_then_fly.report import scene as sc
from plan_then_fly.report.fmt import esc

SCRIPT = Path(__file__).with_name("views.js")
#: the page's element ids (views.js and the browser test use the same)
IDS = {"views": "ptf-views", "data": "ptf-scene", "plot3d": "ptf-3d", "map": "ptf-map",
       "profile": "ptf-profile"}
STYLE = ("<style>.views .plot3d{width:100%;height:min(80vh,640px);min-height:340px}"
         ".views .plot2d{width:100%;height:min(70vh,520px);min-height:300px}"
         ".views label{margin-right:1.2em;white-space:nowrap}"
         # on a phone each control on its own line: a range input and its label in one unbroken
         # line, with the margin, are wider than a 390 px window less its scrollbar
         "@media (max-width:600px){.views label{display:block;margin-right:0}}"
         ".views h3{margin:0.8em 0 0.2em;font-size:1em}"
         "@media (max-width:600px){.views .plot3d{height:620px}}"
         "tr[data-candidate]{cursor:pointer}tr.sel>td{outline:2px solid #1f5fbf;outline-offset:-2px}"
         "@media print{.views{display:none}}</style>")


def plotly_js_name() -> str:
    """The file name of the shared plotly.js: its version in the name, so that an upgrade writes
    a new file beside the one older pages load."""
    from plotly.offline import get_plotlyjs_version

    return f"plotly-{get_plotlyjs_version()}.min.js"


def _plotly_js() -> bytes:
    """The minified plotly.js that the plotly package ships."""
    import pkgutil

    return pkgutil.get_data("plotly", "package_data/plotly.min.js")


def write_shared(out_dir: Path) -> Path:
    """Write the shared plotly.js into ``out_dir`` once (temp file + rename; left alone when a
    file of that name and size is there).  Returns its path."""
    target = Path(out_dir) / plotly_js_name()
    text = _plotly_js()
    if target.is_file() and target.stat().st_size == len(text):
        return target
    from plan_then_fly.output import atomic_write_bytes  # here: output imports this module

    atomic_write_bytes(target, text)
    return target


def _hex(colour) -> str:
    from matplotlib.colors import to_hex

    return to_hex(colour)


def colour_scale(stops: int = 11) -> list:
    """map.png's washed terrain colours as a plotly colour scale."""
    from matplotlib import colormaps

    from plan_then_fly.report.terrain_map import TERRAIN_CMAP, washed

    cmap = washed(colormaps[TERRAIN_CMAP])
    return [[round(float(v), 3), _hex(cmap(v))] for v in np.linspace(0.0, 1.0, stops)]


def exaggeration(terrain, samples) -> float:
    """The 3-D view's first vertical exaggeration: paths3d.png's (relief ~ 1/3 of the width)."""
    from plan_then_fly.report.plots import _exaggeration

    zs = np.concatenate([terrain.z_m.ravel()] + [np.asarray(s)[:, 2] for s in samples])
    return _exaggeration(terrain, zs)


def points(scenario) -> list[dict]:
    """Start, goal and via points (m)."""
    p = scenario.path
    out = [{"name": "start", "xyz_m": list(map(float, p.start_m))},
           {"name": "goal", "xyz_m": list(map(float, p.goal_m))}]
    out += [{"name": f"via point {i + 1}", "xyz_m": list(map(float, v))}
            for i, v in enumerate(p.via_points_m)]
    return out


def airspace(scenario) -> list[dict]:
    """The scenario's no-fly volumes (:class:`planner.path.airspace.Volume`) as footprints (km)
    with, at each vertex, the floor and the top (m ASL): an extent above the terrain is added to
    the terrain's height there, an open floor is the ground, an open top None (unlimited)."""
    t, out = scenario.terrain, []
    for v in getattr(scenario, "airspace", ()) or ():
        if v.is_circle:
            a = np.linspace(0.0, 2.0 * math.pi, 49)
            (cx, cy), r = v.centre_m[:2], v.radius_m
            xy = np.c_[cx + r * np.cos(a), cy + r * np.sin(a)]
        else:
            xy = np.asarray(v.vertices_m, float)[:, :2]
            xy = np.vstack([xy, xy[:1]])
        ground = np.atleast_1d(t.height_m(xy[:, 0], xy[:, 1]))
        floor = (np.full(len(xy), v.floor_m) if v.floor_m is not None else
                 ground + v.floor_agl_m if v.floor_agl_m is not None else ground)
        top = (np.full(len(xy), v.top_m) if v.top_m is not None else
               ground + v.top_agl_m if v.top_agl_m is not None else None)
        out.append({"name": str(v.name), "x_km": sc._r(xy[:, 0] / 1e3, 4), "y_km": sc._r(xy[:, 1] / 1e3, 4),
                    "floor_m": sc._r(floor, 1), "top_m": None if top is None else sc._r(top, 1)})
    return out


def obstacles(scenario) -> list[dict]:
    """Masts and lines of pylons (:class:`planner.path.airspace.Obstacle`): each point (km) with
    the ground and the top (m ASL) there."""
    t, out = scenario.terrain, []
    for o in getattr(scenario, "obstacles", ()) or ():
        p = np.asarray(o.points_m, float).reshape(-1, 2)
        ground = np.atleast_1d(t.height_m(p[:, 0], p[:, 1]))
        out.append({"name": str(o.name), "x_km": sc._r(p[:, 0] / 1e3, 4), "y_km": sc._r(p[:, 1] / 1e3, 4),
                    "ground_m": sc._r(ground, 1), "top_m": sc._r(ground + np.asarray(o.heights_agl_m, float), 1)})
    return out


def scene(scenario, labels, samples, tables: dict, runs=(), recommended=None, offsets_m=None) -> dict:
    """Everything the three views draw (see :mod:`.scene`): ``samples`` the planned curves (as
    paths/<label>.csv), ``tables`` label -> flight table (flights/<label>.csv), ``runs`` the
    Monte Carlo runs (any order), ``offsets_m`` label -> a whole mission's flight's along-track
    less the planned path's (:func:`.phases.along_offsets_m`)."""
    offsets_m = offsets_m or {}
    from plan_then_fly.export import area_vertices_m
    from plan_then_fly.report.figures import colours

    t, c = scenario.terrain, scenario.constraints
    speed = scenario.aircraft.cruise_speed_mps
    colour_of = colours(labels)
    # the page's weight stays bounded however many candidates: the point budgets are shared
    n = max(1, len(labels))
    flown_points = min(sc.FLOWN_POINTS, max(100, sc.FLOWN_TOTAL // n))
    mc_points = min(sc.MC_POINTS, max(300, sc.MC_TOTAL // n))
    cands = []
    for label, xyz in zip(labels, samples):
        xyz = np.asarray(xyz, float)
        s = sc.horizontal_distance_m(xyz)
        via = [float(s[int(np.argmin(np.hypot(xyz[:, 0] - v[0], xyz[:, 1] - v[1])))]) / 1e3
               for v in scenario.path.via_points_m]
        cands.append({"label": str(label), "colour": _hex(colour_of[label]),
                      "planned": sc.planned_data(xyz, t, speed), "ground": sc.ground_data(xyz, t),
                      "flown": (sc.flown_data(tables[label], flown_points, offsets_m.get(label, 0.0))
                                if label in tables else None),
                      "montecarlo": sc.montecarlo_data([r for r in runs if r.label == label], mc_points),
                      "airspace": sc.airspace_profile(getattr(scenario, "airspace", ()) or (), xyz, t),
                      "via_s_km": sc._r(via, 3),
                      "via_z_m": [float(v[2]) for v in scenario.path.via_points_m]})
    area = np.asarray(area_vertices_m(scenario), float)
    area = np.vstack([area, area[:1]])
    return {"scenario": scenario.name, "recommended": recommended, "candidates": cands,
            "selected": recommended if recommended in labels else (str(labels[0]) if len(labels) else None),
            "terrain": sc.terrain_data(t), "colorscale": colour_scale(),
            "exaggeration": exaggeration(t, samples),
            "extent_m": [t.x_min_m, t.x_max_m, t.y_min_m, t.y_max_m],
            "ceiling_m": float(c.ceiling_m), "margin_m": float(c.clearance_margin_m),
            "cruise_speed_mps": float(speed), "points": points(scenario),
            "area": {"x_km": sc._r(area[:, 0] / 1e3, 4), "y_km": sc._r(area[:, 1] / 1e3, 4)},
            "airspace": airspace(scenario), "obstacles": obstacles(scenario)}


def scene_json(data: dict) -> str:
    """The data as JSON text safe inside a <script> element (no '</' in it)."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def section(data: dict) -> str:
    """The views' HTML: hidden until views.js runs (without JavaScript: a note, the PNGs below)."""
    t = data["terrain"]
    n_mc = sum(c["montecarlo"]["runs"] for c in data["candidates"] if c["montecarlo"])
    decimation = (f"terrain shown every {t['step']} node(s): {t['shown_nodes'][0]} x {t['shown_nodes'][1]} "
                  f"of {t['nodes'][0]} x {t['nodes'][1]} (cells {t['shown_cell_m'][0]:.0f} x "
                  f"{t['shown_cell_m'][1]:.0f} m; the planner used {t['cell_m'][0]:.0f} x "
                  f"{t['cell_m'][1]:.0f} m)")
    name = plotly_js_name()
    size = _js_size_mb()
    options = "".join(f"<option value='{esc(c['label'])}'>{esc(c['label'])}"
                      + (" (recommended)" if c["label"] == data["recommended"] else "") + "</option>"
                      for c in data["candidates"])
    return (f"{STYLE}<section id='{IDS['views']}' class='views' hidden>"
            "<h2>Explore: 3-D view, map and profile</h2>"
            f"<p><label>candidate <select id='ptf-candidate'>{options}</select></label>"
            "<label>vertical exaggeration <input id='ptf-exaggeration' type='range' min='1' max='30' "
            f"step='1' value='{data['exaggeration']:g}'> <output id='ptf-exaggeration-value'>"
            f"{data['exaggeration']:g}x</output></label></p>"
            "<p><small>Select a candidate in the decision table, in the list or by clicking its curve: it is "
            "highlighted in the 3-D view and the map and its altitude profile is drawn. Hover a curve for "
            "the candidate, the distance along track, the altitude, the clearance above the terrain, the "
            "bank and the time (planned curves: bank and time at cruise speed); the legend toggles each "
            "curve (a candidate's name toggles all of its curves)"
            + (f"; {n_mc} Monte Carlo flights drawn thin" if n_mc else "") + f". The {esc(decimation)}.</small></p>"
            f"<h3>3-D view</h3><div id='{IDS['plot3d']}' class='plot3d'></div>"
            f"<h3>Map (planned solid, flown dashed)</h3><div id='{IDS['map']}' class='plot2d'></div>"
            f"<h3 id='ptf-profile-title'>Altitude profile</h3><div id='{IDS['profile']}' class='plot2d'></div>"
            f"<p><small>Drawn by plotly.js, one shared copy for every report in this folder: "
            f"<code>../{esc(name)}</code> ({size}); this page's data is in the page.</small></p></section>"
            "<noscript><p class='note'>The interactive 3-D view, map and profile need JavaScript; the "
            "figures under <b>Plots</b> show the same data.</p></noscript>"
            f"<script type='application/json' id='{IDS['data']}'>{scene_json(data)}</script>"
            f"<script src='../{esc(name)}'></script><script>{SCRIPT.read_text(encoding='utf-8')}</script>")


def _js_size_mb() -> str:
    import plotly

    size = (Path(plotly.__file__).parent / "package_data" / "plotly.min.js").stat().st_size
    return f"{size / 1e6:.1f} MB"


def report_section(outcome, tables: dict, candidates, violations=None) -> str:
    """The views' section of one scenario's page: every candidate, or the least-violating path
    (``violations``) of a plan without a feasible one; "" when there is no path to draw."""
    from plan_then_fly.report.decision import recommended_label

    p = outcome.plan
    if p.success:
        labels, samples = [str(v) for v in p.labels], list(p.samples)
    elif violations is not None:
        labels, samples = ["least-violating"], [violations.xyz_m]
    else:
        return ""
    rec = recommended_label(candidates) if len(candidates) else None
    from plan_then_fly.report.phases import along_offsets_m

    return section(scene(outcome.scenario, labels, samples, tables, outcome.montecarlo, rec,
                         along_offsets_m(outcome) if p.success else None))
