"""DWA: window, rollouts (numba vs reference), admissibility, normalisation, behaviour, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst

from homenav.errors import InvalidParameterError
from homenav.local.context import MoverPrediction
from homenav.local.critics.velocity import reachable_speed_mps
from homenav.local.dwa import DWA, DWAConfig, best_index, score_matrix, scores
from homenav.local.pipelines import PIPELINES
from homenav.local.policies.base import policy_context
from homenav.local.robot import RobotConfig, RobotState, step
from homenav.local.types import ObstacleSnapshot, Weights
from homenav.maps import load_builtin
from homenav.maps.distance import static_clearance_m
from homenav.maps.grid import GridMap

HOME = load_builtin("home")
FREE = GridMap(np.zeros((50, 50), dtype=bool), 0.2)  # 10 m x 10 m, walls only at the edge
W = Weights.normalised(0.05, 0.2, 0.1)
TWO = ObstacleSnapshot(np.array([[3.0, 3.0], [5.0, 6.0]]), np.array([[0.5, 0.0], [0.0, -0.7]]),
                       np.array([0.2, 0.2]))
FROZEN = MoverPrediction("frozen")


def spec(**config) -> DWA:
    """SPEC section 4's DWA (the ``spec`` pipeline) with DWAConfig fields ``config``."""
    return DWA(DWAConfig(**config), pipeline="spec")


def pipe(name: str, changes: dict | None = None, **config) -> DWA:
    """The built-in pipeline ``name`` with ``changes`` (as a scenario's dwa mapping has them)."""
    p = PIPELINES[name] if not changes else PIPELINES[name].overridden(changes)
    return DWA(DWAConfig(**config), pipeline=p)


def ev_of(d: DWA, st, wp, grid, obstacles=None, reference=False, **fields):
    """``d``'s evaluation of one step."""
    return d.evaluate(d.context(st, wp, grid, obstacles, **fields), reference=reference)


def raw(ev, name):
    return ev.term(name)


def norm(ev, name):
    return ev.term(name, normalised=True)


def test_window_respects_acceleration_limits():
    rb = RobotConfig()
    d = DWA(DWAConfig(), robot=rb, pipeline="spec")
    st = RobotState(1.0, 1.0, 0.0, 0.4, 0.1)
    v, w = d.samples(st)
    assert len(v) == 11 * 21
    assert v.min() == pytest.approx(0.4 - rb.accel_max_mps2 * rb.dt_s)
    assert v.max() == pytest.approx(0.4 + rb.accel_max_mps2 * rb.dt_s)
    assert np.all(np.abs(w - 0.1) <= rb.angular_accel_max_radps2 * rb.dt_s + 1e-12)
    # At rest: no reversing (v_min 0); near the speed limit: capped.
    v0, _ = d.samples(RobotState(1, 1, 0, 0.0, 0.0))
    assert v0.min() == 0.0 and v0.max() == pytest.approx(0.08)
    v1, w1 = d.samples(RobotState(1, 1, 0, 0.78, rb.omega_max_radps))
    assert v1.max() == pytest.approx(rb.v_max_mps) and w1.max() == pytest.approx(rb.omega_max_radps)


@pytest.mark.parametrize("prediction", [MoverPrediction(), FROZEN])
def test_numba_kernel_matches_python_reference(prediction):
    d = spec(v_samples=4, omega_samples=5, keep_trajectories=True)
    for st in (RobotState(1.0, 1.0, 0.5, 0.4, 0.1), RobotState(3.4, 2.6, -2.0, 0.8, -0.3),
               RobotState(2.9, 3.2, 1.0, 0.2, 0.0)):
        a = ev_of(d, st, HOME.goal_xy_m, HOME.grid, TWO, prediction=prediction)
        b = ev_of(d, st, HOME.goal_xy_m, HOME.grid, TWO, reference=True, prediction=prediction)
        np.testing.assert_allclose(a.end_poses, b.end_poses, atol=1e-9)
        np.testing.assert_allclose(a.trajectories, b.trajectories, atol=1e-9)
        # Clearances agree exactly while positive; a collision is <= 0 in both.
        assert np.array_equal(a.min_clearance_m > 0, b.min_clearance_m > 0)
        pos = a.min_clearance_m > 0
        np.testing.assert_allclose(a.min_clearance_m[pos], b.min_clearance_m[pos], atol=1e-9)
        assert np.array_equal(a.admissible, b.admissible)


