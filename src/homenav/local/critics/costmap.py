"""``costmap``: keep to the middle of doorways and corridors (Nav2 DWB's BaseObstacle, in our words).

``1 - mean cost / 252`` over the rollout's checked poses, the cost being the costmap's graded
inflation (:mod:`homenav.maps.costmap`) evaluated at each pose's *exact* distance to the walls
rather than looked up per cell: in a doorway a few centimetres wider than the robot every cell
inside it has the same cost, but the middle is where the robot fits. Within ``goal_release_m`` of
the goal the cost fades linearly to nothing, so a goal set close to a wall is still approached.
Needs the guide's costmap; without one every rollout scores 1 (neutral). Cost: one static-clearance
query per checked pose.
"""

from __future__ import annotations

import numpy as np

from homenav.limits import check_value
from homenav.local.critics.base import CRITICS
from homenav.maps.costmap import MAX_NON_OBSTACLE, inflation_cost
from homenav.maps.distance import static_clearance_many


@CRITICS.register_class
class CostmapCritic:
    """Mean inflation cost along each rollout (module docstring)."""

    name = "costmap"
    #: scores every checked pose of every rollout (the work estimate of homenav.sim.work counts it)
    reads_poses = True

    def __init__(self, goal_release_m: float = 0.6):
        self.goal_release_m = check_value("dwa.critics.costmap.goal_release_m", goal_release_m)

    def prepare(self, ctx) -> None:
        self._guide = ctx.guide
        self._grid = ctx.grid

    def score(self, rollouts) -> np.ndarray:
        guide = self._guide
        cm = None if guide is None else guide.costmap
        if guide is None or cm is None:
            return np.ones(len(rollouts))
        poses = rollouts.poses
        xy = poses[..., :2].reshape(-1, 2)
        d = static_clearance_many(self._grid, xy)
        cost = inflation_cost(d, cm.inscribed_radius_m, cm.inflation_radius_m, cm.cost_scaling_factor)
        cost = cost.astype(np.float64)
        if self.goal_release_m > 0:
            gx, gy = guide.goal_xy_m
            cost *= np.clip(np.hypot(xy[:, 0] - gx, xy[:, 1] - gy) / self.goal_release_m, 0.0, 1.0)
        cost = cost.reshape(poses.shape[:2])
        return 1.0 - np.minimum(cost.mean(axis=1), MAX_NON_OBSTACLE) / MAX_NON_OBSTACLE
