"""Figures 3-10 of the paper, drawn with the layers' own plotting helpers.

F3/F4 come from :mod:`homenav.plotting.fuzzy` (the paper's controller), F5 from
:mod:`homenav.plotting.planning` (Dijkstra, Euclidean A*, JPS, adaptive JPS on the home map's fixed
query), F6-F10 from :mod:`homenav.plotting.navigation` on representative episodes: the first
evaluation seed (seed 0) of each configuration compared, run again here for its per-step log (the
same seed gives the same episode as in the results). A figure whose helper is missing is skipped
with the reason, never faked.
"""

from __future__ import annotations

import importlib
from pathlib import Path

from homenav.experiments import configs
from homenav.experiments.jobs import build_scenario, resolve_map

REPRESENTATIVE_SEED = 0


def _episode(strategy: str, policy: str, seed: int = REPRESENTATIVE_SEED, map_id: str = "home"):
    from homenav.sim.episode import run_episode

    d = configs.BASE_DISTANCE if strategy == "look-ahead" else None
    return run_episode(build_scenario(configs.episode_config(map_id, strategy, d, policy), seed), seed)


def _save(fig, path: Path) -> Path:
    from homenav.plotting.navigation import save_figure

    return save_figure(fig, path, dpi=110)


def make_figures(names: tuple[str, ...], out: Path) -> tuple[dict[str, Path], dict[str, str]]:
    """Draw the requested figures into ``out/figures``; returns (name -> path, name -> why skipped)."""
    fig_dir = Path(out) / "figures"
    done: dict[str, Path] = {}
    skipped: dict[str, str] = {}
    cache: dict = {}

    def ep(strategy, policy):
        key = (strategy, policy)
        if key not in cache:
            cache[key] = _episode(strategy, policy)
        return cache[key]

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

                info = resolve_map("home")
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
            else:
                from homenav.plotting import navigation as nav

                grid = resolve_map("home").grid
                if name in ("F6", "F7"):
                    runs = [ep("all-jump-points", "fixed"), ep("look-ahead", "fixed")]
                    labels = ["all jump points (traditional)", "look-ahead"]
                else:
                    runs = [ep("look-ahead", p) for p in ("fixed", "fuzzy", "pso")]
                    labels = ["fixed-weight DWA", "fuzzy DWA", "PSO-DWA"]
                if name in ("F6", "F8"):  # the trajectory helper adds each run's outcome itself
                    fig = nav.trajectory_figure(grid, runs, labels)
                else:
                    labels = [f"{lab} ({r.outcome})" for lab, r in zip(labels, runs, strict=True)]
                    if name == "F9":
                        fig = nav.weights_figure([runs[1]], [labels[1]])
                    else:
                        fig = nav.velocity_figure(runs, labels)
                _save(fig, path)
            done[name] = path
        except (ImportError, AttributeError, TypeError) as exc:
            skipped[name] = f"plotting helper unavailable ({exc})"
    return done, skipped
