"""The ``terminal-brake`` critic: rollouts admitted only if the robot could still stop after them
(:func:`homenav.local.trajectories.braking_tail_clearance`; docs/navigation.md, "A wall collision")."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.local.critics import Veto, make_critic
from homenav.local.robot import RobotState, arc_step
from homenav.local.trajectories import braking_tail_clearance, stop_at_goal
from homenav.maps import GridMap
from homenav.maps.distance import static_clearance_reference
from homenav.sim import Scenario, run_episode
from local_helpers import ROBOT, context, dwa, evaluate, judge, roll


def _room(wall_col: int = 30) -> GridMap:
    """4 m x 4 m at 0.1 m, bordered, with a wall from column ``wall_col`` on (x >= wall_col / 10 m)."""
    occ = np.zeros((40, 40), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = True
    occ[:, wall_col:] = True
    return GridMap(occ, 0.1)


def _roll(grid, state, model="ramp", v_samples=7, w_samples=9):
    return roll(grid, state, (0.5, 2.0), model, v_samples, w_samples)


def _tail_reference(ro, grid, radius_m, decel):
    """Brute force: step each rollout's end state with the braking commands, one exact arc a step."""
    out = []
    vp = ro.v_profile[:, -1] if ro.v_profile is not None else ro.v_mps
    wp = ro.omega_profile[:, -1] if ro.omega_profile is not None else ro.omega_radps
    for k in range(len(ro)):
        v, w = float(vp[k]), float(wp[k])
        x, y, th = (float(c) for c in ro.end_poses[k])
        if abs(v) <= 1e-9 or (ro.stopped is not None and ro.stopped[k]):
            out.append(math.inf)
            continue
        best = math.inf
        speed = abs(v)
        while speed > 1e-12:
            speed = max(speed - decel * ro.dt_s, 0.0)
            v_now = math.copysign(speed, v)
            x, y, th = arc_step(x, y, th, v_now, w * v_now / v, ro.dt_s)
            best = min(best, static_clearance_reference(grid, (x, y)) - radius_m)
        out.append(best)
    return np.array(out)


@settings(max_examples=40, deadline=None)
@given(x=st.floats(0.4, 2.6), y=st.floats(0.5, 3.5), th=st.floats(-math.pi, math.pi),
       v=st.floats(0.0, 0.8), w=st.floats(-0.5, 0.5), model=st.sampled_from(["constant", "ramp"]))
def test_the_tail_clearance_equals_a_step_by_step_reference(x, y, th, v, w, model):
    g = _room()
    ro = _roll(g, RobotState(x, y, th, v, w), model=model, v_samples=4, w_samples=5)
    got = braking_tail_clearance(ro, g, ROBOT.radius_m, ROBOT.accel_max_mps2)
    want = _tail_reference(ro, g, ROBOT.radius_m, ROBOT.accel_max_mps2)
    assert got.shape == (len(ro),)
    fin = np.isfinite(want)
    assert np.array_equal(np.isfinite(got), fin)
    assert np.allclose(got[fin], want[fin], atol=1e-9)


def test_rollouts_ending_standing_or_stopped_at_the_goal_have_no_tail():
    g = _room()
    state = RobotState(2.3, 2.0, 0.0, 0.3, 0.0)
    ro = _roll(g, state)
    tail = braking_tail_clearance(ro, g, ROBOT.radius_m, ROBOT.accel_max_mps2)
    standing = np.abs(ro.v_profile[:, -1]) <= 1e-9
    assert standing.any() and np.isinf(tail[standing]).all()
    cut = stop_at_goal(ro, (2.6, 2.0), 0.2, g, ROBOT.radius_m, ROBOT.accel_max_mps2)
    assert cut.stopped is not None and cut.stopped.any()
    assert np.isinf(braking_tail_clearance(cut, g, ROBOT.radius_m, ROBOT.accel_max_mps2)[cut.stopped]).all()


