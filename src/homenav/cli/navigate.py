"""homenav navigate: run the whole method (global plan, waypoints, DWA) on a scenario and report.

With no arguments it runs the paper's full method (adaptive JPS, look-ahead waypoints, fuzzy DWA)
on the built-in home map's default scenario, prints the metrics and writes into ``homenav-out/``:
``trajectory.png`` (map, global path, jump points, tracked waypoints, robot and obstacle paths;
paper Figures 6/8), ``velocity.png`` (Figures 7/10), ``weights.png`` (Figure 9),
``animation.gif`` (and ``animation.mp4`` where ffmpeg exists), ``viewer.html`` (the episode
replayed in a browser: open the file, nothing else needed), ``steps.csv`` (per-step log),
``plan.json`` and ``path.csv`` (the global path in metres, :mod:`homenav.pathio`) and
``metrics.json``. ``--bag`` adds ``episode/``, the episode as a ROS 2 bag with MCAP storage
(:mod:`homenav.rosbag`; ``ros2 bag play OUT/episode``, or open ``episode.mcap`` in Foxglove).
With ``--json`` alone it writes no files: the metrics go to stdout as one JSON object (add
``--out DIR`` to get the files too).

The output folder is checked before any work: it is created, locked (one homenav run writes a
folder at a time), refused if it holds files and ``--force`` is not given, and proved writable.
The files are written into a hidden staging folder inside it and moved into place when every run
has finished, so an error or Ctrl-C mid-way leaves the folder as it was. With ``--force`` the
files of a previous run (the names below) are replaced and its extra ones (say, a former
``--compare`` run's ``steps_*.csv``) removed; other files in the folder are left alone.

``--compare KEY=V1,V2`` runs one configuration per value on the same seed and draws them together
(in ``viewer.html`` as layers that can be switched on and off);
KEY is ``planner``, ``strategy``, ``policy`` or ``config``; ``--compare strategy=a,strategy=b`` is the same as
``strategy=a,b``; repeating ``--compare`` takes every combination (``--compare strategy=a,b
--compare policy=fixed,fuzzy`` runs four).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import itertools
import json
import math
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from homenav.cli.common import float_pair
from homenav.errors import InvalidParameterError
from homenav.fileio import OutputFolder, atomic_write_text
from homenav.limits import check_int, max_time_limit_s, over_limit

if TYPE_CHECKING:  # the simulator is imported when a command runs
    from homenav.sim import Scenario

EPILOG = """examples:
  homenav navigate                                   # the paper's method on the home map
  homenav navigate --strategy all-jump-points --policy fixed --seed 3
  homenav navigate --compare strategy=all-jump-points,look-ahead --out cmp --force
  homenav navigate --compare policy=fixed,fuzzy,pso --no-animation
  homenav navigate --scenario my.yaml --json         # metrics on stdout, no files
  homenav navigate --map "${HOMENAV_DATA:-../shared/data}/ros/turtlebot3_world/map.yaml" \\
      --start -2,-0.5 --goal 1.8,0.5 --out tb3 --force   # a ROS map (the shared data)
