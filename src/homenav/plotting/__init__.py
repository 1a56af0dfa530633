"""Figures. ``style`` holds the shared map drawing (``draw_grid`` and friends) every figure uses."""

from homenav.plotting.style import (
    COLORS,
    cells_mask,
    draw_cells,
    draw_grid,
    draw_path,
    draw_points,
    draw_start_goal,
)

__all__ = ["COLORS", "cells_mask", "draw_cells", "draw_grid", "draw_path", "draw_points", "draw_start_goal"]
