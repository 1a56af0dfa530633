"""Registry, bad input, unreachable goals and workspace reuse of the global planners."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homenav.errors import InvalidParameterError, QueryError
from homenav.maps import load_builtin
from homenav.maps.grid import GridMap
from homenav.search import PLANNER_NAMES, make_planner, plan
from homenav.search import layout as K
from homenav.search.core import workspace

ALL = PLANNER_NAMES


def _walled() -> GridMap:
    occ = np.zeros((7, 9), dtype=bool)
    occ[:, 4] = True  # a full wall: the right half is unreachable from the left
    return GridMap(occ, 0.5, name="walled")


def test_registry_names_are_stable():
    assert PLANNER_NAMES == ("dijkstra", "astar", "astar-euclidean", "weighted-astar", "jps", "adaptive-jps")
    for name in PLANNER_NAMES:
        assert make_planner(name).name == name


def test_unknown_planner_lists_valid_names():
    with pytest.raises(InvalidParameterError, match="unknown planner 'bfs'.*adaptive-jps.*jps"):
        make_planner("bfs")


def test_unknown_parameter_is_a_homenav_error():
    with pytest.raises(InvalidParameterError, match="jps"):
        make_planner("jps", alpha=0.2)


@pytest.mark.parametrize("alpha", [-0.01, math.sqrt(2) - 1 + 1e-6, 1.0, float("nan"), float("inf"), "x"])
def test_alpha_outside_range_is_refused(alpha):
    with pytest.raises(InvalidParameterError, match="alpha"):
        make_planner("adaptive-jps", alpha=alpha)
    with pytest.raises(InvalidParameterError, match="alpha"):
        make_planner("weighted-astar", heuristic="adaptive", alpha=alpha)


@pytest.mark.parametrize("alpha", [0.0, math.sqrt(2) - 1])
def test_alpha_range_ends_are_accepted(alpha):
    assert make_planner("adaptive-jps", alpha=alpha).alpha == alpha


@pytest.mark.parametrize("window", [0, -3, 4, 2.5, True, "5"])
def test_bad_window_is_refused(window):
    with pytest.raises(InvalidParameterError, match="window"):
        make_planner("adaptive-jps", window=window)


@pytest.mark.parametrize("weight", [0.99, 0.0, -1.0, float("nan"), float("inf")])
def test_bad_weight_is_refused(weight):
    with pytest.raises(InvalidParameterError, match="weight"):
        make_planner("weighted-astar", weight=weight)


def test_bad_flags_and_outside_are_refused():
    with pytest.raises(InvalidParameterError, match="corner_cutting"):
        make_planner("jps", corner_cutting="yes")
    with pytest.raises(InvalidParameterError, match="density_outside"):
        make_planner("adaptive-jps", density_outside="wall")
    with pytest.raises(InvalidParameterError, match="heuristic"):
        make_planner("weighted-astar", heuristic="manhattan")


@pytest.mark.parametrize("name", ALL)
@pytest.mark.parametrize(("start", "goal", "what"), [
    ((-1, 0), (0, 0), "start.*outside"), ((0, 0), (7, 0), "goal.*outside"), ((0, 0), (0, 9), "goal.*outside"),
    ((0, 4), (0, 0), "start.*obstacle"), ((0, 0), (3, 4), "goal.*obstacle"), (("a", 0), (0, 0), "start"),
])
def test_start_or_goal_outside_or_blocked_is_a_query_error(name, start, goal, what):
    with pytest.raises(QueryError, match=what):
        make_planner(name).plan(_walled(), start, goal)


@pytest.mark.parametrize("name", ALL)
def test_unreachable_goal_is_a_result_not_an_error(name):
    r = make_planner(name).plan(_walled(), (3, 1), (3, 7))
    assert not r.found
    assert r.reason == "goal unreachable from start"
    assert r.path.shape == (0, 2) and r.jump_points.shape == (0, 2)
    assert math.isinf(r.cost_cells) and math.isinf(r.length_m)
    if "jps" not in name:  # every free cell on the start's side was expanded before giving up
        assert r.expanded == 4 * 7
    assert math.isnan(r.efficiency())


@pytest.mark.parametrize("name", ALL)
def test_start_equals_goal(name):
    r = make_planner(name).plan(_walled(), (2, 2), (2, 2))
    assert r.found and r.cost_cells == 0.0 and r.path.tolist() == [[2, 2]] and r.expanded == 0


def test_home_map_result_fields():
    home = load_builtin("home")
    g = home.grid
    s, t = (tuple(int(v) for v in g.world_to_cell(p)) for p in (home.start_xy_m, home.goal_xy_m))
    results = {n: make_planner(n).plan(g, s, t) for n in ALL}
    best = results["dijkstra"].cost_cells
    for n in ("astar", "astar-euclidean", "jps", "adaptive-jps"):
        assert results[n].cost_cells == pytest.approx(best, abs=1e-9)
    for r in results.values():
        assert r.found and r.length_m == pytest.approx(r.cost_cells * g.resolution_m)
        assert r.time_s > 0 and r.generated >= r.expanded > 0 and r.touched > 0
        assert r.path.dtype.kind == "i" and r.jump_points.dtype.kind == "i"
    # JPS expands far fewer nodes than A*, which expands fewer than Dijkstra
    assert results["jps"].expanded < results["astar"].expanded < results["dijkstra"].expanded
    # the one-call plan() defaults to the planner of the CLI and Scenario
    assert plan(g, s, t).planner == "adaptive-jps"
    assert plan(g, s, t).cost_cells == results["adaptive-jps"].cost_cells
    assert plan(g, s, t, planner="jps").cost_cells == results["jps"].cost_cells


def test_planner_names_follow_the_heuristic():
    from homenav.search import PLANNERS, AStarPlanner

    assert AStarPlanner().name == "astar"
    assert AStarPlanner(heuristic="euclidean").name == "astar-euclidean"
    assert AStarPlanner(heuristic="euclidean").plan(_walled(), (3, 1), (3, 7)).planner == "astar-euclidean"
    assert tuple(PLANNERS) == PLANNER_NAMES and "jps" in PLANNERS
    with pytest.raises(InvalidParameterError, match="planner 'jps' has no parameter 'alpha'; valid: "):
        make_planner("jps", alpha=0.1)


def test_workspace_is_built_once_per_map_and_reused():
    g = load_builtin("home").grid
    free = np.argwhere(~g.occupied)
    ws = workspace(g)
    p = make_planner("jps")
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, b = free[rng.integers(len(free), size=2)]
        p.plan(g, tuple(a), tuple(b))
    assert workspace(g) is ws and ws.gen >= 20


def test_a_plan_function_outlives_its_planner():
    # the kernel reads the planner's settings by address: the bound function must keep them alive
    import gc

    g = load_builtin("home").grid
    free = np.argwhere(~g.occupied)
    s, t = tuple(free[0]), tuple(free[-1])
    want = make_planner("adaptive-jps", alpha=0.3).plan(g, s, t)
    plan = make_planner("adaptive-jps", alpha=0.3).plan
    gc.collect()
    np.zeros(4096)  # reuse freed memory, were the settings freed
    for _ in range(3):
        got = plan(g, s, t)
        assert (got.cost_cells, got.expanded) == (want.cost_cells, want.expanded)


@pytest.mark.parametrize("name", ["jps", "astar"])
def test_results_outlive_the_chain_arena_they_were_written_to(name):
    # a tiny arena fills after a query or two: each full one is replaced, and the results written
    # to the old ones still read their own paths (they keep their arena alive)
    g = load_builtin("home").grid
    free = np.argwhere(~g.occupied)
    rng = np.random.default_rng(3)
    pairs = [tuple(map(tuple, free[rng.integers(len(free), size=2)])) for _ in range(40)]
    ws = workspace(g)
    ws._arena_rows = 8
    ws.arena = np.empty((8, 2), dtype=np.int64)
    p = make_planner(name)
    kept = [p.plan(g, a, b) for a, b in pairs]
    assert len({id(r._c[2]) for r in kept if r.found}) > 5  # the arena was replaced again and again
    fresh = GridMap(g.occupied, g.resolution_m)
    for (a, b), r in zip(pairs, kept, strict=True):
        want = make_planner(name).plan(fresh, a, b)
        assert np.array_equal(r.path, want.path) and np.array_equal(r.jump_points, want.jump_points)


def test_copies_and_pickles_of_a_map_leave_its_search_workspaces_behind():
    import copy
    import pickle

    g = load_builtin("home").grid
    free = np.argwhere(~g.occupied)
    s, t = tuple(free[0]), tuple(free[-1])
    want = make_planner("jps").plan(g, s, t).cost_cells
    ws = workspace(g)
    for other in (copy.copy(g), copy.deepcopy(g), pickle.loads(pickle.dumps(g))):
        assert not any(isinstance(k, int) for k in other._cache)  # per thread and process
        assert workspace(other) is not ws
        assert make_planner("jps").plan(other, s, t).cost_cells == want
    with pytest.raises(TypeError, match="Workspace belongs to one process and thread"):
        pickle.dumps(ws)
    with pytest.raises(TypeError, match="cannot be copied"):
        copy.copy(ws)
    # the kernel finds the open list through the header: setting the buffer records it there
    ws.heap = np.zeros(40, dtype=np.uint8)
    assert ws.hdr[K.H_HCAP] == 2 and ws.hdr[K.H_HEAP] == ws.heap.ctypes.data
    assert make_planner("jps").plan(g, s, t).cost_cells == want  # grows it again on the way
    assert ws.heap.nbytes > 40


def test_generation_stamp_wraparound_resets_cleanly():
    g = load_builtin("home").grid
    free = np.argwhere(~g.occupied)
    s, t = tuple(free[0]), tuple(free[-1])
    before = make_planner("astar").plan(g, s, t)
    ws = workspace(g)
    ws.gen = ws._GEN_LIMIT  # the next query wraps the stamp counter
    after = make_planner("astar").plan(g, s, t)
    assert ws.gen == 1
    assert (after.cost_cells, after.expanded) == (before.cost_cells, before.expanded)


@pytest.mark.parametrize("name", ALL)
def test_a_query_writes_only_the_workspace_cells_it_searches(name):
    """No O(rows x cols) reset per query: after a long query has dirtied most of a 200 x 200
    workspace, a query between neighbouring cells changes only a handful of its entries."""
    occ = np.zeros((200, 200), dtype=bool)
    occ[50:150, 100] = True
    g = GridMap(occ, 1.0)
    p = make_planner(name)
    p.plan(g, (0, 0), (199, 199))  # builds the workspace and any per-map table (jumps, density)
    make_planner("dijkstra").plan(g, (0, 0), (199, 199))  # the shared workspace: dirties every cell
    ws = workspace(g)
    assert np.count_nonzero(ws.stamp) > 0.9 * 200 * 200
    views = lambda: dict(zip(("g", "parent", "stamp", "hf", "hg", "hn"),  # noqa: E731
                             (ws.g, ws.parent, ws.stamp, *ws.heap_views()), strict=True))
    before = {k: v.copy() for k, v in views().items()}
    r = p.plan(g, (120, 20), (121, 21))
    assert r.found and r.cost_cells == pytest.approx(math.sqrt(2))
    for k, new in views().items():
        old = before[k]
        # np.empty workspaces may hold NaN garbage in never-written entries: NaN != NaN is no change
        same = (new == old) | (np.isnan(new) & np.isnan(old)) if new.dtype.kind == "f" else new == old
        changed = int(np.count_nonzero(~same))
        # each written entry belongs to a generated node (or its heap slot); well below 200 * 200
        assert changed <= 4 * (r.generated + 8), (k, changed, r.generated)
