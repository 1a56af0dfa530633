"""The shared contracts: weights, atomic writes."""

import os
import stat

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.fileio import atomic_open, atomic_write_text
from homenav.local.types import Weights


@given(st.floats(0, 1e6), st.floats(0, 1e6), st.floats(0, 1e6))
def test_normalised_weights_are_valid(a, b, c):
    if a + b + c <= 0:
        with pytest.raises(InvalidParameterError):
            Weights.normalised(a, b, c)
        return
    w = Weights.normalised(a, b, c)
    assert min(w.as_tuple()) >= 0
    assert abs(sum(w.as_tuple()) - 1) <= 1e-9


@pytest.mark.parametrize("bad", [(-0.1, 0.6, 0.5), (0.2, 0.2, 0.2), (float("nan"), 0.5, 0.5)])
def test_bad_weights_refused(bad):
    with pytest.raises(InvalidParameterError):
        Weights(*bad)


def test_atomic_write_leaves_nothing_on_error(tmp_path):
    target = tmp_path / "out.txt"
    atomic_write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_open(target) as fh:
        fh.write("half")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_atomic_write_uses_normal_permissions(tmp_path):
    target = tmp_path / "out.txt"
    atomic_write_text(target, "x")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask


def _brute_inflated(occ, res, radius):
    rows, cols = occ.shape
    out = occ.copy()
    for r in range(rows):
        for c in range(cols):
            cx, cy = c + 0.5, r + 0.5
            # squares of occupied cells, and the ring of cells just outside the map (the edge)
            for rr in range(-1, rows + 1):
                for cc in range(-1, cols + 1):
                    inside = 0 <= rr < rows and 0 <= cc < cols
                    if inside and not occ[rr, cc]:
                        continue
                    dx = max(cc - cx, 0.0, cx - (cc + 1))
                    dy = max(rr - cy, 0.0, cy - (rr + 1))
                    if np.hypot(dx, dy) * res < radius:
                        out[r, c] = True
    return out


@given(st.integers(2, 9), st.integers(2, 9), st.integers(0, 2**32 - 1),
       st.sampled_from([0.05, 0.1, 0.15, 0.2, 0.35, 0.5]))
def test_inflation_matches_brute_force(rows, cols, seed, radius):
    from homenav.maps.grid import GridMap

    occ = np.random.default_rng(seed).random((rows, cols)) < 0.2
    g = GridMap(occ, 0.2)
    np.testing.assert_array_equal(g.inflated(radius).occupied, _brute_inflated(occ, 0.2, radius))
    assert g.inflated(0).occupied is g.occupied


def test_inflation_refuses_negative_radius():
    from homenav.maps.grid import GridMap

    with pytest.raises(InvalidParameterError):
        GridMap(np.zeros((3, 3), bool)).inflated(-0.1)
