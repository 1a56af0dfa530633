"""World, moving obstacles, scenarios (files and validation) and episodes. Runtime: ~25 s."""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest
import yaml

from homenav.errors import InvalidParameterError, MapFormatError, QueryError, ScenarioError
from homenav.local.robot import RobotConfig
from homenav.maps import GridMap
from homenav.maps.distance import point_polyline_distance, segment_clearance_reference
from homenav.search import make_planner
from homenav.sim import (
    OUTCOMES,
    MovingObstacles,
    ObstacleSpec,
    Scenario,
    World,
    default_scenario_path,
    load_scenario,
    run_episode,
    scenario_to_dict,
)
from homenav.sim.route import planning_grid

# The paper's configuration: these tests pin SPEC behaviour (the default adds the arrival stack)
SHORT = dataclasses.replace(Scenario(), time_limit_s=6.0, policy="fixed", config="paper")


# ------------------------------------------------------------------ obstacles
def test_obstacles_shuttle_within_segment_and_speed_range():
    spec = ObstacleSpec((1.0, 1.0), (3.0, 1.0))
    mo = MovingObstacles((spec,), np.random.default_rng(3), redraw_period_s=1.0)
    xs, speeds = [], []
    for _ in range(400):
        prev = mo.positions_xy_m[0].copy()
        mo.advance(0.1)
        p = mo.positions_xy_m[0]
        xs.append(p[0])
        speeds.append(mo.speeds_mps[0])
        assert p[1] == 1.0 and 1.0 - 1e-12 <= p[0] <= 3.0 + 1e-12
        assert math.dist(prev, p) <= 1.0 * 0.1 + 1e-12
    assert min(xs) < 1.1 and max(xs) > 2.9  # it goes back and forth
    assert 0.5 <= min(speeds) and max(speeds) <= 1.0
    assert len(set(speeds)) >= 35  # redrawn about every second over 40 s


def test_obstacles_same_seed_same_motion_and_exact_reflection():
    spec = ObstacleSpec((0.0, 0.0), (1.0, 0.0), speed_min_mps=1.0, speed_max_mps=1.0)
    mo = MovingObstacles((spec,), np.random.default_rng(0))
    mo.advance(1.5)  # 1 m out, 0.5 m back
    assert mo.positions_xy_m[0] == pytest.approx([0.5, 0.0])
    assert mo.velocities_xy_mps[0] == pytest.approx([-1.0, 0.0])
    a = MovingObstacles(Scenario().obstacles, np.random.default_rng(7))
    b = MovingObstacles(Scenario().obstacles, np.random.default_rng(7))
    for _ in range(50):
        a.advance(0.1)
        b.advance(0.1)
    assert np.array_equal(a.positions_xy_m, b.positions_xy_m)


@pytest.mark.parametrize("motion", ["one-pass", "one-pass-stay"])
def test_one_pass_obstacles_cross_once_with_the_shuttle_speeds(motion):
    spec = ObstacleSpec((1.0, 1.0), (3.0, 1.0))
    shuttle = MovingObstacles((spec,), np.random.default_rng(3), motion="shuttle")
    once = MovingObstacles((spec,), np.random.default_rng(3), motion=motion)
    arrived = None
    for k in range(100):
        if arrived is None:  # same speeds, same positions until the end is reached
            assert once.positions_xy_m[0] == pytest.approx(shuttle.positions_xy_m[0], abs=1e-12)
            assert once.velocities_xy_mps[0] == pytest.approx(shuttle.velocities_xy_mps[0])
            assert once.active[0]
        shuttle.advance(0.1)
        once.advance(0.1)
        assert once.speeds_mps[0] == shuttle.speeds_mps[0]
        x = once.positions_xy_m[0, 0]
        assert 1.0 <= x <= 3.0 + 1e-12
        if arrived is None and x >= 3.0 - 1e-12:
            arrived = k
    assert arrived is not None and 2.0 / 1.0 <= (arrived + 1) * 0.1 <= 2.0 / 0.5 + 0.1
    assert once.positions_xy_m[0] == pytest.approx([3.0, 1.0])
    assert np.array_equal(once.velocities_xy_mps[0], [0.0, 0.0])
    assert shuttle.positions_xy_m[0, 0] < 3.0  # the shuttle turned back meanwhile
    # one-pass: gone from the world (not perceived, no collision); one-pass-stay: still there
    world = World(GridMap(np.zeros((30, 30), bool), 0.2), once, 0.15, 3.0)
    at_end = (3.0, 1.2)
    if motion == "one-pass":
        assert not once.active[0] and len(world.perceive(at_end)) == 0
        assert world.collision(at_end) == "" and np.isinf(world.moving_distances_m(at_end)[0])
    else:
        assert once.active[0] and len(world.perceive(at_end)) == 1
        assert "moving obstacle" in world.collision(at_end)
    with pytest.raises(InvalidParameterError, match="one-pass, one-pass-stay, shuttle"):
        MovingObstacles((spec,), np.random.default_rng(0), motion="teleport")


