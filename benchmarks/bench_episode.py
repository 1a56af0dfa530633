"""Whole navigation episodes on the home map: wall time vs simulated time, per configuration.

One episode = planning plus every control step (perception, waypoint choice, weights, DWA, motion,
collision checks) until the goal, a collision or the 60 s limit: ``run_episode`` on the paper's
scenario (two moving obstacles), timed from the call to its return. For each strategy x policy,
seeds 0..N-1 (the same seeds for every configuration) give the medians of wall time, time per
control step, planning time and simulated time; ``speed-up`` = simulated / wall time per episode
(median and the slowest episode; issue 4 asks >= 50x for every configuration), and ``wall vs
paper`` = the configuration's median wall time over that of the paper's method (look-ahead + fuzzy)
in the same process. Each configuration runs one untimed short episode first (numba kernels are
loaded from the on-disk cache, policies set up).

Run: ``.venv/bin/python benchmarks/bench_episode.py [--seeds N]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

from homenav.sim import Scenario, run_episode

STRATEGIES = ("all-jump-points", "look-ahead", "fixed-interval")
POLICIES = ("fixed", "fuzzy", "pso")
TARGET = 50.0


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    base = Scenario()
    rows = []
    t_all = time.perf_counter()
    for strategy in STRATEGIES:
        for policy in POLICIES:
            sc = dataclasses.replace(base, strategy=strategy, policy=policy)
            run_episode(dataclasses.replace(sc, time_limit_s=1.0))  # warm-up, untimed
            walls, sims, steps_ms, plans_ms, ratios, outcomes = [], [], [], [], [], []
            for seed in range(args.seeds):
                t0 = time.perf_counter()
                r = run_episode(sc, seed=seed)
                wall = time.perf_counter() - t0
                m = r.metrics
                walls.append(wall)
                sims.append(m.navigation_time_s)
                steps_ms.append(1e3 * wall / max(1, m.steps))
                plans_ms.append(1e3 * m.plan_time_s)
                ratios.append(m.navigation_time_s / wall)
                outcomes.append(m.outcome)
            rows.append({
                "strategy": strategy, "policy": policy, "wall": statistics.median(walls),
                "step_ms": statistics.median(steps_ms), "plan_ms": statistics.median(plans_ms),
                "sim": statistics.median(sims), "ratio": statistics.median(ratios), "worst": min(ratios),
                "outcomes": {o: outcomes.count(o) for o in sorted(set(outcomes))},
            })
    total = time.perf_counter() - t_all
    ref = next(r["wall"] for r in rows if r["strategy"] == "look-ahead" and r["policy"] == "fuzzy")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"home map, paper scenario (2 moving obstacles, 60 s limit), seeds 0..{args.seeds - 1}, medians; "
          f"{total:.0f} s in all, load average {load:.1f}\n")
    print("| strategy | policy | wall s | ms / step | plan ms | sim s | speed-up (median) | "
          "speed-up (slowest episode) | wall vs paper | outcomes |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        counts = ", ".join(f"{k} {v}" for k, v in r["outcomes"].items())
        print(f"| {r['strategy']} | {r['policy']} | {r['wall']:.3f} | {r['step_ms']:.2f} | "
              f"{r['plan_ms']:.3f} | {r['sim']:.1f} | {r['ratio']:.0f}x | {r['worst']:.0f}x | "
              f"{r['wall'] / ref:.2f} | {counts} |")
    worst = min(r["worst"] for r in rows)
    verdict = "met" if worst >= TARGET else "NOT met"
    print(f"\ntarget >= {TARGET:.0f}x faster than simulated time for every episode: {verdict} "
          f"(slowest episode {worst:.0f}x)")


if __name__ == "__main__":
    main()
