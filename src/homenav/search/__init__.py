"""Global planners on occupancy grids, chosen by name.

>>> from homenav.search import make_planner
>>> result = make_planner("jps").plan(grid, (row0, col0), (row1, col1))

Names (``PLANNER_NAMES``): ``dijkstra``, ``astar`` (Octile), ``astar-euclidean``,
``weighted-astar`` (``weight`` default 1.5, ``heuristic`` "octile" default or "adaptive"),
``jps``, ``adaptive-jps`` (``alpha`` 0.25, ``window`` 5, ``density_outside`` "occupied",
``reopen`` True). Every planner takes ``corner_cutting`` (default False: the Moving AI rule).
All share one numba best-first kernel (:mod:`homenav.search.core`).
"""

from __future__ import annotations

from homenav.errors import InvalidParameterError, unknown_name
from homenav.maps.grid import GridMap
from homenav.search.adaptive_jps import AdaptiveJPSPlanner
from homenav.search.astar import AStarPlanner
from homenav.search.core import warmup
from homenav.search.dijkstra import DijkstraPlanner
from homenav.search.jps import JPSPlanner
from homenav.search.result import Planner, PlanResult
from homenav.search.weighted_astar import WeightedAStarPlanner

_FACTORIES = {
    "dijkstra": lambda **kw: DijkstraPlanner(**kw),
    "astar": lambda **kw: AStarPlanner(heuristic="octile", name="astar", **kw),
    "astar-euclidean": lambda **kw: AStarPlanner(heuristic="euclidean", name="astar-euclidean", **kw),
    "weighted-astar": lambda **kw: WeightedAStarPlanner(**kw),
    "jps": lambda **kw: JPSPlanner(**kw),
    "adaptive-jps": lambda **kw: AdaptiveJPSPlanner(**kw),
}

#: Every planner name :func:`make_planner` accepts, in the paper's order plus weighted A*.
PLANNER_NAMES: tuple[str, ...] = tuple(_FACTORIES)


def make_planner(name: str, **params) -> Planner:
    """The planner registered as ``name``, configured with ``params``.

    Raises InvalidParameterError for an unknown name (listing the valid ones), an unknown
    parameter for that planner, or a bad value (alpha outside [0, sqrt 2 - 1], weight < 1 or NaN,
    even or non-positive window).
    """
    if name not in _FACTORIES:
        raise unknown_name("planner", name, PLANNER_NAMES)
    if "name" in params:
        raise InvalidParameterError("the planner name is chosen by the registry, not a parameter")
    try:
        return _FACTORIES[name](**params)
    except TypeError as exc:
        raise InvalidParameterError(f"planner '{name}': {exc}") from None


def plan(grid: GridMap, start, goal, planner: str = "jps", **params) -> PlanResult:
    """Convenience: ``make_planner(planner, **params).plan(grid, start, goal)``."""
    return make_planner(planner, **params).plan(grid, start, goal)


__all__ = [
    "PLANNER_NAMES",
    "AStarPlanner",
    "AdaptiveJPSPlanner",
    "DijkstraPlanner",
    "JPSPlanner",
    "PlanResult",
    "Planner",
    "WeightedAStarPlanner",
    "make_planner",
    "plan",
    "warmup",
]
