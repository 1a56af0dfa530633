"""Timing jobs: a table's planners timed together, interleaved ABC CBA, thread CPU, minimum of the
rounds, two passes; planner rows take their times from them.

Runtime: about 2 s.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from homenav.errors import InvalidParameterError
from homenav.experiments import configs, jobs
from homenav.experiments.runner import Job
from homenav.experiments.tables import row_result, samples, timing_index


def test_one_timing_job_per_table_scope_map_seed_and_pass():
    rows = configs.build_rows(("T4", "T9"), 3)
    groups = jobs.timing_groups(rows, rounds=6)
    assert [(g.table, g.scope) for g in groups] == [("T4", "fixed"), ("T4", "pairs"), ("T9", "fixed"),
                                                    ("T9", "pairs")]
    t9 = groups[2]
    assert t9.labels == tuple(lab for lab, _, _ in configs.PLANNERS_T9)
    assert [j.seed for j in t9.jobs] == [0, 1, 2] == [j.seed for j in t9.repeats]
    cfg = t9.jobs[0].config
    # every planner of the table is in the same job: compared planners are never timed apart
    assert [p[0] for p in cfg["planners"]] == list(t9.labels) and cfg["rounds"] == 6
    assert {j.config["pass"] for j in t9.jobs} == {0} and {j.config["pass"] for j in t9.repeats} == {1}
    with pytest.raises(InvalidParameterError, match=">= 2"):
        jobs.timing_groups(rows, rounds=1)


@dataclass
class _Res:
    cpu_time_s: float
    expanded: int = 7


class _FakePlanner:
    """Records the order it is called in; its k-th timed call takes ``times[k]`` seconds."""

    def __init__(self, name, log, times):
        self.name, self.log, self.times, self.calls = name, log, times, 0

    def plan(self, grid, s, t):
        self.log.append(self.name)
        self.calls += 1
        k = self.calls - 3  # two warm-up calls first
        return _Res(self.times[k] if k >= 0 else 1.0)


def test_timing_job_interleaves_and_takes_the_minimum(monkeypatch):
    log: list[str] = []
    times = {"a": [5e-6, 4e-6, 9e-6, 6e-6], "b": [3e-6, 8e-6, 2e-6, 7e-6]}
    fakes = {n: _FakePlanner(n, log, times[n]) for n in times}
    monkeypatch.setattr(jobs, "_planner", lambda name, params: fakes[name])
    cfg = {"table": "T9", "scope": "fixed", "map": "home", "query": "fixed", "n_pairs": 0,
           "planners": [["A", "a", {}], ["B", "b", {}]], "rounds": 4, "pass": 0}
    res = jobs.timing_job(Job.make("timing", cfg, 0))
    assert log == ["a", "a", "b", "b"] + ["a", "b", "b", "a", "a", "b", "b", "a"]
    assert res["time_ms"] == pytest.approx({"A": 4e-3, "B": 2e-3})
    assert res["rounds"] == 4 and res["expanded"] == {"A": 7, "B": 7}


def test_real_timing_job_uses_thread_cpu_time_and_matches_the_planner_jobs():
    rows = configs.build_rows(("T9",), 1)
    g = jobs.timing_groups(rows, rounds=4)[0]
    res = jobs.timing_job(g.jobs[0])
    assert set(res["time_ms"]) == set(g.labels) and all(v > 0 for v in res["time_ms"].values())
    for r in rows:
        if r.scope == "fixed":
            assert jobs.plan_job(Job.make("plan", r.config, 0))["expanded"] == res["expanded"][r.label]
            assert "time_ms" not in jobs.plan_job(Job.make("plan", r.config, 0))


def test_planner_rows_take_the_smaller_pass_and_keep_both():
    rows = [r for r in configs.build_rows(("T9",), 1) if r.scope == "fixed"]
    g = jobs.timing_groups(rows, rounds=2)[0]
    records = {}
    for r in rows:
        j = Job.make(r.kind, r.config, 0)
        records[j.key] = {"key": j.key, "kind": "plan", "config": r.config, "seed": 0,
                          "result": {"expanded": 1}}
    for job, scale in ((g.jobs[0], 1.0), (g.repeats[0], 2.0)):
        records[job.key] = {"key": job.key, "kind": "timing", "config": job.config, "seed": 0,
                            "result": {"time_ms": {lab: scale * (k + 1) for k, lab in enumerate(g.labels)}}}
    idx = timing_index(records)
    res = row_result(rows[1], 0, records, idx)
    assert (res["time_ms"], res["time_ms_a"], res["time_ms_b"]) == (2.0, 2.0, 4.0)
    samp = samples(rows, records)
    assert samp[("T9", "fixed", "home", rows[0].label)][0]["time_ms"] == 1.0


def test_bad_timing_rounds_is_a_one_line_error(tmp_path, capsys):
    from homenav.cli import main

    assert main(["reproduce", "--only", "T9", "--timing-rounds", "1", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--timing-rounds must be an integer in [2, 1000], got 1" in err
    assert not (tmp_path / "o").exists()
