"""What an episode records: one log row per control step, the poses, the counters -- and the result.

:class:`StepRecorder` is the episode's memory: every :meth:`~StepRecorder.record` writes one row of
the :class:`StepLog` (the state at the step's start and what was decided in it) into arrays
preallocated for the whole time limit, and :meth:`~StepRecorder.moved` the poses after the step.
:meth:`StepRecorder.result` turns them into the :class:`EpisodeResult` with its
:class:`~homenav.sim.metrics.EpisodeMetrics` (SPEC section 7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from homenav.local.robot import RobotState, wrap_angle
from homenav.sim.metrics import EpisodeMetrics
from homenav.sim.navigator import MODES, Decision

if TYPE_CHECKING:
    from homenav.sim.scenario import Scenario
    from homenav.sim.sensing import PerceptionLog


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
        perception: with ``sensing: lidar``, what the robot perceived
            (:class:`homenav.sim.sensing.PerceptionLog`: pose estimates, scans, tracks, local-map
            marks); None with the truth.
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
    perception: PerceptionLog | None = None

    @property
    def outcome(self) -> str:
        return self.metrics.outcome


class StepRecorder:
    """The record of one episode (module docstring): ``max_steps`` rows, ``n_movers`` movers."""

    def __init__(self, max_steps: int, n_movers: int, start_xy, movers_xy, dt_s: float,
                 record_samples: bool = False):
        cap = max_steps + 1
        self.dt_s = dt_s
        self.rows = {c: np.zeros(cap) for c in StepLog.columns()}
        self.trajectory = np.zeros((cap + 1, 2))
        self.movers = np.zeros((cap + 1, n_movers, 2))
        self.trajectory[0] = start_xy
        self.movers[0] = movers_xy
        self.samples: list | None = [] if record_samples else None
        self.switches = self.fallback_steps = self.recovery_steps = 0
        self.travelled_m = 0.0

    def record(self, k: int, state: RobotState, dec: Decision, clearance_m: float,
               goal_distance_m: float) -> None:
        """Row ``k``: the state at the step's start and the decision applied in it."""
        row, cmd, w, wp = self.rows, dec.command, dec.weights, dec.waypoint_xy_m
        x, y = state.x_m, state.y_m
        row["t_s"][k] = k * self.dt_s
        row["x_m"][k], row["y_m"][k], row["theta_rad"][k] = x, y, state.theta_rad
        row["v_mps"][k], row["omega_radps"][k] = cmd.v_mps, cmd.omega_radps
        row["alpha"][k], row["beta"][k], row["gamma"][k] = w.alpha, w.beta, w.gamma
        row["waypoint_index"][k] = dec.waypoint_index
        row["waypoint_x_m"][k], row["waypoint_y_m"][k] = wp[0], wp[1]
        row["heading_error_rad"][k] = abs(wrap_angle(math.atan2(wp[1] - y, wp[0] - x) - state.theta_rad))
        row["density"][k] = dec.density
        row["clearance_m"][k] = clearance_m
        row["fallback"][k] = float(cmd.fallback)
        row["recovery"][k] = float(cmd.recovery)
        row["goal_distance_m"][k] = goal_distance_m
        row["mode"][k] = MODES.index(dec.mode)
        if self.samples is not None:
            self.samples.append(sample_record(dec))
        self.switches += bool(dec.switched)
        self.fallback_steps += bool(cmd.fallback)
        self.recovery_steps += bool(cmd.recovery)
        self.travelled_m += abs(cmd.v_mps) * self.dt_s

    def moved(self, k: int, robot_xy, movers_xy) -> None:
        """The poses after step ``k - 1`` (index ``k`` of the trajectories)."""
        self.trajectory[k] = robot_xy
        self.movers[k] = movers_xy

    def log(self, n: int) -> StepLog:
        """The first ``n`` rows as a :class:`StepLog`."""
        return StepLog(**{c: v[:n].astype(_INT_COLUMNS.get(c, np.float64)) for c, v in self.rows.items()})


def sample_record(dec: Decision):
    ev = dec.evaluation
    if ev is None or ev.rollouts is None:
        return None
    xy = np.ascontiguousarray(ev.rollouts.poses[..., :2], dtype=np.float32)
    match = np.nonzero((ev.v_mps == dec.command.v_mps) & (ev.omega_radps == dec.command.omega_radps))[0]
    return xy, int(match[0]) if len(match) else -1, ev.admissible.copy()


def episode_metrics(s, seed, plan, outcome, reason, switches, clear, track, travelled, t, n, fallback_steps,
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


def empty_log() -> StepLog:
    kw = {c: np.zeros(0) for c in StepLog.columns()}
    for c, t in _INT_COLUMNS.items():
        kw[c] = np.zeros(0, dtype=t)
    return StepLog(**kw)
