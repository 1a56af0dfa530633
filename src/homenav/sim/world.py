"""The simulated world: the static grid plus moving obstacles, with exact collision and sensing.

* Robot-vs-static: the robot disc (radius r) collides if its centre is closer than
  ``r - CONTACT_TOLERANCE_M`` to an occupied cell square or to the map edge (the edge is a wall,
  :mod:`homenav.maps.distance`); touching is not a collision.
* Robot-vs-moving: discs collide if their centres are closer than the sum of the radii.
* Sensing: the robot perceives the moving obstacles whose surface is within ``sensing_range_m``
  of its centre; clearances are capped at the sensing range. The static map is known in full
  (the paper's setting: global planning on a known map).

:meth:`World.measure` computes, once per step, the distances every consumer needs (the clearance
metric, the DWA's clearance now, collision).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from homenav.local.types import ObstacleSnapshot
from homenav.maps.distance import CONTACT_TOLERANCE_M, static_clearance_m
from homenav.maps.grid import GridMap
from homenav.sim.obstacles import MovingObstacles


@dataclass(frozen=True)
class Distances:
    """Distances of the robot's centre at one instant (metres, uncapped).

    ``static_m``: to the nearest occupied square or the map edge (0 inside one or outside);
    ``movers_m``: to each moving disc's surface (may be negative).
    """

    static_m: float
    movers_m: np.ndarray

    def nearest_m(self, cap_m: float = math.inf) -> float:
        d = self.static_m
        if len(self.movers_m):
            d = min(d, float(self.movers_m.min()))
        return min(d, cap_m)


class World:
    def __init__(self, grid: GridMap, obstacles: MovingObstacles, robot_radius_m: float,
                 sensing_range_m: float = 3.0):
        self.grid = grid
        self.obstacles = obstacles
        self.robot_radius_m = float(robot_radius_m)
        self.sensing_range_m = float(sensing_range_m)
        left, right, bottom, top = grid.extent_m()
        self._bounds = (left, right, bottom, top)
        self._last_static: tuple[float, float, float] = (math.nan, math.nan, math.nan)

    def static_distance_m(self, xy, cap: float | None = None) -> float:
        """Distance from point ``xy`` to the nearest occupied cell square or the map edge (capped)."""
        c = self.sensing_range_m if cap is None else cap
        return min(static_clearance_m(self.grid, xy), c)

    def moving_distances_m(self, xy) -> np.ndarray:
        """Distance from point ``xy`` to each moving obstacle's surface (may be negative; ``inf`` for
        an obstacle no longer in the world, :attr:`MovingObstacles.active`)."""
        p = self.obstacles.positions_xy_m
        d = np.hypot(p[:, 0] - xy[0], p[:, 1] - xy[1]) - self.obstacles.radii_m
        return np.where(self.obstacles.active, d, np.inf)

    def _static_m(self, x: float, y: float) -> float:
        """``static_clearance_m`` at ``(x, y)``, remembered for the last point asked (a step's
        collision check and the next step's measurement ask at the same pose)."""
        last = self._last_static
        if last[0] == x and last[1] == y:
            return last[2]
        d = static_clearance_m(self.grid, (x, y))
        self._last_static = (x, y, d)
        return d

    def measure(self, xy) -> Distances:
        """The robot centre's distances now (static and to every mover), computed once."""
        return Distances(self._static_m(float(xy[0]), float(xy[1])), self.moving_distances_m(xy))

    def clearance_m(self, xy, distances: Distances | None = None) -> float:
        """Distance from the robot's surface to the nearest obstacle surface, capped at the sensing range."""
        d = self.measure(xy) if distances is None else distances
        return d.nearest_m(self.sensing_range_m) - self.robot_radius_m

    def perceive(self, xy, distances: Distances | None = None) -> ObstacleSnapshot:
        """The moving obstacles within sensing range of ``xy``."""
        md = self.moving_distances_m(xy) if distances is None else distances.movers_m
        keep = md <= self.sensing_range_m
        snap = self.obstacles.snapshot()
        if keep.all():
            return snap
        return ObstacleSnapshot(snap.positions_xy_m[keep], snap.velocities_xy_mps[keep], snap.radii_m[keep],
                                snap.track_ids[keep])

    def collision(self, xy) -> str:
        """Why the robot disc at ``xy`` is in collision, or ``""`` if it is not."""
        return self.collision_kind(xy)[1]

    def collision_kind(self, xy) -> tuple[str, str]:
        """``(kind, reason)``: kind ``"wall"`` (a static obstacle, the map edge or outside the map),
        ``"mover"`` or ``""`` (no collision)."""
        x, y = float(xy[0]), float(xy[1])
        r = self.robot_radius_m
        left, right, bottom, top = self._bounds
        if not (left <= x <= right and bottom <= y <= top):
            return "wall", f"robot left the map at ({x:.2f}, {y:.2f})"
        if r > 0 and self._static_m(x, y) < r - CONTACT_TOLERANCE_M:
            cell = self.grid.world_to_cell((x, y))
            return "wall", f"robot hit a wall near ({x:.2f}, {y:.2f}) m, cell (row {cell[0]}, col {cell[1]})"
        if r == 0 and self.grid.occupied[tuple(self.grid.world_to_cell((x, y)))]:
            return "wall", f"robot entered an occupied cell at ({x:.2f}, {y:.2f}) m"
        md = self.moving_distances_m(xy)
        hit = np.nonzero(md < r)[0]
        if len(hit):
            k = int(hit[0])
            return "mover", f"robot hit moving obstacle {k} at ({x:.2f}, {y:.2f}) m"
        return "", ""
