"""Weight policies: registry, fixed, fuzzy (stub and paper controller), online and offline PSO."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.local.dwa import DWA, best_index
from homenav.local.policies import POLICY_NAMES, FixedPolicy, make_policy
from homenav.local.policies.base import policy_context
from homenav.local.policies.pso import PSOPolicy, project_to_simplex, tune_fixed_weights_pso
from homenav.local.robot import RobotState
from homenav.local.types import Command, ObstacleSnapshot, Weights
from homenav.maps import load_builtin

HOME = load_builtin("home")
TWO = ObstacleSnapshot(np.array([[3.0, 3.0], [5.0, 6.0]]), np.array([[0.5, 0.0], [0.0, -0.7]]),
                       np.array([0.2, 0.2]))
STATES = [RobotState(1.0, 1.0, 0.5, 0.4, 0.1), RobotState(2.5, 3.0, 0.0, 0.5, 0.0),
          RobotState(1.2, 6.0, -0.7, 0.3, -0.2), RobotState(5.5, 4.5, 1.5, 0.7, 0.3)]


def _ctx(state, last=None):
    d = DWA()
    ev = d.evaluate(d.context(state, HOME.goal_xy_m, HOME.grid, TWO, last_command=last))
    return policy_context(ev)


def test_registry():
    assert set(POLICY_NAMES) == {"fixed", "fuzzy", "pso"}
    for name in POLICY_NAMES:
        p = make_policy(name)
        assert p.name == name
        w = p.weights(_ctx(STATES[0]))
        assert isinstance(w, Weights) and sum(w.as_tuple()) == pytest.approx(1.0)
    with pytest.raises(InvalidParameterError, match="fixed, fuzzy, pso"):
        make_policy("genetic")
    with pytest.raises(InvalidParameterError, match="no parameter 'swarm'"):
        make_policy("pso", swarm=3)


def test_fixed_default_is_matlab_ratio():
    w = make_policy("fixed").weights(_ctx(STATES[0]))
    assert w.as_tuple() == pytest.approx((1 / 7, 4 / 7, 2 / 7))
    assert make_policy("fixed", alpha=0.2, beta=0.3, gamma=0.5).weights(None).as_tuple() == (0.2, 0.3, 0.5)


@pytest.mark.parametrize("abg", [(0.5, 0.6, -0.1), (0.2, 0.2, 0.2), (float("nan"), 0.5, 0.5),
                                 (2.0, 0.0, 0.0)])
def test_fixed_bad_weights_refused(abg):
    with pytest.raises(InvalidParameterError):
        FixedPolicy(*abg)


def test_fixed_partial_or_mixed_refused():
    with pytest.raises(InvalidParameterError):
        FixedPolicy(alpha=0.5, beta=0.5)
    with pytest.raises(InvalidParameterError):
        FixedPolicy(alpha=0.5, weights=Weights(0.2, 0.3, 0.5))


class StubController:
    name = "stub"

    def __init__(self):
        self.calls = []

    def infer(self, heading_rad, distance_m):
        self.calls.append((heading_rad, distance_m))
        return 0.2 + heading_rad, 0.4, 0.1 + distance_m


def test_fuzzy_normalises_stub_controller_on_context_inputs():
    stub = StubController()
    pol = make_policy("fuzzy", controller=stub)
    ctx = _ctx(STATES[0])
    w = pol.weights(ctx)
    e, d = ctx.heading_error_rad, ctx.clearance_m
    assert stub.calls == [(e, d)]
    s = (0.2 + e) + 0.4 + (0.1 + d)
    assert w.as_tuple() == pytest.approx(((0.2 + e) / s, 0.4 / s, (0.1 + d) / s))


def test_fuzzy_paper_controller_and_perturbed():
    from homenav.local.fuzzy import paper_controller

    ctx = _ctx(STATES[1])
    w = make_policy("fuzzy").weights(ctx)
    raw = paper_controller().infer(ctx.heading_error_rad, ctx.clearance_m)
    assert w.as_tuple() == pytest.approx(tuple(np.array(raw) / sum(raw)))
    wp = make_policy("fuzzy", perturb_seed=4).weights(ctx)
    assert sum(wp.as_tuple()) == pytest.approx(1.0)
    assert make_policy("fuzzy", perturb_seed=4).weights(ctx) == wp


def test_fuzzy_bad_input_refused():
    with pytest.raises(InvalidParameterError):
        make_policy("fuzzy", controller=object())
    ctx = _ctx(STATES[0])
    bad = type(ctx)(ctx.state, ctx.waypoint_xy_m, float("nan"), ctx.clearance_m, ctx.density,
                    ctx.evaluation, ctx.last_command)
    with pytest.raises(InvalidParameterError):
        make_policy("fuzzy", controller=StubController()).weights(bad)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=3, max_size=3), st.lists(st.floats(0, 1), min_size=3, max_size=3))
def test_project_to_simplex_is_the_nearest_simplex_point(x, y):
    x = np.array([x])
    p = project_to_simplex(x)[0]
    assert np.all(p >= 0) and p.sum() == pytest.approx(1.0)
    y = np.array(y)
    if y.sum() > 0:
        y = y / y.sum()
        assert np.linalg.norm(x[0] - p) <= np.linalg.norm(x[0] - y) + 1e-9


def _sequence(policy, steps=STATES):
    out, last = [], Command(0.0, 0.0)
    for s in steps:
        ctx = _ctx(s, last)
        w = policy.weights(ctx)
        out.append(w.as_tuple())
        k = best_index(ctx.evaluation, w)
        last = Command(float(ctx.evaluation.v_mps[k]), float(ctx.evaluation.omega_radps[k]))
    return out


def test_pso_seeded_and_kernel_matches_numpy_reference():
    a = _sequence(PSOPolicy(seed=7))
    assert a == _sequence(PSOPolicy(seed=7))
    assert a == _sequence(PSOPolicy(seed=7, use_numba=False))
    p = PSOPolicy(seed=7)
    _sequence(p)
    p.reset()
    assert _sequence(p) == a
    assert _sequence(PSOPolicy(seed=7, warm_start=False)) == _sequence(
        PSOPolicy(seed=7, warm_start=False, use_numba=False))


def test_pso_weights_pick_a_sample_at_least_as_good_as_its_initial_swarm():
    for s in STATES:
        ctx = _ctx(s)
        ev = ctx.evaluation
        pol = PSOPolicy(seed=1, warm_start=False)
        f = pol.objective(ev, ctx.last_command.omega_radps, 0.8, math.radians(30), 3.0)
        w = pol.weights(ctx)
        got = f[best_index(ev, w)]
        x0 = np.random.default_rng(1).dirichlet(np.ones(3), size=20)
        initial = [f[best_index(ev, Weights.normalised(*row))] for row in x0]
        assert got >= max(initial) - 1e-12
        # and no weight on a fine simplex grid beats it by a wide margin
        grid = [(a, b, 1 - a - b) for a in np.linspace(0, 1, 21) for b in np.linspace(0, 1 - a, 21)]
        best_grid = max(f[best_index(ev, Weights.normalised(*g))] for g in grid if min(g) >= 0)
        assert got >= best_grid - 0.2 * abs(best_grid) - 1e-9


def test_pso_objective_terms():
    ctx = _ctx(STATES[0], Command(0.4, 0.1))
    ev = ctx.evaluation
    pol = PSOPolicy(progress_weight=1.0, clearance_weight=0.0, smoothness_weight=0.0)
    f = pol.objective(ev, 0.1, 0.8, math.radians(30), 3.0)
    wx, wy = ev.waypoint_xy_m
    k = 5
    d0 = math.hypot(wx - 1.0, wy - 1.0)
    d1 = math.hypot(wx - ev.end_poses[k, 0], wy - ev.end_poses[k, 1])
    assert f[k] == pytest.approx((d0 - d1) / (0.8 * 2.0))
    smooth = PSOPolicy(progress_weight=0.0, clearance_weight=0.0, smoothness_weight=1.0)
    np.testing.assert_allclose(smooth.objective(ev, 0.1, 0.8, math.radians(30), 3.0),
                               -np.abs(ev.omega_radps - 0.1) / (2 * math.radians(30)))


@pytest.mark.parametrize("kwargs", [dict(swarm_size=0), dict(iterations=0), dict(inertia=-1.0),
                                    dict(c1=float("nan")), dict(max_speed=0.0), dict(seed=1.5)])
def test_pso_bad_parameters_refused(kwargs):
    with pytest.raises(InvalidParameterError):
        PSOPolicy(**kwargs)


def test_offline_tuning_finds_target_on_train_seeds_only():
    target = np.array([0.2, 0.5, 0.3])
    seen = []

    def episode(w, seed):
        seen.append(seed)
        return -float(np.sum((np.array(w.as_tuple()) - target) ** 2))

    w = tune_fixed_weights_pso(episode, train_seeds=[100, 101], exclude_seeds=range(50),
                               swarm_size=12, iterations=20, seed=0)
    assert np.allclose(w.as_tuple(), target, atol=0.05)
    assert set(seen) == {100, 101}
    assert tune_fixed_weights_pso(episode, [100, 101], [7], swarm_size=12, iterations=20, seed=0) == w
    with pytest.raises(InvalidParameterError, match=r"overlap the evaluation seeds \[3\]"):
        tune_fixed_weights_pso(episode, train_seeds=[3, 60], exclude_seeds=range(50))
    with pytest.raises(InvalidParameterError, match="evaluation seeds"):
        tune_fixed_weights_pso(episode, train_seeds=[100], exclude_seeds=[])
    with pytest.raises(InvalidParameterError):
        tune_fixed_weights_pso(episode, train_seeds=[], exclude_seeds=[1])
    with pytest.raises(InvalidParameterError):
        tune_fixed_weights_pso(lambda w, s: float("nan"), [1], [2], swarm_size=2, iterations=1)


def test_offline_pso_by_name_tunes_once_and_refuses_evaluation_seeds():
    target = np.array([0.6, 0.1, 0.3])
    calls = []

    def episode(w, seed):
        calls.append(seed)
        return -float(np.sum((np.array(w.as_tuple()) - target) ** 2))

    pol = make_policy("pso", mode="offline", episode_fn=episode, train_seeds=range(1000, 1003),
                      eval_seeds=range(50), seed=3, swarm_size=12, iterations=20)
    assert set(calls) == {1000, 1001, 1002} and len(calls) == 12 * 21 * 3
    assert np.allclose(pol.tuned.as_tuple(), target, atol=0.05)
    n = len(calls)
    assert pol.weights(_ctx(STATES[0])) == pol.tuned == pol.weights(_ctx(STATES[1]))
    assert len(calls) == n  # no episodes at run time
    again = make_policy("pso", mode="offline", episode_fn=episode, train_seeds=range(1000, 1003),
                        eval_seeds=range(50), seed=3, swarm_size=12, iterations=20)
    assert again.tuned == pol.tuned  # seeded
    with pytest.raises(InvalidParameterError, match="overlap"):
        make_policy("pso", mode="offline", episode_fn=episode, train_seeds=[10, 1000], eval_seeds=range(50))
    with pytest.raises(InvalidParameterError, match="evaluation seeds"):
        make_policy("pso", mode="offline", episode_fn=episode, train_seeds=[1000])
    with pytest.raises(InvalidParameterError, match="episode_fn"):
        make_policy("pso", mode="offline", train_seeds=[1000], eval_seeds=[1])
    with pytest.raises(InvalidParameterError, match="offline"):
        make_policy("pso", train_seeds=[1000])
    with pytest.raises(InvalidParameterError, match="offline, online"):
        make_policy("pso", mode="batch")


def test_normalised_weights_with_a_zero_component_stay_valid():
    # 1 - a/s - b/s rounds to -2.8e-17 here; Weights.normalised must still give a valid gamma = 0.
    w = Weights.normalised(0.81080873832438, 0.18919126167561998, 0.0)
    assert w.gamma == 0.0 and sum(w.as_tuple()) == pytest.approx(1.0)


# ------------------------------------------------------------ fuzzy distance input readings
class _Echo:
    """A controller that hands back the distance it was given (to see the input)."""

    name = "echo"

    def __init__(self):
        self.seen = []

    def infer(self, heading_rad, distance_m):
        self.seen.append(distance_m)
        return (1.0, 1.0, 1.0)


def _reading(name, state, snapshot, **kw):
    from homenav.local.policies.fuzzy import FuzzyPolicy

    echo = _Echo()
    d = DWA()
    ctx = policy_context(d.evaluate(d.context(state, HOME.goal_xy_m, HOME.grid, snapshot)))
    FuzzyPolicy(controller=echo, distance_input=name, **kw).weights(ctx)
    return echo.seen[0], ctx


def test_fuzzy_distance_any_is_the_clearance_and_the_default_unchanged():
    for st_ in STATES:
        d, ctx = _reading("any", st_, TWO)
        assert d == pytest.approx(min(ctx.clearance_m, 3.0))
        # the default policy is the paper's controller on that input, as before
        paper = make_policy("fuzzy")
        from homenav.local.fuzzy import paper_controller

        assert paper.weights(ctx) == Weights.normalised(*paper_controller().infer(ctx.heading_error_rad,
                                                                                  ctx.clearance_m))


def test_fuzzy_distance_movers_only_and_none_perceived():
    from homenav.maps.distance import disc_clearance_m

    for st_ in STATES:
        d, _ = _reading("movers", st_, TWO)
        exp = disc_clearance_m(st_.xy, TWO.positions_xy_m, TWO.radii_m) - 0.15
        assert d == pytest.approx(min(max(exp, 0.0), 3.0))
    d, _ = _reading("movers", STATES[0], ObstacleSnapshot())
    assert d == 3.0  # no mover perceived: far


def test_fuzzy_distance_ahead_uses_the_sector_around_the_heading():
    from homenav.maps.distance import sector_clearance_reference

    for st_ in STATES:
        d, ctx = _reading("ahead", st_, ObstacleSnapshot())
        ref = sector_clearance_reference(HOME.grid, st_.xy, st_.theta_rad, math.radians(45), 3.15) - 0.15
        assert d == pytest.approx(min(max(ref, 0.0), 3.0), abs=1e-9)
        assert d >= min(ctx.clearance_m, 3.0) - 1e-12  # ahead is never nearer than anything at all
    # a mover right ahead counts, one behind does not (the open aisle of row 30, y = 1.9 m)
    st_ = RobotState(2.0, 1.9, 0.0, 0.5, 0.0)
    front = ObstacleSnapshot(np.array([[2.8, 1.9]]), np.zeros((1, 2)), np.array([0.2]))
    back = ObstacleSnapshot(np.array([[1.2, 1.9]]), np.zeros((1, 2)), np.array([0.2]))
    d_front, _ = _reading("ahead", st_, front)
    d_back, _ = _reading("ahead", st_, back)
    d_none, _ = _reading("ahead", st_, ObstacleSnapshot())
    assert d_front == pytest.approx(0.8 - 0.2 - 0.15)
    assert d_back == d_none > d_front
    # a narrower sector sees less
    d_narrow, _ = _reading("ahead", RobotState(1.0, 1.0, 0.8, 0.4, 0.0), ObstacleSnapshot(),
                           ahead_half_angle_deg=10)
    d_wide, _ = _reading("ahead", RobotState(1.0, 1.0, 0.8, 0.4, 0.0), ObstacleSnapshot())
    assert d_narrow >= d_wide


def test_fuzzy_distance_input_bad_names_and_missing_context():
    with pytest.raises(InvalidParameterError, match="valid fuzzy distance input names: ahead, any, movers"):
        make_policy("fuzzy", distance_input="walls")
    with pytest.raises(InvalidParameterError, match="ahead_half_angle_deg"):
        make_policy("fuzzy", distance_input="ahead", ahead_half_angle_deg=120)
    # a context built by hand without the robot's radius (policy_context always has it)
    bare = dataclasses.replace(_ctx(STATES[0]), robot_radius_m=math.nan)
    with pytest.raises(InvalidParameterError, match="robot_radius_m"):
        make_policy("fuzzy", distance_input="movers").weights(bare)
