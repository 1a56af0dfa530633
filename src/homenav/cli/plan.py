"""``homenav plan``: run the global planners on one query, or on a Moving AI scenario file.

One query (``--map``, ``--start``, ``--goal``): prints a result table, optionally draws the search
(``--plot``), optionally for several planners side by side (``--compare``, the paper's Figure 5).

A scenario file (``--scen``): runs every (or a seeded sample of) query per planner, checks the
cost against the file's optimal length, and prints per planner the number of queries, matches,
median time and median expansions; ``--json`` prints one JSON object per query instead.

Cells on the command line and in JSON are Moving AI ``X,Y`` (X = column, Y = row, row 0 = the
map file's first line); inside homenav they are ``(row, col)``. JSON keys name their units:
``*_cell(s)`` are such cells, ``*_m`` metres (cell centres), ``cost_cells`` the path cost in cell
edges (1 straight, sqrt 2 diagonal); ``jump_points`` is a count (as in the table and in
``navigate``'s ``metrics.json``) of the points listed in ``jump_points_cells`` /
``jump_points_xy_m``, named by ``point_kind`` (jump points of a JPS search, else turning points).

``--out FILE.json|FILE.csv`` writes the path in metres (:mod:`homenav.pathio`: a
nav_msgs/Path-shaped JSON with ``x``, ``y``, ``yaw`` per pose, or ``x_m,y_m,yaw_rad`` rows).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TypedDict

import numpy as np

from homenav.errors import HomenavError, InvalidParameterError, ScenarioError, unknown_name
from homenav.limits import check_optional, check_value
from homenav.maps.grid import GridMap

DEFAULT_PLANNER = "adaptive-jps"
UNREACHABLE = "goal unreachable from start"

EPILOG = """\
coordinates:
  X,Y are grid cells in Moving AI order: X = column, Y = row, with row 0 the first line of the
  map file (the top of the map as drawn). Example: --start 2,37 is row 37, column 2.
  With --map home (the default) and no --start/--goal, the built-in map's default query is used.

unreachable goal:
  not an error: the planner's row says found "no" and a line below the table gives the reason
  (JSON: "found": false, "cost": null, "reason"); the exit status is 0. A start or goal outside
  the map or in an obstacle is an error (exit status 2).

examples:
  homenav plan                                    # adaptive JPS on the built-in home map
  homenav plan --compare dijkstra,astar-euclidean,jps,adaptive-jps --plot fig5.png
  homenav plan --map room.map --start 3,4 --goal 60,50 --planner jps --json
  homenav plan --scen 8room_000.map.scen --planner jps,adaptive-jps --sample 200 --seed 1
