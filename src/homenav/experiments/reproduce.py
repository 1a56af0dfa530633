"""``reproduce()``: every selected table and figure, run, resumed, reported (the CLI's engine).

Steps: check the inputs (names, repetitions, maps, readings, baselines, sweep); prepare the output
folder (a folder holding a different configuration is refused); find the strong fixed-weight
baselines on their training maps and seeds, or take them from the tuning cache
(:mod:`.baselines`; their episodes are jobs in ``results.jsonl`` like any other); build every
table's rows in every configuration and reading (:mod:`.configs`), the sweep's rows, the timing
jobs of the planner tables (:func:`.jobs.timing_groups`: a table's planners timed together,
interleaved) and the episodes Figures 6-10 are chosen from (:func:`.figures.source_rows`); run the
jobs not yet in ``results.jsonl`` (:mod:`.runner`, on processes or Dask); draw the figures (and
the sweep's, :mod:`.sweeps`); write ``results.csv``, ``report.md``, ``report.html``,
``summary.json`` and ``baselines.json`` (:mod:`.report`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TypedDict, cast

from homenav.errors import InvalidParameterError
from homenav.experiments import configs
from homenav.experiments.figures import make_figures, source_rows
from homenav.experiments.jobs import TIMING_ROUNDS, execute, timing_groups
from homenav.experiments.report import write_report
from homenav.experiments.runner import Job, RunStats, prepare_output, release_output, run_jobs
from homenav.experiments.tables import comparisons, samples


@dataclass
class Reproduction:
    out: Path
    stats: RunStats
    files: dict[str, Path]
    figures: dict[str, Path]
    skipped_figures: dict[str, str]
    wall_s: float


class _RunOptions(TypedDict):
    """The execution options every :func:`run_jobs` call of a reproduction passes on."""

    workers: int
    scheduler: str | None
    progress: bool
    connect_timeout_s: float


#: modules that only present results (report, statistics, figures, CLI): editing them does not change
#: a job's record, so they are left out of the code digest
_PRESENTATION = ("experiments/report.py", "experiments/tables.py", "experiments/stats.py",
                 "experiments/paper.py", "experiments/figures.py", "experiments/readings_report.py",
                 "experiments/sweeps.py", "cli/", "plotting/")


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
    readings: str | None = None,
    baselines: str | None = None,
    tuning=None,
    sweep: str | None = None,
    sweep_layouts: int = 4,
    sweep_reps: int = 10,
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
    readings : str, optional
        ``--readings`` text: the other readings to run, each its own scope (default all,
        :data:`homenav.experiments.configs.READING_NAMES`; ``none``).
    baselines : str, optional
        ``--baselines`` text: fixed-weight baselines (default all: classic, tuned, fuzzy-mean).
    tuning : homenav.experiments.baselines.TuningSpec, optional
        How the strong baselines are searched (default ``TuningSpec()``).
    sweep : str, optional
        ``--sweep`` text (:func:`homenav.experiments.configs.parse_sweep`; default: no sweep).
    sweep_layouts, sweep_reps : int
        Generated layouts per sweep level; episodes and search pairs per sweep map.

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
    from homenav.experiments.baselines import TuningSpec, tune_baselines

    t0 = time.perf_counter()
    reps = configs.check_reps(reps)
    names = configs.parse_only(only)
    map_ids = configs.parse_maps(maps)
    reading_names = configs.parse_readings(readings)
    baseline_names = configs.parse_baselines(baselines)
    sweep_spec = configs.parse_sweep(sweep, sweep_layouts, sweep_reps)
    timing_groups([], timing_rounds)  # a bad round count is refused before anything is written
    tuning = TuningSpec() if tuning is None else tuning
    if not isinstance(tuning, TuningSpec):
        raise InvalidParameterError(f"tuning must be a TuningSpec, got {type(tuning).__name__}")
    eval_maps = tuple(map_ids) + (tuple(m for lv in sweep_spec.levels for m in lv.maps) if sweep_spec else ())
    eval_seeds = tuple(range(max(reps, sweep_reps if sweep_spec else 0)))
    strong_wanted = set(baseline_names) - {"classic"}
    needs_baselines = bool(strong_wanted) and (any(t in names for t in ("T10", "T11"))
                                               or sweep_spec is not None)
    if needs_baselines:
        tuning.check_disjoint(eval_maps, eval_seeds)
    workers = default_workers() if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidParameterError(f"workers must be a positive integer, got {workers!r}")
    if scheduler is not None and not str(scheduler).startswith(("tcp://", "tls://", "inproc://", "ws://")):
        raise InvalidParameterError(f"scheduler address must look like tcp://HOST:PORT, got {scheduler!r}")
    from homenav import __version__

    # the code is part of the fingerprint: results of other code (a new DWA default, say) are not
    # mixed in; a rerun into the same folder is refused until --force, then everything reruns
    options = {"reps": reps, "only": list(names), "maps": [configs.map_label(m) for m in map_ids],
               "homenav": __version__, "code": code_digest(), "timing_rounds": timing_rounds,
               "readings": list(reading_names), "baselines": list(baseline_names)}
    if needs_baselines:
        options["tuning"] = tuning.as_dict()
    if sweep_spec is not None:
        options["sweep"] = {"scopes": [lv.scope for lv in sweep_spec.levels], "layouts": sweep_layouts,
                            "reps": sweep_reps}
    out_dir = prepare_output(out, options, force=force)  # locked: one writer per folder
    try:
        run_kw: _RunOptions = {"workers": workers, "scheduler": scheduler, "progress": progress,
                               "connect_timeout_s": connect_timeout_s}
        strong = None
        tune_ran = tune_skipped = 0
        if needs_baselines:
            def run_training(jobs):
                nonlocal tune_ran, tune_skipped
                recs, st = run_jobs(jobs, execute, out_dir, desc="tuning baselines", **run_kw)
                tune_ran += st.ran
                tune_skipped += st.skipped
                return recs

            # a reading's fuzzy distance_input is the name of a fuzzy policy input (a str)
            fuzzy_inputs = ["any"] + [cast(str, dict(r.fuzzy_params)["distance_input"])
                                      for r in configs.READINGS if r.fuzzy_params and r.name in reading_names]
            strong = tune_baselines(run_training, configs.PRIMARY_CONFIG, tuning,
                                    tuple(fuzzy_inputs) if "fuzzy-mean" in strong_wanted else (),
                                    tuned="tuned" in strong_wanted, code=code_digest())
            from homenav.fileio import atomic_write_text

            atomic_write_text(out_dir / "baselines.json",
                              json.dumps(strong.as_dict(), indent=1, sort_keys=True))
        rows = configs.build_rows(names, reps, map_ids, reading_names, strong)
        if sweep_spec is not None:
            rows += configs.sweep_rows(sweep_spec, strong)
        groups = timing_groups(rows, timing_rounds)
        fig_rows = source_rows(names, reps, map_ids[0]) if figures else []
        # cheap planner queries first, then the timing jobs, then episodes: the bar's ETA settles on the
        # long part (the runner runs each distinct job once, so figure rows equal to table rows are free)
        # the second timing pass runs last, apart in time (and often in another process) from the first
        jobs = [Job.make(r.kind, r.config, s) for r in rows if r.kind == "plan" for s in r.seeds]
        jobs += [j for g in groups for j in g.jobs]
        jobs += [Job.make(r.kind, r.config, s) for r in rows + fig_rows if r.kind != "plan" for s in r.seeds]
        jobs += [j for g in groups for j in g.repeats]
        records, stats = run_jobs(jobs, execute, out_dir, **run_kw)
        stats.ran += tune_ran
        stats.skipped += tune_skipped
        figs: dict[str, Path] = {}
        skipped: dict[str, str] = {}
        captions: dict[str, str] = {}
        if figures:
            figs, skipped, captions = make_figures(names, out_dir, samples(fig_rows, records), fig_rows,
                                                   map_ids[0])
        sweep_figs: dict = {}
        if sweep_spec is not None and figures:
            from homenav.experiments.sweeps import make_sweep_figures

            sweep_rows_ = [r for r in rows if configs.is_sweep_scope(r.scope)]
            sweep_figs = make_sweep_figures(out_dir, sweep_spec, comparisons(sweep_rows_, samples(sweep_rows_,
                                                                                                    records)))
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
            baselines=strong,
            sweep=sweep_spec,
            sweep_figures=sweep_figs,
        )
    finally:
        release_output(out_dir)
    return Reproduction(out_dir, stats, files, figs, skipped, time.perf_counter() - t0)
