"""Run many independent jobs, in-process, on local processes or on a Dask cluster, resumably.

A :class:`Job` is one unit of work (one planner query, one simulated episode): a kind, a
configuration (JSON-able dict) and a seed. Its key ``kind|config-json|seed`` is unique. A job
function ``fn(job) -> dict`` must depend on the job only (same job, same record); then the
results do not depend on where or in which order jobs run.

Output folder layout (written by :func:`run_jobs`):

* ``manifest.json``: the configuration fingerprint of the run. A folder whose manifest differs is
  refused (:class:`homenav.errors.OutputExistsError`) unless ``force`` wipes it.
* ``results.jsonl``: append-only, one JSON record per finished job, flushed as each arrives.
  On restart, keys already present are skipped, so an interrupted run resumes and nothing is
  counted twice. A torn last line (a kill mid-write) is dropped and the file truncated to the
  last whole record before appending.

Execution: ``workers <= 1`` runs in this process; ``workers > 1`` uses a
``concurrent.futures.ProcessPoolExecutor``; ``scheduler="tcp://host:port"`` submits to a Dask
distributed scheduler (optional dependency ``dask[distributed]``) with a connect timeout, so an
unreachable scheduler is a clear error within seconds. Jobs travel in small batches to keep
per-task overhead low. A tqdm progress bar with ETA goes to stderr.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from homenav.errors import HomenavError, InvalidParameterError, OutputExistsError
from homenav.fileio import atomic_write_text

RESULTS = "results.jsonl"
MANIFEST = "manifest.json"
FORMAT_VERSION = 1


class ClusterError(HomenavError):
    """The Dask scheduler cannot be reached or Dask is not installed."""


def canonical(obj) -> str:
    """Canonical JSON (sorted keys, no spaces): the form keys and fingerprints are made of."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


@dataclass(frozen=True)
class Job:
    """One unit of work. ``config`` is stored as canonical JSON so the job is hashable and picklable."""

    kind: str
    config_json: str
    seed: int

    @classmethod
    def make(cls, kind: str, config: dict, seed: int) -> Job:
        return cls(kind, canonical(config), int(seed))

    @property
    def config(self) -> dict:
        return json.loads(self.config_json)

    @property
    def key(self) -> str:
        return f"{self.kind}|{self.config_json}|{self.seed}"


@dataclass
class RunStats:
    total: int = 0
    skipped: int = 0
    ran: int = 0
    keys_done: set = field(default_factory=set)


def fingerprint(options: dict) -> str:
    """SHA-256 of the canonical JSON of ``options`` (the settings that decide the jobs)."""
    return hashlib.sha256(canonical({"format": FORMAT_VERSION, **options}).encode()).hexdigest()


