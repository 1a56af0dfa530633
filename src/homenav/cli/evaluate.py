"""homenav evaluate: the navigation benchmark -- arrival rate and failure causes on your maps.

Runs one episode per (map, seeded start/goal pair, configuration, policy), diagnoses every
failure (stall, oscillation, wall or mover collision, timeout while progressing, no path, refused)
and prints per map group and configuration the arrival rate with a 95 % confidence interval, the
mean time and speed of the arrivals, travelled over planned length, the minimum clearance and the
count per cause. Writes into ``--out``: ``episodes.csv`` (one row per episode), ``summary.md`` and
``summary.csv``, ``pairs.csv`` (the pairs used, each with its episode's seed: pass it back, or
any of its rows, with ``--pairs-file`` to rerun the same episodes) and ``failures/`` (one
trajectory figure per failed episode, the failure point marked and the moving obstacles where
they were at that moment).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import math
import sys
from pathlib import Path

from homenav.errors import InvalidParameterError
from homenav.fileio import atomic_write_text
from homenav.limits import check_value

EPILOG = """map names (the grammar of every command, homenav.tasks.maps):
  FILE               a map file (.yaml ROS map, .map Moving AI, .json/.png HouseExpo, image)
  home               the built-in home map
  paper              the paper scenario: home map, fixed query, two shuttling obstacles (--pairs = seeds)
  layout:SEED        one generated home layout (layout:SEED:RxC another size), one pair
  layouts:N, layouts:A-B   generated home layouts with seeds 0..N-1 or A..B, one pair each
  ros, ros:NAME, ros-homes every shared ROS map under $HOMENAV_DATA (../shared/data), one, the two homes
  houseexpo, houseexpo:N   every shared HouseExpo plan, the first N renders
  shared             ros and houseexpo

examples:
  homenav evaluate --map ros --pairs 20 --seed 0 --workers 2
  homenav evaluate --map houseexpo --pairs 3 --config paper,default --policy fixed,fuzzy
  homenav evaluate --map paper --pairs 100 --out eval-paper
  homenav evaluate --map layouts:50 --obstacles 2
  homenav evaluate --pairs-file eval/pairs.csv --config default --out rerun
  homenav evaluate --map shared --pairs 10 --sensing lidar --workers 2
  homenav evaluate --map ros-homes --pairs 20 --sensing lidar --unmapped 2
  homenav evaluate --map houseexpo --pairs 5 --sensing lidar --closed-doors alt
