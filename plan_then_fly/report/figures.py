"""What every report figure shares: candidate colours, label placement, compact PNG files,
distances along a path.  No state: every function takes what it uses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

DPI = 110
KM = 1000.0


def figure(w_in: float, h_in: float) -> Figure:
    """A bare Figure on its own Agg canvas: no pyplot state, nothing to close globally."""
    fig = Figure(figsize=(w_in, h_in), dpi=DPI, layout="constrained", facecolor="white")
    FigureCanvasAgg(fig)
    return fig


def fix_layout(fig: Figure) -> None:
    """Run the figure's constrained layout once and keep it: the axes stay where it put them.

    A figure that must be measured before its last artists are added (``place_labels``) was drawn
    whole for it, and ``savefig`` then traverses a figure with a layout engine twice (a layout
    pass, then the drawing): about half of a report's drawing time.  Fixed here, labels are placed
    in the final layout and :func:`save_png` draws once.  Calling it again does nothing."""
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    engine = fig.get_layout_engine()
    if engine is not None and not isinstance(engine, PlaceHolderLayoutEngine):
        engine.execute(fig)
        fig.set_layout_engine("none")


def colours(labels) -> dict:
    """One colour per candidate label, the same in every figure (tab10, tab20 beyond ten)."""
    from matplotlib import colormaps

    labels = list(labels)
    cmap = colormaps["tab10" if len(labels) <= 10 else "tab20"]
    return {label: cmap(i % cmap.N) for i, label in enumerate(labels)}


#: colours the figures draw flat (markers, ceiling, terrain fill), kept exact in every palette
FLAT_COLOURS = ("black", "white", "lime", "red", "yellow", "crimson", "saddlebrown", "tan",
                "darkred", "0.88", "0.6", "0.35", "0.2")


def save_png(fig: Figure, path: Path, keep=()) -> None:
    """Write ``fig`` as an 8-bit palette PNG (a third of RGBA's size).  The palette holds the
    colours ``keep`` (candidate colours) and :data:`FLAT_COLOURS` exactly, then the most frequent
    ones up to 96 (background, text, lines: drawn flat, never dithered), and spends the rest on
    the shaded terrain, which Floyd-Steinberg dithering keeps free of visible colour bands."""
    from matplotlib.colors import to_rgb
    from PIL import Image

    # The RGBA pixels as drawn by the canvas itself, on white (``figure`` makes every figure
    # white): ``savefig`` would lay the figure out in a pass of its own before drawing it.
    fix_layout(fig)
    fig.canvas.draw()
    image = Image.fromarray(np.asarray(fig.canvas.buffer_rgba())).convert("RGB")
    exact = list(dict.fromkeys(tuple(round(255 * v) for v in to_rgb(c))
                               for c in (*keep, *FLAT_COLOURS)))
    counts = sorted(image.getcolors(maxcolors=image.width * image.height), reverse=True)
    exact += [rgb for _, rgb in counts if rgb not in exact][:max(0, 96 - len(exact))]
    n_rest = 256 - len(exact)
    rest = image.quantize(colors=n_rest, method=Image.Quantize.MEDIANCUT).getpalette()[:3 * n_rest]
    rest += rest[-3:] * (n_rest - len(rest) // 3)
    # Pillow dithers only when mapping onto a given palette.  Onto the shading colours alone:
    # with the exact (saturated candidate) colours in it, the error diffusion strewed their dots
    # over the terrain.  The pixels of the exact colours are then set to their own entries.
    shades = Image.new("P", (1, 1))
    shades.putpalette(rest + rest[-3:] * (256 - n_rest))
    dithered = np.asarray(image.quantize(palette=shades, dither=Image.Dither.FLOYDSTEINBERG), dtype=np.int64)
    rgb = np.asarray(image, dtype=np.int64)
    keys = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    exact_keys = np.array([(r << 16) | (g << 8) | b for r, g, b in exact], np.int64)
    order = np.argsort(exact_keys)
    pos = np.clip(np.searchsorted(exact_keys[order], keys), 0, len(order) - 1)
    hit = exact_keys[order][pos] == keys
    index = (len(exact) + np.minimum(dithered, n_rest - 1)).astype(np.uint8)   # the padding repeats the last
    index[hit] = order[pos[hit]].astype(np.uint8)
    fixed = Image.fromarray(index, mode="P")
    fixed.putpalette([v for c in exact for v in c] + rest)
    fixed.save(path, optimize=True)


def thumbnail(source: Path, path: Path, width_px: int = 360) -> None:
    """A ``width_px`` wide copy of the PNG ``source`` (for the index page, which shows many)."""
    from PIL import Image

    with Image.open(source) as image:
        rgb = image.convert("RGB")
    height = max(1, round(rgb.height * width_px / rgb.width))
    small = rgb.resize((width_px, height), Image.Resampling.LANCZOS)
    small.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)


def horizontal_distance_m(xyz: np.ndarray) -> np.ndarray:
    """Cumulative horizontal arc length of a polyline ``(n, 3)`` -> ``(n,)``, from 0."""
    d = np.hypot(np.diff(xyz[:, 0]), np.diff(xyz[:, 1]))
    return np.concatenate([[0.0], np.cumsum(d)])


def densify(xyz: np.ndarray, n: int = 1500) -> tuple[np.ndarray, np.ndarray]:
    """``n`` points evenly spaced in horizontal distance along the polyline, and that distance."""
    s = horizontal_distance_m(xyz)
    q = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(q, s, xyz[:, k]) for k in range(3)]), q


def point_at(xyz: np.ndarray, along_m: float) -> np.ndarray:
    """The point of a polyline ``(n, 3)`` at horizontal distance ``along_m`` from its start."""
    s = horizontal_distance_m(xyz)
    return np.array([np.interp(along_m, s, xyz[:, k]) for k in range(3)])


def along_projected_m(xyz: np.ndarray, point) -> float:
    """Horizontal along-track distance of ``point``'s (x, y) foot on the polyline ``(n, 3)``:
    the nearest point of its nearest segment."""
    a, d = xyz[:-1, :2], np.diff(xyz[:, :2], axis=0)
    n2 = np.einsum("ij,ij->i", d, d)
    q = np.asarray(point, float)[:2]
    u = np.clip(np.einsum("ij,ij->i", q - a, d) / np.where(n2 > 0.0, n2, 1.0), 0.0, 1.0)
    k = int(np.argmin(np.hypot(*(a + u[:, None] * d - q).T)))
    return float(horizontal_distance_m(xyz)[k] + u[k] * np.sqrt(n2[k]))


def along_of(xyz: np.ndarray, point) -> float:
    """Horizontal along-track distance of the polyline vertex nearest to ``point`` (x, y)."""
    k = int(np.argmin(np.hypot(xyz[:, 0] - point[0], xyz[:, 1] - point[1])))
    return float(horizontal_distance_m(xyz)[k])


OFFSETS_PT = [(dx * r, dy * r) for r in (9, 18, 30, 45) for dx, dy in
              ((1, 1), (-1, 1), (1, -1), (-1, -1), (1.4, 0), (-1.4, 0), (0, 1.3), (0, -1.3))]


def place_labels(ax, anchors: dict, fontsize: float = 10.0, avoid=None) -> dict:
    """Offsets (points) that keep labels from overlapping each other and the ``avoid`` points.

    ``anchors``: label -> list of candidate anchor points (data coordinates), tried in order;
    each label is a box of about 0.65 x fontsize per character by 1.2 x fontsize.  Greedy, in the
    order given; a label that fits nowhere takes its first choice.  The figure's layout must be
    final (call :func:`fix_layout` first).  Returns label -> (anchor, offset_pt)."""
    to_px = ax.transData.transform
    pt = ax.figure.dpi / 72.0
    box = ax.get_window_extent()
    avoid = np.zeros((0, 2)) if avoid is None else np.asarray(avoid, float).reshape(-1, 2)
    taken = [(*p - 6 * pt, *p + 6 * pt) for p in to_px(avoid)] if len(avoid) else []
    out = {}
    for label, points in anchors.items():
        w, h = (0.65 * len(label) * fontsize + 4) * pt, 1.2 * fontsize * pt
        first = None
        for anchor in points:
            ax_, ay_ = to_px(np.asarray(anchor, float)[:2])
            for dx, dy in OFFSETS_PT:
                x0 = ax_ + dx * pt - (w if dx < 0 else 0 if dx > 0 else w / 2)
                y0 = ay_ + dy * pt - (h if dy < 0 else 0 if dy > 0 else h / 2)
                rect = (x0, y0, x0 + w, y0 + h)
                first = first or (anchor, (dx, dy), rect)
                inside = box.x0 <= x0 and x0 + w <= box.x1 and box.y0 <= y0 and y0 + h <= box.y1
                if inside and not any(_overlap(rect, t) for t in taken):
                    break
            else:
                continue
            break
        else:
            anchor, (dx, dy), rect = first
        taken.append(rect)
        out[label] = (anchor, (dx, dy))
    return out


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def annotate_labels(ax, placed: dict, colour_of: dict, fontsize: float = 10.0) -> None:
    """Draw the labels :func:`place_labels` placed, each in its candidate's colour, with a leader."""
    import matplotlib.patheffects as pe

    for label, (anchor, (dx, dy)) in placed.items():
        ha = "left" if dx > 0 else "right" if dx < 0 else "center"
        va = "bottom" if dy > 0 else "top" if dy < 0 else "center"
        ax.annotate(label, tuple(anchor[:2]), xytext=(dx, dy), textcoords="offset points",
                    ha=ha, va=va, fontsize=fontsize, weight="bold", color=colour_of[label],
                    path_effects=[pe.withStroke(linewidth=2.5, foreground="white")],
                    arrowprops=dict(arrowstyle="-", color=colour_of[label], lw=0.8,
                                    shrinkA=0, shrinkB=2))
