"""Oracle: homenav's Mamdani engine against scikit-fuzzy's ``skfuzzy.control``.

Apples-to-apples: scikit-fuzzy is given the same sets and rules, its defaults are the same
method (AND = np.fmin, accumulation = np.fmax, consequent weight 1 so implication = min cut,
defuzzify_method = 'centroid', clip_to_bounds = True), each output universe is the same
``np.linspace(0, 1, resolution)``, and each input universe contains every vertex of its sets, so
its interpolated input memberships equal the exact ones homenav evaluates. Runtime: ~15 s.
"""

from __future__ import annotations

import numpy as np
import pytest

from homenav.local.fuzzy import paper_controller, perturbed_controller
from homenav.local.fuzzy.engine import MamdaniController, Trapezoid, Triangle, Variable, rule

fuzz = pytest.importorskip("skfuzzy")
ctrl = pytest.importorskip("skfuzzy.control")

TOL = 1e-6
# scikit-fuzzy 0.5 calls np.maximum with three positional arguments
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _mf(universe, ms):
    if isinstance(ms, Triangle):
        return fuzz.trimf(universe, list(ms.vertices))
    return fuzz.trapmf(universe, list(ms.vertices))


def skfuzzy_simulation(engine: MamdaniController) -> ctrl.ControlSystemSimulation:
    """scikit-fuzzy's ControlSystemSimulation for the same variables, sets and rules."""
    ants = {}
    for v in engine.inputs:
        verts = np.array([x for _, ms in v.sets for x in ms.vertices])
        universe = np.unique(np.concatenate([np.linspace(v.lo, v.hi, 101), verts]))
        ant = ctrl.Antecedent(universe, v.name)
        for label, ms in v.sets:
            ant[label] = _mf(universe, ms)
        ants[v.name] = ant
    cons = {}
    for v in engine.outputs:
        universe = np.linspace(v.lo, v.hi, engine.resolution)
        con = ctrl.Consequent(universe, v.name)  # defuzzify_method='centroid' by default
        for label, ms in v.sets:
            con[label] = _mf(universe, ms)
        cons[v.name] = con
    rules = []
    for r in engine.rules:
        antecedent = None
        for var, label in r.antecedents:
            term = ants[var][label]
            antecedent = term if antecedent is None else antecedent & term
        rules.append(ctrl.Rule(antecedent, [cons[var][label] for var, label in r.consequents]))
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


def skfuzzy_array(engine: MamdaniController, *columns: np.ndarray) -> np.ndarray:
    sim = skfuzzy_simulation(engine)
    for v, col in zip(engine.inputs, columns, strict=True):
        sim.input[v.name] = np.asarray(col, dtype=float)
    sim.compute()
    return np.stack([np.asarray(sim.output[v.name]) for v in engine.outputs], axis=1)


def _axis(lo: float, hi: float, vertices, n: int) -> np.ndarray:
    """Evenly spread points, the edges, every vertex and its close neighbours, and out-of-range values."""
    v = np.asarray(vertices, dtype=float)
    outside = [lo - 1.0, lo - 1e-12, hi + 1e-12, hi + 0.7, hi + 10.0]
    pts = [np.linspace(lo, hi, n), v, v - 1e-9, v + 1e-9, outside]
    return np.unique(np.concatenate(pts))


def paper_inputs(c) -> tuple[np.ndarray, np.ndarray]:
    e_vert = [x for _, ms in c.variable("e").sets for x in ms.vertices]
    d_vert = [x for _, ms in c.variable("d").sets for x in ms.vertices]
    e = _axis(0.0, np.pi, e_vert, 33)
    d = _axis(0.0, 3.0, d_vert, 33)
    E, D = np.meshgrid(e, d, indexing="ij")
    return E.ravel(), D.ravel()


def test_paper_controller_matches_skfuzzy_on_a_dense_input_set():
    c = paper_controller()
    e, d = paper_inputs(c)
    assert e.size >= 2500
    assert e.min() < 0 and e.max() > np.pi and d.min() < 0 and d.max() > 3  # clipped values included
    ours = c.infer_many(e, d)
    ref = skfuzzy_array(c.engine, e, d)
    err = np.abs(ours - ref)
    assert err.max() <= TOL, f"worst at e={e[err.max(1).argmax()]}, d={d[err.max(1).argmax()]}: {err.max()}"


