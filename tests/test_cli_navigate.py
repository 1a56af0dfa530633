"""homenav navigate end to end, bad input, and navigation on third-party maps. Runtime: ~25 s."""

from __future__ import annotations

import dataclasses
import json
import os

import numpy as np
import pytest

from homenav.cli import main
from homenav.cli.navigate import parse_compare
from homenav.errors import InvalidParameterError
from homenav.sim import OUTCOMES, Scenario, run_episode

KEYS = ("outcome", "success", "waypoint_switches", "clearance_mean_m", "clearance_min_m",
        "tracking_error_m", "path_length_m", "navigation_time_s")


def _run(capsys, *argv):
    code = main(["navigate", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_default_json_and_output_files(tmp_path, capsys):
    out = tmp_path / "o"
    code, stdout, _ = _run(capsys, "--json", "--out", str(out), "--no-animation", "--time-limit", "4")
    assert code == 0
    obj = json.loads(stdout)
    for k in KEYS:
        assert k in obj
    assert obj["outcome"] in OUTCOMES and obj["strategy"] == "look-ahead" and obj["policy"] == "fuzzy"
    assert obj["planner"] == "adaptive-jps"
    names = sorted(p.name for p in out.iterdir())
    assert names == ["metrics.json", "path.csv", "plan.json", "steps.csv", "trajectory.png", "velocity.png",
                     "viewer.html", "weights.png"]
    rec = json.loads((out / "metrics.json").read_text())
    assert rec["metrics"]["steps"] == obj["steps"] and rec["scenario"]["map"] == "home"
    lines = (out / "steps.csv").read_text().splitlines()
    assert lines[0].startswith("t_s,x_m,y_m,theta_rad,v_mps") and len(lines) == obj["steps"] + 1


def test_refuses_non_empty_out_without_force(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    code, _, err = _run(capsys, "--out", str(out), "--no-animation", "--time-limit", "1")
    assert code == 2 and "--force" in err
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    code, stdout, _ = _run(capsys, "--out", str(out), "--no-animation", "--time-limit", "1", "--force")
    assert code == 0 and "waypoint_switches" in stdout and (out / "trajectory.png").is_file()


def test_compare_policies_drawn_together(tmp_path, capsys):
    out = tmp_path / "p"
    code, stdout, _ = _run(capsys, "--compare", "policy=fixed,fuzzy,pso", "--seed", "1", "--time-limit", "2",
                           "--out", str(out), "--json", "--no-animation")
    assert code == 0
    runs = json.loads(stdout)["runs"]
    assert [r["policy"] for r in runs] == ["fixed", "fuzzy", "pso"] and {r["seed"] for r in runs} == {1}
    for r in runs:
        assert all(k in r for k in KEYS)
    rec = json.loads((out / "metrics.json").read_text())
    assert [r["label"] for r in rec["runs"]] == ["policy=fixed", "policy=fuzzy", "policy=pso"]
    # one figure each, all three runs in it
    from PIL import Image

    for name in ("trajectory.png", "velocity.png", "weights.png"):
        with Image.open(out / name) as im:
            assert im.size[0] > 300
    assert {f"steps_policy-{p}.csv" for p in ("fixed", "fuzzy", "pso")} <= {p.name for p in out.iterdir()}


def test_negative_coordinates_and_progress_lines(tmp_path, capsys):
    """ROS-style negative metres parse as values; a comparison reports each run on stderr."""
    code, stdout, err = _run(capsys, "--start", "-0.5,0.5", "--out", str(tmp_path / "o"))
    assert code == 2 and "start (-0.5, 0.5) m is outside the map" in err
    code, _, err = _run(capsys, "--compare", "strategy=all-jump-points,look-ahead", "--time-limit", "1",
                        "--out", str(tmp_path / "c"), "--no-animation")
    assert code == 0
    assert "ran strategy=all-jump-points: " in err and "ran strategy=look-ahead: " in err


def test_compare_and_gif(tmp_path, capsys):
    out = tmp_path / "c"
    code, stdout, _ = _run(capsys, "--compare", "strategy=all-jump-points,strategy=look-ahead",
                           "--policy", "fixed", "--seed", "3", "--time-limit", "3",
                           "--out", str(out), "--json")
    assert code == 0
    runs = json.loads(stdout)["runs"]
    assert [r["label"] for r in runs] == ["strategy=all-jump-points", "strategy=look-ahead"]
    assert {r["seed"] for r in runs} == {3}
    files = {p.name for p in out.iterdir()}
    assert {"animation_strategy-all-jump-points.gif", "steps_strategy-look-ahead.csv"} <= files
    from PIL import Image

    with Image.open(out / "animation_strategy-look-ahead.gif") as im:
        assert im.n_frames > 10
        im.seek(0)
        first = np.asarray(im.convert("RGB")).copy()
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"))
        assert (np.abs(first.astype(int) - last).sum(axis=-1) > 0).sum() > 50  # it animates
    assert not [f for f in files if f.startswith(".")]  # no temporary files left


def test_parse_compare():
    assert parse_compare(["strategy=a,b", "policy=x,policy=y"]) == [
        [("strategy", "a"), ("strategy", "b")], [("policy", "x"), ("policy", "y")]]
    with pytest.raises(InvalidParameterError, match="unknown key 'speed'"):
        parse_compare(["speed=1,2"])
    with pytest.raises(InvalidParameterError, match="KEY=V1,V2"):
        parse_compare(["look-ahead"])


def _run_exit(capsys, *argv):
    """Like ``_run``, but an argparse usage error (SystemExit) gives its exit code too."""
    try:
        code = main(["navigate", *argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv, msg", [
    (["--strategy", "greedy"], "valid waypoint strategy names: all-jump-points, fixed-interval, look-ahead"),
    (["--planner", "rrt"], "valid planner names: adaptive-jps, astar, astar-euclidean, dijkstra, jps"),
    (["--policy", "neural"], "valid weight policy names: fixed, fuzzy, pso"),
    (["--start", "0.1,0.1"], "start (0.1, 0.1) m is in an obstacle"),
    (["--start", "-1,0.5"], "start (-1, 0.5) m is outside the map"),
    (["--start", "0.3,0.5"], "closer than the robot radius"),
    (["--goal", "3.3,5.9"], "goal (3.3, 5.9) m is in an obstacle"),
    (["--goal", "20,1"], "outside the map"),
    (["--time-limit", "0"], "time_limit_s must be in (0, 3600] s, got 0"),
    (["--time-limit", "-3"], "time_limit_s must be in (0, 3600] s, got -3"),
    (["--time-limit", "nan"], "time_limit_s must be in (0, 3600] s, got nan"),
    (["--seed", "-1"], "--seed must be an integer in [0, 18446744073709551615], got -1"),
    (["--start", "abc"], "argument --start: expected X,Y"),
    (["--seed", "x"], "argument --seed"),
    (["--compare", "policy=fixed,neural"], "fixed, fuzzy, pso"),
    (["--compare", "speed=1,2"], "unknown key 'speed'"),
    (["--scenario", "missing.yaml"], "not found"),
    (["--map", "nowhere"], "unknown map"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, msg):
    code, _, err = _run_exit(capsys, *argv, "--out", str(tmp_path / "o"), "--no-animation")
    assert code == 2 and msg in err
    assert err.startswith("homenav: error: ") and err.count("\n") == 1, err
    assert not (tmp_path / "o").exists()


SCENARIO_ERRORS = [
    ("obstacles:\n  - {start: [0.1, 2.1], end: [2.0, 2.1]}\n", "obstacle 0 start (0.1, 2.1) m is in an"),
    ("obstacles:\n  - {start: [1.0, 2.1], end: [12.0, 2.1]}\n", "obstacle 0 end (12, 2.1) m is outside"),
    ("obstacles:\n  - {start: [1.0, 2.1], end: [3.3, 5.9]}\n", "obstacle 0 end (3.3, 5.9) m is in an"),
    ("obstacles:\n  - {start: [0.6, 0.6], end: [2.0, 0.6]}\n", "overlapping the robot at the start"),
    ("goal: [3.3, 5.9]\n", "goal (3.3, 5.9) m is in an obstacle"),
    ("start: [-2, 0.5]\n", "start (-2, 0.5) m is outside the map"),
    ("planner: {name: rrt}\n", "key 'planner': unknown planner 'rrt'; valid planner names: adaptive-jps"),
    ("strategy: greedy\n", "key 'strategy': unknown waypoint strategy 'greedy'; valid"),
    ("policy: neural\n", "key 'policy': unknown weight policy 'neural'; valid weight policy names: fixed"),
    ("limits: {time_s: 0}\n", "key 'limits.time_s': must be in (0, 3600] s, got 0"),
    ("limits: {goal_tolerance_m: -0.2}\n", "key 'limits.goal_tolerance_m': must be in (0, 5] m, got -0.2"),
    ("robot: {v_max_mps: 0}\n", "key 'robot.v_max_mps': must be in (0, 3] m/s, got 0"),
    ("obstacles:\n  - {start: [1, 2.1], end: [2, 2.1], radius_m: 0}\n", "key 'obstacles[0].radius_m'"),
    ("start: [0.5]\n", "key 'start': must be an [x, y] pair"),
    ("map: [home\n", "line 2: not valid YAML"),
]


@pytest.mark.parametrize("text, msg", SCENARIO_ERRORS)
def test_bad_scenario_files_exit_2_with_one_line(tmp_path, capsys, text, msg):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    code, _, err = _run_exit(capsys, "--scenario", str(p), "--out", str(tmp_path / "o"), "--no-animation")
    assert code == 2 and msg in err, err
    assert err.startswith("homenav: error: ") and err.count("\n") == 1, err
    assert not (tmp_path / "o").exists()


def test_out_path_that_is_a_file_is_refused(tmp_path, capsys):
    f = tmp_path / "o"
    f.write_text("mine")
    code, _, err = _run(capsys, "--out", str(f), "--no-animation", "--time-limit", "1", "--force")
    assert code == 2 and "not a folder" in err and f.read_text() == "mine"


def test_yaml_and_toml_scenarios_through_the_cli(tmp_path, capsys):
    (tmp_path / "a.yaml").write_text(
        "name: mine\nmap: home\nstart: [0.5, 0.5]\ngoal: [7.5, 7.1]\nseed: 3\n"
        "obstacles:\n  - {start: [0.6, 2.1], end: [4.0, 2.1], radius_m: 0.2, speed_mps: [0.5, 1.0]}\n"
        "strategy: {name: look-ahead, base_distance_m: 1.5}\npolicy: fixed\nlimits: {time_s: 8}\n")
    (tmp_path / "a.toml").write_text(
        'name = "mine"\nmap = "home"\nstart = [0.5, 0.5]\ngoal = [7.5, 7.1]\nseed = 3\npolicy = "fixed"\n'
        'strategy = {name = "look-ahead", base_distance_m = 1.5}\n[limits]\ntime_s = 8\n'
        '[[obstacles]]\nstart = [0.6, 2.1]\nend = [4.0, 2.1]\nradius_m = 0.2\nspeed_mps = [0.5, 1.0]\n')
    objs = []
    for name in ("a.yaml", "a.toml"):
        code, stdout, _ = _run(capsys, "--scenario", str(tmp_path / name), "--json", "--no-animation",
                               "--out", str(tmp_path / name.replace(".", "_")))
        assert code == 0
        obj = json.loads(stdout)
        obj.pop("output_dir"), obj.pop("plan_time_s")
        objs.append(obj)
        rec = json.loads((tmp_path / name.replace(".", "_") / "metrics.json").read_text())
        assert rec["scenario"]["strategy"] == {"name": "look-ahead", "base_distance_m": 1.5}
        assert rec["scenario"]["seed"] == 3 and len(rec["scenario"]["obstacles"]) == 1
    assert objs[0] == objs[1] and objs[0]["seed"] == 3 and objs[0]["policy"] == "fixed"
    # the file's values are what ran: same as the same scenario built in Python
    from homenav.sim import load_scenario

    m = run_episode(load_scenario(tmp_path / "a.yaml")).metrics.as_dict()
    assert {k: m[k] for k in KEYS} == {k: objs[0][k] for k in KEYS}


def test_trajectory_figure_draws_the_raw_map_not_the_planning_grid():
    from matplotlib.colors import to_rgba

    from homenav.plotting.navigation import trajectory_figure
    from homenav.plotting.style import COLORS

    s = Scenario(time_limit_s=2.0, policy="fixed")
    r = run_episode(s)
    grid = s.load_grid()
    inflated = grid.inflated(s.inflation_m)
    assert (inflated.occupied & ~grid.occupied).any()
    fig = trajectory_figure(grid, [r])
    img = fig.axes[0].images[0].get_array()
    free = np.all(np.isclose(img, to_rgba(COLORS["free"])), axis=-1)
    assert np.array_equal(free, ~grid.occupied)
    labels = fig.legends[0].get_texts()
    assert {"global path", "jump points", "obstacle paths", "waypoints tracked", "start", "goal"} <= {
        t.get_text() for t in labels}


def test_view_limits_crop_unknown_space_only():
    from homenav.plotting.navigation import view_limits

    s = Scenario(time_limit_s=1.0, policy="fixed")
    r = run_episode(s)
    assert view_limits(s.load_grid(), [r]) == s.load_grid().extent_m()  # the home map: whole map
    occ = np.ones((100, 100), dtype=bool)
    occ[40:60, 40:60] = False  # a 2 m explored square in a 10 m map of unknown
    from homenav.maps import GridMap

    g = GridMap(occ, 0.1)
    s2 = Scenario(map="home", start_xy_m=(4.5, 4.5), goal_xy_m=(5.5, 5.5), obstacles=())
    fake = dataclasses.replace(r, scenario=s2, trajectory_xy_m=np.array([[4.5, 4.5], [5.0, 5.2]]),
                               path_xy_m=np.array([[4.5, 4.5], [5.5, 5.5]]))
    assert view_limits(g, [fake], pad_m=0.5) == pytest.approx((3.5, 6.5, 3.5, 6.5))


def test_bad_scenario_file_names_the_key(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text('map = "home"\n[limits]\ntime_s = -1\n')
    code, _, err = _run(capsys, "--scenario", str(p), "--out", str(tmp_path / "o"))
    assert code == 2 and "key 'limits.time_s'" in err and "s.toml" in err


def test_a_writer_failing_mid_file_leaves_no_half_written_file(tmp_path, capsys, monkeypatch):
    """The figure writer puts bytes on disk and then fails: neither the target nor the temporary
    file may remain, and an earlier complete file under that name is kept."""
    from matplotlib.figure import Figure

    def half_then_boom(self, fname, *a, **k):
        with open(fname, "wb") as fh:
            fh.write(b"\x89PNG half")
        raise OSError("disk full")

    out = tmp_path / "o"
    out.mkdir()
    (out / "trajectory.png").write_bytes(b"old complete file")
    monkeypatch.setattr(Figure, "savefig", half_then_boom)
    code = main(["navigate", "--out", str(out), "--no-animation", "--time-limit", "1", "--force"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("homenav: error: ") and err.count("\n") == 1
    assert "disk full" in err and f"{out}/trajectory.png" in err  # the final name, not a staging one
    assert (out / "trajectory.png").read_bytes() == b"old complete file"
    assert sorted(os.listdir(out)) == ["trajectory.png"]


def test_a_failing_csv_writer_leaves_no_partial_csv(tmp_path, capsys, monkeypatch):
    import homenav.fileio as fileio

    real_open = open

    class Half:
        def __init__(self, fh):
            self.fh = fh

        def write(self, text):
            self.fh.write(text[: len(text) // 2])
            raise OSError("disk full")

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return self.fh.__exit__(*exc)

        def __getattr__(self, name):
            return getattr(self.fh, name)

    def half_open(path, mode="r", **kw):
        fh = real_open(path, mode, **kw)
        return Half(fh) if str(path).endswith(".tmp") and "steps" in os.path.basename(path) else fh

    monkeypatch.setattr(fileio, "open", half_open, raising=False)
    out = tmp_path / "o"
    code = main(["navigate", "--out", str(out), "--no-animation", "--time-limit", "1"])
    err = capsys.readouterr().err
    assert code == 2 and "disk full" in err and err.count("\n") == 1
    names = os.listdir(out)
    assert "steps.csv" not in names and not [f for f in names if f.startswith(".")]


# --------------------------------------------------------- third-party maps
REAL = [
    ("ros/turtlebot3_world/map.yaml", (-2.0, -0.5), (1.8, 0.5)),
    ("ros/aws_small_house/map.yaml", (-3.0, 1.0), (2.0, 2.5)),
    ("houseexpo/json/0a1b29dba355df2ab02630133187bfab.json", (3.0, 3.0), (9.0, 8.0)),
]


@pytest.mark.shared_data
@pytest.mark.parametrize("rel, start, goal", REAL, ids=["turtlebot3_world", "aws_small_house", "houseexpo"])
def test_navigation_on_real_maps(shared_data, rel, start, goal):
    s = Scenario(name=rel, map=str(shared_data / rel), start_xy_m=start, goal_xy_m=goal, obstacles=(),
                 policy="fixed", time_limit_s=30.0)
    r = run_episode(s)
    m = r.metrics
    assert m.plan_found and m.plan_length_m > 0
    # No moving obstacles: the default DWA (docs/dwa_study.md) must get there, never touching a wall.
    assert m.outcome == "reached", m.reason
    assert m.clearance_min_m > 0
    assert m.path_length_m <= s.robot.v_max_mps * m.navigation_time_s + 1e-9
    assert m.final_goal_distance_m <= s.goal_tolerance_m
