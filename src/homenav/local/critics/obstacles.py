"""Critics about obstacles beyond the paper's clearance term.

* ``costmap``: ``1 - mean cost / 252`` over the rollout's checked poses, the cost being the
  costmap's graded inflation (:mod:`homenav.maps.costmap`; Nav2 DWB's BaseObstacle critic sums
  the same costs) evaluated at each pose's *exact* distance to the walls rather than looked up per
  cell: in a doorway a few centimetres wider than the robot every cell inside it has the same cost,
  but the middle is where the robot fits. Within ``goal_release_m`` of the goal the cost fades
  linearly to nothing, so a goal set close to a wall is still approached;
* ``movers``: the minimum clearance to the moving discs over the rollout, saturated at
  ``margin_m`` (default 0.5 m) and divided by it. A wall stays where it is, so the paper's
  clearance term may saturate at 0.1 m; a person's predicted position is uncertain and they do not
  yield, so a margin of about a body length is worth keeping from them;
* ``oscillation``: 0 for a sample that turns the other way than the last command did (both turning
  faster than ``omega_min_radps``), else 1 -- Nav2 DWB's oscillation critic in its simplest form.
"""

from __future__ import annotations

import numpy as np

from homenav.errors import check_non_negative, check_positive
from homenav.local.critics.base import CriticInput
from homenav.maps.costmap import MAX_NON_OBSTACLE


class CostmapCritic:
    """Mean inflation cost along each rollout (module docstring); neutral without a costmap."""

    name = "costmap"

    def __init__(self, goal_release_m: float = 0.6):
        self.goal_release_m = check_non_negative("costmap goal_release_m", goal_release_m)

    def score(self, inp: CriticInput) -> np.ndarray:
        from homenav.maps.costmap import inflation_cost
        from homenav.maps.distance import static_clearance_many

        ro = inp.rollouts
        guide = inp.guide
        cm = None if guide is None else guide.costmap
        if guide is None or cm is None:
            return np.ones(len(ro))
        poses = ro.poses
        xy = poses[..., :2].reshape(-1, 2)
        d = static_clearance_many(inp.grid, xy)
        cost = inflation_cost(d, cm.inscribed_radius_m, cm.inflation_radius_m, cm.cost_scaling_factor)
        cost = cost.astype(np.float64)
        if self.goal_release_m > 0:
            gx, gy = guide.goal_xy_m
            cost *= np.clip(np.hypot(xy[:, 0] - gx, xy[:, 1] - gy) / self.goal_release_m, 0.0, 1.0)
        cost = cost.reshape(poses.shape[:2])
        return 1.0 - np.minimum(cost.mean(axis=1), MAX_NON_OBSTACLE) / MAX_NON_OBSTACLE


class MoverClearanceCritic:
    """Clearance to the moving discs saturated at ``margin_m`` (module docstring)."""

    name = "movers"

    def __init__(self, margin_m: float = 0.5):
        self.margin_m = check_positive("movers margin_m", margin_m)

    def score(self, inp: CriticInput) -> np.ndarray:
        ro = inp.rollouts
        if len(inp.obstacles[2]) == 0:
            return np.ones(len(ro))
        return np.clip(ro.min_dynamic_clearance_m, 0.0, self.margin_m) / self.margin_m


class OscillationCritic:
    """Penalises reversing the turn direction of the last command (module docstring)."""

    name = "oscillation"

    def __init__(self, omega_min_radps: float = 0.05):
        self.omega_min_radps = check_non_negative("oscillation omega_min_radps", omega_min_radps)

    def score(self, inp: CriticInput) -> np.ndarray:
        ro = inp.rollouts
        last = inp.last_command
        if last is None or abs(last.omega_radps) <= self.omega_min_radps:
            return np.ones(len(ro))
        flips = (np.sign(ro.omega_radps) == -np.sign(last.omega_radps)) & (
            np.abs(ro.omega_radps) > self.omega_min_radps)
        return np.where(flips, 0.0, 1.0)
