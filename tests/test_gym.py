"""The Gymnasium environment homenav/HomeNav-v0 (extra ``gym``; CI installs it with ``[test]``)."""

from __future__ import annotations

import dataclasses
import math
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the gym extra is not installed: pip install -e '.[gym]'")

import homenav.gym  # noqa: E402
from homenav.errors import InvalidParameterError  # noqa: E402
from homenav.gym import ExpertPolicy, ObservationConfig, PolicyController, RewardConfig  # noqa: E402
from homenav.maps.raycast import range_scan  # noqa: E402
from homenav.sim import Scenario, run_episode  # noqa: E402

ENV = homenav.gym.ENV_ID


def _make(**kw):
    return gymnasium.make(ENV, **kw)


@pytest.mark.parametrize("kw", [
    {},
    {"action": "discrete", "render_mode": "rgb_array"},
    {"map": "layouts", "obstacles": 2, "observation": ObservationConfig(n_beams=16, patch_cells=9)},
])
def test_passes_gymnasiums_env_checker_without_warnings(kw):
    from gymnasium.utils.env_checker import check_env

    env = _make(**kw)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_the_expert_on_the_environment_is_exactly_run_episode():
    env = _make(config="paper", policy="fuzzy", time_limit_s=30.0)
    expert = ExpertPolicy(env)
    obs, info = env.reset(seed=5)
    done, steps = False, 0
    while not done:
        obs, reward, terminated, truncated, info = env.step(expert(obs))
        done, steps = terminated or truncated, steps + 1
        assert env.observation_space.contains(obs)
    ep = env.unwrapped.episode
    ref = run_episode(ep.scenario, ep.seed)
    res = ep.result()
    np.testing.assert_array_equal(res.trajectory_xy_m, ref.trajectory_xy_m)
    np.testing.assert_array_equal(res.log.alpha, ref.log.alpha)  # the expert's own weights are logged
    assert res.outcome == ref.outcome == info["outcome"] and steps == len(ref.log)
    assert terminated == (ref.outcome in ("reached", "collision"))
    assert truncated == (ref.outcome == "timeout")


def test_seeding_follows_gymnasium():
    env = _make(map="layouts", obstacles=1)
    runs = []
    for seed in (7, 7, 8):
        obs, info = env.reset(seed=seed)
        seq = [obs]
        for _ in range(5):
            seq.append(env.step([0.4, 0.1])[0])
        runs.append((info["map"], info["episode_seed"], seq))
    assert runs[0][:2] == runs[1][:2]
    for a, b in zip(runs[0][2], runs[1][2], strict=True):
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
    assert runs[2][:2] != runs[0][:2]
    # without a seed the generator goes on: a different draw
    assert env.reset()[1]["episode_seed"] != runs[1][1]


def test_the_observation_is_the_episode_in_the_robot_frame():
    env = _make(obstacles=None)  # the paper's two movers on the home map
    obs, _ = env.reset(seed=0)
    for _ in range(30):
        obs, *_ = env.step(env.unwrapped.expert_action())
    ep = env.unwrapped.episode
    o = ep.observe()
    st = o.state
    c, s = math.cos(st.theta_rad), math.sin(st.theta_rad)
    gx, gy = o.goal_xy_m[0] - st.x_m, o.goal_xy_m[1] - st.y_m
    assert obs["goal"][:2] == pytest.approx([c * gx + s * gy, -s * gx + c * gy], abs=1e-5)
    assert obs["goal"][2] == pytest.approx(o.goal_distance_m, rel=1e-6)
    wx, wy = o.waypoint_xy_m[0] - st.x_m, o.waypoint_xy_m[1] - st.y_m
    assert obs["waypoint"] == pytest.approx([c * wx + s * wy, -s * wx + c * wy], abs=1e-5)
    assert obs["robot"] == pytest.approx([st.v_mps, st.omega_radps], abs=1e-6)
    snap = o.obstacles
    scan = range_scan(ep.grid, (st.x_m, st.y_m, st.theta_rad), env.unwrapped.observer.angles, 3.0,
                      snap.positions_xy_m, snap.radii_m)
    assert obs["scan"] == pytest.approx(scan.astype(np.float32))
    present = obs["movers"][:, 5]
    assert present.sum() == len(snap) and (present[: len(snap)] == 1).all()
    if len(snap):
        d = np.hypot(*(snap.positions_xy_m - np.array(st.xy)).T)
        assert np.hypot(*obs["movers"][0, :2]) == pytest.approx(d.min(), abs=1e-4)


def test_actions_outside_the_limits_are_clipped_and_nan_refused():
    env = _make(obstacles=0)
    env.reset(seed=0)
    r = Scenario().robot
    *_, info = env.step([5.0, -5.0])
    assert info["command"] == pytest.approx((r.accel_max_mps2 * r.dt_s, -r.angular_accel_max_radps2 * r.dt_s))
    for _ in range(20):
        *_, info = env.step([5.0, 5.0])
    v, w = info["command"]
    assert v <= r.v_max_mps and w <= r.omega_max_radps
    with pytest.raises(InvalidParameterError, match="finite"):
        env.step([math.nan, 0.0])
    with pytest.raises(InvalidParameterError, match="v_mps, omega_radps"):
        env.step([1.0])
    denv = _make(obstacles=0, action="discrete", discrete_samples=(3, 5))
    denv.reset(seed=0)
    assert denv.action_space.n == 15
    *_, info = denv.step(14)  # fastest, leftmost sample of the window
    assert info["command"] == pytest.approx((r.accel_max_mps2 * r.dt_s, r.angular_accel_max_radps2 * r.dt_s))
    for bad in (15, -1, 1.5):
        with pytest.raises(InvalidParameterError, match="discrete action"):
            denv.step(bad)


