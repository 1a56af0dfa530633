"""The generic Mamdani engine: sets, validation, numba kernel vs numpy reference, clipping, NaN,
the no-rule-fired result. Runtime: a few seconds."""

from __future__ import annotations

import bisect
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.local.fuzzy import paper_controller, perturbed_controller
from homenav.local.fuzzy.engine import MamdaniController, Rule, Trapezoid, Triangle, Variable, rule


def test_triangle_membership_values_and_shoulders():
    t = Triangle(1.0, 2.0, 4.0)
    np.testing.assert_allclose(t.membership([0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0]), [0, 0, 0.5, 1, 0.5, 0, 0])
    left = Triangle(0.0, 0.0, 2.0)
    np.testing.assert_allclose(left.membership([0.0, 1.0, 2.0]), [1.0, 0.5, 0.0])
    right = Triangle(0.0, 2.0, 2.0)
    np.testing.assert_allclose(right.membership([0.0, 1.0, 2.0]), [0.0, 0.5, 1.0])


def test_trapezoid_membership_values():
    t = Trapezoid(0.0, 1.0, 2.0, 4.0)
    x = [-1, 0, 0.5, 1, 1.5, 2, 3, 4, 5]
    np.testing.assert_allclose(t.membership(x), [0, 0, 0.5, 1, 1, 1, 0.5, 0, 0])
    assert Triangle(1, 2, 3).as_trapezoid() == (1.0, 2.0, 2.0, 3.0)


@pytest.mark.parametrize("verts", [(1, 0, 2), (0, 2, 1), (0, float("nan"), 1), (0, 1, float("inf"))])
def test_bad_triangle_vertices_are_refused(verts):
    with pytest.raises(InvalidParameterError, match="triangle"):
        Triangle(*verts)


def test_bad_variables_and_rules_are_refused():
    with pytest.raises(InvalidParameterError, match="lo < hi"):
        Variable("x", 1.0, 1.0, (("a", Triangle(1, 1, 1)),))
    with pytest.raises(InvalidParameterError, match="leaves the universe"):
        Variable("x", 0.0, 1.0, (("a", Triangle(0, 0.5, 1.5)),))
    with pytest.raises(InvalidParameterError, match="duplicate"):
        Variable("x", 0.0, 1.0, (("a", Triangle(0, 0, 1)), ("a", Triangle(0, 1, 1))))
    with pytest.raises(InvalidParameterError, match="no sets"):
        Variable("x", 0.0, 1.0, ())
    with pytest.raises(InvalidParameterError, match="twice"):
        Rule((("x", "a"), ("x", "b")), (("u", "s"),))
    x = Variable("x", 0.0, 1.0, (("a", Triangle(0, 0, 1)), ("b", Triangle(0, 1, 1))))
    u = Variable("u", 0.0, 1.0, (("s", Triangle(0, 0, 1)),))
    with pytest.raises(InvalidParameterError, match=r"unknown set of variable 'x' 'c'.*a, b"):
        MamdaniController([x], [u], [rule({"x": "c"}, {"u": "s"})])
    with pytest.raises(InvalidParameterError, match="unknown output variable"):
        MamdaniController([x], [u], [rule({"x": "a"}, {"v": "s"})])
    for bad in (0, 1, 2.5, True, "101"):
        with pytest.raises(InvalidParameterError, match="resolution"):
            MamdaniController([x], [u], [rule({"x": "a"}, {"u": "s"})], resolution=bad)


def test_nan_is_refused_naming_the_input():
    c = paper_controller()
    with pytest.raises(InvalidParameterError, match="input e is NaN"):
        c.infer(float("nan"), 1.0)
    with pytest.raises(InvalidParameterError, match="input d is NaN"):
        c.infer(0.1, math.nan)
    with pytest.raises(InvalidParameterError, match=r"input d is NaN \(at index 2\)"):
        c.infer_many([0.1, 0.2, 0.3], [1.0, 2.0, np.nan])
    with pytest.raises(InvalidParameterError, match="must be numbers"):
        c.engine.infer("x", 1.0)
    with pytest.raises(InvalidParameterError, match="expected 2 inputs"):
        c.engine.infer(1.0)


