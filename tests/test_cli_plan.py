"""``homenav plan``: tables, JSON, scenario files, figures and user errors, through homenav.cli.main.

Scenario fixtures are written per test: a small map and a ``.scen`` whose optimal lengths come from
an independent brute-force Dijkstra in this file (no corner cutting), with one line deliberately
wrong so that the match count is checked, not assumed. Runtime: a few seconds (plots dominate).
"""

from __future__ import annotations

import heapq
import json
import math
import warnings

import numpy as np
import pytest

from homenav.cli import main

SQ2 = math.sqrt(2.0)

TINY = [
    "..........",
    ".@@@@@@...",
    "......@...",
    ".@@@..@.@.",
    ".@....@.@.",
    ".@.@@@@.@.",
    "........@.",
    "@@@@.@@@@.",
]


def oracle_cost(occ: np.ndarray, start, goal) -> float:
    """Brute-force Dijkstra over the 8-grid, no corner cutting (the Moving AI rule)."""
    rows, cols = occ.shape
    dist = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if (r, c) == goal:
            return d
        if d > dist[(r, c)]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if dr == dc == 0:
                    continue
                nr, nc = r + dr, c + dc
                if not (0 <= nr < rows and 0 <= nc < cols) or occ[nr, nc]:
                    continue
                if dr and dc and (occ[r + dr, c] or occ[r, c + dc]):
                    continue
                nd = d + (SQ2 if dr and dc else 1.0)
                if nd < dist.get((nr, nc), math.inf):
                    dist[(nr, nc)] = nd
                    heapq.heappush(heap, (nd, (nr, nc)))
    return math.inf


def write_map(path, lines):
    header = f"type octile\nheight {len(lines)}\nwidth {len(lines[0])}\nmap\n"
    path.write_text(header + "\n".join(lines) + "\n")


# (x, y) pairs on TINY, Moving AI order (x = column, y = row)
TINY_QUERIES = [((0, 0), (9, 7)), ((2, 4), (7, 6)), ((0, 6), (4, 7)), ((3, 2), (3, 4)), ((9, 0), (0, 2))]


@pytest.fixture
def tiny_scen(tmp_path):
    """tmp/maps/tiny.map and tmp/tiny.map.scen whose map field is 'maps/tiny.map' (hog2 style)."""
    occ = np.array([[ch == "@" for ch in row] for row in TINY])
    (tmp_path / "maps").mkdir()
    write_map(tmp_path / "maps" / "tiny.map", TINY)
    # the scen sits beside a copy of the map named by the field's basename
    write_map(tmp_path / "tiny.map", TINY)
    lines = ["version 1"]
    optimal = []
    for i, ((sx, sy), (gx, gy)) in enumerate(TINY_QUERIES):
        opt = oracle_cost(occ, (sy, sx), (gy, gx))
        assert math.isfinite(opt)
        if i == 1:
            opt += 1.0  # a wrong optimal length: must not count as a match
        optimal.append(opt)
        lines.append(f"{int(opt // 4)}\tmaps/tiny.map\t10\t8\t{sx}\t{sy}\t{gx}\t{gy}\t{opt:.8f}")
    scen = tmp_path / "tiny.map.scen"
    scen.write_text("\n".join(lines) + "\n")
    return scen, optimal


def run_cli(capsys, *argv):
    rc = main(["plan", *argv])
    out, err = capsys.readouterr()
    return rc, out, err


# ----------------------------------------------------------------------------- one query
def test_default_query_prints_the_table(capsys):
    rc, out, err = run_cli(capsys)
    assert rc == 0, err
    lines = out.splitlines()
    header = next(ln for ln in lines if ln.startswith("planner"))
    for col in ("found", "cost cells", "length m", "expanded", "generated", "touched", "time ms",
                "jump points", "efficiency"):
        assert col in header
    row = next(ln for ln in lines if ln.startswith("adaptive-jps")).split()
    assert row[1] == "yes"
    cost, length = float(row[2]), float(row[3])
    assert length == pytest.approx(cost * 0.2, abs=0.01)  # home map: 0.2 m per cell
    assert 0 < float(row[-1]) <= 1.0


