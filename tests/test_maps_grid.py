"""GridMap: density against a brute-force window count, cell <-> world round trips, distance field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError, QueryError
from homenav.maps import GridMap


@st.composite
def grids(draw, max_side=12):
    rows = draw(st.integers(1, max_side))
    cols = draw(st.integers(1, max_side))
    seed = draw(st.integers(0, 2**32 - 1))
    p = draw(st.sampled_from([0.0, 0.2, 0.5, 0.9, 1.0]))
    occ = np.random.default_rng(seed).random((rows, cols)) < p
    return occ


def brute_density(occ: np.ndarray, window: int, outside: str) -> np.ndarray:
    rows, cols = occ.shape
    k = window // 2
    out = np.zeros(occ.shape)
    for r in range(rows):
        for c in range(cols):
            count = inside = 0
            for rr in range(r - k, r + k + 1):
                for cc in range(c - k, c + k + 1):
                    if 0 <= rr < rows and 0 <= cc < cols:
                        inside += 1
                        count += bool(occ[rr, cc])
                    elif outside == "occupied":
                        count += 1
            out[r, c] = count / (window * window if outside == "occupied" else inside)
    return out


@settings(max_examples=60, deadline=None)
@given(occ=grids(), window=st.sampled_from([1, 3, 5, 7]), outside=st.sampled_from(["occupied", "ignore"]))
def test_density_equals_brute_force_window_count(occ, window, outside):
    g = GridMap(occ, 0.2)
    np.testing.assert_allclose(g.density(window, outside), brute_density(occ, window, outside), atol=1e-12)


def test_density_is_cached_and_read_only():
    g = GridMap(np.eye(6, dtype=bool))
    a = g.density(3)
    assert g.density(3) is a
    with pytest.raises(ValueError):
        a[0, 0] = 0.5


@pytest.mark.parametrize("window", [0, -3, 2, 4, 3.0, True])
def test_density_rejects_bad_windows(window):
    with pytest.raises(InvalidParameterError, match="odd positive"):
        GridMap(np.zeros((3, 3), dtype=bool)).density(window)


def test_density_rejects_unknown_outside_mode():
    with pytest.raises(InvalidParameterError, match="outside"):
        GridMap(np.zeros((3, 3), dtype=bool)).density(3, outside="wall")


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 50),
    cols=st.integers(1, 50),
    res=st.sampled_from([0.05, 0.1, 0.2, 1.0, 0.37]),
    ox=st.floats(-100, 100),
    oy=st.floats(-100, 100),
    data=st.data(),
)
def test_cell_world_round_trip(rows, cols, res, ox, oy, data):
    g = GridMap(np.zeros((rows, cols), dtype=bool), res, (ox, oy))
    r = data.draw(st.integers(0, rows - 1))
    c = data.draw(st.integers(0, cols - 1))
    xy = g.cell_to_world((r, c))
    assert tuple(g.world_to_cell(xy)) == (r, c)
    np.testing.assert_allclose(g.world_to_grid_float(xy), (r + 0.5, c + 0.5), atol=1e-6)
    # any point strictly inside the cell maps back to it
    fx, fy = data.draw(st.floats(0.01, 0.99)), data.draw(st.floats(0.01, 0.99))
    x = ox + (c + fx) * res
    y = oy + (rows - 1 - r + fy) * res
    assert tuple(g.world_to_cell((x, y))) == (r, c)


def test_cell_to_world_conventions():
    g = GridMap(np.zeros((4, 3), dtype=bool), 0.5, (10.0, 20.0))
    # row 0 is the top: its centre has the largest y
    np.testing.assert_allclose(g.cell_to_world((0, 0)), (10.25, 21.75))
    np.testing.assert_allclose(g.cell_to_world((3, 2)), (11.25, 20.25))
    np.testing.assert_allclose(g.cell_to_world([(0, 0), (3, 2)]), [(10.25, 21.75), (11.25, 20.25)])
    assert g.extent_m() == (10.0, 11.5, 20.0, 22.0)
    assert g.size_m == (1.5, 2.0)


@settings(max_examples=40, deadline=None)
@given(occ=grids(max_side=9), res=st.sampled_from([0.1, 0.2, 1.0]))
def test_distance_field_equals_brute_force(occ, res):
    g = GridMap(occ, res)
    d = g.distance_field_m()
    cells = np.argwhere(occ)
    if len(cells) == 0:
        assert np.isinf(d).all()
        return
    for r in range(occ.shape[0]):
        for c in range(occ.shape[1]):
            best = min(math.hypot(r - rr, c - cc) for rr, cc in cells) * res
            assert d[r, c] == pytest.approx(best, abs=1e-9)
            nr, nc = g.nearest_occupied()[:, r, c]
            assert occ[nr, nc]
            assert math.hypot(r - nr, c - nc) * res == pytest.approx(best, abs=1e-9)


def test_check_free_errors_name_the_problem():
    occ = np.zeros((3, 4), dtype=bool)
    occ[1, 2] = True
    g = GridMap(occ, name="t")
    assert g.check_free((0, 0)) == (0, 0)
    with pytest.raises(QueryError, match="outside the 3 x 4 map 't'"):
        g.check_free((3, 0), "start")
    with pytest.raises(QueryError, match="in an obstacle"):
        g.check_free((1, 2), "goal")
    with pytest.raises(QueryError, match="pair of integers"):
        g.check_free("x", "goal")


def test_gridmap_rejects_bad_construction():
    with pytest.raises(InvalidParameterError):
        GridMap(np.zeros((0, 3), dtype=bool))
    with pytest.raises(InvalidParameterError):
        GridMap(np.zeros((3, 3), dtype=bool), resolution_m=0.0)
    with pytest.raises(InvalidParameterError):
        GridMap(np.zeros((3, 3), dtype=bool), origin_xy_m=(float("nan"), 0.0))


def test_occupancy_is_copied_and_read_only():
    a = np.zeros((2, 2), dtype=bool)
    g = GridMap(a)
    a[0, 0] = True
    assert not g.occupied[0, 0]
    with pytest.raises(ValueError):
        g.occupied[0, 0] = True
