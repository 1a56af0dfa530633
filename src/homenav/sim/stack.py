"""The one place a :class:`~homenav.sim.scenario.Scenario` becomes a running navigation stack.

:func:`build_stack` turns a (validated) scenario and an episode seed into a
:class:`NavigationStack`: the typed pieces of one episode -- the global planner and the router
that plans its routes (margins, refinement, goal fallback), the waypoint strategy, the weight
policy (seeded from the episode's seed), the DWA with its pipeline, the mover predictor, the
rotation shim, the recovery settings and the costmap -- each built once, by name, through
:mod:`homenav.sim.pieces`. :class:`homenav.sim.episode.Episode` builds its stack here, and with it
everything that runs an episode (``homenav navigate``, ``evaluate``, ``reproduce``, the Gymnasium
environment, :func:`homenav.navigate`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from homenav.local.prediction import make_predictor
from homenav.local.rotation import RotationShim
from homenav.sim.pieces import build_dwa, build_navigator_config, build_planner, build_policy, build_strategy
from homenav.sim.route import Router
from homenav.sim.work import warn_if_slow

if TYPE_CHECKING:
    from homenav.coordination.base import WaypointStrategy
    from homenav.local.dwa import DWA
    from homenav.local.policies.base import WeightPolicy
    from homenav.local.prediction import MoverPredictor
    from homenav.local.robot import RobotConfig
    from homenav.maps.costmap import Costmap
    from homenav.maps.grid import GridMap
    from homenav.search.result import Planner
    from homenav.sim.navigator_config import NavigatorConfig
    from homenav.sim.scenario import Scenario


@dataclass(frozen=True, eq=False)
class NavigationStack:
    """The pieces of one episode's navigation (module docstring). The stateful ones (policy,
    predictor, shim) are fresh for each episode."""

    grid: GridMap
    robot: RobotConfig
    planner: Planner
    router: Router
    strategy: WaypointStrategy
    policy: WeightPolicy
    dwa: DWA
    navigator_config: NavigatorConfig
    predictor: MoverPredictor
    shim: RotationShim | None
    costmap: Costmap | None
    goal_tolerance_m: float
    #: the clearance kept for the pose uncertainty, in its standard deviations (0: the truth)
    pose_margin_sigmas: float = 0.0


def build_stack(scenario: Scenario, seed_seq: np.random.SeedSequence) -> NavigationStack:
    """The navigation stack of an episode of ``scenario`` (validated: :meth:`Scenario.validate`),
    its policy seeded from ``seed_seq``.

    Examples
    --------
    >>> from homenav.sim import Scenario
    >>> stack = build_stack(Scenario().validate(), np.random.SeedSequence(0))
    >>> type(stack.policy).__name__, [c.name for c, _ in stack.dwa.critics][:3]
    ('FuzzyPolicy', ['collision', 'terminal-brake', 'braking'])
    """
    s = scenario
    grid, robot = s.load_grid(), s.robot
    nav = build_navigator_config(s.effective_navigator_params())
    planner = build_planner(s.planner, s.planner_params)
    router = Router(grid, s.goal_xy_m, s.inflation_m, s.goal_tolerance_m, planner, nav.plan_margins_m,
                    nav.refiner(robot.radius_m))
    shim = None
    if nav.rotate_threshold_rad is not None:
        shim = RotationShim(nav.rotate_threshold_rad, min(nav.rotate_release_rad, nav.rotate_threshold_rad))
    costmap = nav.costmap(grid, robot.radius_m) if nav.needs_goal_distance else None
    stack = NavigationStack(
        grid=grid, robot=robot, planner=planner, router=router,
        strategy=build_strategy(s.strategy, s.effective_strategy_params()),
        policy=build_policy(s.policy, s.policy_params, seed_seq),
        dwa=build_dwa({"sensing_range_m": s.sensing_range_m, **s.effective_dwa_params()}, robot),
        navigator_config=nav, predictor=make_predictor(nav.prediction), shim=shim, costmap=costmap,
        goal_tolerance_m=s.goal_tolerance_m,
        pose_margin_sigmas=s.sensing.pose_margin_sigmas if s.sensing.hides_truth else 0.0)
    warn_if_slow(stack.dwa, stack.policy)  # legal but heavy: one warning (homenav.sim.work)
    return stack