def test_inputs_outside_the_universe_are_clipped():
    c = paper_controller()
    assert c.infer(-1.0, -5.0) == c.infer(0.0, 0.0)
    assert c.infer(10.0, 7.0) == c.infer(math.pi, 3.0)
    assert c.infer(math.inf, math.inf) == c.infer(math.pi, 3.0)
    assert c.infer(-math.inf, 1.2) == c.infer(0.0, 1.2)


def _trapezoid_controller(split_universes: bool) -> MamdaniController:
    x = Variable("x", -1.0, 2.0, (("lo", Trapezoid(-1, -1, -0.2, 0.5)), ("hi", Trapezoid(0.1, 0.93, 2, 2))))
    y = Variable("y", 0.0, 10.0, (("a", Trapezoid(0, 0, 3.3, 7.1)), ("b", Trapezoid(2.5, 6.0, 10, 10))))
    u = Variable("u", 0.0, 1.0, (("s", Trapezoid(0, 0.0005, 0.2017, 0.55)), ("l", Triangle(0.31, 0.777, 1))))
    w_hi = 5.0 if split_universes else 1.0
    w = Variable("w", 0.0, w_hi, (("s", Triangle(0, 0, 0.6 * w_hi)), ("l", Triangle(0.4 * w_hi, w_hi, w_hi))))
    rules = [
        rule({"x": "lo", "y": "a"}, {"u": "s", "w": "l"}),
        rule({"x": "hi"}, {"u": "l"}),
        rule({"y": "b"}, {"w": "s"}),
        rule({"x": "hi", "y": "a"}, {"w": "s"}),
    ]
    return MamdaniController([x, y], [u, w], rules, resolution=513)


CONTROLLERS = {
    "paper": paper_controller().engine,
    "paper-101": paper_controller(101).engine,
    "perturbed-3": perturbed_controller(3).engine,
    "trapezoids": _trapezoid_controller(False),
    "trapezoids-split": _trapezoid_controller(True),
}


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_numba_kernel_equals_numpy_reference(name):
    m = CONTROLLERS[name]
    rng = np.random.default_rng(5)
    lo, hi = m._in_lohi[:, 0], m._in_lohi[:, 1]
    xs = rng.uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), size=(400, len(lo)))
    ours = m.infer_many(*xs.T)
    ref = m.infer_reference(*xs.T)
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-12)
    singles = np.array([m.infer(*row) for row in xs[:50]])
    np.testing.assert_allclose(singles, ours[:50], rtol=0, atol=1e-15)


@settings(max_examples=150, deadline=None)
@given(e=st.floats(-1, 5), d=st.floats(-1, 5), seed=st.integers(0, 10**6))
def test_kernel_equals_reference_at_arbitrary_points(e, d, seed):
    for m in (CONTROLLERS["paper"], perturbed_controller(seed).engine):
        np.testing.assert_allclose(m.infer_many([e], [d]), m.infer_reference([e], [d]), rtol=0, atol=1e-12)


def test_infer_many_broadcasts_and_flattens():
    c = paper_controller()
    e = np.linspace(0, 3, 6).reshape(2, 3)
    out = c.infer_many(e, 1.0)
    assert out.shape == (6, 3)
    np.testing.assert_allclose(out[4], c.infer(e.ravel()[4], 1.0))


def test_when_no_rule_fires_the_output_is_its_empty_value():
    x = Variable("x", 0.0, 1.0, (("a", Triangle(0, 0, 0.4)), ("b", Triangle(0.7, 1, 1))))
    u = Variable("u", 0.0, 2.0, (("s", Triangle(0, 0.2, 0.4)),))
    v = Variable("v", 0.0, 2.0, (("s", Triangle(0, 0.2, 0.4)),), empty_value=0.25)
    m = MamdaniController([x], [u, v], [rule({"x": "a"}, {"u": "s", "v": "s"})])
    assert m.infer(0.5) == (1.0, 0.25)  # universe midpoint, and the declared value
    assert m.infer(0.95) == (1.0, 0.25)  # set b fires, but no rule uses it
    fired = m.fired([0.1, 0.5, 0.95])
    np.testing.assert_array_equal(fired, [[True, True], [False, False], [False, False]])
    np.testing.assert_allclose(m.infer_reference([0.1, 0.5]), m.infer_many([0.1, 0.5]), atol=1e-12)
    with pytest.raises(InvalidParameterError, match="empty_value"):
        Variable("w", 0.0, 1.0, (("s", Triangle(0, 0, 1)),), empty_value=3.0)


