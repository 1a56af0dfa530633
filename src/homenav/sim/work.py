"""The work of one control step, and the one warning line for a configuration slower than real time.

A control step's cost is dominated by two loops whose size the configuration sets: the DWA's
rollout checks (``v_samples x omega_samples`` samples, each checked ``horizon / rollout_dt``
times: a pose and a clearance per check) and, with the PSO weight policy, the particle
evaluations (``swarm_size x (iterations + 1)`` particles, each scoring every sample). Both are
bounded outright (:data:`homenav.limits.MAX_ROLLOUT_CHECKS_PER_STEP`,
:data:`~homenav.limits.MAX_ROLLOUT_CHECKS_PER_S`, :data:`~homenav.limits.MAX_PSO_EVALUATIONS`);
within the bounds a configuration whose estimated CPU time per simulated second exceeds one
second -- an episode slower than real time on one core -- runs with one
:class:`~homenav.errors.SlowConfigWarning` (the command line prints it as one
``homenav: warning:`` line). The estimate uses the costs measured by
``benchmarks/bench_step_work.py``: a check of the compiled rollout kernel
(:data:`SECONDS_PER_ROLLOUT_CHECK`), the same check scored again by each critic that reads every
pose (``reads_poses``: costmap, path-distance, terminal-brake; :data:`SECONDS_PER_POSE_SCORE`)
and a PSO evaluation (:data:`SECONDS_PER_PSO_EVALUATION`); it is a guide for the warning, not a
promise. O(critics).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

from homenav.errors import SlowConfigWarning

#: CPU time of one rollout check in the compiled kernel (pose, static and mover clearance; the
#: ``paper`` pipeline's whole step is about this per check): 0.03 us
SECONDS_PER_ROLLOUT_CHECK = 3e-8
#: CPU time of one critic scoring one checked pose (the ``default`` pipeline's three such critics
#: bring a check to about 0.35 us)
SECONDS_PER_POSE_SCORE = 1e-7
#: CPU time of one PSO particle scoring one sample (the compiled kernel): about 1 ns
SECONDS_PER_PSO_EVALUATION = 1e-9

__all__ = ["SECONDS_PER_POSE_SCORE", "SECONDS_PER_PSO_EVALUATION", "SECONDS_PER_ROLLOUT_CHECK", "StepWork",
           "step_work", "warn_if_slow"]


@dataclass(frozen=True)
class StepWork:
    """The work of one control step (module docstring).

    Attributes
    ----------
    samples : int
        Velocity samples of a step.
    rollout_checks : int
        Samples times the checks along the horizon.
    pose_scorers : int
        Critics that score every checked pose.
    pso_evaluations : int
        PSO particle-sample evaluations (0 without the PSO policy), at most as many as here
        (only the admissible samples are scored).
    dt_s : float
        The control period: the simulated time one step stands for.
    """

    samples: int
    rollout_checks: int
    pose_scorers: int
    pso_evaluations: int
    dt_s: float

    @property
    def cpu_s_per_simulated_s(self) -> float:
        """The estimated CPU time per simulated second on one core."""
        per_check = SECONDS_PER_ROLLOUT_CHECK + self.pose_scorers * SECONDS_PER_POSE_SCORE
        per_step = self.rollout_checks * per_check + self.pso_evaluations * SECONDS_PER_PSO_EVALUATION
        return per_step / self.dt_s

    @property
    def slower_than_real_time(self) -> bool:
        return self.cpu_s_per_simulated_s > 1.0

    def describe(self) -> str:
        """One line: the sizes and the estimate."""
        pso = f" and {self.pso_evaluations} PSO evaluations" if self.pso_evaluations else ""
        return (f"{self.samples} DWA samples x {self.rollout_checks // max(self.samples, 1)} checks = "
                f"{self.rollout_checks} rollout checks{pso} per {self.dt_s:g} s control step: about "
                f"{self.cpu_s_per_simulated_s:.2g} s of CPU per simulated second")


def step_work(dwa, policy=None) -> StepWork:
    """The :class:`StepWork` of ``dwa`` (a :class:`homenav.local.dwa.DWA`) with weight ``policy``.

    Examples
    --------
    >>> from homenav.local.dwa import DWA
    >>> w = step_work(DWA())
    >>> w.samples, w.rollout_checks, w.slower_than_real_time
    (231, 4620, False)
    """
    samples = dwa.config.v_samples * dwa.config.omega_samples
    checks = samples * dwa.n_steps
    swarm = getattr(policy, "swarm", None)
    pso = 0 if swarm is None or getattr(policy, "tuned", None) is not None else \
        swarm.size * (swarm.iterations + 1) * samples
    scorers = sum(bool(getattr(c, "reads_poses", False)) for c, _ in dwa.critics)
    return StepWork(samples, checks, scorers, pso, dwa.robot.dt_s)


def warn_if_slow(dwa, policy=None) -> StepWork:
    """:func:`step_work`, with a :class:`~homenav.errors.SlowConfigWarning` if it is slower than
    real time."""
    work = step_work(dwa, policy)
    if work.slower_than_real_time:
        warnings.warn(f"this configuration runs slower than real time: {work.describe()} "
                      "(docs/limits.md)", SlowConfigWarning, stacklevel=2)
    return work
