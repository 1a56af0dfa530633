"""Planning from several threads on one shared map (a Dask worker's threads, a user's thread pool)
gives each thread the results it would get alone: every thread has its own search workspace."""

from __future__ import annotations

import functools
import sys
import threading

import numpy as np

from homenav.maps import GridMap
from homenav.search import make_planner


def _queries(free, rng, n):
    idx = rng.integers(len(free), size=(n, 2))
    return [(tuple(int(v) for v in free[a]), tuple(int(v) for v in free[b])) for a, b in idx]


def _run_interleaved(targets) -> None:
    """Run each callable in its own thread, switching threads as often as the interpreter allows."""
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=t) for t in targets]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)


def test_threads_sharing_a_map_get_their_own_results():
    rng = np.random.default_rng(7)
    occ = rng.random((64, 64)) < 0.2
    grid = GridMap(occ, 0.1)
    free = np.argwhere(~occ)
    planners = [make_planner("jps"), make_planner("astar"), make_planner("adaptive-jps")]
    work = [_queries(free, np.random.default_rng(k), 300) for k in range(4)]

    def run(queries, out):
        for i, (s, g) in enumerate(queries):
            out.append(planners[i % 3].plan(grid, s, g))  # lazy results, read after the others ran

    outs: list[list] = [[] for _ in work]
    _run_interleaved([functools.partial(run, q, o) for q, o in zip(work, outs, strict=True)])
    # the same queries alone, on a fresh copy of the map (its own workspace)
    alone = GridMap(occ.copy(), 0.1)
    for queries, got in zip(work, outs, strict=True):
        for i, ((s, g), r) in enumerate(zip(queries, got, strict=True)):
            ref = planners[i % 3].plan(alone, s, g)
            assert r.found == ref.found and r.cost_cells == ref.cost_cells
            assert np.array_equal(r.path, ref.path), (i, s, g)


def test_threads_running_batches_on_one_map_get_their_own_results():
    # batches long enough to outgrow their jump-point buffer (each overflow copies the chain from
    # the thread's own search tree) interleaved with single plan() calls on the same map
    rng = np.random.default_rng(11)
    occ = rng.random((80, 120)) < 0.15
    grid = GridMap(occ, 0.1)
    free = np.argwhere(~occ)
    jobs = []
    for k in range(4):
        r = np.random.default_rng(100 + k)
        jobs.append((free[r.integers(len(free), size=200)], free[r.integers(len(free), size=200)]))
    planner = make_planner("jps")
    outs: list = [None] * len(jobs)

    def run(k):
        starts, goals = jobs[k]
        planner.plan(grid, tuple(map(int, starts[0])), tuple(map(int, goals[-1])))
        outs[k] = planner.plan_many(grid, starts, goals)

    _run_interleaved([functools.partial(run, k) for k in range(len(jobs))])
    alone = GridMap(occ.copy(), 0.1)
    for (starts, goals), got in zip(jobs, outs, strict=True):
        ref = planner.plan_many(alone, starts, goals)
        assert got.offsets[-1] > 8 * len(starts)  # the first buffer (8 rows per query) overflowed
        assert np.array_equal(got.found, ref.found) and np.array_equal(got.cost_cells, ref.cost_cells)
        assert np.array_equal(got.offsets, ref.offsets) and np.array_equal(got.jump_points, ref.jump_points)