def test_obstacle_motion_in_scenarios_and_files(tmp_path):
    s = dataclasses.replace(Scenario(), obstacle_motion="one-pass-stay", time_limit_s=8.0, policy="fixed")
    res = run_episode(s, seed=2)
    end = np.array([o.end_xy_m for o in s.obstacles])
    assert np.allclose(res.obstacle_xy_m[-1], end)  # both crossed within 8 s and stand at their ends
    with pytest.raises(InvalidParameterError, match="motion names: one-pass, one-pass-stay, shuttle"):
        dataclasses.replace(Scenario(), obstacle_motion="loop")
    p = tmp_path / "s.yaml"
    p.write_text("obstacle_motion: one-pass\n")
    assert load_scenario(p).obstacle_motion == "one-pass"
    p.write_text(yaml.safe_dump(scenario_to_dict(s)))
    assert load_scenario(p).obstacle_motion == "one-pass-stay"
    p.write_text("obstacle_motion: loop\n")
    with pytest.raises(MapFormatError, match="one-pass, one-pass-stay, shuttle") as e:
        load_scenario(p)
    assert e.value.key == "obstacle_motion"


def test_bad_obstacle_specs():
    with pytest.raises(InvalidParameterError):
        ObstacleSpec((0, 0), (1, 1), radius_m=0)
    with pytest.raises(InvalidParameterError):
        ObstacleSpec((0, 0), (1, 1), speed_min_mps=2.0, speed_max_mps=1.0)
    with pytest.raises(InvalidParameterError):
        ObstacleSpec((0, float("nan")), (1, 1))


# ---------------------------------------------------------------------- world
def test_world_collision_against_brute_force():
    occ = np.zeros((10, 10), dtype=bool)
    occ[4:6, 4:6] = True
    g = GridMap(occ, 0.1)  # block x, y in [0.4, 0.6]
    mo = MovingObstacles((ObstacleSpec((0.2, 0.8), (0.3, 0.8), speed_min_mps=0, speed_max_mps=0.01),),
                         np.random.default_rng(0))
    w = World(g, mo, robot_radius_m=0.1)
    rng = np.random.default_rng(1)
    for xy in rng.uniform(0.0, 1.0, (300, 2)):
        ex = max(0.4 - xy[0], 0, xy[0] - 0.6)
        ey = max(0.4 - xy[1], 0, xy[1] - 0.6)
        edge = min(xy[0], 1.0 - xy[0], xy[1], 1.0 - xy[1])  # the map edge is a wall
        wall = math.hypot(ex, ey) < 0.1 or edge < 0.1
        disc = math.dist(xy, mo.positions_xy_m[0]) < 0.3
        assert bool(w.collision(xy)) == (wall or disc), xy
    assert "left the map" in w.collision((1.2, 0.5))
    assert w.clearance_m((0.2, 0.5)) == pytest.approx(min(0.2, math.dist((0.2, 0.5), (0.2, 0.8)) - 0.2) - 0.1)


