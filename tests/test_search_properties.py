"""Property tests of the planners on random grids (hypothesis), against independent oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.maps.grid import GridMap
from homenav.search import make_planner
from homenav.search.reference import reference_search
from search_helpers import check_path, oracle_cost, queries, reachable

SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


OPTIMAL = ("dijkstra", "astar", "astar-euclidean", "jps")


@SETTINGS
@given(queries(30), st.booleans())
def test_optimal_planners_match_scipy_dijkstra_and_paths_are_legal(q, corner_cutting):
    occ, s, t = q
    grid = GridMap(occ, 1.0)
    best = oracle_cost(occ, s, t, corner_cutting)
    assert math.isfinite(best) == reachable(occ, s, t)
    variants = [("jps", {"prune": True}), ("jps", {"goal_shortcut": True})]
    for name, extra in [(n, {}) for n in OPTIMAL] + variants:
        r = make_planner(name, corner_cutting=corner_cutting, **extra).plan(grid, s, t)
        assert r.found == math.isfinite(best), name
        if r.found:
            assert math.isclose(r.cost_cells, best, rel_tol=1e-9, abs_tol=1e-9), (name, r.cost_cells, best)
            check_path(occ, r, s, t, corner_cutting)
        else:
            assert r.reason and len(r.path) == 0 and math.isinf(r.cost_cells)


@SETTINGS
@given(queries(30), st.floats(0.0, math.sqrt(2) - 1), st.sampled_from([3, 5, 7]), st.booleans(),
       st.sampled_from(["occupied", "ignore"]))
def test_bounded_planners_stay_within_their_bounds(q, alpha, window, reopen, outside):
    occ, s, t = q
    grid = GridMap(occ, 1.0)
    best = oracle_cost(occ, s, t)
    planners = [
        (make_planner("adaptive-jps", alpha=alpha, window=window, reopen=True, density_outside=outside),
         1 + alpha),
        (make_planner("adaptive-jps", alpha=alpha, window=window, reopen=True, density_outside=outside,
                      prune=True), 1 + alpha),
        (make_planner("weighted-astar", weight=1.5), 1.5),
        (make_planner("weighted-astar", weight=1.3, heuristic="adaptive", alpha=alpha, window=window),
         1.3 * (1 + alpha)),
    ]
    for p, bound in planners:
        r = p.plan(grid, s, t)
        assert r.found == math.isfinite(best)
        if r.found:
            check_path(occ, r, s, t)
            assert best - 1e-9 <= r.cost_cells <= bound * best + 1e-9, (p, r.cost_cells, best)
    # without reopening the adaptive JPS still finds a legal path (its bound is measured in the docs)
    r = make_planner("adaptive-jps", alpha=alpha, window=window, reopen=False).plan(grid, s, t)
    assert r.found == math.isfinite(best)
    if r.found:
        check_path(occ, r, s, t)


def _reference_kwargs(name: str, grid: GridMap, alpha: float, reopen: bool, jump_rules: str = "classic"
                      ) -> tuple[dict, dict]:
    """(make_planner params, reference_search params) for the same search; ``jump_rules`` (JPS):
    "classic", "shortcut" (goal_shortcut) or "prune"."""
    rules = {"prune": jump_rules == "prune", "goal_shortcut": jump_rules == "shortcut"}
    if name == "dijkstra":
        return {}, {"heuristic": "zero"}
    if name == "astar":
        return {}, {"heuristic": "octile"}
    if name == "astar-euclidean":
        return {}, {"heuristic": "euclidean"}
    if name == "jps":
        return dict(rules), {"jps": True, **rules}
    if name == "weighted-astar":
        return ({"weight": 1.7, "heuristic": "adaptive", "alpha": alpha, "reopen": reopen},
                {"heuristic": "adaptive", "weight": 1.7, "alpha": alpha, "density": grid.density(5),
                 "reopen": reopen})
    return ({"alpha": alpha, "reopen": reopen, **rules},
            {"jps": True, "heuristic": "adaptive", "alpha": alpha, "density": grid.density(5),
             "reopen": reopen, **rules})


@SETTINGS
@given(queries(30), st.sampled_from(["dijkstra", "astar", "astar-euclidean", "jps", "weighted-astar",
                                   "adaptive-jps"]),
       st.floats(0.0, math.sqrt(2) - 1), st.booleans(), st.booleans(),
       st.sampled_from(["classic", "shortcut", "prune"]))
def test_numba_kernel_equals_plain_python_reference(q, name, alpha, reopen, corner_cutting, jump_rules):
    occ, s, t = q
    grid = GridMap(occ, 1.0)
    params, ref_params = _reference_kwargs(name, grid, alpha, reopen, jump_rules)
    r = make_planner(name, corner_cutting=corner_cutting, **params).plan(grid, s, t)
    ref = reference_search(occ, s, t, corner_cutting=corner_cutting, **ref_params)
    assert r.found == ref.found
    assert (r.expanded, r.generated, r.touched) == (ref.expanded, ref.generated, ref.touched)
    if r.found:
        assert r.cost_cells == ref.cost_cells
        assert [tuple(p) for p in r.path] == ref.path
        assert [tuple(p) for p in r.jump_points] == ref.jump_points


@settings(max_examples=40, deadline=None)
@given(queries(30))
def test_repeated_queries_on_one_grid_give_identical_results(q):
    occ, s, t = q
    grid = GridMap(occ, 1.0)
    planners = [make_planner(n) for n in ("dijkstra", "astar", "jps", "adaptive-jps")]
    planners.append(make_planner("jps", prune=True))
    first = [p.plan(grid, s, t) for p in planners]
    # interleave other queries that dirty the shared workspace, then repeat
    for p in planners:
        p.plan(grid, t, s)
    for p, a in zip(planners, first, strict=True):
        b = p.plan(grid, s, t)
        assert (a.found, a.cost_cells, a.expanded, a.generated, a.touched) == (
            b.found, b.cost_cells, b.expanded, b.generated, b.touched)
        assert np.array_equal(a.path, b.path) and np.array_equal(a.jump_points, b.jump_points)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.integers(1, 40), st.data())
def test_octile_ties_are_exact_so_astar_walks_straight_to_the_goal_on_an_open_grid(rows, cols, data):
    """Every cell of an optimal route has the same f only if g and h are summed as step counts; then
    the tie on larger g makes A* on an obstacle-free grid expand exactly the path's cells before the
    goal (with g summed as floats it expanded a wide band of near-equal f)."""
    cell = st.tuples(st.integers(0, rows - 1), st.integers(0, cols - 1))
    s, t = data.draw(cell), data.draw(cell)
    occ = np.zeros((rows, cols), dtype=bool)
    r = make_planner("astar").plan(GridMap(occ, 1.0), s, t)
    assert r.found and r.expanded == len(r.path) - 1
    assert reference_search(occ, s, t, heuristic="octile").expanded == r.expanded


def test_goal_shortcut_alone_makes_the_goal_the_only_successor_without_intermediate_pruning():
    # an open room with one pillar: the start sees the goal on a diagonal-then-straight run, so with
    # the shortcut the start's only successor is the goal (1 expansion); classic JPS stops at the
    # diagonal's turning cell first; intermediate pruning is not implied (its jump points differ)
    occ = np.zeros((12, 20), dtype=bool)
    occ[2, 15] = True
    grid = GridMap(occ, 1.0)
    classic = make_planner("jps").plan(grid, (0, 0), (9, 18))
    short = make_planner("jps", goal_shortcut=True).plan(grid, (0, 0), (9, 18))
    assert short.cost_cells == classic.cost_cells
    assert short.expanded == 1 < classic.expanded
    assert short.jump_points.tolist() == [[0, 0], [9, 9], [9, 18]]
    # a goal behind the pillar's line of sight still needs the search
    hidden = make_planner("jps", goal_shortcut=True).plan(grid, (2, 19), (2, 10))
    assert hidden.found and hidden.expanded > 1
    with pytest.raises(InvalidParameterError, match="goal_shortcut"):
        make_planner("jps", goal_shortcut="yes")


@pytest.mark.parametrize("shape", [(64, 90), (65, 90), (66, 90), (90, 65), (130, 7), (7, 130)])
@pytest.mark.parametrize("corner_cutting", [False, True])
def test_kernel_equals_reference_where_scans_cross_words_and_runs_reach_the_border(shape, corner_cutting):
    """Maps whose padded rows or columns (66 to 68 cells, 132) span more than one 64-bit word of the
    free and stop bit sets (the 30-cell maps of the property test never fill a word), taller than
    wide and wider than tall, sparse enough that jumps and the goal shortcut run on to the edge."""
    rng = np.random.default_rng(sum(shape))
    occ = rng.random(shape) < 0.03
    grid = GridMap(occ, 1.0)
    free = np.argwhere(~occ)
    corners = [(0, 0), (0, shape[1] - 1), (shape[0] - 1, 0), (shape[0] - 1, shape[1] - 1)]
    pairs = [(tuple(int(v) for v in free[i]), tuple(int(v) for v in free[j]))
             for i, j in rng.integers(len(free), size=(6, 2))]
    pairs += [(a, b) for a in corners for b in corners if a != b and not occ[a] and not occ[b]]
    for rules in ("classic", "shortcut", "prune"):
        params, ref_params = _reference_kwargs("jps", grid, 0.0, False, rules)
        p = make_planner("jps", corner_cutting=corner_cutting, **params)
        for s, t in pairs:
            r = p.plan(grid, s, t)
            ref = reference_search(occ, s, t, corner_cutting=corner_cutting, **ref_params)
            assert (r.found, r.expanded, r.generated, r.touched) == (ref.found, ref.expanded, ref.generated,
                                                                      ref.touched), (rules, s, t)
            if r.found:
                assert r.cost_cells == ref.cost_cells
                assert [tuple(q) for q in r.path] == ref.path