def test_json_query_reports_the_given_cells(capsys):
    from homenav.maps import load_builtin

    grid = load_builtin("home").grid
    rc, out, err = run_cli(capsys, "--start", "2,37", "--goal", "37,2", "--planner", "jps", "--json")
    assert rc == 0, err
    (obj,) = [json.loads(ln) for ln in out.splitlines()]
    assert obj["planner"] == "jps"
    assert obj["start_cell"] == [2, 37] and obj["goal_cell"] == [37, 2]
    assert obj["found"] is True
    assert obj["cost_cells"] == pytest.approx(oracle_cost(grid.occupied, (37, 2), (2, 37)), abs=1e-9)
    assert obj["jump_points_cells"][0] == [2, 37] and obj["jump_points_cells"][-1] == [37, 2]
    assert obj["jump_points"] == len(obj["jump_points_cells"]) == len(obj["jump_points_xy_m"])
    assert obj["time_s"] >= 0 and obj["expanded"] > 0


def test_map_file_and_planner_options(tmp_path, capsys):
    write_map(tmp_path / "tiny.map", TINY)
    occ = np.array([[ch == "@" for ch in row] for row in TINY])
    rc, out, err = run_cli(capsys, "--map", str(tmp_path / "tiny.map"), "--start", "0,0", "--goal", "9,7",
                           "--compare", "dijkstra,astar,weighted-astar", "--weight", "1.5", "--json")
    assert rc == 0, err
    objs = [json.loads(ln) for ln in out.splitlines()]
    assert [o["planner"] for o in objs] == ["dijkstra", "astar", "weighted-astar"]
    opt = oracle_cost(occ, (0, 0), (7, 9))
    assert objs[0]["cost_cells"] == pytest.approx(opt) and objs[1]["cost_cells"] == pytest.approx(opt)
    assert opt - 1e-9 <= objs[2]["cost_cells"] <= 1.5 * opt + 1e-9


def test_compare_prints_every_planner_and_plots(tmp_path, capsys):
    names = ["dijkstra", "astar-euclidean", "jps", "adaptive-jps"]
    fig = tmp_path / "out" / "fig5.png"
    rc, out, err = run_cli(capsys, "--compare", ",".join(names), "--alpha", "0.25", "--window", "5",
                           "--plot", str(fig))
    assert rc == 0, err
    rows = {ln.split()[0]: ln.split() for ln in out.splitlines() if ln.split() and ln.split()[0] in names}
    assert set(rows) == set(names)
    costs = {n: float(r[2]) for n, r in rows.items()}
    # the three optimal planners agree; the adaptive one is within its (1 + alpha) bound
    assert costs["dijkstra"] == pytest.approx(costs["jps"], abs=0.01)
    assert costs["astar-euclidean"] == pytest.approx(costs["jps"], abs=0.01)
    assert costs["jps"] - 0.01 <= costs["adaptive-jps"] <= 1.25 * costs["jps"] + 0.01
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and fig.stat().st_size > 5000
    assert sorted(p.name for p in fig.parent.iterdir()) == ["fig5.png"]  # no temporary left


def test_plot_single_planner_writes_png(tmp_path, capsys):
    fig = tmp_path / "plan.png"
    rc, out, err = run_cli(capsys, "--planner", "jps", "--plot", str(fig))
    assert rc == 0, err
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {fig}" in out


# ----------------------------------------------------------------------------- scenario files
def test_scen_summary_counts_matches(tiny_scen, capsys):
    scen, optimal = tiny_scen
    rc, out, err = run_cli(capsys, "--scen", str(scen), "--planner", "jps,dijkstra")
    assert rc == 0, err
    rows = {ln.split()[0]: ln.split() for ln in out.splitlines() if ln.split()[:1] in (["jps"], ["dijkstra"])}
    for name in ("jps", "dijkstra"):
        queries, matched, found = (int(v) for v in rows[name][1:4])
        assert (queries, matched, found) == (len(TINY_QUERIES), len(TINY_QUERIES) - 1, len(TINY_QUERIES))
    assert err == ""  # no progress bar when stderr is not a terminal


def test_scen_json_one_object_per_query(tiny_scen, capsys):
    scen, optimal = tiny_scen
    rc, out, err = run_cli(capsys, "--scen", str(scen), "--planner", "astar,adaptive-jps", "--json")
    assert rc == 0, err
    objs = [json.loads(ln) for ln in out.splitlines()]
    assert len(objs) == 2 * len(TINY_QUERIES)
    required = {"start_cell", "goal_cell", "planner", "cost_cells", "optimal_cells", "expanded", "time_s",
                "matches"}
    for o in objs:
        assert required <= set(o)
        assert isinstance(o["expanded"], int) and isinstance(o["time_s"], float)
    astar = [o for o in objs if o["planner"] == "astar"]
    assert [(tuple(o["start_cell"]), tuple(o["goal_cell"])) for o in astar] == TINY_QUERIES
    assert [o["optimal_cells"] for o in astar] == pytest.approx(optimal)
    assert [o["matches"] for o in astar] == [True, False, True, True, True]
    for o in objs:
        if o["planner"] == "adaptive-jps":
            true_opt = optimal[TINY_QUERIES.index((tuple(o["start_cell"]), tuple(o["goal_cell"])))]
            if TINY_QUERIES.index((tuple(o["start_cell"]), tuple(o["goal_cell"]))) == 1:
                true_opt -= 1.0
            assert o["cost_cells"] <= (1 + 0.25) * true_opt + 1e-9  # default alpha 0.25
    assert "queries" in err  # the summary goes to stderr so stdout stays JSON lines


