"""``path-distance``: keep near the global path (Nav2 DWB's PathDist, in our words).

``1 - min(d / scale_m, 1)``, ``d`` the distance of the rollout's end to the global path polyline.
Needs the guide (:class:`homenav.local.guide.Guide`); without one every rollout scores 1 (neutral).
Cost: O(n x path segments).
"""

from __future__ import annotations

import numpy as np

from homenav.limits import check_value
from homenav.local.critics.base import CRITICS


@CRITICS.register_class
class PathDistanceCritic:
    """Closeness of each rollout's end to the global path (module docstring)."""

    name = "path-distance"
    #: scores every checked pose of every rollout (the work estimate of homenav.sim.work counts it)
    reads_poses = True

    def __init__(self, scale_m: float = 0.5):
        self.scale_m = check_value("dwa.critics.path-distance.scale_m", scale_m)

    def prepare(self, ctx) -> None:
        self._guide = ctx.guide

    def score(self, rollouts) -> np.ndarray:
        if self._guide is None:
            return np.ones(len(rollouts))
        d = self._guide.path_distance_at(rollouts.end_poses[:, :2])
        return 1.0 - np.minimum(d / self.scale_m, 1.0)
