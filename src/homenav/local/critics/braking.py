"""``braking``: the robot must be able to stop before it meets an obstacle (SPEC section 4).

Two rules (``rule``):

* ``"min-clearance"`` (SPEC): ``v <= sqrt(2 c a_max)``, ``c`` the rollout's least clearance -- a
  robot driving along a wall is held to a crawl, however free the way ahead;
* ``"along-rollout"`` (Fox, Burgard & Thrun 1997): the robot must be able to stop within the free
  distance along its own arc; a rollout checked free over its whole horizon ``T`` always allows
  that, as the stopping distance ``v^2 / 2a`` is shorter than ``v T`` for ``v < 2 a T``.

Cost: O(n).
"""

from __future__ import annotations

import numpy as np

from homenav.errors import unknown_name
from homenav.local.critics.base import CRITICS, Veto

BRAKING_RULES = ("min-clearance", "along-rollout")


@CRITICS.register_class
class BrakingCritic:
    """Vetoes rollouts faster than the robot can brake (module docstring)."""

    name = "braking"
    veto = True

    def __init__(self, rule: str = "min-clearance"):
        if rule not in BRAKING_RULES:
            raise unknown_name("braking rule", rule, BRAKING_RULES)
        self.rule = rule

    def prepare(self, ctx) -> None:
        self._accel = ctx.robot.accel_max_mps2

    def score(self, rollouts) -> Veto:
        if self.rule == "min-clearance":
            brake = np.sqrt(2.0 * np.maximum(rollouts.min_clearance_m, 0.0) * self._accel)
        else:
            brake = np.full(len(rollouts), 2.0 * self._accel * rollouts.horizon_s)
        return Veto(rollouts.v_mps <= brake + 1e-12)
