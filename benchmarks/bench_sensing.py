"""The cost of realism: a control step with the robot's own senses against one told the truth.

    .venv/bin/python benchmarks/bench_sensing.py [--seeds 10] [--config default] [--lidar lds-01]

Episodes of the paper scenario (the home map, two shuttling movers) with ``sensing: ground-truth``
and ``sensing: lidar`` (the preset's 360-beam scan at its rate, odometry with the ``typical``
motion noise, scan-to-map localisation, tracking, the rolling local grid), the same seeds, the two
interleaved seed by seed in one process. Every control step is timed on its own with
``time.thread_time_ns`` (thread CPU time: a shared machine's other load does not count), in three
parts:

* **perceive** -- :meth:`Episode._perceive`: the truth's distances and movers, or (LiDAR) a scan
  when one is due -- ray cast, noise, localisation, tracking, local grid -- and the pose estimate;
* **decide** -- the navigator: waypoint, prediction, the DWA's rollouts and critics, the weights;
* **step** -- the rest of :meth:`Episode.step`: actuation (motion noise, encoders, odometry), the
  movers, the collision check, the log.

Reported per sensing mode: median and 99th percentile of each part and of the whole step over all
steps of all episodes, and the steps that took a scan apart (a scan comes every second step at
5 Hz). Issue 23's target for the LiDAR robot: a whole step <= 2 ms median and <= 5 ms p99 on one
core. Numba compilation happens before timing (one short episode of each mode).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from homenav.sim import Episode, Scenario
from homenav.sim.presets import apply_config


def timed_episode(scenario: Scenario, seed: int) -> dict[str, np.ndarray]:
    """Per step of one episode: thread CPU ns of perceive, decide and the rest, and whether a scan
    was taken."""
    ep = Episode(scenario, seed)
    ep.reset()
    tick = time.thread_time_ns
    rows = []
    while not ep.done:
        t0 = tick()
        p = ep._perceive()
        t1 = tick()
        ep.decide()
        t2 = tick()
        ep.step()
        t3 = tick()
        scanned = ep.sensing is not None and p.scan is not None and p.scan.time_s == (ep.steps - 1) * ep.dt_s
        rows.append((t1 - t0, t2 - t1, t3 - t2, scanned))
    a = np.array(rows, dtype=np.int64).reshape(-1, 4)
    return {"perceive": a[:, 0], "decide": a[:, 1], "step": a[:, 2], "scan": a[:, 3].astype(bool)}


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--config", default="default")
    ap.add_argument("--lidar", default="lds-01")
    args = ap.parse_args()
    base = apply_config(Scenario(), args.config)
    modes = {"ground-truth": base,
             "lidar": dataclasses.replace(base, sensing={"mode": "lidar", "lidar": args.lidar})}
    for s in modes.values():
        timed_episode(dataclasses.replace(s, time_limit_s=2.0), 0)  # compile, untimed
    acc: dict[str, list] = {m: [] for m in modes}
    outcomes: dict[str, list] = {m: [] for m in modes}
    for seed in range(args.seeds):
        for m, s in modes.items():  # interleaved: a slow phase of the machine hits both
            acc[m].append(timed_episode(s, seed))
            outcomes[m].append(seed)
    print(f"paper scenario, config {args.config}, {args.seeds} seeds, LiDAR {args.lidar}; "
          "thread CPU time per control step, ms (median / p99)\n")
    head = ["sensing", "steps", "perceive", "decide", "step rest", "whole step", "whole step (scan steps)"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    base_med = None
    for m in modes:
        cat = {k: np.concatenate([e[k] for e in acc[m]]) for k in ("perceive", "decide", "step", "scan")}
        whole = cat["perceive"] + cat["decide"] + cat["step"]

        def cell(ns: np.ndarray) -> str:
            return f"{np.median(ns) / 1e6:.3f} / {np.percentile(ns, 99) / 1e6:.3f}" if len(ns) else "-"

        med = float(np.median(whole))
        base_med = base_med or med
        cells = [m, str(len(whole)), cell(cat["perceive"]), cell(cat["decide"]), cell(cat["step"]),
                 cell(whole) + f" ({med / base_med:.2f}x)", cell(whole[cat["scan"]])]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
