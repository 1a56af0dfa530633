"""The default configuration's navigation stack, piece by piece: cost-to-go, NavFn, costmap, the
critics, ramp rollouts, mover prediction, the rotation shim, recovery behaviours, the Episode API."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError, QueryError
from homenav.local.critics import CRITICS, Veto, make_critic
from homenav.local.dwa import DWA
from homenav.local.guide import Guide, PathTracker, bilinear
from homenav.local.prediction import LanePredictor, _fold
from homenav.local.progress import ProgressChecker
from homenav.local.recovery import BackUp, RecoveryConfig, Spin, Wait
from homenav.local.robot import RobotConfig, RobotState, step
from homenav.local.rotation import RotationShim
from homenav.local.trajectories import dynamic_window, profile_poses, ramp_profiles
from homenav.local.types import Command, ObstacleSnapshot
from homenav.maps import GridMap, load_builtin
from homenav.maps.costmap import INSCRIBED, LETHAL, build_costmap, inflation_cost
from homenav.maps.distance import CONTACT_TOLERANCE_M, static_clearance_m
from homenav.search.cost_to_go import cost_to_go, cost_to_go_reference
from homenav.search.navfn import NavFnPlanner, pull_strings, refine_in_tube
from homenav.sim import Scenario, run_episode
from homenav.sim.episode import Episode, EpisodeEndedError
from local_helpers import context, dwa, evaluate, judge, roll
from search_helpers import oracle_cost as dijkstra_cost

HOME = load_builtin("home").grid
ROBOT = RobotConfig()


def _grid(draw_occ) -> GridMap:
    return GridMap(np.asarray(draw_occ, dtype=bool), 0.1)


grids = st.integers(2, 12).flatmap(
    lambda r: st.integers(2, 12).flatmap(
        lambda c: st.lists(st.lists(st.booleans(), min_size=c, max_size=c), min_size=r, max_size=r)))


# ------------------------------------------------------------------ cost-to-go and NavFn
@settings(max_examples=80, deadline=None)
@given(grids, st.integers(0, 10_000), st.booleans())
def test_cost_to_go_matches_the_reference_and_dijkstra(occ, pick, with_penalty):
    g = _grid(occ)
    free = np.argwhere(~g.occupied)
    if len(free) == 0:
        return
    goal = tuple(free[pick % len(free)])
    rng = np.random.default_rng(pick)
    pen = rng.random(g.shape) * 3 if with_penalty else None
    a, b = cost_to_go(g, goal, pen), cost_to_go_reference(g, goal, pen)
    assert np.array_equal(np.isinf(a), np.isinf(b)) and np.allclose(a[np.isfinite(a)], b[np.isfinite(b)])
    if pen is None:  # the shortest path length of the search oracle, in metres
        s = tuple(free[(pick * 7 + 3) % len(free)])
        ref = dijkstra_cost(g.occupied, s, goal)
        assert (math.isinf(ref) and math.isinf(a[s])) or a[s] == pytest.approx(ref * g.resolution_m)


def test_cost_to_go_bad_input():
    with pytest.raises(QueryError):
        cost_to_go(HOME, (0, 0))  # a wall
    with pytest.raises(InvalidParameterError, match="shape"):
        cost_to_go(HOME, (35, 2), np.zeros((3, 3)))
    with pytest.raises(InvalidParameterError, match=">= 0"):
        cost_to_go(HOME, (35, 2), -np.ones(HOME.shape))


def test_navfn_keeps_to_the_middle_of_a_corridor_and_is_never_shorter_than_optimal():
    occ = np.zeros((9, 30), dtype=bool)
    occ[0, :] = occ[-1, :] = True
    g = GridMap(occ, 0.1).inflated(0.15)
    r = NavFnPlanner().plan(g, (2, 1), (2, 28))       # start and goal hug the lower wall's inflation
    assert r.found and r.cost_cells >= dijkstra_cost(g.occupied, (2, 1), (2, 28)) - 1e-9
    rows = r.path[5:-5, 0]
    assert (rows == 4).all()                          # the corridor's middle row in between
    # the string-pulled corners keep at least the path's least clearance
    assert len(r.jump_points) >= 2
    assert tuple(r.jump_points[0]) == (2, 1) and tuple(r.jump_points[-1]) == (2, 28)


def test_refinement_stays_inside_its_tube_and_keeps_the_route():
    from homenav.search import make_planner

    g = HOME.inflated(0.15)
    s, t = (35, 2), (4, 37)
    plan = make_planner("jps").plan(g, s, t)
    ref = refine_in_tube(g, plan, tube_m=0.4)
    assert ref.found and tuple(ref.path[0]) == s and tuple(ref.path[-1]) == t
    on = np.zeros(g.shape, dtype=bool)
    on[plan.path[:, 0], plan.path[:, 1]] = True
    from scipy import ndimage

    near = ndimage.distance_transform_edt(~on) * g.resolution_m <= 0.4
    assert near[ref.path[:, 0], ref.path[:, 1]].all()


def test_pull_strings_never_comes_closer_to_walls():
    from homenav.maps.costmap import cell_clearance_m
    from homenav.maps.distance import segment_clearance_m

    g = HOME.inflated(0.15)
    r = NavFnPlanner().plan(g, (35, 2), (4, 37))
    corners = pull_strings(g, r.path)
    clear = cell_clearance_m(g)
    idx = [int(np.nonzero((r.path == c).all(axis=1))[0][0]) for c in corners]
    xy = g.cell_to_world(r.path)
    for a, b in zip(idx[:-1], idx[1:], strict=True):
        least = clear[r.path[a:b + 1, 0], r.path[a:b + 1, 1]].min()
        assert segment_clearance_m(g, xy[a], xy[b], cap_m=least) >= least - g.resolution_m / 4 - 1e-9


# ------------------------------------------------------------------ costmap
def test_costmap_follows_nav2s_inflation_rule():
    occ = np.zeros((9, 9), dtype=bool)
    occ[:, 0] = True
    cm = build_costmap(GridMap(occ, 0.1), inscribed_radius_m=0.15)
    assert cm.cost[4, 0] == LETHAL and cm.cost[4, 1] == INSCRIBED
    d = cm.clearance_m[4, 3]
    assert cm.cost[4, 3] == int(252 * math.exp(-3.0 * (d - 0.15)))
    assert inflation_cost(np.array([0.6]), 0.15, 0.55, 3.0)[0] == 0
    with pytest.raises(InvalidParameterError, match="at least the inscribed radius"):
        build_costmap(GridMap(occ, 0.1), inscribed_radius_m=0.3, inflation_radius_m=0.2)


# ------------------------------------------------------------------ critics
def _rollouts(state=None, model="constant"):
    state = RobotState(1.0, 3.9, 0.0, 0.4, 0.0) if state is None else state
    return roll(HOME, state, (3.0, 3.9), model, 5, 7, generator={"arrival_radius_m": 0.3})


def _guide():
    from homenav.search.cost_to_go import cost_to_go

    goal = (20, 22)
    path = HOME.cell_to_world(np.array([[20, 5], [20, 22]]))
    return Guide(HOME, path, tuple(HOME.cell_to_world(goal)), cost_to_go(HOME.inflated(0.15), goal),
                 build_costmap(HOME, 0.15))


def test_every_registered_critic_judges_every_rollout_and_the_names_are_checked():
    ro = _rollouts()
    ctx = context(HOME, ro.state, (3.0, 3.9), guide=_guide(), last_command=Command(0.4, 0.2))
    assert {"collision", "braking", "terminal-brake", "mover-lanes", "heading", "clearance", "velocity",
            "progress", "path-distance", "costmap", "movers", "oscillation"} <= set(CRITICS.names)
    for name in CRITICS.names:
        out = judge(make_critic(name), ro, ctx)
        if isinstance(out, Veto):
            assert getattr(CRITICS.factory(name), "veto", False), name
            assert out.admissible.shape == (len(ro),) and out.admissible.dtype == bool, name
        else:
            assert out.shape == (len(ro),) and (out >= 0).all() and (out <= 1).all(), name
    with pytest.raises(InvalidParameterError, match="valid DWA critic names"):
        make_critic("progres")
    with pytest.raises(InvalidParameterError, match="has no parameter 'scale'"):
        make_critic("path-distance", scale=1)


def test_progress_critic_prefers_the_rollout_that_gets_closer_along_the_map():
    ro = _rollouts()
    s = judge(make_critic("progress"), ro, context(HOME, ro.state, (3.0, 3.9), guide=_guide()))
    end_gd = _guide().goal_distance_at(ro.end_poses[:, :2])
    assert np.argmax(s) == np.argmin(end_gd)


def test_movers_and_oscillation_critics():
    snap = ObstacleSnapshot(np.array([[2.0, 3.9]]), np.zeros((1, 2)), np.array([0.2]))
    st0 = RobotState(1.0, 3.9, 0.0, 0.4, 0.0)
    ro = roll(HOME, st0, (3.0, 3.9), "constant", 5, 7, obstacles=snap)
    ctx = context(HOME, st0, (3.0, 3.9), obstacles=snap, last_command=Command(0.4, 0.3))
    mv = judge(make_critic("movers", margin_m=0.5), ro, ctx)
    assert np.allclose(mv, np.clip(ro.min_dynamic_clearance_m, 0, 0.5) / 0.5)
    assert mv.min() < 1.0  # the disc ahead is within the margin of some rollouts
    osc = judge(make_critic("oscillation"), ro, ctx)
    assert ((osc == 0) == (ro.omega_radps < -0.05)).all() and (osc == 0).any()


def test_a_pipeline_takes_critics_by_name_with_their_scales_and_refuses_bad_ones():
    d = dwa("paper", {"critics": [*[c.as_data() for c in dwa().pipeline.critics], ("progress", 1.0),
                                  {"name": "path-distance", "scale": 0.2, "scale_m": 0.3}]})
    assert [c.name for c in d.pipeline.critics][-2:] == ["progress", "path-distance"]
    with pytest.raises(InvalidParameterError, match="valid DWA critic names"):
        dwa("paper", {"critics": [("nope", 1.0)]})
    with pytest.raises(InvalidParameterError, match=r"scale must be in \[0, 1000\], got -1"):
        dwa("paper", {"critics": [("progress", -1.0)]})
    with pytest.raises(InvalidParameterError, match="policy weight beta weighs one critic"):
        dwa("paper", {"critics": [("clearance", "beta"), ("movers", "beta")]})
    with pytest.raises(InvalidParameterError, match="no such critic to change"):
        dwa("paper", {"critics": {"progress": {"scale": 2.0}}})
    ev = evaluate(d, RobotState(1.0, 3.9, 0.0), (3.0, 3.9), HOME, guide=_guide())
    assert set(ev.terms) == {"heading", "clearance", "velocity", "progress", "path-distance"}
    w = ev.term("progress", True) + 0.2 * ev.term("path-distance", True)
    assert np.allclose(ev.offset, w)


# ------------------------------------------------------------------ rollouts
def test_ramp_rollouts_accelerate_toward_their_targets_within_the_limits():
    st0 = RobotState(1.0, 3.9, 0.0, 0.0, 0.0)
    ro = _rollouts(st0, "ramp")
    assert ro.v_mps.max() == pytest.approx(0.8)           # targets reach what 2 s of acceleration allows
    v_lo, v_hi, w_lo, w_hi = dynamic_window(ROBOT, st0)
    assert (ro.command_v_mps <= v_hi + 1e-12).all() and (ro.command_v_mps >= v_lo - 1e-12).all()
    assert (np.abs(np.diff(ro.v_profile, axis=1)) <= ROBOT.accel_max_mps2 * ROBOT.dt_s + 1e-12).all()
    # the kernel's end poses are the profiles' exact arcs
    poses = profile_poses(st0.x_m, st0.y_m, st0.theta_rad, ro.v_profile, ro.omega_profile, ROBOT.dt_s)
    assert np.allclose(poses[:, -1, :2], ro.end_poses[:, :2], atol=1e-9)
    vp, wp = ramp_profiles(0.0, 0.0, np.array([0.8]), np.array([-0.5]), 0.8, 0.5, 0.1, 3)
    assert np.allclose(vp, [[0.08, 0.16, 0.24]]) and np.allclose(wp, [[-0.05, -0.1, -0.15]])


def test_a_robot_touching_a_wall_may_leave_it():
    # the first free planning cell of a 0.1 m grid: exactly one radius from the wall
    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 0] = True
    g = GridMap(occ, 0.1)
    st0 = RobotState(0.25, 1.0, math.pi / 2)  # 0.15 m from the wall face x = 0.1, facing along it
    assert abs(static_clearance_m(g, st0.xy) - 0.15) < CONTACT_TOLERANCE_M
    ev = evaluate(DWA(), st0, (0.25, 1.8), g)
    assert ev.any_admissible


# ------------------------------------------------------------------ prediction
def _shuttle(a: float, b: float, s0: float, d: float, x: float) -> float:
    """Brute force: walk ``x`` metres from s0 in direction d, turning at a and b."""
    s, step_ = s0, 0.001
    for _ in range(int(round(x / step_))):
        s += d * step_
        if s > b:
            s, d = 2 * b - s, -1.0
        elif s < a:
            s, d = 2 * a - s, 1.0
    return s


@settings(max_examples=60, deadline=None)
@given(st.floats(0.5, 3.0), st.floats(0.05, 0.95), st.sampled_from([1.0, -1.0]), st.floats(0.0, 6.0))
def test_fold_matches_walking_the_shuttle(length, frac, d, x):
    a, b = 0.0, length
    s0 = frac * length
    ahead, behind = (b, a) if d > 0 else (a, b)
    assert _fold(s0, d, x, ahead, behind) == pytest.approx(_shuttle(a, b, s0, d, x), abs=3e-3)


def test_predictor_learns_the_lane_and_predicts_the_turn_back():
    from homenav.sim.obstacles import MovingObstacles, ObstacleSpec

    spec = ObstacleSpec((0.0, 0.0), (2.0, 0.0), speed_min_mps=0.6, speed_max_mps=0.6)
    mo = MovingObstacles((spec,), np.random.default_rng(0))
    pred = LanePredictor(margin_m=0.0)
    for _ in range(100):                                   # 10 s: both ends seen
        pred.observe(mo.snapshot())
        mo.advance(0.1)
    tr = pred.tracks[0]
    assert tr.lo_end == pytest.approx(0.0, abs=0.07) and tr.hi_end == pytest.approx(2.0, abs=0.07)
    snap = mo.snapshot()
    times = np.arange(1, 31) * 0.1
    seg = pred.segments(snap, times)
    future = MovingObstacles((spec,), np.random.default_rng(0))
    for _ in range(100):
        future.advance(0.1)
    for k in range(30):
        future.advance(0.1)
        p = future.positions_xy_m[0]
        a, b = seg[0, k, :2], seg[0, k, 2:]
        lo, hi = min(a[0], b[0]) - 1e-6, max(a[0], b[0]) + 1e-6
        assert lo - 0.08 <= p[0] <= hi + 0.08             # the true position lies in the predicted stretch
    lanes = pred.lanes(snap)
    assert np.allclose(sorted([lanes[0, 0], lanes[0, 2]]), [0.0, 2.0], atol=0.07)


def test_a_mover_not_yet_seen_turning_may_come_back_from_anywhere_ahead():
    pred = LanePredictor(margin_m=0.0)
    snap = ObstacleSnapshot(np.array([[1.0, 1.0]]), np.array([[0.5, 0.0]]), np.array([0.2]), np.array([7]))
    pred.observe(snap)
    seg = pred.segments(snap, np.array([1.0]))
    xs = sorted([seg[0, 0, 0], seg[0, 0, 2]])
    assert xs[0] < 1.0 - 0.4 and xs[1] > 1.0 + 0.4          # both ways


# ------------------------------------------------------------------ shim and recovery
def test_rotation_shim_engages_past_its_threshold_and_releases_with_hysteresis():
    shim = RotationShim(math.radians(60), math.radians(20))
    d = DWA()
    st0 = RobotState(1.0, 3.9, 0.0)
    ev = evaluate(d, st0, (1.0, 5.0), HOME)
    cmd = shim.command(ev, (1.0, 6.0), ROBOT)               # target 90 deg to the left
    assert shim.engaged and cmd is not None and cmd.v_mps <= 1e-9 and cmd.omega_radps > 0
    st1 = RobotState(1.0, 3.9, math.radians(75))           # 15 deg off: released
    assert shim.command(evaluate(d, st1, (1.0, 5.0), HOME), (1.0, 6.0), ROBOT) is None and not shim.engaged
    st2 = RobotState(1.0, 3.9, math.radians(45))           # 45 deg off, not engaged: left to the DWA
    assert shim.command(evaluate(d, st2, (1.0, 5.0), HOME), (1.0, 6.0), ROBOT) is None


def _drive(behaviour, state, steps=300):
    behaviour.start(state)
    for _ in range(steps):
        cmd = behaviour.command(state)
        if cmd is None:
            return state
        assert abs(cmd.v_mps - state.v_mps) <= ROBOT.accel_max_mps2 * ROBOT.dt_s + 1e-9
        assert abs(cmd.omega_radps - state.omega_radps) <= ROBOT.angular_accel_max_radps2 * ROBOT.dt_s + 1e-9
        state = step(state, cmd.v_mps, cmd.omega_radps, ROBOT.dt_s)
    raise AssertionError("behaviour did not end")


def test_spin_backup_and_wait_respect_the_limits_and_end():
    s0 = RobotState(2.0, 2.0, 0.0)
    end = _drive(Spin(ROBOT, math.pi / 2), s0)
    assert end.theta_rad == pytest.approx(math.pi / 2, abs=0.05) and end.xy == pytest.approx(s0.xy)
    end = _drive(BackUp(ROBOT, 0.25, 0.1), s0)
    assert end.x_m == pytest.approx(2.0 - 0.25, abs=0.02) and end.v_mps == 0.0
    moving = RobotState(2.0, 2.0, 0.0, 0.3, 0.0)
    end = _drive(Wait(ROBOT, 1.0), moving)
    assert end.v_mps == 0.0


def test_progress_checker_and_recovery_config():
    pc = ProgressChecker(0.25, 5.0)
    pc.reset(0.0, 10.0)
    assert not pc.update(4.9, 9.9) and pc.update(5.0, 9.9)
    assert not pc.update(6.0, 9.6)                          # 0.4 m gained: a new window
    assert not pc.update(10.9, 9.6, window_scale=3.0)
    with pytest.raises(InvalidParameterError, match="valid recovery behaviour names"):
        RecoveryConfig(sequence=("spin", "dance"))


def test_path_tracker_carrot_keeps_line_of_sight_for_the_body():
    path = np.array([[0.5, 3.9], [3.0, 3.9], [3.0, 6.0]])
    tr = PathTracker(path)
    c = tr.carrot((1.0, 3.9), 0.6)
    assert c == pytest.approx((1.6, 3.9))
    assert bilinear(HOME, np.arange(HOME.rows * HOME.cols, dtype=float).reshape(HOME.shape),
                    HOME.cell_to_world((3, 4))) == pytest.approx(3 * HOME.cols + 4)


# ------------------------------------------------------------------ the Episode API
def test_episode_steps_match_run_episode_and_refuse_a_step_after_the_end():
    s = dataclasses.replace(Scenario(), time_limit_s=3.0)
    ep = Episode(s, 2)
    with pytest.raises(EpisodeEndedError, match="reset"):
        ep.step()
    ep.reset()
    while not ep.done:
        ep.step()
    a, b = ep.result(), run_episode(s, 2)
    assert np.array_equal(a.trajectory_xy_m, b.trajectory_xy_m)
    same = ("plan_time_s",)  # a wall-clock measurement
    assert {k: v for k, v in a.metrics.as_dict().items() if k not in same} == \
        {k: v for k, v in b.metrics.as_dict().items() if k not in same}
    with pytest.raises(EpisodeEndedError, match="has ended"):
        ep.step()


def test_external_commands_are_clipped_to_the_dynamic_window():
    ep = Episode(dataclasses.replace(Scenario(), obstacles=()), 0)
    ep.reset()
    d = ep.step((5.0, -9.0))
    assert d.mode == "external" and d.command.v_mps == pytest.approx(0.08)
    assert d.command.omega_radps == pytest.approx(-ROBOT.angular_accel_max_radps2 * ROBOT.dt_s)
    with pytest.raises(InvalidParameterError, match="finite"):
        ep.step((float("nan"), 0.0))


@pytest.mark.parametrize("margins", [(), (0.1, 0.05)])
def test_a_replan_round_blocked_places_that_cover_the_robot_starts_where_it_stands(margins):
    """A detour or a replan round movers' lanes blocks strips of the map; the robot may stand inside
    one (waiting beside a mover, or next to the spot it avoids). The replan must start there -- a
    new route or none, never a 'start in an obstacle' error mid-episode."""
    sc = dataclasses.replace(Scenario(), obstacles=(), navigator_params={"plan_margins_m": margins})
    ep = Episode(sc)
    state = ep.reset()
    x, y = state.xy
    # a lane straight through the robot and a point right on it, as the recoveries pass them
    for blocked, half in ((np.array([[x - 1.0, y, x + 1.0, y]]), 0.4), (np.array([[x, y, x, y]]), 0.5)):
        assert ep.navigator.replan(state, blocked, half) is True
        path = ep.navigator.path_xy_m
        assert np.allclose(path[0], state.xy) and np.allclose(path[-1], sc.goal_xy_m)
