"""Global planner speed and memory: homenav's JPS beside a native C++ JPS and python-pathfinding's A*.

Run:  .venv/bin/python benchmarks/bench_search.py [--quick] [--warthog PATH] [--queries N] [--seed S]
          [--pf-queries M] [--no-probes] [--cold] [--cpu N | --no-pin]

The process pins itself to one CPU (and so the native peers it starts, which inherit the mask):
on a shared host two CPUs can run at different speeds, and an unpinned comparison measured
that difference.

Prints markdown tables (all times are thread CPU time, ``time.thread_time``; per query the least of
``--rounds`` interleaved rounds, default 3, 9 for the native comparison of part 1, then the
median over the queries):

1. JPS on every shared Moving AI map (a seeded sample of N ``.scen`` lines per map): homenav's
   ``jps`` (classic), ``jps`` with ``goal_shortcut=True`` (+S, warthog ``jps``'s rules) and with
   ``prune=True`` (+P: intermediate pruning + goal shortcut, warthog ``jps2``'s rules), per
   ``plan()`` call, their expansions, and - if ``--warthog`` names a built ``warthog-jps`` binary
   (ShortestPathLab's warthog, not part of homenav) - warthog's ``jps`` and ``jps2`` on exactly the
   same lines (its own per-query ``nanos``, least of the rounds, then the median), with the ratios;
   then the kernel speed: one ``plan_many`` batch over the same lines on the batch's own clock
   (mean per query) beside warthog's mean of its per-query least over the runs. Beside them the
   native figures quoted in the project's issue 12 (**not run here**). Every cost is checked
   against the scenario's optimal length.
2. The per-map table of all planners on the home map and five maps (as before) with
   python-pathfinding's A* on the first M queries, and the speed-up over it.
3. Python overhead of one ``plan()`` call beyond the kernel: ``plan()`` minus the batch's per-query
   time on the same queries, on the home map and on den312d.
   With ``--warthog-core`` (a built warthog-core ``warthog`` app), homenav's A* and Dijkstra
   beside its ``astar`` and ``dijkstra`` on the same lines (``--only astar``).
4. Scaling: 8room_000 blown up 2x and 4x (``np.kron``), the same lines scaled, homenav's JPS
   variants beside warthog's, and the growth exponent of time in the number of cells.
5. Memory and start-up, each in a fresh interpreter: bytes per cell of the workspace; RSS above an
   interpreter that imported numpy for a process that plans 100 JPS queries on a 512 x 512 map, on
   the ahead-of-time path (default) and on numba's JIT (``HOMENAV_JIT=1``); the process time of
   ``homenav plan --map home`` warm on both paths; with ``--cold``, also cold (an empty kernel cache:
   the AOT build, or numba's compile).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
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
from homenav.search import PLANNER_NAMES, core, make_planner, warmup

SCEN_FILES = [
    "dao/arena.map.scen", "dao/arena2.map.scen", "dao/den312d.map.scen", "dao/lak303d.map.scen",
    "mapf/room-32-32-4-random-1.scen", "mapf/room-64-64-8-random-1.scen", "maze/maze512-1-0.map.scen",
    "random/random512-10-0.map.scen", "room/8room_000.map.scen", "room/16room_000.map.scen",
    "room/32room_000.map.scen", "room/64room_000.map.scen", "street/Berlin_0_256.map.scen",
    "street/Berlin_0_512.map.scen",
]
PF_MAPS = ["room/8room_000.map.scen", "random/random512-10-0.map.scen", "maze/maze512-1-0.map.scen",
           "street/Berlin_0_512.map.scen", "dao/arena2.map.scen"]

#: Issue 12's native figures (µs per query, ranges over runs; warthog built -O3 on this class of
#: machine, 200 seeded lines per map). Reference numbers, NOT run by this script.
ISSUE_NATIVE_US = {
    "8room_000": ((492, 747), (350, 465)),
    "random512-10-0": ((477, 500), (328, 355)),
    "maze512-1-0": ((1539, 2750), (1518, 2717)),
    "arena2": ((8.1, 8.8), (7.7, 8.1)),
    "den312d": ((2.4, 2.5), (2.0, 2.1)),
    "Berlin_0_512": ((13.5, 14.2), (10.6, 10.9)),
}

SQRT2 = math.sqrt(2.0)


@dataclass
class Query:
    start: tuple[int, int]  # (row, col)
    goal: tuple[int, int]
    optimal: float | None
    tolerance: float = 1e-6
    line: str = ""


@dataclass
class Summary:
    """The numbers of one result (results themselves are dropped so that no path is built)."""

    found: bool
    cost_cells: float
    expanded: int
    touched: int


def med(xs):
    return statistics.median(xs) if len(xs) else float("nan")


def fmt_us(s):
    if not math.isfinite(s):
        return "-"
    us = s * 1e6
    return f"{us:.2f}" if us < 10 else f"{us:.1f}" if us < 1000 else f"{us:,.0f}"


def fmt_ratio(x):
    return "-" if not math.isfinite(x) else f"{x:.2f}" if x < 10 else f"{x:.0f}"


def print_table(headers, rows):
    print("| " + " | ".join(headers) + " |")
    print("|" + "|".join("---" for _ in headers) + "|")
    for r in rows:
        print("| " + " | ".join(str(c) for c in r) + " |")


# ------------------------------------------------------------------------------------------- queries
def scen_queries(rel: str, n: int, seed: int):
    root = shared_data_dir() / "movingai"
    path = root / rel
    lines = read_scen(path)
    grid = load_map(_map_of(path, lines))
    rng = np.random.default_rng(seed)
    idx = np.sort(rng.choice(len(lines), size=min(n, len(lines)), replace=False))
    text = path.read_text().splitlines()
    body = [t for t in text[1:] if t.strip()]
    return grid, [Query(lines[i].start_cell, lines[i].goal_cell, lines[i].optimal_length, lines[i].tolerance,
                        body[i]) for i in idx], text[0]


def _stem(rel: str) -> str:
    """A scenario file's map name (``room/8room_000.map.scen`` -> ``8room_000``)."""
    return Path(rel).name.replace(".map.scen", "").replace(".scen", "")


