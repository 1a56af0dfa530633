"""plan_traced: every planner's expanded / touched masks, against the reference and by construction."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from homenav.maps.builtin import load_builtin
from homenav.maps.grid import GridMap
from homenav.search import PLANNER_NAMES, make_planner
from homenav.search.reference import reference_search
from search_helpers import queries

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _in_map(cells, shape) -> set:
    return {(r, c) for r, c in cells if 0 <= r < shape[0] and 0 <= c < shape[1]}


def _cells(mask) -> set:
    return {(int(r), int(c)) for r, c in np.argwhere(mask)}


def _ring_of(mask: np.ndarray) -> np.ndarray:
    """Cells with at least one expanded 8-neighbour (what the neighbour generator touches)."""
    rows, cols = mask.shape
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = mask
    out = np.zeros_like(mask)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr or dc:
                out |= pad[1 + dr:rows + 1 + dr, 1 + dc:cols + 1 + dc]
    return out


@SETTINGS
@given(queries(25), st.sampled_from(PLANNER_NAMES), st.booleans(), st.booleans())
def test_traced_search_is_the_same_search_and_its_masks_are_consistent(q, name, corner_cutting, prune):
    occ, s, t = q
    grid = GridMap(occ, 1.0)
    extra = {"prune": prune} if "jps" in name else {}
    planner = make_planner(name, corner_cutting=corner_cutting, **extra)
    plain = planner.plan(grid, s, t)
    res, expanded, touched = planner.plan_traced(grid, s, t)
    assert (res.found, res.expanded, res.generated, res.touched) == (
        plain.found, plain.expanded, plain.generated, plain.touched)
    assert res.cost_cells == plain.cost_cells or (math.isinf(res.cost_cells) and math.isinf(plain.cost_cells))
    assert np.array_equal(res.path, plain.path) and np.array_equal(res.jump_points, plain.jump_points)
    assert expanded.shape == touched.shape == grid.shape
    assert expanded.dtype == touched.dtype == np.bool_
    n_exp = int(expanded.sum())
    reopens = getattr(planner, "reopen", False)
    # a node is expanded once unless reopened; the goal is popped but never expanded
    if reopens:
        assert n_exp <= res.expanded and (n_exp >= 1 or s == t)
    else:
        assert n_exp == res.expanded
    assert not expanded[t]
    assert expanded[s] == (s != t)
    assert not (expanded & occ).any()
    # every expanded node but the start was reached by a scan, so was touched
    others = expanded.copy()
    others[s] = False
    assert not (others & ~touched).any()
    assert int(touched.sum()) <= res.touched
    if res.found:  # every path cell after the start lies on a scanned segment
        assert all(touched[r, c] for r, c in res.path[1:])
    if "jps" not in name:  # the neighbour generator touches exactly the 8-neighbourhoods
        assert np.array_equal(touched, _ring_of(expanded))


@SETTINGS
@given(queries(25), st.sampled_from(["jps", "adaptive-jps", "astar"]), st.booleans(), st.booleans())
def test_masks_equal_the_plain_python_reference_sets(q, name, corner_cutting, prune):
    occ, s, t = q
    grid = GridMap(occ, 1.0)
    ref_kw = {"jps": "jps" in name, "heuristic": "octile"}
    kw = {}
    if "jps" in name:
        ref_kw["prune"] = kw["prune"] = prune
    if name == "adaptive-jps":
        ref_kw.update(heuristic="adaptive", alpha=0.25, density=grid.density(5), reopen=True)
    res, expanded, touched = make_planner(name, corner_cutting=corner_cutting, **kw).plan_traced(grid, s, t)
    ref = reference_search(occ, s, t, corner_cutting=corner_cutting, **ref_kw)
    assert res.expanded == ref.expanded
    assert _cells(expanded) == set(ref.expanded_cells)
    assert _cells(touched) == _in_map(ref.touched_cells, occ.shape)


def test_home_map_traced_jps_touches_more_than_it_expands():
    b = load_builtin("home")
    grid = b.grid
    s = tuple(int(v) for v in grid.world_to_cell(b.start_xy_m))
    t = tuple(int(v) for v in grid.world_to_cell(b.goal_xy_m))
    for name in PLANNER_NAMES:
        res, expanded, touched = make_planner(name).plan_traced(grid, s, t)
        assert res.found and expanded[s] and expanded.sum() >= 1
        assert touched.sum() > expanded.sum(), name
