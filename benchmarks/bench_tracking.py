"""Mover tracking speed: thread CPU time of one ``Tracker.update`` on the home map, 360-beam scans.

Run: ``.venv/bin/python benchmarks/bench_tracking.py [--steps N] [--seed S] [--no-quality]``

The robot stands in the home map's large lower room (at (2.8, 2.0), heading +x) and scans 360
beams (1 degree, 8 m, 2 cm range noise, 10 % of the beams dropped); 0, 2 or 5 discs (r 0.2 m)
shuttle at 0.5-1.3 m/s on seeded straight lanes in that room, each lane at least 1 m long and
clear of the furniture by 0.3 m, of the robot by 0.6 m and of the other lanes by 0.5 m (discs do
not pass through each other; they do turn back at once at the lane ends, as the simulator's
movers do). All scans are cast first; then one tracker per mover count takes its scans, the
counts interleaved step by step in one thread, each update timed with ``time.thread_time_ns``.
Reported per mover count: median and 99th percentile of the update's CPU time (less the
timer's own cost, the median of empty timed regions, printed), the same for ``detect`` alone
(the map test and the compiled segmentation), the movers in view (3 returns or more) and the
confirmed tracks, on average. Target (issue): a median of at most 0.3 ms with 2 movers. A second
table gives the tracking quality of the same episodes (``tracking_quality`` after the first
second: CLEAR-MOT, docs/tracking.md). The kernels' plain-Python reference is timed on a few
scans for scale.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from homenav.maps import load_builtin
from homenav.maps.distance import segment_clearance_m, static_clearance_m
from homenav.maps.raycast import beam_angles, range_scan
from homenav.perception import tracking_kernels as K
from homenav.perception.tracking import Tracker, TrackerConfig, TruthStep, detect, tracking_quality

POSE = (2.8, 2.0, 0.0)
ROOM = (0.4, 5.0, 0.4, 4.0)  # x0, x1, y0, y1 of the lanes (the lower-left room)
DT = 0.1
MAX_RANGE = 8.0
ANGLES = beam_angles(360)
RADIUS = 0.2


def _lanes(grid, n: int, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray, float]]:
    out: list[tuple[np.ndarray, np.ndarray, float]] = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries % 2000 == 0:
            out = []  # a dead end: start over
        a = rng.uniform(ROOM[0::2], ROOM[1::2])
        b = rng.uniform(ROOM[0::2], ROOM[1::2])
        if np.hypot(*(b - a)) < 1.0 or min(static_clearance_m(grid, a), static_clearance_m(grid, b)) < 0.35:
            continue
        if segment_clearance_m(grid, a, b, cap_m=1.0) < 0.3:
            continue
        if _segment_distance(a, b, np.array(POSE[:2]), np.array(POSE[:2])) < 0.6:
            continue
        if any(_segment_distance(a, b, c, d) < 2 * RADIUS + 0.1 for c, d, _ in out):
            continue  # discs do not pass through each other (the simulator's movers would)
        out.append((a, b, float(rng.uniform(0.5, 1.3))))
    return out


def _segment_distance(a, b, c, d) -> float:
    """Least distance between segments a-b and c-d (0 if they cross)."""
    def cross(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    if cross(a, b, c) * cross(a, b, d) < 0 and cross(c, d, a) * cross(c, d, b) < 0:
        return 0.0

    def point(p, u, v):
        w = v - u
        t = min(1.0, max(0.0, float(np.dot(p - u, w) / max(np.dot(w, w), 1e-12))))
        return float(np.hypot(*(u + t * w - p)))

    return min(point(a, c, d), point(b, c, d), point(c, a, b), point(d, a, b))


def _state(lanes, t: float) -> tuple[np.ndarray, np.ndarray]:
    pos, vel = [], []
    for a, b, speed in lanes:
        length = float(np.hypot(*(b - a)))
        u = (b - a) / length
        s = (speed * t) % (2 * length)
        if s <= length:
            pos.append(a + u * s)
            vel.append(u * speed)
        else:
            pos.append(b - u * (s - length))
            vel.append(-u * speed)
    return np.array(pos).reshape(-1, 2), np.array(vel).reshape(-1, 2)


def _episode(grid, n: int, steps: int, seed: int):
    """Scans (points in beam order), truth steps and the movers in view per scan."""
    rng = np.random.default_rng(seed)
    lanes = _lanes(grid, n, rng)
    static = range_scan(grid, POSE, ANGLES, MAX_RANGE)
    scans, truth = [], []
    for k in range(steps):
        pos, vel = _state(lanes, k * DT)
        radii = np.full(len(pos), RADIUS)
        ranges = range_scan(grid, POSE, ANGLES, MAX_RANGE, pos, radii)
        seen = np.array([np.sum((alone < static) & (np.abs(alone - ranges) < 1e-9)) for alone in
                         (range_scan(grid, POSE, ANGLES, MAX_RANGE, pos[j:j + 1], radii[j:j + 1])
                          for j in range(len(pos)))], dtype=int)
        noisy = ranges + rng.normal(0.0, 0.02, len(ranges))
        keep = (ranges < MAX_RANGE) & (rng.random(len(ranges)) >= 0.1)
        a = ANGLES[keep] + POSE[2]
        scans.append(np.stack([POSE[0] + noisy[keep] * np.cos(a), POSE[1] + noisy[keep] * np.sin(a)], axis=1))
        truth.append(TruthStep(k * DT, pos, vel, np.arange(len(pos)), seen >= 3))
    return scans, truth


def _timer_cost_ns() -> float:
    ts = []
    for _ in range(2001):
        t0 = time.thread_time_ns()
        ts.append(time.thread_time_ns() - t0)
    return statistics.median(ts)


def _pct(values, p: float) -> float:
    return float(np.percentile(values, p))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400, help="scans per mover count (default 400)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-quality", action="store_true", help="skip the tracking-quality table")
    args = ap.parse_args()

    grid = load_builtin("home").grid
    counts = (0, 2, 5)
    cfg = TrackerConfig()
    episodes = {n: _episode(grid, n, args.steps, args.seed + n) for n in counts}
    # warm-up: compile or load the kernels, build the map's clearance index
    warm = Tracker(cfg)
    for k, pts in enumerate(episodes[2][0][:20]):
        warm.update(pts, POSE[:2], k * DT, grid)
    timer = _timer_cost_ns()
    trackers = {n: Tracker(cfg) for n in counts}
    upd: dict[int, list[float]] = {n: [] for n in counts}
    det: dict[int, list[float]] = {n: [] for n in counts}
    out: dict[int, list] = {n: [] for n in counts}
    for k in range(args.steps):
        for n in counts:
            pts = episodes[n][0][k]
            t0 = time.thread_time_ns()
            tracks = trackers[n].update(pts, POSE[:2], k * DT, grid)
            t1 = time.thread_time_ns()
            detect(pts, POSE[:2], grid, cfg)
            t2 = time.thread_time_ns()
            upd[n].append((t1 - t0 - timer) / 1e3)
            det[n].append((t2 - t1 - timer) / 1e3)
            out[n].append(tracks)

    print(f"home map {grid.shape}, robot at {POSE[:2]}, {len(ANGLES)} beams, {args.steps} scans per row, "
          f"timer cost {timer:.0f} ns (subtracted)\n")
    print("| movers | in view (mean) | confirmed tracks (mean) | update median µs | update p99 µs "
          "| detect median µs | detect p99 µs |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for n in counts:
        view = np.mean([int(s.visible.sum()) for s in episodes[n][1]])
        conf = np.mean([int(t.confirmed.sum()) for t in out[n]])
        print(f"| {n} | {view:.2f} | {conf:.2f} | {statistics.median(upd[n]):.1f} | {_pct(upd[n], 99):.1f} "
              f"| {statistics.median(det[n]):.1f} | {_pct(det[n], 99):.1f} |")

    # the plain-Python reference of the segmentation kernel, for scale (a few scans)
    pts = episodes[5][0][0]
    from homenav.maps.distance import static_clearance_many
    cand = static_clearance_many(grid, pts) > cfg.static_tolerance_m
    kargs = (cfg.angular_resolution_rad, cfg.range_sd_m, cfg.breakpoint_incidence_rad, cfg.min_points,
             cfg.min_radius_m, cfg.max_radius_m, cfg.default_radius_m, cfg.radius_sd_m,
             cfg.min_measurement_sd_m)
    buf, labels = np.empty((len(pts), K.N_FEATURES)), np.empty(len(pts), dtype=np.int64)
    kt, rt = [], []
    for _ in range(20):
        t0 = time.thread_time_ns()
        K.detect_kernel(pts, POSE[0], POSE[1], cand, *kargs, buf, labels)
        t1 = time.thread_time_ns()
        K.detect_reference(pts, POSE[:2], cand, *kargs)
        t2 = time.thread_time_ns()
        kt.append((t1 - t0 - timer) / 1e3)
        rt.append((t2 - t1 - timer) / 1e3)
    print(f"\nsegmentation + disc fit of one 5-mover scan: kernel {statistics.median(kt):.1f} µs, "
          f"plain-Python reference {statistics.median(rt):.0f} µs")

    if args.no_quality:
        return
    skip = int(round(1.0 / DT))
    print("\ntracking quality of the same episodes (after the first second; match 0.5 m):\n")
    print("| movers | pos err median cm | pos err p95 cm | vel err median m/s | vel err p95 m/s "
          "| missed / min | false / min | id switches | MOTA |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in counts[1:]:
        q = tracking_quality(episodes[n][1][skip:], out[n][skip:])
        print(f"| {n} | {100 * q.position_error_median_m:.2f} | {100 * q.position_error_p95_m:.2f} "
              f"| {q.velocity_error_median_mps:.3f} | {q.velocity_error_p95_mps:.3f} "
              f"| {q.missed_per_min:.1f} | {q.false_per_min:.1f} | {q.id_switches} | {q.mota:.3f} |")
    if not math.isfinite(q.mota):
        raise SystemExit("no mover was ever in view")


if __name__ == "__main__":
    main()
