"""The step-wise Episode: reset/step/observe/decide, external commands, the end of an episode."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from homenav.errors import HomenavError, InvalidParameterError
from homenav.sim import Scenario, run_episode
from homenav.sim.episode import Episode, EpisodeEndedError


def _short(**kw) -> Scenario:
    return dataclasses.replace(Scenario(), time_limit_s=kw.pop("time_limit_s", 6.0), **kw)


def _same_result(a, b) -> None:
    for col in a.log.columns():
        np.testing.assert_array_equal(getattr(a.log, col), getattr(b.log, col), err_msg=col)
    np.testing.assert_array_equal(a.trajectory_xy_m, b.trajectory_xy_m)
    np.testing.assert_array_equal(a.obstacle_xy_m, b.obstacle_xy_m)
    # every metric but the planner's wall-clock time
    assert dataclasses.replace(a.metrics, plan_time_s=0.0) == dataclasses.replace(b.metrics, plan_time_s=0.0)


@pytest.mark.parametrize("config", ["default", "paper"])
def test_manual_reset_step_loop_is_bit_identical_to_run_episode(config):
    s = _short(config=config)
    ref = run_episode(s, seed=4)
    ep = Episode(s, 4)
    ep.reset()
    while not ep.done:
        ep.step()
    _same_result(ref, ep.result())
    # deciding first, then stepping, is the same step
    ep2 = Episode(s, 4)
    ep2.reset()
    while not ep2.done:
        dec = ep2.decide()
        assert ep2.decide() is dec  # computed once per step
        assert ep2.step() is dec
    _same_result(ref, ep2.result())


def test_the_navigators_command_given_back_as_external_is_the_same_episode():
    # with the paper's configuration every command is a DWA sample inside the dynamic window,
    # so clipping leaves it unchanged; the waypoint selection runs under external commands too
    s = _short(config="paper", policy="fixed")
    ref = run_episode(s, seed=1)
    ep = Episode(s, 1)
    ep.reset()
    while not ep.done:
        c = ep.decide().command
        dec = ep.step((c.v_mps, c.omega_radps))
        assert dec.mode == "external"
    res = ep.result()
    np.testing.assert_array_equal(res.trajectory_xy_m, ref.trajectory_xy_m)
    np.testing.assert_array_equal(res.log.waypoint_index, ref.log.waypoint_index)
    assert res.metrics.waypoint_switches == ref.metrics.waypoint_switches


def test_external_commands_alone_still_advance_the_waypoint():
    # all-jump-points advances when the robot comes near the waypoint; drive the navigator's
    # commands in without ever calling decide() on the steps that apply them
    s = _short(config="paper", policy="fixed", strategy="all-jump-points", obstacles=(), time_limit_s=20.0)
    ref = run_episode(s, seed=0)
    assert ref.metrics.waypoint_switches >= 2
    ep = Episode(s, 0)
    ep.reset()
    for k in range(len(ref.log)):
        ep.step((ref.log.v_mps[k], ref.log.omega_radps[k]))
    res = ep.result()
    np.testing.assert_array_equal(res.trajectory_xy_m, ref.trajectory_xy_m)
    np.testing.assert_array_equal(res.log.waypoint_index, ref.log.waypoint_index)


def test_observation_matches_the_log():
    s = _short()
    ep = Episode(s, 2)
    ep.reset()
    seen = []
    while not ep.done:
        obs = ep.observe()
        assert obs is not None and obs.step == ep.steps and obs.t_s == pytest.approx(ep.t_s)
        dec = ep.step()
        seen.append((obs, dec))
    res = ep.result()
    for k, (obs, _dec) in enumerate(seen):
        assert (obs.state.x_m, obs.state.y_m) == (res.log.x_m[k], res.log.y_m[k])
        assert obs.t_s == res.log.t_s[k]
        assert obs.goal_distance_m == res.log.goal_distance_m[k]
        assert obs.goal_xy_m == s.goal_xy_m
        assert len(obs.obstacles) <= len(s.obstacles)
    # after decide() the waypoint accessor shows this step's selection
    ep = Episode(s, 2)
    ep.reset()
    for _ in range(5):
        dec = ep.decide()
        assert ep.waypoint_index == dec.waypoint_index
        assert ep.waypoint_xy_m == dec.waypoint_xy_m
        ep.step()


def test_external_commands_are_clipped_to_the_dynamic_window():
    s = _short(obstacles=())
    ep = Episode(s, 0)
    ep.reset()
    r = s.robot
    dec = ep.step((10.0, -10.0))
    assert dec.command.v_mps == pytest.approx(r.accel_max_mps2 * r.dt_s)
    assert dec.command.omega_radps == pytest.approx(-r.angular_accel_max_radps2 * r.dt_s)
    while not ep.done and ep.steps < 30:
        ep.step((10.0, 10.0))
    c = ep.result().log
    assert len(c) > 10
    assert c.v_mps.max() <= r.v_max_mps + 1e-12 and c.omega_radps.max() <= r.omega_max_radps + 1e-12
    assert c.mode[-1] == 5  # "external"
    ep.reset()
    with pytest.raises(InvalidParameterError, match="command v"):
        ep.step((math.nan, 0.0))
    with pytest.raises(InvalidParameterError, match="pair"):
        ep.step("fast")
    assert ep.steps == 0  # a refused command runs no step


def test_step_after_the_end_and_before_reset_raise():
    ep = Episode(_short(time_limit_s=0.3), 0)
    with pytest.raises(EpisodeEndedError, match="reset"):
        ep.step()
    with pytest.raises(EpisodeEndedError, match="reset"):
        ep.observe()
    ep.reset()
    while not ep.done:
        ep.step()
    assert ep.outcome == "timeout" and ep.steps == ep.max_steps == 3
    for call in (ep.step, ep.decide, lambda: ep.step((0.1, 0.0))):
        with pytest.raises(EpisodeEndedError, match="ended") as info:
            call()
        assert isinstance(info.value, HomenavError)
    ep.reset()  # a new episode, the same one again
    assert not ep.done and ep.steps == 0


def test_no_path_episode_has_ended_at_reset(tmp_path):
    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 10] = True
    from homenav.maps import GridMap

    s = dataclasses.replace(Scenario(), map=GridMap(occ, 0.2), start_xy_m=(0.5, 2.0), goal_xy_m=(3.5, 2.0),
                            obstacles=())
    ep = Episode(s, 0)
    ep.reset()
    assert ep.done and ep.outcome == "no-path"
    assert ep.observe().goal_distance_m == math.inf
    with pytest.raises(EpisodeEndedError):
        ep.step()
