"""NavFn: the least-cost path over a graded costmap, found by descending a navigation function.

What it computes: on the planning grid (the map already inflated by the robot radius), entering a
cell costs its step length (1 or sqrt 2) times ``1 + weight * c / 252``, where ``c`` is the graded
inflation cost of that cell -- ``252 * exp(-cost_scaling_factor * d)`` within ``inflation_radius_m``
of the nearest blocked cell, ``d`` that distance (Nav2's inflation layer measured from the
configuration-space obstacles, :mod:`homenav.maps.costmap`). The cost-to-go from every cell to the
goal (:mod:`homenav.search.cost_to_go`) is descended from the start, which gives a path of least
cost: it keeps to the middle of corridors and doorways where the shortest path would graze their
frames. Its corners (``jump_points``) are found by string pulling: a stretch of the path is replaced
by its chord while the chord keeps at least the clearance the stretch keeps, so the simplified path
is never closer to walls than the least-cost one.

Why a planner of its own and not a mode of the search core: JPS and the core's A*/Dijkstra are
point-to-point searches on uniform-cost grids; this one needs per-cell costs and the whole field
(the DWA's progress critic uses the same navigation function).
Complexity: O(N log N) for the N cells reachable from the goal, plus O(path x chord) for the
string pulling. Reference: K. Konolige, "A gradient method for realtime robot control", IROS 2000
(NavFn); D. V. Lu et al., "Layered costmaps", IROS 2014.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from homenav.errors import check_non_negative, check_positive
from homenav.maps.grid import GridMap
from homenav.search.cost_to_go import NEIGHBOUR_DC, NEIGHBOUR_DR, cost_to_go
from homenav.search.result import PlanResult


@dataclass(frozen=True)
class NavFnPlanner:
    """Least-cost planner over the planning grid's graded inflation (module docstring)."""

    inflation_radius_m: float = 0.4
    cost_scaling_factor: float = 3.0
    weight: float = 1.0
    name: str = "navfn"

    def __post_init__(self) -> None:
        check_non_negative("navfn inflation_radius_m", self.inflation_radius_m)
        check_positive("navfn cost_scaling_factor", self.cost_scaling_factor)
        check_non_negative("navfn weight", self.weight)

    def penalty(self, grid: GridMap) -> np.ndarray:
        """Per-cell step-cost factor of ``grid`` (``weight * c / 252``, 0 beyond the inflation)."""
        from homenav.maps.costmap import MAX_NON_OBSTACLE, build_costmap

        cm = build_costmap(grid, 0.0, self.inflation_radius_m, self.cost_scaling_factor)
        return self.weight * np.minimum(cm.cost, MAX_NON_OBSTACLE).astype(np.float64) / MAX_NON_OBSTACLE

    def plan(self, grid: GridMap, start, goal) -> PlanResult:
        t0 = time.perf_counter()
        s = grid.check_free(start, "start")
        g = grid.check_free(goal, "goal")
        pen = self.penalty(grid) if self.weight > 0 else None
        field = cost_to_go(grid, g, pen) / grid.resolution_m
        n_reached = int(np.isfinite(field).sum())
        if not np.isfinite(field[s]):
            none = np.zeros((0, 2), dtype=np.int64)
            return PlanResult(self.name, False, none, none,
                              math.inf, math.inf, n_reached, n_reached, n_reached, time.perf_counter() - t0,
                              "goal unreachable from start")
        path = descend(grid.occupied, field, s, g, pen)
        d = np.diff(path, axis=0)
        cost = float(np.sum(np.where((d != 0).all(axis=1), math.sqrt(2.0), 1.0))) if len(d) else 0.0
        jumps = pull_strings(grid, path)
        return PlanResult(self.name, True, path, jumps, cost, cost * grid.resolution_m, n_reached, n_reached,
                          n_reached, time.perf_counter() - t0)


def descend(occ: np.ndarray, field: np.ndarray, start, goal, penalty: np.ndarray | None) -> np.ndarray:
    """The cells from ``start`` to ``goal`` following the least ``step + field`` neighbour each move."""
    rows, cols = occ.shape
    r, c = start
    out = [(r, c)]
    limit = rows * cols
    while (r, c) != tuple(goal) and len(out) <= limit:
        best, nxt = math.inf, None
        for k in range(8):
            rr, cc = r + int(NEIGHBOUR_DR[k]), c + int(NEIGHBOUR_DC[k])
            if not (0 <= rr < rows and 0 <= cc < cols) or occ[rr, cc]:
                continue
            step = 1.0
            if k >= 4:
                if occ[r, cc] or occ[rr, c]:
                    continue
                step = math.sqrt(2.0)
            if penalty is not None:
                step *= 1.0 + penalty[rr, cc]
            v = step + field[rr, cc]
            if v < best:
                best, nxt = v, (rr, cc)
        if nxt is None:  # pragma: no cover - a finite field always has a descending neighbour
            break
        r, c = nxt
        out.append(nxt)
    return np.array(out, dtype=np.int64)


def pull_strings(grid: GridMap, path: np.ndarray, tolerance_m: float | None = None) -> np.ndarray:
    """The corners of ``path``: greedily the farthest cell whose chord from the last corner keeps
    (within ``tolerance_m``, default a quarter cell) the least clearance of the path between them."""
    from homenav.maps.costmap import cell_clearance_m
    from homenav.maps.distance import segment_clearance_m

    if len(path) <= 2:
        return path.copy()
    tol = grid.resolution_m / 4 if tolerance_m is None else tolerance_m
    clear = cell_clearance_m(grid)[path[:, 0], path[:, 1]]
    xy = grid.cell_to_world(path)
    corners = [0]
    i, n = 0, len(path)
    while i < n - 1:
        j = i + 1
        least = clear[i]
        while j + 1 < n:
            least_next = min(least, clear[j], clear[j + 1])
            if segment_clearance_m(grid, xy[i], xy[j + 1], cap_m=least_next) < least_next - tol:
                break
            least = least_next
            j += 1
        corners.append(j)
        i = j
    return path[corners].copy()


def refine_in_tube(grid: GridMap, plan: PlanResult, tube_m: float = 1.0,
                   planner: NavFnPlanner | None = None) -> PlanResult:
    """``plan`` replaced by the least-cost path (:class:`NavFnPlanner`) among the cells of ``grid``
    within ``tube_m`` of it: the same route, kept to the middle of its corridors and doorways.

    A path smoother in Nav2's sense: the planner (JPS, the paper's) chooses the route, this stage
    its course. Returns ``plan`` itself if it was not found or no refined path exists.
    """
    from scipy import ndimage

    if not plan.found or len(plan.path) < 2:
        return plan
    planner = planner or NavFnPlanner()
    on_path = np.zeros(grid.shape, dtype=bool)
    on_path[plan.path[:, 0], plan.path[:, 1]] = True
    near = ndimage.distance_transform_edt(~on_path) * grid.resolution_m <= tube_m
    tube = grid.with_occupied(grid.occupied | ~near)
    start, goal = (tuple(int(v) for v in plan.path[0]), tuple(int(v) for v in plan.path[-1]))
    t0 = time.perf_counter()
    r = planner.plan(tube, start, goal)
    if not r.found:
        return plan
    return PlanResult(plan.planner, True, r.path, r.jump_points, r.cost_cells, r.length_m, plan.expanded,
                      plan.generated, plan.touched, plan.time_s + (time.perf_counter() - t0))