def test_with_terminal_brake_no_admissible_rollout_ends_unable_to_stop():
    g = _room()
    # 0.8 m/s toward the wall 1.75 m ahead: rollouts that slow down a little stay clear over 2 s
    state = RobotState(1.1, 2.0, 0.0, 0.8, 0.0)
    ramp = {"generator": "ramp"}
    plain = dwa("paper", {**ramp, "critics": {"braking": {"rule": "along-rollout"}}})
    braked = dwa("paper", {**ramp, "critics": [*plain.pipeline.critics, "terminal-brake"]})
    ev0 = evaluate(plain, state, (2.8, 2.0), g)
    ev1 = evaluate(braked, state, (2.8, 2.0), g)
    tail = braking_tail_clearance(ev0.rollouts, g, ROBOT.radius_m, ROBOT.accel_max_mps2)
    unable = ev0.admissible & (tail <= 0.0)
    assert unable.any()                                  # the plain DWA admits some of those
    assert not (ev1.admissible & unable).any()
    assert np.array_equal(ev1.admissible, ev0.admissible & ~unable)
    assert ev1.admissible.any()                          # braking harder now is still admitted
    # the fallbacks rank rollouts by the least clearance any critic judged: here the tail's
    np.testing.assert_array_equal(ev1.min_clearance_m, np.minimum(ev0.min_clearance_m, tail))


def test_the_critic_vetoes_by_the_tail_and_reports_its_clearance():
    g = _room()
    state = RobotState(1.1, 2.0, 0.0, 0.8, 0.0)
    ro = _roll(g, state)
    out = judge(make_critic("terminal-brake"), ro, context(g, state, (2.8, 2.0)))
    tail = braking_tail_clearance(ro, g, ROBOT.radius_m, ROBOT.accel_max_mps2)
    assert isinstance(out, Veto)
    np.testing.assert_array_equal(out.admissible, tail > 0.0)
    np.testing.assert_array_equal(out.clearance_m, tail)
    assert out.admissible.any() and not out.admissible.all()


def test_the_critic_takes_no_parameters_and_no_scale():
    with pytest.raises(InvalidParameterError, match="no parameter"):
        make_critic("terminal-brake", margin_m=0.1)
    with pytest.raises(InvalidParameterError, match="takes no scale"):
        dwa("paper", {"critics": [("terminal-brake", 0.5)]})


FIXTURES = Path(__file__).resolve().parent / "fixtures"


def _pinch(name, start, goal, policy, config, seed):
    s = dataclasses.replace(Scenario(), name=name, map=str(FIXTURES / f"{name}.yaml"), start_xy_m=start,
                            goal_xy_m=goal, obstacles=(), config=config, policy=policy, time_limit_s=60.0)
    return run_episode(s, seed)


def test_regression_the_fixed_robot_no_longer_grazes_the_wall_end_into_a_collision():
    # narrow-passage family, seed 1031: a 0.4 m gap under a wall's end with a box in front. The
    # second round's default (no terminal braking) drove into the wall's end after 5.7 s: every
    # sample of the window ran into it in its last step, and the fallback went on
    r = _pinch("pinch_1031", (0.55, 0.55), (6.25, 1.45), "fixed", "default", 1031)
    assert r.outcome == "reached", (r.outcome, r.metrics.navigation_time_s)
    assert r.metrics.clearance_min_m >= 0.0


def test_regression_the_fuzzy_robot_enters_a_passage_a_little_wider_than_itself():
    # narrow-passage family, seed 1046 (0.05 m cells, a 0.4 m gap): with the clearance term capped
    # at 0.1 m, the fuzzy rules' 0.58 on clearance held the robot at the entrance (a stall after
    # 13.6 s, 60 s without arriving); capped at what the route keeps, it goes through
    r = _pinch("pinch_1046", (5.825, 1.825), (1.275, 1.525), "fuzzy", "default", 1046)
    assert r.outcome == "reached", (r.outcome, r.metrics.navigation_time_s)
    assert r.metrics.clearance_min_m >= 0.0
