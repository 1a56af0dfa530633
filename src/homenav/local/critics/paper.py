"""The paper's three DWA critics: heading, clearance (the paper's "dist") and velocity.

Their raw terms, as SPEC section 4 defines them and :mod:`homenav.local.dwa` documents the readings:

* ``heading``: ``1 - |heading error w.r.t. the bearing to the waypoint| / pi`` at the pose the
  rollout is judged at (its end, or -- with an arrival radius -- its last check before reaching the
  waypoint);
* ``clearance``: the rollout's minimum clearance saturated at a cap (the sensing range, or a
  smaller safety margin) and divided by it; optionally the moving discs saturate at their own cap;
* ``velocity``: ``v / v_max``, optionally saturated at the reachable speed (Regulated Pure
  Pursuit's curvature rule, :func:`reachable_speed_mps`).

The weight policy (fixed, fuzzy, PSO) weighs them (alpha, beta, gamma).
"""

from __future__ import annotations

import math

import numpy as np

from homenav.local.critics.base import CriticInput
from homenav.local.robot import RobotState, wrap_angle


class HeadingCritic:
    """``1 - |heading error| / pi`` toward the waypoint at each rollout's judged pose."""

    name = "heading"

    def score(self, inp: CriticInput) -> np.ndarray:
        ro = inp.rollouts
        wx, wy = ro.waypoint_xy_m
        hp = ro.head_poses
        bearing = np.arctan2(wy - hp[:, 1], wx - hp[:, 0])
        err = np.abs((hp[:, 2] - bearing + np.pi) % (2 * np.pi) - np.pi)
        return 1.0 - err / np.pi


#: the route-relative cap never falls below this (a route through cells exactly one radius from a
#: wall keeps no clearance at all)
ROUTE_CAP_FLOOR_M = 0.01
#: ... and looks this far back along the route too (the robot inside a passage it has entered)
ROUTE_BACK_M = 0.3


class ClearanceCritic:
    """Minimum clearance along the rollout, saturated at ``cap_m`` and divided by it.

    ``dynamic_cap_m`` (optional): the moving discs saturate at their own cap, and the term is the
    smaller of the two saturated clearances.
    """

    name = "clearance"

    def __init__(self, cap_m: float, dynamic_cap_m: float | None = None, route_ahead_m: float | None = None):
        self.cap_m = cap_m
        self.dynamic_cap_m = dynamic_cap_m
        self.route_ahead_m = route_ahead_m

    def static_cap_m(self, inp: CriticInput) -> float:
        """The static cap of this step: ``cap_m``, or with ``route_ahead_m`` (and a guide) no more
        than the clearance the global route itself keeps from a little behind the robot to
        ``route_ahead_m`` ahead (at least :data:`ROUTE_CAP_FLOOR_M`).

        Why: in a passage narrower than the robot plus twice the cap, every rollout into it keeps
        less clearance than standing outside, so a policy that weighs clearance (the fuzzy rules
        give it about 0.58 near walls) stops at the entrance of the only way through
        (docs/navigation.md, "The third round: narrow passages"). Clearance the route
        cannot offer is not rewarded; off the narrow stretch the cap is ``cap_m`` again."""
        if self.route_ahead_m is None or inp.guide is None:
            return self.cap_m
        ro = inp.rollouts
        room = (inp.guide.route_clearance_ahead(ro.state.xy, self.route_ahead_m, ROUTE_BACK_M)
                - inp.robot.radius_m)
        return float(min(self.cap_m, max(room, ROUTE_CAP_FLOOR_M)))

    def score(self, inp: CriticInput) -> np.ndarray:
        ro = inp.rollouts
        dcap = self.static_cap_m(inp)
        if self.dynamic_cap_m is None:
            return np.clip(ro.min_clearance_m, 0.0, dcap) / dcap
        mcap = self.dynamic_cap_m
        return np.minimum(np.clip(ro.min_static_clearance_m, 0.0, dcap) / dcap,
                          np.clip(ro.min_dynamic_clearance_m, 0.0, mcap) / mcap)


class VelocityCritic:
    """``v / v_max``; with ``saturation="reachable"`` at most the reachable speed over ``v_max``."""

    name = "velocity"

    def __init__(self, saturation: str = "none"):
        self.saturation = saturation

    def score(self, inp: CriticInput) -> np.ndarray:
        ro = inp.rollouts
        rb = inp.robot
        velt = ro.v_mps / rb.v_max_mps
        if self.saturation == "reachable":
            wx, wy = ro.waypoint_xy_m
            velt = np.minimum(velt, reachable_speed_mps(ro.state, wx, wy, rb.omega_max_radps) / rb.v_max_mps)
        return velt


def reachable_speed_mps(state: RobotState, wx: float, wy: float, omega_max_radps: float) -> float:
    """The highest speed at which the robot can still drive onto the waypoint with ``|omega| <=
    omega_max``: ``omega_max * R`` with ``R = d / (2 sin e)`` the radius of the arc that leaves the
    robot along its heading and passes through the waypoint (d its distance, e the bearing error);
    for ``e >= pi/2`` (waypoint behind) the tightest useful arc, ``R = d / 2``. ``inf`` when facing it.
    The same curvature rule as Regulated Pure Pursuit's speed regulation (Macenski et al. 2023)."""
    dx, dy = wx - state.x_m, wy - state.y_m
    d = math.hypot(dx, dy)
    if d == 0.0:
        return 0.0
    e = abs(wrap_angle(math.atan2(dy, dx) - state.theta_rad))
    s = 1.0 if e >= 0.5 * math.pi else math.sin(e)
    if s <= 1e-12:
        return math.inf
    return omega_max_radps * d / (2.0 * s)
