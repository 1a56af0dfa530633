"""homenav navigate end to end, bad input, and navigation on third-party maps. Runtime: ~30 s."""

from __future__ import annotations

import json
import os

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
    assert names == ["metrics.json", "steps.csv", "trajectory.png", "velocity.png", "weights.png"]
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
    assert not [f for f in files if f.startswith(".")]  # no temporary files left


def test_parse_compare():
    assert parse_compare(["strategy=a,b", "policy=x,policy=y"]) == [
        [("strategy", "a"), ("strategy", "b")], [("policy", "x"), ("policy", "y")]]
    with pytest.raises(InvalidParameterError, match="unknown key 'speed'"):
        parse_compare(["speed=1,2"])
    with pytest.raises(InvalidParameterError, match="KEY=V1,V2"):
        parse_compare(["look-ahead"])


@pytest.mark.parametrize("argv, msg", [
    (["--strategy", "greedy"], "valid waypoint strategys: all-jump-points, fixed-interval, look-ahead"),
    (["--planner", "rrt"], "adaptive-jps"),
    (["--policy", "neural"], "fixed, fuzzy, pso"),
    (["--start", "0.1,0.1"], "in an obstacle"),
    (["--goal", "20,1"], "outside the map"),
    (["--time-limit", "0"], "time_limit_s must be > 0"),
    (["--compare", "policy=fixed,neural"], "fixed, fuzzy, pso"),
    (["--scenario", "missing.yaml"], "not found"),
    (["--map", "nowhere"], "unknown map"),
])
def test_bad_input_exits_2_with_a_message(tmp_path, capsys, argv, msg):
    code, _, err = _run(capsys, *argv, "--out", str(tmp_path / "o"), "--no-animation")
    assert code == 2 and msg in err
    assert not (tmp_path / "o").exists()


def test_bad_scenario_file_names_the_key(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text('map = "home"\n[limits]\ntime_s = -1\n')
    code, _, err = _run(capsys, "--scenario", str(p), "--out", str(tmp_path / "o"))
    assert code == 2 and "key 'limits.time_s'" in err and "s.toml" in err


def test_a_failing_writer_leaves_no_half_written_file(tmp_path, capsys, monkeypatch):
    import homenav.cli.navigate as nav

    def boom(result):
        raise RuntimeError("disk full")

    monkeypatch.setattr(nav, "steps_csv", boom)
    out = tmp_path / "o"
    with pytest.raises(RuntimeError):
        main(["navigate", "--out", str(out), "--no-animation", "--time-limit", "1"])
    assert not (out / "steps.csv").exists() and not [f for f in os.listdir(out) if f.startswith(".")]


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
