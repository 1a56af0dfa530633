"""``collision``: no rollout may touch an obstacle (SPEC section 4: clearance <= 0 is inadmissible).

A rollout is admissible when its least clearance (robot surface to the nearest static square or
predicted mover, over its checks) stays above the step's contact threshold
(:attr:`homenav.local.context.StepContext.contact_threshold_m`): 0 -- or, for a robot already in
contact, its clearance now less the contact tolerance, so that it can still stand, turn or leave.
With a safety margin (a robot unsure of its pose), the clearance to static obstacles must also stay
above it (:attr:`~homenav.local.context.StepContext.static_threshold_m`). Cost: O(n).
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
        self._static_m = ctx.static_threshold_m if ctx.safety_margin_m > 0.0 else None

    def score(self, rollouts) -> Veto:
        ok = rollouts.min_clearance_m > self._threshold_m
        if self._static_m is not None:
            ok &= rollouts.min_static_clearance_m > self._static_m
        return Veto(ok)
