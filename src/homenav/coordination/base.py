"""The waypoint-strategy interface (SPEC section 3) and its registry.

A strategy decides, at every control step, which point of the global path the local planner
tracks. It is a plain object chosen by name with :func:`make_strategy`; it has two methods:

* ``waypoints(path_xy_m, jump_points_xy_m)`` -- once per episode, the candidate waypoints
  (metres, the goal last): the jump points for ``all-jump-points`` and ``look-ahead``, points
  every k metres along the path for ``fixed-interval``;
* ``select(ctx) -> int`` -- every step, the index into those waypoints to track now. The
  episode keeps the index between steps and passes it back as ``ctx.current_index``; a strategy
  never returns an index below it (the index never goes backward). A *waypoint switch* is a change
  of the selected index from one step to the next.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from homenav.maps.grid import GridMap
from homenav.registry import Registry


@dataclass(frozen=True, eq=False)
class WaypointContext:
    """What a strategy may look at in one control step.

    Attributes:
        robot_xy_m: robot position (x, y) in metres.
        v_mps: current linear velocity.
        v_max_mps: the robot's maximum linear velocity.
        density: local obstacle density rho at the robot's cell (SPEC section 2).
        current_index: the waypoint index selected in the previous step (0 at the start).
        waypoints_xy_m: ``(n, 2)`` the strategy's waypoints, the goal last.
        grid: the static map (for line-of-sight tests).
    """

    robot_xy_m: tuple[float, float]
    v_mps: float
    v_max_mps: float
    density: float
    current_index: int
    waypoints_xy_m: np.ndarray
    grid: GridMap


class WaypointStrategy(Protocol):
    name: str

    def waypoints(self, path_xy_m: np.ndarray, jump_points_xy_m: np.ndarray) -> np.ndarray:
        """The candidate waypoints ``(n, 2)`` in metres, the goal last."""
        ...

    def select(self, ctx: WaypointContext) -> int:
        """The waypoint index to track now; ``>= ctx.current_index`` and ``< len(waypoints)``."""
        ...


def advance_reached(ctx: WaypointContext, reach_tolerance_m: float) -> int:
    """``ctx.current_index`` moved past every waypoint the robot is within ``reach_tolerance_m`` of.

    The goal (the last waypoint) is never passed.
    """
    i = ctx.current_index
    last = len(ctx.waypoints_xy_m) - 1
    x, y = ctx.robot_xy_m
    while i < last:
        wx, wy = ctx.waypoints_xy_m[i]
        if np.hypot(wx - x, wy - y) > reach_tolerance_m:
            break
        i += 1
    return i


#: the waypoint strategies by name
STRATEGIES: Registry[WaypointStrategy] = Registry("waypoint strategy")
STRATEGIES.register("all-jump-points", "homenav.coordination.all_jump_points:AllJumpPoints")
STRATEGIES.register("look-ahead", "homenav.coordination.look_ahead:LookAhead")
STRATEGIES.register("fixed-interval", "homenav.coordination.fixed_interval:FixedInterval")

#: The registry names of the waypoint strategies.
STRATEGY_NAMES = STRATEGIES.names


def make_strategy(name: str, **params) -> WaypointStrategy:
    """The strategy called ``name`` built with ``params``.

    Raises
    ------
    homenav.errors.InvalidParameterError
        An unknown name or parameter (the message lists the valid ones).

    Examples
    --------
    >>> make_strategy("look-ahead").name
    'look-ahead'
    """
    return STRATEGIES.make(name, **params)
