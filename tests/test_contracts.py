"""The shared contracts: weights, atomic writes."""

import os
import stat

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
