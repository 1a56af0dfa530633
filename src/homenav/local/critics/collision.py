"""``collision``: no rollout may touch an obstacle (SPEC section 4: clearance <= 0 is inadmissible).

A rollout is admissible when its least clearance (robot surface to the nearest static square or
predicted mover, over its checks) stays above the step's contact threshold
(:attr:`homenav.local.context.StepContext.contact_threshold_m`): 0 -- or, for a robot already in
contact, its clearance now less the contact tolerance, so that it can still stand, turn or leave.
Cost: O(n).
"""

from __future__ import annotations

from homenav.local.critics.base import CRITICS, Veto


@CRITICS.register_class
class CollisionCritic:
    """Vetoes every rollout that collides (module docstring)."""

    name = "collision"
    veto = True

    def prepare(self, ctx) -> None:
        self._threshold_m = ctx.contact_threshold_m

    def score(self, rollouts) -> Veto:
        return Veto(rollouts.min_clearance_m > self._threshold_m)
