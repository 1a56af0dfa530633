"""The simulated range sensor against homenav.maps.distance (the one distance module)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homenav.errors import InvalidParameterError
from homenav.maps.distance import segment_clearance_m, static_clearance_m
from homenav.maps.grid import GridMap
from homenav.maps.raycast import beam_angles, range_scan


def _random_grid(seed: int) -> GridMap:
    rng = np.random.default_rng(seed)
    occ = rng.random((24, 30)) < 0.18
    return GridMap(occ, 0.1, (-1.0, 0.5))


@pytest.mark.parametrize("seed", range(6))
def test_every_range_agrees_with_the_distance_module(seed):
    grid = _random_grid(seed)
    rng = np.random.default_rng(100 + seed)
    free = np.argwhere(~grid.occupied)
    angles = beam_angles(64)
    eps = 1e-7
    for cell in free[rng.choice(len(free), 12, replace=False)]:
        x, y = grid.cell_to_world(cell) + rng.uniform(-0.04, 0.04, 2)
        th = rng.uniform(-math.pi, math.pi)
        ranges = range_scan(grid, (x, y, th), angles, 1.5)
        assert ranges.shape == (64,) and (ranges >= 0).all() and (ranges <= 1.5).all()
        for a, r in zip(angles, ranges, strict=True):
            d = np.array([math.cos(th + a), math.sin(th + a)])
            p0 = np.array([x, y])
            # nothing is hit before the range: the segment up to just short of it is clear
            if r > eps:
                assert segment_clearance_m(grid, p0, p0 + (r - eps) * d, cap_m=1.0) > 0.0
            if r < 1.5:
                # ... and just past it lies an occupied square or the outside of the map
                assert static_clearance_m(grid, p0 + (r + eps) * d) == 0.0


def test_walls_edges_and_movers_by_hand():
    occ = np.zeros((10, 10), dtype=bool)
    occ[:, 7] = True
    grid = GridMap(occ, 0.1)
    east, north, west, south = range_scan(grid, (0.25, 0.5, 0.0), beam_angles(4), 2.0)
    assert (east, north, west, south) == pytest.approx((0.45, 0.5, 0.25, 0.5))
    # the heading turns the beams
    assert range_scan(grid, (0.25, 0.5, math.pi / 2), [0.0], 2.0)[0] == pytest.approx(0.5)
    # a diagonal beam to the corner of the free region
    assert range_scan(grid, (0.35, 0.35, math.pi / 4), [0.0], 5.0)[0] == pytest.approx(0.35 * math.sqrt(2))
    # movers: the nearer of wall and disc; one behind does not count; inside one reads 0
    r = range_scan(grid, (0.25, 0.5, 0.0), [0.0, math.pi], 2.0, [(0.5, 0.5), (0.6, 0.5)], [0.1, 0.05])
    assert r == pytest.approx([0.15, 0.25])
    assert range_scan(grid, (0.25, 0.5, 0.0), [0.0], 2.0, [(0.26, 0.5)], [0.1])[0] == 0.0
    # capped at the range; 0 from inside a wall or outside the map
    assert range_scan(GridMap(np.zeros((50, 50), bool), 0.1), (2.5, 2.5, 0.0), [0.0], 1.0)[0] == 1.0
    assert range_scan(grid, (0.75, 0.5, 0.0), [0.0], 2.0)[0] == 0.0
    assert range_scan(grid, (-0.5, 0.5, 0.0), [0.0], 2.0)[0] == 0.0


def test_a_narrow_field_of_view():
    a = beam_angles(5, math.radians(90))
    assert np.degrees(a).tolist() == pytest.approx([-45, -22.5, 0, 22.5, 45])


@pytest.mark.parametrize("call, match", [
    (lambda g: range_scan(g, (0.0, math.nan, 0.0), [0.0], 1.0), "finite"),
    (lambda g: range_scan(g, (0.1, 0.1), [0.0], 1.0), "pose"),
    (lambda g: range_scan(g, (0.1, 0.1, 0.0), [0.0], 0.0), "max_range_m"),
    (lambda g: range_scan(g, (0.1, 0.1, 0.0), [math.inf], 1.0), "angles"),
    (lambda g: range_scan(g, (0.1, 0.1, 0.0), [0.0], 1.0, [(0.5, 0.5)], [0.1, 0.2]), "radii"),
    (lambda g: beam_angles(0), "n_beams"),
    (lambda g: beam_angles(4, 7.0), "fov_rad"),
])
def test_bad_input_is_refused(call, match):
    with pytest.raises(InvalidParameterError, match=match):
        call(GridMap(np.zeros((5, 5), bool), 0.1))
