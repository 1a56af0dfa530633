"""A costmap with graded inflation, as Nav2's costmap_2d inflation layer defines it.

Each cell gets a cost in 0..254 from the exact distance ``d`` of its centre to the nearest occupied
square or the map edge (:mod:`homenav.maps.distance`):

* ``LETHAL`` (254): the cell is occupied;
* ``INSCRIBED`` (253): ``d < inscribed_radius_m`` -- a robot centred there overlaps an obstacle;
* ``252 * exp(-cost_scaling_factor * (d - inscribed_radius_m))`` for ``d`` up to
  ``inflation_radius_m``, rounded down: cost falls off exponentially away from the inscribed zone;
* 0 beyond ``inflation_radius_m``.

The defaults are Nav2's (inflation radius 0.55 m, scaling factor 3.0) with the robot radius as the
inscribed radius. Two uses: :meth:`Costmap.penalty` turns cost into the extra step cost of a
planner or a navigation function (paths of least cost keep to the middle of doorways and corridors),
and the DWA's obstacle critic scores rollouts by the costs they cross.

Reference: D. V. Lu, D. Hershberger, W. D. Smart, "Layered costmaps for context-sensitive
navigation", IROS 2014; Nav2 ``nav2_costmap_2d::InflationLayer``.
Complexity: one exact clearance query per cell, O(cells x candidates), cached per grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError, check_non_negative, check_positive
from homenav.maps.grid import GridMap

LETHAL = 254
INSCRIBED = 253
MAX_NON_OBSTACLE = 252


@dataclass(frozen=True, eq=False)
class Costmap:
    """Costs ``uint8 (rows, cols)`` of ``grid`` and the clearance they were made from.

    Attributes
    ----------
    grid : GridMap
        The map the costs belong to.
    cost : numpy.ndarray
        ``uint8`` costs, read-only (module docstring).
    clearance_m : numpy.ndarray
        Exact distance from each cell centre to the nearest occupied square or the map edge
        (0 on occupied cells).
    inscribed_radius_m, inflation_radius_m, cost_scaling_factor : float
        The parameters.
    """

    grid: GridMap
    cost: np.ndarray
    clearance_m: np.ndarray
    inscribed_radius_m: float
    inflation_radius_m: float
    cost_scaling_factor: float

    def penalty(self, weight: float = 1.0) -> np.ndarray:
        """Per-cell extra step-cost factor ``weight * cost / 252`` (0 on free space far from walls),
        for :func:`homenav.search.cost_to_go.cost_to_go`; inscribed and lethal cells get the maximum."""
        weight = check_non_negative("costmap penalty weight", weight)
        return weight * np.minimum(self.cost, MAX_NON_OBSTACLE).astype(np.float64) / MAX_NON_OBSTACLE

    def cost_at(self, xy) -> np.ndarray:
        """Cost of the cells containing world points ``xy`` (``(n, 2)``); ``LETHAL`` outside the map."""
        cells = self.grid.world_to_cell(np.asarray(xy, dtype=float).reshape(-1, 2))
        r, c = cells[:, 0], cells[:, 1]
        inside = (r >= 0) & (r < self.grid.rows) & (c >= 0) & (c < self.grid.cols)
        out = np.full(len(cells), LETHAL, dtype=np.uint8)
        out[inside] = self.cost[r[inside], c[inside]]
        return out


def inflation_cost(distance_m: np.ndarray, inscribed_radius_m: float, inflation_radius_m: float,
                   cost_scaling_factor: float) -> np.ndarray:
    """Nav2's inflation cost of free cells at ``distance_m`` from the nearest obstacle (uint8)."""
    d = np.asarray(distance_m, dtype=np.float64)
    decay = MAX_NON_OBSTACLE * np.exp(-cost_scaling_factor * np.maximum(d - inscribed_radius_m, 0.0))
    # + 1e-9: a distance a rounding error above the inscribed radius (0.15000000000000002) is not
    # a full unit cheaper than the radius itself
    cost = np.where(d < inscribed_radius_m, INSCRIBED, np.floor(decay + 1e-9))
    cost = np.where(d > inflation_radius_m, 0, cost)
    return cost.astype(np.uint8)


_CACHE_KEY = "costmap"


def build_costmap(grid: GridMap, inscribed_radius_m: float, inflation_radius_m: float = 0.55,
                  cost_scaling_factor: float = 3.0) -> Costmap:
    """The :class:`Costmap` of ``grid`` (cached on the grid per parameter set).

    Parameters
    ----------
    grid : GridMap
        The raw occupancy grid.
    inscribed_radius_m : float
        The robot radius (cells closer than this are ``INSCRIBED``).
    inflation_radius_m : float
        Distance beyond which the cost is 0 (Nav2 default 0.55 m); at least the inscribed radius.
    cost_scaling_factor : float
        Exponential decay rate per metre (Nav2 default 3.0).

    Returns
    -------
    Costmap

    Raises
    ------
    homenav.errors.InvalidParameterError
        A parameter is negative, NaN, or the inflation radius is below the inscribed radius.

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.maps import GridMap
    >>> occ = np.zeros((9, 9), dtype=bool); occ[:, 0] = True      # a wall along the left edge
    >>> cm = build_costmap(GridMap(occ, 0.1), inscribed_radius_m=0.15)
    >>> cm.cost[4].tolist()   # lethal, inscribed, decaying away from the wall and the right edge
    [254, 253, 252, 186, 138, 138, 186, 252, 253]
    """
    r = check_non_negative("inscribed_radius_m", inscribed_radius_m)
    R = check_non_negative("inflation_radius_m", inflation_radius_m)
    k = check_positive("cost_scaling_factor", cost_scaling_factor)
    if R < r:
        raise InvalidParameterError(
            f"inflation_radius_m ({R:g}) must be at least the inscribed radius ({r:g})")
    key = (_CACHE_KEY, r, R, k)
    cache = grid._cache
    if key not in cache:
        clear = cell_clearance_m(grid)
        cost = inflation_cost(clear, r, R, k)
        cost[grid.occupied] = LETHAL
        cost.setflags(write=False)
        cache[key] = cost
    # the grid caches the costs, not the Costmap: a Costmap refers to its grid, and a grid holding
    # it would be a reference cycle that keeps a map of every episode alive until the garbage
    # collector runs (a Costmap is a handful of references, built anew each call)
    return Costmap(grid, cache[key], cell_clearance_m(grid), r, R, k)


def cell_clearance_m(grid: GridMap) -> np.ndarray:
    """Exact distance from every cell centre to the nearest occupied square or the map edge (cached)."""
    key = ("cell_clearance",)
    if key not in grid._cache:
        from homenav.maps.distance import static_clearance_many

        centres = grid.cell_to_world(np.argwhere(np.ones(grid.shape, dtype=bool)))
        d = static_clearance_many(grid, centres).reshape(grid.shape)
        d.setflags(write=False)
        grid._cache[key] = d
    return grid._cache[key]


__all__ = ["INSCRIBED", "LETHAL", "MAX_NON_OBSTACLE", "Costmap", "build_costmap", "cell_clearance_m",
           "inflation_cost"]
