"""One navigation episode: plan globally, then close the loop every control period (SPEC sections 1, 7).

Per step ``k`` (time ``t_k = k dt``, ``dt`` the robot's control period, 0.1 s by default):

1. perceive the moving obstacles within sensing range;
2. the waypoint strategy picks the waypoint index (never backward);
3. the DWA evaluates its dynamic window toward that waypoint, the weight policy gives
   (alpha, beta, gamma), the DWA chooses the command;
4. the robot moves on the exact arc of that command for ``dt``; the obstacles move;
5. collision (robot disc vs occupied squares, vs obstacle discs, or leaving the map) ends the episode
   as ``collision``; within ``goal_tolerance_m`` of the goal as ``reached``; reaching the time limit
   as ``timeout``. No global path: ``no-path`` with zero steps.

Everything random (obstacle speeds; the PSO policy's swarm) draws from streams spawned from one
``numpy.random.SeedSequence(seed)``, so the same seed gives the identical episode, bit for bit.
Cost: one global search plus, per step, one DWA evaluation (the bulk) and O(1) bookkeeping.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from homenav.coordination import WaypointContext, make_strategy
from homenav.errors import InvalidParameterError
from homenav.local.robot import RobotState, step, wrap_angle
from homenav.local.types import Command
from homenav.maps.distance import point_polyline_distance
from homenav.maps.grid import GridMap
from homenav.sim.metrics import EpisodeMetrics
from homenav.sim.obstacles import MovingObstacles
from homenav.sim.scenario import Scenario, _make_dwa_config, _make_planner, _make_policy
from homenav.sim.world import World


@dataclass(frozen=True, eq=False)
class StepLog:
    """One row per control step (arrays of equal length ``n``): the state at the step's start and
    what was decided in it. ``v_mps``/``omega_radps`` are the command chosen (applied for the next
    ``dt``); ``clearance_m`` is the robot surface's distance to the nearest obstacle surface."""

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

    def __len__(self) -> int:
        return len(self.t_s)

    @classmethod
    def columns(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def as_table(self) -> dict[str, np.ndarray]:
        return {c: getattr(self, c) for c in self.columns()}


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

    @property
    def outcome(self) -> str:
        return self.metrics.outcome


def _policy_with_seed(name: str, params: dict, seed_seq: np.random.SeedSequence):
    from homenav.local.policies import POLICY_NAMES, make_policy

    if name in POLICY_NAMES and "seed" not in params:
        from homenav.local.policies import _factory

        if "seed" in inspect.signature(_factory(name).__init__).parameters:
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


def plan_path(scenario: Scenario, planner=None):
    """The global plan an episode of ``scenario`` follows: ``(PlanResult, path_xy_m)``.

    Planned on :func:`planning_grid` (the map inflated by ``scenario.inflation_m``) from the start's
    cell to the goal's; ``path_xy_m`` holds the cell centres with the first and last replaced by
    the exact start and goal (empty when no path was found).
    """
    grid = scenario.load_grid()
    if planner is None:
        planner = _make_planner(scenario.planner, scenario.planner_params)
    start_xy = np.array(scenario.start_xy_m, dtype=float)
    goal_xy = np.array(scenario.goal_xy_m, dtype=float)
    start_cell = tuple(int(v) for v in grid.world_to_cell(start_xy))
    goal_cell = tuple(int(v) for v in grid.world_to_cell(goal_xy))
    plan_grid = planning_grid(grid, scenario.inflation_m, start_cell, goal_cell)
    plan = planner.plan(plan_grid, start_cell, goal_cell)
    if not plan.found:
        return plan, np.zeros((0, 2))
    path_xy = grid.cell_to_world(plan.path)
    path_xy[0], path_xy[-1] = start_xy, goal_xy
    return plan, path_xy


def run_episode(scenario: Scenario, seed: int | None = None,
                progress: Callable[[float, float], None] | None = None) -> EpisodeResult:
    """Run ``scenario`` (with ``seed``, default ``scenario.seed``) to its end.

    ``progress(t_s, time_limit_s)``, if given, is called after every step.
    Raises the homenav errors of :meth:`Scenario.validate` for a bad scenario.
    """
    if not isinstance(scenario, Scenario):
        raise InvalidParameterError(f"run_episode needs a Scenario, got {type(scenario).__name__}")
    s = scenario.validate()
    if seed is None:
        seed = s.seed
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InvalidParameterError(f"seed must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    grid = s.load_grid()
    robot = s.robot
    dt = robot.dt_s
    obstacle_ss, policy_ss = np.random.SeedSequence(seed).spawn(2)

    planner = _make_planner(s.planner, s.planner_params)
    strategy = make_strategy(s.strategy, **s.strategy_params)
    policy = _policy_with_seed(s.policy, s.policy_params, policy_ss)
    from homenav.local.dwa import DWA, policy_context

    dwa_params = {"sensing_range_m": s.sensing_range_m, **s.dwa_params}
    dwa = DWA(_make_dwa_config(dwa_params), robot)

    start_xy = np.array(s.start_xy_m, dtype=float)
    goal_xy = np.array(s.goal_xy_m, dtype=float)
    plan, _ = plan_path(s, planner)

    obstacles = MovingObstacles(s.obstacles, np.random.default_rng(obstacle_ss), s.obstacle_redraw_period_s)
    world = World(grid, obstacles, robot.radius_m, s.sensing_range_m)
    n_obs = len(s.obstacles)

    if not plan.found:
        empty = np.zeros((0, 2))
        state0 = RobotState(*start_xy, s.start_heading_rad or 0.0)
        c0 = world.clearance_m(start_xy)
        metrics = _metrics(s, seed, plan, "no-path", plan.reason or "no global path from start to goal",
                           0, [c0], [0.0], 0.0, 0.0, 0, 0, float(np.hypot(*(goal_xy - start_xy))), 0)
        return EpisodeResult(s, seed, metrics, _empty_log(), start_xy[None].copy(),
                             obstacles.positions_xy_m[None].copy(), obstacles.radii_m.copy(), state0,
                             empty, empty, empty, plan)

    path_xy = grid.cell_to_world(plan.path)
    path_xy[0], path_xy[-1] = start_xy, goal_xy
    jump_xy = grid.cell_to_world(plan.jump_points).reshape(-1, 2)
    jump_xy[0], jump_xy[-1] = start_xy, goal_xy
    waypoints = np.ascontiguousarray(strategy.waypoints(path_xy, jump_xy), dtype=float)
    waypoints[-1] = goal_xy

    heading = s.start_heading_rad
    if heading is None:
        d = waypoints[0] - start_xy
        heading = math.atan2(d[1], d[0]) if np.hypot(*d) > 1e-12 else 0.0
    state = RobotState(float(start_xy[0]), float(start_xy[1]), wrap_angle(heading))
    density = grid.density(5)
    rows, cols = grid.shape

    max_steps = max(1, int(math.ceil(s.time_limit_s / dt - 1e-9)))
    cap = max_steps + 1
    log = {c: np.zeros(cap) for c in StepLog.columns()}
    traj = np.zeros((cap + 1, 2))
    obs_xy = np.zeros((cap + 1, n_obs, 2))
    traj[0] = start_xy
    obs_xy[0] = obstacles.positions_xy_m

    idx = 0
    switches = 0
    fallback_steps = 0
    recovery_steps = 0
    travelled = 0.0
    last_cmd = Command(0.0, 0.0)
    outcome, reason = "timeout", f"time limit {s.time_limit_s:g} s reached"
    k = 0
    while k < max_steps:
        x, y = state.x_m, state.y_m
        cell_r = int(math.floor(rows - (y - grid.origin_xy_m[1]) / grid.resolution_m))
        cell_c = int(math.floor((x - grid.origin_xy_m[0]) / grid.resolution_m))
        rho = float(density[cell_r, cell_c]) if 0 <= cell_r < rows and 0 <= cell_c < cols else 1.0
        ctx = WaypointContext((x, y), state.v_mps, robot.v_max_mps, rho, idx, waypoints, grid)
        new_idx = int(strategy.select(ctx))
        if new_idx != idx:
            switches += 1
            idx = new_idx
        wp = (float(waypoints[idx, 0]), float(waypoints[idx, 1]))
        snap = world.perceive((x, y))
        ev = dwa.evaluate(state, wp, grid, snap)
        pctx = policy_context(ev, grid, last_cmd)
        w = policy.weights(pctx)
        cmd = dwa.choose(ev, w)
        row = log
        row["t_s"][k] = k * dt
        row["x_m"][k], row["y_m"][k], row["theta_rad"][k] = x, y, state.theta_rad
        row["v_mps"][k], row["omega_radps"][k] = cmd.v_mps, cmd.omega_radps
        row["alpha"][k], row["beta"][k], row["gamma"][k] = w.alpha, w.beta, w.gamma
        row["waypoint_index"][k] = idx
        row["waypoint_x_m"][k], row["waypoint_y_m"][k] = wp
        row["heading_error_rad"][k] = abs(wrap_angle(math.atan2(wp[1] - y, wp[0] - x) - state.theta_rad))
        row["density"][k] = rho
        row["clearance_m"][k] = world.clearance_m((x, y))
        row["fallback"][k] = float(cmd.fallback)
        row["recovery"][k] = float(cmd.recovery)
        fallback_steps += bool(cmd.fallback)
        recovery_steps += bool(cmd.recovery)
        travelled += abs(cmd.v_mps) * dt

        state = step(state, cmd.v_mps, cmd.omega_radps, dt)
        obstacles.advance(dt)
        last_cmd = cmd
        k += 1
        traj[k] = state.xy
        obs_xy[k] = obstacles.positions_xy_m
        if progress is not None:
            progress(k * dt, s.time_limit_s)
        hit = world.collision(state.xy)
        if hit:
            outcome, reason = "collision", f"{hit} at t = {k * dt:.1f} s"
            break
        gd = math.hypot(state.x_m - goal_xy[0], state.y_m - goal_xy[1])
        if gd <= s.goal_tolerance_m:
            outcome, reason = "reached", f"goal reached within {s.goal_tolerance_m:g} m at t = {k * dt:.1f} s"
            break

    n = k
    cast = {"waypoint_index": np.int64, "fallback": bool, "recovery": bool}
    steplog = StepLog(**{c: v[:n].astype(cast.get(c, np.float64)) for c, v in log.items()})
    traj = traj[: n + 1].copy()
    obs_xy = obs_xy[: n + 1].copy()
    clear = np.append(steplog.clearance_m, world.clearance_m(state.xy))
    track = point_polyline_distance(traj, path_xy)
    gd = float(math.hypot(state.x_m - goal_xy[0], state.y_m - goal_xy[1]))
    metrics = _metrics(s, seed, plan, outcome, reason, switches, clear, track, travelled, n * dt,
                       n, fallback_steps, gd, len(waypoints), recovery_steps)
    return EpisodeResult(s, seed, metrics, steplog, traj, obs_xy, obstacles.radii_m.copy(), state,
                         path_xy, jump_xy, waypoints, plan)


def _metrics(s, seed, plan, outcome, reason, switches, clear, track, travelled, t, n, fallback_steps,
             goal_dist, n_waypoints, recovery_steps=0) -> EpisodeMetrics:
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
        recovery_steps=int(recovery_steps),
    )


def _empty_log() -> StepLog:
    kw = {c: np.zeros(0) for c in StepLog.columns()}
    kw["waypoint_index"] = np.zeros(0, dtype=np.int64)
    kw["fallback"] = np.zeros(0, dtype=bool)
    kw["recovery"] = np.zeros(0, dtype=bool)
    return StepLog(**kw)
