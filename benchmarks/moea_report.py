"""The tables, targets, figure and docs page of ``benchmarks/bench_moea.py`` (its results in,
markdown and a PNG out)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

BEST_K = 10              # the size of an algorithm's best subset (the hybrid's candidates: <= 10)
#: Bands of normalised f1 (length) over which the lost hypervolume is summed: the short end, the
#: middle and the safe end of the front (the reference point is at 1.1).
BANDS = (0.0, 0.1, 0.3, 0.6, 1.1)


def medians(result: dict, algorithms) -> dict:
    """The medians over seeds of one scenario's ratios and wall times."""
    rows = result["rows"]
    med = lambda key: float(np.median([r[key] for r in rows]))  # noqa: E731
    out = {"hyb_ref": med("hyb_ref"), "wall_hybrid_s": med("wall_hybrid_s"), "cpu_hybrid_s": med("cpu_hybrid_s"),
           "n_eval": med("n_eval")}
    if "hvn_reference" in rows[0]:     # where a shortfall against the reference lies
        share = lambda key: float(np.median([r[key] / r["hv_reference"] for r in rows]))  # noqa: E731
        out.update({"n_candidates": med("n_candidates"), "refn_ref": share("hvn_reference"),
                    "arch_ref": share("hv_hybrid_archive"), "archn_ref": share("hvn_hybrid_archive"),
                    "other_ref": float(np.median([max(r[f"hv_{a}"] for a in algorithms) / r["hv_reference"]
                                                  for r in rows]))})
    for a in algorithms:
        out.update({f"ratio_{a}": med(f"ratio_{a}"), f"ratio10_{a}": med(f"ratio10_{a}"),
                    f"wall_{a}_s": med(f"wall_{a}_s"), f"cpu_{a}_s": med(f"cpu_{a}_s")})
    return out

def table(results: list[dict], algorithms) -> list[str]:
    """Markdown: per scenario the medians of hybrid/algorithm (whole front / best 10), the
    hybrid against the reference front, and the wall times."""
    head = ("| scenario | seeds | evaluations | hybrid / reference | " + " | ".join(algorithms) + " |")
    lines = [head, "|" + "---|" * (4 + len(algorithms))]
    for res in results:
        m = medians(res, algorithms)
        cells = [f"{_cell(m[f'ratio_{a}'])} / {_cell(m[f'ratio10_{a}'])}" for a in algorithms]
        lines.append(f"| {res['name']} | {res['seeds']} | {m['n_eval']:.0f} | {m['hyb_ref']:.3f} | "
                     + " | ".join(cells) + " |")
    lines += ["", "Time per run, median over seeds: CPU seconds of this process (wall seconds).", "",
              "| scenario | hybrid | " + " | ".join(algorithms) + " | reference runs (all, wall) |",
              "|" + "---|" * (3 + len(algorithms))]
    for res in results:
        m = medians(res, algorithms)
        lines.append(f"| {res['name']} | {m['cpu_hybrid_s']:.2f} ({m['wall_hybrid_s']:.2f}) | "
                     + " | ".join(f"{m[f'cpu_{a}_s']:.2f} ({m[f'wall_{a}_s']:.2f})" for a in algorithms)
                     + f" | {sum(res['long_wall_s'].values()):.0f} s |")
    return lines

def shortfall(results: list[dict], algorithms) -> list[str]:
    """Markdown: per scenario, against the reference front's HV (medians over seeds), the hybrid's
    candidates, the best subset of as many points of the reference front (what any that many
    candidates could reach), and the hybrid's archive (every feasible non-dominated path it
    evaluated) whole and its best subset of that size (what its selection could have kept)."""
    lines = ["| scenario | reference | candidates | candidates / reference | best n of the reference | "
             "hybrid archive, whole | best n of the archive | best other algorithm, whole |", "|" + "---|" * 8]
    for res in results:
        m = medians(res, algorithms)
        if "refn_ref" not in m:
            continue
        lines.append(f"| {res['name']} | {reference_label(res)} | {m['n_candidates']:.0f} | {m['hyb_ref']:.3f} | "
                     f"{m['refn_ref']:.3f} | {m['arch_ref']:.3f} | {m['archn_ref']:.3f} | {m['other_ref']:.3f} |")
    return lines + [""] + [f"- {res['name']}: {reading(medians(res, algorithms))}" for res in results
                           if "refn_ref" in medians(res, algorithms)]