"""


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "plan",
        help="global grid planning: one query, a comparison figure, or a Moving AI scenario file",
        description="Run the global grid planners on one query (table, JSON, figure) or on a Moving AI "
                    "scenario file (optimality check, median time and expansions per planner).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--map", metavar="NAME|FILE", default=None,
                   help="built-in map name (home) or a map file; default: home, or the map beside --scen")
    p.add_argument("--unknown", metavar="free|occupied", default=None,
                   help="what a ROS map's unknown cells become (default occupied)")
    p.add_argument("--start", metavar="X,Y", default=None,
                   help="start cell, Moving AI x,y (x = column, y = row)")
    p.add_argument("--goal", metavar="X,Y", default=None,
                   help="goal cell, Moving AI x,y (x = column, y = row)")
    p.add_argument("--planner", metavar="NAME[,NAME...]", default=None,
                   help=f"planner name(s) (default {DEFAULT_PLANNER}); several, comma-separated, with --scen")
    p.add_argument("--alpha", type=float, default=None, help="adaptive heuristic alpha in [0, sqrt(2)-1]")
    p.add_argument("--window", type=int, default=None, help="density window w (odd, > 0)")
    p.add_argument("--weight", type=float, default=None, help="weight of weighted-astar (>= 1)")
    p.add_argument("--heuristic", choices=("octile", "adaptive"), default=None,
                   help="heuristic of weighted-astar (default octile; adaptive uses --alpha, --window)")
    p.add_argument("--corner-cutting", action="store_true",
                   help="allow a diagonal step past one blocked corner, never between two "
                        "(default: no corner cutting, the Moving AI rule)")
    p.add_argument("--prune", action="store_true",
                   help="JPS planners: intermediate pruning and the goal shortcut (JPS B+P, warthog's jps2)")
    p.add_argument("--goal-shortcut", action="store_true",
                   help="JPS planners: the goal shortcut alone (the successor rules of warthog's jps)")
    p.add_argument("--plot", metavar="FILE", default=None, help="draw the search to FILE (e.g. plan.png)")
    p.add_argument("--compare", metavar="A,B,...", default=None,
                   help="run several planners on the query; with --plot draws them side by side")
    p.add_argument("--json", action="store_true",
                   help="JSON output: one object per result (per query with --scen) on stdout")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="write the path in metres: FILE.json (nav_msgs/Path-shaped: frame, poses x, y, yaw) "
                        "or FILE.csv (x_m,y_m,yaw_rad); one query, one planner")
    p.add_argument("--scen", metavar="FILE", default=None, help="run a Moving AI .scen file")
    p.add_argument("--sample", type=int, default=None, metavar="N",
                   help="with --scen: run a random sample of N queries (seeded by --seed)")
    p.add_argument("--seed", type=int, default=0, help="seed of --sample (default 0)")
    # argparse takes "-1,0" for an option (only "-1" or "-1.5" count as numbers); let a negative
    # X,Y reach parse_xy so that it is reported as outside the map. No option here starts with
    # a digit, so this cannot hide one.
    p._negative_number_matcher = re.compile(r"^-\d+(\.\d*)?(,-?\d+)?$|^-\.\d+$")
    return p


def run(args) -> int:
    from homenav.maps import check_unknown

    args.unknown = "occupied" if args.unknown is None else check_unknown(args.unknown, "--unknown")
    if args.scen is not None:
        for flag in ("start", "goal", "plot", "compare", "out"):
            if getattr(args, flag) is not None:
                raise InvalidParameterError(f"--{flag} cannot be combined with --scen")
        return _run_scen(args)
    if args.sample is not None:
        raise InvalidParameterError("--sample needs --scen")
    return _run_query(args)


# --------------------------------------------------------------------------- parameters
def parse_xy(text: str, flag: str) -> tuple[int, int]:
    """``"X,Y"`` (Moving AI column, row) -> ``(X, Y)`` ints, or an error naming ``flag``."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = int(parts[0].strip()), int(parts[1].strip())
    except ValueError:
        raise InvalidParameterError(f"{flag} must be two integers X,Y (column, row), got {text!r}") from None
    return x, y


def xy_to_cell(xy: tuple[int, int]) -> tuple[int, int]:
    return int(xy[1]), int(xy[0])


def cell_to_xy(cell) -> list[int]:
    return [int(cell[1]), int(cell[0])]


def planner_names(text: str | None) -> list[str]:
    names = [n.strip() for n in (text or DEFAULT_PLANNER).split(",")]
    if any(not n for n in names):
        raise InvalidParameterError(f"empty planner name in {text!r}")
    valid = _search().PLANNER_NAMES
    for n in names:
        if n not in valid:
            raise unknown_name("planner", n, valid)
    return list(dict.fromkeys(names))


def planner_params(args) -> dict:
    """The planner options the user gave (unset ones keep the planner's defaults)."""
    params = {k: getattr(args, k) for k in ("alpha", "window", "weight", "heuristic")
              if getattr(args, k) is not None}
    for flag in ("corner_cutting", "prune", "goal_shortcut"):
        if getattr(args, flag, False):
            params[flag] = True
    return params


def make_planners(names: list[str], params: dict) -> list:
    """One configured planner per name; each gets the options it has (a planner's options are its
    attributes), and an option no chosen planner has is an error rather than silently ignored."""
    search = _search()
    defaults = {n: search.make_planner(n) for n in names}
    for key in params:
        if not any(hasattr(p, key) for p in defaults.values()):
            flag = "--" + key.replace("_", "-")
            takers = [n for n in search.PLANNER_NAMES if hasattr(search.make_planner(n), key)]
            raise InvalidParameterError(
                f"{flag} does not apply to planner {', '.join(names)} (it applies to {', '.join(takers)})"
            )
    return [search.make_planner(n, **{k: v for k, v in params.items() if hasattr(defaults[n], k)})
            for n in names]


def warm_up() -> None:
    """Compile (or load from numba's cache) the search kernels outside any timing."""
    warmup = getattr(_search(), "warmup", None)
    if warmup is not None:
        warmup()


def _search():
    import homenav.search as search

    return search


# --------------------------------------------------------------------------- maps
@dataclass(frozen=True)
class LoadedMap:
    grid: GridMap
    default_start: tuple[int, int] | None = None  # (row, col)
    default_goal: tuple[int, int] | None = None


