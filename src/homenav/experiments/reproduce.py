"""``reproduce()``: every selected table and figure, run, resumed, reported (the CLI's engine).

Steps: check the inputs (names, repetitions, maps); prepare the output folder (a folder holding a
different configuration is refused); build every table's rows (:mod:`.configs`); run the jobs not
yet in ``results.jsonl`` (:mod:`.runner`, on processes or Dask); draw the figures; write
``results.csv``, ``report.md`` and ``report.html`` (:mod:`.report`).
"""

from __future__ import annotations

import functools
import hashlib
import os
import time
from dataclasses import dataclass
from pathlib import Path

from homenav.errors import InvalidParameterError
from homenav.experiments import configs
from homenav.experiments.figures import make_figures
from homenav.experiments.jobs import execute
from homenav.experiments.report import write_report
from homenav.experiments.runner import Job, RunStats, prepare_output, release_output, run_jobs


@dataclass
class Reproduction:
    out: Path
    stats: RunStats
    files: dict[str, Path]
    figures: dict[str, Path]
    skipped_figures: dict[str, str]
    wall_s: float


#: modules that only present results (report, statistics, figures, CLI): editing them does not change
#: a job's record, so they are left out of the code digest
_PRESENTATION = ("experiments/report.py", "experiments/tables.py", "experiments/stats.py",
                 "experiments/paper.py", "experiments/figures.py", "cli/", "plotting/")


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """SHA-256 (first 16 hex digits) of the homenav sources that decide the jobs' results, computed
    once per process."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        rel = p.relative_to(root).as_posix()
        if rel.startswith(_PRESENTATION):
            continue
        h.update(rel.encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def reproduce(
    out: str | os.PathLike = "reproduction",
    reps: int = 50,
    only: str | None = None,
    maps: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    force: bool = False,
    progress: bool = True,
    connect_timeout_s: float = 5.0,
    figures: bool = True,
) -> Reproduction:
    t0 = time.perf_counter()
    reps = configs.check_reps(reps)
    names = configs.parse_only(only)
    map_ids = configs.parse_maps(maps)
    workers = default_workers() if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidParameterError(f"workers must be a positive integer, got {workers!r}")
    if scheduler is not None and not str(scheduler).startswith(("tcp://", "tls://", "inproc://", "ws://")):
        raise InvalidParameterError(f"scheduler address must look like tcp://HOST:PORT, got {scheduler!r}")
    from homenav import __version__

    # the code is part of the fingerprint: results of other code (a new DWA default, say) are not
    # mixed in; a rerun into the same folder is refused until --force, then everything reruns
    options = {"reps": reps, "only": list(names), "maps": [configs.map_label(m) for m in map_ids],
               "homenav": __version__, "code": code_digest()}
    out_dir = prepare_output(out, options, force=force)  # locked: one writer per folder
    try:
        rows = configs.build_rows(names, reps, map_ids)
        # cheap planner queries first, then episodes: the bar's ETA settles on the long part
        jobs = [
            Job.make(r.kind, r.config, s)
            for r in sorted(rows, key=lambda r: r.kind != "plan")
            for s in r.seeds
        ]
        records, stats = run_jobs(
            jobs,
            execute,
            out_dir,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            connect_timeout_s=connect_timeout_s,
        )
        figs, skipped = ({}, {})
        if figures:
            figs, skipped = make_figures(names, out_dir)
        wall = time.perf_counter() - t0
        files = write_report(
            out_dir,
            rows,
            records,
            options,
            figs,
            timing={
                "jobs_run": stats.ran,
                "jobs_skipped": stats.skipped,
                "wall_s": wall,
                "skipped_figures": skipped,
            },
        )
    finally:
        release_output(out_dir)
    return Reproduction(out_dir, stats, files, figs, skipped, time.perf_counter() - t0)
