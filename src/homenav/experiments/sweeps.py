"""When does each claim hold: our effect per sweep condition, as tables and figures (issue 9, item 3).

A sweep (``homenav reproduce --sweep ...``, :func:`homenav.experiments.configs.parse_sweep`) runs the
claims of :data:`~homenav.experiments.configs.SWEEP_CLAIMS` under conditions the paper's one map
cannot vary: generated homes by clutter level (the fraction of cells furniture covers; the walls of
a layout seed are the same at every level, only the furniture changes) and by size, and every real
home map of the shared data. Each condition is a scope of its own (``sweep:<axis>=<level>``), with
its own Holm family; its effect is the comparison pooled over the condition's maps (paired by map
and seed), or the one map's for a real map. Nothing about a condition is chosen by its result:
levels are evenly spaced, layouts are seeds ``500 ..``, real maps are all ROS maps and the first N
HouseExpo renders by id.

:func:`condition_effects` collects the effects; :func:`make_sweep_figures` draws one figure per
claim (a panel per axis: our effect with its 95 % CI against the condition, the verdict by colour,
the paper's change on its own map as a dashed line); :func:`sweep_md` writes the report section.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import cast

from homenav.experiments import configs, paper
from homenav.experiments.tables import Comparison

#: marker colour per verdict in the sweep figures
VERDICT_COLOURS = {
    "reproduces": "#1a9850", "same direction, smaller": "#91cf60", "same direction, larger": "#66bd63",
    "no effect": "#fdae61", "opposite": "#d73027", "differs": "#d73027", "inconclusive": "#999999",
    "untested": "#cccccc",
}


def _claim(cid: str) -> paper.Claim | None:
    base = cid[:-1] if cid.endswith("s") else cid
    return next((c for c in paper.CLAIMS if c.cid == base), None)


def condition_effects(sweep: configs.Sweep, comps: list[Comparison]) -> dict[str, list[tuple]]:
    """``claim id -> [(level, Comparison or None), ...]`` in the sweep's order: the comparison pooled
    over a condition's maps (the single map's for a one-map condition)."""
    out: dict[str, list[tuple]] = {}
    for cid in configs.SWEEP_CLAIMS:
        lst = []
        for lv in sweep.levels:
            want = "pooled" if len(lv.maps) > 1 else configs.map_label(lv.maps[0])
            c = next((c for c in comps if c.claim.cid == cid and c.scope == lv.scope and c.map == want), None)
            lst.append((lv, c))
        if any(c is not None for _, c in lst):
            out[cid] = lst
    return out


@functools.lru_cache(maxsize=256)
def achieved_clutter(map_id: str) -> float:
    """The fraction of cells furniture covers on a generated layout (nan for another map)."""
    if not map_id.startswith("layout:"):
        return math.nan
    from homenav.experiments.jobs import WORK_RESOLUTION_M, parse_layout_id
    from homenav.tasks.layouts import home_layout

    seed, r, c, clutter = parse_layout_id(map_id)
    return home_layout(seed, r, c, WORK_RESOLUTION_M, clutter=clutter).clutter_fraction


def _x(lv: configs.SweepLevel) -> float:
    """The x position of a clutter or size level (a real map's level is its label: not called)."""
    # parse_sweep makes a clutter level a float fraction and a size level an int side
    level = cast(float, lv.level)
    return 100.0 * level if lv.axis == "clutter" else level


def _claim_head(cid: str) -> str:
    """A sweep table's column head of claim ``cid``: its metric and the paper's change."""
    c = _claim(cid)
    metric, paper_pct = (c.metric, c.paper_change_pct) if c else ("", math.nan)
    return f"{cid} ({metric}; paper {paper_pct:+.1f} %)"


AXIS_TITLES = {"clutter": "furniture clutter (% of cells), generated 40 x 40 homes",
               "size": "side of generated homes (cells at 0.2 m)", "real": "real home maps"}


def make_sweep_figures(out: Path, sweep: configs.Sweep, comps: list[Comparison]) -> dict[str, Path]:
    """One PNG per claim under ``out/figures`` (``sweep_<claim>.png``); returns ``name -> path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from homenav.plotting.navigation import save_figure

    effects = condition_effects(sweep, comps)
    paths: dict[str, Path] = {}
    axes_present = sweep.axes
    for cid, lst in effects.items():
        claim = _claim(cid)
        used: set[str] = set()
        fig, axs = plt.subplots(1, len(axes_present), figsize=(4.6 * len(axes_present), 3.6), squeeze=False)
        for ax, axis in zip(axs[0], axes_present, strict=True):
            pts = [(lv, c) for lv, c in lst if lv.axis == axis]
            xs, labels = [], []
            for k, (lv, c) in enumerate(pts):
                x = k if axis == "real" else _x(lv)
                xs.append(x)
                labels.append(str(lv.level))
                if c is None or not c.n or math.isnan(c.change_pct):
                    continue
                lo, hi = c.ci_pct
                err = [[max(0.0, c.change_pct - lo)] if not math.isnan(lo) else [0.0],
                       [max(0.0, hi - c.change_pct)] if not math.isnan(hi) else [0.0]]
                ax.errorbar([x], [c.change_pct], yerr=err, fmt="o", color=VERDICT_COLOURS.get(c.verdict, "k"),
                            ecolor="#555555", capsize=3)
                used.add(c.verdict)
            ax.axhline(0.0, color="#888888", lw=0.8)
            if claim is not None:
                ax.axhline(claim.paper_change_pct, color="#b2182b", ls="--", lw=1.2,
                           label=f"paper, its home map: {claim.paper_change_pct:+.2f} %")
                ax.legend(loc="best", fontsize=7)
            ax.set_title(AXIS_TITLES[axis], fontsize=9)
            ax.set_ylabel("our change (%), 95 % CI", fontsize=8)
            if axis == "real":
                ax.set_xticks(xs)
                ax.set_xticklabels(labels, rotation=60, ha="right", fontsize=6)
            ax.tick_params(labelsize=7)
        title = claim.text if claim is not None else cid
        if cid.endswith("s"):
            title += " (against the strongest fixed baseline)"
        fig.suptitle(f"{cid}: {title} ({claim.metric if claim else ''})", fontsize=9)
        handles = [Line2D([], [], marker="o", ls="", color=VERDICT_COLOURS[v], label=v)
                   for v in VERDICT_COLOURS if v in used]
        if handles:
            fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7, frameon=False)
        fig.tight_layout(rect=(0, 0.06 if handles else 0, 1, 1))
        path = Path(out) / "figures" / f"sweep_{cid}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        save_figure(fig, path, dpi=100)
        plt.close(fig)
        paths[f"sweep_{cid}"] = path
    return paths


def sweep_md(sweep: configs.Sweep, comps: list[Comparison], figures: dict[str, Path]) -> list[str]:
    """The report section of a sweep: the rule, a table per axis, a figure per claim."""
    from homenav.experiments.text import fmt, unwrap

    effects = condition_effects(sweep, comps)
    L = ["", "## When does each claim hold: sweeps", ""]
    L += unwrap(f"""
Each condition runs Table 9's JPS and adaptive JPS on {sweep.reps} seeded random pairs per map and
  Tables 10 and 11's rows on {sweep.reps} episodes per map (configuration paper, SPEC's readings,
  the map's own fixed query and two movers crossing its path), {sweep.layouts} generated layouts
  per generated level (seeds {configs.SWEEP_LAYOUT_SEED0} .. {configs.SWEEP_LAYOUT_SEED0 + sweep.layouts - 1},
  the same walls at every clutter level). A cell is our change pooled over the condition's maps
  (paired by map and seed) with its 95 % CI and its verdict (Holm within the condition); the
  paper's change, on its own home map, is the dashed line of each figure. No condition or map was
  chosen by its result: levels are evenly spaced, real maps are every ROS map and the first
  HouseExpo renders by id.
""")
    for axis in sweep.axes:
        lvls = [lv for lv in sweep.levels if lv.axis == axis]
        cids = [cid for cid in effects if any(lv.axis == axis for lv, _ in effects[cid])]
        if not cids:
            continue
        L += ["", f"### {AXIS_TITLES[axis]}", ""]
        head = ["condition", "maps", "furniture (% of cells)"] + [_claim_head(cid) for cid in cids]
        L.append("| " + " | ".join(head) + " |")
        L.append("|" + "---|" * len(head))
        for lv in lvls:
            clut = [achieved_clutter(m) for m in lv.maps]
            clut = [c for c in clut if not math.isnan(c)]
            cl = fmt(100.0 * sum(clut) / len(clut)) if clut else "–"
            cells = []
            for cid in cids:
                c = next((c for lv2, c in effects[cid] if lv2.scope == lv.scope), None)
                if c is None:
                    cells.append("–")
                elif not c.n:
                    cells.append(f"– ({c.note})")
                else:
                    lo, hi = c.ci_pct
                    base = f" vs {c.claim.baseline}" if cid.endswith("s") else ""
                    cells.append(f"{fmt(c.change_pct)} [{fmt(lo)}, {fmt(hi)}]{base} · {c.verdict}")
            L.append(f"| {lv.level} | {len(lv.maps)} | {cl} | " + " | ".join(cells) + " |")
    for name, p in figures.items():
        L += ["", f"![{name}]({p.as_posix()})"]
    L.append("")
    return L