def test_single_calls_match_skfuzzy_scalar_simulation():
    c = paper_controller()
    sim = skfuzzy_simulation(c.engine)
    rng = np.random.default_rng(7)
    pts = np.vstack([
        rng.uniform([-0.5, -0.5], [np.pi + 0.5, 3.5], size=(120, 2)),
        [[0, 0], [np.pi, 3], [np.pi / 2, 1.5], [np.pi / 3, 1.8], [5 * np.pi / 6, 2.2], [4.0, -2.0]],
    ])
    for e, d in pts:
        sim.input["e"] = float(e)
        sim.input["d"] = float(d)
        sim.compute()
        ref = [sim.output[k] for k in ("alpha", "beta", "gamma")]
        np.testing.assert_allclose(c.infer(e, d), ref, rtol=0, atol=TOL, err_msg=f"e={e}, d={d}")


@pytest.mark.parametrize("seed", range(10))
def test_perturbed_controllers_match_skfuzzy(seed):
    c = perturbed_controller(seed)
    rng = np.random.default_rng(100 + seed)
    e = np.concatenate([rng.uniform(-0.3, np.pi + 0.3, 140), [0, np.pi]])
    d = np.concatenate([rng.uniform(-0.3, 3.3, 140), [3, 0]])
    np.testing.assert_allclose(c.infer_many(e, d), skfuzzy_array(c.engine, e, d), rtol=0, atol=TOL)


def test_other_output_resolution_matches_skfuzzy():
    c = paper_controller(resolution=201)
    rng = np.random.default_rng(3)
    e, d = rng.uniform(0, np.pi, 200), rng.uniform(0, 3, 200)
    ours = c.infer_many(e, d)
    np.testing.assert_allclose(ours, skfuzzy_array(c.engine, e, d), rtol=0, atol=TOL)
    # and the sampling matters: the coarse result is not the fine one
    assert np.abs(ours - paper_controller().infer_many(e, d)).max() > 1e-6


def test_trapezoids_and_partial_rules_match_skfuzzy():
    """A generic controller: trapezoids, off-grid vertices, rules with one antecedent or one consequent."""
    x = Variable("x", -1.0, 2.0, (("lo", Trapezoid(-1, -1, -0.2, 0.5)), ("hi", Trapezoid(0.1, 0.93, 2, 2))))
    y = Variable("y", 0.0, 10.0, (("a", Trapezoid(0, 0, 3.3, 7.1)), ("b", Trapezoid(2.5, 6.0, 10, 10))))
    u = Variable("u", 0.0, 1.0, (("s", Trapezoid(0, 0.0005, 0.2017, 0.55)), ("l", Triangle(0.31, 0.777, 1))))
    w = Variable("w", 0.0, 1.0, (("s", Triangle(0, 0, 0.6)), ("m", Triangle(0.2, 0.5, 0.8)),
                                 ("l", Triangle(0.4, 1, 1))))
    rules = [
        rule({"x": "lo", "y": "a"}, {"u": "s", "w": "l"}),
        rule({"x": "hi"}, {"u": "l"}),
        rule({"y": "b"}, {"w": "m"}),
        rule({"x": "lo", "y": "b"}, {"w": "s", "u": "l"}),
        rule({"x": "hi", "y": "a"}, {"w": "s"}),
    ]
    m = MamdaniController([x, y], [u, w], rules, resolution=777)
    rng = np.random.default_rng(11)
    xs, ys = rng.uniform(-1.5, 2.5, 300), rng.uniform(-1, 11, 300)
    assert m.fired(xs, ys).all(), "this rule base covers both universes"
    ref = skfuzzy_array(m, xs, ys)
    ours = m.infer_many(xs, ys)
    np.testing.assert_allclose(ours, ref, rtol=0, atol=TOL)


def test_skfuzzy_has_no_result_where_no_rule_fires():
    """The case the engine defines itself (midpoint); scikit-fuzzy raises or omits the output."""
    x = Variable("x", 0.0, 1.0, (("a", Triangle(0, 0, 0.4)),))
    u = Variable("u", 0.0, 1.0, (("s", Triangle(0, 0.2, 0.4)),))
    m = MamdaniController([x], [u], [rule({"x": "a"}, {"u": "s"})], resolution=101)
    sim = skfuzzy_simulation(m)
    sim.input["x"] = 0.9
    sim.compute()  # lenient by default: the output is silently missing
    assert "u" not in sim.output
    assert m.infer(0.9) == (0.5,)
    assert not m.fired([0.9])[0, 0]