def test_rollout_is_exact_arc_and_clearance_is_its_minimum():
    d = spec(v_samples=3, omega_samples=3, keep_trajectories=True)
    st = RobotState(2.0, 2.0, 0.3, 0.5, 0.2)
    ev = ev_of(d, st, (8.0, 8.0), FREE)
    for k in range(len(ev)):
        s = st
        for i in range(d.n_steps):
            s = step(s, ev.v_mps[k], ev.omega_radps[k], d.dt_s)
            np.testing.assert_allclose(ev.trajectories[k, i], (s.x_m, s.y_m, s.theta_rad), atol=1e-9)
        cl = min(static_clearance_m(FREE, p[:2]) for p in ev.trajectories[k]) - d.robot.radius_m
        assert ev.min_clearance_m[k] == pytest.approx(min(cl, 3.0), abs=1e-9)
    assert ev.horizon_s == pytest.approx(2.0)


# every sample admissible / some samples inadmissible (the normalisation must skip those)
ALL_ADMISSIBLE = RobotState(1.0, 1.0, 0.5, 0.4, 0.1)
MIXED = RobotState(1.6, 6.69, 0.25, 0.38, -0.06)


@pytest.mark.parametrize("st, mixed", [(ALL_ADMISSIBLE, False), (MIXED, True)])
def test_terms_and_sum_normalisation(st, mixed):
    d = spec()
    ev = ev_of(d, st, HOME.goal_xy_m, HOME.grid, TWO)
    adm = ev.admissible
    assert adm.any() and (not adm.all()) == mixed
    for name in ("heading", "clearance", "velocity"):
        r, n = raw(ev, name), norm(ev, name)
        assert np.all((r >= 0) & (r <= 1))
        assert n[adm].sum() == pytest.approx(1.0)
        assert np.all(n[~adm] == 0)
        np.testing.assert_allclose(n[adm], r[adm] / r[adm].sum())
    np.testing.assert_array_equal(ev.terms_norm, np.stack([norm(ev, c) for c in ("heading", "clearance",
                                                                                "velocity")], axis=1))
    np.testing.assert_allclose(raw(ev, "velocity"), ev.v_mps / 0.8)
    np.testing.assert_allclose(raw(ev, "clearance"), np.clip(ev.min_clearance_m, 0, 3) / 3)
    # head from the rollout end's heading error to the bearing toward the waypoint
    k = 7
    x, y, th = ev.end_poses[k]
    err = abs(math.remainder(th - math.atan2(HOME.goal_xy_m[1] - y, HOME.goal_xy_m[0] - x), 2 * math.pi))
    assert raw(ev, "heading")[k] == pytest.approx(1 - err / math.pi)
    bearing = np.arctan2(HOME.goal_xy_m[1] - ev.end_poses[:, 1], HOME.goal_xy_m[0] - ev.end_poses[:, 0])
    err_all = np.abs(np.remainder(ev.end_poses[:, 2] - bearing + np.pi, 2 * np.pi) - np.pi)
    np.testing.assert_allclose(raw(ev, "heading"), 1 - err_all / np.pi, atol=1e-12)
    g = scores(ev, W)
    assert np.all(np.isneginf(g[~adm]))
    np.testing.assert_allclose(score_matrix(ev, np.array([W.as_tuple()]))[0], g)


@pytest.mark.parametrize("st", [ALL_ADMISSIBLE, MIXED])
def test_minmax_normalisation(st):
    d = spec(normalisation="minmax")
    ev = ev_of(d, st, HOME.goal_xy_m, HOME.grid, TWO)
    adm = ev.admissible
    for name in ("heading", "clearance", "velocity"):
        r, n = raw(ev, name), norm(ev, name)
        lo, hi = r[adm].min(), r[adm].max()
        assert hi > lo  # a constant term would normalise to 0 and test nothing here
        np.testing.assert_allclose(n[adm], (r[adm] - lo) / (hi - lo), atol=1e-12)
        assert np.all(n[~adm] == 0)