"""

#: The files navigate writes (fnmatch patterns): what --force replaces and removes.
OUTPUT_NAMES = ("trajectory.png", "velocity.png", "weights.png", "metrics.json", "steps.csv", "steps_*.csv",
                "animation.gif", "animation.mp4", "animation_*.gif", "animation_*.mp4", "viewer.html",
                "plan.json", "plan_*.json", "path.csv", "path_*.csv", "episode", "episode_*")
DEFAULT_OUT = "homenav-out"

COMPARE_KEYS = ("planner", "strategy", "policy", "config", "sensing")
#: the compare keys whose scenario field has a ``<key>_params`` companion (reset with the name)
_PARAM_KEYS = ("planner", "strategy", "policy")
SUMMARY = ("outcome", "success", "waypoint_switches", "clearance_mean_m", "clearance_min_m",
           "tracking_error_m", "path_length_m", "navigation_time_s", "fallback_steps", "plan_expanded")


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "navigate",
        help="run the full navigation method on a scenario (the main job): metrics, figures, animation",
        description=(__doc__ or "").split("\n\n")[0],
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--scenario", metavar="FILE", default=None,
                   help="scenario file (.yaml/.toml/.json); default: the paper's scenario on the home map")
    p.add_argument("--map", metavar="NAME|FILE", default=None,
                   help="replace the scenario's map: a built-in name, a map file, layout:SEED, ros:NAME, or "
                        "paper (the paper scenario); drops the scenario's obstacles")
    p.add_argument("--unknown", metavar="free|occupied", default=None,
                   help="what a ROS map's unknown cells become (default: the scenario's, occupied)")
    p.add_argument("--start", metavar="X,Y", type=float_pair, default=None, help="start in metres")
    p.add_argument("--goal", metavar="X,Y", type=float_pair, default=None, help="goal in metres")
    p.add_argument("--planner", default=None, help="global planner (default adaptive-jps)")
    p.add_argument("--strategy", default=None, help="waypoint strategy (default look-ahead)")
    p.add_argument("--policy", default=None, help="DWA weight policy (default fuzzy)")
    p.add_argument("--config", default=None, choices=None, metavar="NAME",
                   help="navigation configuration: default (the paper's method plus the arrival stack) "
                        "or paper (the paper's method alone); default: the scenario's, default")
    p.add_argument("--seed", type=int, default=None, help="episode seed (default: the scenario's, 0)")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help=f"episode time limit [s], at most {max_time_limit_s():g} (HOMENAV_MAX_TIME_LIMIT_S)")
    p.add_argument("--compare", action="append", default=None, metavar="KEY=V1,V2",
                   help="compare configurations on the same seed (KEY: planner, strategy, policy, config, "
                        "sensing); repeatable")
    p.add_argument("--sensing", default=None, metavar="MODE",
                   help="ground-truth (the simulator tells the robot the truth; default), lidar (a LiDAR, "
                        "odometry and tracking) or lidar:PRESET (ideal, lds-01, lds-02, rplidar-a1m8)")
    world = p.add_mutually_exclusive_group()
    world.add_argument("--unmapped", type=int, default=0, metavar="K",
                       help="lay K boxes the map does not have on the route, where a way round exists (1-5)")
    world.add_argument("--closed-doors", nargs="?", const="any", default=None, metavar="any|alt|none",
                       help="close a doorway of the route that the map shows open (alt: one with another "
                            "route; none: one without)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help=f"output folder (default {DEFAULT_OUT}; with --json, files only if --out is given)")
    p.add_argument("--force", action="store_true",
                   help="use a non-empty output folder: replace a previous run's files (others stay)")
    p.add_argument("--json", action="store_true",
                   help="print the metrics as one JSON object on stdout; no files unless --out is given")
    p.add_argument("--no-animation", action="store_true", help="skip the animation (faster)")
    p.add_argument("--bag", action="store_true",
                   help="also write the episode as a ROS 2 bag (MCAP) in OUT/episode/: /map, /plan, /odom, "
                        "/cmd_vel, /tf, /movers, /dwa/weights (needs pip install 'homenav[ros]')")
    # Metre coordinates are often negative (ROS map origins): "--start -1.5,-0.5" must read as a
    # value, not as an unknown option. argparse (< 3.13) only treats "-1" / "-1.5" so.
    p._negative_number_matcher = _NEGATIVE_VALUE
    return p


_NEGATIVE_VALUE = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[\d.]+(e-?\d+)?,\s*-?[\d.]+(e-?\d+)?$")


def parse_compare(specs: list[str] | None) -> list[list[tuple[str, str]]]:
    """``["strategy=a,b", "policy=x"]`` -> ``[[("strategy","a"),("strategy","b")], [("policy","x")]]``."""
    axes = []
    for spec in specs or []:
        key = None
        values: dict[str, list[str]] = {}
        for tok in spec.split(","):
            tok = tok.strip()
            if not tok:
                raise InvalidParameterError(f"--compare {spec!r}: empty value")
            if "=" in tok:
                key, _, val = tok.partition("=")
                key = key.strip()
                if key not in COMPARE_KEYS:
                    raise InvalidParameterError(
                        f"--compare {spec!r}: unknown key '{key}'; valid keys: {', '.join(COMPARE_KEYS)}")
                tok = val.strip()
            elif key is None:
                raise InvalidParameterError(f"--compare {spec!r}: expected KEY=V1,V2 (KEY one of "
                                            f"{', '.join(COMPARE_KEYS)})")
            values.setdefault(key, []).append(tok)
        for k, vals in values.items():
            axes.append([(k, v) for v in vals])
    return axes


def build_scenarios(args) -> tuple[Scenario, list[tuple[str, Scenario]]]:
    """The base scenario with the command-line overrides, and the list of (label, scenario) to run."""
    from homenav.maps import check_unknown
    from homenav.sim import Scenario, load_scenario

    unknown = None if args.unknown is None else check_unknown(args.unknown, "--unknown")
    base = load_scenario(args.scenario) if args.scenario else Scenario()
    repl: dict = {}
    if unknown is not None:
        repl["unknown"] = unknown
    if args.map is not None and args.map != base.map:
        repl.update(_map_fields(args.map, unknown or base.unknown))
    if args.start is not None:
        repl["start_xy_m"] = args.start
    if args.goal is not None:
        repl["goal_xy_m"] = args.goal
    for key in COMPARE_KEYS:
        if getattr(args, key, None) is not None:
            repl[key] = getattr(args, key)
            if key in _PARAM_KEYS:
                repl[f"{key}_params"] = {}
    if args.seed is not None:
        repl["seed"] = check_int("navigate --seed", args.seed, "--seed")
    if args.time_limit is not None:
        if args.time_limit > max_time_limit_s():  # an episode preallocates its log for the whole limit
            raise over_limit("--time-limit", f"{args.time_limit:g} s", f"{max_time_limit_s():g} s",
                             "HOMENAV_MAX_TIME_LIMIT_S")
        repl["time_limit_s"] = args.time_limit
    base = dataclasses.replace(base, **repl) if repl else base
    base = base.validate()
    base = _with_world(base, args)
    axes = parse_compare(args.compare)
    if not axes:
        return base, [("", base)]
    runs = []
    for combo in itertools.product(*axes):
        change: dict = {}
        for k, v in combo:
            change[k] = v
            if k in _PARAM_KEYS:
                change[f"{k}_params"] = {}
        label = ",".join(f"{k}={v}" for k, v in combo)
        runs.append((label, dataclasses.replace(base, **change).validate()))
    return base, runs


def _with_world(base: Scenario, args) -> Scenario:
    """``base`` with the boxes of ``--unmapped`` or the door of ``--closed-doors`` on its route."""
    from homenav.tasks.world_changes import with_world_changes

    spec = ""
    if getattr(args, "unmapped", 0):
        spec = f"unmapped:{args.unmapped}"
    elif getattr(args, "closed_doors", None) is not None:
        spec = f"door:{args.closed_doors}"
    if not spec:
        return base
    s, label = with_world_changes(base, spec, base.seed)
    if label in ("door:unplaced", "unmapped:0"):
        raise InvalidParameterError(f"--{'unmapped' if args.unmapped else 'closed-doors'}: the route from "
                                    f"{base.start_xy_m} to {base.goal_xy_m} has no room for it ({label})")
    return s.validate()


def _map_fields(spec: str, unknown: str) -> dict:
    """The scenario fields of ``--map SPEC`` (the map grammar, :mod:`homenav.tasks.maps`): the map,
    its name and no obstacles, start or goal (the built-in map's query unless given) -- or, for
    ``paper``, the paper scenario's map, query and obstacles."""
    from homenav.sim.scenario import PAPER_OBSTACLES
    from homenav.tasks.maps import entry_of, load_grid

    entry = entry_of(spec, unknown)
    if entry.group == "paper":
        return {"map": "home", "obstacles": PAPER_OBSTACLES, "start_xy_m": None, "goal_xy_m": None,
                "name": "paper-home"}
    grid = load_grid(entry.spec, unknown)  # a bad map fails here, with its own message
    m = grid if entry.group == "layouts" else entry.spec
    label = entry.label if entry.group == "layouts" else _map_label(entry.spec)
    return {"map": m, "obstacles": (), "start_xy_m": None, "goal_xy_m": None, "name": label}


def _map_label(spec: str) -> str:
    """A readable name for a map spec: ROS maps are mostly ``<world>/map.yaml``, so say the world."""
    p = Path(spec)
    return p.parent.name if p.stem == "map" and p.parent.name else p.stem


def _progress(label: str, limit_s: float):
    """A ``progress(t, limit)`` callback (tqdm on a TTY) and a closer."""
    if not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=round(limit_s, 1), unit="sim s", desc=label or "episode", file=sys.stderr, leave=False)

    def update(t, limit):
        bar.n = round(t, 1)
        bar.refresh()

    return update, bar.close