def test_scen_sample_is_seeded(tiny_scen, capsys):
    scen, _ = tiny_scen

    def picked(seed):
        rc, out, err = run_cli(capsys, "--scen", str(scen), "--planner", "jps", "--sample", "3",
                               "--seed", str(seed), "--json")
        assert rc == 0, err
        return [tuple(json.loads(ln)["start_cell"]) for ln in out.splitlines()]

    a, b = picked(7), picked(7)
    assert a == b and len(a) == 3 and len(set(a)) == 3
    order = [q[0] for q in TINY_QUERIES]
    assert a == sorted(a, key=order.index)  # kept in file order


def test_scen_with_explicit_map(tiny_scen, capsys):
    scen, _ = tiny_scen
    (scen.parent / "tiny.map").unlink()
    rc, out, err = run_cli(capsys, "--scen", str(scen), "--planner", "jps")
    assert rc == 2 and "tiny.map" in err and "--map" in err
    rc, out, err = run_cli(capsys, "--scen", str(scen), "--map", str(scen.parent / "maps" / "tiny.map"))
    assert rc == 0, err


def test_scen_size_mismatch(tiny_scen, tmp_path, capsys):
    scen, _ = tiny_scen
    write_map(tmp_path / "other.map", ["...", "..."])
    rc, out, err = run_cli(capsys, "--scen", str(scen), "--map", str(tmp_path / "other.map"))
    assert rc == 2 and "does not match" in err and "line 2" in err


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--planner", "bfs"], "unknown planner 'bfs'"),
        (["--compare", "jps,nope"], "unknown planner 'nope'"),
        (["--start", "3"], "--start must be two integers X,Y"),
        (["--goal", "a,b"], "--goal must be two integers X,Y"),
        (["--start", "1,2,3"], "--start must be two integers X,Y"),
        (["--start", "0,0"], "is in an obstacle"),
        (["--goal", "40,5"], "outside the 40 x 40 map"),
        (["--map", "no_such_map"], "not a built-in map"),
        (["--plot", "fig.nope"], "unsupported image format"),
        (["--sample", "3"], "--sample needs --scen"),
        (["--planner", "jps", "--alpha", "0.2"], "--alpha does not apply to planner jps"),
        (["--alpha", "0.5"], "alpha must be in [0, 0.414214]"),
        (["--window", "4"], "window must be an odd positive integer"),
        (["--compare", "jps,astar", "--weight", "2"], "--weight does not apply"),
    ],
)
def test_user_errors_are_one_line(capsys, argv, needle):
    rc, out, err = run_cli(capsys, *argv)
    assert rc == 2
    assert err.startswith("homenav: error: ") and needle in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_unknown_planner_lists_the_valid_names(capsys):
    rc, out, err = run_cli(capsys, "--planner", "bfs")
    for name in ("dijkstra", "astar", "astar-euclidean", "weighted-astar", "jps", "adaptive-jps"):
        assert name in err


def test_scen_start_in_wall_names_the_line(tmp_path, capsys):
    write_map(tmp_path / "tiny.map", TINY)
    (tmp_path / "bad.scen").write_text("version 1\n0\ttiny.map\t10\t8\t0\t0\t9\t7\t12.0\n"
                                       "0\ttiny.map\t10\t8\t1\t1\t9\t7\t12.0\n")
    rc, out, err = run_cli(capsys, "--scen", str(tmp_path / "bad.scen"))
    assert rc == 2 and "line 3" in err and "obstacle" in err



