"""Shared map drawing for every homenav figure: the grid, cell masks, paths and points in metres.

Everything is drawn in world metres (x right, y up) through :class:`homenav.maps.GridMap`, so
figures of the global and the local layer overlay exactly. Functions take a Matplotlib ``Axes``
and return what they drew; none of them creates a figure or touches pyplot state.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import to_rgba

from homenav.maps.grid import GridMap

#: Colours shared by all figures (free, occupied, expanded, touched, path, jump points, start, goal).
COLORS = {
    "free": "#ffffff",
    "occupied": "#3a3a3a",
    "expanded": "#f4a259",
    "touched": "#bcd8ec",
    "path": "#d62828",
    "jump_points": "#1d3557",
    "start": "#2a9d8f",
    "goal": "#e9c46a",
}


def draw_grid(ax, grid: GridMap, *, free: str = COLORS["free"], occupied: str = COLORS["occupied"],
              zorder: float = 0):
    """Draw ``grid``'s occupancy on ``ax`` in metres (row 0 at the top, as in the map file).

    Sets equal aspect and the axes limits to the map extent. Returns the ``AxesImage``.
    """
    rgba = np.empty((*grid.shape, 4))
    rgba[:] = to_rgba(free)
    rgba[grid.occupied] = to_rgba(occupied)
    im = ax.imshow(rgba, extent=grid.extent_m(), origin="upper", interpolation="nearest", zorder=zorder)
    left, right, bottom, top = grid.extent_m()
    ax.set_xlim(left, right)
    ax.set_ylim(bottom, top)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return im


def draw_cells(ax, grid: GridMap, mask, color: str, alpha: float = 1.0, zorder: float = 1):
    """Shade the cells where boolean ``mask`` (shape ``grid.shape``) is True. Returns the image."""
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != grid.shape:
        raise ValueError(f"mask shape {mask.shape} does not match the grid {grid.shape}")
    rgba = np.zeros((*grid.shape, 4))
    rgba[mask] = to_rgba(color, alpha)
    return ax.imshow(rgba, extent=grid.extent_m(), origin="upper", interpolation="nearest", zorder=zorder)


def cells_mask(grid: GridMap, cells) -> np.ndarray:
    """Boolean mask of ``grid.shape`` that is True at the given ``(n, 2)`` ``(row, col)`` cells."""
    mask = np.zeros(grid.shape, dtype=bool)
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    if len(cells):
        mask[cells[:, 0], cells[:, 1]] = True
    return mask


def draw_path(ax, grid: GridMap, cells, color: str = COLORS["path"], linewidth: float = 2.0,
              zorder: float = 3, **kwargs):
    """Draw the polyline through the centres of ``(n, 2)`` ``(row, col)`` cells. Returns the line."""
    xy = grid.cell_to_world(np.asarray(cells).reshape(-1, 2))
    (line,) = ax.plot(xy[:, 0], xy[:, 1], color=color, linewidth=linewidth, zorder=zorder, **kwargs)
    return line


def draw_points(ax, grid: GridMap, cells, color: str = COLORS["jump_points"], marker: str = "o",
                size: float = 28, zorder: float = 4, **kwargs):
    """Scatter markers at the centres of ``(n, 2)`` ``(row, col)`` cells. Returns the collection."""
    xy = grid.cell_to_world(np.asarray(cells).reshape(-1, 2))
    return ax.scatter(xy[:, 0], xy[:, 1], s=size, c=color, marker=marker, zorder=zorder,
                      edgecolors="white", linewidths=0.6, **kwargs)


def draw_start_goal(ax, grid: GridMap, start_cell, goal_cell, size: float = 90, zorder: float = 5):
    """Mark the start (triangle) and goal (star) cells."""
    s = draw_points(ax, grid, [start_cell], color=COLORS["start"], marker="^", size=size, zorder=zorder,
                    label="start")
    g = draw_points(ax, grid, [goal_cell], color=COLORS["goal"], marker="*", size=size * 1.6,
                    zorder=zorder, label="goal")
    return s, g
