"""A* on the 8-connected grid with the Octile (default) or the Euclidean heuristic.

What it computes: a shortest path (straight 1, diagonal sqrt 2, no corner cutting unless
``corner_cutting=True``). Both heuristics are consistent on this graph, so A* without reopening is
optimal; Octile is the exact obstacle-free distance, Euclidean (the paper's A*) is weaker and
expands more. The shared best-first core (:mod:`homenav.search.core`) with the 8-neighbour
successor generator; ties broken by (f, -g, (row, col)).
Complexity: O(V log V) worst case, typically far fewer expansions than Dijkstra.
Reference: P. E. Hart, N. J. Nilsson, B. Raphael, "A formal basis for the heuristic determination of
minimum cost paths", IEEE Trans. SSC 4(2), 1968.
An unreachable goal gives ``found=False`` (reason "goal unreachable from start"), not an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError
from homenav.maps.grid import GridMap
from homenav.search import core
from homenav.search.result import PlanBatch, PlanResult

_HEURISTICS = {"octile": core.H_OCTILE, "euclidean": core.H_EUCLIDEAN}


@dataclass(frozen=True)
class AStarPlanner:
    heuristic: str = "octile"
    corner_cutting: bool = False
    #: the registry name; None: ``astar`` for Octile, ``astar-euclidean`` for Euclidean
    name: str | None = None

    def __post_init__(self) -> None:
        if self.heuristic not in _HEURISTICS:
            raise InvalidParameterError(
                f"A* heuristic must be one of {', '.join(_HEURISTICS)}, got {self.heuristic!r}"
            )
        if self.name is None:
            object.__setattr__(self, "name", "astar" if self.heuristic == "octile" else "astar-euclidean")
        core.check_flag("corner_cutting", self.corner_cutting)
        core.bind(self)

    def _search_args(self) -> dict:
        return dict(name=self.name, succ=core.SUCC_NEIGHBOURS, hmode=_HEURISTICS[self.heuristic],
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
