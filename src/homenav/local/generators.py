"""Trajectory generators: which (v, omega) samples a DWA step considers and how each is rolled out.

A generator is a small object chosen by name (:data:`GENERATORS`) with one job per step:
``roll(ctx) -> Rollouts``. Two are built in:

* ``constant`` -- SPEC section 4's dynamic window: the velocities reachable within one control
  period, sampled on a ``v_samples x omega_samples`` grid (both ends included; an axis narrower
  than 1e-12 is sampled once), each rolled out at constant (v, omega) on exact arcs;
* ``ramp`` -- Trajectory Rollout (Gerkey & Konolige 2008; ROS base_local_planner with
  ``use_dwa: false``): the samples are *target* velocities anywhere the robot can reach within the
  horizon, and each rollout accelerates toward its target at the robot's limits, step by step. A
  robot standing still then also considers driving off at speed, not just the 0.08 m/s one period
  allows -- what it needs to cross a person's lane in one go. A sample's command is its rollout's
  first step (always inside the one-period window).

Options of both:

* ``arrival_radius_m`` -- the rollouts also record the pose at their last check before they first
  come within this radius of the waypoint (``Rollouts.head_poses``), where the heading critic
  judges them (0: at the end, SPEC's literal reading; :mod:`homenav.local.critics.heading`);
* ``stop_at_goal`` -- a rollout that reaches the episode's goal and can brake to a stop there is
  judged as if the robot stopped (:func:`homenav.local.trajectories.stop_at_goal`): the episode
  ends there, so what the rollout does after never happens.

The rollouts are checked every ``rollout_dt_s`` (default: the robot's control period) against
the static map and the movers as the step's :class:`~homenav.local.context.MoverPrediction` has
them, in one compiled call (:mod:`homenav.local.dwa_kernels`). Cost: O(samples x steps x (static
candidates + movers)), at most :data:`homenav.limits.MAX_ROLLOUT_CHECKS_PER_STEP` checks a step and
:data:`~homenav.limits.MAX_ROLLOUT_CHECKS_PER_S` per simulated second
(:func:`homenav.limits.check_rollout_work`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Protocol

import numpy as np

from homenav.errors import InvalidParameterError
from homenav.limits import check_rollout_work, check_value
from homenav.local.dwa_kernels import rollout_kernel, rollout_reference
from homenav.local.robot import RobotConfig, RobotState
from homenav.local.trajectories import Rollouts, dynamic_window, ramp_profiles, sample_axis, stop_at_goal
from homenav.maps.distance import clearance_index
from homenav.maps.grid import MarkedGrid
from homenav.registry import Registry

if TYPE_CHECKING:
    from homenav.local.config import DWAConfig
    from homenav.local.context import StepContext

_EMPTY_TRAJ = np.zeros((0, 0, 3))
_NO_MARKS = np.zeros((0, 2))
_NO_SEGMENTS = np.zeros((0, 0, 4))
_NO_PROFILE = np.zeros((0, 0))


def _marks_of(grid) -> tuple[np.ndarray, float]:
    """The extra occupied squares a :class:`~homenav.maps.grid.MarkedGrid` has (none for a plain map)."""
    if isinstance(grid, MarkedGrid) and len(grid.marks):
        return grid.marks_xy_m, 0.5 * grid.resolution_m
    return _NO_MARKS, 0.0


class TrajectoryGenerator(Protocol):
    """A trajectory generator (module docstring)."""

    name: str
    dt_s: float
    n_steps: int

    def window(self, state: RobotState) -> tuple[float, float, float, float]:
        """The sampled velocity range ``(v_lo, v_hi, omega_lo, omega_hi)``."""
        ...

    def samples(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """The samples as flat ``(v, omega)`` arrays, v-major (v outer, omega inner)."""
        ...

    def roll(self, ctx: StepContext, *, reference: bool = False) -> Rollouts:
        """Every sample of the step, rolled out and checked."""
        ...


GENERATORS: Registry[TrajectoryGenerator] = Registry("trajectory generator")


class ConstantVelocityGenerator:
    """SPEC's dynamic window, constant (v, omega) per rollout (module docstring).

    Parameters
    ----------
    robot : RobotConfig
    config : homenav.local.config.DWAConfig
        Samples, horizon, check period, clearance cap (the sensing range), kept trajectories.
    arrival_radius_m : float
        Record each rollout's pose before it reaches the waypoint (0: none).
    stop_at_goal : bool
        Judge rollouts that reach the goal as stopping there.
    """

    name = "constant"

    def __init__(self, robot: RobotConfig, config: DWAConfig, arrival_radius_m: float = 0.0,
                 stop_at_goal: bool = False):
        self.robot = robot
        self.config = config
        self.dt_s = config.rollout_dt_s or robot.dt_s
        self.n_steps = max(1, int(math.ceil(config.horizon_s / self.dt_s - 1e-9)))
        check_rollout_work(config.v_samples, config.omega_samples, self.n_steps, robot.dt_s)
        self.arrival_radius_m = check_value("dwa.generator.arrival_radius_m", arrival_radius_m)
        if not isinstance(stop_at_goal, bool):
            raise InvalidParameterError(f"{self.name} generator stop_at_goal must be true or false, "
                                        f"got {stop_at_goal!r}")
        self.stop_at_goal = stop_at_goal

    @property
    def horizon_s(self) -> float:
        return self.n_steps * self.dt_s

    def window(self, state: RobotState) -> tuple[float, float, float, float]:
        """One control period's dynamic window."""
        return dynamic_window(self.robot, state)

    def check_times(self) -> np.ndarray:
        """The instants ``dt .. n_steps dt`` every rollout is checked at."""
        return self.dt_s * np.arange(1, self.n_steps + 1)

    def samples(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        v_lo, v_hi, w_lo, w_hi = self.window(state)
        vs = sample_axis(v_lo, v_hi, self.config.v_samples)
        ws = sample_axis(w_lo, w_hi, self.config.omega_samples)
        return np.repeat(vs, len(ws)), np.tile(ws, len(vs))

    def profiles(self, state: RobotState, v: np.ndarray, w: np.ndarray):
        """The per-step velocity profiles ``(n, n_steps)`` of the samples (None: constant)."""
        return None, None

    def roll(self, ctx: StepContext, *, reference: bool = False) -> Rollouts:
        """Roll out every sample from ``ctx.state`` (``reference``: the plain-Python kernel)."""
        state, cfg, rb = ctx.state, self.config, self.robot
        pos, vel, rad = ctx.movers
        segments = ctx.segments
        seg = _NO_SEGMENTS if segments is None else np.ascontiguousarray(segments[:, : self.n_steps])
        if segments is not None and segments.shape[1] < self.n_steps:
            raise InvalidParameterError(
                f"predicted segments cover {segments.shape[1]} checks, the rollouts {self.n_steps}")
        wx, wy = ctx.waypoint_xy_m
        predict = ctx.prediction.model != "frozen"
        v, w = self.samples(state)
        vp, wp = self.profiles(state, v, w)
        cap = cfg.sensing_range_m
        keep = cfg.keep_trajectories
        if reference or not cfg.use_numba:
            min_clear, min_s, min_d, t_hit, end, head, traj = rollout_reference(
                state.x_m, state.y_m, state.theta_rad, v, w, self.dt_s, self.n_steps, rb.radius_m, cap,
                ctx.grid, pos, vel, rad, predict, wx, wy, self.arrival_radius_m,
                None if segments is None else seg, vp, wp)
            traj = traj if keep else None
        else:
            ix = clearance_index(ctx.grid)
            buf = np.empty((len(v), self.n_steps, 3)) if keep else _EMPTY_TRAJ
            min_clear, min_s, min_d, t_hit, end, head = rollout_kernel(
                state.x_m, state.y_m, state.theta_rad, v, w, self.dt_s, self.n_steps, rb.radius_m, cap,
                ix.padded_occ, ix.offsets, ix.cand_centres, ix.affine, ix.resolution_m, pos, vel, rad,
                predict, buf, wx, wy, self.arrival_radius_m, seg,
                _NO_PROFILE if vp is None else vp, _NO_PROFILE if wp is None else wp,
                *_marks_of(ctx.grid))
            traj = buf if keep else None
        cv, cw = (v, w) if vp is None or wp is None else (vp[:, 0].copy(), wp[:, 0].copy())
        ro = Rollouts(state, (wx, wy), self.window(state), v, w, min_clear, min_s, min_d, t_hit, end, head,
                      self.dt_s, self.n_steps, cap, traj, cv, cw, vp, wp)
        if self.stop_at_goal and ctx.goal_xy_m is not None and ctx.goal_tolerance_m is not None:
            ro = stop_at_goal(ro, ctx.goal_xy_m, float(ctx.goal_tolerance_m), ctx.grid, rb.radius_m,
                              rb.accel_max_mps2)
        return ro


class RampGenerator(ConstantVelocityGenerator):
    """Trajectory Rollout: target velocities reachable within the horizon, each rollout ramping
    toward its target at the acceleration limits (module docstring)."""

    name = "ramp"

    def window(self, state: RobotState) -> tuple[float, float, float, float]:
        """What the robot can reach within the horizon."""
        rb, T = self.robot, self.n_steps * self.dt_s
        v_lo = max(rb.v_min_mps, min(state.v_mps, rb.v_max_mps) - rb.accel_max_mps2 * T)
        v_hi = min(rb.v_max_mps, max(state.v_mps, rb.v_min_mps) + rb.accel_max_mps2 * T)
        w_lo = max(-rb.omega_max_radps,
                   min(state.omega_radps, rb.omega_max_radps) - rb.angular_accel_max_radps2 * T)
        w_hi = min(rb.omega_max_radps, max(state.omega_radps, -rb.omega_max_radps)
                   + rb.angular_accel_max_radps2 * T)
        return v_lo, max(v_lo, v_hi), w_lo, max(w_lo, w_hi)

    def profiles(self, state: RobotState, v: np.ndarray, w: np.ndarray):
        rb = self.robot
        vp, wp = ramp_profiles(state.v_mps, state.omega_radps, v, w, rb.accel_max_mps2,
                               rb.angular_accel_max_radps2, rb.dt_s, self.n_steps)
        return np.ascontiguousarray(vp), np.ascontiguousarray(wp)


GENERATORS.register_class(ConstantVelocityGenerator)
GENERATORS.register_class(RampGenerator)
#: the trajectory generators by name
GENERATOR_NAMES = GENERATORS.names


def make_generator(name: str, robot: RobotConfig, config: DWAConfig, **params) -> TrajectoryGenerator:
    """The trajectory generator ``name`` (one of :data:`GENERATOR_NAMES`) for ``robot`` and ``config``.

    Parameters
    ----------
    name : str
    robot : RobotConfig
    config : homenav.local.config.DWAConfig
    **params
        The generator's own options (``arrival_radius_m``, ``stop_at_goal``).

    Raises
    ------
    homenav.errors.InvalidParameterError
        An unknown name or parameter, or a bad value.

    Examples
    --------
    >>> from homenav.local.config import DWAConfig
    >>> gen = make_generator("ramp", RobotConfig(), DWAConfig(v_samples=3, omega_samples=1))
    >>> gen.n_steps, [round(float(v), 2) for v in gen.samples(RobotState(0, 0, 0))[0]]
    (20, [0.0, 0.4, 0.8])
    """
    for reserved in ("robot", "config"):
        if reserved in params:
            raise InvalidParameterError(f"trajectory generator '{name}' has no parameter '{reserved}'")
    return GENERATORS.make(name, robot=robot, config=config, **params)
