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
``prune=True`` adds intermediate pruning and the goal shortcut (:mod:`homenav.search.core`);
``goal_shortcut=True`` the shortcut alone (the successor rules of warthog's online ``jps``).
Complexity: expansions O(#jump points) with a binary heap; cells scanned (``touched``) up to O(V)
per query, 64 per word operation; per map, once, the workspace and its stop bit sets (O(V)).
References: D. Harabor, A. Grastien, "Online graph pruning for pathfinding on grid maps", AAAI 2011;
"Improving jump point search", ICAPS 2014; D. Harabor's warthog library.
An unreachable goal gives ``found=False`` (reason "goal unreachable from start"), not an error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.maps.grid import GridMap
from homenav.search import core
from homenav.search.result import PlanBatch, PlanResult


@dataclass(frozen=True)
class JPSPlanner(core.BoundPlanner):
    """JPS (Octile heuristic, optimal). ``prune=True``: intermediate pruning of diagonal jump
    points and the goal shortcut (JPS "B+P", see :mod:`homenav.search.core`): fewer expansions,
    the same cost; default False (classic JPS, whose jump points the coordination layer uses).
    ``goal_shortcut=True`` (implied by ``prune``): only the shortcut - a node that sees the goal
    along one of its successor directions has it as its only successor.

    >>> import numpy as np
    >>> from homenav.maps.grid import GridMap
    >>> grid = GridMap(np.zeros((6, 9), dtype=bool), 1.0)
    >>> classic = JPSPlanner().plan(grid, (0, 0), (5, 8))
    >>> pruned = JPSPlanner(prune=True).plan(grid, (0, 0), (5, 8))
    >>> shortcut = JPSPlanner(goal_shortcut=True).plan(grid, (0, 0), (5, 8))
    >>> classic.cost_cells == pruned.cost_cells == shortcut.cost_cells, pruned.jump_points.tolist()
    (True, [[0, 0], [5, 5], [5, 8]])
    >>> classic.expanded, shortcut.expanded
    (2, 1)
    """

    corner_cutting: bool = False
    prune: bool = False
    goal_shortcut: bool = False
    name: str = "jps"

    def __post_init__(self) -> None:
        core.check_flag("corner_cutting", self.corner_cutting)
        core.check_flag("prune", self.prune)
        core.check_flag("goal_shortcut", self.goal_shortcut)
        core.bind(self)

    def _search_args(self) -> dict:
        return dict(name=self.name, succ=core.SUCC_JPS, hmode=core.H_OCTILE,
                    corner_cutting=self.corner_cutting, prune=self.prune, goal_shortcut=self.goal_shortcut)

    def plan(self, grid: GridMap, start, goal) -> PlanResult:
        """Search ``grid`` from ``start`` to ``goal`` (``(row, col)``); see :class:`PlanResult`."""
        return self._call(grid, start, goal)

    def plan_traced(self, grid: GridMap, start, goal) -> tuple[PlanResult, np.ndarray, np.ndarray]:
        """The same search as :meth:`plan`, plus bool masks (``grid.shape``) of expanded and touched cells."""
        return self._call(grid, start, goal, trace=True)

    def plan_many(self, grid: GridMap, starts, goals) -> PlanBatch:
        """Every ``(starts[i], goals[i])`` in one compiled loop (:func:`homenav.search.core.search_many`)."""
        return self._call.many(grid, starts, goals)
