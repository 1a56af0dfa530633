"""One navigation episode, step by step: plan globally, then close the loop every control period.

:class:`Episode` is the one control-step path of homenav: ``run_episode``, ``homenav navigate``, the
navigation benchmark, the reproduction and the Gymnasium environment all drive it. ``reset()``
loads the map, plans the global path and places the robot and the obstacles; every ``step()``
(time ``t_k = k dt``, ``dt`` the robot's control period, 0.1 s by default):

1. measures the robot's distances once (static map, every mover) and perceives the movers within
   sensing range;
2. asks the navigator (:mod:`homenav.sim.navigator`: waypoint strategy, DWA, weight policy,
   rotation shim, recovery) for a command -- or takes the caller's command (clipped to the dynamic
   window: the robot cannot do more than its limits allow in one period);
3. moves the robot on the exact arc of that command for ``dt`` and the obstacles with it;
4. logs the step, and ends the episode on a collision (robot disc vs occupied squares or the map
   edge, vs obstacle discs), on reaching the goal (within ``goal_tolerance_m``) or at the time
   limit. No global path: ``no-path`` with zero steps.

Everything random (obstacle speeds; the PSO policy's swarm) draws from streams spawned from one
``numpy.random.SeedSequence(seed)``, so the same seed gives the identical episode, bit for bit.
Cost: one global search plus, per step, one DWA evaluation (the bulk) and O(1) bookkeeping.

A goal closer than the robot radius to a wall cannot hold the robot's centre. If a cell whose
centre the robot can occupy lies within the goal tolerance, the global path ends at the nearest
such cell and the episode succeeds when the robot comes within the tolerance of the real goal;
otherwise :meth:`Scenario.validate` refuses the goal, giving the distances.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from homenav.coordination import make_strategy
from homenav.errors import HomenavError, InvalidParameterError, check_finite
from homenav.local.robot import RobotState, wrap_angle
from homenav.local.robot import step as robot_step
from homenav.local.types import Command, ObstacleSnapshot
from homenav.maps.distance import point_polyline_distance
from homenav.maps.grid import GridMap
from homenav.sim.metrics import EpisodeMetrics
from homenav.sim.navigator import MODES, Decision, Navigator, NavigatorConfig
from homenav.sim.obstacles import MovingObstacles
from homenav.sim.scenario import Scenario, _make_dwa_config, _make_planner, _make_policy
from homenav.sim.world import World


class EpisodeEndedError(HomenavError):
    """``Episode.step()`` was called after the episode ended (or before ``reset()``)."""


@dataclass(frozen=True, eq=False)
class Observation:
    """What the robot knows at the start of a control step (world frame, metres, seconds).

    Attributes
    ----------
    t_s : float
        Simulated time of the step's start.
    step : int
        Index of the step (0 at the start).
    state : RobotState
        Pose and the velocities applied in the previous step.
    waypoint_index : int
        Index of the tracked waypoint in ``Episode.waypoints_xy``.
    waypoint_xy_m, goal_xy_m : (float, float)
        The tracked waypoint and the goal.
    obstacles : ObstacleSnapshot
        The moving obstacles within sensing range (positions, velocities, radii, track ids).
    static_clearance_m : float
        Distance from the robot's centre to the nearest occupied square or the map edge.
    goal_distance_m : float
        Cost-to-go to the goal on the planning grid from the robot's position (``inf`` without a plan).
    """

    t_s: float
    step: int
    state: RobotState
    waypoint_index: int
    waypoint_xy_m: tuple[float, float]
    goal_xy_m: tuple[float, float]
    obstacles: ObstacleSnapshot
    static_clearance_m: float
    goal_distance_m: float


@dataclass(frozen=True, eq=False)
class StepLog:
    """One row per control step (arrays of equal length ``n``): the state at the step's start and
    what was decided in it. ``v_mps``/``omega_radps`` are the command chosen (applied for the next
    ``dt``); ``clearance_m`` is the robot surface's distance to the nearest obstacle surface;
    ``goal_distance_m`` the cost-to-go left (NaN when the navigator keeps none); ``mode`` indexes
    :data:`homenav.sim.navigator.MODES` (what produced the command)."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    theta_rad: np.ndarray
    v_mps: np.ndarray
    omega_radps: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    waypoint_index: np.ndarray
    waypoint_x_m: np.ndarray
    waypoint_y_m: np.ndarray
    heading_error_rad: np.ndarray
    density: np.ndarray
    clearance_m: np.ndarray
    fallback: np.ndarray
    recovery: np.ndarray
    goal_distance_m: np.ndarray
    mode: np.ndarray

    def __len__(self) -> int:
        return len(self.t_s)

    @classmethod
    def columns(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def as_table(self) -> dict[str, np.ndarray]:
        return {c: getattr(self, c) for c in self.columns()}


_INT_COLUMNS = {"waypoint_index": np.int64, "fallback": bool, "recovery": bool, "mode": np.int64}


@dataclass(frozen=True, eq=False)
class EpisodeResult:
    """Everything one episode produced.

    Attributes:
        scenario: the (resolved) scenario that ran; ``seed`` the seed used.
        metrics: the SPEC section 7 metrics and the outcome.
        log: the per-step log (``n`` rows).
        trajectory_xy_m: ``(n + 1, 2)`` robot positions, start to end; ``final_state`` the last pose.
        obstacle_xy_m: ``(n + 1, k, 2)`` moving-obstacle centres at the same instants.
        path_xy_m / jump_points_xy_m / waypoints_xy_m: the global path, its jump points and the
            strategy's waypoints, in metres (start and goal at the exact query positions).
        plan: the planner's :class:`~homenav.search.result.PlanResult`.
        goal_distance_m: ``(n + 1,)`` distance left to the goal along the planning grid at each pose
            of ``trajectory_xy_m`` (``inf`` without a plan).
        samples: with ``record_samples``, per step ``(xy float32 (n_samples, steps, 2), chosen index
            (-1: the command was not a sample), admissible mask)`` of the DWA's rollouts (None for
            steps without a DWA evaluation: a recovery behaviour or an external command).
    """

    scenario: Scenario
    seed: int
    metrics: EpisodeMetrics
    log: StepLog
    trajectory_xy_m: np.ndarray
    obstacle_xy_m: np.ndarray
    obstacle_radii_m: np.ndarray
    final_state: RobotState
    path_xy_m: np.ndarray
    jump_points_xy_m: np.ndarray
    waypoints_xy_m: np.ndarray
    plan: object
    goal_distance_m: np.ndarray | None = None
    samples: list | None = None

    @property
    def outcome(self) -> str:
        return self.metrics.outcome


def _policy_with_seed(name: str, params: dict, seed_seq: np.random.SeedSequence):
    from homenav.local.policies import POLICIES, POLICY_NAMES, make_policy

    if name in POLICY_NAMES and "seed" not in params:
        if "seed" in inspect.signature(POLICIES.factory(name).__init__).parameters:
            return make_policy(name, **params, seed=int(seed_seq.generate_state(1)[0]))
    return _make_policy(name, params)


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


def plan_path(scenario: Scenario, planner=None, start_xy=None, margins_m: tuple[float, ...] = (),
              refine=None, grid: GridMap | None = None):
    """The global plan an episode of ``scenario`` follows: ``(PlanResult, path_xy_m)``.

    Planned on :func:`planning_grid` (the map inflated by ``scenario.inflation_m``) from the start's
    cell (or ``start_xy``'s, for a replan) to the goal's; ``path_xy_m`` holds the cell centres with
    the first and last replaced by the exact start and goal (empty when no path was found). When no
    path reaches the goal's own cell -- a goal inside the inflation -- the plan ends at the nearest
    reachable cell within the goal tolerance (module docstring).

    ``margins_m``: safety margins tried first, largest first (:func:`margin_grid`): the path is the
    planner's on the first grid inflated by ``inflation_m + margin`` that connects start and goal,
    so it keeps that much more room from walls wherever the map allows it everywhere on the route;
    failing all, the plain planning grid.

    ``refine``: a :class:`homenav.search.navfn.NavFnPlanner` -- the planned route is then followed
    by its least-cost course within ``refine_tube_m`` (1 m) of it
    (:func:`homenav.search.navfn.refine_in_tube`), so it keeps to the middle of doorways.
    ``grid``: plan on this map instead of the scenario's (a replan round blocked places).
    """
    return plan_route(scenario, planner, start_xy, margins_m, refine, grid)[:2]


def plan_route(scenario: Scenario, planner=None, start_xy=None, margins_m: tuple[float, ...] = (),
               refine=None, grid: GridMap | None = None):
    """:func:`plan_path` and the margin its route was planned with: ``(PlanResult, path_xy_m,
    margin_m)`` (0.0: the plain planning grid). The route's grid is then
    ``margin_grid(grid, scenario.inflation_m, margin_m, first cell, last cell)``; the navigation
    function the robot follows is computed over that same grid, so the path and the cost-to-go never
    disagree about a narrow place the margin left out."""
    grid = scenario.load_grid() if grid is None else grid
    if planner is None:
        planner = _make_planner(scenario.planner, scenario.planner_params)
    start_xy = np.array(scenario.start_xy_m if start_xy is None else start_xy, dtype=float)
    goal_xy = np.array(scenario.goal_xy_m, dtype=float)
    start_cell = tuple(int(v) for v in grid.world_to_cell(start_xy))
    goal_cell = tuple(int(v) for v in grid.world_to_cell(goal_xy))
    plan = None
    used_margin = 0.0
    for m in sorted((float(v) for v in margins_m if v > 0), reverse=True):
        route_grid = margin_grid(grid, scenario.inflation_m, m, start_cell, goal_cell)
        r = planner.plan(route_grid, start_cell, goal_cell)
        if r.found:
            plan, used_margin = r, m
            break
    if plan is None:
        route_grid = planning_grid(grid, scenario.inflation_m, start_cell, goal_cell)
        plan = planner.plan(route_grid, start_cell, goal_cell)
    if not plan.found and grid.inflated(scenario.inflation_m).occupied[goal_cell]:
        inflated = planning_grid(grid, scenario.inflation_m, start_cell)
        for cell in goal_cells_within(grid, inflated, goal_xy, scenario.goal_tolerance_m)[:16]:
            alt = planner.plan(inflated, start_cell, cell)
            if alt.found:
                plan, route_grid = alt, inflated
                break
    if not plan.found:
        return plan, np.zeros((0, 2)), 0.0
    if refine is not None:
        from homenav.search.navfn import refine_in_tube

        # refined on the grid the route was found on: a course over the plain grid could slip back
        # through the narrow places the margin kept the route out of
        plan = refine_in_tube(route_grid, plan, refine.tube_m, refine.planner)
    path_xy = grid.cell_to_world(plan.path)
    path_xy[0] = start_xy
    if tuple(int(v) for v in plan.path[-1]) == goal_cell:
        path_xy[-1] = goal_xy
    return plan, path_xy, used_margin


def _with_lanes_blocked(grid: GridMap, lanes: np.ndarray, half_width_m: float, keep_xy=None,
                        keep_m: float = 0.0) -> GridMap:
    """``grid`` with every cell whose centre lies within ``half_width_m`` of a lane segment blocked,
    except the cells within ``keep_m`` of ``keep_xy`` (where the robot stands: a replan starts
    there even when it waits inside a lane's strip or beside the spot it avoids)."""
    from homenav.maps.distance import point_polyline_distance

    occ = grid.occupied.copy()
    centres = grid.cell_to_world(np.argwhere(np.ones(grid.shape, dtype=bool)))
    for a in np.asarray(lanes, dtype=float).reshape(-1, 4):
        d = point_polyline_distance(centres, a.reshape(2, 2)).reshape(grid.shape)
        occ |= d <= half_width_m
    if keep_xy is not None:
        near = (np.hypot(*(centres - np.asarray(keep_xy, dtype=float)).T) <= keep_m).reshape(grid.shape)
        occ[near] = grid.occupied[near]
    return grid.with_occupied(occ)


class Episode:
    """One episode of ``scenario`` with ``seed`` (default ``scenario.seed``), driven by :meth:`step`.

    Parameters
    ----------
    scenario : Scenario
    seed : int, optional
    progress : callable, optional
        ``progress(t_s, time_limit_s)`` after every step.
    record_samples : bool
        Keep every step's DWA rollouts (for the episode viewer; costs memory).

    Raises
    ------
    homenav.errors.ScenarioError, homenav.errors.QueryError, homenav.errors.InvalidParameterError
        The scenario is invalid (:meth:`Scenario.validate`) or the seed is not a non-negative integer.

    Examples
    --------
    >>> import dataclasses
    >>> from homenav.sim import Scenario
    >>> ep = Episode(dataclasses.replace(Scenario(), obstacles=(), time_limit_s=2.0))
    >>> state = ep.reset()
    >>> while not ep.done:
    ...     decision = ep.step()
    >>> ep.outcome, len(ep.result().log)
    ('timeout', 20)
    """

    def __init__(self, scenario: Scenario, seed: int | None = None, *,
                 progress: Callable[[float, float], None] | None = None, record_samples: bool = False):
        if not isinstance(scenario, Scenario):
            raise InvalidParameterError(f"an episode needs a Scenario, got {type(scenario).__name__}")
        s = scenario.validate()
        if seed is None:
            seed = s.seed
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise InvalidParameterError(f"seed must be a non-negative integer, got {seed!r}")
        self.scenario = s
        self.seed = int(seed)
        self._progress = progress
        self.record_samples = bool(record_samples)
        self._started = False
        self._route_margin_m = 0.0

    # ------------------------------------------------------------------ reset
    def reset(self) -> RobotState:
        """Plan the global path and place robot and obstacles; returns the robot's start state."""
        s = self.scenario
        grid = s.load_grid()
        self.grid = grid
        robot = s.robot
        self.robot = robot
        self.dt_s = robot.dt_s
        obstacle_ss, policy_ss = np.random.SeedSequence(self.seed).spawn(2)
        self._planner = _make_planner(s.planner, s.planner_params)
        strategy = make_strategy(s.strategy, **s.effective_strategy_params())
        policy = _policy_with_seed(s.policy, s.policy_params, policy_ss)
        from homenav.local.dwa import DWA

        dwa_params = {"sensing_range_m": s.sensing_range_m, **s.effective_dwa_params()}
        dwa = DWA(_make_dwa_config(dwa_params), robot)
        nav_cfg = NavigatorConfig(**s.effective_navigator_params())
        self.start_xy = np.array(s.start_xy_m, dtype=float)
        self.goal_xy = np.array(s.goal_xy_m, dtype=float)
        self._margins = tuple(nav_cfg.plan_margins_m)
        self._refine = nav_cfg.refiner(robot.radius_m)
        self.plan, path_xy, self._route_margin_m = plan_route(s, self._planner, margins_m=self._margins,
                                                              refine=self._refine)
        self.obstacles = MovingObstacles(s.obstacles, np.random.default_rng(obstacle_ss),
                                         s.obstacle_redraw_period_s, s.obstacle_motion)
        self.world = World(grid, self.obstacles, robot.radius_m, s.sensing_range_m)
        self.navigator = Navigator(grid, robot, strategy, policy, dwa, nav_cfg, replan=self._replan,
                                   goal_tolerance_m=s.goal_tolerance_m)
        self._k = 0
        self._outcome, self._reason, self._collision_kind = "", "", ""
        self._switches = self._fallback_steps = self._recovery_steps = 0
        self._travelled = 0.0
        self._last_cmd = Command(0.0, 0.0)
        self._pending: tuple[int, Decision] | None = None
        self._sensed = None
        self._observed: tuple[int, Observation] | None = None
        self._started = True
        self.samples: list | None = [] if self.record_samples else None
        n_obs = len(s.obstacles)
        max_steps = max(1, int(math.ceil(s.time_limit_s / self.dt_s - 1e-9)))
        self._max_steps = max_steps
        if not self.plan.found:
            self.path_xy = self.jump_xy = self.waypoints_xy = np.zeros((0, 2))
            self.state = RobotState(self.start_xy[0], self.start_xy[1], s.start_heading_rad or 0.0)
            self._outcome = "no-path"
            self._reason = self.plan.reason or "no global path from start to goal"
            self._log = {c: np.zeros(1) for c in StepLog.columns()}
            self._traj = self.start_xy[None].copy()
            self._obs_xy = self.obstacles.positions_xy_m[None].copy()
            self._clear0 = self.world.clearance_m(self.start_xy)
            return self.state
        self.path_xy = path_xy
        jump_xy = grid.cell_to_world(self.plan.jump_points).reshape(-1, 2)
        jump_xy[0] = self.start_xy
        jump_xy[-1] = path_xy[-1]
        self.jump_xy = jump_xy
        self._distance_field = self._goal_field(0.0)
        if nav_cfg.needs_goal_distance:
            field_ = (self._distance_field if nav_cfg.costmap_penalty == 0
                      else self._goal_field(nav_cfg.costmap_penalty, nav_cfg))
            self.navigator.set_goal_field(field_)
        self.navigator.set_plan(path_xy, jump_xy, self.goal_xy)
        self.waypoints_xy = self.navigator.waypoints.copy()
        heading = s.start_heading_rad
        if heading is None:
            d = self.waypoints_xy[0] - self.start_xy
            heading = math.atan2(d[1], d[0]) if np.hypot(*d) > 1e-12 else 0.0
        self.state = RobotState(float(self.start_xy[0]), float(self.start_xy[1]), wrap_angle(heading))
        cap = max_steps + 1
        self._log = {c: np.zeros(cap) for c in StepLog.columns()}
        self._traj = np.zeros((cap + 1, 2))
        self._obs_xy = np.zeros((cap + 1, n_obs, 2))
        self._traj[0] = self.start_xy
        self._obs_xy[0] = self.obstacles.positions_xy_m
        return self.state

    def _goal_field(self, penalty_weight: float, cfg: NavigatorConfig | None = None,
                    grid: GridMap | None = None, start_cell=None) -> np.ndarray:
        """Cost-to-go to the goal over the route's grid on every cell (the planning grid with the
        margin the current route was planned with, :func:`plan_route`); with ``penalty_weight > 0``
        each step is weighted by the costmap of ``cfg`` (the guide's navigation function)."""
        from homenav.maps.costmap import build_costmap
        from homenav.search.cost_to_go import cost_to_go
        from homenav.sim.diagnosis import fill_unreachable

        s = self.scenario
        grid = self.grid if grid is None else grid
        goal_cell = tuple(int(v) for v in self.plan.path[-1])
        start_cell = tuple(int(v) for v in self.plan.path[0]) if start_cell is None else start_cell
        pg = margin_grid(grid, s.inflation_m, self._route_margin_m, start_cell, goal_cell)
        penalty = None
        if penalty_weight > 0 and cfg is not None:
            cm = build_costmap(grid, self.robot.radius_m, max(cfg.inflation_radius_m, self.robot.radius_m),
                               cfg.cost_scaling_factor)
            penalty = cm.penalty(penalty_weight)
        return fill_unreachable(cost_to_go(pg, goal_cell, penalty), grid.resolution_m)

    def _replan(self, state: RobotState, blocked: np.ndarray | None = None,
                half_width_m: float = 0.25) -> bool:
        """A new global path from where the robot is; with ``blocked`` ``(k, 4)`` segments (movers'
        lanes, or a point as a zero-length segment) round everything within ``half_width_m`` of them,
        which the navigation function then avoids too."""
        grid = self.grid
        if blocked is not None and len(blocked):
            grid = _with_lanes_blocked(self.grid, blocked, half_width_m, keep_xy=state.xy,
                                       keep_m=2 * self.scenario.robot.radius_m + self.grid.resolution_m)
        plan, path_xy, margin = plan_route(self.scenario, self._planner, start_xy=state.xy,
                                           margins_m=self._margins, refine=self._refine, grid=grid)
        if not plan.found:
            return False
        margin_changed = margin != self._route_margin_m
        self._route_margin_m = margin
        if (grid is not self.grid or margin_changed) and self.navigator.goal_field is not None:
            cfg = self.navigator.config
            self.navigator.set_goal_field(self._goal_field(cfg.costmap_penalty, cfg, grid,
                                                           tuple(int(v) for v in plan.path[0])))
        jump_xy = self.grid.cell_to_world(plan.jump_points).reshape(-1, 2)
        jump_xy[0] = state.xy
        jump_xy[-1] = path_xy[-1]
        self.navigator.set_plan(path_xy, jump_xy, self.goal_xy)
        return True

    # ------------------------------------------------------------------ step
    @property
    def done(self) -> bool:
        return bool(self._outcome)

    @property
    def outcome(self) -> str:
        """``""`` while running, then ``reached``, ``collision``, ``timeout`` or ``no-path``."""
        return self._outcome

    @property
    def reason(self) -> str:
        return self._reason

    @property
    def t_s(self) -> float:
        """Simulated time of the current step's start (``steps * dt_s``) [s]."""
        return self._k * self.dt_s

    @property
    def steps(self) -> int:
        """Control steps run so far."""
        return self._k

    @property
    def route_margin_m(self) -> float:
        """The safety margin the current route was planned with (:func:`plan_route`; 0.0: the plain
        planning grid); the navigation function the robot follows is over the same grid."""
        return self._route_margin_m

    @property
    def max_steps(self) -> int:
        """Control steps until the time limit (``ceil(time_limit_s / dt_s)``)."""
        self._check_started("max_steps")
        return self._max_steps

    @property
    def waypoint_index(self) -> int:
        """Index into :attr:`waypoints_xy` of the waypoint being tracked (after this step's selection
        once :meth:`decide` ran; the previous step's before)."""
        self._check_started("waypoint_index")
        return int(self.navigator.index)

    @property
    def waypoint_xy_m(self) -> tuple[float, float]:
        """The tracked waypoint (world metres; the goal when there is no plan)."""
        self._check_started("waypoint_xy_m")
        if not len(self.navigator.waypoints):
            return float(self.goal_xy[0]), float(self.goal_xy[1])
        wp = self.navigator.waypoints[self.navigator.index]
        return float(wp[0]), float(wp[1])

    def observe(self) -> Observation:
        """What the robot knows at the current step, before it acts (computed once per step).

        Returns
        -------
        Observation
            Time, robot state, tracked waypoint, goal, the movers within sensing range, the static
            clearance of the robot's centre and the cost-to-go left on the planning grid.

        Raises
        ------
        EpisodeEndedError
            :meth:`reset` was not called.

        Examples
        --------
        >>> import dataclasses
        >>> from homenav.sim import Scenario
        >>> ep = Episode(dataclasses.replace(Scenario(), time_limit_s=1.0))
        >>> _ = ep.reset()
        >>> obs = ep.observe()
        >>> obs.t_s, obs.state.xy, obs.goal_xy_m, len(obs.obstacles)   # one mover within 3 m
        (0.0, (0.5, 0.5), (7.5, 7.1), 1)
        """
        self._check_started("observe()")
        k = self._k
        cached = self._observed
        if cached is not None and cached[0] == k and cached[1].waypoint_index == self.navigator.index:
            return cached[1]
        dist, snap = self._sense()
        gd = self._goal_distance(self.state.xy) if self.plan.found else math.inf
        obs = Observation(k * self.dt_s, k, self.state, self.waypoint_index, self.waypoint_xy_m,
                          (float(self.goal_xy[0]), float(self.goal_xy[1])), snap, float(dist.static_m),
                          float(gd))
        self._observed = (k, obs)
        return obs

    @property
    def pending(self) -> Decision | None:
        """The navigator's decision for the current step if :meth:`decide` computed it (not yet applied)."""
        if self._started and self._pending is not None and self._pending[0] == self._k:
            return self._pending[1]
        return None

    def decide(self) -> Decision:
        """The navigator's decision for the current step, without applying it.

        Computed once per step: a later :meth:`step` without a command applies this very decision
        (so ``decide(); step()`` is ``step()``). Deciding advances the navigator's own state (the
        waypoint selection, the weight policy, the progress checker) as its step does; a
        :meth:`step` with an external command after it still applies the external command.

        Raises
        ------
        EpisodeEndedError
            The episode has ended or :meth:`reset` was not called.
        """
        self._check_running()
        if self._pending is None or self._pending[0] != self._k:
            k, state = self._k, self.state
            dist, snap = self._sense()
            near = dist.static_m
            if len(snap):
                near = min(near, float(np.min(dist.movers_m[dist.movers_m <= self.world.sensing_range_m])))
            dec = self.navigator.decide(k * self.dt_s, state, snap, self._last_cmd,
                                        max(0.0, near - self.robot.radius_m))
            self._pending = (k, dec)
        return self._pending[1]

    def _sense(self):
        """``(Distances, ObstacleSnapshot)`` of the current step (measured once per step)."""
        if self._sensed is None or self._sensed[0] != self._k:
            xy = (self.state.x_m, self.state.y_m)
            dist = self.world.measure(xy)
            self._sensed = (self._k, dist, self.world.perceive(xy, dist))
        return self._sensed[1], self._sensed[2]

    def _check_started(self, what: str) -> None:
        if not self._started:
            raise EpisodeEndedError(f"call reset() before {what}")

    def _check_running(self) -> None:
        self._check_started("step()")
        if self.done:
            raise EpisodeEndedError(f"the episode has ended ({self._outcome}: {self._reason}); call reset()")

    def step(self, command: Command | tuple[float, float] | None = None) -> Decision:
        """Run one control period; returns the :class:`~homenav.sim.navigator.Decision` applied.

        ``command`` (a :class:`Command` or ``(v, omega)``) replaces the navigator's decision; it is
        clipped to the dynamic window of the robot's current state (the velocities reachable within
        one period under the acceleration limits, inside the speed limits). The waypoint strategy
        still selects the tracked waypoint, so :meth:`observe` follows the path under external
        commands too.

        Raises
        ------
        EpisodeEndedError
            The episode has ended (check :attr:`done`) or :meth:`reset` was not called.
        homenav.errors.InvalidParameterError
            ``command`` is not two finite numbers.

        Examples
        --------
        >>> import dataclasses
        >>> from homenav.sim import Scenario
        >>> ep = Episode(dataclasses.replace(Scenario(), obstacles=(), time_limit_s=0.2))
        >>> _ = ep.reset()
        >>> round(ep.step((5.0, 0.0)).command.v_mps, 12)  # clipped: 0.8 m/s^2 for 0.1 s from rest
        0.08
        >>> _ = ep.step(); ep.done, ep.outcome
        (True, 'timeout')
        >>> ep.step()
        Traceback (most recent call last):
        ...
        homenav.sim.episode.EpisodeEndedError: the episode has ended (timeout: ...); call reset()
        """
        self._check_running()
        k, dt, state = self._k, self.dt_s, self.state
        x, y = state.x_m, state.y_m
        dist, snap = self._sense()
        clear_metric = self.world.clearance_m((x, y), dist)
        if command is None:
            dec = self.decide()
        else:
            dec = self._external(command, state)
        self._pending = None
        cmd = dec.command
        if dec.switched:
            self._switches += 1
        wp = dec.waypoint_xy_m
        row, w = self._log, dec.weights
        row["t_s"][k] = k * dt
        row["x_m"][k], row["y_m"][k], row["theta_rad"][k] = x, y, state.theta_rad
        row["v_mps"][k], row["omega_radps"][k] = cmd.v_mps, cmd.omega_radps
        row["alpha"][k], row["beta"][k], row["gamma"][k] = w.alpha, w.beta, w.gamma
        row["waypoint_index"][k] = dec.waypoint_index
        row["waypoint_x_m"][k], row["waypoint_y_m"][k] = wp[0], wp[1]
        row["heading_error_rad"][k] = abs(wrap_angle(math.atan2(wp[1] - y, wp[0] - x) - state.theta_rad))
        row["density"][k] = dec.density
        row["clearance_m"][k] = clear_metric
        row["fallback"][k] = float(cmd.fallback)
        row["recovery"][k] = float(cmd.recovery)
        seen = self._observed
        row["goal_distance_m"][k] = (seen[1].goal_distance_m if seen is not None and seen[0] == k
                                     else self._goal_distance((x, y)))
        row["mode"][k] = MODES.index(dec.mode)
        if self.samples is not None:
            self.samples.append(_sample_record(dec))
        self._fallback_steps += bool(cmd.fallback)
        self._recovery_steps += bool(cmd.recovery)
        self._travelled += abs(cmd.v_mps) * dt

        self.state = robot_step(state, cmd.v_mps, cmd.omega_radps, dt)
        self.obstacles.advance(dt)
        self._last_cmd = cmd
        self._k = k = k + 1
        self._traj[k] = self.state.xy
        self._obs_xy[k] = self.obstacles.positions_xy_m
        if self._progress is not None:
            self._progress(k * dt, self.scenario.time_limit_s)
        kind, hit = self.world.collision_kind(self.state.xy)
        gd = math.hypot(self.state.x_m - self.goal_xy[0], self.state.y_m - self.goal_xy[1])
        if hit:
            self._outcome, self._collision_kind = "collision", kind
            self._reason = f"{hit} at t = {k * dt:.1f} s"
        elif gd <= self.scenario.goal_tolerance_m:
            self._outcome = "reached"
            self._reason = f"goal reached within {self.scenario.goal_tolerance_m:g} m at t = {k * dt:.1f} s"
        elif k >= self._max_steps:
            self._outcome, self._reason = "timeout", f"time limit {self.scenario.time_limit_s:g} s reached"
        return dec

    def _external(self, command, state: RobotState) -> Decision:
        """A caller's command, clipped to the dynamic window, as a Decision."""
        from homenav.local.trajectories import dynamic_window

        try:
            v, w = (float(c) for c in ((command.v_mps, command.omega_radps) if isinstance(command, Command)
                                      else command))
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"command must be a Command or a (v, omega) pair, got {command!r}") from None
        check_finite("command v", v)
        check_finite("command omega", w)
        v_lo, v_hi, w_lo, w_hi = dynamic_window(self.robot, state)
        nav = self.navigator
        if self._pending is not None and self._pending[0] == self._k:
            # decide() ran this step: the waypoint is selected already
            idx, switched, rho = nav.index, self._pending[1].switched, self._pending[1].density
        else:
            idx, switched, rho = nav.select_waypoint(state)
        cmd = Command(min(max(v, v_lo), v_hi), min(max(w, w_lo), w_hi))
        wp = nav.waypoints[idx]
        return Decision(cmd, _nan_weights(), idx, switched, rho, "external",
                        (float(wp[0]), float(wp[1])))

    def _goal_distance(self, xy) -> float:
        from homenav.local.guide import bilinear

        return float(bilinear(self.grid, self._distance_field, np.asarray(xy, dtype=float)))

    # ------------------------------------------------------------------ result
    def result(self) -> EpisodeResult:
        """The :class:`EpisodeResult` so far (the whole episode once :attr:`done`)."""
        if not self._started:
            raise EpisodeEndedError("call reset() before result()")
        s, n = self.scenario, self._k
        if self._outcome == "no-path":
            metrics = _metrics(s, self.seed, self.plan, "no-path", self._reason, 0, [self._clear0], [0.0],
                               0.0, 0.0, 0, 0, float(np.hypot(*(self.goal_xy - self.start_xy))), 0)
            return EpisodeResult(s, self.seed, metrics, _empty_log(), self._traj, self._obs_xy,
                                 self.obstacles.radii_m.copy(), self.state, self.path_xy, self.jump_xy,
                                 self.waypoints_xy, self.plan, np.full(1, np.inf), self.samples)
        steplog = StepLog(**{c: v[:n].astype(_INT_COLUMNS.get(c, np.float64)) for c, v in self._log.items()})
        traj = self._traj[: n + 1].copy()
        obs_xy = self._obs_xy[: n + 1].copy()
        clear = np.append(steplog.clearance_m, self.world.clearance_m(self.state.xy))
        track = point_polyline_distance(traj, self.path_xy)
        gd = float(math.hypot(self.state.x_m - self.goal_xy[0], self.state.y_m - self.goal_xy[1]))
        outcome = self._outcome or "running"
        metrics = _metrics(s, self.seed, self.plan, outcome, self._reason, self._switches, clear, track,
                           self._travelled, n * self.dt_s, n, self._fallback_steps, gd,
                           len(self.waypoints_xy), self._recovery_steps, self._collision_kind,
                           self.navigator.replans, self.navigator.recoveries)
        gdist = np.append(steplog.goal_distance_m, self._goal_distance(self.state.xy))
        return EpisodeResult(s, self.seed, metrics, steplog, traj, obs_xy, self.obstacles.radii_m.copy(),
                             self.state, self.path_xy, self.jump_xy, self.waypoints_xy, self.plan, gdist,
                             self.samples)


