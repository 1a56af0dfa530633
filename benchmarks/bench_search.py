"""Global planner speed: homenav's planners beside python-pathfinding's A* on the same queries.

Run:  .venv/bin/python benchmarks/bench_search.py [--quick] [--queries N] [--pf-queries M] [--seed S]

Prints markdown tables:

1. per map (the built-in home map: its default query + seeded random pairs; the 512 x 512 Moving AI
   maps 8room_000, random512-10-0, maze512-1-0, Berlin_0_512 and one small dao map: a seeded sample
   of their .scen lines), per planner: median wall time per ``plan()`` call, median search time
   (``PlanResult.time_s``), median expansions and touched cells, how many costs equal the file's
   optimal length; and python-pathfinding's A* (``DiagonalMovement.only_when_no_obstacle``, the
   same no-corner-cutting rule) on the first M of those queries, with the speed-up of each planner
   over it on exactly those M queries;
2. our JPS beside reference numbers of a native C++ JPS (NOT run here; measured on this class of
   machine and given in the project's issue), with the ratio;
3. JIT warm-up: a fresh interpreter's import time and first ``plan()`` call (numba compile) with an
   empty on-disk cache, and again with the cache filled;
4. memory above an interpreter that has imported numpy, for a 512 x 512 map, in two parts: the
   numba runtime (importing numba, and its JIT engine starting when the first cached kernel loads)
   and homenav's data (map + workspace + jump table + queries; also as a tracemalloc peak), plus
   homenav's modules and kernels and the process peak.

Timing notes: every planner runs once on each map before timing (building the per-map workspace,
which is reported as the first call). python-pathfinding's per-query grid reset (``cleanup()``,
O(cells)) and its Grid construction are kept outside its timing, which favours it. Queries are the
same for all planners; pathfinding's costs are checked against the scenario's optimal length.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from homenav.maps import load_builtin, load_map, read_scen
from homenav.maps.shared_data import shared_data_dir
from homenav.search import PLANNER_NAMES, make_planner, warmup

MOVINGAI_MAPS = [
    ("room/8room_000.map", "room/8room_000.map.scen"),
    ("random/random512-10-0.map", "random/random512-10-0.map.scen"),
    ("maze/maze512-1-0.map", "maze/maze512-1-0.map.scen"),
    ("street/Berlin_0_512.map", "street/Berlin_0_512.map.scen"),
    # the dao map closest in size (281 x 209) to the 247 x 167 one of the reference figure
    ("dao/arena2.map", "dao/arena2.map.scen"),
]

#: Native C++ JPS medians per query (seconds) quoted in the project's issue; not measured here.
REFERENCE_NATIVE_JPS_S = {
    "8room_000": (0.5e-3, "8room_000"),
    "random512-10-0": (0.5e-3, "random512-10-0"),
    "arena2": (13e-6, "a 247 x 167 dao map"),
}

SQRT2 = math.sqrt(2.0)


@dataclass
class Query:
    start: tuple[int, int]  # (row, col)
    goal: tuple[int, int]
    optimal: float | None
    tolerance: float = 1e-6


# ------------------------------------------------------------------------------------------- queries
def home_queries(n_random: int, seed: int):
    b = load_builtin("home")
    grid = b.grid
    start = tuple(int(v) for v in grid.world_to_cell(b.start_xy_m))
    goal = tuple(int(v) for v in grid.world_to_cell(b.goal_xy_m))
    qs = [Query(start, goal, None)]
    rng = np.random.default_rng(seed)
    free = np.argwhere(~grid.occupied)
    oracle = make_planner("dijkstra")
    while len(qs) < n_random + 1:
        a, c = free[rng.choice(len(free), 2, replace=False)]
        s, g = (int(a[0]), int(a[1])), (int(c[0]), int(c[1]))
        res = oracle.plan(grid, s, g)
        if res.found:
            qs.append(Query(s, g, None))
    for q in qs:  # Dijkstra is the optimality oracle on the home map
        q.optimal = oracle.plan(grid, q.start, q.goal).cost_cells
    return grid, qs


def scen_queries(map_rel: str, scen_rel: str, n: int, seed: int):
    root = shared_data_dir() / "movingai"
    grid = load_map(root / map_rel)
    lines = read_scen(root / scen_rel)
    rng = np.random.default_rng(seed)
    idx = np.sort(rng.choice(len(lines), size=min(n, len(lines)), replace=False))
    # shuffle the order of the timed queries so that the pathfinding subset (first M) spans buckets
    idx = idx[rng.permutation(len(idx))]
    return grid, [Query(lines[i].start_cell, lines[i].goal_cell, lines[i].optimal_length, lines[i].tolerance)
                  for i in idx]


# ------------------------------------------------------------------------------------------- running
def run_ours(grid, queries, name):
    planner = make_planner(name)
    t0 = time.perf_counter()
    planner.plan(grid, queries[0].start, queries[0].goal)  # builds the per-map workspace
    first = time.perf_counter() - t0
    wall, search, expanded, touched, matched = [], [], [], [], 0
    for q in queries:
        t0 = time.perf_counter()
        res = planner.plan(grid, q.start, q.goal)
        wall.append(time.perf_counter() - t0)
        search.append(res.time_s)
        expanded.append(res.expanded)
        touched.append(res.touched)
        ok = res.found and q.optimal is not None and abs(res.cost_cells - q.optimal) <= q.tolerance
        matched += bool(ok)
    return {"first": first, "wall": wall, "search": search, "expanded": expanded, "touched": touched,
            "matched": matched}


def run_pathfinding(grid, queries):
    from pathfinding.core.diagonal_movement import DiagonalMovement
    from pathfinding.core.grid import Grid
    from pathfinding.finder.a_star import AStarFinder

    pg = Grid(matrix=(~grid.occupied).astype(np.int8))
    finder = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle)
    wall, runs, matched = [], [], 0
    for q in queries:
        pg.cleanup()
        pg.dirty = False  # reset done above, outside the timing
        s = pg.node(q.start[1], q.start[0])
        g = pg.node(q.goal[1], q.goal[0])
        t0 = time.perf_counter()
        path, n = finder.find_path(s, g, pg)
        wall.append(time.perf_counter() - t0)
        runs.append(n)
        steps = zip(path, path[1:], strict=False)
        cost = sum(SQRT2 if (a.x != b.x and a.y != b.y) else 1.0 for a, b in steps)
        matched += bool(path) and q.optimal is not None and abs(cost - q.optimal) <= max(q.tolerance, 1e-6)
    return {"wall": wall, "expanded": runs, "matched": matched}


def med(xs):
    return statistics.median(xs) if xs else float("nan")


def fmt_ms(s):
    if not math.isfinite(s):
        return "-"
    ms = s * 1e3
    return f"{ms:.4f}" if ms < 0.1 else f"{ms:.3f}" if ms < 10 else f"{ms:.1f}"


def fmt_ratio(x):
    if not math.isfinite(x):
        return "-"
    return f"{x:.1f}x" if x < 10 else f"{x:.0f}x"


def bench_map(label, grid, queries, n_pf, planners):
    pf_q = queries[:n_pf]
    print(f"\n### {label} ({grid.rows} x {grid.cols}, {len(queries)} queries; pathfinding on {len(pf_q)})\n")
    pf = run_pathfinding(grid, pf_q) if pf_q else None
    headers = ["planner", "median ms/query", "median search ms", "median expanded", "median touched",
               "optimal", "first call ms", f"speed-up vs pathfinding A* ({len(pf_q)} q)"]
    rows, ours = [], {}
    for name in planners:
        r = run_ours(grid, queries, name)
        ours[name] = r
        speedup = med(pf["wall"]) / med(r["wall"][: len(pf_q)]) if pf else float("nan")
        rows.append([name, fmt_ms(med(r["wall"])), fmt_ms(med(r["search"])), f"{med(r['expanded']):.0f}",
                     f"{med(r['touched']):.0f}", f"{r['matched']}/{len(queries)}", fmt_ms(r["first"]),
                     fmt_ratio(speedup)])
    if pf:
        rows.append(["python-pathfinding A*", fmt_ms(med(pf["wall"])), "-", f"{med(pf['expanded']):.0f}", "-",
                     f"{pf['matched']}/{len(pf_q)}", "-", "1x"])
    print_table(headers, rows)
    return ours, pf


def print_table(headers, rows):
    print("| " + " | ".join(headers) + " |")
    print("|" + "|".join("---" for _ in headers) + "|")
    for r in rows:
        print("| " + " | ".join(str(c) for c in r) + " |")


# ------------------------------------------------------------------------------ JIT and memory probes
CHILD = r"""
import json, sys, time
def status(key):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
    return -1
