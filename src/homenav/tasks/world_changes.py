"""The map is not the world: boxes the map does not have, and doors closed that it shows open.

Two families of benchmark tasks, each laid on the global route the robot will take, deterministic
from the task's seed:

* :func:`unmapped_on_route` -- ``count`` boxes (squares of 0.3-0.6 m, a laundry basket to a moved
  chair) centred on the route between 1.5 m after the start and 1.5 m before the goal, at least
  1.5 m apart along it, each only where a way round the boxes placed so far still exists (the
  world, inflated by the robot's radius, still connects start and goal);
* :func:`closed_door_on_route` -- a *doorway* of the route (a stretch where the passage -- the
  narrower of its horizontal and vertical spans, floor plans being axis-aligned -- is at most
  :data:`DOOR_MAX_WIDTH_M` wide; its narrowest point) closed wall to wall. Whether
  another route exists is part of the result: ``alternative`` True when the world still
  connects start and goal.

Both return :class:`homenav.sim.world.UnmappedObject` / :class:`~homenav.sim.world.ClosedDoor`
for :class:`~homenav.sim.scenario.Scenario`'s ``unmapped`` and ``closed_doors``. Cost: one global
plan per candidate tried (at most :data:`MAX_TRIES` per object).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from homenav.maps.grid import GridMap
from homenav.maps.raycast import range_scan

#: a passage across the route at most this wide (m) is a doorway
DOOR_MAX_WIDTH_M = 1.2
#: boxes stay this far (m, along the route) from the start, the goal and each other
BOX_SPACING_M = 1.5
#: the boxes' side length range (m)
BOX_SIZE_M = (0.3, 0.6)
#: draws per object before giving up on it
MAX_TRIES = 30


@dataclass(frozen=True)
class DoorChoice:
    """A closed door laid on a route: the door, and whether another route remains."""

    door: object  # homenav.sim.world.ClosedDoor
    alternative: bool
    width_m: float


def _route(scenario) -> np.ndarray:
    """The global route of ``scenario`` resampled every 5 cm (empty when there is none)."""
    from homenav.sim.route import plan_path

    plan, path = plan_path(scenario)
    if not plan.found or len(path) < 2:
        return np.zeros((0, 2))
    seg = np.hypot(*np.diff(path, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    q = np.arange(0.0, s[-1], 0.05)
    return np.stack([np.interp(q, s, path[:, 0]), np.interp(q, s, path[:, 1])], axis=1)


def _connected(scenario, grid: GridMap) -> bool:
    """Whether the robot can still get from start to goal in the world ``grid``."""
    from homenav.sim.route import plan_path

    plan, _ = plan_path(dataclasses.replace(scenario, map=grid, unmapped=(), closed_doors=()))
    return bool(plan.found)


def unmapped_on_route(scenario, count: int, seed: int) -> tuple:
    """``count`` unmapped boxes on the route of ``scenario`` with a way round them (module
    docstring); fewer where the route has no room for them.

    >>> import dataclasses
    >>> from homenav.sim import Scenario
    >>> boxes = unmapped_on_route(dataclasses.replace(Scenario(), obstacles=()), 2, seed=0)
    >>> len(boxes), all(0.3 <= b.size_m[0] <= 0.6 for b in boxes)
    (2, True)
    """
    from homenav.sim.world import UnmappedObject, world_grid

    route = _route(scenario)
    if count <= 0 or not len(route):
        return ()
    grid = scenario.load_grid()
    rng = np.random.default_rng([int(seed), 0xB0C5])
    length = 0.05 * (len(route) - 1)
    lo, hi = BOX_SPACING_M, length - BOX_SPACING_M
    placed: list = []
    at: list[float] = []
    for _ in range(count):
        for _try in range(MAX_TRIES):
            if hi <= lo:
                break
            s = float(rng.uniform(lo, hi))
            if any(abs(s - a) < BOX_SPACING_M for a in at):
                continue
            side = float(rng.uniform(*BOX_SIZE_M))
            c = route[min(int(round(s / 0.05)), len(route) - 1)]
            box = UnmappedObject((float(c[0]), float(c[1])), (side, side))
            if _connected(scenario, world_grid(grid, (*placed, box))):
                placed.append(box)
                at.append(s)
                break
    return tuple(placed)


def _widths(grid: GridMap, route: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per route point: the free width of the passage (the narrower of the horizontal and the
    vertical span through it: floor plans' doors are axis-aligned) and its axis (0: x, 1: y)."""
    beams = np.array([0.0, math.pi, math.pi / 2, -math.pi / 2])
    spans = np.array([range_scan(grid, (float(p[0]), float(p[1]), 0.0), beams, 5.0) for p in route])
    across = np.stack([spans[:, 0] + spans[:, 1], spans[:, 2] + spans[:, 3]], axis=1)
    axis = np.argmin(across, axis=1)
    return across[np.arange(len(route)), axis], axis, spans