def test_corner_cutting_flag_reaches_the_planner(tmp_path, capsys):
    write_map(tmp_path / "corner.map", [".@", ".."])
    argv = ["--map", str(tmp_path / "corner.map"), "--start", "0,0", "--goal", "1,1", "--planner", "jps",
            "--json"]
    rc, out, err = run_cli(capsys, *argv)
    assert rc == 0, err
    assert json.loads(out)["cost_cells"] == pytest.approx(2.0)  # around the blocked corner
    rc, out, err = run_cli(capsys, *argv, "--corner-cutting")
    assert rc == 0, err
    assert json.loads(out)["cost_cells"] == pytest.approx(SQ2)  # past one blocked corner


def test_jump_rule_flags_reach_the_jps_planner(tmp_path, capsys):
    # an open room: the goal is in sight of the start, so the goal shortcut (alone or with pruning)
    # makes it the start's only successor; classic JPS stops at the diagonal's turning cell first
    write_map(tmp_path / "room.map", ["." * 12] * 8)
    argv = ["--map", str(tmp_path / "room.map"), "--start", "0,0", "--goal", "11,5", "--planner", "jps",
            "--json"]
    runs = {}
    for extra in ((), ("--goal-shortcut",), ("--prune",)):
        rc, out, err = run_cli(capsys, *argv, *extra)
        assert rc == 0, err
        runs[extra] = json.loads(out)
    costs = {r["cost_cells"] for r in runs.values()}
    assert len(costs) == 1 and costs.pop() == pytest.approx(5 * SQ2 + 6)
    assert runs[()]["expanded"] == 2
    assert runs[("--goal-shortcut",)]["expanded"] == runs[("--prune",)]["expanded"] == 1
    rc, out, err = run_cli(capsys, *argv[:-3], "--planner", "astar", "--prune")
    assert rc != 0 and "--prune does not apply to planner astar" in err


def test_weighted_astar_adaptive_heuristic(capsys):
    rc, out, err = run_cli(capsys, "--planner", "weighted-astar", "--heuristic", "adaptive",
                           "--weight", "1.2", "--alpha", "0.1", "--json")
    assert rc == 0, err
    rc2, out2, _ = run_cli(capsys, "--planner", "dijkstra", "--json")
    opt = json.loads(out2)["cost_cells"]
    assert opt - 1e-9 <= json.loads(out)["cost_cells"] <= 1.2 * 1.1 * opt + 1e-9


# ----------------------------------------------------------------------------- unreachable goal
def test_unreachable_goal_is_a_result_with_its_reason(tmp_path, capsys):
    write_map(tmp_path / "split.map", ["..@..", "..@..", "..@.."])
    argv = ["--map", str(tmp_path / "split.map"), "--start", "0,1", "--goal", "4,1"]
    rc, out, err = run_cli(capsys, *argv, "--compare", "dijkstra,jps,adaptive-jps")
    assert rc == 0, err
    rows = {ln.split()[0]: ln.split() for ln in out.splitlines() if ln.split()}
    for name in ("dijkstra", "jps", "adaptive-jps"):
        assert rows[name][1] == "no" and rows[name][2] == "-"
        assert f"{name}: no path: goal unreachable from start" in out
    assert rows["dijkstra"][4] == "6"  # every free cell left of the wall was expanded
    rc, out, err = run_cli(capsys, *argv, "--planner", "jps", "--json")
    assert rc == 0, err
    obj = json.loads(out)
    assert obj["found"] is False and obj["cost_cells"] is None
    assert obj["reason"] == "goal unreachable from start"
    assert obj["jump_points"] == 0 and obj["jump_points_cells"] == []


# ----------------------------------------------------------------------------- bad files (issue 2, section 7)
def _png_header(width: int, height: int) -> bytes:
    """A PNG whose header declares width x height (no real pixel data)."""
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    idat = chunk(b"IDAT", zlib.compress(b"\0"))
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + idat + chunk(b"IEND", b"")


ROS_YAML = "image: {image}\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n"

