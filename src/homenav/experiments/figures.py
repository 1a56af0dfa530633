"""Figures 3-10 of the paper, drawn with the layers' own plotting helpers.

F3/F4 come from :mod:`homenav.plotting.fuzzy` (the paper's controller), F5 from
:mod:`homenav.plotting.planning` (Dijkstra, Euclidean A*, JPS, adaptive JPS on the home map's fixed
query), F6-F10 from :mod:`homenav.plotting.navigation` on one representative seed per figure pair,
run again here for its per-step log (the same seed gives the same episode as in the results; the
rerun is checked against the recorded outcome and time).

The representative seed is chosen by a stated rule from the recorded results, never by how the
figure looks (:func:`representative_seed`): among the evaluation seeds where every configuration
the figure compares reached the goal, the seed whose mean navigation time over those
configurations is the median (the lower median for an even count; ties go to the smaller seed).
F6/F7 compare Table 10's two strategies; F8-F10 Table 11's three weight policies (F9 shows the
fuzzy run of that seed). The rule and the chosen seed are printed under each figure. A figure
whose helper is missing is skipped with the reason, never faked.
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path

from homenav.experiments import configs
from homenav.experiments.jobs import build_scenario, resolve_map

#: the seed used when the results a figure would be chosen from are missing
FALLBACK_SEED = 0
#: figure -> (table, the labels it compares, in drawing order)
FIGURE_SOURCES = {
    "F6": ("T10", ("all-jump-points", "look-ahead")),
    "F7": ("T10", ("all-jump-points", "look-ahead")),
    "F8": ("T11", ("fixed", "fuzzy", "pso")),
    "F9": ("T11", ("fixed", "fuzzy", "pso")),
    "F10": ("T11", ("fixed", "fuzzy", "pso")),
}
LABELS = {
    "all-jump-points": "all jump points (traditional)",
    "look-ahead": "look-ahead",
    "fixed": "fixed-weight DWA",
    "fuzzy": "fuzzy DWA",
    "pso": "PSO-DWA",
}


def source_rows(names: tuple[str, ...], reps: int, main_map: str = "home") -> list[configs.Row]:
    """The table rows Figures 6-10 among ``names`` are chosen from (episodes on ``main_map``)."""
    out: list[configs.Row] = []
    for table in sorted({FIGURE_SOURCES[n][0] for n in names if n in FIGURE_SOURCES}):
        labels = {lab for n, (t, labs) in FIGURE_SOURCES.items() if t == table for lab in labs}
        out += [r for r in configs.build_rows((table,), reps, (main_map,), scopes=(configs.PRIMARY_CONFIG,))
                if r.scope == configs.PRIMARY_CONFIG and r.map == main_map and r.label in labels]
    return out


def representative_seed(runs: dict[str, list[dict]]) -> tuple[int | None, str]:
    """The seed a figure comparing ``runs`` shows, and the sentence stating why.

    Parameters
    ----------
    runs : dict
        Label -> per-seed result dicts (each with ``seed``, ``success`` and ``navigation_time_s``;
        ``navigation_time_s_all`` is used when no seed has every configuration arriving).

    Returns
    -------
    (int or None, str)
        The seed (None without data) and the rule with its outcome, for the caption.

    Examples
    --------
    >>> a = [{"seed": s, "success": True, "navigation_time_s": t} for s, t in [(0, 30), (1, 20), (2, 25)]]
    >>> b = [{"seed": s, "success": s != 2, "navigation_time_s": t} for s, t in [(0, 10), (1, 12), (2, 9)]]
    >>> representative_seed({"a": a, "b": b})[0]
    1
    """
    if not runs or any(not v for v in runs.values()):
        return None, "no recorded episodes to choose from"
    by_seed = [{x["seed"]: x for x in lst} for lst in runs.values()]
    common = sorted(set.intersection(*(set(d) for d in by_seed)))
    if not common:
        return None, "no seed recorded for every configuration"
    k = len(runs)

    def mean_of(seed: int, key: str) -> float:
        vals = [d[seed].get(key) for d in by_seed]
        nums = [v for v in vals if v is not None]
        return math.nan if len(nums) < len(vals) else sum(float(v) for v in nums) / k

    arrived = [s for s in common if all(bool(d[s].get("success")) for d in by_seed)]
    what = "all" if k > 2 else "both"
    if arrived:
        ranked = sorted(arrived, key=lambda s: (mean_of(s, "navigation_time_s"), s))
        seed = ranked[(len(ranked) - 1) // 2]
        return seed, (
            f"Seed {seed}, chosen by rule: among the {len(arrived)} of {len(common)} seeds where {what} "
            f"reached the goal, the one with the median mean navigation time "
            f"({mean_of(seed, 'navigation_time_s'):.2f} s; lower median, ties to the smaller seed)."
        )
    ranked = sorted((s for s in common if not math.isnan(mean_of(s, "navigation_time_s_all"))),
                    key=lambda s: (mean_of(s, "navigation_time_s_all"), s))
    if not ranked:
        return common[0], f"Seed {common[0]}: the first recorded seed (no episode times recorded)."
    seed = ranked[(len(ranked) - 1) // 2]
    return seed, (
        f"Seed {seed}, chosen by rule: on no seed of {len(common)} did {what} reach the goal, so the seed "
        f"with the median mean episode time (to arrival, collision or time limit; "
        f"{mean_of(seed, 'navigation_time_s_all'):.2f} s)."
    )


def _save(fig, path: Path) -> Path:
    from homenav.plotting.navigation import save_figure

    return save_figure(fig, path, dpi=110)


def make_figures(
    names: tuple[str, ...],
    out: Path,
    samp: dict[tuple, list[dict]] | None = None,
    rows: list[configs.Row] | None = None,
    main_map: str = "home",
) -> tuple[dict[str, Path], dict[str, str], dict[str, str]]:
    """Draw the requested figures into ``out/figures``.

    Parameters
    ----------
    names : tuple of str
        Figure (and table) names; only figures are drawn.
    out : Path
        The reproduction folder.
    samp : dict, optional
        :func:`homenav.experiments.tables.samples` of ``rows``: the recorded episodes the
        representative seeds are chosen from.
    rows : list of Row, optional
        The rows behind ``samp`` (their configurations are rerun for the per-step logs).
    main_map : str
        The map of Figures 5-10.

    Returns
    -------
    (dict, dict, dict)
        name -> path drawn, name -> why skipped, name -> caption (the selection rule and seed).
    """
    fig_dir = Path(out) / "figures"
    done: dict[str, Path] = {}
    skipped: dict[str, str] = {}
    captions: dict[str, str] = {}
    samp = samp or {}
    row_by = {(r.table, r.label): r for r in rows or []
              if r.scope == configs.PRIMARY_CONFIG and r.map == main_map}
    episodes: dict = {}

    def pick(name: str):
        table, labels = FIGURE_SOURCES[name]
        labels = tuple(lab for lab in labels if (table, lab) in row_by) or labels
        runs = {lab: samp.get((table, configs.PRIMARY_CONFIG, main_map, lab), []) for lab in labels}
        seed, why = representative_seed(runs)
        if seed is None:
            seed, why = FALLBACK_SEED, f"Seed {FALLBACK_SEED} (the first evaluation seed): {why}."
        results = []
        mismatch = []
        for lab in labels:
            key = (table, lab, seed)
            if key not in episodes:
                episodes[key] = _rerun(table, lab, seed, row_by, main_map)
            res = episodes[key]
            results.append(res)
            rec = next((x for x in runs.get(lab, []) if x["seed"] == seed), None)
            if rec is not None and not _same_episode(res, rec):
                mismatch.append(lab)
        if mismatch:
            why += f" The rerun of {', '.join(mismatch)} differs from the recorded episode."
        return labels, results, why

    for name in names:
        if name not in configs.FIGURE_NAMES:
            continue
        path = fig_dir / f"{name}.png"
        try:
            if name in ("F3", "F4"):
                fz = importlib.import_module("homenav.plotting.fuzzy")
                from homenav.local.fuzzy import paper_controller

                if name == "F3":
                    fz.plot_memberships(paper_controller(), path)
                else:
                    fz.plot_surfaces(paper_controller(), path)
            elif name == "F5":
                from homenav.plotting.planning import save_plan_figure
                from homenav.search import make_planner

                info = resolve_map(main_map)
                res, masks = [], {}
                for p, kw in (
                    ("dijkstra", {}),
                    ("astar-euclidean", {}),
                    ("jps", {}),
                    ("adaptive-jps", {"alpha": configs.ALPHA, "window": configs.WINDOW}),
                ):
                    r, expanded, touched = make_planner(p, **kw).plan_traced(
                        info.grid, info.fixed_start, info.fixed_goal)
                    res.append(r)
                    masks[r.planner] = (expanded, touched)
                save_plan_figure(path, info.grid, res, info.fixed_start, info.fixed_goal, masks=masks)
                captions[name] = f"The {main_map} map's fixed query; every planner's search is deterministic."
            else:
                from homenav.plotting import navigation as nav

                grid = resolve_map(main_map).grid
                labels, runs, why = pick(name)
                names_shown = [LABELS.get(lab, lab) for lab in labels]
                if name in ("F6", "F8"):  # the trajectory helper adds each run's outcome itself
                    fig = nav.trajectory_figure(grid, runs, names_shown)
                else:
                    names_shown = [f"{lab} ({r.outcome})" for lab, r in zip(names_shown, runs, strict=True)]
                    if name == "F9":
                        i = labels.index("fuzzy") if "fuzzy" in labels else 0
                        fig = nav.weights_figure([runs[i]], [names_shown[i]])
                    else:
                        fig = nav.velocity_figure(runs, names_shown)
                _save(fig, path)
                captions[name] = why
            done[name] = path
        except (ImportError, AttributeError, TypeError) as exc:
            skipped[name] = f"plotting helper unavailable ({exc})"
    return done, skipped, captions


def _rerun(table: str, label: str, seed: int, row_by: dict, main_map: str):
    from homenav.sim.episode import run_episode

    row = row_by.get((table, label))
    if row is not None:
        cfg = row.config
    else:  # no row given: the table's configuration as configs builds it
        cfg = next(r.config for r in configs.build_rows((table,), 1, (main_map,),
                                                        scopes=(configs.PRIMARY_CONFIG,))
                   if r.scope == configs.PRIMARY_CONFIG and r.label == label)
    return run_episode(build_scenario(cfg, seed), seed)


def _same_episode(res, rec: dict) -> bool:
    m = res.metrics.as_dict()
    t = m.get("navigation_time_s")
    t_rec = rec.get("navigation_time_s_all", rec.get("navigation_time_s"))
    same_time = t is None or t_rec is None or abs(float(t) - float(t_rec)) <= 1e-9
    return m.get("outcome") == rec.get("outcome") and same_time
