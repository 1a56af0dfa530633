"""The simulated world: the static grid plus moving obstacles, with exact collision and sensing.

* Robot-vs-static: the robot disc (radius r) collides if its centre is closer than
  ``r - CONTACT_TOLERANCE_M`` to an occupied cell square or to the map edge (the edge is a wall,
  :mod:`homenav.maps.distance`); touching is not a collision.
* Robot-vs-moving: discs collide if their centres are closer than the sum of the radii.
* Sensing (``sensing: ground-truth``): the robot perceives the moving obstacles whose surface is
  within ``sensing_range_m`` of its centre; clearances are capped at the sensing range. The static
  map is known in full (the paper's setting: global planning on a known map). With a LiDAR
  (:mod:`homenav.sim.sensing`) the robot sees only its scans of this world.
* The world's grid is the truth: the map the robot has plus what the map does not have
  (:func:`world_grid`: unmapped objects, closed doors).

:meth:`World.measure` computes, once per step, the distances every consumer needs (the clearance
metric, the DWA's clearance now, collision).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError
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

    def movers_in_world(self) -> tuple[np.ndarray, np.ndarray]:
        """``(centres (m, 2), radii (m,))`` of the movers in the world now (for a sensor's rays)."""
        act = self.obstacles.active
        return self.obstacles.positions_xy_m[act], self.obstacles.radii_m[act]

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


@dataclass(frozen=True)
class UnmappedObject:
    """A static object the map does not have -- a box, a moved chair, a laundry basket: an axis-aligned
    rectangle of ``size_m`` (width, height) centred at ``centre_xy_m``, occupying every cell its
    rectangle overlaps."""

    centre_xy_m: tuple[float, float]
    size_m: tuple[float, float] = (0.4, 0.4)
    name: str = "box"

    def __post_init__(self) -> None:
        from homenav.errors import check_finite
        from homenav.limits import check_value

        if len(self.centre_xy_m) != 2 or len(self.size_m) != 2:
            raise InvalidParameterError("an unmapped object has a centre (x, y) and a size (width, height)")
        c = tuple(check_finite(f"unmapped object centre_xy_m {k}", v)
                  for k, v in zip("xy", self.centre_xy_m, strict=True))
        w = tuple(check_value("unmapped[].size_m", v, f"unmapped object size_m {k}")
                  for k, v in zip("xy", self.size_m, strict=True))
        object.__setattr__(self, "centre_xy_m", c)
        object.__setattr__(self, "size_m", w)


@dataclass(frozen=True)
class ClosedDoor:
    """A door that is closed in the world but open on the map: the cells the segment from ``a_xy_m``
    to ``b_xy_m`` passes through are walls."""

    a_xy_m: tuple[float, float]
    b_xy_m: tuple[float, float]

    def __post_init__(self) -> None:
        from homenav.errors import check_finite

        for k in ("a_xy_m", "b_xy_m"):
            v = getattr(self, k)
            if len(v) != 2:
                raise InvalidParameterError(f"closed door {k} must be an (x, y) pair, got {v!r}")
            object.__setattr__(self, k, (check_finite(f"closed door {k}", v[0]),
                                         check_finite(f"closed door {k}", v[1])))


def object_cells(grid: GridMap, obj: UnmappedObject) -> np.ndarray:
    """``(k, 2)`` the cells of ``grid`` the object's rectangle overlaps (in the map)."""
    (cx, cy), (w, h) = obj.centre_xy_m, obj.size_m
    lo = grid.world_to_grid_float(np.array([cx - w / 2, cy + h / 2]))   # top-left: (row, col)
    hi = grid.world_to_grid_float(np.array([cx + w / 2, cy - h / 2]))
    r0, c0 = int(np.floor(lo[0])), int(np.floor(lo[1]))
    r1, c1 = int(np.ceil(hi[0])) - 1, int(np.ceil(hi[1])) - 1
    rr, cc = np.mgrid[max(r0, 0):min(r1, grid.rows - 1) + 1, max(c0, 0):min(c1, grid.cols - 1) + 1]
    return np.stack([rr.ravel(), cc.ravel()], axis=1).astype(np.int64)


def door_cells(grid: GridMap, door: ClosedDoor) -> np.ndarray:
    """``(k, 2)`` the cells the door's segment passes through (sampled at a quarter cell)."""
    a, b = np.array(door.a_xy_m), np.array(door.b_xy_m)
    n = max(2, int(np.ceil(np.hypot(*(b - a)) / (0.25 * grid.resolution_m))) + 1)
    pts = a[None] + np.linspace(0.0, 1.0, n)[:, None] * (b - a)[None]
    cells = np.unique(grid.world_to_cell(pts), axis=0)
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < grid.rows) & (cells[:, 1] >= 0) & (cells[:, 1] < grid.cols)
    return cells[inside]


def world_grid(grid: GridMap, unmapped=(), closed_doors=()) -> GridMap:
    """The world's truth: ``grid`` with every unmapped object's and closed door's cells occupied (the
    map itself when there are none)."""
    if not unmapped and not closed_doors:
        return grid
    occ = grid.occupied.copy()
    for o in unmapped:
        c = object_cells(grid, o)
        occ[c[:, 0], c[:, 1]] = True
    for d in closed_doors:
        c = door_cells(grid, d)
        occ[c[:, 0], c[:, 1]] = True
    return grid.with_occupied(occ, name=f"{grid.name} (world)" if grid.name else "world")


def touched_cells(grid: GridMap, xy, radius_m: float) -> np.ndarray:
    """``(k, 2)`` the occupied cells of ``grid`` whose square the disc of ``radius_m`` at ``xy``
    overlaps by more than the contact tolerance (what a collision touched).

    >>> g = GridMap(np.eye(4, dtype=bool), 1.0)
    >>> touched_cells(g, (1.5, 2.5), 0.6).tolist()     # not the diagonal neighbours' squares, 0.71 m away
    [[1, 1]]
    """
    x, y = float(xy[0]), float(xy[1])
    reach = radius_m + grid.resolution_m
    rc = grid.world_to_cell(np.array([[x - reach, y + reach], [x + reach, y - reach]]))
    r0, c0 = max(int(rc[0, 0]), 0), max(int(rc[0, 1]), 0)
    r1, c1 = min(int(rc[1, 0]), grid.rows - 1), min(int(rc[1, 1]), grid.cols - 1)
    if r0 > r1 or c0 > c1:
        return np.zeros((0, 2), dtype=np.int64)
    cells = np.argwhere(grid.occupied[r0:r1 + 1, c0:c1 + 1]) + np.array([r0, c0])
    if not len(cells):
        return cells.astype(np.int64)
    lo = grid.cell_to_world(cells).reshape(-1, 2) - 0.5 * grid.resolution_m
    hi = lo + grid.resolution_m
    dx = np.maximum(np.maximum(lo[:, 0] - x, 0.0), x - hi[:, 0])
    dy = np.maximum(np.maximum(lo[:, 1] - y, 0.0), y - hi[:, 1])
    return cells[np.hypot(dx, dy) < radius_m - CONTACT_TOLERANCE_M].astype(np.int64)
