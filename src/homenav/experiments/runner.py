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

One writer per folder: :func:`prepare_output` takes the folder's OS lock
(:class:`homenav.fileio.FolderLock`) before it reads the manifest, and keeps it until
:func:`release_output` or the end of the process (the OS drops it however the process ends, so
a killed run never blocks the next). A second run on the same folder, from any process, is
refused at once with :class:`homenav.errors.OutputInUseError`; two configurations can never mix
in one ``results.jsonl``.

Execution: ``workers <= 1`` runs in this process; ``workers > 1`` uses a ``multiprocessing`` pool
of at most ``min(workers, batches)`` processes (``workers`` itself at most
:func:`homenav.limits.max_workers`); ``scheduler="tcp://host:port"`` submits to a Dask
distributed scheduler (optional dependency ``dask[distributed]``) with a connect timeout, so an
unreachable scheduler is a clear error within seconds. Jobs travel in small batches to keep
per-task overhead low. A tqdm progress bar with ETA goes to stderr. On Ctrl-C the workers (which
ignore SIGINT, so they print nothing) are terminated at once, the records written so far stay,
and the ``KeyboardInterrupt`` goes on to the caller.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import queue
import shutil
import signal
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

from homenav.errors import HomenavError, InvalidParameterError, OutputExistsError
from homenav.fileio import TEMP_PREFIX, FolderLock, atomic_write_text, prepare_folder, remove_stale_temps
from homenav.limits import max_workers, over_limit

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
    """Create or reopen ``out_dir`` for a run with ``options``, holding the folder's lock.

    Same fingerprint: reopen (resume). Different fingerprint, or results without a manifest:
    :class:`OutputExistsError` unless ``force``, which deletes the folder's previous results.
    The folder stays locked for this process until :func:`release_output` (or exit).

    Parameters
    ----------
    out_dir : str or os.PathLike
        The output folder (created with its parents if missing).
    options : dict
        The settings that decide the jobs (JSON-able); their fingerprint is the manifest.
    force : bool
        Discard the results of another configuration instead of refusing.

    Returns
    -------
    Path
        ``out_dir``.

    Raises
    ------
    OutputExistsError
        The folder holds another configuration's results and ``force`` is not set.
    OutputInUseError
        Another process is writing the folder.
    OutputError
        The folder cannot be created or written (a file in its path, permissions, name length).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     out = prepare_output(d, {"reps": 3})
    ...     sorted(p.name for p in out.iterdir())
    ...     release_output(out)
    ['manifest.json']
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise OutputExistsError(f"output path {out} exists and is not a folder")
    prepare_folder(out)
    lock = FolderLock(out).acquire()
    try:
        _prepare_locked(out, options, force)
    except BaseException:
        lock.release()
        raise
    return out


def release_output(out_dir: str | os.PathLike) -> None:
    """Release the lock :func:`prepare_output` took on ``out_dir`` (once per prepare)."""
    FolderLock(out_dir).release()


def _prepare_locked(out: Path, options: dict, force: bool) -> None:
    remove_stale_temps(out)  # a killed run's half-written manifest or report: no live writer owns it
    fp = fingerprint(options)
    man = out / MANIFEST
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
    if not man.is_file():
        atomic_write_text(man, json.dumps({"fingerprint": fp, "options": options}, indent=2, sort_keys=True))


def _wipe(out: Path) -> None:
    for child in out.iterdir():
        if child.name.startswith(TEMP_PREFIX):
            continue
        if child.is_dir() and not child.is_symlink():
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

    ``out_dir`` must have been prepared by :func:`prepare_output`; the folder's lock is taken
    here too if this process does not hold it yet (so no other process can append meanwhile).
    Records are ``{"key", "kind", "config", "seed", "result"}``.

    Raises
    ------
    InvalidParameterError
        ``workers`` not a positive integer or above :func:`homenav.limits.max_workers`; a bad
        ``connect_timeout_s`` or scheduler address.
    OutputInUseError
        Another process is writing ``out_dir``.
    ClusterError
        The Dask scheduler cannot be reached.
    """
    workers = check_workers(workers)
    if scheduler is not None:
        check_scheduler(scheduler)
        check_connect_timeout(connect_timeout_s)
    out = Path(out_dir)
    with FolderLock(out):
        return _run_locked(jobs, fn, out, workers, scheduler, progress, batch_size, connect_timeout_s, desc)