def test_braking_admissibility():
    d = spec()
    ev = ev_of(d, MIXED, HOME.goal_xy_m, HOME.grid, TWO)
    brake = np.sqrt(2 * np.maximum(ev.min_clearance_m, 0) * d.robot.accel_max_mps2)
    want = (ev.min_clearance_m > 0) & (ev.v_mps <= brake + 1e-12)
    assert np.array_equal(ev.admissible, want)
    assert want.any() and not want.all()  # both kinds of sample: the test can tell the rules apart
    # each constraint's verdict is kept, and the admissible samples are what no constraint vetoed
    assert set(ev.vetoes) == {"collision", "braking"}
    np.testing.assert_array_equal(ev.vetoes["collision"], ev.min_clearance_m > 0)
    np.testing.assert_array_equal(ev.admissible, ev.vetoes["collision"] & ev.vetoes["braking"])


def test_free_space_accelerates_toward_goal():
    d = spec()
    st = RobotState(2.0, 5.0, 0.0, 0.0, 0.0)
    for _ in range(10):
        c = d.step(st, (8.0, 5.0), FREE, None, W)
        assert not c.fallback
        assert c.v_mps >= st.v_mps - 1e-12
        st = step(st, c.v_mps, c.omega_radps, d.robot.dt_s)
    assert st.v_mps == pytest.approx(0.8)
    assert abs(st.y_m - 5.0) < 0.05 and st.x_m > 2.3


def test_facing_a_wall_never_collides():
    occ = np.zeros((40, 40), dtype=bool)
    occ[:, 25] = True  # wall at x in [5.0, 5.2)
    grid = GridMap(occ, 0.2)
    d = spec()
    st = RobotState(3.0, 4.0, 0.0, 0.8, 0.0)
    for _ in range(80):
        c = d.step(st, (7.0, 4.0), grid, None, W)  # goal behind the wall
        st = step(st, c.v_mps, c.omega_radps, d.robot.dt_s)
        assert static_clearance_m(grid, st.xy) > d.robot.radius_m
    assert st.x_m < 5.0


def test_crossing_obstacle_slows_or_steers():
    d = spec()
    st = RobotState(2.0, 5.0, 0.0, 0.6, 0.0)
    free = d.step(st, (8.0, 5.0), FREE, None, W)
    crossing = ObstacleSnapshot(np.array([[3.5, 3.4]]), np.array([[0.0, 0.8]]), np.array([0.2]))
    c = d.step(st, (8.0, 5.0), FREE, crossing, W)
    assert c.v_mps < free.v_mps - 1e-9 or abs(c.omega_radps - free.omega_radps) > 1e-9
    # the constant-velocity prediction is what sees the crossing: frozen, it stays off the path
    ev_cv = ev_of(d, st, (8.0, 5.0), FREE, crossing)
    ev_fr = ev_of(d, st, (8.0, 5.0), FREE, crossing, prediction=FROZEN)
    straight = int(np.argmin(np.abs(ev_cv.omega_radps) + np.abs(ev_cv.v_mps - 0.6)))
    assert ev_cv.min_clearance_m[straight] <= 0 < ev_fr.min_clearance_m[straight]


def test_fallback_when_boxed_in():
    occ = np.ones((9, 9), dtype=bool)
    occ[4, 4] = False  # one free 0.2 m cell: a 0.15 m robot touches its walls
    grid = GridMap(occ, 0.2)
    d = spec()
    st = RobotState(0.9, 0.9, 0.0, 0.0, 0.0)
    ev = ev_of(d, st, (0.9, 1.5), grid)
    assert not ev.admissible.any()
    assert best_index(ev, W) == -1
    c = d.choose(ev, W)
    assert c.fallback and c.v_mps == 0.0
    lo, hi = ev.window[2], ev.window[3]
    assert c.omega_radps == pytest.approx(hi) and lo <= c.omega_radps <= hi  # turn left toward +y
    # moving fast: brakes at the acceleration limit instead of an impossible instant stop
    c2 = d.choose(ev_of(d, RobotState(0.9, 0.9, 0.0, 0.5, 0.0), (0.9, 0.5), grid), W)
    assert c2.fallback and c2.v_mps == pytest.approx(0.42) and c2.omega_radps < 0
    mc = pipe("spec", {"selectors": ["best", "max-clearance"]})
    ev3 = ev_of(mc, st, (0.9, 1.5), grid)
    c3 = mc.choose(ev3, W)
    k = int(np.argmax(ev3.min_clearance_m))
    assert c3.fallback and (c3.v_mps, c3.omega_radps) == (ev3.v_mps[k], ev3.omega_radps[k])
    assert (c3.v_mps, c3.omega_radps) != (c.v_mps, c.omega_radps)  # here it is not the stop command


