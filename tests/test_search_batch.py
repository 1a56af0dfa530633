"""plan_many (the batch call), lazy results, and the workspace's memory per cell."""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError, QueryError
from homenav.maps.grid import GridMap
from homenav.search import MAX_BATCH, PLANNER_NAMES, PlanResult, make_planner, plan_many
from homenav.search.core import workspace
from homenav.search.layout import H_HPEAK
from search_helpers import queries

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _grid(seed: int = 0, shape=(30, 40), density: float = 0.3) -> GridMap:
    rng = np.random.default_rng(seed)
    return GridMap(rng.random(shape) < density, 0.5, name="rand")


def _pairs(grid: GridMap, n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    free = np.argwhere(~grid.occupied)
    return free[rng.integers(len(free), size=n)], free[rng.integers(len(free), size=n)]


@pytest.mark.parametrize(("name", "rules"), [(n, {}) for n in PLANNER_NAMES]
                         + [(n, {"prune": True}) for n in PLANNER_NAMES if "jps" in n]
                         + [(n, {"goal_shortcut": True}) for n in PLANNER_NAMES if "jps" in n])
def test_batch_equals_one_call_per_query(name, rules):
    grid = _grid()
    starts, goals = _pairs(grid, 40)
    params = rules
    planner = make_planner(name, **params)
    batch = planner.plan_many(grid, starts, goals)
    assert len(batch) == 40 and batch.offsets[0] == 0 and batch.offsets[-1] == len(batch.jump_points)
    for i, (s, g) in enumerate(zip(starts, goals, strict=True)):
        r = planner.plan(grid, tuple(int(v) for v in s), tuple(int(v) for v in g))
        assert batch.found[i] == r.found
        counts = (batch.expanded[i], batch.generated[i], batch.touched[i])
        assert counts == (r.expanded, r.generated, r.touched)
        if r.found:
            assert batch.cost_cells[i] == r.cost_cells
            assert batch.length_m[i] == pytest.approx(r.length_m)
            assert np.array_equal(batch.path(i), r.path)
            if "jps" in name:
                assert np.array_equal(batch.jumps(i), r.jump_points)
        else:
            assert math.isinf(batch.cost_cells[i]) and len(batch.jumps(i)) == 0 and len(batch.path(i)) == 0


@pytest.mark.parametrize("batch", [False, True])
def test_heap_and_chain_buffers_grow_on_demand(batch):
    # an open 120 x 120 map, the heap cut to 2 entries: every query outgrows it; 8-neighbour chains
    # of 300 queries outgrow the batch's first chain buffer (8 rows per query)
    grid = GridMap(np.zeros((120, 120), dtype=bool), 1.0)
    starts, goals = _pairs(grid, 300, seed=5)
    ws = workspace(grid)
    ws.heap = np.zeros(40, dtype=np.uint8)
    if batch:
        b = plan_many(grid, starts, goals, planner="dijkstra")
    else:
        rs = [make_planner("dijkstra").plan(grid, tuple(map(int, s)), tuple(map(int, g)))
              for s, g in zip(starts, goals, strict=True)]
        b = plan_many(grid, starts, goals, planner="dijkstra")
        assert [r.cost_cells for r in rs] == b.cost_cells.tolist()
    assert ws.heap.nbytes > 40
    d = np.abs(starts - goals)
    octile = d.max(axis=1) + (math.sqrt(2) - 1) * d.min(axis=1)
    assert np.allclose(b.cost_cells, octile)
    assert b.offsets[-1] > 8 * 300
    assert all(len(b.path(i)) == d[i].max() + 1 for i in range(300))


def test_batch_unreachable_and_empty():
    occ = np.zeros((7, 9), dtype=bool)
    occ[:, 4] = True
    grid = GridMap(occ, 1.0)
    b = plan_many(grid, [(3, 1), (0, 0)], [(3, 7), (6, 3)])
    assert b.found.tolist() == [False, True] and math.isinf(b.cost_cells[0])
    assert b.offsets.tolist()[:2] == [0, 0]
    e = plan_many(grid, np.zeros((0, 2), dtype=int), np.zeros((0, 2), dtype=int))
    assert len(e) == 0 and e.offsets.tolist() == [0]


@pytest.mark.parametrize(("starts", "goals", "match"), [
    ([(0, 0), (1, 1)], [(2, 2)], "differ in length: 2 starts, 1 goals"),
    ([(0, 0), (1, 9)], [(2, 2), (2, 2)], r"starts\[1\] \(row 1, col 9\) is outside the 7 x 9 map"),
    ([(0, 0), (1, 1)], [(2, 2), (-1, 0)], r"goals\[1\] \(row -1, col 0\) is outside"),
    ([(0, 0), (1, 1), (3, 4)], [(2, 2)] * 3, r"starts\[2\] \(row 3, col 4\) is in an obstacle 'walled'"),
    ([(0, 0)], [(0, 4)], r"goals\[0\] \(row 0, col 4\) is in an obstacle"),
    ([(0, 0, 1)], [(0, 1)], r"starts must be an \(n, 2\) array"),
    ([(0.5, 1)], [(0, 1)], "starts must hold integers"),
    (5, [(0, 1)], "sequences"),
])
def test_batch_bad_input_names_the_index(starts, goals, match):
    occ = np.zeros((7, 9), dtype=bool)
    occ[:, 4] = True
    grid = GridMap(occ, 1.0, name="walled")
    with pytest.raises(QueryError, match=match):
        make_planner("jps").plan_many(grid, starts, goals)


@SETTINGS
@given(queries(25), st.lists(st.sampled_from(["jps", "adaptive-jps", "astar", "dijkstra"]), min_size=2,
                             max_size=6))
def test_results_nobody_holds_may_be_reused_and_still_read_right(q, names):
    # plan() reuses the previous result object when its workspace alone holds it; a result read
    # straight after its call (the loop pattern that reuse serves) has its own query's values
    occ, s, t = q
    grid = GridMap(occ, 1.0)
    alone = {n: make_planner(n).plan(GridMap(occ, 1.0), s, t) for n in set(names)}
    planners = {n: make_planner(n) for n in set(names)}
    back = {n: make_planner(n).plan(GridMap(occ, 1.0), t, s) for n in set(names)}
    for i, n in enumerate(names):
        a, b = (s, t) if i % 2 == 0 else (t, s)
        want = alone[n] if i % 2 == 0 else back[n]
        cost = planners[n].plan(grid, a, b).cost_cells  # the result is dropped at once
        assert cost == want.cost_cells or (math.isinf(cost) and math.isinf(want.cost_cells))
        # its path read, then dropped: the next query's result, the other way, has its own path
        assert np.array_equal(planners[n].plan(grid, a, b).path, want.path)
        other = back[n] if i % 2 == 0 else alone[n]
        assert np.array_equal(planners[n].plan(grid, b, a).path, other.path)
        assert np.array_equal(planners[n].plan(grid, b, a).jump_points, other.jump_points)


def test_a_result_watched_by_a_weak_reference_is_not_reused():
    import gc
    import weakref

    grid = GridMap(np.zeros((30, 30), dtype=bool), 1.0)
    p = make_planner("jps")
    r = p.plan(grid, (0, 0), (29, 29))
    watched = weakref.ref(r)
    want = (r.cost_cells, r.expanded)
    del r
    gc.collect()
    other = p.plan(grid, (0, 0), (0, 29))
    seen = watched()
    assert other is not seen
    if seen is not None:  # still alive (the workspace held it): it kept its own query's values
        assert (seen.cost_cells, seen.expanded) == want and seen.path[-1].tolist() == [29, 29]


def test_batch_above_the_documented_limit_is_refused():
    grid = GridMap(np.zeros((2, 2), dtype=bool), 1.0)
    big = np.zeros((MAX_BATCH + 1, 2), dtype=np.int64)
    with pytest.raises(InvalidParameterError, match=f"at most {MAX_BATCH} queries"):
        plan_many(grid, big, big)


@SETTINGS
@given(queries(25), st.sampled_from([("jps", {}), ("jps", {"prune": True}), ("adaptive-jps", {}),
                                     ("astar", {}), ("dijkstra", {})]))
def test_results_stay_valid_while_later_queries_reuse_the_workspace(q, planner):
    # a kept result's chain is in the workspace's chain arena, which later queries do not touch;
    # its path and jump points are built from there when read
    occ, s, t = q
    grid = GridMap(occ, 1.0)
    name, params = planner
    p = make_planner(name, **params)
    kept = p.plan(grid, s, t)  # not looked at yet: its path is built when read, after the others
    fresh = make_planner(name, **params)
    for other in (p.plan(grid, t, s), fresh.plan(grid, s, s), p.plan_many(grid, [t], [s])):
        assert other is not None
    again = make_planner(name, **params).plan(grid, s, t)
    assert kept.found == again.found
    if kept.found:
        assert np.array_equal(kept.path, again.path) and np.array_equal(kept.jump_points, again.jump_points)
        assert kept.cost_cells == again.cost_cells and kept.time_s > 0


def test_lazy_result_is_a_plan_result():
    grid = _grid(3)
    s, g = (tuple(int(v) for v in x[0]) for x in _pairs(grid, 1, seed=3))
    r = make_planner("jps").plan(grid, s, g)
    assert isinstance(r, PlanResult) and dataclasses.is_dataclass(r)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.cost_cells = 1.0  # type: ignore[misc]
    d = {f.name: getattr(r, f.name) for f in dataclasses.fields(r)}
    copy = pickle.loads(pickle.dumps(r))
    assert type(copy) is PlanResult and copy.cost_cells == r.cost_cells
    assert np.array_equal(copy.path, d["path"]) and np.array_equal(copy.jump_points, d["jump_points"])
    assert "cost_cells=" in repr(r)


@pytest.mark.parametrize("name", ["jps", "adaptive-jps", "astar", "dijkstra"])
def test_workspace_is_at_most_16_bytes_per_cell(name):
    """The per-map buffer is under 15.5 bytes per cell; with the open list as grown by 20 JPS or
    adaptive-JPS queries on a 512 x 512 random map the total stays within 16 (A* and Dijkstra keep
    larger open lists: their total is bounded by the buffer plus 20 bytes per peak entry)."""
    grid = GridMap(np.random.default_rng(0).random((512, 512)) < 0.1, 1.0)
    p = make_planner(name)
    starts, goals = _pairs(grid, 20)
    peak = 0
    for s, g in zip(starts, goals, strict=True):
        p.plan(grid, tuple(int(v) for v in s), tuple(int(v) for v in g))
        peak = max(peak, int(workspace(grid).hdr[H_HPEAK]))
    ws = workspace(grid)
    cells = 512 * 512
    assert ws.mem.nbytes / cells <= 15.5, ws.mem.nbytes / cells
    if "jps" in name:
        assert ws.nbytes / cells <= 16.0, ws.nbytes / cells
    assert ws.heap.nbytes < 2 * 20 * peak  # the heap doubles only when a query fills it


@given(st.integers(3, 70_000), st.integers(1, 2**26))
def test_row_multiplier_gives_the_exact_row_of_every_id(width, n):
    from homenav.search.core import row_multiplier

    m = row_multiplier(width, n)
    ids = [0, 1, width - 1, width, width + 1, n - 1, n // 2, n // 3]
    for x in (i for i in ids if 0 <= i < n):
        if m:
            assert (x * m) >> 40 == x // width
            assert x * m < 2**64
    if n * width <= 2**40 and n < 2**24:
        assert m  # the fast path is used for every map homenav can load


def test_batch_time_is_the_threads_cpu_time_of_the_whole_loop():
    # the batch times itself once around its loop (the queries' own clocks are off): its time_s
    # lies within the thread CPU time measured around the call and, on a batch of long
    # searches, is most of it
    import time

    grid = GridMap(np.zeros((200, 200), dtype=bool), 1.0, name="open")
    rng = np.random.default_rng(4)
    starts = rng.integers(0, 200, size=(400, 2))
    goals = rng.integers(0, 200, size=(400, 2))
    planner = make_planner("dijkstra")
    planner.plan_many(grid, starts[:2], goals[:2])  # workspace and kernel loaded outside the timing
    t0 = time.thread_time()
    batch = planner.plan_many(grid, starts, goals)
    spent = time.thread_time() - t0
    assert batch.found.all()
    assert 0.5 * spent < batch.time_s <= spent + 1e-3


@pytest.mark.parametrize("name", ["dijkstra", "jps"])
def test_a_full_chain_buffer_is_grown_without_searching_again(name):
    # 300 long queries overflow the batch's first chain buffer (8 rows per query) many times; each
    # query must still be searched exactly once (the workspace's generation counter counts searches)
    # and give the same jump points as a plan() call
    from homenav.search.layout import H_GEN

    rng = np.random.default_rng(8)
    grid = GridMap(rng.random((90, 140)) < 0.15, 1.0, name="sparse")
    starts, goals = _pairs(grid, 300, seed=9)
    planner = make_planner(name)
    planner.plan_many(grid, starts, goals)  # the heap has grown to what these queries need
    ws = workspace(grid)
    gen = int(ws.hdr[H_GEN])
    batch = planner.plan_many(grid, starts, goals)
    assert int(ws.hdr[H_GEN]) - gen == 300
    assert batch.offsets[-1] > 8 * 300
    for i in range(0, 300, 7):
        r = planner.plan(grid, tuple(map(int, starts[i])), tuple(map(int, goals[i])))
        assert batch.found[i] == r.found
        if r.found:
            assert batch.cost_cells[i] == r.cost_cells
            if name == "jps":
                assert np.array_equal(batch.jumps(i), r.jump_points)
            else:
                assert np.array_equal(batch.path(i), r.path)
