"""``movers``: keep a margin from the moving obstacles.

The least clearance to the predicted movers over the rollout, saturated at ``margin_m`` (default
0.5 m) and divided by it. A wall stays where it is, so the paper's clearance term may saturate at
0.1 m; a person's predicted position is uncertain and they do not yield, so a margin of about a body
length is worth keeping from them (social costmaps inflate people more than walls for the same
reason). Without movers every rollout scores 1 (neutral). Cost: O(n).
"""

from __future__ import annotations

import numpy as np

from homenav.limits import check_value
from homenav.local.critics.base import CRITICS


@CRITICS.register_class
class MoverClearanceCritic:
    """Clearance to the movers saturated at ``margin_m`` (module docstring)."""

    name = "movers"

    def __init__(self, margin_m: float = 0.5):
        self.margin_m = check_value("dwa.critics.movers.margin_m", margin_m)

    def prepare(self, ctx) -> None:
        self._any = len(ctx.movers[2]) > 0

    def score(self, rollouts) -> np.ndarray:
        if not self._any:
            return np.ones(len(rollouts))
        return np.clip(rollouts.min_dynamic_clearance_m, 0.0, self.margin_m) / self.margin_m
