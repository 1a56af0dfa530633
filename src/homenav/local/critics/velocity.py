"""``velocity`` (the paper's): ``v / v_max``, optionally saturated at the reachable speed.

With ``saturation="reachable"`` the term is ``min(v, v_reach) / v_max``, ``v_reach`` the highest
speed from which the robot can still drive onto the waypoint with ``|omega| <= omega_max``
(:func:`reachable_speed_mps`, Regulated Pure Pursuit's curvature rule). Why: at the paper's 30 deg/s
the turn radius is ``v / omega_max`` (0.9 m at 0.45 m/s), and rewarding speed the robot cannot
turn with made it orbit close waypoints and overshoot corridor turns. ``"none"`` is SPEC's reading.
Weighed by the policy's ``gamma``. Cost: O(n).
"""

from __future__ import annotations

import math

import numpy as np

from homenav.errors import unknown_name
from homenav.local.critics.base import CRITICS
from homenav.local.robot import RobotState, wrap_angle

SATURATIONS = ("none", "reachable")


@CRITICS.register_class
class VelocityCritic:
    """``v / v_max`` of each rollout, saturated at the reachable speed if asked (module docstring)."""

    name = "velocity"

    def __init__(self, saturation: str = "none"):
        if saturation not in SATURATIONS:
            raise unknown_name("velocity saturation", saturation, SATURATIONS)
        self.saturation = saturation

    def prepare(self, ctx) -> None:
        self._robot = ctx.robot

    def score(self, rollouts) -> np.ndarray:
        rb = self._robot
        velt = rollouts.v_mps / rb.v_max_mps
        if self.saturation == "reachable":
            wx, wy = rollouts.waypoint_xy_m
            velt = np.minimum(velt, reachable_speed_mps(rollouts.state, wx, wy, rb.omega_max_radps)
                              / rb.v_max_mps)
        return velt


def reachable_speed_mps(state: RobotState, wx: float, wy: float, omega_max_radps: float) -> float:
    """The highest speed at which the robot can still drive onto the waypoint with ``|omega| <=
    omega_max``: ``omega_max * R`` with ``R = d / (2 sin e)`` the radius of the arc that leaves the
    robot along its heading and passes through the waypoint (d its distance, e the bearing error);
    for ``e >= pi/2`` (waypoint behind) the tightest useful arc, ``R = d / 2``. ``inf`` when facing it.
    The same curvature rule as Regulated Pure Pursuit's speed regulation (Macenski et al. 2023).

    Examples
    --------
    >>> round(reachable_speed_mps(RobotState(0.0, 0.0, 0.0), 1.0, 1.0, math.radians(30)), 3)
    0.524
    """
    dx, dy = wx - state.x_m, wy - state.y_m
    d = math.hypot(dx, dy)
    if d == 0.0:
        return 0.0
    e = abs(wrap_angle(math.atan2(dy, dx) - state.theta_rad))
    s = 1.0 if e >= 0.5 * math.pi else math.sin(e)
    if s <= 1e-12:
        return math.inf
    return omega_max_radps * d / (2.0 * s)
