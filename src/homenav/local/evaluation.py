"""One DWA step as its critics judged it: :class:`DWAEvaluation`, and the normalisation of terms.

The weight policies, the selectors, the rotation shim and the viewers read the evaluation; the DWA
(:mod:`homenav.local.dwa`) builds it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError
from homenav.local.context import StepContext
from homenav.local.robot import RobotState
from homenav.local.trajectories import Rollouts
from homenav.local.types import Command


@dataclass(frozen=True, eq=False)
class DWAEvaluation:
    """Every sample of one DWA step as the critics judged it (arrays of length ``n``, v-major).

    Attributes
    ----------
    context : StepContext
        The step.
    rollouts : Rollouts
        The samples rolled out (commands, clearances, poses, collision times).
    window : (float, float, float, float)
        One control period's dynamic window ``(v_lo, v_hi, omega_lo, omega_hi)``.
    admissible : numpy.ndarray
        ``(n,)`` no constraint vetoed the sample.
    min_clearance_m : numpy.ndarray
        ``(n,)`` the least clearance any critic judged the sample by (the rollout's own, and beyond
        its horizon where a constraint looked there), capped at the sensing range; <= 0 collides.
    terms : dict
        Each scoring critic's name -> ``(raw, normalised)`` terms (normalised: 0 where inadmissible).
    policy_terms : numpy.ndarray
        ``(3, n)`` the normalised terms the policy's (alpha, beta, gamma) weigh, one row each (zeros
        for a weight no critic takes).
    offset : numpy.ndarray or None
        ``(n,)`` the fixed-scale critics' weighted sum (None: there are none).
    vetoes : dict
        Each constraint's name -> its ``(n,)`` admissible mask.
    """

    context: StepContext
    rollouts: Rollouts
    window: tuple[float, float, float, float]
    admissible: np.ndarray
    min_clearance_m: np.ndarray
    terms: dict
    policy_terms: np.ndarray
    offset: np.ndarray | None
    vetoes: dict

    def __len__(self) -> int:
        return len(self.rollouts)

    # what the policies, selectors, shim and viewers read, named as before the pipeline existed
    @property
    def state(self) -> RobotState:
        return self.context.state

    @property
    def waypoint_xy_m(self) -> tuple[float, float]:
        return self.context.waypoint_xy_m

    @property
    def v_mps(self) -> np.ndarray:
        return self.rollouts.v_mps

    @property
    def omega_radps(self) -> np.ndarray:
        return self.rollouts.omega_radps

    @property
    def command_v_mps(self) -> np.ndarray | None:
        return None if self.rollouts.v_profile is None else self.rollouts.command_v_mps

    @property
    def command_omega_radps(self) -> np.ndarray | None:
        return None if self.rollouts.v_profile is None else self.rollouts.command_omega_radps

    @property
    def end_poses(self) -> np.ndarray:
        return self.rollouts.end_poses

    @property
    def trajectories(self) -> np.ndarray | None:
        return self.rollouts.trajectories

    @property
    def horizon_s(self) -> float:
        return self.rollouts.horizon_s

    @property
    def dt_s(self) -> float:
        return self.rollouts.dt_s

    @property
    def collision_time_s(self) -> np.ndarray:
        return self.rollouts.collision_time_s

    @property
    def heading_error_rad(self) -> float:
        """|heading - bearing to the waypoint| of the robot now (for the weight policies)."""
        return self.context.heading_error_rad

    @property
    def clearance_m(self) -> float:
        """The robot's clearance now, surface to surface (for the weight policies)."""
        return self.context.clearance_now_m

    @property
    def terms_norm(self) -> np.ndarray:
        """``(n, 3)`` the normalised (head, dist, vel): what the policy's weights multiply."""
        return np.ascontiguousarray(self.policy_terms.T)

    def term(self, name: str, normalised: bool = False) -> np.ndarray:
        """The raw (or normalised) term of the scoring critic ``name``."""
        if name not in self.terms:
            raise InvalidParameterError(f"no scoring critic '{name}' in this step; there are "
                                        f"{', '.join(self.terms) or '(none)'}")
        return self.terms[name][1 if normalised else 0]

    @property
    def any_admissible(self) -> bool:
        return bool(self.admissible.any())

    def command(self, k: int, fallback: bool = False, recovery: bool = False) -> Command:
        """The command sample ``k`` applies now (a ramp rollout's first step)."""
        ro = self.rollouts
        v = ro.v_mps if ro.v_profile is None else ro.command_v_mps
        w = ro.omega_radps if ro.v_profile is None else ro.command_omega_radps
        assert v is not None and w is not None  # a ramp rollout has both commands
        return Command(float(v[k]), float(w[k]), fallback, recovery)


def normalise(term: np.ndarray, mask: np.ndarray, mode: str) -> np.ndarray:
    """``term`` normalised over ``mask`` (``sum`` or ``minmax``, module docstring); 0 outside it."""
    out = np.zeros_like(term)
    if not mask.any():
        return out
    t = term[mask]
    if mode == "sum":
        s = t.sum()
        if s > 0:
            out[mask] = t / s
    else:
        lo, hi = t.min(), t.max()
        if hi > lo:
            out[mask] = (t - lo) / (hi - lo)
    return out


