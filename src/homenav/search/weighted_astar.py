"""Weighted A*: f = g + weight * h on the 8-connected grid (bounded-suboptimal).

What it computes: a path of cost <= weight * C* (C* the optimal cost) with the Octile heuristic
(default), or <= weight * (1 + alpha) * C* with the adaptive heuristic of SPEC section 2
(``heuristic="adaptive"``, h = h_oct * (1 + alpha * (1 - rho))). With the consistent Octile
heuristic the bound holds without reopening closed nodes (Likhachev, Gordon, Thrun, ARA*, NIPS 2003,
Theorem 1), so ``reopen=False`` is the default there; with the adaptive heuristic the default is to
reopen (the bound is then the classic admissible-times-factor argument).
Complexity: as A*, usually far fewer expansions. Reference: I. Pohl, "Heuristic search viewed as path
finding in a graph", Artificial Intelligence 1(3), 1970.
An unreachable goal gives ``found=False`` (reason "goal unreachable from start"), not an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError
from homenav.maps.grid import GridMap, validate_window
from homenav.search import core
from homenav.search.result import PlanBatch, PlanResult


@dataclass(frozen=True)
class WeightedAStarPlanner(core.BoundPlanner):
    weight: float = 1.5
    heuristic: str = "octile"
    alpha: float = 0.25
    window: int = 5
    density_outside: str = "occupied"
    reopen: bool | None = None
    corner_cutting: bool = False
    name: str = "weighted-astar"

    def __post_init__(self) -> None:
        object.__setattr__(self, "weight", core.check_weight(self.weight))
        if self.heuristic not in ("octile", "adaptive"):
            raise InvalidParameterError(
                f"weighted A* heuristic must be 'octile' or 'adaptive', got {self.heuristic!r}"
            )
        object.__setattr__(self, "alpha", core.check_alpha(self.alpha))
        object.__setattr__(self, "window", validate_window(self.window))
        core.check_outside(self.density_outside)
        if self.reopen is None:
            object.__setattr__(self, "reopen", self.heuristic == "adaptive")
        core.check_flag("reopen", self.reopen)
        core.check_flag("corner_cutting", self.corner_cutting)
        core.bind(self)

    @property
    def bound(self) -> float:
        """The suboptimality factor this planner guarantees."""
        return self.weight * (1.0 + self.alpha if self.heuristic == "adaptive" else 1.0)

    def _search_args(self) -> dict:
        hmode = core.H_ADAPTIVE if self.heuristic == "adaptive" else core.H_OCTILE
        return dict(name=self.name, succ=core.SUCC_NEIGHBOURS, hmode=hmode, weight=self.weight,
                    alpha=self.alpha, window=self.window, density_outside=self.density_outside,
                    corner_cutting=self.corner_cutting, reopen=self.reopen)

    def plan(self, grid: GridMap, start, goal) -> PlanResult:
        """Search ``grid`` from ``start`` to ``goal`` (``(row, col)``); see :class:`PlanResult`."""
        return self._call(grid, start, goal)

    def plan_traced(self, grid: GridMap, start, goal) -> tuple[PlanResult, np.ndarray, np.ndarray]:
        """The same search as :meth:`plan`, plus bool masks (``grid.shape``) of expanded and touched cells."""
        return self._call(grid, start, goal, trace=True)

    def plan_many(self, grid: GridMap, starts, goals) -> PlanBatch:
        """Every ``(starts[i], goals[i])`` in one compiled loop (:func:`homenav.search.core.search_many`)."""
        return self._call.many(grid, starts, goals)
