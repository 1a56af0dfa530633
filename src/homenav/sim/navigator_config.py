"""What the navigation stack runs beyond the paper's DWA: :class:`NavigatorConfig` (all off by default)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from homenav.errors import InvalidParameterError, check_non_negative, check_positive, unknown_name
from homenav.local.prediction import PREDICTOR_NAMES
from homenav.local.recovery import RecoveryConfig
from homenav.maps.grid import GridMap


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
    prediction : {"constant-velocity", "frozen", "lane"}
        How the movers are predicted over the DWA's horizon (:mod:`homenav.local.prediction`): the
        paper's ``p + v t``, held where they are, or the segment of its line each can reach, learned
        from its track.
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
        """The route refinement of :class:`homenav.sim.route.Router` (None when off)."""
        if self.refine_tube_m is None:
            return None
        from homenav.search.navfn import NavFnPlanner

        planner = NavFnPlanner(max(self.inflation_radius_m - robot_radius_m, 0.0), self.cost_scaling_factor,
                               self.costmap_penalty)
        return Refine(planner, self.refine_tube_m)

    def costmap(self, grid: GridMap, robot_radius_m: float):
        """The graded-inflation costmap of ``grid`` this configuration's guide and cost-to-go use."""
        from homenav.maps.costmap import build_costmap

        return build_costmap(grid, robot_radius_m, max(self.inflation_radius_m, robot_radius_m),
                             self.cost_scaling_factor)

    def __post_init__(self) -> None:
        if self.prediction not in PREDICTOR_NAMES:
            raise unknown_name("navigator prediction", self.prediction, PREDICTOR_NAMES)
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
class Refine:
    """A route refinement: the least-cost course of ``planner`` within ``tube_m`` of the route."""

    planner: object
    tube_m: float
