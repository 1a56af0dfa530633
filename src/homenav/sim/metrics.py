"""Per-episode metrics of SPEC section 7 (the paper's Tables 10 and 11).

* ``waypoint_switches``: changes of the selected waypoint index between consecutive steps;
* ``success``: goal reached with no collision;
* ``clearance_mean_m`` / ``clearance_min_m``: over every pose the robot held (start to end), the
  distance from the robot's surface to the nearest obstacle surface (static cells or moving discs),
  capped at the sensing range; negative at a collision pose;
* ``tracking_error_m``: mean over the same poses of the distance to the global path polyline;
* ``path_length_m``: distance travelled (sum of |v| dt over exact arcs);
* ``navigation_time_s``: simulated time until the episode ended.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

OUTCOMES = ("reached", "collision", "blocked", "timeout", "no-path")


@dataclass(frozen=True)
class EpisodeMetrics:
    outcome: str
    reason: str
    success: bool
    waypoint_switches: int
    clearance_mean_m: float
    clearance_min_m: float
    tracking_error_m: float
    path_length_m: float
    navigation_time_s: float
    steps: int
    fallback_steps: int
    final_goal_distance_m: float
    planner: str
    strategy: str
    policy: str
    seed: int
    plan_found: bool
    plan_cost_cells: float
    plan_length_m: float
    plan_expanded: int
    plan_time_s: float
    jump_points: int
    waypoints: int
    #: steps whose command came from the DWA's stall recovery or a recovery behaviour (not counted
    #: in ``fallback_steps``)
    recovery_steps: int = 0
    #: what a collision hit: ``"wall"`` (static obstacle, map edge) or ``"mover"``; ``"unseen"``
    #: when the robot senses through a LiDAR and what it hit was not in its perception; ``""`` otherwise
    collision_with: str = ""
    #: global replans and recovery behaviours started (the navigator's recovery sequence)
    replans: int = 0
    recoveries: int = 0
    #: the named navigation configuration the episode ran (:mod:`homenav.sim.presets`)
    config: str = ""

    def as_dict(self) -> dict:
        """A JSON-ready dict (NaN/inf become None)."""
        out = {}
        for k, v in dataclasses.asdict(self).items():
            if isinstance(v, float) and not math.isfinite(v):
                v = None
            out[k] = v
        return out