def load_map_spec(spec: str, unknown: str = "occupied") -> LoadedMap:
    """A built-in map by name (with its default query) or a map file (:func:`homenav.maps.load_map`;
    ``unknown``: what a ROS map's unknown cells become)."""
    from homenav import maps

    if spec in maps.BUILTIN_NAMES:
        b = maps.load_builtin(spec)
        sr, sc = b.grid.world_to_cell(b.start_xy_m)
        gr, gc = b.grid.world_to_cell(b.goal_xy_m)
        return LoadedMap(b.grid, (int(sr), int(sc)), (int(gr), int(gc)))
    return LoadedMap(maps.load_map(spec, unknown=unknown))


# --------------------------------------------------------------------------- one query
def _run_query(args) -> int:
    loaded = load_map_spec(args.map or "home", args.unknown)
    grid = loaded.grid
    start = xy_to_cell(parse_xy(args.start, "--start")) if args.start else loaded.default_start
    goal = xy_to_cell(parse_xy(args.goal, "--goal")) if args.goal else loaded.default_goal
    if start is None or goal is None:
        raise InvalidParameterError(
            f"--start and --goal are required for map '{args.map}' (it has no default query)"
        )
    grid.check_free(start, f"start (x {start[1]}, y {start[0]})")
    grid.check_free(goal, f"goal (x {goal[1]}, y {goal[0]})")
    if args.compare is not None:
        names = planner_names(args.compare)
        if args.planner:
            names = list(dict.fromkeys(planner_names(args.planner) + names))
    else:
        names = planner_names(args.planner)
        if len(names) > 1:
            raise InvalidParameterError("several planners on one query: use --compare A,B,...")
    if args.plot:
        check_plot_path(args.plot)
    if args.out is not None:
        check_out_path(args.out, names)
    planners = make_planners(names, planner_params(args))

    warm_up()
    results, masks = [], {}
    for planner in planners:
        res, mask = plan_with_masks(planner, grid, start, goal, want_masks=bool(args.plot))
        results.append(res)
        if mask is not None:
            masks[res.planner] = mask

    if args.json:
        for res in results:
            print(json.dumps(result_json(res, grid, start, goal)))
    else:
        print(f"map {grid.name or args.map}: {grid.rows} x {grid.cols} cells at {grid.resolution_m:g} m; "
              f"start x,y {start[1]},{start[0]}  goal x,y {goal[1]},{goal[0]}")
        print(format_table(result_headers(results), [result_row(r, grid, results) for r in results]))
        for res in results:
            if not res.found:
                print(f"{res.planner}: no path: {res.reason or UNREACHABLE}")
    if args.out is not None:
        _write_plan_path(args.out, results[0], grid)
        print(f"wrote {args.out}", file=sys.stderr if args.json else sys.stdout)
    if args.plot:
        from homenav.plotting.planning import save_plan_figure

        save_plan_figure(args.plot, grid, results, start, goal, masks=masks)
        print(f"wrote {args.plot}", file=sys.stderr if args.json else sys.stdout)
    return 0


def plan_with_masks(planner, grid: GridMap, start, goal, want_masks: bool):
    """Plan, and when the planner can record them, return ``(expanded_mask, touched_mask)`` too.

    Planners may offer ``plan_traced(grid, start, goal) -> (PlanResult, expanded, touched)``
    (boolean masks of ``grid.shape``); those that do not are drawn with path and jump points only.
    """
    traced = getattr(planner, "plan_traced", None)
    if want_masks and traced is not None:
        res, expanded, touched = traced(grid, start, goal)
        return res, (expanded, touched)
    return planner.plan(grid, start, goal), None


def check_out_path(path: str, names: list[str]) -> None:
    """``--out``: a ``.json`` or ``.csv`` file in a folder, for one planner."""
    from homenav.pathio import PATH_SUFFIXES

    if Path(path).suffix.lower() not in PATH_SUFFIXES:
        raise InvalidParameterError(f"--out {path}: use a .json or .csv file name")
    if len(names) > 1:
        raise InvalidParameterError(f"--out {path}: writes one planner's path, got {', '.join(names)}")
    parent = Path(path).parent
    if parent.exists() and not parent.is_dir():
        raise InvalidParameterError(f"--out {path}: {parent} is not a folder")


def _write_plan_path(path: str, res, grid: GridMap) -> None:
    from homenav.pathio import write_path

    cells = np.asarray(res.path).reshape(-1, 2) if res.found else np.zeros((0, 2))
    write_path(path, grid.cell_to_world(cells).reshape(-1, 2), planner=res.planner,
               length_m=float(res.length_m) if res.found else math.nan,
               cost_cells=float(res.cost_cells) if res.found else math.nan,
               jump_points_xy_m=grid.cell_to_world(np.asarray(res.jump_points).reshape(-1, 2)).reshape(-1, 2))


