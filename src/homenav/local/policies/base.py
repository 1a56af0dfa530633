"""What a weight policy looks at, and the interface every policy has.

A weight policy is a plain object with one method, ``weights(ctx: PolicyContext) -> Weights``,
chosen by name (:data:`homenav.local.policies.POLICIES`); :func:`policy_context` builds its
context from a DWA step's evaluation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from homenav.local.robot import RobotState
from homenav.local.types import Command, ObstacleSnapshot, Weights

if TYPE_CHECKING:  # annotations only: a fixed-weight policy needs none of the DWA's modules
    from homenav.local.evaluation import DWAEvaluation
    from homenav.maps.grid import GridMap


@dataclass(frozen=True, eq=False)
class PolicyContext:
    """What a weight policy may look at.

    Attributes:
        state: the robot now.
        waypoint_xy_m: the waypoint the DWA tracks.
        heading_error_rad: |heading - bearing to waypoint| in [0, pi].
        clearance_m: distance from the robot's surface to the nearest obstacle surface.
        density: local obstacle density rho at the robot's cell.
        evaluation: the DWA's evaluation of every sample this step (a ``DWAEvaluation``).
        last_command: the command applied in the previous step.
        obstacles: the moving obstacles perceived this step (None: not given).
        grid: the static map (None: not given).
        robot_radius_m: the robot's radius (NaN: not given).
    """

    state: RobotState
    waypoint_xy_m: tuple[float, float]
    heading_error_rad: float
    clearance_m: float
    density: float
    evaluation: DWAEvaluation
    last_command: Command
    obstacles: ObstacleSnapshot | None = None
    grid: GridMap | None = None
    robot_radius_m: float = math.nan


class WeightPolicy(Protocol):
    """A weight policy: a plain object with one method, chosen by name."""

    name: str

    def weights(self, ctx: PolicyContext) -> Weights:
        """The (alpha, beta, gamma) to score this step's samples with."""
        ...


def policy_context(evaluation: DWAEvaluation, density: float | None = None,
                   density_window: int = 5) -> PolicyContext:
    """The :class:`PolicyContext` of a step: its evaluation, and the local obstacle density at the
    robot's cell (1 outside the map) unless the caller already has it as ``density``.

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.local.dwa import DWA, DWAConfig
    >>> from homenav.maps import GridMap
    >>> grid = GridMap(np.zeros((20, 20), dtype=bool), 0.1)
    >>> dwa = DWA(DWAConfig(v_samples=3, omega_samples=3))
    >>> ctx = policy_context(dwa.evaluate(dwa.context(RobotState(0.5, 1.0, 0.0), (1.5, 1.0), grid)))
    >>> ctx.density, ctx.heading_error_rad, round(ctx.clearance_m, 2)
    (0.0, 0.0, 0.35)
    """
    ctx = evaluation.context
    rho = float(density) if density is not None else ctx.grid.density_at(ctx.state.xy, density_window)
    return PolicyContext(
        state=ctx.state,
        waypoint_xy_m=ctx.waypoint_xy_m,
        heading_error_rad=ctx.heading_error_rad,
        clearance_m=ctx.clearance_now_m,
        density=rho,
        evaluation=evaluation,
        last_command=ctx.command_now,
        obstacles=ctx.obstacles,
        grid=ctx.grid,
        robot_radius_m=ctx.robot.radius_m,
    )
