"""Shared map drawing for every homenav figure: the grid, cell masks, paths and points in metres.

Everything is drawn in world metres (x right, y up) through :class:`homenav.maps.GridMap`, so
figures of the global and the local layer overlay exactly. Functions take a Matplotlib ``Axes``
and return what they drew; none of them creates a figure or touches pyplot state.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import to_rgba

from homenav.maps.grid import GridMap
from homenav.plotting.names import JUMP_POINTS, TURNING_POINTS, point_label  # noqa: F401 (re-exported)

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
    "unmapped": "#b5651d",  # what the world has and the map lacks (a box, a closed door)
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


def _renderer(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    return fig.canvas.get_renderer()


def fit_legend(fig, handles, *, loc: str = "outside lower center", fontsize: float = 8, frameon=False,
               max_cols: int | None = None):
    """A figure legend of ``handles`` in as many columns as fit the figure's width.

    Why: a one-row legend under a narrow figure runs off both sides (``plan --plot`` lost its
    first and last entries); the widest column count that fits keeps every entry on the canvas.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (constrained layout places an ``outside`` legend beside the axes).
    handles : sequence of Artist
        Legend handles, each with its label.
    loc, fontsize, frameon :
        As :meth:`matplotlib.figure.Figure.legend`.
    max_cols : int, optional
        At most this many columns (default: one per handle).

    Returns
    -------
    matplotlib.legend.Legend

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(figsize=(2, 2), layout="constrained")
    >>> ax = fig.add_subplot()
    >>> hs = [ax.plot([0, 1], label=f"a long entry {i}")[0] for i in range(4)]
    >>> leg = fit_legend(fig, hs)
    >>> bool(leg.get_window_extent(fig.canvas.get_renderer()).width <= fig.bbox.width)
    True
    """
    handles = list(handles)
    renderer = _renderer(fig)
    width = fig.bbox.width * 0.98
    ncols = max(1, min(len(handles), max_cols or len(handles)))
    while True:
        leg = fig.legend(handles=handles, loc=loc, ncols=ncols, fontsize=fontsize, frameon=frameon)
        if ncols == 1 or leg.get_window_extent(renderer).width <= width:
            return leg
        leg.remove()
        ncols -= 1


def layout_map_figure(fig, ax, handles, *, map_width_in: float = 6.0, max_map_height_in: float = 8.0,
                      fontsize: float = 8, pad_in: float = 0.08):
    """Size ``fig`` around the one map ``ax`` and a legend of ``handles`` under it; no empty bands.

    Why by hand: with an equal aspect, constrained layout centres the map in a box of the
    figure's shape and leaves bands of white beside it, and trimming the figure afterwards moves
    its margins again. Here the map gets its exact aspect at ``map_width_in`` (or less, so that
    it is at most ``max_map_height_in`` tall), its labels and title the room they measure, and
    the legend the widest column count that fits under them (the figure widens only if a single
    column is wider still).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; its layout engine is switched off.
    ax : matplotlib.axes.Axes
        Its only axes, limits already set.
    handles : sequence of Artist
        Legend handles with labels; none: no legend.
    map_width_in, max_map_height_in : float
        The map's size in inches.
    fontsize : float
        Legend font size.
    pad_in : float
        Margin around everything, in inches.

    Returns
    -------
    matplotlib.legend.Legend or None

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> fig = Figure()
    >>> ax = fig.add_subplot()
    >>> _ = ax.set(xlim=(0, 2), ylim=(0, 1), aspect="equal", xlabel="x [m]")
    >>> leg = layout_map_figure(fig, ax, ax.plot([0, 2], [0, 1], label="a line"), map_width_in=4)
    >>> [round(float(v), 2) for v in ax.get_position().size * fig.get_size_inches()]
    [4.0, 2.0]
    """
    renderer = _renderer(fig)
    fig.set_layout_engine("none")
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    aspect = abs(y1 - y0) / max(abs(x1 - x0), 1e-12)
    map_w = float(map_width_in)
    map_h = map_w * aspect
    if map_h > max_map_height_in:
        map_h = float(max_map_height_in)
        map_w = map_h / aspect
    # measure the labels, ticks and title around a provisional placement
    fig.set_size_inches(map_w + 3, map_h + 3)
    ax.set_position([1.5 / (map_w + 3), 1.5 / (map_h + 3), map_w / (map_w + 3), map_h / (map_h + 3)])
    fig.canvas.draw()
    tight, spine = ax.get_tightbbox(renderer), ax.get_window_extent(renderer)
    dpi = fig.dpi
    left, right = (spine.x0 - tight.x0) / dpi, (tight.x1 - spine.x1) / dpi
    bottom, top = (spine.y0 - tight.y0) / dpi, (tight.y1 - spine.y1) / dpi
    content_w = left + map_w + right
    leg, leg_w, leg_h = None, 0.0, 0.0
    handles = list(handles)
    for ncols in range(len(handles), 0, -1):
        leg = fig.legend(handles=handles, loc="upper center", ncols=ncols, fontsize=fontsize, frameon=False)
        box = leg.get_window_extent(renderer)
        leg_w, leg_h = box.width / dpi, box.height / dpi
        if leg_w <= content_w or ncols == 1:
            break
        leg.remove()
    width = max(content_w, leg_w) + 2 * pad_in
    height = pad_in + top + map_h + bottom + (leg_h + pad_in if leg is not None else 0.0) + pad_in
    fig.set_size_inches(width, height)
    base = pad_in + (leg_h + pad_in if leg is not None else 0.0)
    ax.set_position([(pad_in + (width - 2 * pad_in - content_w) / 2 + left) / width,
                     (base + bottom) / height, map_w / width, map_h / height])
    if leg is not None:
        leg.set_bbox_to_anchor((0.5, (pad_in + leg_h) / height), transform=fig.transFigure)
    return leg
