"""Seeded home layouts: deterministic, walled, connected, home-like; queries and obstacle paths."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.experiments.layouts import (
    choose_queries,
    coarsen,
    crossing_obstacle_paths,
    free_components,
    generate_home,
    is_connected,
)
from homenav.maps.grid import GridMap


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


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(24, 56), st.integers(24, 56))
def test_layout_free_space_is_one_reachable_region(seed, rows, cols):
    g = generate_home(seed, rows, cols)
    occ = g.occupied
    assert occ.shape == (rows, cols)
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()
    free = np.argwhere(~occ)
    assert len(free) > 0.4 * rows * cols  # a home, not a solid block
    assert is_connected(occ)
    reach = _bfs_reachable(occ, tuple(free[0]))
    assert (reach == ~occ).all()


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
    from homenav.search import make_planner
    from homenav.sim.geometry import grid_distance

    g = generate_home(seed)
    (s, t), = choose_queries(g, 1, seed=seed, clearance_m=0.3)
    path = g.cell_to_world(make_planner("jps").plan(g, s, t).path)
    segs = crossing_obstacle_paths(g, path, count=2, clearance_m=0.22,
                                   distance_fn=lambda xy: grid_distance(g, xy, cap=1.0))
    assert len(segs) == 2
    for a, b in segs:
        a, b = np.array(a), np.array(b)
        for end in (a, b):
            assert grid_distance(g, end, cap=1.0) >= 0.22
        # the segment passes through the path: its midpoint region touches the polyline
        pts = a + np.linspace(0, 1, 41)[:, None] * (b - a)
        assert min(_dist_to_polyline(p, path) for p in pts) < 0.05
