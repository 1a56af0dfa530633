"""Stall detection and recovery behaviours (Nav2's progress checker and behavior server, in small).

:class:`homenav.local.progress.ProgressChecker` declares the robot *stalled* (no progress along
the map within a window); the navigator then runs the next behaviour of the recovery sequence
configured here and gives the local planner a new window afterwards; once the robot makes
progress again the sequence starts over.

Behaviours (each a small object: ``start(state)``, then ``command(state, dt)`` every step until it
returns None):

* ``replan`` -- no motion: the navigator plans a new global path from where the robot is;
* :class:`Spin` -- brake, then turn in place by ``angle_rad`` toward the path ahead (turning in
  place cannot hit a wall);
* :class:`BackUp` -- drive straight back ``distance_m`` at ``speed_mps`` if the swept strip behind
  is clear of walls and movers (a differential drive can reverse; the DWA never does, because the
  paper's window has ``v_min = 0``), then brake to a stop;
* :class:`Wait` -- stand still for ``duration_s`` (a person in a doorway may walk on);
* ``detour`` -- no motion: the navigator plans a new global path that avoids the stretch of the
  current one just ahead of the robot (a gap it could not thread), if another route exists.

Every command respects the robot's acceleration limits.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError, shorten, unknown_name
from homenav.limits import MAX_RECOVERY_BEHAVIOURS, check_value
from homenav.local.robot import RobotConfig, RobotState, wrap_angle
from homenav.local.types import Command

BEHAVIOURS = ("replan", "spin", "backup", "wait", "detour")


@dataclass(frozen=True)
class RecoveryConfig:
    """Progress check and recovery sequence (module docstring)."""

    progress_m: float = 0.25
    window_s: float = 5.0
    sequence: tuple[str, ...] = ("replan", "spin", "backup", "detour", "wait")
    spin_rad: float = math.pi / 2
    backup_m: float = 0.25
    backup_speed_mps: float = 0.1
    wait_s: float = 2.0
    #: a detour avoids the disc of this radius centred this far along the path ahead of the robot
    detour_radius_m: float = 0.3
    detour_ahead_m: float = 0.4

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # ranges: homenav.limits
            if f.name != "sequence":
                check_value(f"navigator.recovery.{f.name}", getattr(self, f.name))
        seq = (self.sequence,) if isinstance(self.sequence, str) else self.sequence
        if not isinstance(seq, list | tuple):
            raise InvalidParameterError(f"recovery sequence must be a list of behaviours, got {shorten(seq)}")
        seq = tuple(seq)
        if not seq:
            raise InvalidParameterError("recovery sequence must name at least one behaviour")
        if len(seq) > MAX_RECOVERY_BEHAVIOURS:
            raise InvalidParameterError(f"recovery sequence must name at most {MAX_RECOVERY_BEHAVIOURS} "
                                        f"behaviours, got {len(seq)}")
        for b in seq:
            if b not in BEHAVIOURS:
                raise unknown_name("recovery behaviour", b, BEHAVIOURS)
        object.__setattr__(self, "sequence", seq)


def _toward(current: float, target: float, step: float) -> float:
    """``current`` moved toward ``target`` by at most ``step``."""
    if target > current:
        return min(target, current + step)
    return max(target, current - step)


def _braked(v: float, robot: RobotConfig) -> float:
    return _toward(v, 0.0, robot.accel_max_mps2 * robot.dt_s)


class Spin:
    """Turn in place by ``angle_rad`` (sign: the direction to turn), braking first."""

    name = "spin"

    def __init__(self, robot: RobotConfig, angle_rad: float):
        self.robot = robot
        self.angle_rad = angle_rad
        self._turned = 0.0

    def start(self, state: RobotState) -> None:
        self._turned = 0.0
        self._last_theta = state.theta_rad

    def command(self, state: RobotState) -> Command | None:
        rb = self.robot
        self._turned += wrap_angle(state.theta_rad - self._last_theta)
        self._last_theta = state.theta_rad
        left = self.angle_rad - self._turned
        dw = rb.angular_accel_max_radps2 * rb.dt_s
        if abs(left) < 0.02 and abs(state.omega_radps) <= dw:
            return None
        v = _braked(state.v_mps, rb)
        # turn at full rate, slowing so as to stop on the angle
        w_want = math.copysign(min(rb.omega_max_radps, math.sqrt(2.0 * rb.angular_accel_max_radps2
                                                                 * abs(left))), left)
        return Command(v, _toward(state.omega_radps, w_want, dw), False, True)


class BackUp:
    """Reverse ``distance_m`` at ``speed_mps``, then brake; ``clear`` says whether the strip behind
    is free (checked once, at the start, by the navigator)."""

    name = "backup"

    def __init__(self, robot: RobotConfig, distance_m: float, speed_mps: float):
        self.robot = robot
        self.distance_m = distance_m
        self.speed_mps = speed_mps

    def start(self, state: RobotState) -> None:
        self._start = np.array(state.xy)
        self._braking = False

    def command(self, state: RobotState) -> Command | None:
        rb = self.robot
        dv = rb.accel_max_mps2 * rb.dt_s
        dw = rb.angular_accel_max_radps2 * rb.dt_s
        w = _toward(state.omega_radps, 0.0, dw)
        gone = float(np.hypot(*(np.array(state.xy) - self._start)))
        # stop in time: v^2 / (2 a) is the braking distance
        if self._braking or gone + state.v_mps ** 2 / (2 * rb.accel_max_mps2) >= self.distance_m:
            self._braking = True
            if abs(state.v_mps) <= 1e-12:
                return None
            return Command(_toward(state.v_mps, 0.0, dv), w, False, True)
        return Command(_toward(state.v_mps, -self.speed_mps, dv), w, False, True)


class Wait:
    """Brake and stand still for ``duration_s``."""

    name = "wait"

    def __init__(self, robot: RobotConfig, duration_s: float):
        self.robot = robot
        self.duration_s = duration_s

    def start(self, state: RobotState) -> None:
        self._left = self.duration_s

    def command(self, state: RobotState) -> Command | None:
        rb = self.robot
        if self._left <= 1e-9 and abs(state.v_mps) <= 1e-12 and abs(state.omega_radps) <= 1e-12:
            return None
        self._left -= rb.dt_s
        return Command(_braked(state.v_mps, rb), _toward(state.omega_radps, 0.0,
                                                        rb.angular_accel_max_radps2 * rb.dt_s), False, True)
