"""Global paths out in metres: plan --out, navigate's plan.json / path.csv, --bag; JSON units."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from homenav.cli import main
from homenav.errors import InvalidParameterError, MapFormatError
from homenav.maps import load_builtin
from homenav.pathio import path_document, path_poses, read_path, write_path
from homenav.search import make_planner


def _home_query():
    b = load_builtin("home")
    g = b.grid
    return (
        g,
        tuple(int(v) for v in g.world_to_cell(b.start_xy_m)),
        tuple(int(v) for v in g.world_to_cell(b.goal_xy_m)),
    )


@pytest.mark.parametrize("suffix", [".json", ".csv"])
def test_plan_out_writes_the_path_in_metres(tmp_path, capsys, suffix):
    f = tmp_path / f"path{suffix}"
    assert main(["plan", "--map", "home", "--planner", "jps", "--out", str(f)]) == 0
    assert f"wrote {f}" in capsys.readouterr().out
    grid, s, t = _home_query()
    res = make_planner("jps").plan(grid, s, t)
    xy = grid.cell_to_world(res.path)
    poses = read_path(f)
    np.testing.assert_array_equal(poses[:, :2], xy)
    d = np.diff(xy, axis=0)
    np.testing.assert_allclose(poses[:-1, 2], np.arctan2(d[:, 1], d[:, 0]))
    assert poses[-1, 2] == poses[-2, 2]
    if suffix == ".json":
        doc = json.loads(f.read_text())
        assert doc["header"] == {"frame_id": "map"} and doc["units"] == {"x": "m", "y": "m", "yaw": "rad"}
        assert doc["planner"] == "jps" and doc["point_kind"] == "jump points"
        assert doc["length_m"] == pytest.approx(res.length_m) and doc["cost_cells"] == pytest.approx(
            res.cost_cells
        )
        assert doc["jump_points"] == len(res.jump_points) == len(doc["jump_points_xy_m"])
        np.testing.assert_array_equal(doc["jump_points_xy_m"], grid.cell_to_world(res.jump_points))
    else:
        assert f.read_text().splitlines()[0] == "x_m,y_m,yaw_rad"


def test_plan_json_names_its_units(capsys):
    assert main(["plan", "--map", "home", "--planner", "dijkstra", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    grid, s, t = _home_query()
    assert obj["start_cell"] == [s[1], s[0]] and obj["goal_cell"] == [t[1], t[0]]
    assert obj["start_xy_m"] == grid.cell_to_world(s).tolist()
    assert "cost" not in obj and obj["cost_cells"] == pytest.approx(obj["length_m"] / grid.resolution_m)
    # jump_points is a count, as in the table and metrics.json; the points in cells and metres
    assert obj["jump_points"] == len(obj["jump_points_cells"]) == len(obj["jump_points_xy_m"])
    assert obj["point_kind"] == "turning points"
    cells = np.array(obj["jump_points_cells"])[:, ::-1]
    np.testing.assert_array_equal(grid.cell_to_world(cells), obj["jump_points_xy_m"])


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["--out", "p.txt"], "use a .json or .csv"),
        (["--compare", "jps,astar", "--out", "p.json"], "one planner"),
        (["--scen", "x.scen", "--out", "p.json"], "--out cannot be combined with --scen"),
    ],
)
def test_plan_out_bad_input(tmp_path, capsys, monkeypatch, argv, msg):
    monkeypatch.chdir(tmp_path)
    assert main(["plan", "--map", "home", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("homenav: error:") and msg in err[0]


def test_navigate_writes_plan_json_and_path_csv_and_a_bag(tmp_path, capsys):
    pytest.importorskip("rosbags", reason="the ros extra is not installed: pip install -e '.[ros]'")
    from homenav.rosbag import read_bag, read_bag_map

    out = tmp_path / "o"
    assert (
        main(["navigate", "--out", str(out), "--no-animation", "--time-limit", "3", "--bag", "--json"]) == 0
    )
    metrics = json.loads(capsys.readouterr().out)
    doc = json.loads((out / "plan.json").read_text())
    rec = json.loads((out / "metrics.json").read_text())
    assert doc["jump_points"] == rec["metrics"]["jump_points"] == metrics["jump_points"]
    assert doc["poses"][0]["x"] == 0.5 and doc["poses"][-1]["y"] == 7.1  # the exact start and goal
    np.testing.assert_array_equal(read_path(out / "plan.json"), read_path(out / "path.csv"))
    msgs = read_bag(out / "episode", ["/cmd_vel", "/plan"])
    assert len(msgs["/cmd_vel"]) == metrics["steps"] == 30
    ((_, plan),) = msgs["/plan"]
    assert [(p.pose.position.x, p.pose.position.y) for p in plan.poses] == [
        (q["x"], q["y"]) for q in doc["poses"]
    ]
    assert read_bag_map(out / "episode").shape == (40, 40)
    # again into the same folder with --force: the bag is replaced
    assert (
        main(["navigate", "--out", str(out), "--no-animation", "--time-limit", "1", "--bag", "--force"]) == 0
    )
    assert len(read_bag(out / "episode", ["/cmd_vel"])["/cmd_vel"]) == 10


def test_path_files_round_trip_and_refuse_bad_ones(tmp_path):
    xy = [(0.0, 0.0), (1.0, 1.0), (1.0, 2.5)]
    for name in ("a.json", "a.csv"):
        p = write_path(tmp_path / name, xy)
        np.testing.assert_array_equal(read_path(p), path_poses(xy))
    assert path_poses(xy)[0, 2] == pytest.approx(math.pi / 4)
    assert path_document([])["poses"] == []
    with pytest.raises(InvalidParameterError, match="suffix"):
        write_path(tmp_path / "a.txt", xy)
    (tmp_path / "bad.csv").write_text("x_m,y_m,yaw_rad\n1,2,x\n")
    with pytest.raises(MapFormatError, match="line 2"):
        read_path(tmp_path / "bad.csv")
    (tmp_path / "bad.json").write_text('{"poses": [{"x": 1}]}')
    with pytest.raises(MapFormatError, match="poses"):
        read_path(tmp_path / "bad.json")
    with pytest.raises(MapFormatError, match="not found"):
        read_path(tmp_path / "none.csv")


def test_navigate_bag_without_the_extra_is_one_line_error(tmp_path, capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "rosbags", None)
    argv = ["navigate", "--out", str(tmp_path / "o"), "--no-animation", "--time-limit", "1", "--bag"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["homenav: error: --bag needs rosbags: pip install 'homenav[ros]'"]
    assert not (tmp_path / "o").exists()  # refused before the episode ran
