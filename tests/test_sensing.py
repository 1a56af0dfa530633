"""A robot that knows only what its sensors tell it (issue 23): ``sensing: lidar`` in whole episodes.

The pieces (LiDAR, local grid, odometry, localisation, tracking) have their own tests; these drive
episodes through them: the switch and its errors, determinism, the truth left untouched, a box and
closed doors on the route (replan, or ``blocked``), the base model's feed-forward, what a collision
with something unseen is called, the noisy lane predictor, and the perception the episode records.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from homenav.errors import HomenavError, InvalidParameterError, ScenarioError
from homenav.local.prediction import LanePredictor
from homenav.local.robot import RobotConfig, RobotState
from homenav.local.types import ObstacleSnapshot
from homenav.sim import Episode, Scenario, run_episode
from homenav.sim.obstacles import ObstacleSpec
from homenav.sim.sensing import RobotSensing, SensingConfig, TruthMarks, movers_seen
from homenav.sim.world import ClosedDoor, UnmappedObject, door_cells, object_cells, touched_cells
from homenav.tasks.world_changes import closed_door_on_route, parse_world, unmapped_on_route

LIDAR = "lidar"


def _home(**kw) -> Scenario:
    return dataclasses.replace(Scenario(), **kw)


# ------------------------------------------------------------------ the switch
def test_sensing_coerces_from_names_presets_and_mappings():
    assert SensingConfig.coerce("ground-truth").hides_truth is False
    c = SensingConfig.coerce("lidar:rplidar-a1m8")
    assert c.hides_truth and c.lidar_config.name == "rplidar-a1m8"
    m = SensingConfig.coerce({"mode": "lidar", "lidar": {"preset": "lds-01", "n_beams": 180},
                              "motion_noise": "low", "pose_margin_sigmas": 1.0})
    assert m.lidar_config.n_beams == 180 and m.motion_config.name == "low" and m.pose_margin_sigmas == 1.0


@pytest.mark.parametrize("value, match", [
    ("sonar", "sensing mode"),
    ("lidar:no-such-lidar", "no-such-lidar"),
    ({"mode": "lidar", "lidar": {"preset": "lds-01", "range_sigma_m": -0.1}}, "range_sigma_m"),
    ({"mode": "lidar", "lidar": {"preset": "lds-01", "fov_deg": 400.0}}, "fov_deg"),
    ({"mode": "lidar", "pose_margin_sigmas": 9.0}, "pose_margin_sigmas"),
    ({"mode": "lidar", "colour": "red"}, "no key 'colour'"),
])
def test_bad_sensing_is_one_clear_error(value, match):
    with pytest.raises(HomenavError, match=match):
        SensingConfig.coerce(value)


def test_an_unmapped_object_outside_the_map_or_on_the_start_is_refused():
    with pytest.raises(ScenarioError, match="unmapped object 0 centre"):
        _home(unmapped=(UnmappedObject((50.0, 1.0)),)).validate()
    with pytest.raises(ScenarioError, match="on the robot at the start"):
        _home(unmapped=(UnmappedObject((0.5, 0.5), (0.3, 0.3)),)).validate()
    with pytest.raises(ScenarioError, match="closed door 0 end b"):
        _home(closed_doors=(ClosedDoor((1.0, 1.0), (1.0, 90.0)),)).validate()
    with pytest.raises(InvalidParameterError, match="size_m"):
        UnmappedObject((1.0, 1.0), (0.0, 0.3))


def test_world_change_specs_parse_and_refuse():
    assert parse_world("unmapped:3") == ("unmapped", 3)
    assert parse_world("door") == ("door", "any")
    for bad in ("unmapped:9", "unmapped:x", "door:maybe", "boxes"):
        with pytest.raises(InvalidParameterError):
            parse_world(bad)


# ------------------------------------------------------------------ the truth untouched
def test_ground_truth_episodes_record_no_perception_and_ignore_the_sensing_stream():
    s = _home(time_limit_s=4.0)
    a = run_episode(s, seed=3)
    b = run_episode(dataclasses.replace(s, sensing="ground-truth"), seed=3)
    assert a.perception is None
    np.testing.assert_array_equal(a.trajectory_xy_m, b.trajectory_xy_m)
    # spawn(3)'s first two children are spawn(2)'s: the obstacle and policy streams did not move
    two = np.random.SeedSequence(3).spawn(2)
    three = np.random.SeedSequence(3).spawn(3)
    assert [c.spawn_key for c in two] == [c.spawn_key for c in three[:2]]


def test_the_same_seed_gives_the_same_lidar_episode():
    s = _home(sensing=LIDAR, time_limit_s=5.0)
    a, b = run_episode(s, seed=7), run_episode(s, seed=7)
    np.testing.assert_array_equal(a.trajectory_xy_m, b.trajectory_xy_m)
    np.testing.assert_array_equal(a.perception.ranges_m, b.perception.ranges_m)
    np.testing.assert_array_equal(a.perception.est_xy_m, b.perception.est_xy_m)
    c = run_episode(s, seed=8)
    assert not np.array_equal(a.perception.ranges_m, c.perception.ranges_m)


# ------------------------------------------------------------------ what is recorded
def test_a_lidar_episode_records_estimate_scans_tracks_and_their_quality():
    r = run_episode(_home(sensing=LIDAR, time_limit_s=12.0), seed=0)
    pl = r.perception
    n = len(r.log)
    assert pl.est_xy_m.shape == (n + 1, 2) and pl.pose_std_m.shape == (n + 1,)
    # LDS-01 scans at 5 Hz: every second 0.1 s step
    assert np.all(np.diff(pl.scan_steps) == 2) and pl.ranges_m.shape == (len(pl.scan_steps), 360)
    err = pl.pose_error_m(r.trajectory_xy_m)
    assert err.max() < 0.1  # the scan matcher keeps odometry's drift bounded on the home map
    q = pl.tracking_quality()
    assert q is not None and q.matches > 0
    assert q.position_error_median_m < 0.1 and q.velocity_error_median_mps < 0.3
    pos, vel = pl.tracking_errors()
    assert len(pos) == q.matches and np.median(pos) == pytest.approx(q.position_error_median_m)


def test_the_observation_is_the_estimate_not_the_truth():
    ep = Episode(_home(sensing=LIDAR, time_limit_s=6.0), 1)
    ep.reset()
    for _ in range(30):
        ep.step()
    obs = ep.observe()
    est = ep.sensing.estimate_pose()
    assert obs.state.xy == pytest.approx(est[:2], abs=0)
    assert obs.state.xy != (ep.state.x_m, ep.state.y_m)  # odometry is never exact
    assert ep.scan is not None and len(ep.scan.ranges_m) == 360


# ------------------------------------------------------------------ the map is not the world
def test_a_box_on_the_route_is_seen_marked_and_driven_round():
    base = _home(obstacles=(), time_limit_s=80.0)
    boxes = unmapped_on_route(base, 1, seed=0)
    assert len(boxes) == 1
    s = dataclasses.replace(base, unmapped=boxes, sensing=LIDAR)
    r = run_episode(s, seed=0)
    assert r.outcome == "reached", r.metrics.reason
    grid = s.load_grid()
    cells = object_cells(grid, boxes[0])
    assert math.isfinite(r.perception.first_marked_s(cells))  # the local map held the box
    # the robot never overlapped the box (collisions are judged on the true world)
    world = s.world_grid()
    for xy in r.trajectory_xy_m[::5]:
        assert not any(tuple(c) in {tuple(b) for b in cells} for c in touched_cells(world, xy, 0.2))


def test_a_closed_door_with_another_route_is_replanned_round():
    base = _home(obstacles=(), time_limit_s=90.0)
    choice = closed_door_on_route(base, seed=0, want="alt")
    assert choice is not None and choice.alternative
    s = dataclasses.replace(base, closed_doors=(choice.door,), sensing=LIDAR)
    r = run_episode(s, seed=0)
    assert r.outcome == "reached", r.metrics.reason
    assert r.metrics.replans >= 1
    cells = {tuple(c) for c in door_cells(s.load_grid(), choice.door)}
    g = s.load_grid()
    assert not any(tuple(g.world_to_cell(xy)) in cells for xy in r.trajectory_xy_m)


def test_a_closed_door_on_the_only_route_ends_blocked_soon_after_it_is_seen():
    base = _home(obstacles=(), time_limit_s=90.0)
    choice = closed_door_on_route(base, seed=0, want="none")
    assert choice is not None and not choice.alternative
    s = dataclasses.replace(base, closed_doors=(choice.door,), sensing=LIDAR)
    r = run_episode(s, seed=0)
    assert r.outcome == "blocked", r.metrics.reason
    assert "blocked near" in r.metrics.reason
    seen = r.perception.first_marked_s(door_cells(s.load_grid(), choice.door))
    assert math.isfinite(seen) and r.metrics.navigation_time_s - seen <= 20.0


def test_a_ground_truth_robot_learns_the_world_within_its_sensing_range():
    g = Scenario().load_grid()
    occ = g.occupied.copy()
    occ[20, 20] = True
    tm = TruthMarks(g, g.with_occupied(occ), 3.0)
    far = tm.view((0.5, 0.5))
    assert len(far.marks) == 0
    near = tm.view(tuple(g.cell_to_world(np.array([20, 21]))))
    assert near.marks.tolist() == [[20, 20]]
    assert tm.view((0.5, 0.5)).marks.tolist() == [[20, 20]]  # remembered once seen


# ------------------------------------------------------------------ the base model
def test_the_feed_forward_brings_a_first_order_base_to_the_chosen_velocity():
    g = Scenario().load_grid()
    robot = RobotConfig()
    cfg = SensingConfig("lidar", motion_noise={"name": "tau", "tau_s": 0.1})
    rs = RobotSensing(cfg, g, robot, RobotState(0.5, 0.5, 0.0), np.random.SeedSequence(0))
    state = RobotState(0.5, 0.5, 0.0)
    for k, want in enumerate((0.08, 0.16, 0.24, 0.24, 0.16)):
        rs.perceive(k, k * robot.dt_s, state, _StaticWorld(g))  # decides from the model's state
        state = rs.actuate(state, want, 0.0, robot.dt_s)
        assert state.v_mps == pytest.approx(want, abs=1e-12)
    off = SensingConfig("lidar", motion_noise={"name": "tau", "tau_s": 0.1}, compensate_latency=False)
    rs2 = RobotSensing(off, g, robot, RobotState(0.5, 0.5, 0.0), np.random.SeedSequence(0))
    lagging = rs2.actuate(RobotState(0.5, 0.5, 0.0), 0.08, 0.0, robot.dt_s)
    assert lagging.v_mps == pytest.approx(0.08 * (1 - math.exp(-1.0)))


class _StaticWorld:
    """A world with no movers, for RobotSensing alone."""

    def __init__(self, grid):
        self.grid = grid

    def movers_in_world(self):
        return np.zeros((0, 2)), np.zeros(0)


# ------------------------------------------------------------------ unseen collisions
def test_a_mover_from_behind_a_narrow_lidar_is_an_unseen_collision():
    mover = ObstacleSpec((0.5, 2.0), (0.5, 0.7), speed_min_mps=0.6, speed_max_mps=0.6)
    s = _home(obstacles=(mover,), obstacle_motion="one-pass", time_limit_s=8.0,
              start_heading_rad=-math.pi / 2,
              sensing={"mode": "lidar", "lidar": {"preset": "lds-01", "fov_deg": 60.0}})
    ep = Episode(s, 0)
    ep.reset()
    while not ep.done:
        ep.step((0.0, 0.0))  # the robot stands, facing away from the mover
    assert ep.outcome == "collision"
    assert ep.result().metrics.collision_with == "unseen"


def test_movers_seen_needs_enough_beams_on_the_disc():
    a = np.radians(np.arange(0.0, 360.0))
    exact = np.full(360, 3.5)
    exact[[0, 1]] = 0.8
    seen = movers_seen(exact, a, (0.0, 0.0, 0.0), np.array([[1.0, 0.0]]), np.array([0.2]), 3.5, 3)
    assert seen.tolist() == [False]  # two beams, three needed


# ------------------------------------------------------------------ noisy lanes
def _noisy_shuttle(steps: int, rng: np.random.Generator):
    """A mover shuttling along y = 1 between x = 0 and x = 3 at 0.8 m/s, seen at 10 Hz through a
    tracker's noise (2 cm positions, 0.15 m/s velocities, each step)."""
    x, vx, dt = 0.0, 0.8, 0.1
    for k in range(steps):
        x += vx * dt
        if x > 3.0 or x < 0.0:
            vx, x = -vx, min(max(x, 0.0), 3.0)
        p = np.array([[x, 1.0]]) + rng.normal(0.0, 0.02, (1, 2))
        v = np.array([[vx, 0.0]]) + rng.normal(0.0, 0.15, (1, 2))
        yield ObstacleSnapshot(p, v, np.array([0.25]), np.array([4]), np.array([0.02]), np.array([0.15]),
                               np.array([0.0]), k * dt)


