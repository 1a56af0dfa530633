"""Adaptive-Octile JPS (the paper's global planner): JPS with h = h_oct * (1 + alpha * (1 - rho(n))).

What it computes: a path of cost <= (1 + alpha) * C*, usually optimal, with fewer expansions than
JPS in open areas. rho(n) is the share of occupied cells in the ``window`` x ``window`` box centred
on n (:meth:`GridMap.density`; cells beyond the map edge count as occupied unless
``density_outside="ignore"``), computed once per map and cached. alpha in [0, sqrt 2 - 1]
(default 0.25), window odd (default 5). Successors are the JPS jumps of :mod:`homenav.search.jps`.

Reopening. h <= (1 + alpha) * h_oct <= (1 + alpha) * h*, so with reopening of closed nodes the
classic argument gives cost <= (1 + alpha) * C*. The heuristic is not consistent, so that argument
does not cover a search that never reopens. ``reopen=True`` is the default (proved bound).
``reopen=False`` is offered: on all 28 421 Moving AI scenario lines it also stayed within the bound
(and expanded up to ~25 % fewer nodes), but that is observed, not proved - see
docs/adaptive_jps.md and tests/test_search_scen.py.
Complexity: as JPS. Reference: Li et al., Sensors 2026, 26, 3300 (SPEC section 2); Harabor &
Grastien 2011/2014 for JPS.
An unreachable goal gives ``found=False`` (reason "goal unreachable from start"), not an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.maps.grid import GridMap, validate_window
from homenav.search import core
from homenav.search.result import PlanBatch, PlanResult


@dataclass(frozen=True)
class AdaptiveJPSPlanner(core.BoundPlanner):
    alpha: float = 0.25
    window: int = 5
    density_outside: str = "occupied"
    reopen: bool = True
    corner_cutting: bool = False
    prune: bool = False
    goal_shortcut: bool = False
    name: str = "adaptive-jps"

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", core.check_alpha(self.alpha))
        object.__setattr__(self, "window", validate_window(self.window))
        core.check_outside(self.density_outside)
        core.check_flag("reopen", self.reopen)
        core.check_flag("corner_cutting", self.corner_cutting)
        core.check_flag("prune", self.prune)
        core.check_flag("goal_shortcut", self.goal_shortcut)
        core.bind(self)

    @property
    def bound(self) -> float:
        """The suboptimality factor: cost <= bound * optimal."""
        return 1.0 + self.alpha

    def _search_args(self) -> dict:
        return dict(name=self.name, succ=core.SUCC_JPS, hmode=core.H_ADAPTIVE, alpha=self.alpha,
                    window=self.window, density_outside=self.density_outside,
                    corner_cutting=self.corner_cutting, reopen=self.reopen, prune=self.prune,
                    goal_shortcut=self.goal_shortcut)

    def plan(self, grid: GridMap, start, goal) -> PlanResult:
        """Search ``grid`` from ``start`` to ``goal`` (``(row, col)``); see :class:`PlanResult`."""
        return self._call(grid, start, goal)

    def plan_traced(self, grid: GridMap, start, goal) -> tuple[PlanResult, np.ndarray, np.ndarray]:
        """The same search as :meth:`plan`, plus bool masks (``grid.shape``) of expanded and touched cells."""
        return self._call(grid, start, goal, trace=True)

    def plan_many(self, grid: GridMap, starts, goals) -> PlanBatch:
        """Every ``(starts[i], goals[i])`` in one compiled loop (:func:`homenav.search.core.search_many`)."""
        return self._call.many(grid, starts, goals)