def test_policy_context_fields():
    d = spec()
    st = RobotState(0.5, 0.5, math.pi / 2, 0.0, 0.0)
    ev = ev_of(d, st, (1.5, 0.5), HOME.grid, TWO)
    ctx = policy_context(ev)
    assert ctx.heading_error_rad == pytest.approx(math.pi / 2)
    assert ctx.clearance_m == pytest.approx(static_clearance_m(HOME.grid, (0.5, 0.5)) - 0.15)
    assert 0 <= ctx.density <= 1 and ctx.evaluation is ev


@pytest.mark.parametrize(
    "kwargs",
    [dict(v_samples=0), dict(omega_samples=-1), dict(v_samples=2.5), dict(v_samples=True),
     dict(horizon_s=0.0), dict(horizon_s=float("nan")), dict(sensing_range_m=-1.0),
     dict(rollout_dt_s=0.0), dict(normalisation="max"), dict(keep_trajectories=1)],
)
def test_bad_config_refused(kwargs):
    with pytest.raises(InvalidParameterError):
        DWAConfig(**kwargs)


@pytest.mark.parametrize(
    "kwargs",
    [dict(v_max_mps=0.0), dict(v_max_mps=float("nan")), dict(omega_max_radps=-1.0), dict(accel_max_mps2=0.0),
     dict(angular_accel_max_radps2=float("nan")), dict(dt_s=0.0), dict(dt_s=-0.1), dict(radius_m=-0.1),
     dict(v_min_mps=1.0)],
)
def test_bad_robot_limits_refused(kwargs):
    with pytest.raises(InvalidParameterError):
        RobotConfig(**kwargs)


def test_bad_state_and_inputs_refused():
    d = spec()
    with pytest.raises(InvalidParameterError):
        RobotState(float("nan"), 0.0, 0.0)
    with pytest.raises(InvalidParameterError, match="empty dynamic window"):
        ev_of(d, RobotState(1, 1, 0, 2.0, 0.0), (2, 2), FREE)  # far above v_max: no window
    # omega beyond omega_max + one step of angular acceleration
    with pytest.raises(InvalidParameterError, match=r"empty dynamic window: robot state v=0.3 m/s, omega"):
        d.window(RobotState(1, 1, 0, 0.3, 0.6))
    assert d.window(RobotState(1, 1, 0, 0.8 + 1e-12, 0.0))[1] == pytest.approx(0.8)  # rounding: kept
    with pytest.raises(InvalidParameterError):
        ev_of(d, RobotState(1, 1, 0), (float("nan"), 2), FREE)
    with pytest.raises(InvalidParameterError):
        ev_of(d, RobotState(1, 1, 0), (2, 2), FREE,
              ObstacleSnapshot(np.array([[np.nan, 0.0]]), np.zeros((1, 2)), np.array([0.2])))
    with pytest.raises(InvalidParameterError):
        ev_of(d, RobotState(1, 1, 0), (2, 2), FREE,
              ObstacleSnapshot(np.zeros((2, 2)), np.zeros((1, 2)), np.array([0.2])))
    with pytest.raises(InvalidParameterError, match="robot"):  # a context for another robot
        d.evaluate(DWA(robot=RobotConfig(radius_m=0.3)).context(RobotState(1, 1, 0), (2, 2), FREE))
    with pytest.raises(InvalidParameterError, match="StepContext"):
        d.evaluate(RobotState(1, 1, 0))
    ev = ev_of(d, RobotState(1, 1, 0), (2, 2), FREE)
    with pytest.raises(InvalidParameterError):
        d.choose(ev, (0.2, 0.3, 0.5))
    with pytest.raises(InvalidParameterError):
        Weights(0.5, 0.6, -0.1)
    with pytest.raises(InvalidParameterError):
        Weights(0.5, 0.3, 0.3)