def check_workers(workers: object) -> int:
    """``workers`` as int if it is a positive integer within :func:`homenav.limits.max_workers`.

    >>> check_workers(2)
    2
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidParameterError(f"workers must be a positive integer, got {workers!r}")
    limit = max_workers()
    if workers > limit:
        raise over_limit("--workers", workers, f"{limit} local processes", "HOMENAV_MAX_WORKERS")
    return int(workers)


#: Longest wait for a Dask scheduler (s); a longer one is a mistake, not patience.
MAX_CONNECT_TIMEOUT_S = 3600.0


def check_connect_timeout(seconds: object) -> float:
    """``seconds`` as float if finite and in (0, :data:`MAX_CONNECT_TIMEOUT_S`].

    >>> check_connect_timeout(5)
    5.0
    """
    try:
        v = float(seconds)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        v = math.nan
    if not (math.isfinite(v) and 0 < v <= MAX_CONNECT_TIMEOUT_S):
        raise InvalidParameterError(
            f"--connect-timeout must be a number of seconds in (0, {MAX_CONNECT_TIMEOUT_S:g}], "
            f"got {seconds!r}"
        )
    return v


_SCHEMES = ("tcp", "tls", "ws", "wss", "inproc")


def check_scheduler(address: object) -> None:
    """Refuse a scheduler address that is not ``SCHEME://HOST:PORT`` (port 1..65535) before Dask
    sees it (Dask would raise deep inside and leave a thread that stalls the exit).

    >>> check_scheduler("tcp://127.0.0.1:8786")
    >>> check_scheduler("tcp://127.0.0.1:notaport")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: scheduler address must look like tcp://HOST:PORT ...
    """
    if not isinstance(address, str):
        return  # a LocalCluster or Client object: Dask checks it
    bad = InvalidParameterError(
        f"scheduler address must look like tcp://HOST:PORT with a port in 1..65535, got {address!r}"
    )
    scheme = address.split("://", 1)[0] if "://" in address else ""
    if scheme not in _SCHEMES:
        raise bad
    if scheme == "inproc":
        return
    try:
        parts = urlsplit(address)
        port = parts.port
    except ValueError:
        raise bad from None
    if not parts.hostname or port is None or not 0 < port < 65536 or parts.path not in ("", "/"):
        raise bad


def _run_locked(jobs, fn, out: Path, workers, scheduler, progress, batch_size, connect_timeout_s, desc):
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
        workers = min(workers, len(batches))  # never a process without work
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


def _ignore_sigint() -> None:
    # Ctrl-C goes to the whole process group: the parent stops the pool; a worker that took it
    # too would print a traceback and might die inside a queue operation, stalling the parent.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_pool(fn, batches, workers, record) -> None:
    import multiprocessing

    results: queue.SimpleQueue = queue.SimpleQueue()
    pool = multiprocessing.get_context().Pool(workers, initializer=_ignore_sigint)
    try:
        it = iter(batches)
        in_flight = 0

        def submit() -> bool:
            b = next(it, None)
            if b is None:
                return False
            pool.apply_async(run_batch, (fn, b), callback=lambda r: results.put((True, r)),
                             error_callback=lambda e: results.put((False, e)))
            return True

        # a bounded number of batches in flight, so an interrupt loses little
        while in_flight < workers * 4 and submit():
            in_flight += 1
        while in_flight:
            try:
                ok, value = results.get(timeout=0.2)  # a timeout keeps Ctrl-C responsive
            except queue.Empty:
                continue
            in_flight -= 1
            if not ok:
                raise value
            record(value)
            if submit():
                in_flight += 1
        pool.close()
        pool.join()
    except BaseException:
        # an error or Ctrl-C: stop every worker now (they may be mid-job or blocked on the
        # result pipe); what was recorded stays in results.jsonl
        previous = _block_sigint()
        try:
            pool.terminate()
            pool.join()
        finally:
            _restore_sigint(previous)
        raise


def _block_sigint():
    try:
        return signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        return None


def _restore_sigint(previous) -> None:
    if previous is not None:
        try:
            signal.signal(signal.SIGINT, previous)
        except ValueError:
            pass


def connect_dask(scheduler: str, connect_timeout_s: float = 5.0):
    """A ``distributed.Client`` for ``scheduler`` (or a LocalCluster object), or a :class:`ClusterError`."""
    try:
        from distributed import Client
    except ImportError:
        raise ClusterError(
            "--scheduler needs the optional dependency dask[distributed]: pip install 'homenav[cluster]'"
        ) from None
    check_scheduler(scheduler)
    connect_timeout_s = check_connect_timeout(connect_timeout_s)
    try:
        return Client(scheduler, timeout=f"{connect_timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        # ValueError/TypeError: an address Dask's own parser refuses
        reason = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise ClusterError(
            f"cannot reach the Dask scheduler at {scheduler} within {connect_timeout_s:g} s: {reason}"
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
