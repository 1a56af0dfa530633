"""One navigation episode, step by step: plan globally, then close the loop every control period.

:class:`Episode` is the one control-step path of homenav: ``run_episode``, ``homenav navigate``, the
navigation benchmark, the reproduction and the Gymnasium environment all drive it. ``reset()``
builds the navigation stack (:func:`homenav.sim.stack.build_stack`), plans the global route and
places the robot and the obstacles; every ``step()`` (time ``t_k = k dt``, ``dt`` the robot's
control period, 0.1 s by default):

1. measures the robot's distances once (static map, every mover) and perceives the movers within
   sensing range;
2. asks the navigator (:mod:`homenav.sim.navigator`: waypoint strategy, DWA, weight policy,
   rotation shim, recovery) for a command -- or takes the caller's command (clipped to the dynamic
   window: the robot cannot do more than its limits allow in one period);
3. moves the robot on the exact arc of that command for ``dt`` and the obstacles with it;
4. logs the step (:class:`~homenav.sim.steplog.StepRecorder`), and ends the episode on a collision
   (robot disc vs occupied squares or the map edge, vs obstacle discs), on reaching the goal
   (within ``goal_tolerance_m``) or at the time limit. No global path: ``no-path`` with zero steps.

Everything random (obstacle speeds; the PSO policy's swarm) draws from streams spawned from one
``numpy.random.SeedSequence(seed)``, so the same seed gives the identical episode, bit for bit.
Cost: one global search plus, per step, one DWA evaluation (the bulk) and O(1) bookkeeping.

A goal closer than the robot radius to a wall cannot hold the robot's centre. If a cell whose
centre the robot can occupy lies within the goal tolerance, the global path ends at the nearest
such cell and the episode succeeds when the robot comes within the tolerance of the real goal;
otherwise :meth:`Scenario.validate` refuses the goal, giving the distances.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from homenav.errors import HomenavError, InvalidParameterError, check_finite
from homenav.limits import check_seed, steps_for
from homenav.local.robot import RobotState, wrap_angle
from homenav.local.robot import step as robot_step
from homenav.local.types import Command, ObstacleSnapshot
from homenav.maps.distance import point_polyline_distance, static_clearance_m
from homenav.sim.navigator import NO_WEIGHTS, Decision, Navigator
from homenav.sim.obstacles import MovingObstacles
from homenav.sim.scenario import Scenario
from homenav.sim.sensing import Perceived, PerceptionRecorder, RobotSensing, TruthMarks
from homenav.sim.stack import build_stack
from homenav.sim.steplog import EpisodeResult, StepLog, StepRecorder, empty_log, episode_metrics
from homenav.sim.world import World, touched_cells
from homenav.sim.world import world_grid as world_grid_of

__all__ = ["Episode", "EpisodeEndedError", "EpisodeResult", "Observation", "StepLog", "run_episode"]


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
        self.scenario = s
        self.seed = check_seed("seed", s.seed if seed is None else seed)
        self._progress = progress
        self.record_samples = bool(record_samples)
        self._started = False

    # ------------------------------------------------------------------ reset
    def reset(self) -> RobotState:
        """Build the stack, plan the global route and place robot and obstacles; returns the robot's
        start state."""
        s = self.scenario
        # spawn(3)'s first two children are spawn(2)'s: adding the sensing stream changed no episode
        obstacle_ss, policy_ss, sensing_ss = np.random.SeedSequence(self.seed).spawn(3)
        self.stack = stack = build_stack(s, policy_ss)
        self.grid, self.robot, self.dt_s = stack.grid, stack.robot, stack.robot.dt_s
        self.start_xy = np.array(s.start_xy_m, dtype=float)
        self.goal_xy = np.array(s.goal_xy_m, dtype=float)
        route = stack.router.plan(self.start_xy)
        self.plan = route.plan
        self.navigator: Navigator | None = None
        self.obstacles = MovingObstacles(s.obstacles, np.random.default_rng(obstacle_ss),
                                         s.obstacle_redraw_period_s, s.obstacle_motion)
        world_grid = world_grid_of(self.grid, s.unmapped, s.closed_doors)
        self.world = World(world_grid, self.obstacles, self.robot.radius_m, s.sensing_range_m)
        self._truth_marks = (TruthMarks(self.grid, world_grid, s.sensing_range_m)
                             if world_grid is not self.grid and not s.sensing.hides_truth else None)
        self.sensing: RobotSensing | None = None
        self._perception: PerceptionRecorder | None = None
        self._perceived: tuple[int, Perceived] | None = None
        self._blocked: tuple[float, float, float] | None = None
        self._k = 0
        self._outcome, self._reason, self._collision_kind = "", "", ""
        self._last_cmd = Command(0.0, 0.0)
        self._pending: tuple[int, Decision] | None = None
        self._sensed = None
        self._observed: tuple[int, Observation] | None = None
        self._started = True
        self._max_steps = steps_for(s.time_limit_s, self.dt_s)
        if not route.found:
            return self._no_path()
        self.path_xy, self.jump_xy = route.path_xy_m, route.jump_points_xy_m
        self._distance_field = stack.router.goal_field(route, tuple(int(v) for v in route.plan.path[-1]))
        self.navigator = Navigator(stack, route, self._distance_field)
        self.waypoints_xy = self.navigator.waypoints.copy()
        heading = s.start_heading_rad
        if heading is None:
            d = self.waypoints_xy[0] - self.start_xy
            heading = math.atan2(d[1], d[0]) if np.hypot(*d) > 1e-12 else 0.0
        self.state = RobotState(float(self.start_xy[0]), float(self.start_xy[1]), wrap_angle(heading))
        if s.sensing.hides_truth:
            self.sensing = RobotSensing(s.sensing, self.grid, self.robot, self.state, sensing_ss)
            self._perception = PerceptionRecorder(self._max_steps, self.sensing)
        self._record = StepRecorder(self._max_steps, len(s.obstacles), self.start_xy,
                                    self.obstacles.positions_xy_m, self.dt_s, self.record_samples)
        return self.state

    def _no_path(self) -> RobotState:
        """No global path: the episode ends before its first step (outcome ``no-path``)."""
        s = self.scenario
        self.path_xy = self.jump_xy = self.waypoints_xy = np.zeros((0, 2))
        self.state = RobotState(self.start_xy[0], self.start_xy[1], s.start_heading_rad or 0.0)
        self._outcome = "no-path"
        self._reason = self.plan.reason or "no global path from start to goal"
        self._record = StepRecorder(0, len(s.obstacles), self.start_xy, self.obstacles.positions_xy_m,
                                    self.dt_s, self.record_samples)
        self._clear0 = self.world.clearance_m(self.start_xy)
        return self.state

    # ------------------------------------------------------------------ state
    @property
    def done(self) -> bool:
        return bool(self._outcome)

    @property
    def outcome(self) -> str:
        """``""`` while running, then ``reached``, ``collision``, ``blocked``, ``timeout`` or ``no-path``."""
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
    def samples(self) -> list | None:
        """With ``record_samples``, every step's DWA rollouts so far (:class:`EpisodeResult`)."""
        return self._record.samples if self._started else None

    @property
    def route_margin_m(self) -> float:
        """The safety margin the current route was planned with (0.0: the plain planning grid); the
        navigation function the robot follows is over the same grid."""
        return 0.0 if self.navigator is None else self.navigator.route.margin_m

    @property
    def max_steps(self) -> int:
        """Control steps until the time limit (``ceil(time_limit_s / dt_s)``)."""
        self._check_started("max_steps")
        return self._max_steps

    @property
    def navigator_index(self) -> int:
        return 0 if self.navigator is None else int(self.navigator.index)

    @property
    def waypoint_index(self) -> int:
        """Index into :attr:`waypoints_xy` of the waypoint being tracked (after this step's selection
        once :meth:`decide` ran; the previous step's before)."""
        self._check_started("waypoint_index")
        return self.navigator_index

    @property
    def waypoint_xy_m(self) -> tuple[float, float]:
        """The tracked waypoint (world metres; the goal when there is no plan)."""
        self._check_started("waypoint_xy_m")
        if self.navigator is None or not len(self.navigator.waypoints):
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
        if cached is not None and cached[0] == k and cached[1].waypoint_index == self.navigator_index:
            return cached[1]
        p = self._perceive()
        if self.sensing is None:
            dist, snap = self._sense()
            static = float(dist.static_m)
        else:
            snap = p.movers
            static = static_clearance_m(p.view if p.view is not None else self.grid, p.state.xy)
        gd = self._goal_distance(p.state.xy) if self.plan.found else math.inf
        obs = Observation(k * self.dt_s, k, p.state, self.waypoint_index, self.waypoint_xy_m,
                          (float(self.goal_xy[0]), float(self.goal_xy[1])), snap, float(static), float(gd))
        self._observed = (k, obs)
        return obs

    @property
    def scan(self):
        """The robot's latest LiDAR scan at the current step (:class:`homenav.perception.lidar.Scan`;
        None when it senses the truth)."""
        self._check_started("scan")
        return None if self.sensing is None else self._perceive().scan

    @property
    def known_grid(self):
        """The map as the robot knows it now: the map, with what its sensors saw that the map lacks
        marked (:class:`homenav.maps.grid.MarkedGrid`), or the map itself."""
        self._check_started("known_grid")
        view = self._perceive().view
        return self.grid if view is None else view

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
            k = self._k
            p = self._perceive()
            assert self.navigator is not None  # running: there is a route
            dec = self.navigator.decide(k * self.dt_s, p.decide_state, p.decide_movers, self._last_cmd,
                                        max(0.0, self._nearest_m(p) - self.robot.radius_m), p.view,
                                        p.pose_std_m)
            self._pending = (k, dec)
        return self._pending[1]

    def _nearest_m(self, p: Perceived) -> float:
        """The distance from the robot's centre to the nearest obstacle it knows of."""
        if self.sensing is None:
            dist, snap = self._sense()
            near = dist.static_m
            if len(snap):
                near = min(near, float(np.min(dist.movers_m[dist.movers_m <= self.world.sensing_range_m])))
            return near
        st, m = p.decide_state, p.decide_movers
        near = static_clearance_m(p.view if p.view is not None else self.grid, st.xy)
        if len(m):
            d = np.hypot(m.positions_xy_m[:, 0] - st.x_m, m.positions_xy_m[:, 1] - st.y_m) - m.radii_m
            near = min(near, float(d.min()))
        return near

    def _sense(self):
        """``(Distances, ObstacleSnapshot)`` of the current step, the truth (measured once per step)."""
        if self._sensed is None or self._sensed[0] != self._k:
            xy = (self.state.x_m, self.state.y_m)
            dist = self.world.measure(xy)
            self._sensed = (self._k, dist, self.world.perceive(xy, dist))
        return self._sensed[1], self._sensed[2]

    def _perceive(self) -> Perceived:
        """What the robot knows at the current step (once per step): the truth, or its senses'."""
        k = self._k
        if self._perceived is not None and self._perceived[0] == k:
            return self._perceived[1]
        if self.sensing is None:
            _, snap = self._sense()
            view = None if self._truth_marks is None else self._truth_marks.view(self.state.xy)
            p = Perceived(self.state, snap, view)
        else:
            p = self.sensing.perceive(k, k * self.dt_s, self.state, self.world)
            assert self._perception is not None
            self._perception.record(k, p, self.world)
        self._perceived = (k, p)
        return p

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
        k, state = self._k, self.state
        dist, _ = self._sense()
        clearance = self.world.clearance_m(state.xy, dist)
        p = self._perceive()
        dec = self.decide() if command is None else self._external(command, p.decide_state)
        self._pending = None
        seen = self._observed
        gd = (seen[1].goal_distance_m if seen is not None and seen[0] == k and self.sensing is None
              else self._goal_distance(state.xy))
        self._record.record(k, state, dec, clearance, gd)
        cmd = dec.command
        if self.sensing is None:
            self.state = robot_step(state, cmd.v_mps, cmd.omega_radps, self.dt_s)
        else:
            self.state = self.sensing.actuate(state, cmd.v_mps, cmd.omega_radps, self.dt_s)
        if dec.blocked is not None:
            self._blocked = dec.blocked
        self.obstacles.advance(self.dt_s)
        self._last_cmd = cmd
        self._k = k = k + 1
        self._record.moved(k, self.state.xy, self.obstacles.positions_xy_m)
        if self._progress is not None:
            self._progress(k * self.dt_s, self.scenario.time_limit_s)
        self._check_end(k)
        return dec

    def _check_end(self, k: int) -> None:
        """End the episode after step ``k - 1`` on a collision, the goal, or the time limit."""
        kind, hit = self.world.collision_kind(self.state.xy)
        gd = math.hypot(self.state.x_m - self.goal_xy[0], self.state.y_m - self.goal_xy[1])
        tol = self.scenario.goal_tolerance_m
        if hit:
            unseen = self.sensing is not None and not self._was_seen(kind)
            self._outcome, self._collision_kind = "collision", "unseen" if unseen else kind
            self._reason = f"{hit} at t = {k * self.dt_s:.1f} s" + (
                " (not in the robot's perception the step before)" if unseen else "")
        elif gd <= tol:
            self._outcome = "reached"
            self._reason = f"goal reached within {tol:g} m at t = {k * self.dt_s:.1f} s"
        elif self._blocked is not None:
            x, y, since = self._blocked
            self._outcome = "blocked"
            self._reason = (f"the route is blocked near ({x:.2f}, {y:.2f}) m since t = {since:.1f} s and no "
                            f"other route is known (t = {k * self.dt_s:.1f} s)")
        elif k >= self._max_steps:
            self._outcome, self._reason = "timeout", f"time limit {self.scenario.time_limit_s:g} s reached"

    def _was_seen(self, kind: str) -> bool:
        """Whether what the robot (now in collision) hit was in its perception of the step before:
        a wall on the map or in its local map's marks; a mover it had a track of."""
        p = self._perceived[1] if self._perceived is not None else None
        x, y = self.state.x_m, self.state.y_m
        if kind == "mover":
            md = self.world.moving_distances_m((x, y))
            j = int(np.argmin(md))
            c, r = self.obstacles.positions_xy_m[j], float(self.obstacles.radii_m[j])
            m = p.movers if p is not None else None
            if m is None or not len(m):
                return False
            return bool((np.hypot(m.positions_xy_m[:, 0] - c[0], m.positions_xy_m[:, 1] - c[1])
                         <= r + m.radii_m + 0.3).any())
        known = self.grid.occupied if p is None or p.view is None else p.view.occupied
        touched = touched_cells(self.world.grid, (x, y), self.robot.radius_m)
        return bool(known[touched[:, 0], touched[:, 1]].any()) if len(touched) else True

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
        assert nav is not None  # running: there is a route
        if self._pending is not None and self._pending[0] == self._k:
            # decide() ran this step: the waypoint is selected already
            idx, switched, rho = nav.index, self._pending[1].switched, self._pending[1].density
        else:
            idx, switched, rho = nav.select_waypoint(state)
        cmd = Command(min(max(v, v_lo), v_hi), min(max(w, w_lo), w_hi))
        wp = nav.waypoints[idx]
        return Decision(cmd, NO_WEIGHTS, idx, switched, rho, "external", (float(wp[0]), float(wp[1])))

    def _goal_distance(self, xy) -> float:
        from homenav.local.guide import bilinear_at

        return bilinear_at(self.grid, self._distance_field, float(xy[0]), float(xy[1]))

    # ------------------------------------------------------------------ result
    def result(self) -> EpisodeResult:
        """The :class:`EpisodeResult` so far (the whole episode once :attr:`done`)."""
        if not self._started:
            raise EpisodeEndedError("call reset() before result()")
        s, n, rec = self.scenario, self._k, self._record
        radii = self.obstacles.radii_m.copy()
        if self._outcome == "no-path":
            gap = float(np.hypot(*(self.goal_xy - self.start_xy)))
            metrics = episode_metrics(s, self.seed, self.plan, "no-path", self._reason, 0, [self._clear0],
                                      [0.0], 0.0, 0.0, 0, 0, gap, 0)
            return EpisodeResult(s, self.seed, metrics, empty_log(), rec.trajectory[:1].copy(),
                                 rec.movers[:1].copy(), radii, self.state, self.path_xy, self.jump_xy,
                                 self.waypoints_xy, self.plan, np.full(1, np.inf), rec.samples)
        steplog = rec.log(n)
        traj = rec.trajectory[: n + 1].copy()
        clear = np.append(steplog.clearance_m, self.world.clearance_m(self.state.xy))
        track = point_polyline_distance(traj, self.path_xy)
        gd = float(math.hypot(self.state.x_m - self.goal_xy[0], self.state.y_m - self.goal_xy[1]))
        nav = self.navigator
        assert nav is not None
        metrics = episode_metrics(s, self.seed, self.plan, self._outcome or "running", self._reason,
                                  rec.switches, clear, track, rec.travelled_m, n * self.dt_s, n,
                                  rec.fallback_steps, gd, len(self.waypoints_xy), rec.recovery_steps,
                                  self._collision_kind, nav.replans, nav.recoveries)
        gdist = np.append(steplog.goal_distance_m, self._goal_distance(self.state.xy))
        perception = None
        if self.sensing is not None and self._perception is not None:
            self._perception.final(n, self.sensing.estimate_pose(), self.sensing.pose_std_m)
            perception = self._perception.log(n, self.dt_s)
        return EpisodeResult(s, self.seed, metrics, steplog, traj, rec.movers[: n + 1].copy(), radii,
                             self.state, self.path_xy, self.jump_xy, self.waypoints_xy, self.plan, gdist,
                             rec.samples, perception)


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
