"""homenav: navigation for home service robots on indoor occupancy grids.

Three layers (see docs/architecture.md):

* :mod:`homenav.search` -- global grid search (Dijkstra, A*, JPS, adaptive-Octile JPS);
* :mod:`homenav.coordination` -- which jump point the local planner tracks;
* :mod:`homenav.local` -- the Dynamic Window Approach and its weight policies;

plus :mod:`homenav.maps` (grids and file formats), :mod:`homenav.sim` (episodes with moving
obstacles), :mod:`homenav.experiments` (the paper's tables), :mod:`homenav.plotting`,
:mod:`homenav.cli`, and the optional :mod:`homenav.gym` (Gymnasium) and :mod:`homenav.rosbag`
(ROS 2 bags).

The two calls most users need, :func:`plan` and :func:`navigate`, live here; so do, loaded on
first use, :class:`GridMap`, :func:`load_map`, :class:`Scenario`, :class:`Episode`,
:func:`run_episode` and :func:`make_planner`. Importing ``homenav`` loads none of the layers.

>>> import numpy as np, homenav
>>> occ = np.zeros((5, 7), dtype=bool); occ[1:4, 3] = True        # a wall with gaps above and below
>>> r = homenav.plan(occ, (2, 0), (2, 6))                          # cells (row, col), adaptive JPS
>>> r.found, round(r.cost_cells, 3), r.planner
(True, 7.657, 'adaptive-jps')
>>> result = homenav.navigate({"obstacles": (), "time_limit_s": 5.0}, seed=1)
>>> result.outcome, len(result.log)
('timeout', 50)
"""

from __future__ import annotations

import importlib
import os

from homenav.errors import HomenavError, InvalidParameterError

#: ``typing`` alone would double the cost of ``import homenav``; type checkers read the block below
TYPE_CHECKING = False
if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Callable
    from typing import Any

    import numpy as np

    from homenav.maps.grid import GridMap
    from homenav.search.result import PlanResult
    from homenav.sim.episode import EpisodeResult
    from homenav.sim.scenario import Scenario

__version__ = "0.1.0"
__all__ = ["Episode", "GridMap", "HomenavError", "Scenario", "__version__", "load_map", "make_planner",
           "navigate", "plan", "run_episode"]

_LAZY = {
    "GridMap": "homenav.maps.grid",
    "load_map": "homenav.maps",
    "Scenario": "homenav.sim.scenario",
    "Episode": "homenav.sim.episode",
    "run_episode": "homenav.sim.episode",
    "make_planner": "homenav.search",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'homenav' has no attribute {name!r}")


def plan(grid: GridMap | np.ndarray, start: tuple[int, int], goal: tuple[int, int],
         planner: str = "adaptive-jps", *, resolution_m: float | None = None, **params: Any) -> PlanResult:
    """Plan a global path on a grid: ``make_planner(planner, **params).plan(grid, start, goal)``.

    Parameters
    ----------
    grid : GridMap or 2-D bool array
        The occupancy grid (True = occupied, row 0 at the top).
    start, goal : (row, col)
        Cells.
    planner : str
        One of ``homenav.search.PLANNER_NAMES``: ``dijkstra``, ``astar``, ``astar-euclidean``,
        ``weighted-astar``, ``jps``, ``adaptive-jps`` (the default, as the CLI and ``Scenario``).
    resolution_m : float, optional
        Cell size of a bool array (default 1.0: lengths in cells); not with a GridMap.
    **params
        The planner's parameters (``alpha``, ``window``, ``weight``, ``corner_cutting``, ...).

    Returns
    -------
    homenav.search.PlanResult
        ``found``, ``path`` and ``jump_points`` (cells), ``cost_cells``, ``length_m``, counts, time.

    Raises
    ------
    homenav.errors.QueryError
        A start or goal outside the map or in an obstacle.
    homenav.errors.InvalidParameterError
        A bad grid, planner name or parameter.
    """
    from homenav.maps.grid import GridMap
    from homenav.search import make_planner

    if isinstance(grid, GridMap):
        if resolution_m is not None:
            raise InvalidParameterError("resolution_m applies to a bool array; a GridMap has its own")
        g = grid
    else:
        import numpy as np

        arr = np.asarray(grid)
        if arr.dtype != bool:
            raise InvalidParameterError(f"grid must be a GridMap or a bool array, got {arr.dtype} values")
        g = GridMap(arr, 1.0 if resolution_m is None else resolution_m)
    return make_planner(planner, **params).plan(g, start, goal)


def navigate(scenario: Scenario | dict | str | os.PathLike | None = None, seed: int | None = None, *,
             controller: Callable | None = None, **fields: Any) -> EpisodeResult:
    """Run one navigation episode (global plan, waypoints, DWA, moving obstacles) to its end.

    Parameters
    ----------
    scenario : Scenario, dict, path or None
        A :class:`Scenario`; a dict of its fields (e.g. ``{"map": grid, "start_xy_m": (1, 1), ...}``);
        a scenario file (``.yaml``, ``.toml``, ``.json``); or None: the paper's scenario on the
        built-in home map.
    seed : int, optional
        The episode's seed (default: the scenario's, 0): the same seed gives the same episode.
    controller : callable, optional
        ``controller(episode) -> (v, omega) or None`` each step instead of the navigator (e.g.
        :class:`homenav.gym.PolicyController`).
    **fields
        Scenario fields to replace (``policy="fixed"``, ``time_limit_s=30``, ...).

    Returns
    -------
    homenav.sim.EpisodeResult
        ``metrics`` (outcome, success, times, clearances...), ``log`` (one row per 0.1 s step),
        trajectories and the global plan.

    Raises
    ------
    homenav.errors.HomenavError
        A bad scenario (a start in a wall, an unknown name, a malformed file ...).
    """
    from homenav.sim.episode import run_episode
    from homenav.sim.scenario import Scenario
    from homenav.sim.scenario_file import load_scenario

    if scenario is None:
        s = Scenario()
    elif isinstance(scenario, Scenario):
        s = scenario
    elif isinstance(scenario, dict):
        s = _scenario_from_fields(Scenario, scenario)
    elif isinstance(scenario, str | os.PathLike):
        s = load_scenario(scenario)
    else:
        raise InvalidParameterError(
            f"scenario must be a Scenario, a dict of its fields, a file or None, "
            f"got {type(scenario).__name__}")
    if fields:
        s = _scenario_from_fields(Scenario, fields, s)
    return run_episode(s, seed, controller=controller)


def _scenario_from_fields(cls: type, fields: dict, base: Any = None) -> Any:
    import dataclasses

    names = {f.name for f in dataclasses.fields(cls)}
    bad = sorted(k for k in fields if k not in names)
    if bad:
        raise InvalidParameterError(
            f"unknown scenario field {', '.join(map(repr, bad))}; valid: {', '.join(sorted(names))}")
    return dataclasses.replace(cls() if base is None else base, **fields)
