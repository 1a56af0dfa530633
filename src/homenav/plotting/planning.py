"""Figures of the global layer: one planner's search on the map, or several side by side (paper Fig. 5).

Each panel shows the map, the cells the search touched and expanded (when the caller has them),
the path, its jump points, and start/goal. Figures are built on a bare ``matplotlib.figure.Figure``
(no pyplot, so no GUI backend is needed) and written atomically.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from homenav.fileio import atomic_save
from homenav.maps.grid import GridMap
from homenav.plotting.style import (
    COLORS,
    JUMP_POINTS,
    draw_cells,
    draw_grid,
    draw_path,
    draw_points,
    draw_start_goal,
    fit_legend,
)
from homenav.plotting.style import point_label as _point_label
from homenav.search.result import PlanResult

#: ``{planner name: (expanded mask or None, touched mask or None)}``, masks of ``grid.shape``
Masks = Mapping[str, tuple]


def plot_plan(ax, grid: GridMap, result: PlanResult, start_cell, goal_cell, *, expanded=None, touched=None,
              title: str | None = None, legend: bool = True):
    """Draw one query's answer on ``ax``.

    ``expanded`` and ``touched`` are optional boolean masks (``grid.shape``) of the cells the search
    expanded and scanned; touched cells are drawn under expanded ones. With ``legend`` the legend
    sits right of the axes. Returns the legend handles (each with its label).
    """
    draw_grid(ax, grid)
    handles = []
    if touched is not None:
        draw_cells(ax, grid, touched, COLORS["touched"], zorder=1)
        handles.append(Patch(color=COLORS["touched"], label="touched"))
    if expanded is not None:
        draw_cells(ax, grid, expanded, COLORS["expanded"], zorder=2)
        handles.append(Patch(color=COLORS["expanded"], label="expanded"))
    if result.found and len(result.path):
        handles.append(draw_path(ax, grid, result.path, label="path"))
        if len(result.jump_points):
            label = point_label(result)
            marker = "o" if label == JUMP_POINTS else "s"
            handles.append(draw_points(ax, grid, result.jump_points, marker=marker, size=22, label=label))
    handles.extend(draw_start_goal(ax, grid, start_cell, goal_cell))
    if title is None:
        title = _default_title(result)
    ax.set_title(title, fontsize=9)
    if legend:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    return handles


def point_label(result: PlanResult) -> str:
    """What ``result.jump_points`` are called (:func:`homenav.plotting.style.point_label`)."""
    return _point_label(result.planner)


def _default_title(result: PlanResult) -> str:
    if not result.found:
        return f"{result.planner}: no path\n({result.reason or 'unreachable'})"
    return (f"{result.planner}: cost {result.cost_cells:.2f} cells, {result.time_s * 1e3:.2f} ms\n"
            f"expanded {result.expanded}, touched {result.touched}, "
            f"{len(result.jump_points)} {point_label(result)}")


def plan_figure(grid: GridMap, results: Sequence[PlanResult], start_cell, goal_cell,
                masks: Masks | None = None, max_cols: int = 3) -> Figure:
    """A figure with one panel per result, side by side in as few rows as ``max_cols`` allows.

    The rows are then filled evenly (4 panels: 2 x 2, as the paper's Fig. 5 (a)-(d); 5: 3 + 2),
    so no row is left with a single panel beside empty ones when a balanced layout exists.
    """
    if not results:
        raise ValueError("plan_figure needs at least one result")
    if max_cols < 1:
        raise ValueError(f"max_cols must be >= 1, got {max_cols}")
    masks = masks or {}
    n = len(results)
    nrows = math.ceil(n / max_cols)
    ncols = math.ceil(n / nrows)
    aspect = grid.rows / grid.cols
    panel = 4.2
    fig = Figure(figsize=(panel * ncols, panel * aspect * nrows + 0.7 * nrows + 0.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    labels: dict = {}
    for ax, res in zip(axes, results, strict=False):
        expanded, touched = masks.get(res.planner, (None, None))
        for h in plot_plan(ax, grid, res, start_cell, goal_cell, expanded=expanded, touched=touched,
                           legend=False):
            labels.setdefault(h.get_label(), h)
    for ax in axes[n:]:
        ax.set_axis_off()
    fit_legend(fig, list(labels.values()), loc="outside lower center", fontsize=8)
    title = grid.name or "map"
    fig.suptitle(f"{title}: {grid.rows} x {grid.cols} cells at {grid.resolution_m:g} m", fontsize=10)
    return fig


def save_plan_figure(path, grid: GridMap, results: Sequence[PlanResult], start_cell, goal_cell,
                     masks: Masks | None = None, dpi: int = 150) -> None:
    """Write :func:`plan_figure` to ``path`` atomically (format from the suffix, e.g. ``.png``)."""
    fig = plan_figure(grid, results, start_cell, goal_cell, masks=masks)
    atomic_save(path, lambda tmp: fig.savefig(tmp, dpi=dpi))