def _nan_weights():
    from homenav.sim.navigator import _nan_weights as nw

    return nw()


def _sample_record(dec: Decision):
    ev = dec.evaluation
    if ev is None or ev.rollouts is None:
        return None
    xy = np.ascontiguousarray(ev.rollouts.poses[..., :2], dtype=np.float32)
    match = np.nonzero((ev.v_mps == dec.command.v_mps) & (ev.omega_radps == dec.command.omega_radps))[0]
    return xy, int(match[0]) if len(match) else -1, ev.admissible.copy()


def run_episode(scenario: Scenario, seed: int | None = None,
                progress: Callable[[float, float], None] | None = None,
                record_samples: bool = False,
                controller: Callable[[Episode], Command | tuple[float, float] | None] | None = None,
                ) -> EpisodeResult:
    """Run ``scenario`` (with ``seed``, default ``scenario.seed``) to its end.

    ``progress(t_s, time_limit_s)``, if given, is called after every step.
    ``controller(episode)``, if given, is asked every step for the command (``None``: the
    navigator's own), e.g. a learned policy (:class:`homenav.gym.PolicyController`).
    Raises the homenav errors of :meth:`Scenario.validate` for a bad scenario.
    """
    ep = Episode(scenario, seed, progress=progress, record_samples=record_samples)
    ep.reset()
    while not ep.done:
        ep.step(None if controller is None else controller(ep))
    return ep.result()