def _map_of(path: Path, lines):
    from homenav.maps import scen_map_path

    return scen_map_path(path, lines)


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
        if oracle.plan(grid, s, g).found:
            qs.append(Query(s, g, None))
    for q in qs:
        q.optimal = oracle.plan(grid, q.start, q.goal).cost_cells
    return grid, qs


# ------------------------------------------------------------------------------------------- timing
def time_planners(grid, queries, planners: dict, rounds: int):
    """Per planner: per-query least thread time over the rounds (planners interleaved per query),
    the batch's per-query time (least over rounds), expansions, and how many costs are optimal."""
    th = time.thread_time
    for p in planners.values():
        p.plan(grid, queries[0].start, queries[0].goal)
    per = {k: np.full((rounds, len(queries)), np.inf) for k in planners}
    batch = {k: math.inf for k in planners}
    starts = np.array([q.start for q in queries])
    goals = np.array([q.goal for q in queries])
    info = {}
    for r in range(rounds):
        for i, q in enumerate(queries):
            for k, p in planners.items():
                t0 = th()
                res = p.plan(grid, q.start, q.goal)
                per[k][r, i] = th() - t0
                if r == 0:
                    info.setdefault(k, []).append(
                        Summary(res.found, res.cost_cells, res.expanded, res.touched))
                del res
        for k, p in planners.items():
            t0 = th()
            p.plan_many(grid, starts, goals)
            batch[k] = min(batch[k], (th() - t0) / len(queries))
    out = {}
    for k in planners:
        res = info[k]
        ok = sum(bool(x.found and q.optimal is not None and abs(x.cost_cells - q.optimal) <= q.tolerance)
                 for x, q in zip(res, queries, strict=True))
        out[k] = {"plan": med(per[k].min(axis=0)), "per_query": per[k].min(axis=0), "batch": batch[k],
                  "expanded": med([x.expanded for x in res]), "touched": med([x.touched for x in res]),
                  "optimal": ok}
    return out


