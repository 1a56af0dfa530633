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

import functools
import math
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

    def goal_distance_here(self, xy) -> float:
        """The cost-to-go at one world point ``(x, y)`` (:func:`bilinear_at`: the same value, faster)."""
        return bilinear_at(self.grid, self.goal_distance, float(xy[0]), float(xy[1]))

    def path_distance_at(self, xy) -> np.ndarray:
        """Distance of world points ``xy`` (``(n, 2)``) to the global path polyline."""
        return point_polyline_distance(np.asarray(xy, dtype=float).reshape(-1, 2), self.path_xy_m)

    @functools.cached_property
    def _route_clearance(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The path resampled every half cell: points, their arc length, their distance to a wall."""
        from homenav.maps.distance import static_clearance_many

        p = np.asarray(self.path_xy_m, dtype=float).reshape(-1, 2)
        if len(p) < 2:
            p = np.vstack([p, p]) if len(p) else np.zeros((2, 2))
        seg = np.hypot(*np.diff(p, axis=0).T)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        step = self.grid.resolution_m / 2.0
        s = np.union1d(np.arange(0.0, cum[-1], step), cum)
        pts = np.column_stack([np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])])
        return pts, s, static_clearance_many(self.grid, pts)

    @functools.cached_property
    def tracker(self) -> PathTracker:
        """Where along the path the robot is: the one projection of the robot on the route, which the
        navigator updates once per step (:meth:`PathTracker.update`) and every consumer reads."""
        return PathTracker(self.path_xy_m)

    def route_clearance_at(self, s_m: float, ahead_m: float, back_m: float = 0.0) -> float:
        """Least distance to a wall (from the path's centre line) of the global path from ``back_m``
        before to ``ahead_m`` beyond arc length ``s_m`` (the robot's projection, :attr:`tracker`):
        how much room the route itself leaves the robot there (subtract the radius for the
        clearance of its body). The path is resampled every half cell; the window starts from the
        sample nearest ``s_m``.

        Examples
        --------
        >>> from homenav.maps import GridMap
        >>> occ = np.zeros((20, 40), dtype=bool); occ[0, :] = occ[-1, :] = True
        >>> occ[:8, 20] = occ[12:, 20] = True                 # a wall at x = 2.0 m, a 0.4 m gap in it
        >>> g = GridMap(occ, 0.1)
        >>> guide = Guide(g, np.array([[0.5, 1.0], [3.5, 1.0]]), (3.5, 1.0), np.zeros((20, 40)))
        >>> s = guide.tracker.update((1.0, 1.0))
        >>> round(guide.route_clearance_at(s, 0.3), 2), round(guide.route_clearance_at(s, 1.6), 2)
        (0.73, 0.2)
        """
        _, s, clear = self._route_clearance
        k = int(np.argmin(np.abs(s - s_m)))
        window = (s >= s[k] - back_m) & (s <= s[k] + ahead_m)
        return float(clear[window].min())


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


def bilinear_at(grid: GridMap, field: np.ndarray, x: float, y: float) -> float:
    """:func:`bilinear` at one world point, in plain floats (the same operations in the same order,
    so the same value; about ten times faster than the array version for one point).

    >>> from homenav.maps import GridMap
    >>> g = GridMap(np.zeros((3, 3), dtype=bool), 1.0)
    >>> f = np.arange(9.0).reshape(3, 3)
    >>> bilinear_at(g, f, 1.25, 1.5) == float(bilinear(g, f, np.array([1.25, 1.5])))
    True
    """
    rows, cols = grid.rows, grid.cols
    res = grid.resolution_m
    fc = (x - grid.origin_xy_m[0]) / res
    fr = rows - (y - grid.origin_xy_m[1]) / res
    fr = min(max(fr - 0.5, 0.0), rows - 1)
    fc = min(max(fc - 0.5, 0.0), cols - 1)
    r0 = min(math.floor(fr), rows - 2) if rows > 1 else 0
    c0 = min(math.floor(fc), cols - 2) if cols > 1 else 0
    r1, c1 = min(r0 + 1, rows - 1), min(c0 + 1, cols - 1)
    a, b = fr - r0, fc - c0
    f00, f01 = float(field[r0, c0]), float(field[r0, c1])
    f10, f11 = float(field[r1, c0]), float(field[r1, c1])
    out = (1 - a) * ((1 - b) * f00 + b * f01) + a * ((1 - b) * f10 + b * f11)
    if not math.isfinite(out):  # the nearest corner's own value, as bilinear does
        out = float(field[r0 if a < 0.5 else r1, c0 if b < 0.5 else c1])
    return out


class PathTracker:
    """Where along the global path the robot is, and the point a fixed distance further on.

    The robot's position is projected on the path polyline; the search covers the path from the
    last projection back ``back_m`` to ``ahead_m`` further on, so a path that doubles back on itself
    (a U-turn round a shelf) is not skipped. ``carrot(xy, distance_m)`` is the path point
    ``distance_m`` of arc length beyond the projection (the goal at most) -- the target of the
    rotation shim and of path alignment, as Nav2's controllers use a look-ahead point on the path.
    """

    def __init__(self, path_xy_m: np.ndarray, back_m: float = 0.5, ahead_m: float = 3.0):
        p = np.asarray(path_xy_m, dtype=float).reshape(-1, 2)
        if len(p) == 0:
            raise ValueError("PathTracker needs a path with at least one point")
        if len(p) == 1:
            p = np.vstack([p, p])
        self.path = p
        seg = np.diff(p, axis=0)
        self._seg = seg
        self._len = np.hypot(seg[:, 0], seg[:, 1])
        self.cum = np.concatenate([[0.0], np.cumsum(self._len)])
        self.length_m = float(self.cum[-1])
        self.s_m = 0.0
        self.back_m = back_m
        self.ahead_m = ahead_m

    def update(self, xy) -> float:
        """Project ``xy`` onto the path near the last projection; returns the arc length."""
        x = np.asarray(xy, dtype=float)
        lo = int(np.searchsorted(self.cum, self.s_m - self.back_m, side="right")) - 1
        hi = int(np.searchsorted(self.cum, self.s_m + self.ahead_m, side="right"))
        lo, hi = max(lo, 0), min(max(hi, lo + 1), len(self._seg))
        a = self.path[lo:hi]
        ab = self._seg[lo:hi]
        L2 = self._len[lo:hi] ** 2
        t = np.clip(np.einsum("ij,ij->i", x - a, ab) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
        proj = a + t[:, None] * ab
        d = np.hypot(*(proj - x).T)
        k = int(np.argmin(d))
        self.s_m = float(self.cum[lo + k] + t[k] * self._len[lo + k])
        return self.s_m

    def point_at(self, s_m: float) -> np.ndarray:
        """The path point at arc length ``s_m`` (clamped to the path)."""
        s = min(max(s_m, 0.0), self.length_m)
        i = int(min(max(np.searchsorted(self.cum, s, side="right") - 1, 0), len(self._seg) - 1))
        t = (s - self.cum[i]) / self._len[i] if self._len[i] > 0 else 0.0
        return self.path[i] + t * self._seg[i]

    def carrot(self, xy, distance_m: float, grid: GridMap | None = None,
               clearance_m: float = 0.0) -> np.ndarray:
        """The path point ``distance_m`` beyond ``xy``'s projection -- or, given ``grid``, the
        farthest point up to there that the robot can drive to in a straight line (the segment keeps
        ``clearance_m``, the robot radius, from every wall), so that a target round a doorway's frame
        does not turn the robot toward the frame."""
        return self.carrot_from(self.update(xy), xy, distance_m, grid, clearance_m)

    def carrot_from(self, s0: float, xy, distance_m: float, grid: GridMap | None = None,
                    clearance_m: float = 0.0) -> np.ndarray:
        """:meth:`carrot` from the projection ``s0`` of ``xy`` already made this step."""
        target = self.point_at(s0 + distance_m)
        if grid is None:
            return target
        from homenav.maps.distance import segment_clearance_m

        step = max(grid.resolution_m / 2, 1e-3)
        s = s0 + distance_m
        while s > s0 + step:
            p = self.point_at(s)
            if segment_clearance_m(grid, xy, p, cap_m=clearance_m + step) >= clearance_m:
                return p
            s -= step
        return self.point_at(min(s0 + step, self.length_m))