def test_the_lane_predictor_learns_a_noisy_shuttle_without_starting_over():
    pred = LanePredictor()
    for snap in _noisy_shuttle(200, np.random.default_rng(0)):
        pred.observe(snap)
    assert list(pred.tracks) == [4]
    tr = pred.tracks[4]
    ends = sorted(float(tr.origin[0] + e * tr.u[0]) for e in (tr.lo_end, tr.hi_end))
    assert ends == pytest.approx([0.0, 3.0], abs=0.3)
    assert abs(tr.u[1]) < 0.05  # the line is fitted to the positions: along x
    mean = tr.v_sum / tr.extra["walks"]
    assert mean == pytest.approx(0.8, abs=0.1)


def test_exact_movers_keep_the_exact_lane_rules():
    pred = LanePredictor()
    snap = ObstacleSnapshot(np.array([[1.0, 1.0]]), np.array([[0.5, 0.0]]), np.array([0.2]), np.array([1]))
    pred.observe(snap)
    assert pred.tracks[1].moments is None  # the truth never takes the estimates' path


# ------------------------------------------------------------------ seeing it
def test_the_viewer_and_the_bag_carry_the_perception(tmp_path):
    from homenav.plotting.viewer import run_from_episode, write_viewer

    r = run_episode(_home(sensing=LIDAR, time_limit_s=3.0), seed=0)
    run = run_from_episode(r)
    P = run.perception
    assert P is not None and np.shape(P["est_xy_m"]) == (len(r.log) + 1, 2)
    assert len(P["points"]) == len(r.perception.scan_steps)
    assert len(P["points"][0]) == int(np.isfinite(r.perception.ranges_m[0]).sum())
    page = write_viewer(tmp_path / "v.html", [run], r.scenario.load_grid())
    assert '"perception":{' in page.read_text()
    assert run_from_episode(run_episode(_home(time_limit_s=1.0))).perception is None

    pytest.importorskip("rosbags")
    from homenav.rosbag import read_bag, write_episode_bag

    msgs = read_bag(write_episode_bag(tmp_path / "bag", r))
    assert len(msgs["/scan"]) == len(r.perception.scan_steps)
    np.testing.assert_array_equal(np.asarray(msgs["/scan"][0][1].ranges, dtype=np.float32),
                                  r.perception.ranges_m[0])
    # /odom is the estimate, /ground_truth/odom the truth
    odom = msgs["/odom"][-1][1].pose.pose.position
    truth = msgs["/ground_truth/odom"][-1][1].pose.pose.position
    assert (odom.x, odom.y) == pytest.approx(tuple(r.perception.est_xy_m[-1]))
    assert (truth.x, truth.y) == pytest.approx(tuple(r.trajectory_xy_m[-1]))
    assert len(msgs["/tracks"]) == len(msgs["/local_map"]) == len(r.perception.scan_steps)


