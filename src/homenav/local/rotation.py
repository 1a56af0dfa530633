"""Rotate in place toward the path when the robot faces too far away from it.

With the paper's turn rate (30 deg/s, and 30 deg/s^2 to reach it) a robot heading 90 degrees off
the path cannot turn onto it within a DWA horizon at any useful speed: every forward rollout curves
wide into a wall or away from the goal, and in a doorway that ends in a stall. When the bearing
error to a point on the path ahead exceeds ``threshold_rad`` the robot instead brakes and turns in
place until the error falls below ``release_rad`` (hysteresis, so it does not chatter), the
behaviour of Nav2's RotationShimController. The turn decelerates so as to stop on the target
heading: ``|omega| <= sqrt(2 alpha_max |error|)``.

Only samples the DWA found admissible are used (the slowest one whose omega is nearest the wanted
turn rate): turning in place cannot hit a wall, but braking from speed may.
"""

from __future__ import annotations

import math

import numpy as np

from homenav.errors import InvalidParameterError, check_positive
from homenav.local.robot import RobotConfig, wrap_angle
from homenav.local.types import Command


class RotationShim:
    """Rotate-in-place override (module docstring); stateful across steps (engaged or not)."""

    def __init__(self, threshold_rad: float = math.radians(60.0), release_rad: float = math.radians(20.0)):
        self.threshold_rad = check_positive("rotation threshold_rad", threshold_rad)
        self.release_rad = check_positive("rotation release_rad", release_rad)
        if self.release_rad > self.threshold_rad:
            raise InvalidParameterError(
                f"rotation release_rad ({release_rad}) must not exceed threshold_rad ({threshold_rad})")
        self.engaged = False

    def reset(self) -> None:
        self.engaged = False

    def command(self, evaluation, target_xy_m, robot: RobotConfig) -> Command | None:
        """The rotate-in-place command this step, or None to leave the step to the DWA."""
        st = evaluation.state
        err = wrap_angle(math.atan2(target_xy_m[1] - st.y_m, target_xy_m[0] - st.x_m) - st.theta_rad)
        if self.engaged:
            if abs(err) < self.release_rad:
                self.engaged = False
        elif abs(err) > self.threshold_rad:
            self.engaged = True
        if not self.engaged:
            return None
        ok = evaluation.admissible
        if not ok.any():
            return None
        w_want = math.copysign(min(robot.omega_max_radps,
                                   math.sqrt(2.0 * robot.angular_accel_max_radps2 * abs(err))), err)
        v = evaluation.v_mps if evaluation.command_v_mps is None else evaluation.command_v_mps
        w = (evaluation.omega_radps if evaluation.command_omega_radps is None
             else evaluation.command_omega_radps)
        slowest = ok & (v <= v[ok].min() + 1e-12)
        k = int(np.argmin(np.where(slowest, np.abs(w - w_want), np.inf)))
        return evaluation.command(k)
