"""The robot's navigation stack in an episode: global route, waypoints, DWA, weights, overrides.

One :meth:`Navigator.decide` per control step, in this order (each quantity computed once):

1. the local obstacle density at the robot's cell, and the waypoint strategy's choice of waypoint
   (coordination layer);
2. the movers' prediction over the DWA's horizon (:mod:`homenav.local.prediction`);
3. a running recovery behaviour, if any, gives the command (and nothing below runs);
4. the DWA rolls out and judges its samples toward the waypoint (local layer: one
   :class:`~homenav.local.context.StepContext`); the weight policy gives (alpha, beta, gamma); the
   DWA's selectors choose;
5. the rotation shim may replace that by a turn in place toward the path;
6. the progress checker may declare a stall and start the next recovery behaviour (a replan is
   :meth:`Navigator.replan`: a new route from where the robot is, optionally round blocked places).

What runs is set by :class:`homenav.sim.navigator_config.NavigatorConfig` and the DWA's pipeline;
the ``paper`` configuration has steps 3, 5 and 6 off and the DWA with the paper's critics only,
which is the paper's method exactly. The pieces are built by :func:`homenav.sim.stack.build_stack`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from homenav.coordination import WaypointContext
from homenav.errors import QueryError
from homenav.local.context import StepContext
from homenav.local.evaluation import DWAEvaluation
from homenav.local.guide import Guide, PathTracker
from homenav.local.policies.base import policy_context
from homenav.local.progress import ProgressChecker
from homenav.local.recovery import BackUp, Spin, Wait
from homenav.local.robot import RobotState, wrap_angle
from homenav.local.types import Command, ObstacleSnapshot, Weights
from homenav.maps.grid import GridMap
from homenav.sim.route import Route, with_segments_blocked

if TYPE_CHECKING:
    from homenav.sim.stack import NavigationStack

#: what produced a step's command (the ``mode`` column of the step log)
MODES = ("dwa", "rotate", "spin", "backup", "wait", "external")


@dataclass
class Decision:
    """What the navigator decided in one step."""

    command: Command
    weights: Weights
    waypoint_index: int
    switched: bool
    density: float
    mode: str = "dwa"
    waypoint_xy_m: tuple[float, float] = (math.nan, math.nan)
    evaluation: DWAEvaluation | None = None
    goal_distance: float = math.nan
    replanned: bool = False
    behaviour_started: str = ""
    extra: dict = field(default_factory=dict)
    #: the route is blocked by what the sensors saw and no other exists: ``(x, y, since_s)``
    blocked: tuple[float, float, float] | None = None


#: the weights logged for a step whose command no weight policy chose
NO_WEIGHTS = Weights(1 / 3, 1 / 3, 1 - 2 / 3)
#: how far ahead along the route the sensors' marks are watched for (m)
ROUTE_WATCH_M = 3.0
#: a mark this close to the route (a fraction of the robot radius) blocks it
ROUTE_BLOCK_FRACTION = 0.5
#: with no route round what the sensors saw for this long, the episode ends ``blocked`` (s)
BLOCKED_AFTER_S = 10.0
#: a mover whose surface is this close to the robot's centre stretches the stall check's window
MOVER_NEAR_M = 1.5
#: ... by this factor
MOVER_WAIT_SCALE = 3.0


class Navigator:
    """The navigation stack of one episode (module docstring). Stateful: waypoint index, recovery,
    the route and its navigation function.

    Parameters
    ----------
    stack : homenav.sim.stack.NavigationStack
        The pieces (planner and router, strategy, policy, DWA, predictor, shim, recovery, costmap).
    route : homenav.sim.route.Route
        The first route (found).
    distance_field : numpy.ndarray
        The plain cost-to-go over the route's grid (the navigation function when the configuration
        weighs no costmap into it).
    """

    def __init__(self, stack: NavigationStack, route: Route, distance_field: np.ndarray):
        self.stack = stack
        self.grid = stack.grid
        self.robot = stack.robot
        self.config = stack.navigator_config
        self.dwa = stack.dwa
        self._times = stack.dwa.prediction_times()
        rc = self.config.recovery
        self.progress = ProgressChecker(rc.progress_m, rc.window_s) if rc is not None else None
        self.goal_xy = (float(stack.router.goal_xy[0]), float(stack.router.goal_xy[1]))
        self._goal_cell = tuple(int(v) for v in route.plan.path[-1])
        self.guide: Guide | None = None
        self.tracker: PathTracker | None = None
        self.goal_field: np.ndarray | None = None
        if self.config.needs_goal_distance:
            self.goal_field = distance_field if self.config.costmap_penalty == 0 else self._field_of(route)
        self._behaviour: Spin | BackUp | Wait | None = None
        self._behaviour_name = ""
        #: the grid the navigation function was built on (a replan on another rebuilds it)
        self._field_grid: GridMap = self.grid
        self._view: GridMap | None = None
        self._marks_seen: int = -1
        self._blocked: tuple[float, float, float] | None = None
        self._next_recovery = 0
        self._last_weights: Weights | None = None
        self.replans = 0
        self.recoveries = 0
        self.set_route(route)

    # ------------------------------------------------------------------ route
    def _field_of(self, route: Route) -> np.ndarray:
        """The navigation function over ``route``'s grid, weighted by that grid's costmap."""
        cfg = self.config
        if cfg.costmap_penalty == 0:
            return self.stack.router.goal_field(route, self._goal_cell)
        cm = (self.stack.costmap if route.grid is self.grid and self.stack.costmap is not None
              else cfg.costmap(route.grid, self.robot.radius_m))
        return self.stack.router.goal_field(route, self._goal_cell, cm.penalty(cfg.costmap_penalty))

    def set_route(self, route: Route) -> None:
        """Follow ``route``: waypoints from the strategy (index 0), guide and tracker rebuilt."""
        self.route = route
        wps = np.ascontiguousarray(self.stack.strategy.waypoints(route.path_xy_m, route.jump_points_xy_m),
                                   dtype=np.float64)
        wps[-1] = self.goal_xy
        self.waypoints = wps
        self.index = 0
        self.path_xy_m = route.path_xy_m
        if self.goal_field is not None:
            cm = self.stack.costmap if self.config.guide else None
            self.guide = Guide(self.grid, route.path_xy_m, self.goal_xy, self.goal_field, cm)
            self.tracker = self.guide.tracker

    def replan(self, state: RobotState, blocked: np.ndarray | None = None,
               half_width_m: float = 0.25) -> bool:
        """A new route from where the robot is; with ``blocked`` ``(k, 4)`` segments (movers' lanes,
        or a point as a zero-length segment) round everything within ``half_width_m`` of them,
        which the navigation function then avoids too. False (nothing changed) if there is none."""
        base = self.grid if self._view is None else self._view   # what the sensors saw counts too
        grid = base
        if blocked is not None and len(blocked):
            grid = with_segments_blocked(base, blocked, half_width_m, keep_xy=state.xy,
                                         keep_m=2 * self.robot.radius_m + self.grid.resolution_m)
        try:
            route = self.stack.router.plan(state.xy, grid)
        except QueryError:
            # the goal (or the start) lies in what is blocked -- a mover's lane reaching the goal,
            # a box the sensors saw on it: there is no route round it from here
            return False
        if not route.found:
            return False
        margin_changed = route.margin_m != self.route.margin_m
        # rebuilt whenever the route's grid is not the one the field was built on -- also a plain
        # replan after one round the movers' lanes, which would otherwise keep that round's field
        if (grid is not self._field_grid or margin_changed) and self.goal_field is not None:
            self.goal_field = self._field_of(route)
            self._field_grid = grid
        self.replans += 1
        self.set_route(route)
        return True

    # ---------------------------------------------------------------- decide
    def select_waypoint(self, state: RobotState) -> tuple[int, bool, float]:
        """The coordination step: the waypoint strategy selects the tracked waypoint (also for a step
        whose command comes from elsewhere, an external controller).

        Returns ``(index, switched, density)``: the new waypoint index, whether it changed, and the
        local obstacle density at the robot's cell.
        """
        rho = self.grid.density_at(state.xy, 5)
        if not len(self.waypoints):
            return self.index, False, rho
        ctx = WaypointContext(state.xy, state.v_mps, self.robot.v_max_mps, rho, self.index,
                              self.waypoints, self.grid)
        new_idx = int(self.stack.strategy.select(ctx))
        switched = new_idx != self.index
        self.index = new_idx
        return new_idx, switched, rho

    def decide(self, t_s: float, state: RobotState, snapshot: ObstacleSnapshot, last_command: Command,
               clearance_now_m: float, view: GridMap | None = None, pose_std_m: float = 0.0) -> Decision:
        """The command of the step at ``t_s`` (module docstring). ``view``: the map with what the
        sensors saw marked (None: the map is the world); ``pose_std_m``: the uncertainty of ``state``'s
        position (0: it is the truth)."""
        if view is not None:
            self._view = view
            self._watch_route(t_s, state, view)
        idx, switched, rho = self.select_waypoint(state)
        wp = (float(self.waypoints[idx, 0]), float(self.waypoints[idx, 1]))
        gd = math.nan if self.guide is None else self.guide.goal_distance_here(state.xy)
        prediction = self.stack.predictor.predict(snapshot, self._times, self.grid)
        if self._behaviour is not None:
            cmd = self._behaviour.command(state)
            if cmd is not None:
                return Decision(cmd, self._last_weights or NO_WEIGHTS, idx, switched, rho,
                                self._behaviour_name, wp, None, gd)
            self._behaviour = None
            if self.progress is not None:
                self.progress.reset(t_s, gd)
        # the robot's one projection on the route this step (the clearance critic and the shim read it)
        route_s = None if self.tracker is None else self.tracker.update(state.xy)
        ctx = StepContext(state, wp, self.grid if view is None else view, self.robot, snapshot, prediction,
                          self.guide, last_command, clearance_now_m, self.waypoints[-1],
                          self.stack.goal_tolerance_m, route_s, self._pose_margin(route_s, pose_std_m))
        ev = self.dwa.evaluate(ctx)
        w = self.stack.policy.weights(policy_context(ev, rho))
        self._last_weights = w
        cmd, mode = self.dwa.choose(ev, w), "dwa"
        shim = self.stack.shim
        if shim is not None and self.tracker is not None and route_s is not None:
            carrot = self.tracker.carrot_from(route_s, state.xy, self.config.carrot_m, self.grid,
                                              self.robot.radius_m)
            c = shim.command(ev, carrot, self.robot)
            if c is not None:
                cmd, mode = c, "rotate"
        dec = Decision(cmd, w, idx, switched, rho, mode, wp, ev, gd)
        self._check_progress(t_s, state, snapshot, prediction.lanes, dec)
        if self._blocked is not None and t_s - self._blocked[2] >= BLOCKED_AFTER_S:
            dec.blocked = self._blocked
        return dec

    def _pose_margin(self, route_s: float | None, pose_std_m: float) -> float:
        """The clearance the robot keeps for its pose uncertainty: ``pose_margin_sigmas`` standard
        deviations, but no more than the route's own room where it passes (a narrow door)."""
        if pose_std_m <= 0.0:
            return 0.0
        margin = self.stack.pose_margin_sigmas * pose_std_m
        if self.guide is not None and route_s is not None:
            room = self.guide.route_clearance_at(route_s, 0.5, 0.3) - self.robot.radius_m - 0.01
            margin = min(margin, max(room, 0.0))
        return margin

    def _watch_route(self, t_s: float, state: RobotState, view: GridMap) -> None:
        """What the sensors saw on the route ahead (a box, a closed door): replan round it; with no
        route round it, note since when (the episode ends ``blocked`` after :data:`BLOCKED_AFTER_S`)."""
        from homenav.maps.distance import marks_clearance

        marks = getattr(view, "marks_xy_m", None)
        if marks is None or not len(marks) or self.tracker is None:
            self._blocked = None
            return
        s0 = self.tracker.s_m
        step = 0.5 * self.grid.resolution_m
        ahead = np.array([self.tracker.point_at(s) for s in np.arange(s0, s0 + ROUTE_WATCH_M, step)])
        d = marks_clearance(ahead, marks, 0.5 * self.grid.resolution_m)
        if d.min() >= ROUTE_BLOCK_FRACTION * self.robot.radius_m:
            self._blocked = None
            return
        if len(marks) == self._marks_seen and self._blocked is not None:
            return  # nothing new seen since the last try: no new route either
        self._marks_seen = len(marks)
        if self.replan(state):
            self._blocked = None
            return
        if self._blocked is None:
            k = int(np.argmin(d))
            self._blocked = (float(ahead[k, 0]), float(ahead[k, 1]), float(t_s))

    def _check_progress(self, t_s: float, state: RobotState, snapshot: ObstacleSnapshot, lanes,
                        dec: Decision) -> None:
        """The stall check (waiting for a person to pass is no stall yet: a longer window while one is
        close, and then no spinning or backing up next to them -- a route round their lane, if any)."""
        if self.progress is None:
            return
        near = _mover_near(state, snapshot, MOVER_NEAR_M)
        if self.progress.update(t_s, dec.goal_distance, MOVER_WAIT_SCALE if near else 1.0):
            if near:
                self._around_movers(t_s, state, lanes, dec)
            else:
                self._start_recovery(t_s, state, snapshot, dec)

    def _around_movers(self, t_s: float, state: RobotState, lanes, dec: Decision) -> None:
        """Stalled beside movers: plan round the strips of their lanes (a person pacing in a doorway
        blocks it); with no such route, go on waiting."""
        assert self.progress is not None  # called by the stall check only
        self.progress.reset(t_s, dec.goal_distance)
        if lanes is None:
            return
        live = np.asarray(lanes, dtype=float).reshape(-1, 4)
        live = live[np.isfinite(live).all(axis=1)]
        if len(live) and self.replan(state, live):
            self.recoveries += 1
            dec.replanned = True
            dec.behaviour_started = "replan-around-movers"

    def _start_recovery(self, t_s: float, state: RobotState, snapshot: ObstacleSnapshot,
                        dec: Decision) -> None:
        rc = self.config.recovery
        # called by the stall check only: there is a progress checker, so a recovery config
        assert rc is not None and self.progress is not None
        name = rc.sequence[self._next_recovery % len(rc.sequence)]
        self._next_recovery += 1
        self.recoveries += 1
        dec.behaviour_started = name
        self.progress.reset(t_s, dec.goal_distance)
        if name in ("replan", "detour"):
            dec.replanned = self._replan_recovery(name, state)
            return
        if name == "spin":
            target = (self.tracker.carrot(state.xy, self.config.carrot_m, self.grid, self.robot.radius_m)
                      if self.tracker else self.waypoints[-1])
            err = wrap_angle(math.atan2(target[1] - state.y_m, target[0] - state.x_m) - state.theta_rad)
            b: Spin | BackUp | Wait = Spin(self.robot, math.copysign(rc.spin_rad, err if err != 0 else 1.0))
        elif name == "backup":
            if not self._rear_clear(state, snapshot, rc.backup_m):
                return
            b = BackUp(self.robot, rc.backup_m, rc.backup_speed_mps)
        else:
            b = Wait(self.robot, rc.wait_s)
        b.start(state)
        self._behaviour, self._behaviour_name = b, name

    def _replan_recovery(self, name: str, state: RobotState) -> bool:
        """``replan``: a new route from here; ``detour``: one round the stretch just ahead."""
        rc = self.config.recovery
        assert rc is not None
        if name == "replan":
            return self.replan(state)
        if self.tracker is None:
            return False
        ahead = self.tracker.point_at(self.tracker.update(state.xy) + rc.detour_ahead_m)
        spot = np.array([[ahead[0], ahead[1], ahead[0], ahead[1]]])
        return self.replan(state, spot, rc.detour_radius_m)

    def _rear_clear(self, state: RobotState, snapshot: ObstacleSnapshot, distance_m: float) -> bool:
        from homenav.maps.distance import segment_clearance_m

        back = (state.x_m - distance_m * math.cos(state.theta_rad),
                state.y_m - distance_m * math.sin(state.theta_rad))
        r = self.robot.radius_m
        if segment_clearance_m(self.grid, state.xy, back, cap_m=r + 0.05) < r + 0.02:
            return False
        for p, rad in zip(snapshot.positions_xy_m, snapshot.radii_m, strict=True):
            if math.hypot(p[0] - back[0], p[1] - back[1]) < rad + r + 0.5:
                return False
        return True

    def reset_behaviour(self) -> None:
        self._behaviour = None


def _mover_near(state: RobotState, snapshot: ObstacleSnapshot, within_m: float) -> bool:
    if len(snapshot) == 0:
        return False
    p = np.asarray(snapshot.positions_xy_m, dtype=float).reshape(-1, 2)
    d = np.hypot(p[:, 0] - state.x_m, p[:, 1] - state.y_m) - np.asarray(snapshot.radii_m, dtype=float)
    return bool((d < within_m).any())


__all__ = ["MODES", "NO_WEIGHTS", "Decision", "Navigator"]
