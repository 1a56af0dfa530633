"""Critics that keep the robot on the global plan (Nav2 DWB's PathDist and GoalDist, in our words).

* ``path-distance``: ``1 - min(d / scale_m, 1)``, ``d`` the distance of the rollout's end to the
  global path polyline;
* ``progress``: how much closer to the goal the rollout's end is, measured by the cost-to-go
  (a navigation function over the planning grid, :mod:`homenav.search.cost_to_go`):
  ``0.5 + 0.5 * clip(gain / (v_max * horizon), -1, 1)``. Because the cost-to-go runs through
  doorways rather than through walls, a robot that descends it cannot be trapped behind a corner
  the way one steering at a straight-line target can (Brock & Khatib's global DWA).

Both need a :class:`homenav.local.guide.Guide`; without one they score every sample 1 (neutral).
"""

from __future__ import annotations

import numpy as np

from homenav.errors import check_positive
from homenav.local.critics.base import CriticInput


class PathDistanceCritic:
    """Closeness of each rollout's end to the global path (module docstring)."""

    name = "path-distance"

    def __init__(self, scale_m: float = 0.5):
        self.scale_m = check_positive("path-distance scale_m", scale_m)

    def score(self, inp: CriticInput) -> np.ndarray:
        ro = inp.rollouts
        if inp.guide is None:
            return np.ones(len(ro))
        d = inp.guide.path_distance_at(ro.end_poses[:, :2])
        return 1.0 - np.minimum(d / self.scale_m, 1.0)


class ProgressCritic:
    """Decrease of the cost-to-go from now to each rollout's end (module docstring)."""

    name = "progress"

    def score(self, inp: CriticInput) -> np.ndarray:
        ro = inp.rollouts
        if inp.guide is None:
            return np.ones(len(ro))
        now = float(inp.guide.goal_distance_at(np.array(ro.state.xy)))
        end = inp.guide.goal_distance_at(ro.end_poses[:, :2])
        scale = inp.robot.v_max_mps * ro.horizon_s
        return 0.5 + 0.5 * np.clip((now - end) / scale, -1.0, 1.0)
