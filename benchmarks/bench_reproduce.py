"""Timing of the reproduction: per-job costs, and a small reproduction in-process vs processes vs Dask.

Run: ``.venv/bin/python benchmarks/bench_reproduce.py [--reps 3] [--full]``.
``--full`` also times the full default reproduction (every table and figure, 50 reps, home map,
2 workers): the number the README quotes (target: at most 5 minutes on a 2-core machine). The same
measurement from the shell: ``time .venv/bin/homenav reproduce --out /tmp/repro --workers 2``.
Prints medians; ratios are against the first row of each block.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from homenav.experiments import configs
from homenav.experiments.jobs import execute
from homenav.experiments.reproduce import reproduce
from homenav.experiments.runner import Job


def per_job(repeats: int = 5) -> list[tuple[str, float]]:
    cases = [
        (
            "plan: dijkstra, fixed query",
            Job.make("plan", configs.plan_config("home", "fixed", 0, "dijkstra", {}), 0),
        ),
        ("plan: jps, fixed query", Job.make("plan", configs.plan_config("home", "fixed", 0, "jps", {}), 0)),
        (
            "plan: adaptive-jps, fixed query",
            Job.make("plan", configs.plan_config("home", "fixed", 0, "adaptive-jps", {}), 0),
        ),
    ]
    for strat, pol in (
        ("all-jump-points", "fixed"),
        ("look-ahead", "fixed"),
        ("look-ahead", "fuzzy"),
        ("look-ahead", "pso"),
    ):
        d = configs.BASE_DISTANCE if strat == "look-ahead" else None
        cases.append(
            (
                f"episode: {strat} + {pol}",
                Job.make("episode", configs.episode_config("home", strat, d, pol), 0),
            )
        )
    out = []
    for label, job in cases:
        execute(job)  # compile / warm caches
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            execute(job)
            ts.append(time.perf_counter() - t0)
        out.append((label, statistics.median(ts)))
    return out


def small_runs(reps: int) -> list[tuple[str, float]]:
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, kw in (
            ("in-process (workers=1)", {"workers": 1}),
            ("processes (workers=2)", {"workers": 2}),
        ):
            t0 = time.perf_counter()
            reproduce(Path(tmp) / label.split()[0], reps=reps, progress=False, figures=False, **kw)
            out.append((label, time.perf_counter() - t0))
        try:
            import distributed
        except ImportError:
            return out
        with distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1"
        ) as cluster:
            t0 = time.perf_counter()
            reproduce(
                Path(tmp) / "dask",
                reps=reps,
                progress=False,
                figures=False,
                scheduler=cluster.scheduler_address,
            )
            out.append(("dask LocalCluster (2 processes)", time.perf_counter() - t0))
    return out


def table(title: str, rows: list[tuple[str, float]]) -> None:
    print(f"\n{title}")
    base = rows[0][1]
    w = max(len(r[0]) for r in rows)
    print(f"{'case':<{w}}  {'median s':>10}  {'ratio':>7}")
    for label, t in rows:
        print(f"{label:<{w}}  {t:>10.4f}  {t / base:>7.2f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--full", action="store_true")
    a = ap.parse_args()
    table("per job (median of 5, after a warm-up)", per_job())
    table(f"whole reproduction without figures, reps={a.reps} (one run each)", small_runs(a.reps))
    if a.full:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            reproduce(Path(tmp) / "full", reps=50, workers=2, progress=True)
            table(
                "full default reproduction (every table and figure, 50 reps, 2 workers)",
                [("full", time.perf_counter() - t0)],
            )


if __name__ == "__main__":
    main()
