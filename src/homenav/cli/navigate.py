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
An existing non-empty output folder is refused without ``--force``; every file
is written atomically.

``--compare KEY=V1,V2`` runs one configuration per value on the same seed and draws them together
(in ``viewer.html`` as layers that can be switched on and off);
KEY is ``planner``, ``strategy`` or ``policy``; ``--compare strategy=a,strategy=b`` is the same as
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

from homenav.cli.common import float_pair
from homenav.errors import InvalidParameterError, OutputExistsError
from homenav.fileio import atomic_write_text

EPILOG = """examples:
  homenav navigate                                   # the paper's method on the home map
  homenav navigate --strategy all-jump-points --policy fixed --seed 3
  homenav navigate --compare strategy=all-jump-points,look-ahead --out cmp --force
  homenav navigate --compare policy=fixed,fuzzy,pso --no-animation
  homenav navigate --scenario my.yaml --json
  homenav navigate --map ros/turtlebot3_world/map.yaml --start -1.5,-0.5 --goal 1.5,0.5
"""

COMPARE_KEYS = ("planner", "strategy", "policy")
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
                   help="replace the scenario's map (built-in name or map file); drops its obstacles")
    p.add_argument("--start", metavar="X,Y", type=float_pair, default=None, help="start in metres")
    p.add_argument("--goal", metavar="X,Y", type=float_pair, default=None, help="goal in metres")
    p.add_argument("--planner", default=None, help="global planner (default adaptive-jps)")
    p.add_argument("--strategy", default=None, help="waypoint strategy (default look-ahead)")
    p.add_argument("--policy", default=None, help="DWA weight policy (default fuzzy)")
    p.add_argument("--seed", type=int, default=None, help="episode seed (default: the scenario's, 0)")
    p.add_argument("--time-limit", type=float, default=None, metavar="S", help="episode time limit [s]")
    p.add_argument("--compare", action="append", default=None, metavar="KEY=V1,V2",
                   help="compare configurations on the same seed (KEY: planner, strategy, policy); "
                        "repeatable")
    p.add_argument("--out", default="homenav-out", metavar="DIR", help="output folder (default homenav-out)")
    p.add_argument("--force", action="store_true", help="write into an existing non-empty output folder")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object on stdout")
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


def build_scenarios(args):
    """The base scenario with the command-line overrides, and the list of (label, scenario) to run."""
    from homenav.sim import Scenario, load_scenario

    base = load_scenario(args.scenario) if args.scenario else Scenario()
    repl: dict = {}
    if args.map is not None and args.map != base.map:
        from homenav.maps import BUILTIN_NAMES

        m = args.map if args.map in BUILTIN_NAMES else str(Path(args.map).expanduser().resolve())
        from homenav.sim.scenario import _load_grid

        _load_grid(m if Path(m).exists() else args.map, None)  # a bad map fails here, with its own message
        repl.update(map=m, obstacles=(), start_xy_m=None, goal_xy_m=None, name=_map_label(args.map))
    if args.start is not None:
        repl["start_xy_m"] = args.start
    if args.goal is not None:
        repl["goal_xy_m"] = args.goal
    for key in COMPARE_KEYS:
        if getattr(args, key) is not None:
            repl[key] = getattr(args, key)
            repl[f"{key}_params"] = {}
    if args.seed is not None:
        if args.seed < 0:
            raise InvalidParameterError(f"--seed must be >= 0, got {args.seed}")
        repl["seed"] = args.seed
    if args.time_limit is not None:
        repl["time_limit_s"] = args.time_limit
    base = dataclasses.replace(base, **repl) if repl else base
    base = base.validate()
    axes = parse_compare(args.compare)
    if not axes:
        return base, [("", base)]
    runs = []
    for combo in itertools.product(*axes):
        change: dict = {}
        for k, v in combo:
            change[k] = v
            change[f"{k}_params"] = {}
        label = ",".join(f"{k}={v}" for k, v in combo)
        runs.append((label, dataclasses.replace(base, **change).validate()))
    return base, runs


def _map_label(spec: str) -> str:
    """A readable name for a map spec: ROS maps are mostly ``<world>/map.yaml``, so say the world."""
    p = Path(spec)
    return p.parent.name if p.stem == "map" and p.parent.name else p.stem


