"""What every DWA has, whatever its pieces: the sampling grid, the horizon, the check period, the
clearance cap and the normalisation (:class:`DWAConfig`; the pieces: :mod:`homenav.local.pipelines`)."""

from __future__ import annotations

from dataclasses import dataclass

from homenav.errors import InvalidParameterError, unknown_name
from homenav.limits import check_optional, check_value

#: how the DWA normalises each critic's term over the admissible samples (:mod:`homenav.local.dwa`)
NORMALISATIONS = ("sum", "minmax")


@dataclass(frozen=True)
class DWAConfig:
    """What every DWA has (SPEC section 4); what its pieces are is its :class:`DWAPipeline`.

    Attributes
    ----------
    v_samples, omega_samples : int
        The sampling grid (SPEC gives no number; 11 x 21), each in [1, 5000].
    horizon_s : float
        Rollout length, in (0, 10] s.
    rollout_dt_s : float or None
        Check period, in [0.005, 1] s (None: the robot's control period).
    sensing_range_m : float
        Clearances are capped here (the clearance term saturates here at most), in (0, 100] m.

    The samples times the checks along the horizon are bounded per control step and per simulated
    second (:data:`homenav.limits.MAX_ROLLOUT_CHECKS_PER_STEP`, ``MAX_ROLLOUT_CHECKS_PER_S``),
    checked when a trajectory generator is built for a robot.
    normalisation : {"sum", "minmax"}
        How each term is normalised over the admissible samples (module docstring).
    keep_trajectories : bool
        Keep every rollout's poses (for plotting; costs memory and time).
    use_numba : bool
        Roll out with the compiled kernel (False: the plain-Python reference).
    """

    v_samples: int = 11
    omega_samples: int = 21
    horizon_s: float = 2.0
    rollout_dt_s: float | None = None
    sensing_range_m: float = 3.0
    normalisation: str = "sum"
    keep_trajectories: bool = False
    use_numba: bool = True

    def __post_init__(self) -> None:
        # ranges: homenav.limits; the work they imply together is bounded where the robot's control
        # period is known (homenav.local.generators)
        for name in ("v_samples", "omega_samples", "horizon_s", "sensing_range_m"):
            check_value(f"dwa.{name}", getattr(self, name))
        check_optional("dwa.rollout_dt_s", self.rollout_dt_s)
        if self.normalisation not in NORMALISATIONS:
            raise unknown_name("DWA normalisation", self.normalisation, NORMALISATIONS)
        for name in ("keep_trajectories", "use_numba"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameterError(f"DWA {name} must be True or False, got {getattr(self, name)!r}")

    @property
    def n_samples(self) -> int:
        return self.v_samples * self.omega_samples


