"""Fixed-weight policy: the same (alpha, beta, gamma) every step (SPEC section 4).

Default: the classic MATLAB DWA example's ratio heading : dist : velocity = 0.05 : 0.2 : 0.1,
normalised to sum 1 (1/7, 4/7, 2/7); the paper gives no numbers. O(1) per step.
"""

from __future__ import annotations

from homenav.errors import InvalidParameterError
from homenav.limits import check_value
from homenav.local.policies.base import PolicyContext
from homenav.local.types import Weights

#: The classic MATLAB DWA example's raw ratio (heading, dist, velocity).
MATLAB_RATIO = (0.05, 0.2, 0.1)


def default_weights() -> Weights:
    """0.05 : 0.2 : 0.1 normalised to sum 1."""
    return Weights.normalised(*MATLAB_RATIO)


class FixedPolicy:
    """Returns the same weights every step. User weights must be >= 0 and sum to 1 (no silent rescale)."""

    name = "fixed"

    def __init__(self, alpha: float | None = None, beta: float | None = None, gamma: float | None = None,
                 weights: Weights | None = None):
        given = [a is not None for a in (alpha, beta, gamma)]
        if weights is not None and any(given):
            raise InvalidParameterError("fixed policy: give either weights= or alpha/beta/gamma, not both")
        if weights is not None:
            if not isinstance(weights, Weights):
                raise InvalidParameterError(f"fixed policy: weights must be a Weights, got {weights!r}")
            self._w = weights
        elif any(given):
            if alpha is None or beta is None or gamma is None:  # not all(given)
                raise InvalidParameterError("fixed policy: give all three of alpha, beta, gamma")
            names = ("alpha", "beta", "gamma")
            given_vals = (alpha, beta, gamma)
            vals = [check_value(f"policy.{n}", v, f"fixed policy {n}")
                    for n, v in zip(names, given_vals, strict=True)]
            self._w = Weights(*vals)  # raises on negative or not summing to 1
        else:
            self._w = default_weights()

    @property
    def fixed_weights(self) -> Weights:
        return self._w

    def weights(self, ctx: PolicyContext) -> Weights:
        return self._w

    def __repr__(self) -> str:
        return f"FixedPolicy({self._w.alpha:.4f}, {self._w.beta:.4f}, {self._w.gamma:.4f})"