def test_single_active_set_gives_that_cut_sets_centroid():
    """One symmetric set cut at any level has its centre as the centroid."""
    x = Variable("x", 0.0, 1.0, (("a", Triangle(0, 0, 1)),))
    u = Variable("u", 0.0, 1.0, (("m", Triangle(0.1, 0.35, 0.6)),))
    m = MamdaniController([x], [u], [rule({"x": "a"}, {"u": "m"})])
    for level in (0.05, 0.3, 0.77, 1.0):
        assert m.infer(1.0 - level)[0] == pytest.approx(0.35, abs=1e-12)


def test_membership_helper_for_plots():
    c = paper_controller().engine
    mu = c.memberships("d", [0.0, 1.5, 3.0, 4.0])
    np.testing.assert_allclose(mu["N"], [1.0, 1 / 6, 0.0, 0.0])
    np.testing.assert_allclose(mu["F"], [0.0, 0.0, 1.0, 1.0])
    with pytest.raises(InvalidParameterError, match="unknown variable"):
        c.memberships("z", [0.0])


@st.composite
def random_controllers(draw):
    """One input with 3 covering sets, one output with 1-4 arbitrary (possibly overlapping) sets."""
    def verts(n):
        return sorted(draw(st.lists(st.floats(0, 1), min_size=n, max_size=n)))

    def shape():
        if draw(st.booleans()):
            return Triangle(*verts(3))
        return Trapezoid(*verts(4))

    x_sets = (("a", Triangle(0, 0, 0.5)), ("b", Triangle(0, 0.5, 1)), ("c", Triangle(0.5, 1, 1)))
    x = Variable("x", 0.0, 1.0, x_sets)
    k = draw(st.integers(1, 4))
    u = Variable("u", 0.0, 1.0, tuple((f"s{i}", shape()) for i in range(k)))
    rules = [rule({"x": label}, {"u": f"s{draw(st.integers(0, k - 1))}"}) for label in ("a", "b", "c")]
    return MamdaniController([x], [u], rules, resolution=draw(st.sampled_from([2, 3, 17, 101, 1001])))


# 5e-324 and 1e-310 give subnormal firing strengths
TINY_INPUTS = [6e-53, 1e-300, 1e-9, 0.5 - 1e-12, 1 - 1e-15, 5e-324, 1e-310]


def _three_rule_controller(sets, consequents, resolution=3) -> MamdaniController:
    """The shape :func:`random_controllers` draws: rules a, b, c -> the given output sets."""
    x_sets = (("a", Triangle(0, 0, 0.5)), ("b", Triangle(0, 0.5, 1)), ("c", Triangle(0.5, 1, 1)))
    x = Variable("x", 0.0, 1.0, x_sets)
    u = Variable("u", 0.0, 1.0, tuple((f"s{i}", s) for i, s in enumerate(sets)))
    rules = [rule({"x": label}, {"u": f"s{c}"}) for label, c in zip("abc", consequents, strict=True)]
    return MamdaniController([x], [u], rules, resolution=resolution)


# Tiny cut levels on a falling edge, 3 output samples (found by hypothesis); each exact centroid
# at the input named is 0.5.
TINY_LEVEL_CASES = {
    # 0.5 - 1e-12 cuts s0 at 2e-12: the kernel interpolated the set at its falling-edge corner
    # (0.48 + slope·(x - 0.5), ~4 digits left) and was off by 4.6e-6
    "kernel-corner-value": _three_rule_controller(
        [Triangle(0.0, 0.4375, 0.90625), Triangle(0, 0.25, 0.5), Triangle(0, 0, 0)], (0, 1, 0)),
    # the same, but there the reference's np.interp was the one off by 4.6e-6
    "reference-corner-value": _three_rule_controller(
        [Triangle(0.0, 0.0625, 0.90625), Triangle(0.5, 0.75, 1.0)], (0, 1, 0)),
    # 6e-53 cuts s2 at 1.2e-52: the falling-edge corner rounds onto the last sample, both dropped
    # it and agreed on 0.389; 1e-9 (level 2e-9) put the reference off by 2.4e-9
    "corner-on-sample": _three_rule_controller(
        [Triangle(0.5, 0.75, 1.0), Triangle(0, 0, 0), Trapezoid(0, 0.625, 0.75, 1.0), Trapezoid(0, 0, 0, 0)],
        (0, 2, 0)),
    # 5e-324 cuts s2 at 1e-323 (two bits): the kernel's weight-times-level products rounded in the
    # subnormals to 0.333
    "subnormal-level": _three_rule_controller(
        [Triangle(0.0, 0.25, 0.5), Trapezoid(0, 0, 0, 0), Trapezoid(0, 0, 0, 1.0)], (0, 2, 0)),
}


