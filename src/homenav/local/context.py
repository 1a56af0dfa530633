"""What the local planner knows in one control step: one typed context for every piece of it.

A :class:`StepContext` is built once per step (by the navigator, or by a caller driving the DWA
directly) and handed to the trajectory generator and to every critic's ``prepare``. It holds the
robot's state and limits, the waypoint it tracks, the static map, the movers it perceives and how
they are predicted (:class:`MoverPrediction`), the global plan as the path critics see it (the
guide), the last command, and the episode's goal. Everything derived from it that more than one
piece needs -- the movers as checked arrays, the robot's clearance now, the contact threshold --
is computed here, once.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from homenav.errors import InvalidParameterError, check_finite, check_non_negative, unknown_name
from homenav.local.robot import RobotConfig, RobotState, wrap_angle
from homenav.local.types import Command, ObstacleSnapshot
from homenav.maps.distance import CONTACT_TOLERANCE_M, disc_clearance_m, static_clearance_m
from homenav.maps.grid import GridMap

if TYPE_CHECKING:  # annotations only: the context does not load the guide
    from homenav.local.guide import Guide

#: how the movers are predicted over the horizon (:class:`MoverPrediction`)
PREDICTION_MODELS = ("constant-velocity", "frozen", "segments")


@dataclass(frozen=True, eq=False)
class MoverPrediction:
    """Where the perceived movers are expected over the rollouts' checks.

    Attributes
    ----------
    model : {"constant-velocity", "frozen", "segments"}
        ``p + v t`` (the paper's DWA), ``p`` (the movers held where they are), or the segments below.
    segments : numpy.ndarray or None
        ``(m, k, 4)`` with ``model="segments"``: per mover and check instant ``dt, 2 dt, ...`` the
        ends ``(ax, ay, bx, by)`` of the stretch of its line it may occupy then; ``k`` may run
        past the rollout's checks (the critics that look beyond the horizon read the rest).
    lanes : numpy.ndarray or None
        ``(m, 4)`` the stretch of line each mover walks (NaN rows: none known).
    """

    model: str = "constant-velocity"
    segments: np.ndarray | None = None
    lanes: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.model not in PREDICTION_MODELS:
            raise unknown_name("mover prediction model", self.model, PREDICTION_MODELS)
        if (self.model == "segments") != (self.segments is not None):
            raise InvalidParameterError("a 'segments' prediction needs its segments, and only it has them")


def check_obstacles(obstacles: ObstacleSnapshot | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(positions (m, 2), velocities (m, 2), radii (m,))`` as float arrays, validated.

    Raises
    ------
    homenav.errors.InvalidParameterError
        Non-numeric arrays, mismatched lengths, a NaN or infinite value, or a negative radius.
    """
    if obstacles is None or len(obstacles) == 0:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    try:
        pos = np.ascontiguousarray(obstacles.positions_xy_m, dtype=np.float64).reshape(-1, 2)
        vel = np.ascontiguousarray(obstacles.velocities_xy_mps, dtype=np.float64).reshape(-1, 2)
        rad = np.ascontiguousarray(obstacles.radii_m, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            "obstacle snapshot arrays must be numeric with shapes (m, 2), (m, 2), (m,)"
        ) from None
    if not (len(pos) == len(vel) == len(rad)):
        raise InvalidParameterError(
            f"obstacle snapshot has {len(pos)} positions, {len(vel)} velocities and {len(rad)} radii"
        )
    if not (np.isfinite(pos).all() and np.isfinite(vel).all() and np.isfinite(rad).all()):
        raise InvalidParameterError("obstacle snapshot contains a NaN or infinite value")
    if (rad < 0).any():
        raise InvalidParameterError(f"obstacle radii must be >= 0, got {rad.tolist()}")
    return pos, vel, rad


def _pair(what: str, xy) -> tuple[float, float]:
    try:
        x, y = (float(c) for c in xy)
    except (TypeError, ValueError, OverflowError):
        raise InvalidParameterError(f"{what} must be an (x, y) pair, got {xy!r}") from None
    if math.isfinite(x) and math.isfinite(y):  # the common case, checked once per step
        return x, y
    return check_finite(f"{what} x", x), check_finite(f"{what} y", y)


@dataclass(frozen=True, eq=False)
class StepContext:
    """One control step as the local planner sees it (module docstring).

    Attributes
    ----------
    state : RobotState
    waypoint_xy_m : (float, float)
        The point the DWA steers for (metres).
    grid : GridMap
        The static map the rollouts are checked against.
    robot : RobotConfig
    obstacles : ObstacleSnapshot
        The movers perceived now.
    prediction : MoverPrediction
    guide : homenav.local.guide.Guide or None
        The global plan for the path critics (None: the paper's DWA, which sees only the waypoint).
    last_command : Command or None
        The command applied in the previous step (None: the state's own velocities).
    clearance_m : float or None
        The robot's clearance now (surface to surface) if the caller measured it; else computed.
    route_s_m : float or None
        The robot's projection on the global route (arc length, the guide's tracker) if the caller
        made it this step; else the guide's tracker makes it when a critic needs it.
    safety_margin_m : float
        Clearance to keep from static obstacles beyond the contact rule (the robot's pose uncertainty,
        where the passage allows it; 0 with the truth).
    goal_xy_m : (float, float) or None
    goal_tolerance_m : float or None

    Examples
    --------
    >>> from homenav.maps import GridMap
    >>> grid = GridMap(np.zeros((10, 10), dtype=bool), 0.1)
    >>> ctx = StepContext(RobotState(0.5, 0.5, 0.0), (0.9, 0.5), grid)
    >>> round(ctx.clearance_now_m, 3), ctx.contact_threshold_m, ctx.heading_error_rad
    (0.35, 0.0, 0.0)
    """

    state: RobotState
    waypoint_xy_m: tuple[float, float]
    grid: GridMap
    robot: RobotConfig = field(default_factory=RobotConfig)
    obstacles: ObstacleSnapshot = field(default_factory=ObstacleSnapshot)
    prediction: MoverPrediction = field(default_factory=MoverPrediction)
    guide: Guide | None = None
    last_command: Command | None = None
    clearance_m: float | None = None
    goal_xy_m: tuple[float, float] | None = None
    goal_tolerance_m: float | None = None
    route_s_m: float | None = None
    safety_margin_m: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.state, RobotState):
            raise InvalidParameterError(f"state must be a RobotState, got {type(self.state).__name__}")
        object.__setattr__(self, "waypoint_xy_m", _pair("waypoint", self.waypoint_xy_m))
        if self.goal_xy_m is not None:
            object.__setattr__(self, "goal_xy_m", _pair("goal", self.goal_xy_m))
        if self.goal_tolerance_m is not None:
            check_non_negative("goal tolerance", self.goal_tolerance_m)
        seg = self.prediction.segments
        m = len(self.movers[2])
        if seg is not None and m:
            seg = np.asarray(seg, dtype=np.float64)
            if seg.ndim != 3 or seg.shape[0] != m or seg.shape[2] != 4:
                raise InvalidParameterError(
                    f"predicted segments must have shape ({m}, k, 4), got {seg.shape}")

    @functools.cached_property
    def movers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The perceived movers as checked arrays: positions, velocities, radii."""
        return check_obstacles(self.obstacles)

    @functools.cached_property
    def segments(self) -> np.ndarray | None:
        """The predicted segments as a float array (None without movers or a segment prediction)."""
        if self.prediction.segments is None or not len(self.movers[2]):
            return None
        return np.asarray(self.prediction.segments, dtype=np.float64)

    @functools.cached_property
    def clearance_now_m(self) -> float:
        """The robot's clearance now, surface to surface, >= 0 (the caller's, or measured here)."""
        if self.clearance_m is not None:
            return max(0.0, float(self.clearance_m))
        pos, _, rad = self.movers
        return max(0.0, min(static_clearance_m(self.grid, self.state.xy),
                            disc_clearance_m(self.state.xy, pos, rad) if len(rad) else math.inf)
                   - self.robot.radius_m)

    @property
    def contact_threshold_m(self) -> float:
        """The clearance a rollout must keep to be admissible: more than 0 -- or, for a robot already
        in contact (clearance within ``CONTACT_TOLERANCE_M`` of 0, e.g. started exactly one radius
        from a wall), more than its clearance now less that tolerance, so that standing, turning or
        leaving stays admissible: otherwise no sample at all would be and it could never leave."""
        now = self.clearance_now_m
        return 0.0 if now > CONTACT_TOLERANCE_M else now - CONTACT_TOLERANCE_M

    @functools.cached_property
    def static_threshold_m(self) -> float:
        """The static clearance a rollout must keep: more than ``safety_margin_m`` -- or, for a robot
        already closer than that to a wall, no closer than it is now (the contact rule's reason)."""
        m = self.safety_margin_m
        if m <= 0.0:
            return self.contact_threshold_m
        now = max(0.0, static_clearance_m(self.grid, self.state.xy) - self.robot.radius_m)
        need = m if now > m + CONTACT_TOLERANCE_M else now - CONTACT_TOLERANCE_M
        return max(self.contact_threshold_m, need)

    @functools.cached_property
    def heading_error_rad(self) -> float:
        """|heading - bearing to the waypoint| now, in [0, pi] (0 on the waypoint itself)."""
        st, (wx, wy) = self.state, self.waypoint_xy_m
        if wx == st.x_m and wy == st.y_m:
            return 0.0
        return abs(wrap_angle(st.theta_rad - math.atan2(wy - st.y_m, wx - st.x_m)))

    @functools.cached_property
    def route_position_m(self) -> float:
        """The robot's arc length along the global route (the caller's, or the guide's tracker's)."""
        if self.route_s_m is not None:
            return float(self.route_s_m)
        if self.guide is None:
            raise InvalidParameterError("the robot's position on the route needs a guide")
        return self.guide.tracker.update(self.state.xy)

    @property
    def command_now(self) -> Command:
        """The last command, or the state's own velocities when none is known."""
        st = self.state
        return self.last_command if self.last_command is not None else Command(st.v_mps, st.omega_radps)
