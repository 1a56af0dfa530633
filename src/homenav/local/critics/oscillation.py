"""``oscillation``: do not reverse the turn of the last command (Nav2 DWB's Oscillation, simplest form).

0 for a sample that turns the other way than the last command did (both turning faster than
``omega_min_radps``), else 1. Cost: O(n).
"""

from __future__ import annotations

import numpy as np

from homenav.limits import check_value
from homenav.local.critics.base import CRITICS


@CRITICS.register_class
class OscillationCritic:
    """Penalises reversing the turn direction of the last command (module docstring)."""

    name = "oscillation"

    def __init__(self, omega_min_radps: float = 0.05):
        self.omega_min_radps = check_value("dwa.critics.oscillation.omega_min_radps", omega_min_radps)

    def prepare(self, ctx) -> None:
        self._last = ctx.last_command

    def score(self, rollouts) -> np.ndarray:
        last = self._last
        if last is None or abs(last.omega_radps) <= self.omega_min_radps:
            return np.ones(len(rollouts))
        flips = (np.sign(rollouts.omega_radps) == -np.sign(last.omega_radps)) & (
            np.abs(rollouts.omega_radps) > self.omega_min_radps)
        return np.where(flips, 0.0, 1.0)