def _exact_centroid(m: MamdaniController, x: float) -> Fraction | None:
    """The centroid of the documented polyline in exact arithmetic (one input, output 0): the
    sampled sets and the float firing strengths taken as exact rationals, the crossing points of
    each set with its cut level exact. None when nothing fires."""
    mu = [float(ms.membership(np.clip([x], 0.0, 1.0))[0]) for _, ms in m.inputs[0].sets]
    n_sets = len(m.outputs[0].sets)
    cuts = [Fraction(0)] * n_sets
    for r in range(len(m.rules)):
        t = m._rule_cons[r, 0]
        cuts[t] = max(cuts[t], Fraction(mu[m._rule_ante[r, 0]]))
    grid = [Fraction(float(g)) for g in m.output_universe(0)]
    tabs = [[Fraction(float(y)) for y in m._out_tab[0, t]] for t in range(n_sets)]
    pts = set(grid)
    for w, tab in zip(cuts, tabs, strict=True):
        for i in range(len(grid) - 1):
            if w > 0 and (tab[i] - w) * (tab[i + 1] - w) < 0:
                pts.add(grid[i] + (w - tab[i]) * (grid[i + 1] - grid[i]) / (tab[i + 1] - tab[i]))
    pts = sorted(pts)

    def value(x):
        i = min(bisect.bisect_right(grid, x) - 1, len(grid) - 2)
        y = Fraction(0)
        for w, tab in zip(cuts, tabs, strict=True):
            y = max(y, min(w, tab[i] + (tab[i + 1] - tab[i]) * (x - grid[i]) / (grid[i + 1] - grid[i])))
        return y

    ys = [value(p) for p in pts]
    area = moment = Fraction(0)
    for x1, x2, y1, y2 in zip(pts[:-1], pts[1:], ys[:-1], ys[1:], strict=True):
        h = x2 - x1
        area += h * (y1 + y2) / 2
        moment += h * h * (y1 + 2 * y2) / 6 + h * x1 * (y1 + y2) / 2
    return moment / area if area else None


def _assert_exact(m: MamdaniController, xs, atol=1e-12):
    exact = [_exact_centroid(m, x) for x in xs]
    exact = np.array([[m.outputs[0].empty_result if e is None else float(e)] for e in exact])
    np.testing.assert_allclose(m.infer_many(xs), exact, rtol=0, atol=atol)
    np.testing.assert_allclose(m.infer_reference(xs), exact, rtol=0, atol=atol)


@pytest.mark.parametrize("name", sorted(TINY_LEVEL_CASES))
def test_tiny_cut_levels_give_the_exact_centroid(name):
    """Kernel and reference against exact rational arithmetic on the same sampled universe."""
    m = TINY_LEVEL_CASES[name]
    _assert_exact(m, [0.0, *TINY_INPUTS])


@settings(max_examples=60, deadline=None)
@given(m=random_controllers(), xs=st.lists(st.floats(-0.2, 1.2), min_size=1, max_size=5))
def test_kernel_and_reference_equal_exact_arithmetic_on_random_controllers(m, xs):
    if m.resolution > 101:
        m = MamdaniController(m.inputs, m.outputs, m.rules, resolution=17)
    _assert_exact(m, [*xs, *TINY_INPUTS])


@settings(max_examples=200, deadline=None)
@given(m=random_controllers(), xs=st.lists(st.floats(-0.2, 1.2), min_size=1, max_size=20))
@example(m=TINY_LEVEL_CASES["kernel-corner-value"], xs=[0.0])
@example(m=TINY_LEVEL_CASES["reference-corner-value"], xs=[0.0])
@example(m=TINY_LEVEL_CASES["subnormal-level"], xs=[5e-324])
def test_kernel_equals_reference_on_random_controllers(m, xs):
    # tiny inputs give tiny firing strengths: the centroid must stay exact relative to them
    xs = [*xs, *TINY_INPUTS]
    np.testing.assert_allclose(m.infer_many(xs), m.infer_reference(xs), rtol=0, atol=1e-9)