@settings(max_examples=60, deadline=None)
@given(hst.floats(0.3, 7.7), hst.floats(0.3, 7.7), hst.floats(-3.1, 3.1), hst.floats(0, 0.8),
       hst.floats(-0.5, 0.5),
       hst.floats(0, 1), hst.floats(0, 1), hst.floats(0.01, 1))
def test_choice_is_best_admissible_inside_window(x, y, th, v, w, a, b, c):
    d = spec(v_samples=5, omega_samples=7)
    st_ = RobotState(x, y, th, v, w)
    ev = ev_of(d, st_, HOME.goal_xy_m, HOME.grid, TWO)
    wts = Weights.normalised(a, b, c)
    cmd = d.choose(ev, wts)
    v_lo, v_hi, w_lo, w_hi = ev.window
    assert v_lo - 1e-12 <= cmd.v_mps <= v_hi + 1e-12 and w_lo - 1e-12 <= cmd.omega_radps <= w_hi + 1e-12
    assert cmd.fallback == (not ev.admissible.any())
    if not cmd.fallback:
        g = scores(ev, wts)
        k = int(np.flatnonzero((ev.v_mps == cmd.v_mps) & (ev.omega_radps == cmd.omega_radps))[0])
        assert ev.admissible[k] and g[k] == g.max()


# ------------------------------------------------- the study's readings (docs/dwa_study.md)
def test_spec_pipeline_is_section_4_literally_and_paper_is_the_study_choice():
    sp = PIPELINES["spec"]
    assert sp.generator.name == "constant" and sp.generator.kwargs == {}
    assert [(c.name, c.scale, dict(c.params)) for c in sp.critics] == [
        ("collision", None, {}), ("braking", None, {"rule": "min-clearance"}), ("heading", "alpha", {}),
        ("clearance", "beta", {}), ("velocity", "gamma", {"saturation": "none"})]
    assert [s_.name for s_ in sp.selectors] == ["best", "stop"]
    pp = PIPELINES["paper"]
    assert pp.generator.kwargs == {"arrival_radius_m": 0.3}
    assert dict(pp.critic("clearance").params) == {"cap_m": 0.1}
    assert dict(pp.critic("velocity").params) == {"saturation": "reachable"}
    assert [s_.name for s_ in pp.selectors] == ["best", "stall-recovery", "escape", "stop"]
    c = DWAConfig()
    assert (c.horizon_s, c.v_samples, c.omega_samples, c.normalisation) == (2.0, 11, 21, "sum")


def test_default_terms_saturate_dist_at_the_cap_and_vel_at_the_reachable_speed():
    d = DWA()  # the paper pipeline
    st = RobotState(1.0, 1.0, 0.5, 0.4, 0.1)
    ev = ev_of(d, st, HOME.goal_xy_m, HOME.grid, TWO)
    np.testing.assert_allclose(raw(ev, "clearance"), np.clip(ev.min_clearance_m, 0, 0.1) / 0.1)
    vr = reachable_speed_mps(st, *HOME.goal_xy_m, d.robot.omega_max_radps)
    np.testing.assert_allclose(raw(ev, "velocity"), np.minimum(ev.v_mps, vr) / 0.8)
    # a waypoint close by and off to the side caps the reward for speed below the window's top
    ev2 = ev_of(d, RobotState(2.0, 2.0, 0.0, 0.5, 0.0), (2.3, 2.3), FREE)
    assert raw(ev2, "velocity").max() < ev2.v_mps.max() / 0.8


@settings(max_examples=60, deadline=None)
@given(hst.floats(0.05, 1.5), hst.floats(0.05, 3.0), hst.floats(-3.1, 3.1))
def test_reachable_speed_arc_passes_through_the_waypoint(e, dist, theta):
    """Oracle: driving at the reachable speed with omega_max (turning toward the waypoint) on exact
    arcs, the robot passes within 1 mm of the waypoint (for e < pi/2; behind it, the arc is d/2)."""
    wmax = math.radians(30.0)
    side = 1.0 if theta >= 0 else -1.0
    st = RobotState(0.0, 0.0, theta)
    wx, wy = dist * math.cos(theta + side * e), dist * math.sin(theta + side * e)
    v = reachable_speed_mps(st, wx, wy, wmax)
    if e >= math.pi / 2:
        assert v == pytest.approx(wmax * dist / 2)
        return
    # the arc of radius v / wmax tangent to the heading: its centre is R from both robot and waypoint
    r = v / wmax
    cx, cy = -side * r * math.sin(theta), side * r * math.cos(theta)
    assert math.hypot(wx - cx, wy - cy) == pytest.approx(r, abs=1e-9)
    s, best = st, math.inf
    for _ in range(int(2 * math.pi / wmax / 0.01) + 1):
        s = step(s, v, side * wmax, 0.01)
        best = min(best, math.hypot(s.x_m - wx, s.y_m - wy))
    assert best < max(1e-3, v * 0.01)


