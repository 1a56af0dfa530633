"""Plain data passed between the local planner, its weight policies and the simulation: the
policy's :class:`Weights`, the perceived movers (:class:`ObstacleSnapshot`) and the :class:`Command`
of a step. (What a policy looks at, :class:`homenav.local.policies.base.PolicyContext`, and what a
step is, :class:`homenav.local.context.StepContext`, build on these.)"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from homenav.errors import InvalidParameterError


@dataclass(frozen=True)
class Weights:
    """DWA score weights: heading ``alpha``, clearance ``beta``, velocity ``gamma``; sum 1, each >= 0."""

    alpha: float
    beta: float
    gamma: float

    def __post_init__(self) -> None:
        vals = (self.alpha, self.beta, self.gamma)
        if not all(math.isfinite(v) for v in vals):
            raise InvalidParameterError(f"weights must be finite, got {vals}")
        if min(vals) < 0:
            raise InvalidParameterError(f"weights must be >= 0, got {vals}")
        if abs(sum(vals) - 1.0) > 1e-6:
            raise InvalidParameterError(f"weights must sum to 1, got {vals} (sum {sum(vals)!r})")

    @classmethod
    def normalised(cls, alpha: float, beta: float, gamma: float) -> Weights:
        """Weights proportional to the given non-negative numbers."""
        s = alpha + beta + gamma
        if not (math.isfinite(s) and s > 0) or min(alpha, beta, gamma) < 0:
            raise InvalidParameterError(f"cannot normalise weights {(alpha, beta, gamma)}")
        # max(0, .): 1 - a - b can round to -1e-17 when gamma is 0.
        return cls(alpha / s, beta / s, max(0.0, 1.0 - alpha / s - beta / s))

    def as_tuple(self) -> tuple[float, float, float]:
        return self.alpha, self.beta, self.gamma


@dataclass(frozen=True, eq=False)
class ObstacleSnapshot:
    """Moving obstacles as perceived now: discs with positions, velocities and radii (metres, m/s).

    ``ids`` (optional, ``(m,)`` int) identify each disc across steps, as a tracker would, so that a
    predictor can learn from its history; None means ``0 .. m-1``. ``position_sd_m`` and
    ``velocity_sd_mps`` (optional, ``(m,)``): the standard deviation of each coordinate of the
    estimates (a tracker's); None means the values are exact (the simulator's truth).
    ``age_s`` (optional, ``(m,)``): how far past its last measurement each estimate is predicted
    (a tracker's scan time to now); None means 0. ``time_s`` (optional): when the snapshot holds.
    """

    positions_xy_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    velocities_xy_mps: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    radii_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ids: np.ndarray | None = None
    position_sd_m: np.ndarray | None = None
    velocity_sd_mps: np.ndarray | None = None
    age_s: np.ndarray | None = None
    time_s: float | None = None

    def __len__(self) -> int:
        return len(self.radii_m)

    @property
    def track_ids(self) -> np.ndarray:
        return np.arange(len(self)) if self.ids is None else np.asarray(self.ids, dtype=np.int64)


@dataclass(frozen=True)
class Command:
    """The velocity command chosen for this step; ``fallback`` if no sample was admissible;
    ``recovery`` if a stall recovery overrode the DWA's choice (:mod:`homenav.local.selection`)."""

    v_mps: float
    omega_radps: float
    fallback: bool = False
    recovery: bool = False