t0 = time.perf_counter()
import numpy as np
base = status("VmRSS")
mode, map_path, sr, sc, gr, gc = sys.argv[1], sys.argv[2], *map(int, sys.argv[3:7])
parts = {}
if mode == "mem":  # numba's own import, before homenav's
    import numba
    parts["numba_import"] = status("VmRSS") - base
t1 = time.perf_counter()
import homenav.search as S
from homenav.maps import load_map
t2 = time.perf_counter()
out = {"import_s": t2 - t1}
if mode == "mem":
    parts["homenav_modules"] = status("VmRSS") - base - parts["numba_import"]
    out["loaded"] = [m for m in ("scipy", "scipy.ndimage", "matplotlib") if m in sys.modules]
if mode == "jit":
    p = S.make_planner("jps")
    grid = load_map(map_path)
    t = time.perf_counter(); S.warmup(); out["compile_s"] = time.perf_counter() - t
    for key in ("first_plan_s", "second_plan_s"):
        t = time.perf_counter(); p.plan(grid, (sr, sc), (gr, gc)); out[key] = time.perf_counter() - t
else:
    import tracemalloc
    from homenav.search import core
    import numpy as np
    before = status("VmRSS")
    core.turning_points(np.zeros((3, 2), dtype=np.int64))  # the first kernel: numba's JIT engine starts
    parts["numba_engine"] = status("VmRSS") - before
    before = status("VmRSS")
    S.warmup()
    parts["homenav_kernels"] = status("VmRSS") - before
    after_import = status("VmRSS")
    out["rss_parts"] = parts
    tracemalloc.start()
    grid = load_map(map_path)
    for name in ("jps", "adaptive-jps", "astar", "dijkstra"):
        S.make_planner(name).plan(grid, (sr, sc), (gr, gc))
    out["tracemalloc_peak"] = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    out["rss_base"] = base
    out["rss_imports"] = after_import - base
    out["rss_final"] = status("VmRSS") - base
    out["rss_peak"] = status("VmHWM") - base
