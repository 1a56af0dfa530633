"""The job runner: resume without double counting, refusal of other configurations, processes and Dask."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from homenav.errors import InvalidParameterError, OutputExistsError
from homenav.experiments.runner import (
    RESULTS,
    ClusterError,
    Job,
    connect_dask,
    load_results,
    prepare_output,
    run_jobs,
)

CALLS: list[str] = []


def stub(job: Job) -> dict:
    """Deterministic pseudo-work: a few numbers from the seed and config, plus a wall-clock column."""
    CALLS.append(job.key)
    rng = np.random.default_rng([job.seed, len(job.config_json)])
    return {"value": float(rng.normal()), "k": job.config["k"], "wall_s": time.perf_counter()}


def jobs(n=6, ks=(1, 2)):
    return [Job.make("stub", {"k": k}, s) for k in ks for s in range(n)]


def strip(recs):
    return {
        k: {**r, "result": {x: y for x, y in r["result"].items() if x != "wall_s"}} for k, r in recs.items()
    }


def test_resume_after_partial_run_equals_fresh_run(tmp_path):
    opts = {"reps": 6}
    a = prepare_output(tmp_path / "a", opts)
    half = jobs()[:5]
    _, s1 = run_jobs(half, stub, a, progress=False)
    assert s1.ran == 5
    CALLS.clear()
    full, s2 = run_jobs(jobs(), stub, prepare_output(tmp_path / "a", opts), progress=False)
    assert s2.skipped == 5 and s2.ran == 7 and len(CALLS) == 7
    lines = (a / RESULTS).read_text().splitlines()
    assert len(lines) == 12 and len({json.loads(x)["key"] for x in lines}) == 12
    fresh, _ = run_jobs(jobs(), stub, prepare_output(tmp_path / "b", opts), progress=False)
    assert strip(full) == strip(fresh)
    # a third run does nothing
    CALLS.clear()
    _, s3 = run_jobs(jobs(), stub, a, progress=False)
    assert s3.ran == 0 and not CALLS


def test_torn_last_line_is_dropped_and_rerun(tmp_path):
    out = prepare_output(tmp_path, {"x": 1})
    run_jobs(jobs(2), stub, out, progress=False)
    p = out / RESULTS
    text = p.read_text()
    p.write_text(text + text.splitlines()[0][:30])  # a kill mid-write
    assert len(load_results(p)) == 4
    assert p.read_text() == text
    p.write_text(text[: len(text) - 10])
    recs, st = run_jobs(jobs(2), stub, out, progress=False)
    assert st.ran == 1 and len(recs) == 4 and len(p.read_text().splitlines()) == 4


def test_duplicate_jobs_run_once(tmp_path):
    CALLS.clear()
    recs, st = run_jobs(jobs(3) + jobs(3), stub, prepare_output(tmp_path, {}), progress=False)
    assert st.total == 6 and len(CALLS) == 6 and len(recs) == 6


def test_different_configuration_is_refused_not_mixed(tmp_path):
    out = prepare_output(tmp_path, {"reps": 3})
    run_jobs(jobs(3), stub, out, progress=False)
    before = (out / RESULTS).read_text()
    with pytest.raises(OutputExistsError, match="different configuration"):
        prepare_output(tmp_path, {"reps": 4})
    assert (out / RESULTS).read_text() == before
    prepare_output(tmp_path, {"reps": 4}, force=True)
    assert not (out / RESULTS).exists()


def test_results_without_manifest_are_refused(tmp_path):
    (tmp_path / RESULTS).write_text("")
    with pytest.raises(OutputExistsError):
        prepare_output(tmp_path, {})


def test_process_pool_equals_in_process(tmp_path):
    one, _ = run_jobs(jobs(8), stub, prepare_output(tmp_path / "1", {}), workers=1, progress=False)
    two, _ = run_jobs(jobs(8), stub, prepare_output(tmp_path / "2", {}), workers=2, progress=False)
    assert strip(one) == strip(two)


def test_bad_workers(tmp_path):
    with pytest.raises(InvalidParameterError):
        run_jobs(jobs(1), stub, prepare_output(tmp_path, {}), workers=0, progress=False)


def test_unreachable_scheduler_fails_fast(tmp_path):
    t0 = time.monotonic()
    with pytest.raises(ClusterError, match="cannot reach"):
        run_jobs(
            jobs(1),
            stub,
            prepare_output(tmp_path, {}),
            scheduler="tcp://127.0.0.1:9",
            connect_timeout_s=2.0,
            progress=False,
        )
    assert time.monotonic() - t0 < 30  # generous: a hang would be minutes
    with pytest.raises(InvalidParameterError):
        connect_dask("localhost:8786")


def test_dask_local_cluster_equals_in_process(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        dashboard_address=None,
        protocol="tcp",
        host="127.0.0.1",
    ) as cluster:
        got, _ = run_jobs(
            jobs(5),
            stub,
            prepare_output(tmp_path / "d", {}),
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    ref, _ = run_jobs(jobs(5), stub, prepare_output(tmp_path / "l", {}), progress=False)
    assert strip(got) == strip(ref)
