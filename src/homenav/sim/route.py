"""The global route of an episode: the planning grid, safety margins, refinement, goal fallback, replans.

:class:`Router` turns a start into a :class:`Route` -- the planner's path on the map inflated by the
robot radius (:func:`planning_grid`), first on the grids with extra safety margins if the
configuration asks (:func:`margin_grid`), optionally refined to its least-cost course within a tube
over the costmap (:func:`homenav.search.navfn.refine_in_tube`), ending at the nearest reachable cell
within the goal tolerance when the goal itself lies inside the inflation -- and gives the
navigation function (cost-to-go) over the same grid the route was planned on, so the path and the
cost-to-go never disagree about a narrow place a margin left out. A replan is the same call from
where the robot is, optionally on a grid with places blocked (:func:`with_segments_blocked`: the
strips of movers' lanes, a gap the robot could not thread).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from homenav.maps.distance import point_polyline_distance
from homenav.maps.grid import GridMap
from homenav.search.result import PlanResult


def planning_grid(grid: GridMap, inflation_m: float, *keep_free) -> GridMap:
    """``grid`` inflated by ``inflation_m`` for the global search, with the cells ``keep_free``
    (start, goal) left free where the raw grid has them free: a robot may start or end near a wall
    (as Nav2 lets it start inside the inflation), the path it plans just leaves that zone at once.
    """
    inflated = grid.inflated(inflation_m)
    blocked = [c for c in keep_free if inflated.occupied[c] and not grid.occupied[c]]
    if not blocked:
        return inflated
    occ = inflated.occupied.copy()
    for c in blocked:
        occ[c] = False
    return inflated.with_occupied(occ)


def goal_cells_within(grid: GridMap, plan_grid: GridMap, goal_xy,
                      tolerance_m: float) -> list[tuple[int, int]]:
    """Cells free on ``plan_grid`` whose centre lies within ``tolerance_m`` of ``goal_xy``, nearest first."""
    r, c = (int(v) for v in grid.world_to_cell(goal_xy))
    k = int(math.ceil(tolerance_m / grid.resolution_m)) + 1
    r0, r1 = max(r - k, 0), min(r + k + 1, grid.rows)
    c0, c1 = max(c - k, 0), min(c + k + 1, grid.cols)
    cells = np.argwhere(~plan_grid.occupied[r0:r1, c0:c1]) + (r0, c0)
    if len(cells) == 0:
        return []
    d = np.hypot(*(grid.cell_to_world(cells) - np.asarray(goal_xy, dtype=float)).T)
    order = np.argsort(d, kind="stable")
    return [(int(cells[i, 0]), int(cells[i, 1])) for i in order if d[i] <= tolerance_m]


def margin_grid(grid: GridMap, inflation_m: float, margin_m: float, start_cell, goal_cell) -> GridMap:
    """The planning grid with ``margin_m`` more inflation, opened again near the start and the goal.

    Cells within ``margin_m`` plus two cells of the start or goal that are free on the plain planning
    grid stay free, so a robot standing close to a wall can still leave it onto the wider-margin
    space (and stop close to a wall at its goal).
    """
    base = planning_grid(grid, inflation_m, start_cell, goal_cell)
    if margin_m <= 0:
        return base
    occ = grid.inflated(inflation_m + margin_m).occupied.copy()
    reach = margin_m + 2 * grid.resolution_m
    k = int(math.ceil(reach / grid.resolution_m))
    for r0, c0 in (start_cell, goal_cell):
        rs = slice(max(r0 - k, 0), min(r0 + k + 1, grid.rows))
        cs = slice(max(c0 - k, 0), min(c0 + k + 1, grid.cols))
        rr, cc = np.mgrid[rs, cs]
        near = np.hypot(rr - r0, cc - c0) * grid.resolution_m <= reach
        occ[rs, cs] &= ~(near & ~base.occupied[rs, cs])
    occ |= base.occupied
    for r0, c0 in (start_cell, goal_cell):
        occ[r0, c0] = base.occupied[r0, c0]
    return base.with_occupied(occ)


@dataclass(frozen=True, eq=False)
class Route:
    """A global route: the planner's ``plan``; ``path_xy_m`` its cells in metres with the exact start
    and (when the plan reaches the goal's own cell) goal; ``jump_points_xy_m`` likewise; the safety
    ``margin_m`` it was planned with (0: the plain planning grid); ``grid``, the map it was planned
    on (the raw map, or one with places blocked)."""

    plan: PlanResult
    path_xy_m: np.ndarray
    jump_points_xy_m: np.ndarray
    margin_m: float
    grid: GridMap

    @property
    def found(self) -> bool:
        return bool(self.plan.found)


class Router:
    """Plans an episode's routes (module docstring).

    Parameters
    ----------
    grid : GridMap
        The raw map.
    goal_xy_m : (float, float)
    inflation_m : float
        The planning inflation (the robot radius by default).
    goal_tolerance_m : float
    planner
        A :class:`homenav.search.result.Planner`.
    margins_m : tuple of float
        Extra safety margins tried first, largest first; the plain planning grid failing all.
    refine : object or None
        ``refine.planner`` (a :class:`homenav.search.navfn.NavFnPlanner`) and ``refine.tube_m``:
        follow the route by its least-cost course within that tube (None: the planner's path).
    """

    def __init__(self, grid: GridMap, goal_xy_m, inflation_m: float, goal_tolerance_m: float, planner,
                 margins_m: tuple[float, ...] = (), refine=None):
        self.grid = grid
        self.goal_xy = np.array(goal_xy_m, dtype=float)
        self.inflation_m = float(inflation_m)
        self.goal_tolerance_m = float(goal_tolerance_m)
        self.planner = planner
        self.margins_m = tuple(margins_m)
        self.refine = refine

    def plan(self, start_xy, grid: GridMap | None = None) -> Route:
        """The route from ``start_xy`` (on ``grid``, default the raw map); ``found`` False if none."""
        grid = self.grid if grid is None else grid
        start_xy = np.array(start_xy, dtype=float)
        start_cell = tuple(int(v) for v in grid.world_to_cell(start_xy))
        goal_cell = tuple(int(v) for v in grid.world_to_cell(self.goal_xy))
        plan, route_grid, used_margin = self._search(grid, start_cell, goal_cell)
        if not plan.found:
            return Route(plan, np.zeros((0, 2)), np.zeros((0, 2)), 0.0, grid)
        if self.refine is not None:
            from homenav.search.navfn import refine_in_tube

            # refined on the grid the route was found on: a course over the plain grid could slip back
            # through the narrow places the margin kept the route out of
            plan = refine_in_tube(route_grid, plan, self.refine.tube_m, self.refine.planner)
        path_xy = grid.cell_to_world(plan.path)
        path_xy[0] = start_xy
        if tuple(int(v) for v in plan.path[-1]) == goal_cell:
            path_xy[-1] = self.goal_xy
        jump_xy = self.grid.cell_to_world(plan.jump_points).reshape(-1, 2)
        jump_xy[0] = start_xy
        jump_xy[-1] = path_xy[-1]
        return Route(plan, path_xy, jump_xy, used_margin, grid)

    def _search(self, grid: GridMap, start_cell, goal_cell):
        """``(plan, the grid it was found on, its margin)``: the widest margin that connects, then the
        plain planning grid, then -- a goal inside the inflation -- the nearest cells within the goal
        tolerance."""
        infl = self.inflation_m
        for m in sorted((float(v) for v in self.margins_m if v > 0), reverse=True):
            route_grid = margin_grid(grid, infl, m, start_cell, goal_cell)
            r = self.planner.plan(route_grid, start_cell, goal_cell)
            if r.found:
                return r, route_grid, m
        route_grid = planning_grid(grid, infl, start_cell, goal_cell)
        plan = self.planner.plan(route_grid, start_cell, goal_cell)
        if not plan.found and grid.inflated(infl).occupied[goal_cell]:
            inflated = planning_grid(grid, infl, start_cell)
            for cell in goal_cells_within(grid, inflated, self.goal_xy, self.goal_tolerance_m)[:16]:
                alt = self.planner.plan(inflated, start_cell, cell)
                if alt.found:
                    return alt, inflated, 0.0
        return plan, route_grid, 0.0

    def goal_field(self, route: Route, goal_cell, penalty: np.ndarray | None = None) -> np.ndarray:
        """Cost-to-go to ``goal_cell`` on every cell of ``route.grid``, over the route's own grid (the
        planning grid with the route's margin, opened at its first cell and ``goal_cell``); each step
        weighted by ``penalty`` (a costmap's, :meth:`homenav.maps.costmap.Costmap.penalty`) if given.
        Cells a robot can hold but the planning grid blocks take the nearest reachable value plus
        the distance to it."""
        from homenav.search.cost_to_go import cost_to_go
        from homenav.sim.diagnosis import fill_unreachable

        start_cell = tuple(int(v) for v in route.plan.path[0])
        pg = margin_grid(route.grid, self.inflation_m, route.margin_m, start_cell, goal_cell)
        return fill_unreachable(cost_to_go(pg, goal_cell, penalty), route.grid.resolution_m)


def plan_path(scenario, planner=None, start_xy=None, margins_m: tuple[float, ...] = (), refine=None,
              grid: GridMap | None = None):
    """The global plan an episode of ``scenario`` would follow: ``(PlanResult, path_xy_m)``
    (:class:`Router` with the scenario's map, goal, inflation and planner; ``path_xy_m`` empty when
    no path was found)."""
    from homenav.sim.pieces import build_planner

    if planner is None:
        planner = build_planner(scenario.planner, scenario.planner_params)
    router = Router(scenario.load_grid(), scenario.goal_xy_m, scenario.inflation_m, scenario.goal_tolerance_m,
                    planner, margins_m, refine)
    route = router.plan(scenario.start_xy_m if start_xy is None else start_xy, grid)
    return route.plan, route.path_xy_m


def with_segments_blocked(grid: GridMap, lanes: np.ndarray, half_width_m: float, keep_xy=None,
                        keep_m: float = 0.0) -> GridMap:
    """``grid`` with every cell whose centre lies within ``half_width_m`` of a lane segment blocked,
    except the cells within ``keep_m`` of ``keep_xy`` (where the robot stands: a replan starts
    there even when it waits inside a lane's strip or beside the spot it avoids)."""
    occ = grid.occupied.copy()
    centres = grid.cell_to_world(np.argwhere(np.ones(grid.shape, dtype=bool)))
    for a in np.asarray(lanes, dtype=float).reshape(-1, 4):
        d = point_polyline_distance(centres, a.reshape(2, 2)).reshape(grid.shape)
        occ |= d <= half_width_m
    if keep_xy is not None:
        near = (np.hypot(*(centres - np.asarray(keep_xy, dtype=float)).T) <= keep_m).reshape(grid.shape)
        occ[near] = grid.occupied[near]
    return grid.with_occupied(occ)