def check_plot_path(path: str) -> None:
    from matplotlib.figure import Figure

    suffix = Path(path).suffix.lower().lstrip(".")
    formats = Figure().canvas.get_supported_filetypes()
    if suffix not in formats:
        raise InvalidParameterError(
            f"--plot {path}: unsupported image format '{suffix}'; use one of {', '.join(sorted(formats))}"
        )
    parent = Path(path).parent
    if parent.exists() and not parent.is_dir():
        raise InvalidParameterError(f"--plot {path}: {parent} is not a folder")
    from homenav.fileio import check_output_file

    check_output_file(path, "--plot file")  # before planning: a path that cannot be written fails now


RESULT_HEADERS = ["planner", "found", "cost cells", "length m", "expanded", "generated", "touched",
                  "time ms", "jump points", "efficiency"]


def point_columns(results) -> list[str]:
    """The path-point columns the table needs, named as the figures name them: "jump points" for
    JPS planners, "turning points" for the others (:func:`homenav.plotting.names.point_label`)."""
    from homenav.plotting.names import JUMP_POINTS, TURNING_POINTS, point_label

    kinds = {point_label(r.planner) for r in results}
    return [k for k in (JUMP_POINTS, TURNING_POINTS) if k in kinds]


def result_headers(results) -> list[str]:
    """:data:`RESULT_HEADERS` with the point column(s) of :func:`point_columns`."""
    i = RESULT_HEADERS.index("jump points")
    return RESULT_HEADERS[:i] + point_columns(results) + RESULT_HEADERS[i + 1:]


def result_row(res, grid: GridMap, results=None) -> list[str]:
    """One table row; ``results`` (default: this one alone) decides the point columns, a row whose
    points are of the other kind shows "-" in that column."""
    from homenav.plotting.names import point_label

    eff = res.efficiency(grid)
    points = [str(len(res.jump_points)) if point_label(res.planner) == col else "-"
              for col in point_columns(results if results is not None else [res])]
    return [
        res.planner,
        "yes" if res.found else "no",
        f"{res.cost_cells:.2f}" if res.found else "-",
        f"{res.length_m:.2f}" if res.found else "-",
        str(res.expanded),
        str(res.generated),
        str(res.touched),
        f"{res.time_s * 1e3:.3f}",
        *points,
        f"{eff:.3f}" if math.isfinite(eff) else "-",
    ]


def result_json(res, grid: GridMap, start, goal) -> dict:
    """One result as JSON-ready data; cells as Moving AI ``[x, y]``."""
    from homenav.plotting.names import point_label

    found = bool(res.found)
    jp = np.asarray(res.jump_points).reshape(-1, 2)
    return {
        "planner": res.planner,
        "found": found,
        "start_cell": cell_to_xy(start),
        "goal_cell": cell_to_xy(goal),
        "start_xy_m": [float(v) for v in grid.cell_to_world(start)],
        "goal_xy_m": [float(v) for v in grid.cell_to_world(goal)],
        "cost_cells": float(res.cost_cells) if found else None,
        "length_m": float(res.length_m) if found else None,
        "expanded": int(res.expanded),
        "generated": int(res.generated),
        "touched": int(res.touched),
        "time_s": float(res.time_s),
        "efficiency": _finite_or_none(res.efficiency(grid)),
        # a count, as in the table and metrics.json; the points themselves in cells and metres
        "jump_points": int(len(jp)),
        "point_kind": point_label(res.planner),  # what the table and figures call them
        "jump_points_cells": [cell_to_xy(c) for c in jp],
        "jump_points_xy_m": grid.cell_to_world(jp).reshape(-1, 2).tolist(),
        "reason": res.reason,
    }


def _finite_or_none(v: float):
    return float(v) if math.isfinite(v) else None


def format_table(headers: list[str], rows: list[list[str]]) -> str:
    """Plain aligned columns: first column left, the others right."""
    cols = list(zip(headers, *rows, strict=False))
    widths = [max(len(str(c)) for c in col) for col in cols]

    def line(cells):
        out = [str(cells[0]).ljust(widths[0])]
        out += [str(c).rjust(w) for c, w in zip(cells[1:], widths[1:], strict=False)]
        return "  ".join(out).rstrip()

    return "\n".join([line(headers), "  ".join("-" * w for w in widths)] + [line(r) for r in rows])