def run(args) -> int:
    from homenav.sim import run_episode

    base, runs = build_scenarios(args)
    write_files = not args.json or args.out is not None
    out = Path(args.out if args.out is not None else DEFAULT_OUT)
    bag = bool(getattr(args, "bag", False))
    if bag:
        from homenav.extras import require

        require("rosbags", "ros", "--bag")  # before the episodes run
    folder = OutputFolder(out, force=args.force, owned=OUTPUT_NAMES) if write_files else None
    if folder is not None:
        folder.open()  # before the work: a bad, busy or non-empty folder fails now, not after the episodes
    try:
        args._interrupt_hint = (f"nothing was written to {out}/ (files are written when every run has "
                                "finished)" if folder is not None else "")
        results = []
        for label, sc in runs:
            cb, close = _progress(label, sc.time_limit_s)
            try:
                results.append(run_episode(sc, progress=cb, record_samples=True))
            finally:
                close()
            if not args.json and not sys.stderr.isatty() and len(runs) > 1:
                print(f"ran {label}: {results[-1].metrics.outcome}", file=sys.stderr)
        labels = [label or "run" for label, _ in runs]
        files = []
        if folder is not None:
            with folder.reporting():
                write_outputs(folder, base, runs, results, animation=not args.no_animation)
                if bag:
                    write_bags(folder, runs, results)
            files = folder.commit()
    finally:
        if folder is not None:
            folder.close()
    out_dir = str(out) if folder is not None else None
    if args.json:
        if len(runs) == 1:
            obj = {**results[0].metrics.as_dict(), "output_dir": out_dir}
        else:
            rows = [{"label": lab, **r.metrics.as_dict()} for lab, r in zip(labels, results, strict=True)]
            obj = {"runs": rows, "output_dir": out_dir}
        print(json.dumps(obj))
    else:
        print(metrics_table(labels, results))
        for r, lab in zip(results, labels, strict=True):
            print(f"{lab}: {r.metrics.reason}" if len(runs) > 1 else r.metrics.reason)
        print(f"wrote {len(files)} files to {out}/: {', '.join(sorted(f.name for f in files))}")
    return 0


