"""The episode viewer: page size, time to write it, and time for headless Chromium to open it.

    .venv/bin/python benchmarks/bench_viewer.py [--repeats 5]

Pages: the home map's longest fixed-weight episode among seeds 0-9 (about 60 s) with and without
the DWA's samples (re-evaluated per step by the tests' helper, as the episode loop does not record
them yet), a three-run ``--compare`` page, and a 4096 x 4096-cell map (8room_000 from the shared
data, each cell blown up 8 x 8; a synthetic stand-in when the data is absent) that is shown
downsampled. Reported per page: bytes, median thread CPU time of ``write_viewer``, and the median
over ``--repeats`` opens of the time from navigation start to the page's first complete frame
(``homenavViewer.readyAtMs``: parsing, inflating the data, drawing), in wall milliseconds of the
browser (another process; the machine's load shows in it). The peer written from the same episode
in the same process is the GIF animation ``homenav navigate`` also writes; the ratio is its CPU
time over the viewer's.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from homenav.maps import GridMap
from homenav.plotting.navigation import save_animation
from homenav.plotting.viewer import run_from_episode, write_viewer
from homenav.sim import Scenario, run_episode

# the tests' DWA-sample helper and DevTools client
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from viewer_helpers import Chromium, dwa_samples, find_chromium  # noqa: E402


def cpu_median(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.thread_time()
        fn()
        times.append(time.thread_time() - t)
    return statistics.median(times)


def big_map() -> tuple[GridMap, str]:
    from homenav.maps.shared_data import shared_data_dir

    p = shared_data_dir() / "movingai" / "room" / "8room_000.map"
    if p.is_file():
        from homenav.maps import load_map

        g = load_map(str(p))
        occ = np.kron(g.occupied, np.ones((8, 8), dtype=bool))
        return GridMap(occ, 0.05, name="8room_000 x8"), "8room_000 x 8"
    rng = np.random.default_rng(0)
    return GridMap(rng.random((4096, 4096)) < 0.1, 0.05, name="random"), "random 10 % (no shared data)"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    sc = Scenario()
    grid = sc.load_grid()
    inflated = grid.inflated(sc.inflation_m)
    best = None
    for seed in range(10):
        r = run_episode(dataclasses.replace(sc, policy="fixed", policy_params={}), seed=seed)
        if best is None or len(r.log) > len(best.log):
            best = r
    r = best
    samples = dwa_samples(r)
    compare = [run_episode(dataclasses.replace(sc, policy=p, policy_params={}), seed=0)
               for p in ("fixed", "fuzzy", "pso")]
    big, big_name = big_map()
    tmp = Path(tempfile.mkdtemp(prefix="homenav-bench-viewer-"))
    pages = {
        f"home, {r.metrics.navigation_time_s:.0f} s, with DWA samples": (
            lambda p: write_viewer(p, [run_from_episode(r, samples=samples)], grid, inflated)),
        f"home, {r.metrics.navigation_time_s:.0f} s, no samples": (
            lambda p: write_viewer(p, [run_from_episode(r)], grid, inflated)),
        "home, --compare of 3 policies": (lambda p: write_viewer(p, compare, grid, inflated)),
        f"{big_name} ({big.rows} x {big.cols} cells), downsampled": (
            lambda p: write_viewer(p, [run_from_episode(r)], big)),
    }
    exe = find_chromium()
    browser = Chromium(exe) if exe else None
    rows = []
    try:
        for i, (name, write) in enumerate(pages.items()):
            path = tmp / f"page{i}.html"
            cpu = cpu_median(lambda write=write, path=path: write(path), args.repeats)
            size = path.stat().st_size
            opens = []
            if browser is not None:
                for _ in range(args.repeats):
                    browser.open(path)
                    browser.wait_for("window.homenavViewer && (homenavViewer.ready || homenavViewer.error)")
                    if browser.eval("homenavViewer.error"):
                        raise SystemExit(f"{name}: {browser.eval('homenavViewer.error')}")
                    opens.append(browser.eval("homenavViewer.readyAtMs"))
            rows.append((name, size, cpu, statistics.median(opens) if opens else float("nan")))
    finally:
        if browser is not None:
            browser.close()
    gif = tmp / "a.gif"
    gif_cpu = cpu_median(lambda: save_animation(grid, r, gif), max(1, args.repeats // 2))
    found = "found" if exe else "not found: open times not measured"
    print(f"episode: seed {r.seed}, {len(r.log)} steps, {sum(len(s.rollouts_xy_m) for s in samples):,} "
          f"DWA samples; {args.repeats} repeats; Chromium {found}\n")
    print("| page | bytes | write_viewer CPU ms | open in Chromium, ms to first frame |")
    print("|---|---|---|---|")
    for name, size, cpu, open_ms in rows:
        print(f"| {name} | {size:,} | {cpu * 1e3:.0f} | {open_ms:.0f} |")
    no_samples_cpu = rows[1][2]
    print(f"\npeer: the GIF animation of the same episode, {gif_cpu * 1e3:.0f} ms CPU "
          f"({gif.stat().st_size:,} bytes): {gif_cpu / no_samples_cpu:.1f}x the viewer page without samples")


if __name__ == "__main__":
    main()