# ------------------------------------------------------------------ scenarios
def _segments_intersect(p, q, a, b) -> bool:
    def orient(u, v, w):
        return np.sign((v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]))
    return orient(p, q, a) != orient(p, q, b) and orient(a, b, p) != orient(a, b, q)


def test_default_scenario_file_equals_dataclass_and_obstacles_cross_the_path():
    s = Scenario()
    assert load_scenario(default_scenario_path()) == s
    assert len(s.obstacles) == 2
    s.validate()
    # The path the episode follows: planned on the grid inflated by the robot radius.
    grid = s.load_grid()
    start = tuple(int(v) for v in grid.world_to_cell(s.start_xy_m))
    goal = tuple(int(v) for v in grid.world_to_cell(s.goal_xy_m))
    res = make_planner(s.planner).plan(planning_grid(grid, s.inflation_m, start, goal), start, goal)
    # (the paper's configuration plans on that grid alone; the default keeps margins and refines)
    path = run_episode(dataclasses.replace(s, time_limit_s=0.1, config="paper")).path_xy_m
    assert res.found and np.array_equal(grid.cell_to_world(res.path)[1:-1], path[1:-1])
    # Every track sweeps its disc over the path (0.2 m radius, the track sampled every 1 mm) ...
    for o in s.obstacles:
        track = np.linspace(o.start_xy_m, o.end_xy_m, int(o.length_m / 1e-3) + 1)
        assert point_polyline_distance(track, path).min() < o.radius_m, o
    # ... and the living-room one crosses it transversally. (The second meets the path at its
    # track's end (6.65, 5.9): it blocks the path at each turn rather than crossing it.)
    o = s.obstacles[0]
    assert any(_segments_intersect(path[i], path[i + 1], o.start_xy_m, o.end_xy_m)
               for i in range(len(path) - 1))


def test_toml_and_yaml_scenarios_agree(tmp_path):
    (tmp_path / "a.toml").write_text(
        'map = "home"\nstart = [0.5, 0.5]\ngoal = [7.5, 7.1]\nseed = 4\nstrategy = "all-jump-points"\n'
        '[policy]\nname = "fixed"\n[limits]\ntime_s = 30\n'
        '[[obstacles]]\nstart = [0.6, 2.1]\nend = [4.0, 2.1]\n'
    )
    (tmp_path / "a.yaml").write_text(
        "map: home\nstart: [0.5, 0.5]\ngoal: [7.5, 7.1]\nseed: 4\nstrategy: all-jump-points\n"
        "policy: {name: fixed}\nlimits: {time_s: 30}\nobstacles:\n  - {start: [0.6, 2.1], end: [4.0, 2.1]}\n"
    )
    a, b = load_scenario(tmp_path / "a.toml"), load_scenario(tmp_path / "a.yaml")
    assert a == b and a.seed == 4 and a.time_limit_s == 30 and len(a.obstacles) == 1
    # round trip through the file layout
    import yaml
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(scenario_to_dict(a)))
    assert load_scenario(tmp_path / "c.yaml") == a


@pytest.mark.parametrize("text, key", [
    ("map: home\nspeed: 3\n", "speed"),
    ("start: [1, 2, 3]\n", "start"),
    ("goal: fast\n", "goal"),
    ("limits: {time_s: 0}\n", "limits.time_s"),
    ("limits: {time_s: -5}\n", "limits.time_s"),
    ("limits: {goal_tolerance_m: 0}\n", "limits.goal_tolerance_m"),
    ("limits: {horizon: 3}\n", "limits.horizon"),
    ("obstacles: [{start: [1, 1]}]\n", "obstacles[0].end"),
    ("obstacles: [{start: [1, 1], end: [2, 2], colour: red}]\n", "obstacles[0].colour"),
    ("robot: {wheels: 3}\n", "robot.wheels"),
    ("seed: -1\n", "seed"),
    ("policy: {alpha: 1}\n", "policy.name"),
])
def test_malformed_scenario_files_name_the_key(tmp_path, text, key):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(MapFormatError) as e:
        load_scenario(p)
    assert e.value.key == key and "bad.yaml" in str(e.value)


