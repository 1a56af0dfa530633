"""The nearest obstacle *ahead* (sector queries of homenav.maps.distance) against brute force.

Runtime: a few seconds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.maps import GridMap, load_builtin
from homenav.maps.distance import (
    disc_clearance_m,
    disc_sector_clearance_m,
    sector_clearance_m,
    sector_clearance_reference,
    static_clearance_m,
)

HOME = load_builtin("home").grid


@settings(max_examples=80, deadline=None)
@given(st.floats(-0.5, 8.5), st.floats(-0.5, 8.5), st.floats(-4.0, 4.0), st.floats(0.01, math.pi / 2),
       st.floats(0.05, 3.5))
def test_sector_kernel_matches_the_candidate_point_reference(x, y, heading, half, cap):
    got = sector_clearance_m(HOME, (x, y), heading, half, cap)
    ref = sector_clearance_reference(HOME, (x, y), heading, half, cap)
    assert got == pytest.approx(ref, abs=1e-9)


def test_sector_on_random_grids_against_reference_and_bounds():
    rng = np.random.default_rng(5)
    for k in range(12):
        occ = rng.random((12, 9)) < 0.2
        g = GridMap(occ, 0.25, (1.0, -2.0))
        for _ in range(5):
            xy = (1.0 + rng.uniform(0, 9 * 0.25), -2.0 + rng.uniform(0, 12 * 0.25))
            h, half = rng.uniform(-math.pi, math.pi), rng.uniform(0.05, math.pi / 2)
            got = sector_clearance_m(g, xy, h, half, 1.5)
            assert got == pytest.approx(sector_clearance_reference(g, xy, h, half, 1.5), abs=1e-9), k
            # never nearer than the nearest obstacle in any direction
            assert got >= min(static_clearance_m(g, xy), 1.5) - 1e-12


def test_sector_known_values():
    occ = np.zeros((10, 10), dtype=bool)
    occ[4, 4] = True  # square x in [4, 5], y in [5, 6] at 1 m cells
    g = GridMap(occ, 1.0)
    q = math.radians(45)
    assert sector_clearance_m(g, (2.5, 5.5), 0.0, q, 5.0) == pytest.approx(1.5)  # straight ahead
    assert sector_clearance_m(g, (2.5, 5.5), math.pi, q, 9.0) == pytest.approx(2.5)  # behind: the edge
    # up with +-30 deg: the square (its nearest point 0 deg off, corner (4, 6) 18 deg off) is outside
    # the sector, the map's top edge y = 10 is the nearest obstacle in it
    assert sector_clearance_m(g, (2.5, 5.5), math.pi / 2, math.radians(30), 9.0) == pytest.approx(4.5)
    # up with +-80 deg: the boundary ray at 10 deg enters the square's left face x = 4
    d = sector_clearance_m(g, (2.5, 5.5), math.pi / 2, math.radians(80), 9.0)
    assert d == pytest.approx(1.5 / math.cos(math.radians(10)))
    assert sector_clearance_m(g, (4.5, 5.5), 1.0, q, 9.0) == 0.0  # inside the square
    assert sector_clearance_m(g, (-1.0, 5.0), 0.0, q, 9.0) == 0.0  # outside the map
    assert sector_clearance_m(g, (2.5, 5.5), 0.0, q, 1.0) == 1.0  # capped


def test_disc_sector_against_dense_sampling():
    rng = np.random.default_rng(2)
    for _ in range(100):
        p = rng.uniform(-2, 2, 2)
        h, half = rng.uniform(-math.pi, math.pi), rng.uniform(0.05, math.pi / 2)
        centres = rng.uniform(-3, 3, (3, 2))
        radii = rng.uniform(0.1, 0.6, 3)
        got = disc_sector_clearance_m(p, h, half, centres, radii, 3.0)
        # dense reference: points filling every disc, kept where they lie in the sector
        best = 3.0
        rr, aa = np.meshgrid(np.linspace(0, 1, 30), np.linspace(0, 2 * np.pi, 720))
        for c, r in zip(centres, radii, strict=True):
            pts = c + np.stack([r * rr.ravel() * np.cos(aa.ravel()), r * rr.ravel() * np.sin(aa.ravel())], 1)
            v = pts - p
            ang = np.abs(np.remainder(np.arctan2(v[:, 1], v[:, 0]) - h + np.pi, 2 * np.pi) - np.pi)
            dist = np.hypot(v[:, 0], v[:, 1])[ang <= half]
            if len(dist):
                best = min(best, float(dist.min()))
        assert got <= best + 1e-9  # exact: never above a point that is really in the sector
        assert got == pytest.approx(best, abs=0.02)  # the sampling's resolution
        assert got >= min(disc_clearance_m(p, centres, radii), 3.0) - 1e-12


def test_disc_sector_known_values():
    q = math.radians(45)
    assert disc_sector_clearance_m((0, 0), 0.0, q, [(2.0, 0.0)], [0.5]) == pytest.approx(1.5)
    assert disc_sector_clearance_m((0, 0), math.pi, q, [(2.0, 0.0)], [0.5]) == 3.0  # behind
    assert disc_sector_clearance_m((0, 0), 0.0, q, [(0.1, 0.0)], [0.5]) == 0.0  # inside
    assert disc_sector_clearance_m((0, 0), 0.0, q, np.zeros((0, 2)), np.zeros(0)) == 3.0
    # a disc centred at 60 deg whose edge reaches into the 45 deg ray: the ray's entry point
    c = (2 * math.cos(math.radians(60)), 2 * math.sin(math.radians(60)))
    got = disc_sector_clearance_m((0, 0), 0.0, q, [c], [0.6])
    t = 2 * math.cos(math.radians(15))
    assert got == pytest.approx(t - math.sqrt(0.36 - (2 * math.sin(math.radians(15))) ** 2))


@pytest.mark.parametrize("kw", [{"half_angle_rad": 0.0}, {"half_angle_rad": 2.0}, {"cap_m": 0.0},
                                {"heading_rad": float("nan")}])
def test_sector_bad_input(kw):
    args = {"heading_rad": 0.0, "half_angle_rad": 0.5, "cap_m": 3.0, **kw}
    with pytest.raises(InvalidParameterError, match="sector"):
        sector_clearance_m(HOME, (1.0, 1.0), **args)
    with pytest.raises(InvalidParameterError, match="sector"):
        disc_sector_clearance_m((1.0, 1.0), centres_xy_m=[(2, 2)], radii_m=[0.2], **args)
