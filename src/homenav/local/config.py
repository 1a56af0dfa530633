"""What every DWA has, whatever its pieces: the sampling grid, the horizon, the check period, the
clearance cap and the normalisation (:class:`DWAConfig`; the pieces: :mod:`homenav.local.pipelines`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError, check_positive, unknown_name

#: how the DWA normalises each critic's term over the admissible samples (:mod:`homenav.local.dwa`)
NORMALISATIONS = ("sum", "minmax")


def _check_count(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise InvalidParameterError(f"DWA {name} must be an integer >= 1, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class DWAConfig:
    """What every DWA has (SPEC section 4); what its pieces are is its :class:`DWAPipeline`.

    Attributes
    ----------
    v_samples, omega_samples : int
        The sampling grid (SPEC gives no number; 11 x 21).
    horizon_s : float
        Rollout length.
    rollout_dt_s : float or None
        Check period (None: the robot's control period).
    sensing_range_m : float
        Clearances are capped here (the clearance term saturates here at most).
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
        _check_count("v_samples", self.v_samples)
        _check_count("omega_samples", self.omega_samples)
        check_positive("DWA horizon_s", self.horizon_s)
        check_positive("DWA sensing_range_m", self.sensing_range_m)
        if self.rollout_dt_s is not None:
            check_positive("DWA rollout_dt_s", self.rollout_dt_s)
        if self.normalisation not in NORMALISATIONS:
            raise unknown_name("DWA normalisation", self.normalisation, NORMALISATIONS)
        for name in ("keep_trajectories", "use_numba"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameterError(f"DWA {name} must be True or False, got {getattr(self, name)!r}")

    @property
    def n_samples(self) -> int:
        return self.v_samples * self.omega_samples