print(json.dumps(out))
"""


def child(mode, map_path, q, cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    argv = [sys.executable, "-c", CHILD, mode, str(map_path), *map(str, (*q.start, *q.goal))]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, env=env, capture_output=True, text=True, check=False)
    total = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"probe failed:\n{proc.stderr}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process_s"] = total
    return out


def bench_jit_and_memory(map_path, q):
    print("\n### JIT warm-up (fresh interpreter; `jps` on 8room_000, one query)\n")
    with tempfile.TemporaryDirectory(prefix="homenav-numba-") as cache:
        cold = child("jit", map_path, q, cache)
        warm = child("jit", map_path, q, cache)
        mem = child("mem", map_path, q, cache)
    rows = []
    for label, r in (("empty numba cache (compile)", cold), ("on-disk cache filled", warm)):
        rows.append([label, f"{r['import_s']:.2f}", f"{r['compile_s']:.2f}", fmt_ms(r["first_plan_s"]),
                     fmt_ms(r["second_plan_s"]), f"{r['process_s']:.2f}"])
    print_table(["numba cache", "import homenav.search s", "warmup() s (compile or cache load)",
                 "first plan ms (incl. workspace)", "second plan ms", "whole process s"], rows)
    mb = 1024 * 1024
    p = mem["rss_parts"]
    runtime = p["numba_import"] + p["numba_engine"]
    data = mem["rss_final"] - mem["rss_imports"]
    print("\n### Memory, 512 x 512 map (8room_000), RSS above an interpreter with numpy imported\n")
    print_table(
        ["measure", "MB"],
        [["**numba runtime** (import numba + llvmlite; JIT engine start on the first cached kernel)",
          f"**{runtime / mb:.1f}**"],
         ["... import numba", f"{p['numba_import'] / mb:.1f}"],
         ["... JIT engine start (first kernel loaded from the on-disk cache)",
          f"{p['numba_engine'] / mb:.1f}"],
         ["homenav modules (import homenav.search + homenav.maps; numba itself imports scipy; loaded: "
          f"{', '.join(mem['loaded']) or 'no scipy / matplotlib'})", f"{p['homenav_modules'] / mb:.1f}"],
         ["homenav's remaining compiled kernels", f"{p['homenav_kernels'] / mb:.1f}"],
         ["**data**: map + workspace + jump table + jps/adaptive-jps/astar/dijkstra queries",
          f"**{data / mb:.1f}**"],
         ["... same, tracemalloc peak (Python + numpy allocations)", f"{mem['tracemalloc_peak'] / mb:.1f}"],
         ["total RSS after the queries", f"{mem['rss_final'] / mb:.1f}"],
         ["peak RSS (VmHWM)", f"{mem['rss_peak'] / mb:.1f}"],
         ["interpreter + numpy baseline RSS (for scale)", f"{mem['rss_base'] / mb:.1f}"]],
    )
    print(f"\nTarget: at most 50 MB above the interpreter with numpy. Data: {data / mb:.1f} MB "
          f"({'met' if data <= 50 * mb else 'NOT met'}); with the numba runtime the process is "
          f"{mem['rss_peak'] / mb:.1f} MB above it ({'met' if mem['rss_peak'] <= 50 * mb else 'NOT met'}: "
          f"numba's runtime alone is {runtime / mb:.1f} MB).")
    return cold, warm, mem


# ------------------------------------------------------------------------------------------------ main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer queries (a smoke run of about a minute)")
    ap.add_argument("--queries", type=int, default=None, help="scen lines per map (default 200, quick 30)")
    ap.add_argument("--pf-queries", type=int, default=None,
                    help="of those, how many python-pathfinding runs (default 20, quick 5)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-probes", action="store_true", help="skip the JIT and memory subprocesses")
    args = ap.parse_args(argv)
    n = args.queries or (30 if args.quick else 200)
    n_pf = args.pf_queries if args.pf_queries is not None else (5 if args.quick else 20)

    from importlib.metadata import version

    print("# bench_search\n")
    print(f"python {sys.version.split()[0]}, numba {version('numba')}, pathfinding "
          f"{version('pathfinding')}, {os.cpu_count()} CPUs, seed {args.seed}, "
          f"{n} queries per map ({n_pf} for python-pathfinding)")
    t0 = time.perf_counter()
    warmup()
    print(f"kernel warm-up in this process: {time.perf_counter() - t0:.2f} s (not in any timing below)")

    grid, qs = home_queries(n_random=max(n // 2, 10), seed=args.seed)
    bench_map("home (default query + random pairs; optimal = Dijkstra's cost)", grid, qs, n_pf, PLANNER_NAMES)

    data = shared_data_dir()
    if not (data / "movingai").is_dir():
        print(f"\nshared data not found at {data} (set HOMENAV_DATA); Moving AI maps skipped")
        return 0
    jps_median = {}
    probe_query = None
    for map_rel, scen_rel in MOVINGAI_MAPS:
        grid, qs = scen_queries(map_rel, scen_rel, n, args.seed)
        if probe_query is None:
            probe_query = qs[0]
        planners = [p for p in PLANNER_NAMES if p != "dijkstra"] + ["dijkstra"]
        ours, _ = bench_map(Path(map_rel).stem, grid, qs, n_pf, planners)
        jps_median[Path(map_rel).stem] = med(ours["jps"]["wall"])

    print("\n### JPS beside a native C++ JPS (reference numbers, not run here)\n")
    rows = []
    for stem, (ref, what) in REFERENCE_NATIVE_JPS_S.items():
        if stem in jps_median:
            ours = jps_median[stem]
            rows.append([stem, fmt_ms(ours), f"{fmt_ms(ref)} ({what})", f"{ours / ref:.1f}x"])
    print_table(["map", "homenav jps median ms/query", "reference native C++ JPS ms", "homenav / reference"],
                rows)
    print("\nTarget: within 2x of the native JPS. The dao reference is for a 247 x 167 map not in the shared "
          "data; arena2 (281 x 209) stands in for it.")

    if not args.no_probes:
        bench_jit_and_memory(data / "movingai" / MOVINGAI_MAPS[0][0], probe_query)
    return 0


if __name__ == "__main__":
    sys.exit(main())
