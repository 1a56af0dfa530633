"""Whole navigation episodes on the home map: wall time vs simulated time, per configuration.

One episode = planning plus every control step (perception, waypoint choice, weights, DWA, motion,
collision checks) until the goal, a collision or the 60 s limit. For each strategy x policy the
median over several seeds is reported; ``speed-up`` = simulated time / wall time (target >= 50).
Run: ``.venv/bin/python benchmarks/bench_episode.py [--seeds N]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

from homenav.sim import Scenario, run_episode

STRATEGIES = ("all-jump-points", "look-ahead", "fixed-interval")
POLICIES = ("fixed", "fuzzy", "pso")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    base = Scenario()
    run_episode(dataclasses.replace(base, time_limit_s=1.0))  # compile the numba kernels first
    rows = []
    for strategy in STRATEGIES:
        for policy in POLICIES:
            sc = dataclasses.replace(base, strategy=strategy, policy=policy)
            walls, sims, outcomes = [], [], []
            for seed in range(args.seeds):
                t0 = time.perf_counter()
                try:
                    r = run_episode(sc, seed=seed)
                except Exception as exc:  # report, keep benchmarking the others
                    outcomes.append(f"error: {type(exc).__name__}")
                    continue
                walls.append(time.perf_counter() - t0)
                sims.append(r.metrics.navigation_time_s)
                outcomes.append(r.metrics.outcome)
            if not walls:
                rows.append((strategy, policy, float("nan"), float("nan"), float("nan"), outcomes))
                continue
            wall = statistics.median(walls)
            sim = statistics.median(sims)
            ratio = statistics.median(s / w for s, w in zip(sims, walls, strict=True))
            rows.append((strategy, policy, wall, sim, ratio, outcomes))
    print(f"home map, {args.seeds} seeds, medians")
    print(f"{'strategy':16} {'policy':7} {'wall s':>8} {'sim s':>7} {'speed-up':>9}  outcomes")
    for strategy, policy, wall, sim, ratio, outcomes in rows:
        counts = {o: outcomes.count(o) for o in sorted(set(outcomes))}
        print(f"{strategy:16} {policy:7} {wall:8.3f} {sim:7.1f} {ratio:8.0f}x  {counts}")


if __name__ == "__main__":
    main()