def test_unparseable_and_missing_files(tmp_path):
    (tmp_path / "x.yaml").write_text("map: [home\n")
    with pytest.raises(MapFormatError, match="x.yaml"):
        load_scenario(tmp_path / "x.yaml")
    (tmp_path / "x.toml").write_text("map = \n")
    with pytest.raises(MapFormatError, match="x.toml"):
        load_scenario(tmp_path / "x.toml")
    (tmp_path / "x.txt").write_text("map: home\n")
    with pytest.raises(MapFormatError, match="unknown scenario format"):
        load_scenario(tmp_path / "x.txt")
    with pytest.raises(MapFormatError, match="not found"):
        load_scenario(tmp_path / "none.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(MapFormatError, match="mapping"):
        load_scenario(tmp_path / "list.yaml")


def test_validation_of_positions():
    s = Scenario()
    with pytest.raises(QueryError, match="start .* in an obstacle"):
        dataclasses.replace(s, start_xy_m=(0.1, 0.1)).validate()
    with pytest.raises(QueryError, match="goal .* outside the map"):
        dataclasses.replace(s, goal_xy_m=(9.0, 1.0)).validate()
    with pytest.raises(ScenarioError, match="robot radius"):
        dataclasses.replace(s, start_xy_m=(0.3, 0.5)).validate()
    wall = (ObstacleSpec((0.1, 3.0), (2.0, 3.0)),)
    with pytest.raises(ScenarioError, match="obstacle 0 start .* in an obstacle"):
        dataclasses.replace(s, obstacles=wall).validate()
    outside = (ObstacleSpec((0.6, 2.1), (1.0, -2.0)),)
    with pytest.raises(ScenarioError, match="obstacle 0 end .* outside"):
        dataclasses.replace(s, obstacles=outside).validate()
    near = (ObstacleSpec((0.6, 0.75), (1.2, 0.75)),)
    with pytest.raises(ScenarioError, match="overlapping the robot"):
        dataclasses.replace(s, obstacles=near).validate()


def test_validation_of_names_and_limits():
    s = Scenario()
    with pytest.raises(InvalidParameterError, match="valid waypoint strategy names: all-jump-points"):
        dataclasses.replace(s, strategy="greedy")
    with pytest.raises(InvalidParameterError, match="adaptive-jps"):
        dataclasses.replace(s, planner="rrt").validate()
    with pytest.raises(InvalidParameterError, match="fixed, fuzzy, pso"):
        dataclasses.replace(s, policy="neural").validate()
    with pytest.raises(InvalidParameterError):
        dataclasses.replace(s, dwa_params={"horizon_s": -1}).validate()
    for key in ("time_limit_s", "goal_tolerance_m", "sensing_range_m", "obstacle_redraw_period_s"):
        for bad in (0, -1.0, float("nan")):
            with pytest.raises(InvalidParameterError, match=key):
                dataclasses.replace(s, **{key: bad})
    with pytest.raises(ScenarioError, match="needs a start"):
        Scenario(map="/tmp/x.map", start_xy_m=None).resolved()
    # unknown parameters of a chosen piece are homenav errors, not bare TypeErrors
    for kw in ({"strategy_params": {"nonsense": 1}}, {"planner_params": {"nonsense": 1}},
               {"policy_params": {"nonsense": 1}}, {"dwa_params": {"nonsense": 1}}):
        with pytest.raises(InvalidParameterError, match="nonsense"):
            dataclasses.replace(s, **kw).validate()


@pytest.mark.parametrize("text, key", [
    ("strategy: teleport\n", "strategy"),
    ("strategy: {name: look-ahead, base_distance_m: 0}\n", "strategy"),
    ("strategy: {name: look-ahead, nonsense: 1}\n", "strategy"),
    ("planner: {name: rrt}\n", "planner"),
    ("policy: {name: fuzzy, bogus: 1}\n", "policy"),
    ("dwa: {horizon_s: -1}\n", "dwa"),
    ("plan_inflation_m: -1\n", "plan_inflation_m"),
    ("obstacle_redraw_period_s: 0\n", "obstacle_redraw_period_s"),
    ("robot: {v_max_mps: 0}\n", "robot.v_max_mps"),
    ("limits: {sensing_range_m: -3}\n", "limits.sensing_range_m"),
])
def test_bad_choices_and_limits_in_files_name_the_key(tmp_path, text, key):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(MapFormatError) as e:
        load_scenario(p)
    assert e.value.key == key and "bad.yaml" in str(e.value)


# ------------------------------------------------------------------- episodes
@pytest.mark.parametrize("policy", ["fixed", "fuzzy", "pso"])
def test_same_seed_identical_episode_bit_for_bit(policy):
    """Every array and metric equal (``array_equal``, not approx); PSO draws from the seed too."""
    s = dataclasses.replace(SHORT, policy=policy, time_limit_s=4.0)
    a, b = run_episode(s, seed=11), run_episode(s, seed=11)
    assert len(a.log) > 0
    for f in a.log.columns():
        assert np.array_equal(getattr(a.log, f), getattr(b.log, f)), f
    for f in ("trajectory_xy_m", "obstacle_xy_m", "path_xy_m", "waypoints_xy_m"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert a.final_state == b.final_state
    assert dataclasses.replace(a.metrics, plan_time_s=0.0) == dataclasses.replace(b.metrics, plan_time_s=0.0)
    c = run_episode(s, seed=12)
    assert not np.array_equal(a.obstacle_xy_m, c.obstacle_xy_m)


def test_same_seed_identical_episode_and_picklable():
    a = run_episode(SHORT, seed=5)
    b = run_episode(SHORT, seed=5)
    for f in a.log.columns():
        assert np.array_equal(getattr(a.log, f), getattr(b.log, f)), f
    assert np.array_equal(a.trajectory_xy_m, b.trajectory_xy_m)
    assert np.array_equal(a.obstacle_xy_m, b.obstacle_xy_m)
    # everything but the wall-clock planning time
    assert dataclasses.replace(a.metrics, plan_time_s=0.0) == dataclasses.replace(b.metrics, plan_time_s=0.0)
    c = run_episode(SHORT, seed=6)
    assert not np.array_equal(a.obstacle_xy_m, c.obstacle_xy_m)
    r = pickle.loads(pickle.dumps(a))
    assert r.metrics == a.metrics and np.array_equal(r.log.x_m, a.log.x_m)
    assert pickle.loads(pickle.dumps(SHORT)) == SHORT


def test_episode_metrics_are_consistent_with_the_log():
    r = run_episode(dataclasses.replace(SHORT, strategy="all-jump-points"), seed=2)
    m, log = r.metrics, r.log
    dt = SHORT.robot.dt_s
    assert m.outcome in OUTCOMES and m.steps == len(log)
    assert m.navigation_time_s == pytest.approx(len(log) * dt)
    assert m.path_length_m == pytest.approx(np.sum(np.abs(log.v_mps)) * dt)
    idx = log.waypoint_index
    assert np.all(np.diff(idx) >= 0)
    assert m.waypoint_switches == int(np.count_nonzero(np.diff(idx)) + (idx[0] != 0))
    assert m.fallback_steps == int(log.fallback.sum())
    steps = np.hypot(*np.diff(r.trajectory_xy_m, axis=0).T)
    assert np.all(steps <= np.abs(log.v_mps) * dt + 1e-9)
    assert m.clearance_min_m <= m.clearance_mean_m
    assert np.allclose(log.alpha + log.beta + log.gamma, 1.0)
    assert m.as_dict()["outcome"] == m.outcome
    assert r.obstacle_xy_m.shape == (len(log) + 1, 2, 2)


@pytest.mark.parametrize(("strategy", "config", "limit_s"),
                         [("all-jump-points", "paper", 12.0), ("look-ahead", "paper", 12.0),
                          ("look-ahead", "default", 25.0)])
def test_metrics_equal_brute_force_recomputation(strategy, config, limit_s):
    """SPEC section 7 metrics recomputed independently from the trajectory and obstacle tracks
    (the default configuration's refined route reaches its first jump point later: 25 s)."""
    s = dataclasses.replace(SHORT, strategy=strategy, time_limit_s=limit_s, config=config)
    r = run_episode(s, seed=2)
    m, grid, rad = r.metrics, s.load_grid(), s.robot.radius_m
    traj, obs = r.trajectory_xy_m, r.obstacle_xy_m
    assert len(traj) == m.steps + 1 and m.steps > 20
    # clearance at every pose held, start to end: robot surface to the nearest static square
    # (pure-Python reference, every occupied cell) or moving disc, capped at the sensing range
    cl = []
    for k, p in enumerate(traj):
        static = segment_clearance_reference(grid, p, p, s.sensing_range_m)
        moving = np.hypot(*(obs[k] - p).T) - r.obstacle_radii_m
        cl.append(min(static, moving.min(), s.sensing_range_m) - rad)
    assert m.clearance_mean_m == pytest.approx(np.mean(cl), abs=1e-9)
    assert m.clearance_min_m == pytest.approx(np.min(cl), abs=1e-9)
    # tracking error: mean over the same poses of the distance to the global path polyline,
    # against a polyline sampled every ~0.5 mm
    path = r.path_xy_m
    dense = np.concatenate([a + np.linspace(0, 1, max(2, int(math.dist(a, b) / 5e-4)))[:, None] * (b - a)
                            for a, b in zip(path[:-1], path[1:], strict=True)])
    brute = np.array([np.hypot(*(dense - p).T).min() for p in traj])
    assert m.tracking_error_m == pytest.approx(brute.mean(), abs=1e-4)
    # path length: distance travelled on the exact arcs, so at least the chord sum and at most
    # v_max * time; navigation time is steps * dt
    chords = np.hypot(*np.diff(traj, axis=0).T).sum()
    assert chords - 1e-9 <= m.path_length_m <= s.robot.v_max_mps * m.navigation_time_s + 1e-9
    assert m.path_length_m == pytest.approx(np.abs(r.log.v_mps).sum() * s.robot.dt_s)
    assert m.navigation_time_s == pytest.approx(m.steps * s.robot.dt_s)
    # waypoint switches: changes of the selected index, starting from index 0 (SPEC section 3)
    idx = np.concatenate([[0], r.log.waypoint_index])
    assert m.waypoint_switches == int(np.count_nonzero(np.diff(idx)))
    assert m.waypoint_switches > 0


def test_look_ahead_switches_never_exceed_the_waypoints_passed():
    """Each look-ahead switch moves forward by >= 1 index, so switches <= final index."""
    r = run_episode(dataclasses.replace(Scenario(), obstacles=()))
    idx = r.log.waypoint_index
    assert r.metrics.outcome == "reached"
    assert r.metrics.waypoint_switches <= int(idx[-1]) == len(r.waypoints_xy_m) - 1


def test_progress_is_reported_every_step():
    seen = []
    r = run_episode(dataclasses.replace(SHORT, time_limit_s=1.5),
                    progress=lambda t, lim: seen.append((t, lim)))
    assert len(seen) == r.metrics.steps == 15
    assert [t for t, _ in seen] == pytest.approx([0.1 * (k + 1) for k in range(15)])
    assert {lim for _, lim in seen} == {1.5}


def test_collision_outcome_when_an_obstacle_runs_into_the_robot():
    # A fast obstacle heading straight at the robot, which cannot reverse (v_min = 0).
    obs = (ObstacleSpec((1.3, 0.5), (0.5, 0.5), speed_min_mps=1.0, speed_max_mps=1.0),)
    s = dataclasses.replace(SHORT, obstacles=obs, start_heading_rad=math.pi / 2)
    r = run_episode(s)
    assert r.metrics.outcome == "collision" and not r.metrics.success
    assert "moving obstacle 0" in r.metrics.reason
    assert r.metrics.clearance_min_m < 0


def test_timeout_and_no_path(tmp_path):
    r = run_episode(dataclasses.replace(SHORT, time_limit_s=0.5, obstacles=()))
    assert r.metrics.outcome == "timeout" and r.metrics.steps == 5
    lines = ["type octile", "height 6", "width 8", "map",
             "@@@@@@@@", "@..@...@", "@..@...@", "@..@...@", "@..@...@", "@@@@@@@@"]
    (tmp_path / "split.map").write_text("\n".join(lines) + "\n")
    s = Scenario(map=str(tmp_path / "split.map"), map_resolution_m=1.0, start_xy_m=(1.5, 2.5),
                 goal_xy_m=(5.5, 2.5), obstacles=(), policy="fixed")
    r = run_episode(s)
    assert r.metrics.outcome == "no-path" and r.metrics.steps == 0 and not r.metrics.plan_found


@pytest.mark.parametrize("strategy", ["all-jump-points", "look-ahead", "fixed-interval"])
def test_reached_in_an_open_room(tmp_path, strategy):
    lines = ["type octile", "height 20", "width 20", "map", "@" * 20, *["@" + "." * 18 + "@"] * 18, "@" * 20]
    (tmp_path / "room.map").write_text("\n".join(lines) + "\n")
    s = Scenario(map=str(tmp_path / "room.map"), map_resolution_m=0.2, start_xy_m=(0.6, 0.6),
                 goal_xy_m=(3.0, 3.0), obstacles=(), policy="fixed", time_limit_s=40,
                 robot=RobotConfig(), strategy=strategy)
    r = run_episode(s)
    m = r.metrics
    assert m.outcome == "reached" and m.success, m.reason
    assert m.final_goal_distance_m <= s.goal_tolerance_m and m.clearance_min_m > 0
    # An empty room: the cell path is within adaptive JPS's (1 + alpha) bound of the straight
    # diagonal (the query cells' centres are exactly 12 diagonal steps apart); driving takes at
    # least the straight distance.
    straight = math.dist(s.start_xy_m, s.goal_xy_m)
    assert straight - 1e-9 <= m.plan_length_m <= 1.25 * straight + 1e-9
    assert m.path_length_m >= straight - s.goal_tolerance_m - 1e-9
    assert m.navigation_time_s >= (straight - s.goal_tolerance_m) / s.robot.v_max_mps
    assert m.tracking_error_m < 0.1  # nothing to swerve round


def test_run_episode_rejects_bad_arguments():
    with pytest.raises(InvalidParameterError):
        run_episode("home")
    with pytest.raises(InvalidParameterError):
        run_episode(SHORT, seed=-3)


# ------------------------------------------ functional: static navigation works (docs/dwa_study.md)
@pytest.mark.parametrize("strategy, policy", [("look-ahead", "fuzzy"), ("look-ahead", "fixed"),
                                              ("all-jump-points", "fuzzy"), ("all-jump-points", "fixed")])
def test_default_dwa_reaches_the_home_goal_without_moving_obstacles(strategy, policy):
    s = dataclasses.replace(Scenario(), obstacles=(), strategy=strategy, policy=policy)
    r = run_episode(s)
    m = r.metrics
    assert m.outcome == "reached", m.reason
    assert m.final_goal_distance_m <= s.goal_tolerance_m and m.clearance_min_m > 0
    assert m.recovery_steps == int(r.log.recovery.sum())
    assert not (r.log.recovery & r.log.fallback).any()


# ------------------------------ functional: moving obstacles (docs/dwa_study.md, "Moving obstacles")
def test_default_dwa_reaches_the_home_goal_past_the_moving_obstacles_in_most_seeds():
    """The paper's scenario with its two moving discs, default pipeline (look-ahead, fuzzy): the study
    measured 7 of these 10 seeds reached (34/50 and 34/50 on its train/test seeds); a majority must."""
    outcomes = [run_episode(Scenario(), seed=seed).metrics.outcome for seed in range(10)]
    assert outcomes.count("reached") >= 6, outcomes