def test_stall_recovery_moves_a_robot_that_would_stand_still():
    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 12] = True  # a wall ahead: x in [2.4, 2.6)
    g = GridMap(occ, 0.2)
    st = RobotState(2.4 - 0.15 - 0.09, 2.0, 0.0)  # standing, facing the wall 0.09 m away
    w = Weights(0.3, 0.7, 0.0)
    cap = {"critics": {"clearance": {"cap_m": 0.1}}}
    sp = pipe("spec", cap)
    ev0 = ev_of(sp, st, (3.5, 2.0), g)
    c0 = sp.choose(ev0, w)
    assert c0.v_mps == 0.0 and not c0.recovery  # the precondition: SPEC's DWA stands still
    rec = pipe("spec", {**cap, "selectors": ["best", "stall-recovery", "stop"]})
    ev = ev_of(rec, st, (3.5, 2.0), g)
    c = rec.choose(ev, w)
    assert c.recovery and not c.fallback and c.v_mps >= 0.02
    fwd = ev.admissible & (ev.v_mps >= 0.02)
    g_all = np.where(fwd, scores(ev, w), -np.inf)
    k = int(np.argmax(g_all))
    assert (c.v_mps, c.omega_radps) == (ev.v_mps[k], ev.omega_radps[k])
    # a moving robot is never "stalled"
    ev_m = ev_of(rec, RobotState(1.0, 2.0, 0.0, 0.3, 0.0), (3.5, 2.0), g)
    assert not rec.choose(ev_m, w).recovery


# ------------------------------------------------- moving obstacles (docs/dwa_study.md, "Moving obstacles")
@pytest.mark.parametrize("prediction", [MoverPrediction(), FROZEN])
def test_kernel_matches_reference_on_static_dynamic_minima_and_collision_time(prediction):
    d = spec(v_samples=4, omega_samples=5, keep_trajectories=True)
    for st in (RobotState(1.0, 1.0, 0.5, 0.4, 0.1), RobotState(2.7, 2.6, -2.0, 0.8, -0.3),
               RobotState(2.9, 3.2, 1.0, 0.2, 0.0), RobotState(4.6, 6.0, 0.0, 0.5, 0.0)):
        a = ev_of(d, st, HOME.goal_xy_m, HOME.grid, TWO, prediction=prediction).rollouts
        b = ev_of(d, st, HOME.goal_xy_m, HOME.grid, TWO, reference=True, prediction=prediction).rollouts
        np.testing.assert_allclose(a.min_static_clearance_m, b.min_static_clearance_m, atol=1e-9)
        np.testing.assert_allclose(a.min_dynamic_clearance_m, b.min_dynamic_clearance_m, atol=1e-9)
        np.testing.assert_array_equal(a.collision_time_s, b.collision_time_s)
        np.testing.assert_allclose(np.minimum(a.min_static_clearance_m, a.min_dynamic_clearance_m),
                                   a.min_clearance_m, atol=1e-9)  # the clearance is the joint minimum
        hit = np.isfinite(a.collision_time_s)
        assert np.array_equal(hit, a.min_clearance_m <= 0)


