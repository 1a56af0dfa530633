"""``progress``: get closer to the goal along the map (Nav2 DWB's GoalDist, in our words).

How much closer to the goal each rollout's end is, measured by the cost-to-go (a navigation
function over the planning grid, :mod:`homenav.search.cost_to_go`):
``0.5 + 0.5 * clip(gain / (v_max * horizon), -1, 1)``. Because the cost-to-go runs through doorways
rather than through walls, a robot that descends it cannot be trapped behind a corner the way one
steering at a straight-line target can (Brock & Khatib's global DWA, 1999). Needs the guide;
without one every rollout scores 1 (neutral). Cost: O(n) bilinear lookups.
"""

from __future__ import annotations

import numpy as np

from homenav.local.critics.base import CRITICS


@CRITICS.register_class
class ProgressCritic:
    """Decrease of the cost-to-go from now to each rollout's end (module docstring)."""

    name = "progress"

    def prepare(self, ctx) -> None:
        self._guide = ctx.guide
        self._v_max = ctx.robot.v_max_mps

    def score(self, rollouts) -> np.ndarray:
        guide = self._guide
        if guide is None:
            return np.ones(len(rollouts))
        now = guide.goal_distance_here(rollouts.state.xy)
        end = guide.goal_distance_at(rollouts.end_poses[:, :2])
        scale = self._v_max * rollouts.horizon_s
        return 0.5 + 0.5 * np.clip((now - end) / scale, -1.0, 1.0)