# (files to write {name: bytes}, argv (FILE = the first file), what the one-line error must contain)
BAD_FILES = {
    "map bad terrain": ({"m.map": b"type octile\nheight 2\nwidth 3\nmap\n...\n.X.\n"}, "map",
                        ["m.map, line 6", "unknown terrain character 'X'"]),
    "map short row": ({"m.map": b"type octile\nheight 2\nwidth 3\nmap\n...\n..\n"}, "map",
                      ["m.map, line 6", "expected width 3"]),
    "map bad header": ({"m.map": b"type octile\nheight two\nwidth 3\nmap\n"}, "map",
                       ["m.map, line 2", "height"]),
    "map huge header": ({"m.map": b"type octile\nheight 1000000\nwidth 1000000\nmap\n.\n"}, "map",
                        ["m.map, line 2", "exceeds the limit"]),
    "scen bad field": ({"s.scen": b"version 1\n0\tm.map\t3\t2\t0\tx\t1\t0\t1.0\n"}, "scen",
                       ["s.scen, line 2", "start_y"]),
    "scen few fields": ({"s.scen": b"version 1\n0\tm.map\t3\t2\t0\t0\t1\n"}, "scen",
                        ["s.scen, line 2", "expected 9"]),
    "yaml syntax": ({"r.yaml": b"image: m.pgm\nresolution: [0.1\norigin: [0, 0, 0]\n"}, "map",
                    ["r.yaml, line", "not valid YAML"]),
    "yaml missing key": ({"r.yaml": b"resolution: 0.1\norigin: [0, 0, 0]\n"}, "map",
                         ["r.yaml, key 'image'", "missing"]),
    "yaml bad value": ({"r.yaml": b"image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n",
                        "m.pgm": b"P5\n3 2\n255\n" + bytes(6)}, "map", ["r.yaml, key 'resolution'"]),
    "yaml image truncated": ({"r.yaml": ROS_YAML.format(image="m.pgm").encode(),
                              "m.pgm": b"P5\n3 2\n255\n\0"}, "map", ["m.pgm", "truncated"]),
    "yaml huge pgm": ({"r.yaml": ROS_YAML.format(image="m.pgm").encode(),
                       "m.pgm": b"P5\n100000 100000\n255\n"}, "map", ["m.pgm", "exceeds the limit"]),
    "yaml huge png": ({"r.yaml": ROS_YAML.format(image="m.png").encode(), "m.png": _png_header(10**5, 10**5)},
                      "map", ["m.png", "exceeds the limit"]),
    "image not an image": ({"i.png": b"not an image"}, "map", ["i.png", "cannot read image"]),
    "image huge png": ({"i.png": _png_header(10**5, 10**5)}, "map", ["i.png", "exceeds the limit"]),
    "image png above the limit": ({"i.png": _png_header(8500, 8500)}, "map",
                                  ["i.png", "8500 x 8500 exceeds the limit"]),
    "image huge pgm": ({"i.pgm": b"P5\n100000 100000\n255\n"}, "map", ["i.pgm", "exceeds the limit"]),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_bad_files_give_one_line_errors_naming_file_and_place(tmp_path, capsys, case):
    files, flag, needles = BAD_FILES[case]
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    write_map(tmp_path / "m_ok.map", ["...", "..."])
    first = str(tmp_path / next(iter(files)))
    argv = ["--scen", first, "--map", str(tmp_path / "m_ok.map")] if flag == "scen" else \
        ["--map", first, "--start", "0,0", "--goal", "1,0"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no Pillow warning may leak either
        rc, out, err = run_cli(capsys, *argv)
    assert rc == 2, (out, err)
    assert err.startswith("homenav: error: ") and len(err.strip().splitlines()) == 1, err
    for needle in needles:
        assert needle in err, err


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--window", "0"], "window must be an odd positive integer, got 0"),
        (["--window", "-3"], "window must be an odd positive integer, got -3"),
        (["--alpha", "-0.1"], "alpha must be in [0, 0.414214]"),
        (["--alpha", "0.4143"], "alpha must be in [0, 0.414214]"),
        (["--alpha", "nan"], "alpha must be in [0, 0.414214], got nan"),
        (["--start", "-1,0"], "start (x -1, y 0) (row 0, col -1) is outside the 40 x 40 map"),
        (["--goal", "3,-2"], "goal (x 3, y -2) (row -2, col 3) is outside"),
        (["--goal", "2,0"], "goal (x 2, y 0) (row 0, col 2) is in an obstacle"),
        (["--planner", "weighted-astar", "--weight", "0.5"], "weight must be in [1, 100], got 0.5"),
    ],
)
def test_bad_parameters_and_cells_are_one_line_errors(capsys, argv, needle):
    rc, out, err = run_cli(capsys, *argv)
    assert rc == 2 and out == ""
    assert err.startswith("homenav: error: ") and needle in err, err
    assert len(err.strip().splitlines()) == 1


def test_sqrt2_minus_1_is_the_largest_alpha_accepted(capsys):
    rc, out, err = run_cli(capsys, "--alpha", repr(math.sqrt(2) - 1), "--json")
    assert rc == 0, err
    rc2, out2, _ = run_cli(capsys, "--planner", "dijkstra", "--json")
    assert json.loads(out)["cost_cells"] <= math.sqrt(2) * json.loads(out2)["cost_cells"] + 1e-9
