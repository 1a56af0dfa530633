"""``clearance`` (the paper's "dist"): the rollout's least clearance, saturated at a cap, over the cap.

``dist = min(c, cap) / cap``, ``c`` the least clearance along the rollout (robot surface to static
squares and predicted movers). ``cap_m``: where clearance stops being rewarded -- None is SPEC's
reading (the sensing range); 0.1 m is the default's, as the classic MATLAB DWA example's distance
score saturates at a small margin: in a home every pose is within a metre of something, and an
unsaturated term (weighted ~0.57 by the fuzzy rules near obstacles) made every forward rollout worse
than standing still, so the robot stalled short of waypoints at corners. With ``route_cap`` (and a
guide) the cap is also no more than the clearance the global route itself keeps from a little
behind the robot to the horizon's reach ahead (at least :data:`ROUTE_CAP_FLOOR_M`): in a passage a
little wider than the robot every rollout into it keeps less clearance than standing outside, and a
policy weighing clearance stopped at the entrance of the only way through (docs/navigation.md,
"The third round: narrow passages"). Weighed by the policy's ``beta``. Cost: O(n), plus one route
query with ``route_cap``.
"""

from __future__ import annotations

import numpy as np

from homenav.errors import InvalidParameterError
from homenav.limits import check_optional
from homenav.local.critics.base import CRITICS

#: the route-relative cap never falls below this (a route through cells exactly one radius from a
#: wall keeps no clearance at all)
ROUTE_CAP_FLOOR_M = 0.01
#: ... and looks this far back along the route too (the robot inside a passage it has entered)
ROUTE_BACK_M = 0.3


@CRITICS.register_class
class ClearanceCritic:
    """Least clearance along each rollout, saturated at the cap (module docstring)."""

    name = "clearance"

    def __init__(self, cap_m: float | None = None, route_cap: bool = False):
        self.cap_m = check_optional("dwa.critics.clearance.cap_m", cap_m)
        if not isinstance(route_cap, bool):
            raise InvalidParameterError(f"clearance route_cap must be true or false, got {route_cap!r}")
        self.route_cap = route_cap

    def prepare(self, ctx) -> None:
        self._ctx = ctx

    def static_cap_m(self, rollouts) -> float:
        """The cap of this step (module docstring): ``cap_m`` within the sensing range, lowered to
        the room the route keeps with ``route_cap``."""
        cap = rollouts.cap_m if self.cap_m is None else min(self.cap_m, rollouts.cap_m)
        ctx = self._ctx
        if not self.route_cap or ctx.guide is None:
            return cap
        ahead = rollouts.horizon_s * ctx.robot.v_max_mps
        room = ctx.guide.route_clearance_at(ctx.route_position_m, ahead, ROUTE_BACK_M) - ctx.robot.radius_m
        return float(min(cap, max(room, ROUTE_CAP_FLOOR_M)))

    def score(self, rollouts) -> np.ndarray:
        cap = self.static_cap_m(rollouts)
        return np.clip(rollouts.min_clearance_m, 0.0, cap) / cap
