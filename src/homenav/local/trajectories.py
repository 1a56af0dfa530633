"""Rollouts and the geometry of trajectories: what the trajectory generators produce and the critics score.

Dynamic window ``V_d`` (SPEC section 4, :func:`dynamic_window`): ``v in [max(v_min, v_t - a_max
dt), min(v_max, v_t + a_max dt)]``, ``omega in [max(-w_max, w_t - alpha_max dt), min(w_max, w_t +
alpha_max dt)]``. The generators (:mod:`homenav.local.generators`) sample it and roll every
sample out; :class:`Rollouts` holds the result: per sample the command, the clearance minima, the
time of the first predicted collision, the end pose, the pose the heading is judged at, and (on
first access) every checked pose. Beside it: exact arc poses, ramp profiles, and two judgements of
a rollout's ending -- :func:`stop_at_goal` (it stops at the goal) and
:func:`braking_tail_clearance` (it can still brake to a stop clear of walls after the horizon).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError
from homenav.local.robot import RobotConfig, RobotState
from homenav.maps.grid import GridMap


def sample_axis(lo: float, hi: float, n: int) -> np.ndarray:
    """``n`` evenly spaced values from ``lo`` to ``hi`` (one, their middle, if the range is < 1e-12)."""
    if n == 1 or hi - lo <= 1e-12:
        return np.array([0.5 * (lo + hi)])
    return np.linspace(lo, hi, n)


def dynamic_window(robot: RobotConfig, state: RobotState) -> tuple[float, float, float, float]:
    """``(v_lo, v_hi, omega_lo, omega_hi)`` reachable within one control period from ``state``."""
    dt = robot.dt_s
    v_lo = max(robot.v_min_mps, state.v_mps - robot.accel_max_mps2 * dt)
    v_hi = min(robot.v_max_mps, state.v_mps + robot.accel_max_mps2 * dt)
    w_lo = max(-robot.omega_max_radps, state.omega_radps - robot.angular_accel_max_radps2 * dt)
    w_hi = min(robot.omega_max_radps, state.omega_radps + robot.angular_accel_max_radps2 * dt)
    # A state marginally beyond a limit (rounding in a simulator) still has a window.
    tol = 1e-9
    if v_lo > v_hi + tol or w_lo > w_hi + tol:
        raise InvalidParameterError(
            f"empty dynamic window: robot state v={state.v_mps!r} m/s, omega={state.omega_radps!r} rad/s "
            f"cannot reach v in [{robot.v_min_mps}, {robot.v_max_mps}], omega in "
            f"[{-robot.omega_max_radps}, {robot.omega_max_radps}] within one step"
        )
    return v_lo, max(v_lo, v_hi), w_lo, max(w_lo, w_hi)


def arc_poses(x0: float, y0: float, th0: float, v: np.ndarray, w: np.ndarray, dt: float,
              n_steps: int) -> np.ndarray:
    """``(n, n_steps, 3)`` exact poses at ``t = dt .. n_steps dt`` of constant-(v, omega) arcs (numpy)."""
    t = dt * np.arange(1, n_steps + 1)[None, :]
    v = np.asarray(v, dtype=float)[:, None]
    w = np.asarray(w, dtype=float)[:, None]
    th = th0 + w * t
    straight = np.abs(w) < 1e-9
    r = np.divide(v, w, out=np.zeros_like(v), where=~straight)
    s0, c0 = math.sin(th0), math.cos(th0)
    x = np.where(straight, x0 + v * t * c0, x0 + r * (np.sin(th) - s0))
    y = np.where(straight, y0 + v * t * s0, y0 - r * (np.cos(th) - c0))
    th = (th + math.pi) % (2 * math.pi) - math.pi
    return np.stack([x, y, th], axis=-1)


def profile_poses(x0, y0, th0, v_prof: np.ndarray, w_prof: np.ndarray, dt: float) -> np.ndarray:
    """``(n, k, 3)`` poses after each step of velocity profiles ``(n, k)``, exact arc per step, from
    one start pose (floats) or one per profile (``(n,)`` arrays)."""
    n, k = v_prof.shape
    out = np.empty((n, k, 3))
    # a start pose per profile, or one for all
    x = np.broadcast_to(np.asarray(x0, dtype=float), (n,)).copy()
    y = np.broadcast_to(np.asarray(y0, dtype=float), (n,)).copy()
    th = np.broadcast_to(np.asarray(th0, dtype=float), (n,)).copy()
    for j in range(k):
        v, w = v_prof[:, j], w_prof[:, j]
        straight = np.abs(w) < 1e-9
        th1 = th + w * dt
        r = np.divide(v, w, out=np.zeros_like(v), where=~straight)
        x = np.where(straight, x + v * dt * np.cos(th), x + r * (np.sin(th1) - np.sin(th)))
        y = np.where(straight, y + v * dt * np.sin(th), y - r * (np.cos(th1) - np.cos(th)))
        th = np.where(straight, th, th1)
        out[:, j, 0], out[:, j, 1] = x, y
        out[:, j, 2] = (th + math.pi) % (2 * math.pi) - math.pi
    return out


def ramp_profiles(v0: float, w0: float, v_target: np.ndarray, w_target: np.ndarray, accel: float,
                  ang_accel: float, dt: float, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """``(n, n_steps)`` velocities stepping from ``(v0, w0)`` toward each target by at most
    ``accel dt`` / ``ang_accel dt`` per step."""
    steps = np.arange(1, n_steps + 1)[None, :]
    dv = np.clip(v_target[:, None] - v0, -accel * dt * steps, accel * dt * steps)
    dw = np.clip(w_target[:, None] - w0, -ang_accel * dt * steps, ang_accel * dt * steps)
    return v0 + dv, w0 + dw


@dataclass(frozen=True, eq=False)
class Rollouts:
    """Every sample of one step, rolled out (arrays of length ``n``, v-major sample order).

    ``min_clearance_m``: robot surface to the nearest obstacle surface over the rollout's checks,
    capped at ``cap_m`` (<= 0: a collision); ``min_static_clearance_m`` / ``min_dynamic_clearance_m``
    the same to static squares / moving discs only; ``collision_time_s`` the time of the first check
    with clearance <= 0 (``inf``: none). Without kept trajectories the kernel stops a sample at its
    first collision, so its minima are those up to it. ``end_poses`` ``(n, 3)`` at the horizon;
    ``head_poses`` ``(n, 3)`` where the heading is judged (the last check before the rollout comes
    within ``arrival_radius_m`` of the waypoint, else the end).
    """

    state: RobotState
    waypoint_xy_m: tuple[float, float]
    window: tuple[float, float, float, float]
    v_mps: np.ndarray
    omega_radps: np.ndarray
    min_clearance_m: np.ndarray
    min_static_clearance_m: np.ndarray
    min_dynamic_clearance_m: np.ndarray
    collision_time_s: np.ndarray
    end_poses: np.ndarray
    head_poses: np.ndarray
    dt_s: float
    n_steps: int
    cap_m: float
    trajectories: np.ndarray | None = None
    #: the command each sample applies now (its first step); equal to ``v_mps`` / ``omega_radps``
    #: for constant-velocity rollouts, the first step toward the target for ``ramp`` ones
    command_v_mps: np.ndarray | None = None
    command_omega_radps: np.ndarray | None = None
    #: ``(n, n_steps)`` velocity profiles of ``ramp`` rollouts (None: constant)
    v_profile: np.ndarray | None = None
    omega_profile: np.ndarray | None = None
    #: ``(n, n_steps, 3)`` poses of rollouts cut where they reach the goal (:func:`stop_at_goal`);
    #: None: the rollouts as rolled
    stopped_poses: np.ndarray | None = None
    #: ``(n,)`` True for the rollouts :func:`stop_at_goal` judged as stopping at the goal
    stopped: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.v_mps)

    @property
    def horizon_s(self) -> float:
        return self.n_steps * self.dt_s

    @functools.cached_property
    def poses(self) -> np.ndarray:
        """``(n, n_steps, 3)`` pose at every check (the kept trajectories, or computed in closed form)."""
        if self.stopped_poses is not None:
            return self.stopped_poses
        if self.trajectories is not None:
            return self.trajectories
        st = self.state
        if self.v_profile is not None:
            assert self.omega_profile is not None  # the ramp profiles are set as a pair
            return profile_poses(st.x_m, st.y_m, st.theta_rad, self.v_profile, self.omega_profile, self.dt_s)
        return arc_poses(st.x_m, st.y_m, st.theta_rad, self.v_mps, self.omega_radps, self.dt_s, self.n_steps)


def stop_at_goal(ro: Rollouts, goal_xy_m: tuple[float, float], tolerance_m: float, grid: GridMap,
                 radius_m: float, decel_mps2: float) -> Rollouts:
    """``ro`` with every rollout that reaches the goal and could stop there judged as if the robot
    stopped: its poses held at the first check within ``tolerance_m`` of the goal, its clearance
    the minimum up to where braking from that check's speed at ``decel_mps2`` would end, and no
    collision if none happens before that point.

    Why: an episode ends when the robot comes within the goal tolerance, so what a rollout does
    after the robot has stopped never happens. Judged whole, every forward rollout toward a goal
    beside a wall runs on into the wall within the horizon, and a controller that weighs clearance
    turns on the spot a few centimetres short of the goal instead (docs/navigation.md). The robot
    must still be able to stop: the part of the rollout it needs to brake (``v^2 / 2a`` along the
    arc, the checks up to ``v / 2a`` later) stays checked, so the robot never reaches the goal at
    a speed that would carry it into the wall beyond. The clearance to moving discs is kept as
    rolled (over the rollout up to its first collision: never larger than up to the stop, so the
    cut only admits rollouts that are clear up to the stop).

    Cost: nothing unless the goal lies within the horizon's reach; then one closed-form pose array
    and one static-clearance query per check up to the stop of the rollouts that reach the goal.

    Examples
    --------
    >>> from homenav.maps import GridMap
    >>> from homenav.local.robot import RobotConfig, RobotState
    >>> occ = np.zeros((20, 20), dtype=bool); occ[:, 12:] = True          # a wall at x = 1.2 m
    >>> grid = GridMap(occ, 0.1)
    >>> from homenav.local.context import StepContext
    >>> from homenav.local.config import DWAConfig
    >>> from homenav.local.generators import make_generator
    >>> gen = make_generator("ramp", RobotConfig(), DWAConfig(v_samples=3, omega_samples=3))
    >>> st = RobotState(0.7, 1.0, 0.0, 0.2, 0.0)
    >>> ro = gen.roll(StepContext(st, (0.85, 1.0), grid))
    >>> cut = stop_at_goal(ro, (0.85, 1.0), 0.1, grid, 0.15, decel_mps2=0.5)
    >>> int(np.isfinite(ro.collision_time_s).sum()) > int(np.isfinite(cut.collision_time_s).sum())
    True
    """
    from homenav.maps.distance import static_clearance_many

    gx, gy = float(goal_xy_m[0]), float(goal_xy_m[1])
    st = ro.state
    speed = float(np.max(np.abs(ro.v_profile))) if ro.v_profile is not None else float(
        np.max(np.abs(ro.v_mps), initial=0.0))
    reach = max(speed, abs(st.v_mps)) * ro.horizon_s + tolerance_m
    if len(ro) == 0 or math.hypot(st.x_m - gx, st.y_m - gy) > reach:
        return ro
    poses = ro.poses
    n, steps = len(ro), ro.n_steps
    inside = np.hypot(poses[..., 0] - gx, poses[..., 1] - gy) <= tolerance_m
    first = np.argmax(inside, axis=1)
    v_at = np.abs(ro.v_profile[np.arange(n), first]) if ro.v_profile is not None else np.abs(ro.v_mps)
    last = np.minimum(first + np.ceil(v_at / (2.0 * decel_mps2) / ro.dt_s - 1e-9).astype(np.int64), steps - 1)
    cut = inside.any(axis=1) & (ro.collision_time_s > (last + 1) * ro.dt_s - 1e-12)
    if not cut.any():
        return ro
    ks = np.flatnonzero(cut)
    upto = np.arange(steps)[None, :] <= last[ks, None]                # checks up to the stop
    clear = static_clearance_many(grid, poses[ks][..., :2][upto]) - radius_m
    per = np.full(len(ks), np.inf)
    np.minimum.at(per, np.repeat(np.arange(len(ks)), upto.sum(axis=1)), clear)
    min_s = ro.min_static_clearance_m.copy()
    min_s[ks] = np.minimum(per, ro.cap_m)
    after = cut[:, None] & (np.arange(steps)[None, :] >= first[:, None])    # checks past the goal
    held = np.where(after[..., None], poses[np.arange(n), first][:, None, :], poses)
    t_hit = ro.collision_time_s.copy()
    t_hit[ks] = np.inf
    return dataclasses.replace(
        ro, min_static_clearance_m=min_s, min_clearance_m=np.minimum(min_s, ro.min_dynamic_clearance_m),
        collision_time_s=t_hit, end_poses=held[:, -1].copy(), stopped_poses=held, stopped=cut,
        trajectories=None if ro.trajectories is None else held)


def braking_tail_clearance(ro: Rollouts, grid: GridMap, radius_m: float, decel_mps2: float) -> np.ndarray:
    """``(n,)`` least static clearance (robot surface to wall) while each rollout, after its horizon,
    brakes to a stop at ``decel_mps2`` on the curvature it ends with, checked every ``dt``
    (``inf`` for a rollout that ends standing or, with :func:`stop_at_goal`, stops at the goal).

    Why: a rollout checked free over its horizon may end just short of a wall at speed. Its
    continuation one step later reaches one step further, and when every sample of the next
    window runs into the wall in its last step, the DWA has no admissible sample at all: the
    robot grazes the wall and the fallback drives it in (docs/navigation.md, "A wall collision").
    A rollout that can still stop where it ends leaves the next step at least that stop.

    Cost: one static-clearance query per rollout and braking step (at most ``v / (a dt)`` steps).

    Examples
    --------
    >>> from homenav.maps import GridMap
    >>> from homenav.local.robot import RobotConfig, RobotState
    >>> occ = np.zeros((40, 40), dtype=bool); occ[:, 30:] = True          # a wall at x = 3.0 m
    >>> grid = GridMap(occ, 0.1)
    >>> from homenav.local.context import StepContext
    >>> from homenav.local.config import DWAConfig
    >>> from homenav.local.generators import make_generator
    >>> gen = make_generator("constant", RobotConfig(), DWAConfig(v_samples=3, omega_samples=1))
    >>> st = RobotState(1.24, 2.0, 0.0, 0.8, 0.0)     # 2 s at 0.72, 0.76, 0.8 m/s straight at it
    >>> ro = gen.roll(StepContext(st, (2.5, 2.0), grid))
    >>> (ro.min_static_clearance_m > 0).tolist(), (braking_tail_clearance(ro, grid, 0.15, 0.8) > 0).tolist()
    ([True, True, True], [False, False, False])
    """
    n = len(ro)
    out = np.full(n, np.inf)
    if n == 0:
        return out
    if ro.v_profile is not None and ro.omega_profile is not None:
        v_end, w_end = ro.v_profile[:, -1], ro.omega_profile[:, -1]
    else:
        v_end, w_end = ro.v_mps, ro.omega_radps
    moving = np.abs(v_end) > 1e-9
    if ro.stopped is not None:
        moving &= ~ro.stopped
    ks = np.flatnonzero(moving)
    if not len(ks):
        return out
    dv = decel_mps2 * ro.dt_s
    m = int(math.ceil(float(np.max(np.abs(v_end[ks]))) / dv - 1e-9))
    j = np.arange(1, m + 1)[None, :]
    ve = v_end[ks, None]
    v_tail = np.sign(ve) * np.maximum(np.abs(ve) - dv * j, 0.0)
    # the same curvature while braking: omega falls with v
    w_tail = w_end[ks, None] * np.divide(v_tail, ve, out=np.zeros_like(v_tail), where=ve != 0)
    end = ro.end_poses[ks]
    tail = profile_poses(end[:, 0], end[:, 1], end[:, 2], v_tail, w_tail, ro.dt_s)
    from homenav.maps.distance import static_clearance_many

    clear = static_clearance_many(grid, tail[..., :2].reshape(-1, 2)).reshape(len(ks), m) - radius_m
    out[ks] = clear.min(axis=1)
    return out