def reading(m: dict, target: float = 0.98) -> str:
    """What one scenario's shortfall row says about the target ``target`` x the reference."""
    n = f"{m['n_candidates']:.0f}"
    if m["hyb_ref"] >= target:
        return f"met ({m['hyb_ref']:.3f})"
    if m["refn_ref"] < target:
        return (f"no {n} points of the reference front reach {target:g} (best {n}: {m['refn_ref']:.3f}): "
                f"the target needs more than {n} candidates")
    if m["archn_ref"] < target:
        other = (f"; no other algorithm's whole front at the same budget reaches it either (the best: "
                 f"{m['other_ref']:.3f})" if m.get("other_ref", 1.0) < target else "")
        return (f"the hybrid's archive holds no {n} paths that reach {target:g} (its best {n}: "
                f"{m['archn_ref']:.3f}, whole {m['arch_ref']:.3f}) while {n} points of the reference do "
                f"({m['refn_ref']:.3f}): the shortfall is in the search, not in picking {n} candidates" + other)
    return (f"the hybrid's archive holds {n} paths reaching {m['archn_ref']:.4f}; its pick of {n} keeps "
            f"{below(m['hyb_ref'], target)}: the shortfall is in the pick")


def below(value: float, target: float) -> str:
    """``value`` (< ``target``) to 3 decimals, or to 4 where 3 would round it up to the target."""
    return f"{value:.3f}" if round(value, 3) < target else f"{value:.4f}"


def staircase_area(Z: np.ndarray, a: float, b: float, ref: float = 1.1) -> float:
    """The area the normalised points ``Z (n, 2)`` (minimised) dominate below (ref, ref) with
    ``a <= f1 < b``: at f1 = x the staircase stands at the least f2 of the points with f1 <= x."""
    Z = np.asarray(Z, float).reshape(-1, 2)
    Z = Z[np.all(Z < ref, axis=1)]
    if not len(Z):
        return 0.0
    Z = Z[np.argsort(Z[:, 0], kind="stable")]
    x = np.r_[Z[:, 0], ref]
    return float(np.sum((np.clip(x[1:], a, b) - np.clip(x[:-1], a, b)) * (ref - np.minimum.accumulate(Z[:, 1]))))


def where_lost(res: dict) -> dict:
    """Where on the front the first seed's candidates lose hypervolume against the reference, in
    that seed's normalisation (every front of the seed and the reference): ``bands`` the share of
    the reference's HV lost in each :data:`BANDS` interval of f1 (their sum is 1 - candidates /
    reference), ``short_m`` the shortest candidate's f1 above the reference's shortest (m),
    ``safe`` the safest candidate's f2 over the reference's least f2."""
    R, C = res["reference"], res["fronts"]["hybrid"]
    every = np.vstack([F for F in [R, *res["fronts"].values()] if len(F)])
    lo, span = every.min(axis=0), np.where(every.max(axis=0) > every.min(axis=0), np.ptp(every, axis=0), 1.0)
    ZR, ZC = (R - lo) / span, (C - lo) / span
    whole = staircase_area(ZR, 0.0, 1.1)
    bands = [(staircase_area(ZR, a, b) - staircase_area(ZC, a, b)) / whole for a, b in zip(BANDS[:-1], BANDS[1:])]
    return {"bands": bands, "short_m": float(C[:, 0].min() - R[:, 0].min()), "safe": float(C[:, 1].min() / R[:, 1].min())}


def where_lost_table(results: list[dict]) -> list[str]:
    """Markdown: :func:`where_lost` per scenario."""
    names = [f"f1 {a:g}-{b:g}" for a, b in zip(BANDS[:-1], BANDS[1:])]
    lines = ["| scenario | seed | lost, whole | " + " | ".join(names) + " | shortest candidate - shortest "
             "of the reference | safest candidate's f2 / the reference's least |", "|" + "---|" * (5 + len(names))]
    for res in results:
        w = where_lost(res)
        lines.append(f"| {res['name']} | {res['rows'][0]['seed']} | {sum(w['bands']):.3f} | "
                     + " | ".join(f"{v:.3f}" for v in w["bands"]) + f" | {w['short_m']:.1f} m | {w['safe']:.3f} |")
    return lines