"""


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "evaluate",
        help="navigation benchmark: arrival rate and failure causes over seeded start/goal pairs",
        description=(__doc__ or "").split("\n\n")[0],
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--map", action="append", default=None, metavar="NAME|FILE",
                   help="map(s) to evaluate on (repeatable, or comma-separated); see below")
    p.add_argument("--pairs", type=int, default=10, metavar="N",
                   help="start/goal pairs per map (seeds for 'paper'; layouts take one each); default 10")
    p.add_argument("--pairs-file", action="append", default=None, metavar="CSV",
                   help="run exactly the pairs of this file (written as pairs.csv by an earlier run, "
                        "with each episode's seed: any of its rows alone replays that episode); "
                        "repeatable: the files' pairs one after another")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the pairs and of the episodes (default 0; a pairs file's seed column, "
                        "when it has one, gives its episodes' seeds)")
    p.add_argument("--obstacles", type=int, default=0, metavar="K",
                   help="shuttling obstacles laid across each pair's global path (default 0)")
    p.add_argument("--config", default="default", metavar="NAMES",
                   help="configuration(s), comma-separated: default, paper (default: default)")
    p.add_argument("--policy", default="fuzzy", metavar="NAMES",
                   help="weight policy/policies, comma-separated: fixed, fuzzy, pso (default fuzzy)")
    p.add_argument("--time-limit", default="auto", metavar="S|auto",
                   help="episode time limit in seconds; auto = max(60, 4 x plan length / v_max)")
    p.add_argument("--sensing", default="ground-truth", metavar="MODE",
                   help="ground-truth (the simulator tells the robot the truth; default), lidar (a LiDAR, "
                        "odometry and tracking: the LDS-01 preset) or lidar:PRESET (ideal, lds-01, lds-02, "
                        "rplidar-a1m8)")
    world = p.add_mutually_exclusive_group()
    world.add_argument("--unmapped", type=int, default=0, metavar="K",
                       help="lay K boxes the map does not have on each route, where a way round exists (1-5)")
    world.add_argument("--closed-doors", nargs="?", const="any", default=None, metavar="any|alt|none",
                       help="close a doorway of each route that the map shows open: any, one with another "
                            "route (alt), or one without (none; the episode should end 'blocked')")
    p.add_argument("--unknown", metavar="free|occupied", default=None,
                   help="what a ROS map's unknown cells become (default occupied)")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="parallel processes (default 1)")
    p.add_argument("--out", default="homenav-eval", metavar="DIR",
                   help="output folder (default homenav-eval)")
    p.add_argument("--force", action="store_true", help="write into an existing non-empty output folder")
    p.add_argument("--no-figures", action="store_true", help="do not draw the failure figures")
    p.add_argument("--json", action="store_true", help="print the summary as JSON lines on stdout")
    return p


def _names(text: str, what: str, valid) -> list[str]:
    from homenav.errors import unknown_name

    names = [t.strip() for t in text.split(",")]
    if not all(names):
        raise InvalidParameterError(f"--{what} {text!r}: empty name")
    for n in names:
        if n not in valid:
            raise unknown_name(what, n, valid)
    return list(dict.fromkeys(names))


def _time_limit(text: str) -> float | None:
    if text == "auto":
        return None
    try:
        v = float(text)
    except ValueError:
        raise InvalidParameterError(
            f"--time-limit must be a number of seconds or 'auto', got {text!r}") from None
    return check_value("evaluate --time-limit", v, "--time-limit")


#: the entries evaluate writes into its folder (fnmatch patterns): what --force replaces
OUTPUT_NAMES = ("episodes.csv", "summary.csv", "summary.md", "pairs.csv", "failures")


def _check(args) -> None:
    for flag in ("pairs", "seed", "obstacles", "workers"):  # ranges: homenav.limits
        check_value(f"evaluate --{flag}", getattr(args, flag), f"--{flag}")
    if args.map is None and args.pairs_file is None:
        raise InvalidParameterError("give --map (e.g. --map ros) or --pairs-file")


def _sensing_and_world(args) -> tuple[str, str]:
    """The ``--sensing`` text (checked) and the world change of ``--unmapped`` / ``--closed-doors``."""
    from homenav.sim.sensing import SensingConfig
    from homenav.tasks.world_changes import parse_world

    try:
        SensingConfig.coerce(args.sensing)
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"--sensing: {exc}") from None
    world = ""
    if args.unmapped:
        world = f"unmapped:{args.unmapped}"
    elif args.closed_doors is not None:
        world = f"door:{args.closed_doors}"
    if world:
        try:
            parse_world(world)
        except InvalidParameterError as exc:
            flag = "unmapped" if args.unmapped else "closed-doors"
            raise InvalidParameterError(f"--{flag}: {exc}") from None
    return args.sensing, world


def run(args) -> int:
    from homenav.experiments import evaluate as ev
    from homenav.fileio import OutputFolder
    from homenav.local.policies import POLICY_NAMES
    from homenav.maps import check_unknown
    from homenav.sim.presets import CONFIG_NAMES
    from homenav.tasks.maps import expand_maps
    from homenav.tasks.pairs import format_pairs
    from homenav.tasks.task import build_tasks, read_pairs_files, suite_pairs

    _check(args)
    sensing, world = _sensing_and_world(args)
    configs = _names(args.config, "configuration", CONFIG_NAMES)
    policies = _names(args.policy, "policy", POLICY_NAMES)
    limit = _time_limit(args.time_limit)
    out = Path(args.out)

    specs = [s for m in (args.map or []) for s in m.split(",")]
    unknown = "occupied" if args.unknown is None else check_unknown(args.unknown, "--unknown")
    entries = [dataclasses.replace(e, unknown=unknown) for e in expand_maps(specs)] if specs else []
    pairs = None
    if args.pairs_file is not None:
        pairs = read_pairs_files(args.pairs_file, unknown)
    tasks = build_tasks(entries, args.pairs, args.seed, configs, policies, args.obstacles, limit,
                        pairs=pairs, unknown=unknown, sensing=sensing, world=world)

    # checked and locked before the work; everything is written into a staging folder and moved
    # into place at the end, so an error or Ctrl-C leaves the folder as it was
    folder = OutputFolder(out, force=args.force, owned=OUTPUT_NAMES, what="output folder")
    folder.open()
    try:
        fig_dir = folder.stage("failures")
        figures: list[Path] = []

        def on_failure(task, row):
            from homenav.plotting.failures import failure_figure_path, save_failure_figure
            from homenav.plotting.viewer import run_from_episode, write_viewer

            p = failure_figure_path(fig_dir, task)
            save_failure_figure(row["result"], row, p)
            figures.append(p)
            # the episode to scrub through, beside its figure
            r = row["result"]
            grid = r.scenario.load_grid()
            run = run_from_episode(r, f"{task.config} / {task.policy}")
            write_viewer(p.with_suffix(".html"), [run], grid, grid.inflated(r.scenario.inflation_m),
                         title=f"{task.entry.label}: {row['cause']} -- {row.get('detail', '')}")

        bar = None
        if sys.stderr.isatty():
            from tqdm import tqdm

            bar = tqdm(total=len(tasks), unit="episode", desc="evaluate", file=sys.stderr, leave=False)
        try:
            rows = ev.run_tasks(tasks, args.workers, progress=bar.update if bar else None,
                                on_failure=None if args.no_figures else on_failure)
        finally:
            if bar is not None:
                bar.close()
        summary = ev.summarise(rows)
        table = ev.format_summary(summary)
        with folder.reporting():
            atomic_write_text(folder.stage("episodes.csv"), _csv(rows, ev.EPISODE_COLUMNS))
            atomic_write_text(folder.stage("summary.csv"), _csv(summary, list(summary[0]) if summary else []))
            atomic_write_text(folder.stage("summary.md"), table + "\n")
            atomic_write_text(folder.stage("pairs.csv"), format_pairs(suite_pairs(tasks)))
        folder.commit()
    finally:
        folder.close()
    if args.json:
        import json

        for s in summary:
            print(json.dumps({k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                              for k, v in s.items()}))
    else:
        print(table)
        n_fail = sum(1 for r in rows if r["cause"] != "reached")
        print(f"{len(rows)} episodes, {n_fail} failed; wrote episodes.csv, summary.md, summary.csv, pairs.csv"
              + (f" and {len(figures)} failure figures" if figures else "") + f" to {out}/")
    return 0


def _csv(rows: list[dict], cols) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    return buf.getvalue()


def _cell(v) -> str:
    if isinstance(v, float):
        return "" if not math.isfinite(v) else repr(v)
    return "" if v is None else str(v)
