"""The navigation benchmark (homenav evaluate): pairs, pairs files, the failure taxonomy, the CLI."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.cli import main
from homenav.errors import InvalidParameterError, MapFormatError, QueryError
from homenav.experiments import evaluate as ev
from homenav.maps import GridMap, load_builtin
from homenav.search.cost_to_go import cost_to_go
from homenav.sim.diagnosis import CAUSES, diagnose
from homenav.tasks.maps import MapEntry, expand_maps, load_grid
from homenav.tasks.pairs import (
    NavPair,
    check_pair_on_map,
    format_pairs,
    read_pairs,
    sample_pairs,
)
from homenav.tasks.task import CROSSING_HALF_LENGTH_M, Task, entry_pairs, scenario_of

HOME = load_builtin("home").grid


# ------------------------------------------------------------------ pairs
def test_pairs_are_seeded_connected_free_and_apart():
    a = sample_pairs(HOME, 12, seed=3, inflation_m=0.15, map_spec="home")
    b = sample_pairs(HOME, 12, seed=3, inflation_m=0.15, map_spec="home")
    assert a == b and len(a) == 12
    assert a != sample_pairs(HOME, 12, seed=4, inflation_m=0.15)
    plan = HOME.inflated(0.15)
    for p in a:
        assert p.distance_m >= 1.0
        s, g = (tuple(HOME.world_to_cell(xy)) for xy in (p.start_xy_m, p.goal_xy_m))
        assert not plan.occupied[s] and not plan.occupied[g]
        # connected as planned: the goal has a finite cost-to-go from the start
        assert math.isfinite(cost_to_go(plan, g)[s])


def test_pairs_include_cells_exactly_one_radius_from_a_wall():
    # on a 0.1 m grid the first free planning cell centre sits 0.15 m from the wall: such starts
    # must be drawn (they are where the landed robot never moved)
    occ = np.zeros((30, 30), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    g = GridMap(occ, 0.1)
    pairs = sample_pairs(g, 200, seed=0, inflation_m=0.15)
    ends = np.array([p.start_xy_m for p in pairs] + [p.goal_xy_m for p in pairs])
    edge = np.minimum.reduce([ends[:, 0] - 0.1, 2.9 - ends[:, 0], ends[:, 1] - 0.1, 2.9 - ends[:, 1]])
    assert np.isclose(edge, 0.15).any() and edge.min() >= 0.15 - 1e-9


_coord = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["home", "a/b.yaml", "m,1.map"]), _coord, _coord, _coord, _coord),
                min_size=1, max_size=8))
def test_pairs_file_round_trip_is_bit_identical(tmp_path_factory, rows):
    pairs = [NavPair(m, (a, b), (c, d)) for m, a, b, c, d in rows]
    p = tmp_path_factory.mktemp("pairs") / "pairs.csv"
    p.write_text(format_pairs(pairs))
    assert read_pairs(p) == pairs


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(_coord, _coord, _coord, _coord, st.integers(0, 2**62)), min_size=1, max_size=5))
def test_pairs_file_with_seeds_round_trip(tmp_path_factory, rows):
    pairs = [NavPair("layout:3", (a, b), (c, d), seed) for a, b, c, d, seed in rows]
    p = tmp_path_factory.mktemp("pairs") / "pairs.csv"
    p.write_text(format_pairs(pairs))
    assert p.read_text().splitlines()[0].endswith(",seed") and read_pairs(p) == pairs


def test_pairs_with_and_without_seeds_are_not_written_together():
    with pytest.raises(InvalidParameterError, match="some have a seed"):
        format_pairs([NavPair("home", (0, 0), (1, 1), 3), NavPair("home", (0, 0), (1, 1))])
    with pytest.raises(InvalidParameterError, match=r"seed must be an integer in \[0, "):
        NavPair("home", (0, 0), (1, 1), -1)


@pytest.mark.parametrize("text, msg", [
    ("", "no header"),
    ("map,x\n", "line 1: expected the header"),
    ("map,start_x_m,start_y_m,goal_x_m,goal_y_m\nhome,1,2,3\n", "line 2: expected 5 fields"),
    ("map,start_x_m,start_y_m,goal_x_m,goal_y_m\n# a comment\nhome,1,2,3,x\n", "line 3: goal_y_m 'x' is not"),
    ("map,start_x_m,start_y_m,goal_x_m,goal_y_m\nhome,1,nan,3,4\n", "line 2: start_y_m 'nan' is not finite"),
    ("map,start_x_m,start_y_m,goal_x_m,goal_y_m\n,1,2,3,4\n", "line 2: empty map field"),
    ("map,start_x_m,start_y_m,goal_x_m,goal_y_m\n", "no pairs"),
    ("map,start_x_m,start_y_m,goal_x_m,goal_y_m,seed\nhome,1,2,3,4\n", "line 2: expected 6 fields"),
    ("map,start_x_m,start_y_m,goal_x_m,goal_y_m,seed\nhome,1,2,3,4,-1\n", "line 2: seed '-1' is not an"),
    ("map,start_x_m,start_y_m,goal_x_m,goal_y_m,seed\nhome,1,2,3,4,2.5\n", "line 2: seed '2.5' is not an"),
])
def test_malformed_pairs_file_names_file_and_line(tmp_path, text, msg):
    p = tmp_path / "pairs.csv"
    p.write_text(text)
    with pytest.raises(MapFormatError, match=msg) as e:
        read_pairs(p)
    assert "pairs.csv" in str(e.value)


def test_pair_outside_the_map_or_in_a_wall_is_refused_naming_where():
    with pytest.raises(QueryError, match="f.csv, line 3: start .* is outside map"):
        check_pair_on_map(NavPair("home", (-1.0, 0.5), (7.5, 7.1)), HOME, "f.csv, line 3")
    wall = HOME.cell_to_world(np.argwhere(HOME.occupied)[0])
    with pytest.raises(QueryError, match="goal .* is in a wall"):
        check_pair_on_map(NavPair("home", (0.5, 0.5), tuple(wall)), HOME, "f.csv, line 2")


def test_bad_pair_counts_and_a_map_without_two_connected_cells():
    with pytest.raises(InvalidParameterError, match="integer >= 1"):
        sample_pairs(HOME, 0, seed=0, inflation_m=0.15)
    with pytest.raises(InvalidParameterError, match="seed"):
        sample_pairs(HOME, 1, seed=-1, inflation_m=0.15)
    tiny = GridMap(np.ones((5, 5), dtype=bool) & ~np.eye(5, dtype=bool), 0.2)  # diagonal cells only
    with pytest.raises(QueryError, match="no two connected free cells"):
        sample_pairs(tiny, 1, seed=0, inflation_m=0.15)


# ------------------------------------------------------------------ diagnosis
def _trace(n: int, dt: float = 0.1):
    return np.arange(n) * dt


def test_diagnosis_of_each_cause():
    t = _trace(601)
    still = np.zeros((601, 2)) + 1.0
    gd = np.full(601, 5.0)
    d = diagnose("timeout", "", t, still, gd)
    assert d.cause == "stall" and d.t_s == 0.0 and "5.00 m to go" in d.detail
    # back and forth: 0.1 m steps, never closer to the goal
    zig = np.stack([1.0 + 0.1 * (np.arange(601) % 2), np.ones(601)], axis=1)
    assert diagnose("timeout", "", t, zig, gd).cause == "oscillation"
    # still getting closer in the last 10 s
    closer = np.linspace(10.0, 2.0, 601)
    line = np.stack([np.linspace(0, 8, 601), np.zeros(601)], axis=1)
    assert diagnose("timeout", "", t, line, closer).cause == "timeout-progressing"
    # progress (3 m in 20 s), then stuck at (3, 0): the stall dates from the last pose still
    # min_progress_m (0.3) short of the best reached, 0.015 m per step before the end of the ramp
    gd2 = np.concatenate([np.linspace(8.0, 5.0, 201), np.full(400, 5.0)])
    ramp = np.stack([np.linspace(0, 3, 201), np.zeros(201)], 1)
    xy2 = np.concatenate([ramp, np.tile([[3.0, 0.0]], (400, 1))])
    d2 = diagnose("timeout", "", t, xy2, gd2)
    assert d2.cause == "stall" and d2.t_s == pytest.approx(20.0 - 0.3 / 0.015 * 0.1 + 0.1)
    assert d2.x_m == pytest.approx(3.0 * 181 / 200)
    hit = "robot hit moving obstacle 1 at ..."
    assert diagnose("collision", hit, t, still, gd).cause == "mover-collision"
    assert diagnose("collision", "robot hit a wall near ...", t, still, gd).cause == "wall-collision"
    assert diagnose("collision", "x", t, still, gd, collision_kind="mover").cause == "mover-collision"
    assert diagnose("reached", "", t, still, gd).cause == "reached"
    assert diagnose("no-path", "goal unreachable", t[:1], still[:1], gd[:1]).cause == "no-path"
    assert set(CAUSES) >= {"stall", "oscillation", "wall-collision", "mover-collision", "timeout-progressing",
                           "no-path", "refused"}


def test_wilson_interval_known_values():
    lo, hi = ev.wilson_interval(99, 100)
    assert (round(lo, 4), round(hi, 4)) == (0.9455, 0.9982)
    assert ev.wilson_interval(0, 10)[0] == 0.0 and ev.wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert all(math.isnan(v) for v in ev.wilson_interval(0, 0))


# ------------------------------------------------------------------ CLI
def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("argv, msg", [
    (["--map", "home", "--pairs", "0"], "--pairs must be an integer in [1, 100000], got 0"),
    (["--map", "home", "--pairs", "-3"], "--pairs must be an integer in [1, 100000], got -3"),
    (["--map", "home", "--pairs", "100001"], "--pairs must be an integer in [1, 100000], got 100001"),
    (["--map", "home", "--time-limit", "3601"], "--time-limit must be in (0, 3600] s, got 3601"),
    (["--map", "home", "--seed", str(2**64)], "--seed must be an integer in [0, 18446744073709551615]"),
    (["--map", "home", "--config", "papr"], "valid configuration names: default, paper"),
    (["--map", "home", "--policy", "fuzy"], "valid policy names: fixed, fuzzy, pso"),
    (["--map", "nope.yaml"], "no such file"),
    (["--map", "layouts:5-2"], "empty range"),
    (["--map", "home", "--time-limit", "nan"], "--time-limit"),
    (["--map", "home", "--workers", "0"], "--workers must be an integer in [1, "),
    (["--map", "home", "--workers", "100000"], "(set HOMENAV_MAX_WORKERS to raise the limit)"),
    (["--map", "home", "--unknown", "maybe"], "--unknown must be free or occupied"),
    ([], "give --map"),
])
def test_evaluate_bad_input_one_line_exit_2(tmp_path, capsys, argv, msg):
    code, _, err = _run(capsys, "evaluate", *argv, "--out", str(tmp_path / "o"))
    assert code == 2 and err.count("\n") == 1 and err.startswith("homenav: error:") and msg in err


def test_evaluate_map_without_two_connected_cells(tmp_path, capsys):
    occ = np.ones((6, 6), dtype=bool)
    occ[2, 2] = False
    from homenav.maps import write_map

    write_map(tmp_path / "one.map", GridMap(occ, 1.0))
    code, _, err = _run(capsys, "evaluate", "--map", str(tmp_path / "one.map"), "--out", str(tmp_path / "o"))
    assert code == 2 and "no two connected free cells" in err


def test_evaluate_runs_writes_files_and_reruns_the_same_pairs(tmp_path, capsys):
    out = tmp_path / "e"
    code, text, _ = _run(capsys, "evaluate", "--map", "home", "--pairs", "2", "--seed", "5",
                         "--config", "paper", "--time-limit", "4", "--out", str(out))
    assert code == 0 and "| home | paper | fuzzy |" in text
    names = {p.name for p in out.iterdir()}
    assert {"episodes.csv", "summary.md", "summary.csv", "pairs.csv"} <= names
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    assert len(rows) == 2 and all(r["cause"] in CAUSES for r in rows)
    # a 4 s limit cannot reach any of these goals: every failure gets its figure
    n_failed = sum(r["cause"] != "reached" for r in rows)
    assert n_failed and len(list((out / "failures").glob("*.png"))) == n_failed
    # ... and its viewer page, the cause in its title
    pages = sorted((out / "failures").glob("*.html"))
    assert len(pages) == n_failed
    assert all(any(c in p.read_text(encoding="utf-8")[:4000] for c in CAUSES) for p in pages)
    out2 = tmp_path / "e2"
    code, _, _ = _run(capsys, "evaluate", "--pairs-file", str(out / "pairs.csv"), "--config", "paper",
                      "--time-limit", "4", "--out", str(out2), "--no-figures")
    rows2 = list(csv.DictReader((out2 / "episodes.csv").open()))
    keys = ("start_x_m", "start_y_m", "goal_x_m", "goal_y_m", "cause", "time_s", "travelled_m")
    assert code == 0 and [[r[k] for k in keys] for r in rows] == [[r[k] for k in keys] for r in rows2]


def test_one_row_of_pairs_csv_alone_replays_its_episode_with_movers(tmp_path, capsys):
    # the episode's seed places its movers; pairs.csv carries it, so a failing row can be rerun
    # alone (it used to get --seed plus its new index, 0: other movers, another episode)
    out = tmp_path / "e"
    args = ("--obstacles", "2", "--config", "paper", "--policy", "fixed", "--time-limit", "8", "--no-figures")
    code, _, _ = _run(capsys, "evaluate", "--map", "home", "--pairs", "3", "--seed", "11", *args,
                      "--out", str(out))
    assert code == 0
    lines = (out / "pairs.csv").read_text().splitlines()
    assert lines[0].endswith(",seed") and [ln.rsplit(",", 1)[1] for ln in lines[1:]] == ["11", "12", "13"]
    (tmp_path / "last.csv").write_text(lines[0] + "\n" + lines[-1] + "\n")
    code, _, _ = _run(capsys, "evaluate", "--pairs-file", str(tmp_path / "last.csv"), *args,
                      "--out", str(tmp_path / "r"))
    full = list(csv.DictReader((out / "episodes.csv").open()))[-1]
    alone = next(csv.DictReader((tmp_path / "r" / "episodes.csv").open()))
    keys = ("seed", "movers_placed", "cause", "cause_t_s", "time_s", "travelled_m", "clearance_min_m")
    assert code == 0 and [alone[k] for k in keys] == [full[k] for k in keys]


def test_evaluate_pairs_file_with_a_point_in_a_wall_names_the_line(tmp_path, capsys):
    wall = HOME.cell_to_world(np.argwhere(HOME.occupied)[0])
    p = tmp_path / "p.csv"
    p.write_text(format_pairs([NavPair("home", (0.5, 0.5), (7.5, 7.1)),
                               NavPair("home", tuple(wall), (7.5, 7.1))]))
    code, _, err = _run(capsys, "evaluate", "--pairs-file", str(p), "--out", str(tmp_path / "o"))
    assert code == 2 and "p.csv, line 3: start" in err and "in a wall" in err


@pytest.mark.parametrize("spec", ["layout:x", "layout:-5", "layout:"])
def test_evaluate_pairs_file_with_a_malformed_layout_name_is_one_error(tmp_path, capsys, spec):
    # it was a bare ValueError from int() (or from numpy's seeding, for a negative seed)
    p = tmp_path / "p.csv"
    p.write_text(f"map,start_x_m,start_y_m,goal_x_m,goal_y_m,seed\n{spec},1,1,2,2,0\n")
    code, _, err = _run(capsys, "evaluate", "--pairs-file", str(p), "--out", str(tmp_path / "o"))
    assert code == 2 and err.count("\n") == 1 and "expected layout:SEED" in err


def test_evaluate_runs_the_pairs_of_every_pairs_file_given(tmp_path, capsys):
    # --pairs-file repeated: the files' pairs one after another (it used to keep only the last)
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text(format_pairs([NavPair("home", (0.5, 0.5), (1.5, 0.5))]))
    b.write_text(format_pairs([NavPair("home", (0.5, 0.5), (0.5, 1.5)),
                               NavPair("home", (1.5, 0.5), (0.5, 0.5))]))
    out = tmp_path / "o"
    code, _, _ = _run(capsys, "evaluate", "--pairs-file", str(a), "--pairs-file", str(b), "--config", "paper",
                      "--policy", "fixed", "--time-limit", "1", "--no-figures", "--out", str(out))
    rows = list(csv.DictReader((out / "episodes.csv").open()))
    starts_goals = [(float(r["start_x_m"]), float(r["start_y_m"]), float(r["goal_x_m"]), float(r["goal_y_m"]))
                    for r in rows]
    assert code == 0
    assert starts_goals == [(0.5, 0.5, 1.5, 0.5), (0.5, 0.5, 0.5, 1.5), (1.5, 0.5, 0.5, 0.5)]


def test_expand_maps_names():
    entries = expand_maps(["home", "paper", "layouts:3", "layouts:7-8"])
    assert [e.group for e in entries] == ["home", "paper"] + ["layouts"] * 5
    assert [e.spec for e in entries[2:]] == ["layout:0", "layout:1", "layout:2", "layout:7", "layout:8"]
    with pytest.raises(InvalidParameterError, match="layouts:N, layouts:A-B"):
        expand_maps(["layouts:x"])


def test_crossing_movers_cross_the_path_on_long_enough_lanes():
    entry = MapEntry("layout:3", "layout-3", "layouts")
    grid = load_grid(entry.spec)
    (pair,) = entry_pairs(entry, grid, 1, 0, 0.15)
    s = scenario_of(Task(entry, 0, pair, 0, "paper", "fuzzy", 2, None))
    assert 1 <= len(s.obstacles) <= 2
    for o in s.obstacles:
        assert o.length_m >= 2 * CROSSING_HALF_LENGTH_M[0] - 1e-9
    s.validate()  # endpoints clear of walls, none on the robot's start


def test_evaluate_unknown_free_opens_a_ros_maps_unknown_cells(tmp_path, capsys):
    """A ROS map whose two free rooms are joined only through unknown cells: no two connected free
    cells with unknown = occupied (the default), pairs across both rooms with --unknown free."""
    from homenav.maps.ros import write_ros_map

    occ = np.zeros((12, 24), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    unknown = np.zeros_like(occ)
    unknown[1:-1, 11:13] = True  # the band between the rooms (x 1.1-1.3 m)
    write_ros_map(tmp_path / "m.yaml", GridMap(occ | unknown, 0.1, unknown=unknown))
    code, _, err = _run(capsys, "evaluate", "--map", str(tmp_path / "m.yaml"), "--pairs", "3",
                        "--config", "paper", "--time-limit", "1", "--out", str(tmp_path / "a"))
    assert code == 0, err
    rows = list(csv.DictReader((tmp_path / "a" / "pairs.csv").open()))
    # without the band each pair stays in one room
    assert all((float(r["start_x_m"]) < 1.1) == (float(r["goal_x_m"]) < 1.1) for r in rows)
    code, _, err = _run(capsys, "evaluate", "--map", str(tmp_path / "m.yaml"), "--pairs", "12",
                        "--unknown", "free", "--config", "paper", "--time-limit", "1", "--out",
                        str(tmp_path / "b"))
    assert code == 0, err
    rows = list(csv.DictReader((tmp_path / "b" / "pairs.csv").open()))
    assert any((float(r["start_x_m"]) < 1.1) != (float(r["goal_x_m"]) < 1.1) for r in rows)
