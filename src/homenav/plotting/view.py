"""The part of a map worth showing: shared by the figures and the viewer."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from homenav.maps.grid import GridMap


def view_limits_of(grid: GridMap, points: Iterable, pad_m: float = 0.5) -> tuple[float, float, float, float]:
    """``(left, right, bottom, top)`` in metres: the map's free cells and ``points`` (arrays of
    ``(x, y)`` rows), padded by ``pad_m`` and clipped to the map.

    ROS maps are mostly unknown space around a small explored area (a 20 m x 20 m TurtleBot3 map
    holds a world about 5 m wide), which would shrink a run to a few pixels; built-in and
    HouseExpo maps are free up to their walls, so their view stays the whole map.

    Examples
    --------
    >>> occ = np.ones((100, 100), dtype=bool)
    >>> occ[40:60, 40:60] = False
    >>> view_limits_of(GridMap(occ, 0.1), [np.array([[4.5, 4.5]])])
    (3.5, 6.5, 3.5, 6.5)
    """
    left, right, bottom, top = grid.extent_m()
    pts = [np.asarray(p, dtype=float).reshape(-1, 2) for p in points]
    free = np.argwhere(~grid.occupied)
    if len(free):
        corners = grid.cell_to_world(np.array([free.min(axis=0), free.max(axis=0)]))
        half = grid.resolution_m / 2
        pts.append(np.vstack([corners - half, corners + half]))
    pts = [p for p in pts if len(p)]
    if not pts:
        return left, right, bottom, top
    xy = np.vstack(pts)
    return (max(left, float(xy[:, 0].min()) - pad_m), min(right, float(xy[:, 0].max()) + pad_m),
            max(bottom, float(xy[:, 1].min()) - pad_m), min(top, float(xy[:, 1].max()) + pad_m))
