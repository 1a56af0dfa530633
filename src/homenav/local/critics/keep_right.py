"""``keep-right``: in a corridor, keep to the right of the route, as people passing each other do.

Where the global route runs through a passage narrower than ``corridor_width_m`` (the least wall
distance of the route within ``look_m`` of the robot, doubled), the term rewards rollouts that end
``offset_m`` to the right of the route: ``1 - min(|lateral - target| / scale_m, 1)``, ``lateral`` the
signed offset of the rollout's end from the route (positive to the right of its direction),
``target`` = ``offset_m`` but never closer to the wall than the robot's radius plus
``wall_margin_m`` allows. Elsewhere every rollout scores 1 (neutral). Needs the guide; without one it
is neutral too.

An example of the critic interface (docs/architecture.md, "Adding a critic"): it is not in any
built-in pipeline; add it to a scenario's with ``dwa: {critics: [..., {name: keep-right, scale:
0.3}]}``. Cost: O(n) plus one route query.
"""

from __future__ import annotations

import numpy as np

from homenav.limits import Range, check_value, declare_ranges
from homenav.local.critics.base import CRITICS

# the ranges of the parameters, declared here with them (homenav.limits)
_KEY = "dwa.critics.keep-right."
declare_ranges(
    Range(_KEY + "corridor_width_m", 0, 10, "m", lo_open=True, why="a corridor, not a room"),
    Range(_KEY + "offset_m", 0, 2, "m"),
    Range(_KEY + "scale_m", 0, 10, "m", lo_open=True),
    Range(_KEY + "look_m", 0, 5, "m"),
    Range(_KEY + "wall_margin_m", 0, 1, "m"),
)


@CRITICS.register_class
class KeepRightCritic:
    """Rewards ending to the right of the route in corridors (module docstring)."""

    name = "keep-right"

    def __init__(self, corridor_width_m: float = 1.2, offset_m: float = 0.15, scale_m: float = 0.3,
                 look_m: float = 0.5, wall_margin_m: float = 0.05):
        self.corridor_width_m = check_value(_KEY + "corridor_width_m", corridor_width_m)
        self.offset_m = check_value(_KEY + "offset_m", offset_m)
        self.scale_m = check_value(_KEY + "scale_m", scale_m)
        self.look_m = check_value(_KEY + "look_m", look_m)
        self.wall_margin_m = check_value(_KEY + "wall_margin_m", wall_margin_m)

    def prepare(self, ctx) -> None:
        self._frame = None
        guide = ctx.guide
        if guide is None:
            return
        s = ctx.route_position_m
        half_width = guide.route_clearance_at(s, self.look_m, self.look_m)
        if 2.0 * half_width >= self.corridor_width_m:
            return
        tracker = guide.tracker
        here = tracker.point_at(s)
        ahead = tracker.point_at(s + 0.05) - tracker.point_at(s - 0.05)
        norm = float(np.hypot(*ahead))
        if norm == 0.0:
            return
        right = np.array([ahead[1], -ahead[0]]) / norm
        target = min(self.offset_m, max(half_width - ctx.robot.radius_m - self.wall_margin_m, 0.0))
        self._frame = (here, right, target)

    def score(self, rollouts) -> np.ndarray:
        if self._frame is None:
            return np.ones(len(rollouts))
        here, right, target = self._frame
        lateral = (rollouts.end_poses[:, :2] - here) @ right
        return 1.0 - np.minimum(np.abs(lateral - target) / self.scale_m, 1.0)