def prepare_output(out_dir: str | os.PathLike, options: dict, force: bool = False) -> Path:
    """Create or reopen ``out_dir`` for a run with ``options``.

    Same fingerprint: reopen (resume). Different fingerprint, or results without a manifest:
    :class:`OutputExistsError` unless ``force``, which deletes the folder's previous results.
    """
    out = Path(out_dir)
    fp = fingerprint(options)
    man = out / MANIFEST
    if out.exists() and not out.is_dir():
        raise OutputExistsError(f"output path {out} exists and is not a folder")
    if man.is_file():
        try:
            old = json.loads(man.read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("fingerprint") != fp:
            if not force:
                raise OutputExistsError(
                    f"output folder {out} holds results of a different configuration "
                    f"(manifest {old.get('options')!r}, this run {options!r}); use another folder "
                    "or --force to discard them"
                )
            _wipe(out)
    elif (out / RESULTS).exists():
        if not force:
            raise OutputExistsError(f"output folder {out} holds results without a manifest; use --force")
        _wipe(out)
    out.mkdir(parents=True, exist_ok=True)
    if not man.is_file():
        atomic_write_text(man, json.dumps({"fingerprint": fp, "options": options}, indent=2, sort_keys=True))
    return out


def _wipe(out: Path) -> None:
    for child in out.iterdir():
        if child.is_dir():
            shutil.rmtree(child)
        else:
            child.unlink()


def load_results(path: str | os.PathLike) -> dict[str, dict]:
    """Records of ``results.jsonl`` by key; a torn final line is dropped (and the file truncated)."""
    path = Path(path)
    out: dict[str, dict] = {}
    if not path.is_file():
        return out
    good_end = 0
    with open(path, "rb") as fh:
        data = fh.read()
    pos = 0
    while pos < len(data):
        nl = data.find(b"\n", pos)
        if nl < 0:
            break  # no newline: an unfinished record
        line = data[pos:nl]
        try:
            rec = json.loads(line)
            out.setdefault(rec["key"], rec)
        except (ValueError, KeyError):
            break
        pos = nl + 1
        good_end = pos
    if good_end < len(data):
        with open(path, "r+b") as fh:
            fh.truncate(good_end)
    return out


def _batches(jobs: Sequence[Job], size: int) -> list[list[Job]]:
    return [list(jobs[i : i + size]) for i in range(0, len(jobs), size)]


def run_batch(fn: Callable[[Job], dict], jobs: list[Job]) -> list[tuple[str, dict]]:
    """Run ``fn`` on each job of a batch (the function shipped to workers)."""
    return [(j.key, fn(j)) for j in jobs]


def run_jobs(
    jobs: Iterable[Job],
    fn: Callable[[Job], dict],
    out_dir: str | os.PathLike,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    batch_size: int | None = None,
    connect_timeout_s: float = 5.0,
    desc: str = "reproduce",
) -> tuple[dict[str, dict], RunStats]:
    """Run every job not yet in ``out_dir/results.jsonl``; return all records by key and counts.

    ``out_dir`` must have been prepared by :func:`prepare_output`. Records are
    ``{"key", "kind", "config", "seed", "result"}``.
    """
    if isinstance(workers, bool) or int(workers) < 1:
        raise InvalidParameterError(f"workers must be a positive integer, got {workers!r}")
    workers = int(workers)
    out = Path(out_dir)
    path = out / RESULTS
    done = load_results(path)
    unique: dict[str, Job] = {}
    for j in jobs:
        unique.setdefault(j.key, j)
    todo = [j for k, j in unique.items() if k not in done]
    stats = RunStats(total=len(unique), skipped=len(unique) - len(todo))
    if todo:
        by_key = {j.key: j for j in todo}
        nslots = workers if scheduler is None else max(workers, 2)
        size = batch_size or max(1, min(16, len(todo) // (nslots * 8) or 1))
        batches = _batches(todo, size)
        bar = _bar(len(todo), desc, progress)
        with open(path, "a", encoding="utf-8") as fh:

            def record(pairs: list[tuple[str, dict]]) -> None:
                for key, result in pairs:
                    if key in done:
                        continue
                    j = by_key[key]
                    rec = {"key": key, "kind": j.kind, "config": j.config, "seed": j.seed, "result": result}
                    fh.write(canonical(rec) + "\n")
                    fh.flush()
                    done[key] = json.loads(canonical(rec))
                    stats.ran += 1
                    bar.update(1)

            try:
                if scheduler is not None:
                    _run_dask(fn, batches, scheduler, connect_timeout_s, record)
                elif workers == 1:
                    for b in batches:
                        record(run_batch(fn, b))
                else:
                    _run_pool(fn, batches, workers, record)
            finally:
                bar.close()
    stats.keys_done = set(done)
    return {k: done[k] for k in unique}, stats


def _bar(total: int, desc: str, enabled: bool):
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        enabled = False
    if not enabled:
        return _NoBar()
    return tqdm(total=total, desc=desc, file=sys.stderr, unit="job", smoothing=0.1, dynamic_ncols=True)


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _run_pool(fn, batches, workers, record) -> None:
    with ProcessPoolExecutor(max_workers=workers) as pool:
        pending = set()
        it = iter(batches)
        # keep a bounded number of batches in flight so an interrupt loses little
        for b in it:
            pending.add(pool.submit(run_batch, fn, b))
            if len(pending) >= workers * 4:
                break
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                record(f.result())
                nxt = next(it, None)
                if nxt is not None:
                    pending.add(pool.submit(run_batch, fn, nxt))


def connect_dask(scheduler: str, connect_timeout_s: float = 5.0):
    """A ``distributed.Client`` for ``scheduler`` (or a LocalCluster object), or a :class:`ClusterError`."""
    try:
        from distributed import Client
    except ImportError:
        raise ClusterError(
            "--scheduler needs the optional dependency dask[distributed]: pip install 'homenav[cluster]'"
        ) from None
    if isinstance(scheduler, str) and not scheduler.startswith(("tcp://", "tls://", "inproc://", "ws://")):
        raise InvalidParameterError(f"scheduler address must look like tcp://HOST:PORT, got {scheduler!r}")
    try:
        return Client(scheduler, timeout=f"{connect_timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ClusterError(
            f"cannot reach the Dask scheduler at {scheduler} within {connect_timeout_s:g} s: {exc}"
        ) from None


def _run_dask(fn, batches, scheduler, connect_timeout_s, record) -> None:
    from distributed import as_completed

    client = connect_dask(scheduler, connect_timeout_s)
    try:
        with client.as_current():
            futures = client.map(run_batch, [fn] * len(batches), batches, pure=False)
            for fut in as_completed(futures):
                record(fut.result())
                fut.release()
    finally:
        client.close()
