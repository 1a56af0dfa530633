"""Rollouts judged up to the goal (the generators' ``stop_at_goal``,
:func:`homenav.local.trajectories.stop_at_goal`).

An episode ends when the robot comes within the goal tolerance, so a rollout's part after that
never happens; cut there, the last centimetres to a goal beside a wall are not scored as a drive
into the wall (docs/navigation.md, candidate I).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.local.dwa import DWAConfig
from homenav.local.generators import make_generator
from homenav.local.robot import RobotState
from homenav.local.trajectories import stop_at_goal
from homenav.maps import GridMap
from homenav.maps.distance import static_clearance_reference
from homenav.sim import Scenario, run_episode
from local_helpers import ROBOT, dwa, evaluate, roll


def _corner_room() -> GridMap:
    """A 3 m x 3 m room at 0.1 m with 0.2 m walls: the free square spans 0.2 .. 2.8 m."""
    occ = np.zeros((30, 30), dtype=bool)
    occ[:2, :] = occ[-2:, :] = occ[:, :2] = occ[:, -2:] = True
    return GridMap(occ, 0.1, name="corner-room")


def _roll(grid, state, goal, model="ramp"):
    return roll(grid, state, goal, model)


GOAL = (2.65, 2.65)   # the corner: exactly one robot radius from both walls (faces at x, y = 2.8 m)


def test_rollouts_into_the_corner_are_cut_at_the_goal_and_cleared():
    g = _corner_room()
    state = RobotState(2.45, 2.45, math.pi / 4, 0.3, 0.0)
    ro = _roll(g, state, GOAL)
    cut = stop_at_goal(ro, GOAL, 0.2, g, ROBOT.radius_m, ROBOT.accel_max_mps2)
    hit_before = np.isfinite(ro.collision_time_s)
    assert hit_before.any()                              # driving on, they reach the walls
    poses = ro.poses
    d = np.hypot(poses[..., 0] - GOAL[0], poses[..., 1] - GOAL[1])
    reaches = (d <= 0.2).any(axis=1)
    for k in range(len(ro)):
        if not reaches[k]:
            assert cut.min_clearance_m[k] == ro.min_clearance_m[k]
            assert np.array_equal(cut.poses[k], ro.poses[k])
            continue
        j = int(np.argmax(d[k] <= 0.2))
        # where braking from the speed at the goal ends: v^2 / 2a along the arc
        v = abs(ro.v_profile[k, j])
        travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(poses[k, :, :2], axis=0).T))])
        braking_m = v * v / (2 * ROBOT.accel_max_mps2)
        stop = j + int(np.searchsorted(travelled[j:] - travelled[j], braking_m - 1e-9))
        stop = min(stop, ro.n_steps - 1)
        if ro.collision_time_s[k] <= (stop + 1) * ro.dt_s:    # hit before it could stop: untouched
            assert cut.collision_time_s[k] == ro.collision_time_s[k]
            continue
        assert cut.collision_time_s[k] == np.inf
        assert np.allclose(cut.poses[k, j:], poses[k, j])
        want = min(static_clearance_reference(g, p[:2]) for p in poses[k, : stop + 1]) - ROBOT.radius_m
        assert cut.min_static_clearance_m[k] == pytest.approx(min(want, 3.0), abs=1e-9)
        assert cut.min_clearance_m[k] >= ro.min_clearance_m[k] - 1e-12
        assert np.allclose(cut.end_poses[k], poses[k, j])
    assert (np.isfinite(cut.collision_time_s) < hit_before).any()


def test_a_far_goal_leaves_the_rollouts_as_they_are():
    g = _corner_room()
    ro = _roll(g, RobotState(0.6, 0.6, 0.0, 0.2, 0.0), GOAL)
    assert stop_at_goal(ro, GOAL, 0.2, g, ROBOT.radius_m, ROBOT.accel_max_mps2) is ro


def test_a_rollout_through_a_wall_before_the_goal_stays_a_collision():
    occ = _corner_room().occupied.copy()
    occ[:, 14:16] = True                                 # a wall between robot and goal
    g = GridMap(occ, 0.1)
    state = RobotState(1.2, 1.5, 0.0, 0.6, 0.0)
    goal = (1.95, 1.5)
    ro = _roll(g, state, goal)
    cut = stop_at_goal(ro, goal, 0.2, g, ROBOT.radius_m, ROBOT.accel_max_mps2)
    assert np.array_equal(np.isfinite(cut.collision_time_s), np.isfinite(ro.collision_time_s))
    assert np.array_equal(cut.min_clearance_m, ro.min_clearance_m)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.5, 2.5), st.floats(0.5, 2.5), st.floats(-math.pi, math.pi), st.floats(0.0, 0.8),
       st.floats(0.4, 2.6), st.floats(0.4, 2.6), st.floats(0.05, 0.4), st.sampled_from(["constant", "ramp"]))
def test_the_cut_never_admits_a_rollout_that_hits_something_before_the_goal(x, y, th, v, gx, gy, tol, model):
    g = _corner_room()
    state = RobotState(x, y, th, v, 0.0)
    ro = _roll(g, state, (gx, gy), model)
    cut = stop_at_goal(ro, (gx, gy), tol, g, ROBOT.radius_m, ROBOT.accel_max_mps2)
    poses = ro.poses
    d = np.hypot(poses[..., 0] - gx, poses[..., 1] - gy)
    j = np.where((d <= tol).any(axis=1), np.argmax(d <= tol, axis=1), ro.n_steps)
    # a rollout that hits something before the goal, or within its braking distance after it
    before_goal_hit = ro.collision_time_s <= (j + 1) * ro.dt_s + 1e-12
    assert np.array_equal(cut.collision_time_s[before_goal_hit], ro.collision_time_s[before_goal_hit])
    assert (cut.min_clearance_m >= ro.min_clearance_m - 1e-12).all()
    assert (cut.min_clearance_m[before_goal_hit] == ro.min_clearance_m[before_goal_hit]).all()


def test_goal_stop_lets_the_dwa_drive_the_last_centimetres_into_a_corner():
    g = _corner_room()
    state = RobotState(2.45, 2.45, math.pi / 4, 0.0, 0.0)
    base = {"critics": {"braking": {"rule": "along-rollout"}}}
    stopping = dwa("paper", {**base, "generator": {"name": "ramp", "stop_at_goal": True}})
    plain = evaluate(dwa("paper", {**base, "generator": "ramp"}), state, GOAL, g, goal_xy_m=GOAL,
                     goal_tolerance_m=0.2)
    stop = evaluate(stopping, state, GOAL, g, goal_xy_m=GOAL, goal_tolerance_m=0.2)
    fwd = plain.v_mps > 0.05
    # judged whole every forward rollout ends up near the corner's walls; cut at the goal they keep room
    assert stop.min_clearance_m[fwd].max() > plain.min_clearance_m[fwd].max() + 0.02
    # without the goal the option changes nothing
    again = evaluate(stopping, state, GOAL, g)
    assert np.array_equal(again.min_clearance_m, plain.min_clearance_m)


@pytest.mark.parametrize("policy", ["fuzzy", "fixed"])
def test_a_goal_in_a_corner_is_reached_with_goal_stop(policy):
    g = _corner_room()
    s = dataclasses.replace(Scenario(), name="corner", map=g, start_xy_m=(0.8, 0.9), goal_xy_m=GOAL,
                            obstacles=(), policy=policy, time_limit_s=60.0,
                            dwa_params={"generator": {"stop_at_goal": True}})
    r = run_episode(s, 0)
    assert r.outcome == "reached", r.metrics.reason


def test_stop_at_goal_must_be_a_bool():
    with pytest.raises(InvalidParameterError, match="stop_at_goal must be true or false"):
        make_generator("ramp", ROBOT, DWAConfig(), stop_at_goal="yes")


@pytest.mark.parametrize("goal, tol, match", [((float("nan"), 1.0), 0.2, "goal x"),
                                              ((1.0, float("inf")), 0.2, "goal y"),
                                              (GOAL, -0.1, "goal tolerance")])
def test_a_bad_goal_for_goal_stop_is_refused_by_name(goal, tol, match):
    d = dwa("paper", {"generator": {"stop_at_goal": True}})
    with pytest.raises(InvalidParameterError, match=match):
        evaluate(d, RobotState(1.0, 1.0, 0.0), GOAL, _corner_room(), goal_xy_m=goal, goal_tolerance_m=tol)