# --------------------------------------------------------------------------- scenario file
def _scen_map(args, scen_path: Path, queries: list) -> GridMap:
    from homenav.maps import scen_map_path

    if args.map:
        return load_map_spec(args.map, args.unknown).grid
    try:
        path = scen_map_path(scen_path, queries)
    except HomenavError as exc:
        raise ScenarioError(f"{exc}; give --map") from None
    return load_map_spec(str(path), args.unknown).grid


def sample_queries(queries: list, n: int | None, seed: int) -> list:
    """A seeded sample of ``n`` queries kept in file order (all of them if ``n`` is None or larger)."""
    check_value("plan --seed", seed, "--seed")
    check_optional("plan --sample", n, "--sample")
    if n is None or n >= len(queries):
        return list(queries)
    idx = np.sort(np.random.default_rng(seed).choice(len(queries), size=n, replace=False))
    return [queries[i] for i in idx]


class _ScenStats(TypedDict):
    """One planner's tally over a scenario file's queries."""

    time: list[float]
    expanded: list[int]
    matches: int
    found: int
    worst: float


def _run_scen(args) -> int:
    from tqdm import tqdm

    from homenav.maps import read_scen

    scen_path = Path(args.scen)
    # checked before the file is read: numpy would refuse them only when sampling
    check_value("plan --seed", args.seed, "--seed")
    check_optional("plan --sample", args.sample, "--sample")
    queries = read_scen(scen_path)
    if not queries:
        raise ScenarioError(f"{scen_path}: no queries")
    grid = _scen_map(args, scen_path, queries)
    for q in queries:
        if (q.map_width, q.map_height) != (grid.cols, grid.rows):
            raise ScenarioError(
                f"{scen_path}, line {q.line}: map size {q.map_width} x {q.map_height} (width x height) "
                f"does not match the map's {grid.cols} x {grid.rows}"
            )
    queries = sample_queries(queries, args.sample, args.seed)
    names = planner_names(args.planner)
    planners = make_planners(names, planner_params(args))

    for q in queries:
        for cell, what in ((q.start_cell, "start"), (q.goal_cell, "goal")):
            try:
                grid.check_free(cell, f"{what} (x {cell[1]}, y {cell[0]})")
            except HomenavError as exc:
                raise ScenarioError(f"{scen_path}, line {q.line}: {exc}") from None

    stats: dict[str, _ScenStats] = {
        n: {"time": [], "expanded": [], "matches": 0, "found": 0, "worst": 1.0} for n in names}
    bar = tqdm(total=len(queries) * len(planners), file=sys.stderr, unit="query",
               disable=not sys.stderr.isatty(), leave=False)
    warm_up()
    try:
        for name, planner in zip(names, planners, strict=True):
            st = stats[name]
            for q in queries:
                res = planner.plan(grid, q.start_cell, q.goal_cell)
                matches = bool(res.found) and q.matches(res.cost_cells)
                st["time"].append(res.time_s)
                st["expanded"].append(res.expanded)
                st["matches"] += matches
                st["found"] += bool(res.found)
                if res.found and q.optimal_length > 0:
                    st["worst"] = max(st["worst"], res.cost_cells / q.optimal_length)
                if args.json:
                    print(json.dumps({
                        "line": q.line,
                        "planner": name,
                        "start_cell": list(q.start_xy),
                        "goal_cell": list(q.goal_xy),
                        "found": bool(res.found),
                        "cost_cells": float(res.cost_cells) if res.found else None,
                        "optimal_cells": q.optimal_length,
                        "matches": matches,
                        "expanded": int(res.expanded),
                        "generated": int(res.generated),
                        "touched": int(res.touched),
                        "time_s": float(res.time_s),
                    }))
                bar.update(1)
    finally:
        bar.close()

    rows = [[n, str(len(queries)), str(s["matches"]), str(s["found"]),
             f"{statistics.median(s['time']) * 1e3:.3f}", f"{statistics.median(s['expanded']):g}",
             f"{s['worst']:.4f}"] for n, s in stats.items()]
    table = format_table(["planner", "queries", "optimal", "found", "median time ms", "median expanded",
                          "worst cost/optimal"], rows)
    out = sys.stderr if args.json else sys.stdout
    print(f"{scen_path.name} on {grid.name}: {grid.rows} x {grid.cols} cells, {len(queries)} queries"
          + (f" (sample of the file, seed {args.seed})" if args.sample else ""), file=out)
    print(table, file=out)
    return 0
