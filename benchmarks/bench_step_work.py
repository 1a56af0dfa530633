"""CPU time of a control step against its work: rollout checks and PSO evaluations.

Run: ``.venv/bin/python benchmarks/bench_step_work.py [--steps N] [--rounds K]``

Each configuration is an episode of the paper scenario (home map, two shuttling obstacles) in the
``default`` or ``paper`` navigation configuration with a larger sampling grid; its first ``--steps``
control steps are timed (thread CPU time, ``time.thread_time_ns``), the configurations interleaved
round by round. Reported per configuration: rollout checks per step (:func:`homenav.sim.work.step_work`),
the median CPU time of a step, the CPU time per check (the step's time over its checks: the
overheads that do not grow with the samples are included, so the small grids read high) and the
CPU seconds per simulated second, beside the estimate :mod:`homenav.sim.work` warns by. The large
``paper`` grid gives :data:`homenav.sim.work.SECONDS_PER_ROLLOUT_CHECK`, the large ``default``
grids (three critics that score every pose) :data:`~homenav.sim.work.SECONDS_PER_POSE_SCORE`, the
PSO row's time above the fixed policy's, per evaluation,
:data:`~homenav.sim.work.SECONDS_PER_PSO_EVALUATION`.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
import warnings

from homenav.errors import SlowConfigWarning
from homenav.sim import Scenario
from homenav.sim.episode import Episode
from homenav.sim.work import step_work

CASES = [  # (label, config, v_samples, omega_samples, policy)
    ("default 11x21", "default", 11, 21, "fixed"),
    ("default 101x21", "default", 101, 21, "fixed"),
    ("default 501x21", "default", 501, 21, "fixed"),
    ("default 3601x21", "default", 3601, 21, "fixed"),
    ("paper 501x21", "paper", 501, 21, "fixed"),
    ("paper 501x21 pso", "paper", 501, 21, "pso"),
]


def _episode(config: str, v: int, w: int, policy: str) -> Episode:
    s = dataclasses.replace(Scenario(), config=config, policy=policy, time_limit_s=60.0,
                            dwa_params={"v_samples": v, "omega_samples": w})
    ep = Episode(s)
    ep.reset()
    return ep


def _time_steps(ep: Episode, steps: int) -> list[float]:
    out = []
    for _ in range(steps):
        if ep.done:
            break
        t0 = time.thread_time_ns()
        ep.step()
        out.append((time.thread_time_ns() - t0) * 1e-9)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    warnings.simplefilter("ignore", SlowConfigWarning)
    _time_steps(_episode("default", 11, 21, "fixed"), 3)  # kernels loaded, caches warm
    times: dict[str, list[float]] = {c[0]: [] for c in CASES}
    work = {}
    for _ in range(args.rounds):
        for label, config, v, w, policy in CASES:
            ep = _episode(config, v, w, policy)
            work[label] = step_work(ep.stack.dwa, ep.stack.policy)
            times[label] += _time_steps(ep, args.steps)
    print(f"{'configuration':22s} {'checks/step':>12s} {'PSO evals':>10s} {'median step':>12s} "
          f"{'us/check':>9s} {'CPU s/sim s':>12s} {'estimate':>9s}")
    for label, *_ in CASES:
        med = statistics.median(times[label])
        wk = work[label]
        print(f"{label:22s} {wk.rollout_checks:12d} {wk.pso_evaluations:10d} {med * 1e3:10.2f} ms "
              f"{med / wk.rollout_checks * 1e6:9.3f} {med / wk.dt_s:12.3f} {wk.cpu_s_per_simulated_s:9.3f}")


if __name__ == "__main__":
    main()
