"""Global planners on occupancy grids, chosen by name.

>>> import numpy as np
>>> from homenav.maps.grid import GridMap
>>> from homenav.search import make_planner
>>> occ = np.zeros((5, 7), dtype=bool); occ[1:4, 3] = True      # a wall with gaps above and below
>>> grid = GridMap(occ, 0.5)
>>> r = make_planner("jps").plan(grid, (2, 0), (2, 6))              # cells are (row, col)
>>> r.found, round(r.cost_cells, 3), r.jump_points.tolist()
(True, 7.657, [[2, 0], [0, 2], [0, 4], [2, 6]])
>>> batch = make_planner("jps").plan_many(grid, [(2, 0), (0, 0)], [(2, 6), (4, 6)])
>>> batch.found.tolist(), batch.cost_cells.round(3).tolist()
([True, True], [7.657, 8.828])

Names (``PLANNER_NAMES``): ``dijkstra``, ``astar`` (Octile), ``astar-euclidean``,
``weighted-astar`` (``weight`` default 1.5, ``heuristic`` "octile" default or "adaptive"),
``jps``, ``adaptive-jps`` (``alpha`` 0.25, ``window`` 5, ``density_outside`` "occupied",
``reopen`` True; both JPS planners take ``prune``, default False: intermediate pruning and the
goal shortcut, and ``goal_shortcut``, default False: the shortcut alone). Every planner takes
``corner_cutting`` (default False: the Moving AI rule). Every planner has ``plan(grid, start,
goal)``, ``plan_traced`` and ``plan_many(grid, starts, goals)`` (at most ``MAX_BATCH`` queries in
one compiled loop). All share one numba best-first kernel (:mod:`homenav.search.core`).
"""

from __future__ import annotations

from typing import cast

from homenav.errors import InvalidParameterError, unknown_name
from homenav.maps.grid import GridMap
from homenav.registry import Registry
from homenav.search.adaptive_jps import AdaptiveJPSPlanner
from homenav.search.astar import AStarPlanner
from homenav.search.core import MAX_BATCH, warmup
from homenav.search.dijkstra import DijkstraPlanner
from homenav.search.jps import JPSPlanner
from homenav.search.result import PlanBatch, Planner, PlanResult
from homenav.search.weighted_astar import WeightedAStarPlanner


# AStarPlanner declares ``name: str | None`` (None: chosen from the heuristic), but its
# __post_init__ always replaces None with the registry name, so a built one has Planner's ``name: str``.
def _astar(**kw) -> Planner:
    return cast(Planner, AStarPlanner(heuristic="octile", **kw))


def _astar_euclidean(**kw) -> Planner:
    return cast(Planner, AStarPlanner(heuristic="euclidean", **kw))


#: the global planners by name
PLANNERS: Registry[Planner] = Registry("planner")
for _name, _factory in (("dijkstra", DijkstraPlanner), ("astar", _astar),
                        ("astar-euclidean", _astar_euclidean), ("weighted-astar", WeightedAStarPlanner),
                        ("jps", JPSPlanner), ("adaptive-jps", AdaptiveJPSPlanner)):
    PLANNERS.register(_name, _factory)

#: Every planner name :func:`make_planner` accepts, in the paper's order plus weighted A*.
PLANNER_NAMES: tuple[str, ...] = PLANNERS.names
#: the planner of :func:`plan`, the CLI and :class:`homenav.sim.Scenario`
DEFAULT_PLANNER = "adaptive-jps"


def make_planner(name: str, **params) -> Planner:
    """The planner registered as ``name``, configured with ``params``.

    Raises
    ------
    InvalidParameterError
        An unknown name (listing the valid ones), an unknown parameter for that planner, or a bad
        value (alpha outside [0, sqrt 2 - 1], weight < 1 or NaN, even or non-positive window).

    Examples
    --------
    >>> make_planner("astar-euclidean").name
    'astar-euclidean'
    """
    if name not in PLANNERS:
        raise unknown_name("planner", name, PLANNER_NAMES)
    if "name" in params:
        raise InvalidParameterError("the planner name is chosen by the registry, not a parameter")
    try:
        return PLANNERS.make(name, **params)
    except TypeError as exc:
        raise InvalidParameterError(f"planner '{name}': {exc}") from None


def plan(grid: GridMap, start, goal, planner: str = DEFAULT_PLANNER, **params) -> PlanResult:
    """Convenience: ``make_planner(planner, **params).plan(grid, start, goal)``.

    Parameters
    ----------
    grid : GridMap
    start, goal : (row, col)
    planner : str
        A name of :data:`PLANNER_NAMES` (default ``adaptive-jps``, as the CLI and ``Scenario``).
    **params
        The planner's parameters (:func:`make_planner`).

    Returns
    -------
    PlanResult

    Raises
    ------
    QueryError
        A start or goal outside the map or in an obstacle.
    InvalidParameterError
        A bad planner name or parameter.
    """
    return make_planner(planner, **params).plan(grid, start, goal)


def plan_many(grid: GridMap, starts, goals, planner: str = DEFAULT_PLANNER, **params) -> PlanBatch:
    """Convenience: ``make_planner(planner, **params).plan_many(grid, starts, goals)``.

    Parameters
    ----------
    grid : GridMap
    starts, goals : (n, 2) integer array-likes of ``(row, col)`` cells, ``n <= MAX_BATCH``.
    planner : a name of ``PLANNER_NAMES``; ``params`` as for :func:`make_planner`.

    Returns
    -------
    PlanBatch
        per query found, cost, counts, and the jump points (``batch.jumps(i)``, ``batch.path(i)``).

    Raises
    ------
    QueryError
        starts and goals of different lengths, or a cell outside the map or in an obstacle (the
        message names the index, e.g. ``goals[3]``).
    InvalidParameterError
        more than ``MAX_BATCH`` queries, or a bad planner name / parameter.
    """
    return make_planner(planner, **params).plan_many(grid, starts, goals)


__all__ = [
    "DEFAULT_PLANNER",
    "MAX_BATCH",
    "PLANNERS",
    "PLANNER_NAMES",
    "AStarPlanner",
    "AdaptiveJPSPlanner",
    "DijkstraPlanner",
    "JPSPlanner",
    "PlanBatch",
    "PlanResult",
    "Planner",
    "WeightedAStarPlanner",
    "make_planner",
    "plan",
    "plan_many",
    "warmup",
]