def _metrics(s, seed, plan, outcome, reason, switches, clear, track, travelled, t, n, fallback_steps,
             goal_dist, n_waypoints, recovery_steps=0, collision_kind="", replans=0,
             recoveries=0) -> EpisodeMetrics:
    clear = np.asarray(clear, dtype=float)
    return EpisodeMetrics(
        outcome=outcome, reason=reason, success=outcome == "reached", waypoint_switches=int(switches),
        clearance_mean_m=float(clear.mean()), clearance_min_m=float(clear.min()),
        tracking_error_m=float(np.mean(track)), path_length_m=float(travelled), navigation_time_s=float(t),
        steps=int(n), fallback_steps=int(fallback_steps), final_goal_distance_m=goal_dist,
        planner=s.planner, strategy=s.strategy, policy=s.policy, seed=int(seed), plan_found=bool(plan.found),
        plan_cost_cells=float(plan.cost_cells), plan_length_m=float(plan.length_m),
        plan_expanded=int(plan.expanded), plan_time_s=float(plan.time_s),
        jump_points=int(len(plan.jump_points)), waypoints=int(n_waypoints),
        recovery_steps=int(recovery_steps), collision_with=collision_kind, replans=int(replans),
        recoveries=int(recoveries), config=s.config,
    )


def _empty_log() -> StepLog:
    kw = {c: np.zeros(0) for c in StepLog.columns()}
    for c, t in _INT_COLUMNS.items():
        kw[c] = np.zeros(0, dtype=t)
    return StepLog(**kw)
