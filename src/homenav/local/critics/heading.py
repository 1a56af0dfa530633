"""``heading`` (the paper's): ``1 - |heading error w.r.t. the bearing to the waypoint| / pi``.

Judged at the pose each rollout records (``Rollouts.head_poses``): its end, or -- when the
trajectory generator records arrival (``arrival_radius_m``, :mod:`homenav.local.generators`) --
its last check before it first comes within that radius of the waypoint. Why the arrival rule:
look-ahead waypoints are often nearer than a 2 s rollout reaches, and measured at the end a fast
rollout that drives straight through the waypoint looks back at it (error ~pi), so the term
punished speed itself and the robot crawled. The bearing is from the judged position, not the
start (SPEC section 4). Weighed by the policy's ``alpha``. Cost: O(n).
"""

from __future__ import annotations

import numpy as np

from homenav.local.critics.base import CRITICS


@CRITICS.register_class
class HeadingCritic:
    """Alignment with the waypoint at each rollout's judged pose (module docstring)."""

    name = "heading"

    def prepare(self, ctx) -> None:
        pass

    def score(self, rollouts) -> np.ndarray:
        wx, wy = rollouts.waypoint_xy_m
        hp = rollouts.head_poses
        bearing = np.arctan2(wy - hp[:, 1], wx - hp[:, 0])
        err = np.abs((hp[:, 2] - bearing + np.pi) % (2 * np.pi) - np.pi)
        return 1.0 - err / np.pi