def metrics_table(labels, results) -> str:
    heads = ["metric", *labels]
    rows = []
    for key in SUMMARY:
        row = [key]
        for r in results:
            v = getattr(r.metrics, key)
            if isinstance(v, float):
                row.append("-" if not math.isfinite(v) else f"{v:.3f}")
            else:
                row.append(str(v))
        rows.append(row)
    widths = [max(len(str(x[i])) for x in [heads, *rows]) for i in range(len(heads))]

    def line(cells):
        return "  ".join(str(c).ljust(w) if i == 0 else str(c).rjust(w) for i, (c, w) in
                         enumerate(zip(cells, widths, strict=True)))

    return "\n".join([line(heads), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def steps_csv(result) -> str:
    buf = io.StringIO()
    table = result.log.as_table()
    cols = list(table)
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for i in range(len(result.log)):
        w.writerow([repr(float(table[c][i])) if table[c].dtype.kind == "f" else int(table[c][i])
                    for c in cols])
    return buf.getvalue()


def _slug(label: str) -> str:
    text = label.replace("=", "-").replace(",", "_")
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in text)


def write_plan_files(out: OutputFolder, result, suffix: str = "") -> list[Path]:
    """``plan{suffix}.json`` (nav_msgs/Path-shaped, metres) and ``path{suffix}.csv`` of an episode's
    global path (:mod:`homenav.pathio`), staged in the opened output folder."""
    from homenav.pathio import write_path

    m = result.metrics
    meta = dict(planner=m.planner, length_m=m.plan_length_m if m.plan_found else math.nan,
                cost_cells=m.plan_cost_cells if m.plan_found else math.nan,
                jump_points_xy_m=result.jump_points_xy_m)
    return [write_path(out.stage(f"plan{suffix}.json"), result.path_xy_m, **meta),
            write_path(out.stage(f"path{suffix}.csv"), result.path_xy_m)]


def write_bags(out: OutputFolder, runs, results) -> list[Path]:
    """One ROS 2 bag folder per run: ``episode/`` (``episode_<label>/`` with ``--compare``), each
    holding ``metadata.yaml`` and ``<folder>.mcap`` (:func:`homenav.rosbag.write_episode_bag`),
    staged in the opened output folder."""
    from homenav.rosbag import write_episode_bag

    single = len(runs) == 1
    return [write_episode_bag(out.stage("episode" if single else f"episode_{_slug(label)}"), r)
            for (label, _), r in zip(runs, results, strict=True)]


def write_outputs(out: OutputFolder, base, runs, results, animation: bool = True) -> list[Path]:
    """Write the figures, animation(s), viewer, CSV log(s), plan files and metrics JSON into the
    opened output folder ``out`` (staged: they appear in the folder on ``out.commit()``); returns
    the staged paths."""
    from homenav.plotting.navigation import (
        ffmpeg_available,
        save_animation,
        save_figure,
        trajectory_figure,
        velocity_figure,
        weights_figure,
    )
    from homenav.sim import scenario_to_dict

    grid = base.load_grid()
    single = len(runs) == 1
    labels = [label or f"{sc.strategy} / {sc.policy}" for label, sc in runs]
    files = [
        save_figure(trajectory_figure(grid, results, labels), out.stage("trajectory.png")),
        save_figure(velocity_figure(results, labels), out.stage("velocity.png")),
        save_figure(weights_figure(results, labels), out.stage("weights.png")),
    ]
    from homenav.plotting.viewer import run_from_episode, write_viewer

    # one page for all runs: --compare's runs are layers that can be switched on and off
    files.append(write_viewer(out.stage("viewer.html"), [run_from_episode(r, lab) for r, lab in zip(
        results, labels, strict=True)], grid, grid.inflated(base.inflation_m)))
    for (label, _), r in zip(runs, results, strict=True):
        suffix = "" if single else f"_{_slug(label)}"
        p = out.stage(f"steps{suffix}.csv")
        atomic_write_text(p, steps_csv(r))
        files.append(p)
        files.extend(write_plan_files(out, r, suffix))
        if animation:
            files.append(save_animation(grid, r, out.stage(f"animation{suffix}.gif")))
            if ffmpeg_available():
                files.append(save_animation(grid, r, out.stage(f"animation{suffix}.mp4")))
    if single:
        record = {"metrics": results[0].metrics.as_dict(), "scenario": scenario_to_dict(runs[0][1])}
    else:
        record = {"runs": [{"label": lab, "metrics": r.metrics.as_dict(), "scenario": scenario_to_dict(sc)}
                           for (lab, sc), r in zip(runs, results, strict=True)]}
    p = out.stage("metrics.json")
    atomic_write_text(p, json.dumps(record, indent=2) + "\n")
    files.append(p)
    return files
