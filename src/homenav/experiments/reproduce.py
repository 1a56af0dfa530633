"""``reproduce()``: every selected table and figure, run, resumed, reported (the CLI's engine).

Steps: check the inputs (names, repetitions, maps); prepare the output folder (a folder holding a
different configuration is refused); build every table's rows (:mod:`.configs`), the timing jobs of
the planner tables (:func:`.jobs.timing_groups`: a table's planners timed together, interleaved) and
the episodes Figures 6-10 are chosen from (:func:`.figures.source_rows`); run the jobs not yet in
``results.jsonl`` (:mod:`.runner`, on processes or Dask); draw the figures; write ``results.csv``,
``report.md``, ``report.html`` and ``summary.json`` (:mod:`.report`).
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
from homenav.experiments.figures import make_figures, source_rows
from homenav.experiments.jobs import TIMING_ROUNDS, execute, timing_groups
from homenav.experiments.report import write_report
from homenav.experiments.runner import Job, RunStats, prepare_output, release_output, run_jobs
from homenav.experiments.tables import samples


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
    timing_rounds: int = TIMING_ROUNDS,
) -> Reproduction:
    """Run (or resume) the selected tables and figures into ``out`` and write the report.

    Parameters
    ----------
    out : path
        Output folder (relative or absolute).
    reps : int
        Repetitions per configuration (episodes, timing repeats, random query pairs).
    only : str, optional
        Tables and figures, e.g. ``"T9,F5"`` (default: all).
    maps : str, optional
        ``--maps`` text (default: the home map).
    workers, scheduler, force, progress, connect_timeout_s, figures
        Execution options (see ``homenav reproduce --help``).
    timing_rounds : int
        Interleaved rounds per timing job (>= 2); each planner's time is its minimum over them.

    Returns
    -------
    Reproduction

    Raises
    ------
    InvalidParameterError
        On a bad name, count, map or address.
    OutputExistsError
        If ``out`` holds results of another configuration and ``force`` is not set.
    """
    t0 = time.perf_counter()
    reps = configs.check_reps(reps)
    names = configs.parse_only(only)
    map_ids = configs.parse_maps(maps)
    rows = configs.build_rows(names, reps, map_ids)
    groups = timing_groups(rows, timing_rounds)
    workers = default_workers() if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidParameterError(f"workers must be a positive integer, got {workers!r}")
    if scheduler is not None and not str(scheduler).startswith(("tcp://", "tls://", "inproc://", "ws://")):
        raise InvalidParameterError(f"scheduler address must look like tcp://HOST:PORT, got {scheduler!r}")
    from homenav import __version__

    # the code is part of the fingerprint: results of other code (a new DWA default, say) are not
    # mixed in; a rerun into the same folder is refused until --force, then everything reruns
    options = {"reps": reps, "only": list(names), "maps": [configs.map_label(m) for m in map_ids],
               "homenav": __version__, "code": code_digest(), "timing_rounds": timing_rounds}
    out_dir = prepare_output(out, options, force=force)  # locked: one writer per folder
    try:
        fig_rows = source_rows(names, reps, map_ids[0]) if figures else []
        # cheap planner queries first, then the timing jobs, then episodes: the bar's ETA settles on the
        # long part (the runner runs each distinct job once, so figure rows equal to table rows are free)
        # the second timing pass runs last, apart in time (and often in another process) from the first
        jobs = [Job.make(r.kind, r.config, s) for r in rows if r.kind == "plan" for s in r.seeds]
        jobs += [j for g in groups for j in g.jobs]
        jobs += [Job.make(r.kind, r.config, s) for r in rows + fig_rows if r.kind != "plan" for s in r.seeds]
        jobs += [j for g in groups for j in g.repeats]
        records, stats = run_jobs(
            jobs,
            execute,
            out_dir,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            connect_timeout_s=connect_timeout_s,
        )
        figs, skipped, captions = ({}, {}, {})
        if figures:
            figs, skipped, captions = make_figures(names, out_dir, samples(fig_rows, records), fig_rows,
                                                   map_ids[0])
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
            captions=captions,
        )
    finally:
        release_output(out_dir)
    return Reproduction(out_dir, stats, files, figs, skipped, time.perf_counter() - t0)
