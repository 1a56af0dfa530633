"""Exact clearance to occupied squares and the map edge, against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.maps import load_builtin
from homenav.maps.distance import (
    disc_clearance_m,
    static_clearance_m,
    static_clearance_many,
    static_clearance_reference,
)
from homenav.maps.grid import GridMap

HOME = load_builtin("home").grid


@st.composite
def grids_and_points(draw):
    rows = draw(st.integers(1, 12))
    cols = draw(st.integers(1, 12))
    bits = draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols))
    occ = np.array(bits, dtype=bool).reshape(rows, cols)
    res = draw(st.sampled_from([0.05, 0.2, 1.0]))
    ox = draw(st.floats(-5, 5))
    oy = draw(st.floats(-5, 5))
    grid = GridMap(occ, res, (ox, oy))
    left, right, bottom, top = grid.extent_m()
    pts = draw(st.lists(st.tuples(st.floats(left - res, right + res), st.floats(bottom - res, top + res)),
                        min_size=1, max_size=20))
    return grid, np.array(pts)


@settings(max_examples=150, deadline=None)
@given(grids_and_points())
def test_matches_brute_force_over_every_square(gp):
    grid, pts = gp
    got = static_clearance_many(grid, pts)
    want = np.array([static_clearance_reference(grid, p) for p in pts])
    assert np.all(np.abs(got - want) <= 1e-9)  # brief asks 1 cm; it is exact
    assert static_clearance_m(grid, pts[0]) == pytest.approx(want[0], abs=1e-9)


def test_home_map_dense_sample_matches_brute_force():
    rng = np.random.default_rng(1)
    pts = rng.uniform(-0.2, 8.2, size=(3000, 2))
    got = static_clearance_many(HOME, pts)
    want = np.array([static_clearance_reference(HOME, p) for p in pts])
    np.testing.assert_allclose(got, want, atol=1e-9)


def test_nearest_square_is_not_nearest_centre():
    # Point p: the nearest centre is the face-on cell at 2.6 cells, but a diagonal corner is nearer.
    occ = np.zeros((30, 30), dtype=bool)
    occ[15, 22] = True  # centre (22.5, 14.5) in world cells (res 1)
    occ[10, 20] = True  # corner nearest p
    grid = GridMap(occ, 1.0)
    p = (19.6, 14.5)
    want = static_clearance_reference(grid, p)
    assert static_clearance_m(grid, p) == pytest.approx(want, abs=1e-12)


def test_square_not_centre_and_edge_is_a_wall():
    occ = np.zeros((5, 5), dtype=bool)
    occ[2, 2] = True
    g = GridMap(occ, 1.0)
    # 0.25 m left of the square's face (centre at 2.5, 2.5): 0.25, not 0.75.
    assert static_clearance_m(g, (1.75, 2.5)) == pytest.approx(0.25)
    assert static_clearance_m(g, (2.5, 2.5)) == 0.0  # inside
    assert static_clearance_m(g, (0.1, 0.6)) == pytest.approx(0.1)  # map edge
    assert static_clearance_m(g, (-0.1, 2.0)) == 0.0  # outside the map
    free = GridMap(np.zeros((3, 3), dtype=bool), 1.0)
    assert static_clearance_m(free, (1.5, 1.5)) == pytest.approx(1.5)


def test_disc_clearance_to_disc_surface():
    centres, radii = np.array([[0.0, 0.0], [5.0, 0.0]]), np.array([0.5, 1.0])
    assert disc_clearance_m((2.0, 0.0), centres, radii) == pytest.approx(1.5)
    assert disc_clearance_m((0.1, 0.0), centres, radii) == 0.0
    assert disc_clearance_m((0.0, 0.0), np.zeros((0, 2)), np.zeros(0)) == math.inf


def test_bad_points_refused():
    with pytest.raises(InvalidParameterError):
        static_clearance_m(HOME, (float("nan"), 1.0))
    with pytest.raises(InvalidParameterError):
        static_clearance_many(HOME, np.zeros((3, 3)))


@pytest.mark.parametrize("n_obstacles", [0, 1, 3, 40])
def test_open_map_far_from_everything_matches_brute_force(n_obstacles):
    # Large free areas: the candidate annulus is far from the cell, the case small grids never reach.
    rng = np.random.default_rng(n_obstacles)
    occ = np.zeros((70, 90), dtype=bool)
    occ[rng.integers(0, 70, n_obstacles), rng.integers(0, 90, n_obstacles)] = True
    grid = GridMap(occ, 0.1, (-2.0, 1.0))
    left, right, bottom, top = grid.extent_m()
    pts = np.column_stack([rng.uniform(left, right, 400), rng.uniform(bottom, top, 400)])
    got = static_clearance_many(grid, pts)
    want = np.array([static_clearance_reference(grid, p) for p in pts])
    np.testing.assert_allclose(got, want, atol=1e-9)