def test_the_gym_scan_is_the_robots_own_scan():
    pytest.importorskip("gymnasium")
    from homenav.gym import HomeNavEnv

    env = HomeNavEnv(sensing=LIDAR)
    obs, _ = env.reset(seed=0)
    lidar = env.episode.scan
    # each observation beam reads the nearest LiDAR beam (no return: the cap)
    a = lidar.angles_rad
    for i, ang in enumerate(env.observer.angles):
        j = int(np.argmin(np.abs(np.angle(np.exp(1j * (ang - a))))))
        want = lidar.ranges_m[j] if np.isfinite(lidar.ranges_m[j]) else env.observer.scan_range_m
        assert obs["scan"][i] == pytest.approx(min(want, env.observer.scan_range_m), abs=1e-6)


def test_evaluate_runs_lidar_tasks_with_world_changes_and_reports_perception(tmp_path):
    from homenav.cli import main

    out = tmp_path / "ev"
    assert main(["evaluate", "--map", "home", "--pairs", "2", "--sensing", "lidar", "--unmapped", "1",
                 "--out", str(out), "--no-figures"]) == 0
    import csv

    rows = list(csv.DictReader(open(out / "episodes.csv")))
    assert {r["sensing"] for r in rows} == {"lidar"}
    assert {r["world"] for r in rows} <= {"unmapped:1", "unmapped:0"}
    assert all(float(r["pose_err_max_m"]) < 0.2 for r in rows)
    text = (out / "summary.md").read_text()
    assert "Perception (pooled" in text and "unseen-collision" in text and "blocked" in text
    with pytest.raises(SystemExit):
        main(["evaluate", "--map", "home", "--unmapped", "2", "--closed-doors", "--out", str(tmp_path / "x")])
    assert main(["evaluate", "--map", "home", "--sensing", "sonar", "--out", str(tmp_path / "y")]) == 2
