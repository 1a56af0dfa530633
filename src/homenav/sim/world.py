"""The simulated world: the static grid plus moving obstacles, with exact collision and sensing.

* Robot-vs-static: the robot disc (radius r) collides if its centre is closer than r to an occupied
  cell square, or leaves the map (exact, :mod:`homenav.maps.distance`).
* Robot-vs-moving: discs collide if their centres are closer than the sum of the radii.
* Sensing: the robot perceives the moving obstacles whose surface is within ``sensing_range_m``
  of its centre; clearances are capped at the sensing range. The static map is known in full
  (the paper's setting: global planning on a known map).
"""

from __future__ import annotations

import numpy as np

from homenav.local.types import ObstacleSnapshot
from homenav.maps.distance import segment_clearance_kernel
from homenav.maps.grid import GridMap
from homenav.sim.obstacles import MovingObstacles


class World:
    def __init__(self, grid: GridMap, obstacles: MovingObstacles, robot_radius_m: float,
                 sensing_range_m: float = 3.0):
        self.grid = grid
        self.obstacles = obstacles
        self.robot_radius_m = float(robot_radius_m)
        self.sensing_range_m = float(sensing_range_m)
        self._occ = grid.occupied
        self._res = grid.resolution_m
        self._ox, self._oy = grid.origin_xy_m
        left, right, bottom, top = grid.extent_m()
        self._bounds = (left, right, bottom, top)

    def static_distance_m(self, xy, cap: float | None = None) -> float:
        """Distance from point ``xy`` to the nearest occupied cell square (capped)."""
        c = self.sensing_range_m if cap is None else cap
        x, y = float(xy[0]), float(xy[1])
        return segment_clearance_kernel(self._occ, self._res, self._ox, self._oy, x, y, x, y, c)

    def moving_distances_m(self, xy) -> np.ndarray:
        """Distance from point ``xy`` to each moving obstacle's surface (may be negative)."""
        p = self.obstacles.positions_xy_m
        return np.hypot(p[:, 0] - xy[0], p[:, 1] - xy[1]) - self.obstacles.radii_m

    def clearance_m(self, xy) -> float:
        """Distance from the robot's surface to the nearest obstacle surface, capped at the sensing range."""
        d = self.static_distance_m(xy)
        md = self.moving_distances_m(xy)
        if len(md):
            d = min(d, float(md.min()))
        return min(d, self.sensing_range_m) - self.robot_radius_m

    def perceive(self, xy) -> ObstacleSnapshot:
        """The moving obstacles within sensing range of ``xy``."""
        keep = self.moving_distances_m(xy) <= self.sensing_range_m
        snap = self.obstacles.snapshot()
        if keep.all():
            return snap
        return ObstacleSnapshot(snap.positions_xy_m[keep], snap.velocities_xy_mps[keep], snap.radii_m[keep])

    def collision(self, xy) -> str:
        """Why the robot disc at ``xy`` is in collision, or ``""`` if it is not."""
        x, y = float(xy[0]), float(xy[1])
        r = self.robot_radius_m
        left, right, bottom, top = self._bounds
        if not (left <= x <= right and bottom <= y <= top):
            return f"robot left the map at ({x:.2f}, {y:.2f})"
        if r > 0 and self.static_distance_m(xy, cap=r) < r:
            cell = self.grid.world_to_cell((x, y))
            return f"robot hit a wall near ({x:.2f}, {y:.2f}) m, cell (row {cell[0]}, col {cell[1]})"
        if r == 0 and self.grid.occupied[tuple(self.grid.world_to_cell((x, y)))]:
            return f"robot entered an occupied cell at ({x:.2f}, {y:.2f}) m"
        md = self.moving_distances_m(xy)
        hit = np.nonzero(md < r)[0]
        if len(hit):
            k = int(hit[0])
            return f"robot hit moving obstacle {k} at ({x:.2f}, {y:.2f}) m"
        return ""

