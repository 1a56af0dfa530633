"""The robot's navigation stack in an episode: global plan, waypoints, DWA, weights, overrides.

One :meth:`Navigator.decide` per control step, in this order (each quantity computed once):

1. the local obstacle density at the robot's cell;
2. the waypoint strategy picks the waypoint (coordination layer);
3. a running recovery behaviour, if any, gives the command (and nothing below runs);
4. the DWA rolls out and scores its window toward the waypoint (local layer); the weight policy
   gives (alpha, beta, gamma); the DWA chooses;
5. the rotation shim may replace that by a turn in place toward the path;
6. the progress checker may declare a stall and start the next recovery behaviour.

What runs is set by :class:`NavigatorConfig`; the ``paper`` configuration has steps 3, 5 and 6 off
and the DWA with the paper's critics only, which is the paper's method exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from homenav.coordination import WaypointContext
from homenav.errors import InvalidParameterError, check_non_negative, check_positive, unknown_name
from homenav.local.dwa import DWA, DWAEvaluation, density_at, policy_context
from homenav.local.guide import Guide, PathTracker
from homenav.local.recovery import BackUp, ProgressChecker, RecoveryConfig, Spin, Wait
from homenav.local.robot import RobotState, wrap_angle
from homenav.local.rotation import RotationShim
from homenav.local.types import Command, ObstacleSnapshot, Weights
from homenav.maps.grid import GridMap

PREDICTIONS = ("constant-velocity", "lane")
#: what produced a step's command (the ``mode`` column of the step log)
MODES = ("dwa", "rotate", "spin", "backup", "wait", "external")


@dataclass(frozen=True)
class NavigatorConfig:
    """The navigation stack beyond the paper's DWA (all off by default: the paper's method).

    Attributes
    ----------
    guide : bool
        Build the :class:`~homenav.local.guide.Guide` (global path, cost-to-go over the costmap,
        costmap) for the DWA's path critics and the progress checker.
    inflation_radius_m, cost_scaling_factor : float
        The costmap's graded inflation (:mod:`homenav.maps.costmap`; Nav2's defaults).
    costmap_penalty : float
        Weight of the costmap in the cost-to-go (0: plain distance).
    rotate_threshold_rad : float or None
        Turn in place toward the path when the bearing error to the carrot exceeds this
        (:mod:`homenav.local.rotation`); None: never.
    rotate_release_rad : float
        ... until the error is below this.
    carrot_m : float
        Distance along the path ahead of the robot of the rotation target.
    recovery : RecoveryConfig or None
        Stall detection and recovery behaviours (:mod:`homenav.local.recovery`); None: none.
    plan_margins_m : tuple of float
        Extra safety margins the global path is planned with first, largest first
        (:func:`homenav.sim.episode.plan_path`); empty: the plain planning grid (the paper's).
    refine_tube_m : float or None
        Follow the planned route by its least-cost course over the costmap within this distance of
        it (:func:`homenav.search.navfn.refine_in_tube`); None: the planner's path as it is.
    prediction : {"constant-velocity", "lane"}
        How the DWA predicts the movers: the paper's ``p + v t`` (the DWA's own setting), or the
        segment of its line each can reach, learned from its track (:mod:`homenav.local.prediction`).
    """

    guide: bool = False
    inflation_radius_m: float = 0.55
    cost_scaling_factor: float = 3.0
    costmap_penalty: float = 1.0
    rotate_threshold_rad: float | None = None
    rotate_release_rad: float = math.radians(20.0)
    carrot_m: float = 0.6
    recovery: RecoveryConfig | None = None
    plan_margins_m: tuple[float, ...] = ()
    refine_tube_m: float | None = None
    prediction: str = "constant-velocity"

    def refiner(self, robot_radius_m: float):
        """The path refinement of :func:`homenav.sim.episode.plan_path` (None when off)."""
        if self.refine_tube_m is None:
            return None
        from homenav.search.navfn import NavFnPlanner

        planner = NavFnPlanner(max(self.inflation_radius_m - robot_radius_m, 0.0), self.cost_scaling_factor,
                               self.costmap_penalty)
        return _Refine(planner, self.refine_tube_m)

    def __post_init__(self) -> None:
        if self.prediction not in PREDICTIONS:
            raise unknown_name("navigator prediction", self.prediction, PREDICTIONS)
        if self.refine_tube_m is not None:
            check_positive("navigator refine_tube_m", self.refine_tube_m)
        margins = tuple(check_non_negative("navigator plan margin", m) for m in self.plan_margins_m)
        object.__setattr__(self, "plan_margins_m", margins)
        if not isinstance(self.guide, bool):
            raise InvalidParameterError(f"navigator guide must be True or False, got {self.guide!r}")
        check_non_negative("navigator inflation_radius_m", self.inflation_radius_m)
        check_positive("navigator cost_scaling_factor", self.cost_scaling_factor)
        check_non_negative("navigator costmap_penalty", self.costmap_penalty)
        if self.rotate_threshold_rad is not None:
            check_positive("navigator rotate_threshold_rad", self.rotate_threshold_rad)
        check_positive("navigator rotate_release_rad", self.rotate_release_rad)
        check_positive("navigator carrot_m", self.carrot_m)
        if isinstance(self.recovery, dict):
            object.__setattr__(self, "recovery", RecoveryConfig(**self.recovery))
        elif self.recovery is True:
            object.__setattr__(self, "recovery", RecoveryConfig())
        elif self.recovery is False:
            object.__setattr__(self, "recovery", None)
        if self.recovery is not None and not isinstance(self.recovery, RecoveryConfig):
            raise InvalidParameterError(
                f"navigator recovery must be a mapping or true/false, got {self.recovery!r}")

    @property
    def needs_goal_distance(self) -> bool:
        return self.guide or self.recovery is not None


@dataclass(frozen=True)
class _Refine:
    planner: object
    tube_m: float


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


class Navigator:
    """The navigation stack of one episode (module docstring). Stateful: waypoint index, recovery."""

    def __init__(self, grid: GridMap, robot, strategy, policy, dwa: DWA, config: NavigatorConfig,
                 replan=None, goal_tolerance_m: float | None = None):
        self.grid = grid
        #: the episode's goal tolerance (for the DWA's ``goal_stop``; None: not known)
        self.goal_tolerance_m = goal_tolerance_m
        self.robot = robot
        self.strategy = strategy
        self.policy = policy
        self.dwa = dwa
        self.config = config
        self._replan = replan
        self.density = grid.density(5)
        self.shim = (RotationShim(config.rotate_threshold_rad, min(config.rotate_release_rad,
                                                                   config.rotate_threshold_rad))
                     if config.rotate_threshold_rad is not None else None)
        rc = config.recovery
        self.progress = ProgressChecker(rc.progress_m, rc.window_s) if rc is not None else None
        self.predictor = None
        if config.prediction == "lane":
            from homenav.local.prediction import LanePredictor

            self.predictor = LanePredictor()
            self._times = dwa.hold_times()
        self.guide: Guide | None = None
        self.goal_field: np.ndarray | None = None
        self.tracker: PathTracker | None = None
        self.waypoints = np.zeros((0, 2))
        self.index = 0
        self._behaviour: Spin | BackUp | Wait | None = None
        self._behaviour_name = ""
        self._next_recovery = 0
        self._last_weights: Weights | None = None
        self.replans = 0
        self.recoveries = 0

    # ------------------------------------------------------------------ plan
    def set_plan(self, path_xy_m: np.ndarray, jump_points_xy_m: np.ndarray, goal_xy_m) -> None:
        """A new global path: waypoints from the strategy, index 0, guide and tracker rebuilt."""
        wps = np.ascontiguousarray(self.strategy.waypoints(path_xy_m, jump_points_xy_m), dtype=float)
        wps[-1] = goal_xy_m
        self.waypoints = wps
        self.index = 0
        self.path_xy_m = path_xy_m
        if self.goal_field is not None:
            from homenav.maps.costmap import build_costmap

            cm = build_costmap(self.grid, self.robot.radius_m, max(self.config.inflation_radius_m,
                                                                   self.robot.radius_m),
                               self.config.cost_scaling_factor) if self.config.guide else None
            self.guide = Guide(self.grid, path_xy_m, (float(goal_xy_m[0]), float(goal_xy_m[1])),
                               self.goal_field, cm)
            self.tracker = PathTracker(path_xy_m)

    def set_goal_field(self, field_: np.ndarray) -> None:
        """The cost-to-go to the goal on the grid's cells (for the guide and the progress checker)."""
        self.goal_field = field_

    def select_waypoint(self, state: RobotState) -> tuple[int, bool, float]:
        """The coordination step alone, for a step whose command comes from elsewhere (an external
        controller): the waypoint strategy selects the tracked waypoint as :meth:`decide` does.

        Returns ``(index, switched, density)``: the new waypoint index, whether it changed, and the
        local obstacle density at the robot's cell.
        """
        rows, cols = self.grid.shape
        cell_r, cell_c = (int(v) for v in self.grid.world_to_cell((state.x_m, state.y_m)))
        rho = float(self.density[cell_r, cell_c]) if 0 <= cell_r < rows and 0 <= cell_c < cols else 1.0
        if not len(self.waypoints):
            return self.index, False, rho
        ctx = WaypointContext((state.x_m, state.y_m), state.v_mps, self.robot.v_max_mps, rho, self.index,
                              self.waypoints, self.grid)
        new_idx = int(self.strategy.select(ctx))
        switched = new_idx != self.index
        self.index = new_idx
        return new_idx, switched, rho

    # ---------------------------------------------------------------- decide
    def decide(self, t_s: float, state: RobotState, snapshot: ObstacleSnapshot, last_command: Command,
               clearance_now_m: float) -> Decision:
        x, y = state.x_m, state.y_m
        rows, cols = self.grid.shape
        cell_r, cell_c = (int(v) for v in self.grid.world_to_cell((x, y)))
        rho = float(self.density[cell_r, cell_c]) if 0 <= cell_r < rows and 0 <= cell_c < cols else 1.0
        ctx = WaypointContext((x, y), state.v_mps, self.robot.v_max_mps, rho, self.index, self.waypoints,
                              self.grid)
        new_idx = int(self.strategy.select(ctx))
        switched = new_idx != self.index
        self.index = new_idx
        wp = (float(self.waypoints[new_idx, 0]), float(self.waypoints[new_idx, 1]))
        gd = math.nan
        if self.guide is not None:
            gd = float(self.guide.goal_distance_at(np.array((x, y))))
        segments = lanes = None
        if self.predictor is not None:
            self.predictor.observe(snapshot)
            if len(snapshot):
                segments = self.predictor.segments(snapshot, self._times)
                lanes = self.predictor.lanes(snapshot, self.grid, snapshot.radii_m)

        if self._behaviour is not None:
            cmd = self._behaviour.command(state)
            if cmd is not None:
                return Decision(cmd, self._last_weights or _nan_weights(), new_idx, switched, rho,
                                self._behaviour_name, wp, None, gd)
            self._behaviour = None
            if self.progress is not None:
                self.progress.reset(t_s, gd)

        ev = self.dwa.evaluate(state, wp, self.grid, snapshot, guide=self.guide, last_command=last_command,
                               clearance_m=clearance_now_m, obstacle_segments=segments,
                               obstacle_lanes=lanes, goal_xy_m=self.waypoints[-1],
                               goal_tolerance_m=self.goal_tolerance_m)
        pctx = policy_context(ev, self.grid, last_command, density=rho, obstacles=snapshot,
                              robot_radius_m=self.robot.radius_m)
        w = self.policy.weights(pctx)
        self._last_weights = w
        cmd = self.dwa.choose(ev, w)
        mode = "dwa"
        if self.shim is not None and self.tracker is not None:
            carrot = self.tracker.carrot((x, y), self.config.carrot_m, self.grid, self.robot.radius_m)
            c = self.shim.command(ev, carrot, self.robot)
            if c is not None:
                cmd, mode = c, "rotate"
        dec = Decision(cmd, w, new_idx, switched, rho, mode, wp, ev, gd)
        if self.progress is not None:
            near = _mover_near(state, snapshot, MOVER_NEAR_M)
            # waiting for a person to pass is no stall yet: a longer window while one is close, and
            # then no spinning or backing up next to them -- a route round their lane, if any
            if self.progress.update(t_s, gd, MOVER_WAIT_SCALE if near else 1.0):
                if near:
                    self._around_movers(t_s, state, lanes, dec)
                else:
                    self._start_recovery(t_s, state, snapshot, dec)
        return dec

    def _around_movers(self, t_s: float, state: RobotState, lanes, dec: Decision) -> None:
        """Stalled beside movers: plan round the strips of their lanes (a person pacing in a doorway
        blocks it); with no such route, go on waiting."""
        assert self.progress is not None  # called by decide's stall check only
        self.progress.reset(t_s, dec.goal_distance)
        if lanes is None or self._replan is None:
            return
        live = np.asarray(lanes, dtype=float).reshape(-1, 4)
        live = live[np.isfinite(live).all(axis=1)]
        if len(live) and self._replan(state, live):
            self.replans += 1
            self.recoveries += 1
            dec.replanned = True
            dec.behaviour_started = "replan-around-movers"

    def _start_recovery(self, t_s: float, state: RobotState, snapshot: ObstacleSnapshot,
                        dec: Decision) -> None:
        rc = self.config.recovery
        # called by decide's stall check only: there is a progress checker, so a recovery config
        assert rc is not None and self.progress is not None
        name = rc.sequence[self._next_recovery % len(rc.sequence)]
        self._next_recovery += 1
        self.recoveries += 1
        dec.behaviour_started = name
        self.progress.reset(t_s, dec.goal_distance)
        if name == "replan":
            if self._replan is not None and self._replan(state):
                self.replans += 1
                dec.replanned = True
            return
        if name == "detour":
            if self._replan is not None and self.tracker is not None:
                ahead = self.tracker.point_at(self.tracker.update(state.xy) + rc.detour_ahead_m)
                spot = np.array([[ahead[0], ahead[1], ahead[0], ahead[1]]])
                if self._replan(state, spot, rc.detour_radius_m):
                    self.replans += 1
                    dec.replanned = True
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


#: a mover whose surface is this close to the robot's centre stretches the stall check's window
MOVER_NEAR_M = 1.5
#: ... by this factor
MOVER_WAIT_SCALE = 3.0


def _mover_near(state: RobotState, snapshot: ObstacleSnapshot, within_m: float) -> bool:
    if len(snapshot) == 0:
        return False
    p = np.asarray(snapshot.positions_xy_m, dtype=float).reshape(-1, 2)
    d = np.hypot(p[:, 0] - state.x_m, p[:, 1] - state.y_m) - np.asarray(snapshot.radii_m, dtype=float)
    return bool((d < within_m).any())


def _nan_weights() -> Weights:
    return Weights(1 / 3, 1 / 3, 1 - 2 / 3)


__all__ = ["MODES", "Decision", "Navigator", "NavigatorConfig", "density_at"]