def test_collision_time_is_the_first_colliding_check():
    d = spec(v_samples=1, omega_samples=1)
    # The one sample from rest is v = 0.04 m/s (the window's middle), straight, away from a disc
    # 1.275 m behind that comes at 0.54 m/s: surfaces touch at t = (1.275 - 0.35) / 0.5 = 1.85 s.
    st = RobotState(2.0, 5.0, math.pi)
    snap = ObstacleSnapshot(np.array([[3.275, 5.0]]), np.array([[-0.54, 0.0]]), np.array([0.2]))
    ev = ev_of(d, st, (0.5, 5.0), FREE, snap)
    assert ev.v_mps[0] == pytest.approx(0.04)
    assert ev.collision_time_s[0] == pytest.approx(1.9)  # the first check after contact
    frozen = ev_of(d, st, (0.5, 5.0), FREE, snap, prediction=FROZEN)
    assert np.isinf(frozen.collision_time_s[0])  # held where it is, the disc is never reached
    # the least gap is at the first check, 0.1 s into driving away at 0.04 m/s
    assert frozen.rollouts.min_dynamic_clearance_m[0] == pytest.approx(1.275 + 0.004 - 0.35)


def test_escape_fallback_drives_out_of_a_lane_instead_of_stopping_in_it():
    """A disc comes along the robot's lane faster than the robot can leave it: every sample is
    predicted to collide. 'stop' brakes where it will be hit; 'escape' takes the latest collision."""
    st = RobotState(5.0, 5.0, math.pi / 2)  # standing in the lane y = 5, facing out of it
    snap = ObstacleSnapshot(np.array([[6.5, 5.0]]), np.array([[-1.0, 0.0]]), np.array([0.2]))
    stop = pipe("paper", {"selectors": ["best", "stall-recovery", "stop"]})
    ev = ev_of(stop, st, (5.0, 8.0), FREE, snap)
    assert not ev.admissible.any() and np.isfinite(ev.collision_time_s).all()
    c_stop = stop.choose(ev, W)
    esc = DWA()  # the paper pipeline escapes
    ev_e = ev_of(esc, st, (5.0, 8.0), FREE, snap)
    c = esc.choose(ev_e, W)
    assert c.fallback
    k = int(np.flatnonzero((ev_e.v_mps == c.v_mps) & (ev_e.omega_radps == c.omega_radps))[0])
    assert ev_e.collision_time_s[k] == ev_e.collision_time_s.max()
    assert c.v_mps > c_stop.v_mps
    # closed loop against the real (non-reacting) disc: escaping survives, stopping is hit
    def run(d):
        s, p = st, np.array([6.5, 5.0])
        for _ in range(30):
            o = ObstacleSnapshot(p[None].copy(), np.array([[-1.0, 0.0]]), np.array([0.2]))
            cmd = d.step(s, (5.0, 8.0), FREE, o, W)
            s = step(s, cmd.v_mps, cmd.omega_radps, 0.1)
            p = p + np.array([-0.1, 0.0])
            if math.hypot(s.x_m - p[0], s.y_m - p[1]) < 0.35:
                return False
        return True
    assert run(esc) and not run(stop)


def test_escape_never_picks_a_rollout_into_a_wall():
    """Escaping a disc must not mean driving into the static map: with a wall right ahead, every
    sample also predicted to hit a disc, 'escape' takes only wall-free rollouts, and with none
    it brakes and turns as 'stop' does."""
    occ = np.zeros((50, 50), dtype=bool)
    occ[:, 29:] = True  # a wall from x = 5.8 m on
    grid = GridMap(occ, 0.2)
    st = RobotState(5.3, 5.0, 0.0, 0.3)  # facing the wall, 0.35 m from its surface
    snap = ObstacleSnapshot(np.array([[5.3, 3.6]]), np.array([[0.0, 1.0]]), np.array([0.2]))
    esc = DWA()
    stop = pipe("paper", {"selectors": ["best", "stall-recovery", "stop"]})
    ev = ev_of(esc, st, (5.3, 8.0), grid, snap)
    assert not ev.admissible.any()
    c = esc.choose(ev, W)
    k = int(np.flatnonzero((ev.v_mps == c.v_mps) & (ev.omega_radps == c.omega_radps))[0])
    wall_free = ev.rollouts.min_static_clearance_m > 0
    assert wall_free.any() and not wall_free.all()  # the case the rule is for
    assert wall_free[k]
    assert ev.collision_time_s[k] == ev.collision_time_s[wall_free].max()
    # boxed in against walls on every rollout: the same command as 'stop'
    boxed = ev_of(esc, RobotState(5.7, 5.0, 0.0, 0.8), (5.3, 8.0), grid, snap)
    assert not (boxed.rollouts.min_static_clearance_m > 0).any()
    assert esc.choose(boxed, W) == stop.choose(boxed, W)