def _cell(ratio: float) -> str:
    """A ratio for the table: infinite where the algorithm found no feasible path."""
    return "inf (none feasible)" if ratio == float("inf") else "n/a" if ratio != ratio else f"{ratio:.3f}"


def verdicts(results: list[dict], algorithms) -> list[str]:
    """Each target, met or missed, with the scenarios and algorithms that miss it."""
    short = [(r["name"], a, medians(r, algorithms)[f"ratio_{a}"]) for r in results for a in algorithms
             if medians(r, algorithms)[f"ratio_{a}"] < 1.0]
    short10 = [(r["name"], a, medians(r, algorithms)[f"ratio10_{a}"]) for r in results for a in algorithms
               if medians(r, algorithms)[f"ratio10_{a}"] < 1.0]
    ref = [(r["name"], medians(r, algorithms)["hyb_ref"]) for r in results
           if medians(r, algorithms)["hyb_ref"] < 0.98]
    say = lambda misses: "; ".join(f"{n} vs {a}: {v:.3f}" for n, a, v in misses)  # noqa: E731
    return ["- candidates >= 1.00 x every algorithm's whole front: "
            + ("met on every scenario" if not short else f"missed ({say(short)})"),
            f"- candidates >= 1.00 x every algorithm's best {BEST_K}: "
            + ("met on every scenario" if not short10 else f"missed ({say(short10)})"),
            "- candidates >= 0.98 x the reference front: "
            + ("met on every scenario" if not ref else
               "missed (" + "; ".join(f"{n}: {below(v, 0.98)}" for n, v in ref) + ")")]