def run_warthog(binary: str, map_path: Path, header: str, queries, algs=("jps", "jps2")):
    """One run of each of warthog's ``algs`` (default its jps and jps2) on exactly these scenario
    lines: per query its own nanos (s), the expansions, and whether every cost equals the
    scenario's (warthog prints six significant digits)."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="bench-warthog-") as d:
        scen = Path(d) / "q.scen"
        scen.write_text(header + "\n" + "\n".join(q.line for q in queries) + "\n")
        for alg in algs:
            proc = subprocess.run([binary, "--alg", alg, "--scen", str(scen), "--map", str(map_path)],
                                  capture_output=True, text=True, check=False)
            rows = [ln.split("\t") for ln in proc.stdout.splitlines() if ln[:1].isdigit()]
            if proc.returncode != 0 or len(rows) != len(queries):
                raise RuntimeError(f"warthog {alg} failed on {map_path}: {proc.stderr[-500:]}")
            ok = all(abs(float(r[9]) - q.optimal) <= 1e-5 * max(1.0, q.optimal)
                     for r, q in zip(rows, queries, strict=True))
            out[alg] = {"time": np.array([int(r[7]) * 1e-9 for r in rows]),
                        "expanded": med([int(r[2]) for r in rows]), "optimal": ok}
    return out


def timer_cost(samples: int = 2001) -> float:
    """The median thread time of an empty timed region: what one ``th() - t0`` around a call adds
    to it (reading the thread's CPU clock is a system call, about 1 µs here), while warthog's own
    per-query clock sits inside its search."""
    th = time.thread_time
    d = []
    for _ in range(samples):
        t0 = th()
        d.append(th() - t0)
    return statistics.median(d)


def bench_native(args, n):
    print("\n## JPS on every shared Moving AI map, beside a native C++ JPS (warthog)\n")
    tc = timer_cost()
    print(f"{n} seeded lines per map (seed {args.seed}); µs per query: homenav thread CPU time of one "
          f"`plan()` call, warthog its own per-query nanos (wall time inside its process); per query the "
          f"least of {args.native_rounds} rounds (homenav's and warthog's rounds alternate), then the "
          "median over the queries, less the timer's own cost (an empty timed region, median of 2001: "
          f"{tc * 1e6:.2f} µs). `+S` = `goal_shortcut=True` (the successor rules of warthog's `jps`: a node "
          "that sees the goal in a successor direction has it as its only successor); `+P` = `prune=True` "
          "(intermediate pruning and the goal shortcut, JPS B+P: the rules of warthog's `jps2`)"
          + (". warthog run here (built -O3 outside the repository)." if args.warthog else
             "; warthog not run (no --warthog binary given)."))
    headers = ["map", "jps", "jps+S", "jps+P", "exp jps / +S / +P"]
    if args.warthog:
        headers += ["warthog jps", "warthog jps2", "exp w-jps / w-jps2", "jps / w-jps", "jps+S / w-jps",
                    "jps+P / w-jps", "jps+P / w-jps2"]
    headers += ["issue's native jps / jps2 (not run here)", "all optimal"]
    rows, summary, krows, ksummary, kstrict = [], [], [], [], []
    th = time.thread_time
    for rel in SCEN_FILES:
        path = shared_data_dir() / "movingai" / rel
        grid, qs, header = scen_queries(rel, n, args.seed)
        mpath = _map_of(path, read_scen(path))
        stem = _stem(rel)
        planners = {"jps": make_planner("jps"), "jps+S": make_planner("jps", goal_shortcut=True),
                    "jps+P": make_planner("jps", prune=True)}
        best = {k: np.full(len(qs), np.inf) for k in planners}
        wbest = {a: np.full(len(qs), np.inf) for a in ("jps", "jps2")}
        res, wres = {}, None
        starts = np.array([q.start for q in qs])
        goals = np.array([q.goal for q in qs])
        bmean = dict.fromkeys(planners, math.inf)
        wmean = dict.fromkeys(wbest, math.inf)
        # per round: each batch and warthog's mean of the run that follows it, for paired ratios
        bround = {k: [] for k in planners}
        wround = {a: [] for a in wbest}
        for p in planners.values():
            p.plan(grid, qs[0].start, qs[0].goal)
        for _ in range(args.native_rounds):
            for k, p in planners.items():
                # kernel speed: the same lines in one batch, in warthog's order, on the batch's own clock
                bround[k].append(p.plan_many(grid, starts, goals).time_s / len(qs))
                bmean[k] = min(bmean[k], bround[k][-1])
            for i, q in enumerate(qs):
                for k, p in planners.items():
                    t0 = th()
                    r = p.plan(grid, q.start, q.goal)
                    best[k][i] = min(best[k][i], th() - t0 - tc)
                    # keep the numbers, drop the result (a kept result's path is built by the next call)
                    res.setdefault(k, {})[i] = Summary(r.found, r.cost_cells, r.expanded, r.touched)
                    del r
            if args.warthog:
                wres = run_warthog(args.warthog, mpath, header, qs)
                for a in wbest:
                    wbest[a] = np.minimum(wbest[a], wres[a]["time"])
                    # the strictest figure for warthog: per query its least over the runs, then the
                    # mean (its per-query clock is wall time, which a busy shared core inflates)
                    wmean[a] = float(wbest[a].mean())
                    wround[a].append(float(wres[a]["time"].mean()))
        j, sc, p = med(best["jps"]), med(best["jps+S"]), med(best["jps+P"])
        ok = all(r.found and abs(r.cost_cells - q.optimal) <= q.tolerance
                 for k in planners for r, q in zip(res[k].values(), qs, strict=True))
        exp = {k: med([r.expanded for r in res[k].values()]) for k in planners}
        row = [stem, fmt_us(j), fmt_us(sc), fmt_us(p), " / ".join(f"{exp[k]:.0f}" for k in planners)]
        if args.warthog:
            wj, w2 = med(wbest["jps"]), med(wbest["jps2"])
            row += [fmt_us(wj), fmt_us(w2), f"{wres['jps']['expanded']:.0f} / {wres['jps2']['expanded']:.0f}",
                    fmt_ratio(j / wj), fmt_ratio(sc / wj), fmt_ratio(p / wj), fmt_ratio(p / w2)]
            ok = ok and wres["jps"]["optimal"] and wres["jps2"]["optimal"]
            summary.append((stem, j / wj, p / wj, p / w2, sc / wj))
        krow = [stem, fmt_us(bmean["jps"]), fmt_us(bmean["jps+S"]), fmt_us(bmean["jps+P"])]
        if args.warthog:
            pr = {(k, a): statistics.median(_pairs(bround[k], wround[a])) for k, a in
                  (("jps", "jps"), ("jps+S", "jps"), ("jps+P", "jps"), ("jps+P", "jps2"))}
            sp = _pairs(bround["jps+S"], wround["jps"])
            rs = [min(sp), max(sp)]
            krow += [fmt_us(wmean["jps"]), fmt_us(wmean["jps2"])] + [fmt_ratio(v) for v in pr.values()]
            krow += [f"{fmt_ratio(rs[0])}–{fmt_ratio(rs[1])}", fmt_ratio(bmean["jps+S"] / wmean["jps"]),
                     fmt_ratio(bmean["jps+P"] / wmean["jps2"])]
            ksummary.append((stem, pr["jps", "jps"], pr["jps+P", "jps"], pr["jps+P", "jps2"],
                             pr["jps+S", "jps"]))
            kstrict.append((stem, bmean["jps"] / wmean["jps"], bmean["jps+P"] / wmean["jps"],
                            bmean["jps+P"] / wmean["jps2"], bmean["jps+S"] / wmean["jps"]))
        krows.append(krow)
        ref = ISSUE_NATIVE_US.get(stem)
        row += [f"{ref[0][0]}–{ref[0][1]} / {ref[1][0]}–{ref[1][1]}" if ref else "-", "yes" if ok else "NO"]
        rows.append(row)
        print(f"  ({stem} done)", file=sys.stderr)
    print()
    print_table(headers, rows)
    if summary:
        print("\nTarget (issue 12): faster than warthog's jps on every map and within 1.2x of its jps2. "
              + _verdicts(summary))
    print("\n### Kernel speed: one `plan_many` batch over the same lines\n")
    print("Mean µs per query: homenav's batch over the map's lines in warthog's order, on the batch's own "
          "clock (thread CPU time read once around the compiled loop: no Python and no clock per query), "
          f"least of {args.native_rounds} rounds; warthog per query the least of its nanos over its "
          f"{args.native_rounds} runs, "
          "then the mean (stricter than the least of its runs' means: each query gets its best run). "
          "Means, not medians: a batch has one time. Ratios are paired: in each round, homenav's batch "
          "over the mean of warthog's run right after it, then the median over the rounds (a drift of "
          "the shared machine's speed slows both sides of a pair); beside them the range of the "
          "jps+S pairs and the strict ratios of the least figures.\n")
    kh = ["map", "jps batch", "jps+S batch", "jps+P batch"]
    if args.warthog:
        kh += ["warthog jps", "warthog jps2", "jps / w-jps", "jps+S / w-jps", "jps+P / w-jps",
               "jps+P / w-jps2", "jps+S / w-jps, range of pairs", "jps+S / w-jps, strict",
               "jps+P / w-jps2, strict"]
    print_table(kh, krows)
    if ksummary:
        print("\nBatch, paired medians: " + _verdicts(ksummary))
        print("\nBatch, strict (least of homenav's rounds / warthog's per-query least): "
              + _verdicts(kstrict))


def _pairs(ours, theirs) -> list[float]:
    """Per round, homenav's batch over the mean of warthog's run right after it."""
    return [b / w for b, w in zip(ours, theirs, strict=True)]


def _verdicts(summary) -> str:
    """How many maps meet each target; ``summary`` rows are (map, jps / w-jps, jps+P / w-jps,
    jps+P / w-jps2, jps+S / w-jps)."""
    n = len(summary)

    def count(i, limit):
        return f"{sum(row[i] < limit for row in summary)}/{n}"

    return (f"jps+P faster than warthog jps on {count(2, 1)} maps, within 1.2x of jps2 on "
            f"{count(3, 1.2001)}; "
            f"jps+S (warthog jps's rules) faster than warthog jps on {count(4, 1)}; classic jps faster than "
            f"warthog jps on {count(1, 1)}.")


def bench_native_astar(args, n):
    """homenav's A* and Dijkstra beside warthog-core's (``--warthog-core``) on the same lines."""
    print("\n## A* and Dijkstra beside warthog-core's\n")
    tc = timer_cost()
    print(f"A*: {n} seeded lines per map, Dijkstra every fourth of them (seed {args.seed}); µs per query as "
          "in the JPS table (homenav one `plan()` less the timer's cost, warthog its own nanos; least of "
          f"{args.rounds} rounds, then the median). Both 8-connected without corner cutting, Octile "
          "heuristic for A*; expansions beside each other.\n")
    rows, ratios, kratios = [], {"astar": [], "dijkstra": []}, {"astar": [], "dijkstra": []}
    th = time.thread_time
    for rel in SCEN_FILES:
        path = shared_data_dir() / "movingai" / rel
        grid, qs, header = scen_queries(rel, n, args.seed)
        mpath = _map_of(path, read_scen(path))
        stem = _stem(rel)
        row = [stem]
        ok_h = ok_w = True
        for alg, sub_qs in (("astar", qs), ("dijkstra", qs[::4])):
            p = make_planner(alg)
            p.plan(grid, sub_qs[0].start, sub_qs[0].goal)
            best = np.full(len(sub_qs), np.inf)
            wbest = np.full(len(sub_qs), np.inf)
            exp = []
            st = np.array([q.start for q in sub_qs])
            go = np.array([q.goal for q in sub_qs])
            bround, wround = [], []
            for r_ in range(args.rounds):
                bround.append(p.plan_many(grid, st, go).time_s / len(sub_qs))
                for i, q in enumerate(sub_qs):
                    t0 = th()
                    r = p.plan(grid, q.start, q.goal)
                    best[i] = min(best[i], th() - t0 - tc)
                    ok_h = ok_h and r.found and abs(r.cost_cells - q.optimal) <= q.tolerance
                    if r_ == 0:
                        exp.append(r.expanded)
                    del r
                w = run_warthog(args.warthog_core, mpath, header, sub_qs, algs=(alg,))
                wbest = np.minimum(wbest, w[alg]["time"])
                wround.append(float(w[alg]["time"].mean()))
                ok_w = ok_w and w[alg]["optimal"]
            h, wh = med(best), med(wbest)
            kb = statistics.median(_pairs(bround, wround))
            ratios[alg].append(h / wh)
            kratios[alg].append(kb)
            row += [fmt_us(h), fmt_us(wh), f"{med(exp):.0f} / {w[alg]['expanded']:.0f}", fmt_ratio(h / wh),
                    fmt_us(min(bround)), fmt_ratio(kb)]
        rows.append(row + [f"{'yes' if ok_h else 'NO'} / {'yes' if ok_w else 'NO'}"])
        print(f"  ({stem} done)", file=sys.stderr)
    print_table(["map", "astar", "warthog astar", "exp astar / w", "astar / w", "astar batch",
                 "astar batch / w (paired)", "dijkstra", "warthog dijkstra", "exp dijkstra / w",
                 "dijkstra / w", "dijkstra batch", "dijkstra batch / w (paired)",
                 "all optimal (homenav / warthog)"], rows)
    for alg, rs in ratios.items():
        ks = kratios[alg]
        print(f"\n{alg}: per call faster than warthog-core's on {sum(r < 1 for r in rs)}/{len(rs)} maps; "
              f"ratio median {statistics.median(rs):.2f}, range {min(rs):.2f}-{max(rs):.2f}. One batch "
              f"(mean per query, least of the rounds; ratio: per round the batch over warthog's mean of "
              f"the run after it, median over the rounds): faster on {sum(r < 1 for r in ks)}/{len(ks)}; "
              f"median {statistics.median(ks):.2f}, range {min(ks):.2f}-{max(ks):.2f}.")


def bench_scaling(args, n):
    """8room_000 blown up 1x, 2x, 4x (``np.kron``: 512, 1024, 2048 cells a side), the same n lines
    scaled: per-query time of homenav's JPS variants and warthog's, and how each grows with the
    number of cells."""
    from homenav.maps import GridMap
    from homenav.maps.movingai import write_map

    print("\n## Scaling: 8room_000 blown up (np.kron), the same lines scaled\n")
    rel = "room/8room_000.map.scen"
    base, qs, header = scen_queries(rel, n, args.seed)
    planners = {"jps": make_planner("jps"), "jps+S": make_planner("jps", goal_shortcut=True),
                "jps+P": make_planner("jps", prune=True)}
    algs = ("jps", "jps2") if args.warthog else ()
    rows, times = [], {}
    th = time.thread_time
    for k in (1, 2, 4):
        occ = np.kron(base.occupied, np.ones((k, k), dtype=bool))
        grid = GridMap(occ, base.resolution_m, name=f"8room_000 x{k}")
        scaled = [Query((q.start[0] * k, q.start[1] * k), (q.goal[0] * k, q.goal[1] * k), None) for q in qs]
        ref = [planners["jps"].plan(grid, q.start, q.goal).cost_cells for q in scaled]
        best = {name: np.full(len(scaled), np.inf) for name in planners}
        wbest = {a: np.full(len(scaled), np.inf) for a in algs}
        agree = True
        with tempfile.TemporaryDirectory(prefix="bench-scaling-") as d:
            mpath = Path(d) / f"8room_x{k}.map"
            write_map(mpath, grid)
            lines = []
            for q, c in zip(scaled, ref, strict=True):
                q.optimal, q.tolerance = c, 1e-6 * max(1.0, c)
                lines.append(f"0\t{mpath.name}\t{occ.shape[1]}\t{occ.shape[0]}\t{q.start[1]}\t{q.start[0]}\t"
                             f"{q.goal[1]}\t{q.goal[0]}\t{c:.8f}")
                q.line = lines[-1]
            for _ in range(args.rounds):
                for i, q in enumerate(scaled):
                    for name, p in planners.items():
                        t0 = th()
                        r = p.plan(grid, q.start, q.goal)
                        best[name][i] = min(best[name][i], th() - t0)
                        agree = agree and abs(r.cost_cells - q.optimal) <= q.tolerance
                        del r
                if algs:
                    w = run_warthog(args.warthog, mpath, "version 1", scaled)
                    for a in algs:
                        wbest[a] = np.minimum(wbest[a], w[a]["time"])
                        agree = agree and w[a]["optimal"]
        t = {name: med(v) for name, v in {**best, **{"w-" + a: wb for a, wb in wbest.items()}}.items()}
        times[k] = t
        ratios = [fmt_ratio(t["jps+S"] / t["w-jps"]), fmt_ratio(t["jps+P"] / t["w-jps2"])] if algs else []
        rows.append([f"{occ.shape[0]} x {occ.shape[1]}"] + [fmt_us(v) for v in t.values()] + ratios
                    + ["yes" if agree else "NO"])
        print(f"  (x{k} done)", file=sys.stderr)
    names = list(times[1])
    rows.append(["growth exponent (time ~ cells^e, 512 -> 2048)"]
                + [f"{math.log(times[4][m] / times[1][m]) / math.log(16):.2f}" for m in names]
                + (["", ""] if algs else []) + [""])
    print(f"{len(qs)} seeded lines of 8room_000 (seed {args.seed}), coordinates scaled with the map; µs per "
          "query (homenav one `plan()`, warthog its own nanos), per query the least of "
          f"{args.rounds} rounds, then the median; costs of all equal homenav jps's (itself optimal).\n")
    print_table(["map"] + [("warthog " + m[2:]) if m.startswith("w-") else m for m in names]
                + (["jps+S / w-jps", "jps+P / w-jps2"] if algs else []) + ["costs agree"], rows)


def bench_all_planners(args, n, n_pf):
    print("\n## All planners, and python-pathfinding's A* on the same queries\n")
    grid, qs = home_queries(max(n // 2, 10), args.seed)
    maps = [("home (40 x 40; optimum = Dijkstra's cost)", grid, qs)]
    for rel in PF_MAPS:
        g, q, _ = scen_queries(rel, n, args.seed)
        maps.append((Path(rel).name.replace(".map.scen", ""), g, q))
    for label, grid, qs in maps:
        planners = {name: make_planner(name) for name in PLANNER_NAMES}
        planners["jps+P"] = make_planner("jps", prune=True)
        planners["adaptive-jps+P"] = make_planner("adaptive-jps", prune=True)
        t = time_planners(grid, qs, planners, 1)
        pf = run_pathfinding(grid, qs[:n_pf]) if n_pf else None
        print(f"\n### {label} ({grid.rows} x {grid.cols}, {len(qs)} queries; pathfinding on {n_pf})\n")
        rows = []
        for k, r in t.items():
            speed = med(pf["wall"]) / med(r["per_query"][:n_pf]) if pf else float("nan")
            rows.append([k, fmt_us(r["plan"]), fmt_us(r["batch"]), f"{r['expanded']:.0f}",
                         f"{r['touched']:.0f}", f"{r['optimal']}/{len(qs)}", fmt_ratio(speed)])
        if pf:
            rows.append(["python-pathfinding A*", fmt_us(med(pf["wall"])), "-", f"{med(pf['expanded']):.0f}",
                         "-", f"{pf['matched']}/{n_pf}", "1"])
        print_table(["planner", "plan() µs (median)", "batch µs/query (mean)", "median expanded",
                     "median touched", "optimal", "speed-up vs pathfinding A*"], rows)


def run_pathfinding(grid, queries):
    from pathfinding.core.diagonal_movement import DiagonalMovement
    from pathfinding.core.grid import Grid
    from pathfinding.finder.a_star import AStarFinder

    pg = Grid(matrix=(~grid.occupied).astype(np.int8))
    finder = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle)
    wall, runs, matched = [], [], 0
    for q in queries:
        pg.cleanup()
        pg.dirty = False  # the O(cells) reset is kept outside the timing, which favours pathfinding
        s = pg.node(q.start[1], q.start[0])
        g = pg.node(q.goal[1], q.goal[0])
        t0 = time.thread_time()
        path, n = finder.find_path(s, g, pg)
        wall.append(time.thread_time() - t0)
        runs.append(n)
        steps = zip(path, path[1:], strict=False)
        cost = sum(SQRT2 if (a.x != b.x and a.y != b.y) else 1.0 for a, b in steps)
        matched += bool(path) and q.optimal is not None and abs(cost - q.optimal) <= max(q.tolerance, 1e-6)
    return {"wall": wall, "expanded": runs, "matched": matched}


def bench_overhead(args):
    print("\n## Python overhead of one plan() call beyond the kernel\n")
    print("Mean per query over the same queries: `plan()` in a loop (results dropped at once, when the "
          "next call reuses the result object, or kept in a list: each a new object, its paths not "
          "built, the kernel having written its chain to the workspace's arena), one "
          "`plan_many` call, the compiled search called directly from a Python loop with the same "
          "arguments `plan()` passes it (so `plan()` minus it is the Python of `plan()`), and the search "
          "time the kernel measures itself (`time_s`). Least of 7 rounds of the whole set.\n")
    rows = []
    data = shared_data_dir() / "movingai" / "dao/den312d.map.scen"
    cases = [("home", *home_queries(200, args.seed))]
    if data.is_file():
        g, q, _ = scen_queries("dao/den312d.map.scen", 200, args.seed)
        cases.append(("den312d", g, q))
    th = time.thread_time
    for label, grid, qs in cases:
        starts = np.array([q.start for q in qs])
        goals = np.array([q.goal for q in qs])
        pairs = [(q.start, q.goal) for q in qs]
        for name, params in (("jps", {}), ("jps", {"prune": True}), ("adaptive-jps", {})):
            p = make_planner(name, **params)
            plan = p.plan
            plan(grid, *pairs[0])
            drop, keep, batch, direct = math.inf, math.inf, math.inf, math.inf
            # the compiled kernel plan() runs for these settings
            v = core.kernel_variant(p._call.cc, False)
            kernel, ws, call = core._entry[v] or core._entry_point(v), core.workspace(grid), p._call
            args4 = [(int(s[0]), int(s[1]), int(g[0]), int(g[1])) for s, g in pairs]
            for _ in range(7):
                ws.last = None
                mem, cfg = ws.mem, call.cfg.ctypes.data
                t0 = th()
                for a in args4:
                    # as plan() does, a full chain arena is replaced, so the kernel writes every chain
                    if kernel(mem, cfg, 0, a[0], a[1], a[2], a[3])[6] < 0:
                        ws.arena = np.empty_like(ws.arena)
                direct = min(direct, (th() - t0) / len(pairs))
                t0 = th()
                for s, g in pairs:
                    plan(grid, s, g)
                drop = min(drop, (th() - t0) / len(pairs))
                kept = []
                t0 = th()
                for s, g in pairs:
                    kept.append(plan(grid, s, g))
                keep = min(keep, (th() - t0) / len(pairs))
                t0 = th()
                p.plan_many(grid, starts, goals)
                batch = min(batch, (th() - t0) / len(pairs))
            label_p = name + ("+P" if params else "")
            # the kernel's own clock (wall time: per query the least of 7 runs, then the mean)
            clock = statistics.mean(min(plan(grid, s, g).time_s for _ in range(7)) for s, g in pairs)
            rows.append([label, label_p, fmt_us(clock), fmt_us(batch), fmt_us(direct), fmt_us(drop),
                         fmt_us(drop - direct), fmt_us(drop - batch), fmt_us(drop - clock), fmt_us(keep),
                         fmt_us(keep - direct)])
    print_table(["map", "planner", "search µs (kernel's clock)", "batch µs/query", "compiled call µs",
                 "plan() µs (dropped)", "Python µs (plan() - compiled call)", "plan() - batch µs",
                 "plan() - kernel clock µs", "plan() µs (kept)", "Python µs (kept)"], rows)
    print("\nThe kernel's clock covers the search proper (not the call into the compiled module, its "
          "argument checks and views, nor the Python around it, nor its own two clock reads); the batch "
          "time includes the batch's own set-up (input checks, output arrays) spread over its queries "
          "but reads the clock only around the whole loop; the compiled call includes the per-query "
          "clock reads (each a system call) and the extension's argument conversion.")
    print("\nTarget (issue 12): at most 1 µs beyond the kernel on a small map.")
    call_floor, clock_pair = call_floor_us()
    print(f"\nThe floor of any one call: an empty compiled function (numba, JIT) with the kernel's "
          f"arguments (a byte array, six integers; a 9-tuple back) costs {call_floor:.2f} µs to call from "
          f"Python, and the two reads of the thread CPU clock that time a query {clock_pair:.2f} µs "
          "(system calls). A native query shorter than these plus the kernel's own time cannot be "
          "matched one `plan()` call at a time (warthog's on arena: about 0.3 µs; den312d and the mapf "
          "rooms, 4-8 µs, where the kernel alone is level with it); `plan_many` is the like-for-like "
          "comparison there.")


def call_floor_us(rounds: int = 9, n: int = 20000) -> tuple[float, float]:
    """Median µs of one call of an empty compiled function with the kernel's argument types, and of
    one pair of thread-CPU clock reads (thread CPU time)."""
    import numba

    @numba.njit(cache=False)
    def empty(mem, a, b, c, d, e, f):
        return 1, 0, 0, 0, 0, 0, 0, 0, 0

    mem = np.zeros(4096, np.uint8)
    empty(mem, 1, 2, 3, 4, 5, 6)
    th = time.thread_time
    calls = []
    for _ in range(rounds):
        t0 = th()
        for _ in range(n):
            empty(mem, 1, 2, 3, 4, 5, 6)
        calls.append((th() - t0) / n)
    return statistics.median(calls) * 1e6, timer_cost() * 1e6


PROBE = r"""
import json, resource, sys, time
def rss(key):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
import numpy as np
base = rss("VmRSS")
t0 = time.process_time()
from homenav.maps import load_map, read_scen
from homenav.search import make_planner, core
path, scen = sys.argv[1], sys.argv[2]
grid = load_map(path)
qs = read_scen(scen)[:100]
p = make_planner("jps")
for q in qs:
    p.plan(grid, q.start_cell, q.goal_cell)
ws = core.workspace(grid)
print(json.dumps({"base": base, "peak": rss("VmHWM"), "final": rss("VmRSS"),
                  "cpu_s": time.process_time() - t0, "kernels": core.kernels().__name__,
                  "bytes_per_cell": ws.nbytes / grid.occupied.size, "numba": "numba" in sys.modules}))
"""

BASE = r"""
import json
def rss(key):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
import numpy as np
print(json.dumps({"peak": rss("VmHWM")}))
"""


def _child(code, argv, env):
    proc = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, env=env,
                          check=False)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-2000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _cli_cpu(env, runs=3):
    """Least user + system CPU seconds of ``homenav plan --map home`` over ``runs`` processes."""
    exe = Path(sys.executable).with_name("homenav")
    best = math.inf
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([str(exe), "plan", "--map", "home"], capture_output=True, env=env, check=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        best = min(best, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return best


def bench_memory(args):
    print("\n## Memory and start-up (fresh interpreters)\n")
    root = shared_data_dir() / "movingai" / "room"
    mb = 1024 * 1024
    env_aot = {k: v for k, v in os.environ.items() if k != "HOMENAV_JIT"}
    env_jit = dict(env_aot, HOMENAV_JIT="1")
    base = _child(BASE, [], env_aot)["peak"]
    rows = []
    for label, env in (("ahead-of-time module (default)", env_aot), ("numba JIT (HOMENAV_JIT=1)", env_jit)):
        r = _child(PROBE, [str(root / "8room_000.map"), str(root / "8room_000.map.scen")], env)
        rows.append([label, r["kernels"], "yes" if r["numba"] else "no", f"{r['bytes_per_cell']:.2f}",
                     f"{(r['peak'] - base) / mb:.1f}", f"{r['cpu_s']:.2f}"])
    print(f"Interpreter with numpy: peak RSS {base / mb:.1f} MB. A process loads 8room_000 (512 x 512) and "
          "plans its first 100 scenario lines with `jps`:\n")
    print_table(["kernels", "module", "numba imported", "workspace bytes / cell",
                 "peak RSS above python+numpy MB", "CPU s (imports + 100 plans)"], rows)
    print("\nTarget (issue 12): working memory <= 16 B per cell; <= 60 MB above python with numpy.")
    rows = [["warm: ahead-of-time module", f"{_cli_cpu(env_aot):.2f}"],
            ["warm: numba JIT, on-disk cache filled", f"{_cli_cpu(env_jit):.2f}"]]
    if args.cold:
        with tempfile.TemporaryDirectory(prefix="bench-kernels-") as d:
            cold = _cli_cpu(dict(env_aot, HOMENAV_KERNEL_DIR=d), runs=1)
            rows.append(["cold: ahead-of-time module built first (empty HOMENAV_KERNEL_DIR; incl. the build)",
                         f"{cold:.2f}"])
            rows.append(["cold: numba JIT compile (empty NUMBA_CACHE_DIR)",
                         f"{_cli_cpu(dict(env_jit, NUMBA_CACHE_DIR=d), runs=1):.2f}"])
    print("\n`homenav plan --map home`, process CPU time (user + system, least of 3 processes):\n")
    print_table(["case", "CPU s"], rows)
    print("\nTarget (issue 12): warm <= 0.5 s.")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="30 lines per map, 5 for pathfinding, 2 rounds")
    ap.add_argument("--queries", type=int, default=None, help="scen lines per map (default 200)")
    ap.add_argument("--pf-queries", type=int, default=None, help="python-pathfinding runs (default 20)")
    ap.add_argument("--rounds", type=int, default=None,
                    help="interleaved timing rounds (default 3; 9 for the native comparison)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--warthog", default=os.environ.get("WARTHOG_JPS"),
                    help="path of a built warthog-jps binary to run on the same lines (env WARTHOG_JPS)")
    ap.add_argument("--warthog-core", default=os.environ.get("WARTHOG_CORE"),
                    help="path of a built warthog-core `warthog` app (A*, Dijkstra; env WARTHOG_CORE)")
    ap.add_argument("--no-probes", action="store_true", help="skip the memory and start-up subprocesses")
    ap.add_argument("--cold", action="store_true", help="also time cold starts (builds the kernels; slow)")
    ap.add_argument("--only", choices=["native", "astar", "planners", "overhead", "memory", "scaling"],
                    default=None)
    ap.add_argument("--cpu", type=int, default=None,
                    help="CPU to pin this process and the native peers to (default: the last one allowed)")
    ap.add_argument("--no-pin", action="store_true", help="do not pin to one CPU")
    args = ap.parse_args(argv)
    pinned = None
    if not args.no_pin and hasattr(os, "sched_setaffinity"):
        # one CPU for both sides: the native peers' processes inherit the mask, so a busy sibling
        # thread of a shared core (which slowed one side by 50 % in a run here) slows both alike
        pinned = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {pinned})
    n = args.queries or (30 if args.quick else 200)
    n_pf = args.pf_queries if args.pf_queries is not None else (5 if args.quick else 20)
    # the native comparison gets more rounds: its small maps' batches last a millisecond, and
    # warthog's per-query clock is wall time, so a few rounds leave both at the mercy of a busy core
    args.native_rounds = args.rounds or (2 if args.quick else 9)
    args.rounds = args.rounds or (2 if args.quick else 3)
    from importlib.metadata import version

    from homenav.search import core

    t0 = time.perf_counter()
    warmup()
    print("# bench_search\n")
    pin = f" (pinned to CPU {pinned}, the native peers too)" if pinned is not None else ""
    print(f"python {sys.version.split()[0]}, numba {version('numba')}, kernels `{core.kernels().__name__}`, "
          f"{os.cpu_count()} CPUs{pin}, load average {os.getloadavg()[0]:.1f}, seed {args.seed}; kernel load "
          f"{time.perf_counter() - t0:.2f} s (not timed below)")
    have_data = (shared_data_dir() / "movingai").is_dir()
    if not have_data:
        print(f"\nshared data not found at {shared_data_dir()} (set HOMENAV_DATA); Moving AI parts skipped")
    if have_data and args.only in (None, "native"):
        bench_native(args, n)
    if have_data and args.warthog_core and args.only in (None, "astar"):
        bench_native_astar(args, n)
    if have_data and args.only in (None, "scaling"):
        bench_scaling(args, n)
    if args.only in (None, "overhead"):
        bench_overhead(args)
    if have_data and args.only in (None, "planners"):
        bench_all_planners(args, n, n_pf)
    if have_data and not args.no_probes and args.only in (None, "memory"):
        bench_memory(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