def test_collision_terminates_and_time_limit_truncates():
    env = _make(obstacles=0, start=(0.5, 0.5), goal=(7.5, 7.1), time_limit_s=20.0,
                reward=RewardConfig(collision=-7.0, per_step=0.0, progress_per_m=0.0))
    env.reset(seed=0)
    env.unwrapped.episode.state = dataclasses.replace(env.unwrapped.episode.state, theta_rad=-math.pi / 2)
    terminated = truncated = False
    while not (terminated or truncated):
        _, reward, terminated, truncated, info = env.step([0.8, 0.0])  # straight into the bottom wall
    assert terminated and not truncated and info["outcome"] == "collision" and reward == -7.0
    env = _make(obstacles=0, time_limit_s=0.5)
    env.reset(seed=0)
    flags = [env.step([0.0, 0.0])[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]


def test_reward_terms_as_documented():
    cfg = RewardConfig(progress_per_m=2.0, per_step=-0.5, clearance_below_m=10.0, clearance_per_m=0.1)
    env = _make(obstacles=0, reward=cfg)
    _, info0 = env.reset(seed=0)
    _, reward, *_, info1 = env.step([0.08, 0.0])
    progress = info0["goal_distance_m"] - info1["goal_distance_m"]
    assert progress > 0
    expected = 2.0 * progress - 0.5 - 0.1 * (10.0 - info1["clearance_m"])
    assert reward == pytest.approx(expected)


def test_render_frames():
    env = _make(render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (480, 480, 3)
    before = img.copy()
    for _ in range(10):
        env.step([0.8, 0.0])
    assert (env.render() != before).any()  # the robot moved
    plain = _make()
    plain.reset(seed=0)
    assert plain.render() is None


def test_maps_from_files_grids_and_lists(tmp_path):
    from homenav.tasks.layouts import generate_home

    grid = generate_home(3)
    env = _make(map=[grid, "home"], obstacles=1)
    seen = set()
    for seed in range(6):
        _, info = env.reset(seed=seed)
        seen.add(info["map"])
    assert seen == {grid.name or "grid", "home"}


@pytest.mark.shared_data
def test_shared_real_maps(shared_data):
    env = _make(map="shared", obstacles=0, time_limit_s=2.0)
    names = set()
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        assert env.observation_space.contains(obs)
        names.add(info["map"])
        env.step(env.unwrapped.expert_action())
    assert len(names) >= 2


@pytest.mark.parametrize("kw, match", [
    ({"map": 3}, "map must be"),
    ({"map": "no-such-map"}, "no-such-map"),
    ({"action": "joystick"}, "action kind"),
    ({"start": (1.0, 1.0)}, "both start and goal"),
    ({"obstacles": -1}, "count"),
    ({"render_mode": "ansi"}, "render_mode"),
    ({"time_limit_s": 0.0}, "time_limit_s"),
    ({"observation": "scan"}, "ObservationConfig"),
    ({"reward": {"arrival": 1.0}}, "RewardConfig"),
])
def test_bad_arguments_name_what_is_wrong(kw, match):
    with pytest.raises(InvalidParameterError, match=match):
        homenav.gym.HomeNavEnv(**kw)
    for bad, m in ((lambda: ObservationConfig(n_beams=0), "n_beams"),
                   (lambda: ObservationConfig(patch_cells=4), "odd"),
                   (lambda: RewardConfig(arrival=math.inf), "arrival")):
        with pytest.raises(InvalidParameterError, match=m):
            bad()


def test_step_before_reset():
    from homenav.sim.episode import EpisodeEndedError

    env = homenav.gym.HomeNavEnv()
    with pytest.raises(EpisodeEndedError, match="reset"):
        env.step([0.0, 0.0])


def test_a_learned_policy_runs_in_the_navigation_benchmark_beside_the_expert():
    from homenav.experiments.evaluate import run_tasks, summarise
    from homenav.tasks.maps import expand_maps
    from homenav.tasks.task import build_tasks

    def towards_waypoint(obs):  # stands in for a trained policy: it sees only the observation
        x, y = (float(v) for v in obs["waypoint"])
        turn = math.atan2(y, x)
        return [0.5 if abs(turn) < 0.5 else 0.0, 2.0 * turn]

    tasks = build_tasks(expand_maps(["layouts:2"]), 1, 0, ["paper"], ["fuzzy"], movers=0, time_limit_s=None)
    expert = run_tasks(tasks)
    learned = run_tasks(tasks, controller=PolicyController(towards_waypoint, name="pursuit"))
    assert [r["policy"] for r in learned] == ["pursuit"] * len(tasks)
    assert [r["policy"] for r in expert] == ["fuzzy"] * len(tasks)
    rows = summarise(expert + learned)
    assert {r["policy"] for r in rows} == {"fuzzy", "pursuit"}
    assert all(r["cause"] for r in learned)
    # the navigator's own decisions, passed back through the controller hook, are the expert's rows
    same = run_tasks(tasks, controller=_Navigator())
    drop = ("policy", "wall_s")
    assert [{k: v for k, v in r.items() if k not in drop} for r in same] == \
        [{k: v for k, v in r.items() if k not in drop} for r in expert]


class _Navigator:
    name = "navigator"

    def __call__(self, episode):
        return None


def test_missing_gymnasium_names_the_extra(monkeypatch):
    from homenav.extras import MissingExtraError

    monkeypatch.setitem(sys.modules, "gymnasium", None)
    for name in [m for m in sys.modules if m.startswith("homenav.gym")]:
        monkeypatch.delitem(sys.modules, name)
    with pytest.raises(MissingExtraError, match=r"pip install 'homenav\[gym\]'"):
        import homenav.gym  # noqa: F401
