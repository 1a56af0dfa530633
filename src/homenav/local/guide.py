"""What the local planner knows of the global plan: the path, the cost-to-go to the goal, the costmap.

The paper's DWA sees only the waypoint it tracks. The path critics of the default configuration
(as Nav2's DWB critics do) also look at the global path and at a navigation function -- the
cost-to-go to the goal over the planning grid (:mod:`homenav.search.cost_to_go`), weighted by the
costmap's graded inflation so its valleys run through the middle of doorways. A :class:`Guide`
holds them for one global plan; it is built once per plan (and again after a replan).

Values between cell centres are interpolated bilinearly, so a rollout that ends a few centimetres
further along a corridor scores better even on a 0.2 m grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.maps.costmap import Costmap
from homenav.maps.distance import point_polyline_distance
from homenav.maps.grid import GridMap


@dataclass(frozen=True, eq=False)
class Guide:
    """The global plan as the local planner's critics see it.

    Attributes
    ----------
    grid : GridMap
        The raw map (the fields below are on its cells).
    path_xy_m : numpy.ndarray
        ``(k, 2)`` the global path, start to goal, in metres.
    goal_xy_m : (float, float)
    goal_distance : numpy.ndarray
        ``(rows, cols)`` cost-to-go to the goal from each cell centre (metres times the costmap
        penalty factor; finite wherever a robot can be).
    costmap : Costmap or None
    """

    grid: GridMap
    path_xy_m: np.ndarray
    goal_xy_m: tuple[float, float]
    goal_distance: np.ndarray
    costmap: Costmap | None = None

    def goal_distance_at(self, xy) -> np.ndarray:
        """Cost-to-go at world points ``xy`` (``(..., 2)``), bilinear between cell centres."""
        return bilinear(self.grid, self.goal_distance, xy)

    def path_distance_at(self, xy) -> np.ndarray:
        """Distance of world points ``xy`` (``(n, 2)``) to the global path polyline."""
        return point_polyline_distance(np.asarray(xy, dtype=float).reshape(-1, 2), self.path_xy_m)


def bilinear(grid: GridMap, field: np.ndarray, xy) -> np.ndarray:
    """``field`` (one value per cell centre) interpolated at world points ``xy`` (``(..., 2)``).

    Outside the band of cell centres the nearest centre's value is used; a non-finite corner
    value makes the result that corner's value (no interpolation across an unreachable cell).
    """
    p = np.asarray(xy, dtype=float)
    g = grid.world_to_grid_float(p)
    fr = np.clip(g[..., 0] - 0.5, 0.0, grid.rows - 1)
    fc = np.clip(g[..., 1] - 0.5, 0.0, grid.cols - 1)
    r0 = np.minimum(np.floor(fr).astype(np.int64), grid.rows - 2) if grid.rows > 1 else np.zeros_like(fr, int)
    c0 = np.minimum(np.floor(fc).astype(np.int64), grid.cols - 2) if grid.cols > 1 else np.zeros_like(fc, int)
    r1 = np.minimum(r0 + 1, grid.rows - 1)
    c1 = np.minimum(c0 + 1, grid.cols - 1)
    a = fr - r0
    b = fc - c0
    f00, f01, f10, f11 = field[r0, c0], field[r0, c1], field[r1, c0], field[r1, c1]
    with np.errstate(invalid="ignore"):
        out = (1 - a) * ((1 - b) * f00 + b * f01) + a * ((1 - b) * f10 + b * f11)
    bad = ~np.isfinite(out)
    if bad.any():
        # the nearest corner's own value
        rn = np.where(a < 0.5, r0, r1)
        cn = np.where(b < 0.5, c0, c1)
        out = np.where(bad, field[rn, cn], out)
    return out
