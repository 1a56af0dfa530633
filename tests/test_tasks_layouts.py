"""Seeded home layouts: deterministic, walled, connected, home-like; queries and obstacle paths."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.maps.grid import GridMap
from homenav.tasks.layouts import (
    choose_queries,
    coarsen,
    crossing_obstacle_paths,
    free_components,
    generate_home,
    is_connected,
)


def _bfs_reachable(occ: np.ndarray, start) -> np.ndarray:
    """Brute-force flood fill under the no-corner-cutting 8-move rule (diagonals need both orthogonals)."""
    seen = np.zeros_like(occ)
    stack = [tuple(start)]
    seen[start] = True
    R, C = occ.shape
    while stack:
        r, c = stack.pop()
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                rr, cc = r + dr, c + dc
                if (dr or dc) and 0 <= rr < R and 0 <= cc < C and not occ[rr, cc] and not seen[rr, cc]:
                    if dr and dc and (occ[r + dr, c] or occ[r, c + dc]):
                        continue
                    seen[rr, cc] = True
                    stack.append((rr, cc))
    return seen


def _one_region(occ: np.ndarray) -> bool:
    free = np.argwhere(~occ)
    return len(free) > 0 and bool((_bfs_reachable(occ, tuple(free[0])) == ~occ).all())


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(24, 56), st.integers(24, 56))
def test_layout_free_space_is_one_reachable_region_raw_and_inflated(seed, rows, cols):
    g = generate_home(seed, rows, cols)
    occ = g.occupied
    assert occ.shape == (rows, cols)
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()
    assert (~occ).sum() > 0.4 * rows * cols  # a home, not a solid block
    assert is_connected(occ) and _one_region(occ)
    # the planning grid (inflated by the robot radius) is one region too, and a real share of the home
    infl = g.inflated(0.15).occupied
    assert _one_region(infl)
    assert (~infl).sum() > 0.15 * rows * cols


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 5), st.integers(0, 2), st.sampled_from([0.0, 0.1, 0.15, 0.3]))
def test_connectivity_holds_for_any_door_width_and_inflation(seed, lo, extra, inflation):
    # even doorways too narrow for the inflation (1-2 cells at 0.15 m) end up connected: the repair
    # opens wider doorways, and what it cannot reach is filled
    g = generate_home(seed, door_width_cells=(lo, lo + extra), inflation_m=inflation)
    assert _one_region(g.occupied)
    assert _one_region(g.inflated(inflation).occupied)
    assert (~g.occupied).sum() > 0.4 * 40 * 40


def _runs(line: np.ndarray) -> list[int]:
    """Lengths of the free runs strictly inside a wall line (between two occupied cells)."""
    out, n, inside = [], 0, False
    for v in line:
        if v:
            if inside and n:
                out.append(n)
            inside, n = True, 0
        else:
            n += 1
    return out


def test_corridor_and_doorways_are_at_least_the_minimum_width():
    # without furniture, a row/column mostly occupied is a wall line and every free run inside it is a
    # doorway (or a room's width): >= 3 cells (the repair, too, opens 3-cell doorways at 0.15 m)
    for seed in range(30):
        g = generate_home(seed, furniture_per_room=(0, 0))
        occ = g.occupied
        lines = [occ[r, 1:-1] for r in range(1, g.rows - 1) if occ[r, 1:-1].mean() > 0.6]
        lines += [occ[1:-1, c] for c in range(1, g.cols - 1) if occ[1:-1, c].mean() > 0.6]
        assert lines, seed
        for line in lines:
            for n in _runs(line):
                assert n >= 3, (seed, n)
    g = generate_home(4, door_width_cells=(5, 6), inflation_m=0.0)
    assert is_connected(g.occupied)


def test_same_seed_same_layout_and_seeds_differ():
    a, b, c = generate_home(7), generate_home(7), generate_home(8)
    assert (a.occupied == b.occupied).all()
    assert not (a.occupied == c.occupied).all()
    assert a.resolution_m == 0.2 and a.shape == (40, 40)


def test_layouts_have_rooms_and_furniture():
    g = generate_home(3)
    interior = g.occupied[1:-1, 1:-1]
    # walls split the interior: removing the outer wall, the occupancy is far more than furniture alone
    assert 0.1 < interior.mean() < 0.5
    # the 5x5 density spans open aisles and cluttered corners
    rho = g.density(5)[~g.occupied]
    assert rho.min() == 0.0 and rho.max() >= 0.5


def test_queries_are_free_distinct_far_and_seeded():
    g = generate_home(11)
    q1 = choose_queries(g, 20, seed=5)
    assert q1 == choose_queries(g, 20, seed=5)
    assert q1 != choose_queries(g, 20, seed=6)
    labels, _ = free_components(g.occupied)
    for s, t in q1:
        assert s != t and not g.occupied[s] and not g.occupied[t]
        assert labels[s] == labels[t]
        assert g.distance_field_m()[s] >= 0.2


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 5000))
def test_queries_are_valid_and_reachable_on_the_planning_grid(seed):
    from homenav.search import make_planner

    # a map with a region reachable raw but not once inflated: a room behind a 2-cell doorway
    occ = np.zeros((20, 30), bool)
    occ[0] = occ[-1] = occ[:, 0] = occ[:, -1] = True
    occ[1:-1, 15] = True
    occ[9:11, 15] = False
    g = GridMap(occ, 0.2)
    plan = g.inflated(0.15)
    for s, t in choose_queries(g, 5, seed=seed, clearance_m=0.3):
        for c in (s, t):
            assert not plan.occupied[c] and g.distance_field_m()[c] >= 0.3
        assert make_planner("jps").plan(plan, s, t).found
        assert (s[1] < 15) == (t[1] < 15)  # same side: the doorway is closed on the planning grid
    raw = choose_queries(g, 30, seed=seed, clearance_m=0.0, inflation_m=0.0)
    assert all(make_planner("jps").plan(g, s, t).found for s, t in raw)


def test_obstacle_paths_cross_the_path():
    g = GridMap(np.pad(np.zeros((30, 30), bool), 1, constant_values=True), 0.2)
    path = np.array([[0.5, 3.1], [5.5, 3.1]])
    segs = crossing_obstacle_paths(g, path, count=2)
    assert len(segs) == 2
    for (x0, y0), (x1, y1) in segs:
        # endpoints on opposite sides of the path line y = 3.1, within the map's clear space
        assert (y0 - 3.1) * (y1 - 3.1) < 0
        for x, y in ((x0, y0), (x1, y1)):
            r, c = g.world_to_cell((x, y))
            assert g.distance_field_m()[r, c] >= 0.25


def test_bad_layout_parameters_are_refused():
    import pytest

    from homenav.errors import InvalidParameterError

    for kw in ({"door_width_cells": (0, 3)}, {"door_width_cells": (4, 3)}, {"corridor_width_cells": "wide"},
               {"inflation_m": -0.1}):
        with pytest.raises(InvalidParameterError):
            generate_home(1, **kw)


def test_crossings_are_transversal_where_possible():
    # an L-shaped path in an open room: a segment perpendicular to one leg near the corner would run
    # along the other leg; the chosen ones cross the path once (<= 1 m of path within 0.35 m)
    g = GridMap(np.pad(np.zeros((38, 38), bool), 1, constant_values=True), 0.2)
    path = np.array([[0.5, 0.5], [4.0, 0.5], [4.0, 7.5]])
    segs = crossing_obstacle_paths(g, path, count=2)
    assert len(segs) == 2
    dense = np.concatenate([np.linspace(path[0], path[1], 71), np.linspace(path[1], path[2], 141)])
    for a, b in segs:
        seg = np.array([a, b])
        near = sum(_dist_to_polyline(q, seg) < 0.35 for q in dense) * 0.05
        assert near <= 1.0 + 0.1


def test_coarsen_is_conservative():
    occ = np.zeros((8, 8), bool)
    occ[1, 1] = True
    g = GridMap(occ, 0.05, (1.0, 2.0))
    c = coarsen(g, 0.2)
    assert c.shape == (2, 2) and c.resolution_m == 0.2 and c.origin_xy_m == (1.0, 2.0)
    assert c.occupied[0, 0] and c.occupied.sum() == 1


def _dist_to_polyline(pt, poly):
    best = np.inf
    for a, b in zip(poly[:-1], poly[1:], strict=True):
        ab = b - a
        t = 0.0 if not ab.any() else float(np.clip(np.dot(pt - a, ab) / np.dot(ab, ab), 0, 1))
        best = min(best, float(np.hypot(*(a + t * ab - pt))))
    return best


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 5000))
def test_obstacle_paths_on_generated_homes_cross_the_planned_path(seed):
    from homenav.maps.distance import segment_clearance_m
    from homenav.search import make_planner

    g = generate_home(seed)
    (s, t), = choose_queries(g, 1, seed=seed, clearance_m=0.3)
    plan = make_planner("jps").plan(g.inflated(0.15), s, t)
    assert plan.found  # the query is reachable on the planning grid
    path = g.cell_to_world(plan.path)
    ends = [tuple(g.cell_to_world(s)), tuple(g.cell_to_world(t))]
    segs = crossing_obstacle_paths(g, path, count=2, clearance_m=0.22,
                                   distance_fn=lambda xy: segment_clearance_m(g, xy, cap_m=1.0),
                                   avoid_xy_m=ends, avoid_m=0.45)
    assert len(segs) >= 1
    for a, b in segs:
        a, b = np.array(a), np.array(b)
        for end in (a, b):
            assert segment_clearance_m(g, end, cap_m=1.0) >= 0.22
        # the segment keeps its distance from the robot's start and goal
        assert all(_dist_to_polyline(np.array(q), np.array([a, b])) >= 0.45 - 1e-9 for q in ends)
    if len(segs) == 2:  # two obstacles never share one track
        (a, b), (c, d) = (np.array(x) for x in segs[0]), (np.array(x) for x in segs[1])
        pts = a + np.linspace(0, 1, 101)[:, None] * (b - a)
        assert min(_dist_to_polyline(q, np.array([c, d])) for q in pts) >= 0.7 - 0.02
        # the segment passes through the path: its midpoint region touches the polyline
        pts = a + np.linspace(0, 1, 41)[:, None] * (b - a)
        assert min(_dist_to_polyline(p, path) for p in pts) < 0.05


@pytest.mark.parametrize("clutter", [0.0, 0.03, 0.07, 0.10])
def test_clutter_level_is_reached_and_keeps_the_guarantees(clutter):
    from homenav.tasks.layouts import home_layout, is_connected, planning_free

    for seed in range(3):
        lay = home_layout(seed, clutter=clutter)
        g = lay.grid
        assert lay.clutter_target == clutter
        assert lay.clutter_fraction == pytest.approx(clutter, abs=0.5 / (40 * 40))
        assert lay.furniture_cells == round(lay.clutter_fraction * 40 * 40)
        assert is_connected(g.occupied)
        assert is_connected(~planning_free(g.occupied, g.resolution_m, 0.15))
        assert np.array_equal(generate_home(seed, clutter=clutter).occupied, g.occupied)  # seeded
    # more clutter, more occupied cells on the same seed's walls
    occ = [home_layout(5, clutter=c).grid.occupied.sum() for c in (0.0, 0.05, 0.1)]
    assert occ[0] < occ[1] < occ[2]


def test_clutter_default_layouts_unchanged_and_measured():
    from homenav.tasks.layouts import home_layout

    lay = home_layout(3)
    assert lay.clutter_target is None and 0 < lay.clutter_fraction < 0.2
    assert np.array_equal(lay.grid.occupied, generate_home(3).occupied)


@pytest.mark.parametrize("bad", [-0.01, 1.0, 1.5, float("nan"), "lots"])
def test_clutter_outside_the_unit_interval_is_refused_with_the_limit(bad):
    with pytest.raises(InvalidParameterError, match=r"\[0, 1\)"):
        generate_home(0, clutter=bad)


def test_size_below_the_generator_minimum_is_refused_with_the_limit():
    from homenav.tasks.layouts import MIN_LAYOUT_CELLS

    with pytest.raises(InvalidParameterError, match=f"at least {MIN_LAYOUT_CELLS} x {MIN_LAYOUT_CELLS}"):
        generate_home(0, MIN_LAYOUT_CELLS - 1, 40)
    assert generate_home(0, MIN_LAYOUT_CELLS, MIN_LAYOUT_CELLS).shape == (MIN_LAYOUT_CELLS, MIN_LAYOUT_CELLS)