def closed_door_on_route(scenario, seed: int, want: str = "any") -> DoorChoice | None:
    """A doorway of the route of ``scenario`` closed (module docstring); None when the route passes
    no doorway (or, with ``want`` ``"alt"`` / ``"none"``, none whose closing leaves / leaves no other
    route).

    >>> import dataclasses
    >>> from homenav.sim import Scenario
    >>> c = closed_door_on_route(dataclasses.replace(Scenario(), obstacles=()), seed=0)
    >>> c is not None and c.width_m <= DOOR_MAX_WIDTH_M
    True
    """
    from homenav.sim.world import ClosedDoor, world_grid

    if want not in ("any", "alt", "none"):
        raise ValueError(f"want must be any, alt or none, got {want!r}")
    route = _route(scenario)
    if len(route) < 3:
        return None
    grid = scenario.load_grid()
    width, axis, spans = _widths(grid, route)
    keep = 1.0 / 0.05  # a metre from the start and the goal
    door = (width <= DOOR_MAX_WIDTH_M) & (width >= 2.0 * scenario.robot.radius_m)
    door[: int(keep)] = False
    door[len(route) - int(keep):] = False
    # one candidate per doorway: the narrowest point of each run of door points
    runs, k = [], 0
    while k < len(door):
        if door[k]:
            j = k
            while j < len(door) and door[j]:
                j += 1
            runs.append(k + int(np.argmin(width[k:j])))
            k = j
        else:
            k += 1
    if not runs:
        return None
    order = np.random.default_rng([int(seed), 0xD002]).permutation(len(runs))
    reach = 0.75 * grid.resolution_m
    x0, x1, y0, y1 = grid.extent_m()
    for i in order:
        k = runs[int(i)]
        p = route[k]
        n = np.array([1.0, 0.0]) if axis[k] == 0 else np.array([0.0, 1.0])
        plus, minus = spans[k, 2 * axis[k]], spans[k, 2 * axis[k] + 1]
        a = np.clip(p + n * (plus + reach), (x0, y0), (x1, y1))
        b = np.clip(p - n * (minus + reach), (x0, y0), (x1, y1))
        door_ = ClosedDoor((float(a[0]), float(a[1])), (float(b[0]), float(b[1])))
        alt = _connected(scenario, world_grid(grid, (), (door_,)))
        if want == "any" or (want == "alt") == alt:
            return DoorChoice(door_, alt, float(width[k]))
    return None


#: the world-change families of a task (``Task.world``): none, boxes, a door
WORLD_FAMILIES = ("", "unmapped", "door")


def parse_world(spec: str) -> tuple[str, int | str]:
    """``(family, argument)`` of a task's world change: ``""``; ``unmapped:K`` (K boxes, 1-5);
    ``door``, ``door:alt``, ``door:none`` (which doorway: any, one with another route, one without).

    >>> parse_world("unmapped:2"), parse_world("door:alt"), parse_world("")
    (('unmapped', 2), ('door', 'alt'), ('', 0))
    """
    from homenav.errors import InvalidParameterError

    if not spec:
        return "", 0
    family, _, arg = str(spec).partition(":")
    if family == "unmapped":
        try:
            k = int(arg or "1")
        except ValueError:
            k = -1
        if not 1 <= k <= 5:
            raise InvalidParameterError(f"unmapped objects: K must be an integer in [1, 5], got {arg!r}")
        return family, k
    if family == "door":
        if (arg or "any") not in ("any", "alt", "none"):
            raise InvalidParameterError(f"closed doors: choose any, alt or none, got {arg!r}")
        return family, arg or "any"
    raise InvalidParameterError(f"unknown world change {spec!r}: use unmapped:K or door[:alt|:none]")


def with_world_changes(scenario, spec: str, seed: int):
    """``(scenario with the changes, label)``: the label names what was laid -- ``unmapped:K``
    (K placed), ``door:alt`` / ``door:none`` (whether another route remains), or ``door:unplaced``
    when the route passes no such doorway."""
    family, arg = parse_world(spec)
    if family == "unmapped":
        boxes = unmapped_on_route(scenario, int(arg), seed)
        return dataclasses.replace(scenario, unmapped=boxes), f"unmapped:{len(boxes)}"
    if family == "door":
        choice = closed_door_on_route(scenario, seed, str(arg))
        if choice is None:
            return scenario, "door:unplaced"
        return (dataclasses.replace(scenario, closed_doors=(choice.door,)),
                "door:alt" if choice.alternative else "door:none")
    return scenario, ""
