"""Jump point search (JPS) with the Octile heuristic, optimal under the no-corner-cutting rule.

What it computes: a shortest 8-connected path (straight 1, diagonal sqrt 2), the same cost as
Dijkstra on every query, plus its jump points. It runs A* over jump points only: from each expanded
node it jumps in the pruned directions (natural and forced neighbours) and pushes the first jump
point found in each; segments between jump points are straight or diagonal and are expanded into
cells in the result. Default rule: no corner cutting, with the forced-neighbour rules of Harabor &
Grastien 2014 (a straight jump stops beside a cell whose side is blocked behind and free ahead; a
diagonal step needs both orthogonal cells free; a diagonal jump stops where a straight sub-jump
finds a jump point). ``corner_cutting=True`` uses the classic 2011 rules (one blocked orthogonal
may be passed). Details in :mod:`homenav.search.core`.
Complexity: expansions O(#jump points) with a binary heap; cells scanned (``touched``) up to O(V)
per query; no per-map preprocessing besides the reused workspace.
References: D. Harabor, A. Grastien, "Online graph pruning for pathfinding on grid maps", AAAI 2011;
"Improving jump point search", ICAPS 2014; D. Harabor's warthog library.
An unreachable goal gives ``found=False`` (reason "goal unreachable from start"), not an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.maps.grid import GridMap
from homenav.search import core
from homenav.search.result import PlanResult


@dataclass(frozen=True)
class JPSPlanner:
    corner_cutting: bool = False
    name: str = "jps"

    def __post_init__(self) -> None:
        core.check_flag("corner_cutting", self.corner_cutting)

    def _search_args(self) -> dict:
        return dict(name=self.name, succ=core.SUCC_JPS, hmode=core.H_OCTILE,
                    corner_cutting=self.corner_cutting)

    def plan(self, grid: GridMap, start, goal) -> PlanResult:
        return core.search(grid, start, goal, **self._search_args())

    def plan_traced(self, grid: GridMap, start, goal) -> tuple[PlanResult, np.ndarray, np.ndarray]:
        """The same search as :meth:`plan`, plus bool masks (``grid.shape``) of expanded and touched cells."""
        return core.search(grid, start, goal, trace=True, **self._search_args())