def plot(results: list[dict], path: Path, algorithms) -> None:
    """The first seed's fronts of every scenario over the reference front (objective units)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(results)
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.8 * rows), squeeze=False,
                             layout="constrained")
    markers = dict(zip(algorithms, "osDvPX"))
    for ax, res in zip(axes.flat, results):
        R = res["reference"]
        ax.plot(R[:, 0] / 1e3, R[:, 1], "-", color="0.6", lw=2.5, drawstyle="steps-post",
                label="reference front (best known)")
        for a in algorithms:
            F = res["fronts"][a]
            ax.plot(F[:, 0] / 1e3, F[:, 1], markers[a], mfc="none", ms=5, label=a)
        H = res["fronts"]["hybrid"]
        ax.plot(H[:, 0] / 1e3, H[:, 1], "^", color="k", ms=8, label="hybrid candidates")
        ax.set_title(f"{res['name']} (seed {res['rows'][0]['seed']}, {res['rows'][0]['n_eval']} evaluations)",
                     fontsize=9)
        ax.set_xlabel("f1 length (km)")
        ax.set_ylabel("f2 risk")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_axis_off()
    handles, names = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=4 if cols > 1 else 2, fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)

def runnable(command: str) -> str:
    """A command as the docs page shows it, to be run from the repository's root: a path inside
    the repository relative to it, any other absolute path (a scratch file of --save / --merge)
    by its file name alone."""
    root = Path(__file__).resolve().parent.parent
    out = []
    for arg in command.split(" "):
        p = Path(arg)
        if p.is_absolute():
            arg = p.relative_to(root).as_posix() if p.is_relative_to(root) else p.name
        out.append(arg)
    return " ".join(out)


def reference_label(res: dict) -> str:
    """How a scenario's reference front was made: ``"10x"``, or ``"1x + saved 10x"`` when a front
    saved by another run (``--reference-from``) was merged in."""
    saved = res.get("saved_factor")
    return f"{res['factor']:g}x" + (f" + saved {saved:g}x" if saved else "")


def write_docs(results: list[dict], folder: Path, command: str, algorithms) -> None:
    """docs/moea-benchmark.md and its figure."""
    from datetime import datetime, timezone

    quick = results[0]["quick"]
    if any(r["quick"] != quick for r in results):
        raise SystemExit("the merged results were run with and without --quick")
    counts = sorted({r["seeds"] for r in results})
    seeds = (f"{counts[0]} seed(s) per scenario" if len(counts) == 1
             else "seeds per scenario as the first table says")
    factors = sorted({r["factor"] for r in results})
    factor = " or ".join(f"{f:g}x" for f in factors) + ("" if len(factors) == 1 else " (each scenario's in the last table)")

    folder = Path(folder)
    plot(results, folder / "moea-benchmark.png", algorithms)
    date = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    text = [
        "# The hybrid planner against other multi-objective algorithms", "",
        "*Regenerated by `benchmarks/bench_moea.py` (this page and `moea-benchmark.png`); do not edit by hand.*", "",
        f"Run {date} from the repository's root: "
        + ", ".join(f"`{runnable(c)}` (code at {v})" for c, v in
                    dict.fromkeys((r.get("command", command), r.get("code", "a commit not recorded"))
                                  for r in results))
        + (f", tabulated by `{runnable(command)}`" if "--merge" in command else "") + f" ({seeds}"
        + (", the reduced `--quick` budget" if quick else ", each scenario's own budget")
        + f", reference runs at {factor}). The machine was shared with other work: wall times are "
        "indicative only.", "",
        "What is compared: the hybrid planner's final candidates (at most 10 paths, what plan-then-fly "
        "flies) against each of pymoo's algorithms given exactly the number of path evaluations the hybrid "
        "used (its lattice and lifted seeds included), the scenario's population size and pymoo's "
        "defaults otherwise (MOEA/D is left out: pymoo's MOEA/D refuses constraints). Hypervolume of "
        "feasible points, both objectives minimised, normalised per seed by the ideal and nadir of every "
        "front of that seed and the reference front, reference point (1.1, 1.1). The reference front is "
        f"the best known: the hybrid and every algorithm run again at {factor} the budget, merged with the archive "
        "(every feasible non-dominated path evaluated) of every run of every seed"
        + (" and, where the last table says *saved*, with the reference front another run of this script "
           "saved for that scenario (`--reference-from`; its factor given; those paths were evaluated by the "
           "code of that run, named on the page it wrote)" if any(r.get("saved_factor") for r in results)
           else "") + ".", "",
        "## Hypervolume ratios (median over seeds)", "",
        f"Each algorithm's cell: HV(hybrid candidates) / HV(its whole final front) / HV(its best {BEST_K} "
        "points of that front, chosen exactly); above 1: the candidates cover more.", "",
        *table(results, algorithms), "",
        "## Targets", "", *verdicts(results, algorithms), "",
        "## Where the shortfall against the reference lies", "",
        "Medians over seeds of each HV divided by the reference front's HV, n = the hybrid's number of "
        "candidates. *Best n of the reference*: the best n points of the reference front, chosen exactly "
        "(no n candidates can cover more). *Hybrid archive*: every feasible non-dominated path the hybrid "
        "evaluated, whole and its best n (what a selection of n from what it found could keep). *Best other "
        "algorithm*: the largest HV of any compared algorithm's whole final front at the same budget.", "",
        *shortfall(results, algorithms), "",
        "Where on the front, the first seed (the figure's): the share of the reference front's HV the "
        "candidates miss in each band of normalised f1 (0: the reference's shortest path, 1: the longest "
        "of every front; the bands sum to 1 - candidates / reference in that seed), and how far the "
        "candidates' two ends fall short of the reference's.", "",
        *where_lost_table(results), "",
        "`python benchmarks/bench_hybrid_split.py <scenario>.pkl` (a file `--save` wrote) runs the hybrid "
        "again with NSGA-II given 10 %, 50 % or 75 % of the same total budget (the default: 25 %), with its "
        "local search in one part or 10 (the default: 5, each re-picking its members from the archive, "
        "`ls_phases`), and at "
        "3x the generations, against that scenario's reference front: whether the search falls short for "
        "its budget, its split or its local search.", "",
        "![fronts](moea-benchmark.png)", "",
        "The figure: the first seed of every scenario; grey: the reference front; markers: each "
        "algorithm's final feasible front; black triangles: the hybrid's candidates.", ""]
    (folder / "moea-benchmark.md").write_text("\n".join(text), encoding="utf-8")
