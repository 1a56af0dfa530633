"""What every global planner returns, and the interface every planner implements."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from homenav.maps.grid import GridMap


@dataclass(frozen=True, eq=False)
class PlanResult:
    """One grid query's answer.

    Attributes:
        planner: the registry name of the planner that produced it.
        found: False if the goal is unreachable from the start (then path is empty, cost inf).
        path: ``(k, 2)`` int array of every cell ``(row, col)`` from start to goal, each step an
            8-neighbour move.
        jump_points: ``(m, 2)`` int array, start .. goal: JPS's jump points; for non-JPS planners the
            turning points of ``path`` (cells where the move direction changes).
        cost_cells: path cost in cells (straight 1, diagonal sqrt 2).
        length_m: ``cost_cells * resolution_m``.
        expanded: nodes popped from the open list and expanded.
        generated: nodes pushed onto the open list (including re-pushes on improvement).
        touched: cells visited by the successor generator (for JPS: every cell a jump scanned);
            the honest work measure across planners.
        time_s: wall time of the search proper (not the per-map preprocessing).
        reason: empty if found, else why not (e.g. "goal unreachable from start").
        cpu_time_s: thread CPU time of the same span as ``time_s`` (nan if not measured); what
            timing comparisons use, since it excludes time the thread spends descheduled.
    """

    planner: str
    found: bool
    path: np.ndarray
    jump_points: np.ndarray
    cost_cells: float
    length_m: float
    expanded: int
    generated: int
    touched: int
    time_s: float
    reason: str = ""
    cpu_time_s: float = float("nan")

    def efficiency(self, grid: GridMap | None = None) -> float:
        """Straight-line start-goal distance / path length (paper Table 9); nan if not found."""
        if not self.found or len(self.path) == 0:
            return float("nan")
        d = float(np.hypot(*(self.path[-1] - self.path[0]).astype(float)))
        return d / self.cost_cells if self.cost_cells > 0 else 1.0


class Planner(Protocol):
    """A global planner: a plain object with one method, chosen by name from the registry."""

    name: str

    def plan(self, grid: GridMap, start: tuple[int, int], goal: tuple[int, int]) -> PlanResult:
        """Search ``grid`` from cell ``start`` to cell ``goal`` (both ``(row, col)``).

        Raises :class:`homenav.errors.QueryError` if start or goal is outside the map or blocked.
        An unreachable goal is not an error: the result has ``found=False``.
        """
        ...
