"""Look-ahead waypoint selection (the paper's strategy, section 2.3, Figure 2; SPEC section 3).

Look-ahead distance ``D_p = D_b * (v / v_max) / (1 + rho)``, clamped to ``[D_min, D_b]``
(``D_b`` = ``base_distance_m``, default 1.2 m; ``rho`` the local obstacle density at the robot's
cell; ``D_min`` defaults to the larger of one cell and the reach tolerance).

Two readings of the paper's Figure 2 (SPEC section 3; ``switch_rule``, both reported by the
reproduction, docs/readings.md):

``"per-step"`` (SPEC's reading, the default) -- every step:

1. waypoints the robot is within ``reach_tolerance_m`` of are passed (never the goal);
2. among the waypoints at or after the current index, take the farthest-along index ``i`` with
   ``|robot - w_i| <= D_p`` whose straight segment from the robot is collision-free on the static
   grid; if there is none, keep the current (next) waypoint. The index never goes backward.

Each jump point entering the ``D_p`` circle is then a switch, so this reading cannot save many
switches against tracking every jump point.

``"on-arrival"`` -- the selected waypoint is kept until the robot comes within
``reach_tolerance_m`` of it; then (the arrival) the index moves to the farthest-along waypoint after
it within ``D_p`` with line of sight, or to the next one if there is none, in one switch. Until the
first arrival the first jump point after the start is tracked (at the start ``v = 0`` and ``D_p``
is at its floor, where both readings agree). Stateless like the per-step rule: arrival is read
from ``ctx.current_index`` and the robot's distance to that waypoint.

Line of sight is exact: the segment must keep more than ``los_margin_m`` from every occupied cell
square (:mod:`homenav.maps.distance`). The default margin is 0 -- the segment may not touch an
occupied cell -- and not the robot radius, on purpose: jump points sit at obstacle corners (a jump
point cell is diagonal to the corner it turns around, its centre 0.14 m from it at 0.2 m cells),
so a radius-inflated test would reject almost every jump point and the strategy would degrade to
the traditional one. The DWA keeps the robot's body clear.

Cost per step: O(n) distance tests plus one line-of-sight test per candidate within ``D_p``,
each O((D_p/res)^2) cells.
"""

from __future__ import annotations

import numpy as np

from homenav.coordination.all_jump_points import drop_start
from homenav.coordination.base import WaypointContext, advance_reached
from homenav.errors import unknown_name
from homenav.limits import check_optional, check_value
from homenav.maps.distance import segment_clearance_kernel

#: the readings of the selection rule (module docstring); the first is SPEC's and the default
SWITCH_RULES = ("per-step", "on-arrival")


def look_ahead_distance(v_mps: float, v_max_mps: float, density: float, base_distance_m: float,
                        min_distance_m: float) -> float:
    """``D_p`` of SPEC section 3, clamped to ``[min_distance_m, base_distance_m]``."""
    d = base_distance_m * (max(v_mps, 0.0) / v_max_mps) / (1.0 + density)
    return float(min(max(d, min_distance_m), base_distance_m))


class LookAhead:
    name = "look-ahead"

    def __init__(self, base_distance_m: float = 1.2, min_distance_m: float | None = None,
                 reach_tolerance_m: float = 0.3, los_margin_m: float = 0.0, switch_rule: str = "per-step"):
        if switch_rule not in SWITCH_RULES:
            raise unknown_name("look-ahead switch rule", switch_rule, SWITCH_RULES)
        self.switch_rule = switch_rule
        self.base_distance_m = check_value("strategy.base_distance_m", base_distance_m)
        self.reach_tolerance_m = check_value("strategy.reach_tolerance_m", reach_tolerance_m)
        self.min_distance_m = check_optional("strategy.min_distance_m", min_distance_m)
        self.los_margin_m = check_value("strategy.los_margin_m", los_margin_m)

    def waypoints(self, path_xy_m: np.ndarray, jump_points_xy_m: np.ndarray) -> np.ndarray:
        return drop_start(jump_points_xy_m)

    def d_min(self, resolution_m: float) -> float:
        if self.min_distance_m is not None:
            return min(self.min_distance_m, self.base_distance_m)
        return min(max(resolution_m, self.reach_tolerance_m), self.base_distance_m)

    def distance(self, ctx: WaypointContext) -> float:
        """This step's look-ahead distance ``D_p``."""
        return look_ahead_distance(ctx.v_mps, ctx.v_max_mps, ctx.density, self.base_distance_m,
                                   self.d_min(ctx.grid.resolution_m))

    def select(self, ctx: WaypointContext) -> int:
        """The waypoint index to track now (module docstring, by ``switch_rule``)."""
        i0 = advance_reached(ctx, self.reach_tolerance_m)
        if self.switch_rule == "on-arrival":
            if i0 == ctx.current_index:
                return i0  # not arrived: keep the waypoint
            # arrived at current_index (and passed every reached one up to i0): jump ahead from there
        return self._farthest_visible(ctx, i0)

    def _farthest_visible(self, ctx: WaypointContext, i0: int) -> int:
        """The farthest-along index ``>= i0`` within ``D_p`` with line of sight, else ``i0``."""
        dp = self.distance(ctx)
        wp = ctx.waypoints_xy_m
        x, y = ctx.robot_xy_m
        d = np.hypot(wp[i0:, 0] - x, wp[i0:, 1] - y)
        g = ctx.grid
        occ, res, (ox, oy) = g.occupied, g.resolution_m, g.origin_xy_m
        # Farthest-along first: the first candidate with line of sight wins.
        for k in np.nonzero(d <= dp)[0][::-1]:
            i = i0 + int(k)
            if i == i0:
                break
            dist = segment_clearance_kernel(occ, res, ox, oy, x, y, wp[i, 0], wp[i, 1],
                                            self.los_margin_m + res)
            if dist > self.los_margin_m:
                return i
        return i0

    def __repr__(self) -> str:
        return (f"LookAhead(base_distance_m={self.base_distance_m}, min_distance_m={self.min_distance_m}, "
                f"reach_tolerance_m={self.reach_tolerance_m}, los_margin_m={self.los_margin_m}, "
                f"switch_rule={self.switch_rule!r})")
