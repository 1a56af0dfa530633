"""Differential-drive (unicycle) robot: limits, state and exact motion.

Model: ``x' = v cos(theta)``, ``y' = v sin(theta)``, ``theta' = omega``. With (v, omega) held
constant over a step the robot moves on a circular arc, integrated exactly (not Euler).
Defaults are the paper's Table 3; the radius is not given there (SPEC section 4).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from homenav.errors import InvalidParameterError, check_finite, check_positive
from homenav.limits import check_value


@dataclass(frozen=True)
class RobotConfig:
    """Kinematic limits of the robot (SI units; angles in radians)."""

    v_max_mps: float = 0.8
    v_min_mps: float = 0.0
    omega_max_radps: float = math.radians(30.0)
    accel_max_mps2: float = 0.8
    angular_accel_max_radps2: float = math.radians(30.0)
    dt_s: float = 0.1
    radius_m: float = 0.15

    def __post_init__(self) -> None:
        # ranges: homenav.limits (a home robot's speeds, accelerations, control period, size)
        for f in dataclasses.fields(self):
            check_value(f"robot.{f.name}", getattr(self, f.name))
        if self.v_min_mps > self.v_max_mps:
            raise InvalidParameterError(
                f"v_min_mps ({self.v_min_mps}) must not exceed v_max_mps ({self.v_max_mps})"
            )


@dataclass(frozen=True)
class RobotState:
    """Pose and current velocities: ``(x_m, y_m)`` world metres, heading ``theta_rad`` from +x."""

    x_m: float
    y_m: float
    theta_rad: float
    v_mps: float = 0.0
    omega_radps: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x_m", "y_m", "theta_rad", "v_mps", "omega_radps"):
            check_finite(f"robot state {name}", getattr(self, name))

    @property
    def xy(self) -> tuple[float, float]:
        return self.x_m, self.y_m


def wrap_angle(a: float) -> float:
    """``a`` wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def arc_step(
    x: float, y: float, theta: float, v: float, omega: float, dt: float
) -> tuple[float, float, float]:
    """Exact pose after ``dt`` seconds at constant ``(v, omega)``."""
    if abs(omega) < 1e-9:
        return x + v * dt * math.cos(theta), y + v * dt * math.sin(theta), theta
    th1 = theta + omega * dt
    r = v / omega
    x1 = x + r * (math.sin(th1) - math.sin(theta))
    y1 = y - r * (math.cos(th1) - math.cos(theta))
    return x1, y1, wrap_angle(th1)


def step(state: RobotState, v: float, omega: float, dt: float) -> RobotState:
    """The state after applying command ``(v, omega)`` for ``dt`` seconds (``dt > 0``)."""
    check_positive("step dt", dt)
    check_finite("step command v", v)
    check_finite("step command omega", omega)
    x, y, th = arc_step(state.x_m, state.y_m, state.theta_rad, v, omega, dt)
    return RobotState(x, y, th, v, omega)
