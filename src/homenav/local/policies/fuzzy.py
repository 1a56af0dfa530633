"""Fuzzy weight policy: the paper's Mamdani controller sets (alpha, beta, gamma) each step (SPEC section 5).

Inputs: ``e = ctx.heading_error_rad`` (|heading - bearing to the waypoint|, [0, pi]) and
``d = ctx.clearance_m`` (robot surface to the nearest obstacle surface; the controller clips it to
[0, 3] m). The controller's raw centroids are normalised to sum 1. Any object with
``infer(heading_rad, distance_m) -> (alpha, beta, gamma)`` can stand in for the paper's controller
(e.g. :func:`homenav.local.fuzzy.perturbed_controller` for the Table 7 robustness study).
Cost: one fuzzy inference per step.
"""

from __future__ import annotations

import math

from homenav.errors import InvalidParameterError
from homenav.local.types import PolicyContext, Weights


class FuzzyPolicy:
    """Weights from a fuzzy controller; by default the paper's, or perturbed from ``perturb_seed``."""

    name = "fuzzy"

    def __init__(self, controller=None, perturb_seed: int | None = None, perturb_fraction: float = 0.10):
        if controller is not None and perturb_seed is not None:
            raise InvalidParameterError("fuzzy policy: give either controller= or perturb_seed=, not both")
        if controller is None:
            from homenav.local.fuzzy.paper import paper_controller, perturbed_controller

            if perturb_seed is None:
                controller = paper_controller()
            else:
                controller = perturbed_controller(perturb_seed, perturb_fraction)
        if not callable(getattr(controller, "infer", None)):
            raise InvalidParameterError(
                f"fuzzy policy: controller must have infer(heading_rad, distance_m), got {controller!r}"
            )
        self.controller = controller

    def weights(self, ctx: PolicyContext) -> Weights:
        e, d = float(ctx.heading_error_rad), float(ctx.clearance_m)
        if math.isnan(e) or math.isnan(d):
            raise InvalidParameterError(f"fuzzy policy: heading error {e!r} / clearance {d!r} is NaN")
        raw = tuple(float(x) for x in self.controller.infer(e, d))
        if len(raw) != 3:
            raise InvalidParameterError(f"fuzzy controller returned {len(raw)} outputs, expected 3")
        return Weights.normalised(*raw)

    def __repr__(self) -> str:
        return f"FuzzyPolicy({getattr(self.controller, 'name', type(self.controller).__name__)})"
