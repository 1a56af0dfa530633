"""Fuzzy weight policy: the paper's Mamdani controller sets (alpha, beta, gamma) each step (SPEC section 5).

Inputs: ``e = ctx.heading_error_rad`` (|heading - bearing to the waypoint|, [0, pi]) and ``d``, the
distance to "the nearest obstacle", which the paper does not define further. Three readings
(``distance_input``, :data:`DISTANCE_INPUTS`; all reported by the reproduction, docs/readings.md):

* ``"any"`` (SPEC's reading, the default): ``ctx.clearance_m``, the robot's surface to the nearest
  obstacle surface of any kind (walls, furniture, map edge, moving obstacles);
* ``"movers"``: the robot's surface to the nearest *perceived moving obstacle*'s surface
  (``ctx.obstacles``); ``cap_m`` when none is perceived;
* ``"ahead"``: the robot's surface to the nearest obstacle of any kind *ahead*: inside the sector
  of half-angle ``ahead_half_angle_deg`` (default 45 deg) around the robot's heading, measured from
  the robot's centre (:func:`homenav.maps.distance.sector_clearance_m`,
  :func:`~homenav.maps.distance.disc_sector_clearance_m`) minus the robot radius.

Every reading is clipped to ``[0, cap_m]`` (default 3 m, the controller's universe, where the far
set saturates). The controller's raw centroids are normalised to sum 1. Any object with
``infer(heading_rad, distance_m) -> (alpha, beta, gamma)`` can stand in for the paper's controller
(e.g. :func:`homenav.local.fuzzy.perturbed_controller` for the Table 7 robustness study).
Cost: one fuzzy inference per step (plus one sector query for ``"ahead"``: about 10 µs).
"""

from __future__ import annotations

import math

import numpy as np

from homenav.errors import InvalidParameterError, unknown_name
from homenav.limits import check_optional, check_value
from homenav.local.policies.base import PolicyContext
from homenav.local.types import Weights

#: the readings of the distance input (module docstring); the first is SPEC's and the default
DISTANCE_INPUTS = ("any", "movers", "ahead")


class FuzzyPolicy:
    """Weights from a fuzzy controller; by default the paper's, or perturbed from ``perturb_seed``.

    Parameters
    ----------
    controller : object, optional
        Anything with ``infer(heading_rad, distance_m)``; default the paper's controller.
    perturb_seed, perturb_fraction
        Table 7's perturbed controller instead (not with ``controller``).
    distance_input : {"any", "movers", "ahead"}
        Which obstacle the distance input measures (module docstring).
    ahead_half_angle_deg : float
        Half-angle of the ``"ahead"`` sector, in (0, 90].
    cap_m : float
        The distance input's upper clip.
    """

    name = "fuzzy"

    def __init__(self, controller=None, perturb_seed: int | None = None, perturb_fraction: float = 0.10,
                 distance_input: str = "any", ahead_half_angle_deg: float = 45.0, cap_m: float = 3.0):
        if controller is not None and perturb_seed is not None:
            raise InvalidParameterError("fuzzy policy: give either controller= or perturb_seed=, not both")
        if distance_input not in DISTANCE_INPUTS:
            raise unknown_name("fuzzy distance input", distance_input, DISTANCE_INPUTS)
        # ranges: homenav.limits
        half = check_value("policy.ahead_half_angle_deg", ahead_half_angle_deg,
                           "fuzzy policy ahead_half_angle_deg")
        self.distance_input = distance_input
        self.ahead_half_angle_rad = math.radians(half)
        self.cap_m = check_value("policy.cap_m", cap_m, "fuzzy policy cap_m")
        check_optional("policy.perturb_seed", perturb_seed, "fuzzy policy perturb_seed")
        perturb_fraction = check_value("policy.perturb_fraction", perturb_fraction,
                                       "fuzzy policy perturb_fraction")
        if controller is None:
            from homenav.local.fuzzy.paper import paper_controller, perturbed_controller

            if perturb_seed is None:
                controller = paper_controller()
            else:
                controller = perturbed_controller(perturb_seed, perturb_fraction)
        if not callable(getattr(controller, "infer", None)):
            raise InvalidParameterError(
                f"fuzzy policy: controller must have infer(heading_rad, distance_m), got {controller!r}"
            )
        self.controller = controller

    def distance(self, ctx: PolicyContext) -> float:
        """This step's distance input ``d`` in metres, by ``distance_input`` (module docstring)."""
        if self.distance_input == "any":
            return min(max(float(ctx.clearance_m), 0.0), self.cap_m)
        r = float(ctx.robot_radius_m)
        if math.isnan(r):
            raise InvalidParameterError(
                f"fuzzy policy: distance_input '{self.distance_input}' needs ctx.robot_radius_m")
        obs = ctx.obstacles
        st = ctx.state
        if self.distance_input == "movers":
            if obs is None or len(obs) == 0:
                return self.cap_m
            p = np.asarray(obs.positions_xy_m, dtype=float).reshape(-1, 2)
            d = np.hypot(p[:, 0] - st.x_m, p[:, 1] - st.y_m) - np.asarray(obs.radii_m, dtype=float) - r
            return float(min(max(float(d.min()), 0.0), self.cap_m))
        from homenav.maps.distance import disc_sector_clearance_m, sector_clearance_m

        if ctx.grid is None:
            raise InvalidParameterError("fuzzy policy: distance_input 'ahead' needs ctx.grid")
        reach = self.cap_m + r
        d = sector_clearance_m(ctx.grid, st.xy, st.theta_rad, self.ahead_half_angle_rad, reach)
        if obs is not None and len(obs):
            d = min(d, disc_sector_clearance_m(st.xy, st.theta_rad, self.ahead_half_angle_rad,
                                               obs.positions_xy_m, obs.radii_m, reach))
        return float(min(max(d - r, 0.0), self.cap_m))

    def weights(self, ctx: PolicyContext) -> Weights:
        e, d = float(ctx.heading_error_rad), self.distance(ctx)
        if math.isnan(e) or math.isnan(d):
            raise InvalidParameterError(f"fuzzy policy: heading error {e!r} / distance {d!r} is NaN")
        raw = tuple(float(x) for x in self.controller.infer(e, d))
        if len(raw) != 3:
            raise InvalidParameterError(f"fuzzy controller returned {len(raw)} outputs, expected 3")
        return Weights.normalised(*raw)

    def __repr__(self) -> str:
        name = getattr(self.controller, "name", type(self.controller).__name__)
        return f"FuzzyPolicy({name}, distance_input={self.distance_input!r})"