def check_out_dir(out: Path, force: bool) -> None:
    if out.exists() and not out.is_dir():
        raise OutputExistsError(f"output path {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise OutputExistsError(f"output folder {out} is not empty; use --force to write into it")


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
    out = Path(args.out)
    check_out_dir(out, args.force)
    if getattr(args, "bag", False):
        from homenav.extras import require

        require("rosbags", "ros", "--bag")  # before the episodes run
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
    files = write_outputs(out, base, runs, results, animation=not args.no_animation)
    if getattr(args, "bag", False):
        files.extend(write_bags(out, runs, results, args.force))
    if args.json:
        if len(runs) == 1:
            obj = {**results[0].metrics.as_dict(), "output_dir": str(out)}
        else:
            rows = [{"label": lab, **r.metrics.as_dict()} for lab, r in zip(labels, results, strict=True)]
            obj = {"runs": rows, "output_dir": str(out)}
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


def write_plan_files(out: Path, result, suffix: str = "") -> list[Path]:
    """``plan{suffix}.json`` (nav_msgs/Path-shaped, metres) and ``path{suffix}.csv`` of an episode's
    global path (:mod:`homenav.pathio`)."""
    from homenav.pathio import write_path

    m = result.metrics
    meta = dict(planner=m.planner, length_m=m.plan_length_m if m.plan_found else math.nan,
                cost_cells=m.plan_cost_cells if m.plan_found else math.nan,
                jump_points_xy_m=result.jump_points_xy_m)
    return [write_path(out / f"plan{suffix}.json", result.path_xy_m, **meta),
            write_path(out / f"path{suffix}.csv", result.path_xy_m)]


def write_bags(out: Path, runs, results, force: bool) -> list[Path]:
    """One ROS 2 bag folder per run: ``episode/`` (``episode_<label>/`` with ``--compare``), each
    holding ``metadata.yaml`` and ``<folder>.mcap`` (:func:`homenav.rosbag.write_episode_bag`)."""
    from homenav.rosbag import write_episode_bag

    single = len(runs) == 1
    return [write_episode_bag(out / ("episode" if single else f"episode_{_slug(label)}"), r, overwrite=force)
            for (label, _), r in zip(runs, results, strict=True)]


def write_outputs(out: Path, base, runs, results, animation: bool = True) -> list[Path]:
    """Write the figures, animation(s), CSV log(s) and metrics JSON into ``out``; returns the paths."""
    from homenav.plotting.navigation import (
        ffmpeg_available,
        save_animation,
        save_figure,
        trajectory_figure,
        velocity_figure,
        weights_figure,
    )
    from homenav.sim import scenario_to_dict

    out.mkdir(parents=True, exist_ok=True)
    grid = base.load_grid()
    single = len(runs) == 1
    labels = [label or f"{sc.strategy} / {sc.policy}" for label, sc in runs]
    files = [
        save_figure(trajectory_figure(grid, results, labels), out / "trajectory.png"),
        save_figure(velocity_figure(results, labels), out / "velocity.png"),
        save_figure(weights_figure(results, labels), out / "weights.png"),
    ]
    from homenav.plotting.viewer import run_from_episode, write_viewer

    # one page for all runs: --compare's runs are layers that can be switched on and off
    files.append(write_viewer(out / "viewer.html", [run_from_episode(r, lab) for r, lab in zip(
        results, labels, strict=True)], grid, grid.inflated(base.inflation_m)))
    for (label, _), r in zip(runs, results, strict=True):
        suffix = "" if single else f"_{_slug(label)}"
        p = out / f"steps{suffix}.csv"
        atomic_write_text(p, steps_csv(r))
        files.append(p)
        files.extend(write_plan_files(out, r, suffix))
        if animation:
            files.append(save_animation(grid, r, out / f"animation{suffix}.gif"))
            if ffmpeg_available():
                files.append(save_animation(grid, r, out / f"animation{suffix}.mp4"))
    if single:
        record = {"metrics": results[0].metrics.as_dict(), "scenario": scenario_to_dict(runs[0][1])}
    else:
        record = {"runs": [{"label": lab, "metrics": r.metrics.as_dict(), "scenario": scenario_to_dict(sc)}
                           for (lab, sc), r in zip(runs, results, strict=True)]}
    p = out / "metrics.json"
    atomic_write_text(p, json.dumps(record, indent=2) + "\n")
    files.append(p)
    return files
