"""The traditional waypoint strategy (paper Table 10, "traditional"): every jump point in turn.

The robot tracks jump point i until it comes within ``reach_tolerance_m`` (default 0.3 m) of it,
then tracks i + 1; the goal is the last waypoint. O(1) amortised per step.
"""

from __future__ import annotations

import numpy as np

from homenav.coordination.base import WaypointContext, advance_reached
from homenav.limits import check_value


class AllJumpPoints:
    name = "all-jump-points"

    def __init__(self, reach_tolerance_m: float = 0.3):
        self.reach_tolerance_m = check_value("strategy.reach_tolerance_m", reach_tolerance_m)

    def waypoints(self, path_xy_m: np.ndarray, jump_points_xy_m: np.ndarray) -> np.ndarray:
        return drop_start(jump_points_xy_m)

    def select(self, ctx: WaypointContext) -> int:
        return advance_reached(ctx, self.reach_tolerance_m)

    def __repr__(self) -> str:
        return f"AllJumpPoints(reach_tolerance_m={self.reach_tolerance_m})"


def drop_start(jump_points_xy_m: np.ndarray) -> np.ndarray:
    """The jump points without the start (the robot stands on it), or the goal alone."""
    jp = np.asarray(jump_points_xy_m, dtype=float).reshape(-1, 2)
    return jp[1:].copy() if len(jp) > 1 else jp.copy()
