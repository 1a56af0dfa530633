"""What the navigation stack runs beyond the paper's DWA: :class:`NavigatorConfig` (all off by default)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from homenav.errors import InvalidParameterError, shorten, unknown_name
from homenav.limits import MAX_PLAN_MARGINS, check_optional, check_value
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
        # ranges: homenav.limits
        check_optional("navigator.refine_tube_m", self.refine_tube_m)
        margins = self.plan_margins_m
        if isinstance(margins, str | bytes) or not isinstance(margins, list | tuple):
            raise InvalidParameterError(f"navigator plan_margins_m must be a list of margins in metres, "
                                        f"got {shorten(margins)}")
        if len(margins) > MAX_PLAN_MARGINS:
            raise InvalidParameterError(f"navigator plan_margins_m must hold at most {MAX_PLAN_MARGINS} "
                                        f"margins, got {len(margins)}")
        margins = tuple(check_value("navigator.plan_margins_m", m) for m in margins)
        object.__setattr__(self, "plan_margins_m", margins)
        if not isinstance(self.guide, bool):
            raise InvalidParameterError(f"navigator guide must be True or False, got {self.guide!r}")
        for name in ("inflation_radius_m", "cost_scaling_factor", "costmap_penalty", "rotate_release_rad",
                     "carrot_m"):
            check_value(f"navigator.{name}", getattr(self, name))
        check_optional("navigator.rotate_threshold_rad", self.rotate_threshold_rad)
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
