"""Progress and standing still: the one place that says when a robot is stalled.

Three questions, each asked by a different part of the stack, one definition each:

* *does it stand?* (:func:`is_standing`) -- speed below a threshold and no turn: the DWA's stall
  recovery (:mod:`homenav.local.selection`) asks it of the robot and of the sample it would take;
* *is it making progress?* (:class:`ProgressChecker`, online) -- the best cost-to-go to the goal
  (the distance along the map that is left, :mod:`homenav.search.cost_to_go`) has fallen by at
  least ``progress_m`` within ``window_s``; if not, the robot is stalled and the navigator starts a
  recovery behaviour (:mod:`homenav.local.recovery`);
* *did it make progress?* (:func:`window_progress_m`, after the episode) -- how much the best
  cost-to-go fell over the last window: what the benchmark's diagnosis tells a stall, an
  oscillation and a timeout while progressing apart by (:mod:`homenav.sim.diagnosis`).

Progress is the *best* cost-to-go so far, not the current one: a robot that backs off a metre to
let a person pass has not lost the progress it made.
"""

from __future__ import annotations

import math

import numpy as np

#: below this turn rate a robot counts as not turning (a window's omega axis converges on 0 without
#: ever sampling it exactly, so "exactly 0" would never hold)
STANDING_OMEGA_RADPS = 0.05


def is_standing(v_mps: float, omega_radps: float, speed_mps: float) -> bool:
    """Whether velocities ``(v, omega)`` leave a robot standing: ``|v| < speed_mps`` and ``|omega| <``
    :data:`STANDING_OMEGA_RADPS`.

    >>> is_standing(0.01, 0.02, 0.02), is_standing(0.01, 0.2, 0.02)
    (True, False)
    """
    return abs(v_mps) < speed_mps and abs(omega_radps) < STANDING_OMEGA_RADPS


class ProgressChecker:
    """Stalled when the best cost-to-go has not fallen by ``progress_m`` within ``window_s``."""

    def __init__(self, progress_m: float, window_s: float):
        self.progress_m = progress_m
        self.window_s = window_s
        self.reset(0.0, math.inf)

    def reset(self, t_s: float, goal_distance: float) -> None:
        """Start a new window at ``t_s`` from ``goal_distance``."""
        self._t0 = t_s
        self._ref = goal_distance
        self.best = goal_distance

    def update(self, t_s: float, goal_distance: float, window_scale: float = 1.0) -> bool:
        """Record the cost-to-go at ``t_s``; True if the robot is stalled (no progress within
        ``window_scale`` times the window)."""
        self.best = min(self.best, goal_distance)
        if self._ref - self.best >= self.progress_m:
            self.reset(t_s, self.best)
            return False
        return t_s - self._t0 >= self.window_s * window_scale


def window_progress_m(t_s: np.ndarray, goal_distance_m: np.ndarray,
                      window_s: float) -> tuple[float, np.ndarray, int]:
    """``(gained, best, k0)``: how much the best cost-to-go fell over the last ``window_s`` of an
    episode's poses (``t_s`` ``(n,)`` ascending, ``goal_distance_m`` ``(n,)``), the best-so-far
    cost-to-go at every pose, and the index of the window's first pose.

    >>> gained, best, k0 = window_progress_m(np.arange(5.0), np.array([5.0, 4.0, 4.5, 3.5, 3.4]), 2.0)
    >>> round(gained, 6), best.tolist(), k0
    (0.6, [5.0, 4.0, 4.0, 3.5, 3.4], 2)
    """
    t = np.asarray(t_s, dtype=float)
    best = np.minimum.accumulate(np.asarray(goal_distance_m, dtype=float))
    end_t = float(t[-1]) if len(t) else 0.0
    k0 = int(np.searchsorted(t, end_t - window_s, side="left"))
    k0 = min(max(k0, 0), len(t) - 1)
    return float(best[k0] - best[-1]), best, k0
