"""``homenav reproduce``: the paper's Tables 4-11 and Figures 3-10, with statistics and a report."""

from __future__ import annotations

import argparse
import sys


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "reproduce",
        help="run the paper's experiments and write a report beside the paper's numbers",
        description=(
            "Run every experiment of the paper (Tables 4, 5, 6, 7, 9, 10, 11 and Figures 3-10) with "
            "repetitions paired by seed, then write results.csv, report.md and report.html into --out. "
            "An interrupted run started again with the same --out resumes; a folder holding another "
            "configuration is refused (use --force to discard it)."
        ),
    )
    p.add_argument(
        "--reps",
        type=int,
        default=None,
        help="repetitions per configuration (episodes, timing repeats, random query pairs); default 50, "
        "at most 10,000 (HOMENAV_MAX_REPS)",
    )
    p.add_argument(
        "--quick", action="store_true", help="a small smoke run: 3 repetitions unless --reps is given"
    )
    p.add_argument("--out", default="reproduction", help="output folder (default ./reproduction)")
    p.add_argument(
        "--only", default=None, help="comma-separated tables/figures, e.g. T9,T10,F3..F10 (default: all)"
    )
    p.add_argument(
        "--maps",
        default=None,
        help="run Tables 9-11 over more maps: home, layouts:N[:RxC], ros, ros-homes, houseexpo:N, shared, "
        "all (= home,layouts:10,ros-homes,houseexpo:5), or map files, comma-separated (default: the home "
        "map only)",
    )
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: CPU count; at most 4 per core, "
                   "HOMENAV_MAX_WORKERS); never more than there are batches of jobs")
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run the jobs on this Dask distributed scheduler (needs dask[distributed])",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=5.0,
        metavar="S",
        help="seconds to wait for the scheduler before giving up (default 5; at most 3600)",
    )
    p.add_argument("--force", action="store_true", help="discard results of another configuration in --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--no-figures", action="store_true", help="skip Figures 3-10")
    p.add_argument(
        "--timing-rounds",
        type=int,
        default=None,
        metavar="K",
        help="interleaved rounds per planner timing job; each planner's time on a query is its "
        "minimum over them (default 20, at least 2)",
    )
    p.add_argument(
        "--readings",
        default=None,
        metavar="NAMES",
        help="other readings of the paper to run beside SPEC's, each its own scope: on-arrival, one-pass, "
        "fuzzy-movers, fuzzy-ahead, comma-separated, or all (default) / none",
    )
    p.add_argument(
        "--baselines",
        default=None,
        metavar="NAMES",
        help="fixed-weight baselines of Tables 10/11: classic (the paper's, always), tuned, fuzzy-mean, "
        "comma-separated, or all (default)",
    )
    p.add_argument(
        "--tune-grid",
        type=int,
        default=None,
        metavar="N",
        help="the tuned baseline searches the weight simplex in steps of 1/N (default 10)",
    )
    p.add_argument(
        "--tune-seeds",
        type=int,
        default=None,
        metavar="K",
        help="training episode seeds per training map of the strong baselines (default 4)",
    )
    p.add_argument(
        "--sweep",
        default=None,
        metavar="AXES",
        help="when does each claim hold: clutter[=LO:HI:N] (furniture fraction of the cells, default "
        "0:0.1:5), size[=LO:HI:N] (cells a side, default 20:80:4), real[=N] (every ROS map and N "
        "HouseExpo renders, default 10), comma-separated",
    )
    p.add_argument("--sweep-layouts", type=int, default=4, metavar="K",
                   help="generated layouts per sweep level (default 4)")
    p.add_argument("--sweep-reps", type=int, default=10, metavar="R",
                   help="episodes and search pairs per sweep map (default 10)")
    return p


def _tuning(args):
    from homenav.experiments.baselines import TRAIN_EPISODE_SEEDS, TuningSpec

    kw = {}
    if args.tune_grid is not None:
        kw["grid_divisions"] = args.tune_grid
    if args.tune_seeds is not None:
        kw["train_seeds"] = tuple(range(TRAIN_EPISODE_SEEDS[0], TRAIN_EPISODE_SEEDS[0] + args.tune_seeds))
    return TuningSpec(**kw) if kw else None


def run(args) -> int:
    from homenav.experiments import configs
    from homenav.experiments.reproduce import reproduce
    from homenav.experiments.runner import check_connect_timeout, check_scheduler, check_workers
    from homenav.limits import check_optional

    reps = args.reps if args.reps is not None else (3 if args.quick else 50)
    # every flag checked before the output folder is touched
    configs.check_reps(reps)
    for flag in ("tune_grid", "tune_seeds", "timing_rounds", "sweep_layouts", "sweep_reps"):
        name = f"--{flag.replace('_', '-')}"  # ranges: homenav.limits
        check_optional(f"reproduce {name}", getattr(args, flag), name)
    if args.workers is not None:
        check_workers(args.workers)
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
        check_connect_timeout(args.connect_timeout)
    args._interrupt_hint = (
        f"the jobs finished so far are kept in {args.out}/results.jsonl; run the same command again "
        "to resume"
    )
    res = reproduce(
        out=args.out,
        reps=reps,
        only=args.only,
        maps=args.maps,
        workers=args.workers,
        scheduler=args.scheduler,
        force=args.force,
        progress=not args.no_progress,
        connect_timeout_s=args.connect_timeout,
        figures=not args.no_figures,
        **({} if args.timing_rounds is None else {"timing_rounds": args.timing_rounds}),
        readings=args.readings,
        baselines=args.baselines,
        tuning=_tuning(args),
        sweep=args.sweep,
        sweep_layouts=args.sweep_layouts,
        sweep_reps=args.sweep_reps,
    )
    print(
        f"{res.stats.ran} jobs run, {res.stats.skipped} resumed from {res.out / 'results.jsonl'}; "
        f"{res.wall_s:.1f} s"
    )
    for name, why in res.skipped_figures.items():
        print(f"figure {name} skipped: {why}", file=sys.stderr)
    for kind, path in res.files.items():
        print(f"{kind}: {path}")
    return 0
