"""The paper's controller (SPEC §5): properties its rules imply, normalisation, perturbation.
Runtime: a few seconds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.local.fuzzy import normalise, normalise_many, paper_controller, perturbed_controller
from homenav.local.fuzzy.paper import DISTANCE_SETS, HEADING_SETS, RULE_TABLE, WEIGHT_SETS
from homenav.local.types import Weights

C = paper_controller()
E = st.floats(-0.5, math.pi + 0.5)
D = st.floats(-0.5, 3.5)
SHOULDER = 0.4 / 3  # centroid of S (0, 0, 0.4); L's is 1 - that


def test_the_tables_are_the_papers():
    assert HEADING_SETS["M"] == (math.pi / 6, math.pi / 2, 5 * math.pi / 6)
    assert DISTANCE_SETS == {"N": (0.0, 0.0, 1.8), "M": (0.8, 1.5, 2.2), "F": (1.8, 3.0, 3.0)}
    assert WEIGHT_SETS["L"] == (0.6, 1.0, 1.0)
    assert RULE_TABLE[("S", "F")] == ("S", "S", "L") and RULE_TABLE[("L", "N")] == ("L", "L", "S")
    assert len(C.engine.rules) == 9 and C.resolution == 1001
    assert paper_controller() is C


@settings(max_examples=300, deadline=None)
@given(e=E, d=D)
def test_outputs_lie_between_the_shoulder_centroids_and_normalise_to_one(e, d):
    raw = C.infer(e, d)
    assert all(SHOULDER - 1e-12 <= r <= 1 - SHOULDER + 1e-12 for r in raw)
    w = C.weights(e, d)
    assert isinstance(w, Weights)
    assert sum(w.as_tuple()) == pytest.approx(1.0, abs=1e-12)
    assert min(w.as_tuple()) > 0
    np.testing.assert_allclose(w.as_tuple(), np.array(raw) / sum(raw), atol=1e-15)


@settings(max_examples=300, deadline=None)
@given(e=E, d=D)
def test_beta_and_gamma_mirror_each_other(e, d):
    # beta's consequents are gamma's mirrored (N->L vs N->S, M->M, F->S vs F->L) and the output
    # sets are symmetric about 0.5, so beta = 1 - gamma.
    _, beta, gamma = C.infer(e, d)
    assert beta + gamma == pytest.approx(1.0, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(e=E, d1=D, d2=D)
def test_gamma_grows_and_beta_falls_with_distance(e, d1, d2):
    lo, hi = sorted((d1, d2))
    a = C.infer(e, lo)
    b = C.infer(e, hi)
    assert b[2] >= a[2] - 1e-12
    assert b[1] <= a[1] + 1e-12


@settings(max_examples=200, deadline=None)
@given(e=st.floats(math.pi / 3, 4.0), d=st.sampled_from([0.0, 1.5, 3.0, 10.0]))
def test_alpha_ignores_distance_when_its_rules_do(e, d):
    # for e >= pi/3 only M and L fire, whose alpha consequents do not depend on d; at these d
    # one distance set is fully on, so the cut levels do not depend on d either.
    assert C.infer(e, d)[0] == pytest.approx(C.infer(e, 0.0)[0], abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(x=st.floats(-1, 4))
def test_symmetric_points(x):
    assert C.infer(math.pi / 2, x)[0] == pytest.approx(0.5, abs=1e-12)  # only e=M: alpha is M's centre
    _, beta, gamma = C.infer(x, 1.8)  # only d=M (N ends and F starts at 1.8)
    assert beta == pytest.approx(0.5, abs=1e-12) and gamma == pytest.approx(0.5, abs=1e-12)


def test_extreme_corners():
    # facing the waypoint with an obstacle far away: heading S, clearance S, velocity L
    assert C.infer(0.0, 3.0) == pytest.approx((SHOULDER, SHOULDER, 1 - SHOULDER), abs=1e-12)
    # facing away, obstacle at contact: heading L, clearance L, velocity S
    assert C.infer(math.pi, 0.0) == pytest.approx((1 - SHOULDER, 1 - SHOULDER, SHOULDER), abs=1e-12)


def test_normalise_helpers():
    assert normalise(1.0, 1.0, 2.0) == Weights(0.25, 0.25, 0.5)
    np.testing.assert_allclose(normalise_many([[1, 1, 2], [3, 0, 1]]), [[0.25, 0.25, 0.5], [0.75, 0, 0.25]])
    out = C.weights_many(np.linspace(0, 3, 7), 1.0)
    np.testing.assert_allclose(out.sum(1), 1.0)
    with pytest.raises(InvalidParameterError):
        normalise_many([[0, 0, 0]])
    with pytest.raises(InvalidParameterError):
        normalise(-1.0, 1.0, 1.0)


def _vertices(c):
    return {v.name: [ms.vertices for _, ms in v.sets] for v in c.engine.inputs + c.engine.outputs}


def test_perturbation_is_seeded_bounded_ordered_and_keeps_the_edges():
    base = _vertices(C)
    seen = []
    for seed in range(10):
        p = perturbed_controller(seed)
        assert _vertices(p) == _vertices(perturbed_controller(seed))
        seen.append(_vertices(p))
        for v in p.engine.inputs + p.engine.outputs:
            for (_, ms), orig in zip(v.sets, base[v.name], strict=True):
                verts = ms.vertices
                assert list(verts) == sorted(verts)
                assert v.lo <= min(verts) and max(verts) <= v.hi
                for new, old in zip(verts, orig, strict=True):
                    if old in (v.lo, v.hi):
                        assert new == old
                # every interior vertex is within 10 % of one of the set's originals (sorting may swap)
                assert all(any(abs(n - o) <= 0.1 * abs(o) + 1e-12 for o in orig) for n in verts)
    assert all(seen[i] != seen[j] for i in range(10) for j in range(i))
    assert any(_vertices(perturbed_controller(0))[k] != base[k] for k in base)


def test_perturbed_controllers_always_fire():
    e, d = np.meshgrid(np.linspace(0, math.pi, 61), np.linspace(0, 3, 61))
    for seed in range(10):
        assert perturbed_controller(seed).engine.fired(e, d).all()


def test_zero_fraction_is_the_paper_controller():
    p = perturbed_controller(42, fraction=0.0)
    e, d = np.linspace(0, math.pi, 50), np.linspace(0, 3, 50)
    np.testing.assert_array_equal(p.infer_many(e, d), C.infer_many(e, d))


@pytest.mark.parametrize("kwargs", [{"fraction": -0.1}, {"fraction": 1.0}, {"fraction": math.nan},
                                    {"seed": 1.5}, {"seed": None}, {"resolution": 1}])
def test_bad_perturbation_arguments(kwargs):
    args = {"seed": 0, **kwargs}
    with pytest.raises(InvalidParameterError):
        perturbed_controller(**args)


def test_bad_resolution():
    with pytest.raises(InvalidParameterError, match="resolution"):
        paper_controller(0)


@pytest.mark.parametrize("seed, fraction", [(0, 0.10), (7, 0.10), (123, 0.25)])
def test_perturbation_follows_its_documented_draw(seed, fraction):
    """Oracle from the docstring: draws in the order e, d, alpha, beta, gamma, sets in order, three
    per set; v -> lo + (v - lo)(1 + u), u ~ U(-f, f), vertices on the universe's edge kept, then
    clipped and sorted. Before sorting every moved vertex is within f of its own original."""
    rng = np.random.default_rng(seed)
    p = perturbed_controller(seed, fraction)
    for var, (lo, hi, sets) in zip(p.engine.inputs + p.engine.outputs, [
            (0.0, math.pi, HEADING_SETS), (0.0, 3.0, DISTANCE_SETS),
            *[(0.0, 1.0, WEIGHT_SETS)] * 3], strict=True):
        for (label, ms), (label0, orig) in zip(var.sets, sets.items(), strict=True):
            assert label == label0
            u = rng.uniform(-fraction, fraction, size=3)
            moved = []
            for v, ui in zip(orig, u, strict=True):
                if v in (lo, hi):
                    moved.append(v)
                    continue
                m = lo + (v - lo) * (1 + ui)
                assert abs(m - v) <= fraction * abs(v - lo) + 1e-12
                moved.append(min(max(m, lo), hi))
            assert ms.vertices == pytest.approx(tuple(sorted(moved)), abs=1e-15)
