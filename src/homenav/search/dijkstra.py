"""Dijkstra's algorithm on the 8-connected grid (h = 0).

What it computes: a shortest path (straight cost 1, diagonal sqrt 2) from start to goal, no corner
cutting unless ``corner_cutting=True``. The shared best-first core (:mod:`homenav.search.core`) with
the 8-neighbour successor generator and a zero heuristic; it stops when the goal is popped.
Complexity: O(V log V) time with the binary heap (E <= 8V), O(V) workspace reused across queries.
Reference: E. W. Dijkstra, "A note on two problems in connexion with graphs", Numer. Math. 1, 1959.
An unreachable goal gives ``found=False`` (reason "goal unreachable from start"), not an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.maps.grid import GridMap
from homenav.search import core
from homenav.search.result import PlanBatch, PlanResult


@dataclass(frozen=True)
class DijkstraPlanner(core.BoundPlanner):
    corner_cutting: bool = False
    name: str = "dijkstra"

    def __post_init__(self) -> None:
        core.check_flag("corner_cutting", self.corner_cutting)
        core.bind(self)

    def _search_args(self) -> dict:
        return dict(name=self.name, succ=core.SUCC_NEIGHBOURS, hmode=core.H_ZERO,
                    corner_cutting=self.corner_cutting)

    def plan(self, grid: GridMap, start, goal) -> PlanResult:
        """Search ``grid`` from ``start`` to ``goal`` (``(row, col)``); see :class:`PlanResult`."""
        return self._call(grid, start, goal)

    def plan_traced(self, grid: GridMap, start, goal) -> tuple[PlanResult, np.ndarray, np.ndarray]:
        """The same search as :meth:`plan`, plus bool masks (``grid.shape``) of expanded and touched cells."""
        return self._call(grid, start, goal, trace=True)

    def plan_many(self, grid: GridMap, starts, goals) -> PlanBatch:
        """Every ``(starts[i], goals[i])`` in one compiled loop (:func:`homenav.search.core.search_many`)."""
        return self._call.many(grid, starts, goals)
