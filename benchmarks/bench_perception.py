"""Perception speed: a LiDAR scan, a local grid update and a localisation step, compiled vs reference.

    .venv/bin/python benchmarks/bench_perception.py [--reps 2000] [--reference-reps 10] [--ros-map PATH]

On the built-in ``home`` map (40 x 40 cells of 0.2 m) and on a larger ROS map (by default
``$HOMENAV_DATA/ros/aws_small_house/map.yaml``, 500 x 500 cells of 5 cm; skipped if absent), from
seeded poses with at least 0.3 m of clearance and two people near the robot, with the LDS-01
preset (360 beams):

* **scan** -- :meth:`homenav.perception.Lidar.scan` (ray cast, noise, the Scan), against a Lidar
  casting with the plain-Python :func:`~homenav.perception.lidar.exact_ranges_reference`;
* **local grid update** -- :meth:`homenav.perception.LocalGrid.update` (6 m window) on a robot
  moving 2 cm per scan (the window rolls), against ``LocalGrid(reference=True)``;
* **localisation step** -- :func:`homenav.perception.match_scan` from a prior 2 cm / 0.6 deg off,
  against :func:`~homenav.perception.localization.match_reference`.

Each call is timed on its own with ``time.thread_time_ns`` (thread CPU time); the compiled calls
and the reference calls are interleaved in one loop (a reference call every ``reps //
reference_reps`` compiled ones) so that a slow phase of a shared machine hits both. Reported:
median and p99 per call, the reference's median and the ratio of the medians, and the one-time
cost of the map's distance field (first localisation on a map). Numba compilation happens before
timing (a warm-up call each).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from pathlib import Path

import numpy as np

from homenav.maps import load_builtin, load_map
from homenav.maps.grid import GridMap
from homenav.perception import Lidar, LocalGrid, distance_field, match_scan
from homenav.perception.localization import match_reference


def _poses(grid: GridMap, n: int, seed: int) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(seed)
    free = np.argwhere(grid.distance_field_m() >= 0.3 + 1e-9)
    cells = free[rng.choice(len(free), size=n, replace=len(free) < n)]
    xy = grid.cell_to_world(cells)
    return [(float(x), float(y), float(rng.uniform(-math.pi, math.pi))) for x, y in xy]


def _p99(values: list[int]) -> float:
    return float(np.percentile(values, 99))


def bench_map(name: str, grid: GridMap, reps: int, reference_reps: int, seed: int) -> list[tuple]:
    poses = _poses(grid, 50, seed)
    people = [[(x + 0.8 * math.cos(t), y + 0.8 * math.sin(t)), (x - 0.6, y + 0.5)] for x, y, t in poses]
    radii = [0.2, 0.2]
    lidar, lidar_ref = Lidar("lds-01", seed), Lidar("lds-01", seed, reference=True)
    scans = [lidar.scan(grid, p, m, radii) for p, m in zip(poses, people, strict=True)]

    t0 = time.thread_time_ns()
    distance_field(grid)
    field_ms = (time.thread_time_ns() - t0) / 1e6

    grid_fast, grid_ref = LocalGrid(grid), LocalGrid(grid, reference=True)
    rng = np.random.default_rng(seed + 1)
    priors = [(x + rng.normal(0, 0.02), y + rng.normal(0, 0.02), t + rng.normal(0, 0.01))
              for x, y, t in poses]

    # warm up every kernel
    lidar.scan(grid, poses[0], people[0], radii)
    grid_fast.update(scans[0], poses[0])
    match_scan(grid, scans[0], priors[0])

    times: dict[str, list[int]] = {k: [] for k in ("scan", "scan_ref", "grid", "grid_ref", "loc", "loc_ref")}
    every = max(1, reps // max(reference_reps, 1))
    for i in range(reps):
        k = i % len(poses)
        pose = poses[k]
        moving = (pose[0] + 0.02 * (i % 25), pose[1], pose[2])  # 2 cm a scan: the window rolls
        t = time.thread_time_ns()
        lidar.scan(grid, pose, people[k], radii)
        times["scan"].append(time.thread_time_ns() - t)
        t = time.thread_time_ns()
        grid_fast.update(scans[k], moving)
        times["grid"].append(time.thread_time_ns() - t)
        t = time.thread_time_ns()
        match_scan(grid, scans[k], priors[k])
        times["loc"].append(time.thread_time_ns() - t)
        if reference_reps and i % every == 0 and len(times["loc_ref"]) < reference_reps:
            t = time.thread_time_ns()
            lidar_ref.scan(grid, pose, people[k], radii)
            times["scan_ref"].append(time.thread_time_ns() - t)
            t = time.thread_time_ns()
            grid_ref.update(scans[k], moving)
            times["grid_ref"].append(time.thread_time_ns() - t)
            t = time.thread_time_ns()
            match_reference(grid, scans[k], priors[k])
            times["loc_ref"].append(time.thread_time_ns() - t)
    rows = []
    steps = (("scan (360 beams)", "scan"), ("local grid update", "grid"), ("localisation step", "loc"))
    for label, key in steps:
        fast, ref = times[key], times[key + "_ref"]
        med = statistics.median(fast) / 1e3
        ref_med = statistics.median(ref) / 1e3 if ref else math.nan
        rows.append(f"| {name} | {label} | {med:.1f} | {_p99(fast) / 1e3:.1f} | {ref_med:,.0f} | "
                    f"{ref_med / med:,.0f}x | {len(fast)} / {len(ref)} |")
    rows.append(f"| {name} | distance field, once per map (ms) | {field_ms:,.1f} | | | | 1 |")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=2000, help="timed calls of each compiled step per map")
    ap.add_argument("--reference-reps", type=int, default=10, help="timed calls of each reference per map")
    ap.add_argument("--ros-map", default=None,
                    help="the larger map (default: HOMENAV_DATA's aws_small_house)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    maps: list[tuple[str, GridMap]] = [("home", load_builtin("home").grid)]
    path = Path(args.ros_map) if args.ros_map else Path(os.environ.get("HOMENAV_DATA", "../shared/data")) / \
        "ros" / "aws_small_house" / "map.yaml"
    if path.exists():
        ros = load_map(str(path))
        maps.append((f"{path.parent.name} ({ros.rows} x {ros.cols}, {ros.resolution_m:g} m)", ros))
    else:
        print(f"(no ROS map at {path}: skipped)")

    rows = []
    for name, grid in maps:
        rows += bench_map(name, grid, args.reps, args.reference_reps, args.seed)

    print("| map | step | median (us) | p99 (us) | Python reference median (us) | reference / compiled "
          "| calls (compiled / reference) |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for row in rows:
        print(row)
    print("\nthread CPU time per call (time.thread_time_ns); LDS-01 preset, two people in view")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
