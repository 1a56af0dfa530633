"""Small end-to-end reproductions on the real layers: outputs, resume, processes/Dask equal in-process.

Runtime: about 20-30 s on 2 cores (reps 2, two or three tables, figures mostly off).
"""

from __future__ import annotations

import csv
import json

import pytest

from homenav.experiments import configs
from homenav.experiments.jobs import TIMING_COLUMNS
from homenav.experiments.reproduce import reproduce
from homenav.experiments.runner import RESULTS
from homenav.experiments.stats import VERDICTS

ONLY = "T9,T10"
#: the paper's rows only (no other readings, no tuned baselines): the small runs stay fast
LEAN = {"readings": "none", "baselines": "classic"}


def _rows(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def test_small_reproduction_writes_tables_csv_and_report(tmp_path):
    res = reproduce(tmp_path / "o", reps=2, only=ONLY + ",F5,F9", workers=1, progress=False, **LEAN)
    rows = _rows(res.files["csv"])
    # T9: 6 planners x 2 scopes x 2 reps; T10: 2 strategies x 2 episodes x 2 configurations
    assert len(rows) == 6 * 2 * 2 + 2 * 2 * 2
    assert {r["scope"] for r in rows if r["table"] == "T10"} == {"paper", "default"}
    assert {r["table"] for r in rows} == {"T9", "T10"}
    labels = {r["label"] for r in rows if r["table"] == "T9"}
    assert labels == {lab for lab, _, _ in configs.PLANNERS_T9}
    for r in rows:
        json.loads(r["config"])
        assert r["seed"] in ("0", "1")
    # every planner finds the same optimal cost except the bounded-suboptimal ones
    opt = {r["label"]: float(r["cost_cells"]) for r in rows if r["table"] == "T9" and r["scope"] == "fixed"}
    assert opt["dijkstra"] == pytest.approx(opt["jps"]) == pytest.approx(opt["astar-euclidean"])
    md = res.files["md"].read_text()
    assert "(paper)" in md
    head = md.split("## Headline claims", 1)[1].split("## Tables", 1)[0]
    verdict_rows = [x for x in head.splitlines() if x.startswith("| adaptive JPS")]
    assert len(verdict_rows) == 4  # expanded and time, fixed query and random pairs
    verdicts = {x.split("**")[1] for x in verdict_rows}
    assert verdicts <= set(VERDICTS) and "Holm" in md and "TOST" in md
    assert "-68.09 %" in head and "-52.94 %" in head
    assert "How our setup differs" in md and "Recomputing every number" in md
    html = res.files["html"].read_text()
    assert "data:image/png;base64," in html and "<table>" in html
    assert set(res.figures) == {"F5", "F9"}


def test_resume_after_interruption_equals_fresh_run(tmp_path):
    a = tmp_path / "a"
    reproduce(a, reps=2, only=ONLY, workers=1, progress=False, figures=False, **LEAN)
    lines = (a / RESULTS).read_text().splitlines(keepends=True)
    # an interrupted run: half the records flushed, the next one torn mid-write
    (a / RESULTS).write_text("".join(lines[: len(lines) // 2]) + lines[len(lines) // 2][:25])
    res = reproduce(a, reps=2, only=ONLY, workers=1, progress=False, figures=False, **LEAN)
    assert res.stats.skipped == len(lines) // 2 and res.stats.ran == len(lines) - len(lines) // 2
    after = (a / RESULTS).read_text().splitlines()
    assert len(after) == len(lines) == len({json.loads(x)["key"] for x in after})
    fresh = reproduce(tmp_path / "b", reps=2, only=ONLY, workers=1, progress=False, figures=False, **LEAN)
    assert _rows(res.files["csv"]) == _rows(fresh.files["csv"])


def test_process_pool_and_dask_equal_in_process(tmp_path):
    distributed = pytest.importorskip("distributed")
    ref = reproduce(tmp_path / "one", reps=2, only="T9,T11", workers=1, progress=False, figures=False, **LEAN)
    two = reproduce(tmp_path / "two", reps=2, only="T9,T11", workers=2, progress=False, figures=False, **LEAN)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        dk = reproduce(tmp_path / "dask", reps=2, only="T9,T11", scheduler=cluster.scheduler_address,
                       progress=False, figures=False, **LEAN)
    assert _rows(ref.files["csv"]) == _rows(two.files["csv"]) == _rows(dk.files["csv"])


def test_beyond_one_map_reports_per_map_and_pooled(tmp_path):
    res = reproduce(tmp_path / "m", reps=2, only="T9", maps="layouts:2", workers=1, progress=False,
                    figures=False)
    rows = _rows(res.files["csv"])
    assert {r["map"] for r in rows} == {"home", "layout-0", "layout-1"}
    md = res.files["md"].read_text()
    assert "map pooled" in md and "map layout-1" in md
    for part in md.split("### ")[1:]:
        if part.startswith("Table 9") and "map layout-" in part.splitlines()[0]:
            assert "home map" not in part.splitlines()[0] and "(paper)" not in part


@pytest.mark.shared_data
def test_real_home_maps_in_the_shared_data(shared_data, tmp_path):
    res = reproduce(tmp_path / "r", reps=1, only="T9,T10", maps="ros-homes,houseexpo:1", workers=1,
                    progress=False, figures=False, **LEAN)
    rows = _rows(res.files["csv"])
    assert {r["map"] for r in rows} >= {"home", "turtlebot3_world", "aws_small_house"}
    assert len({r["map"] for r in rows}) == 4
    assert all(r["found"] == "1" for r in rows if r["table"] == "T9")
    # every map's episodes ran (a scenario error would have stopped the run)
    assert len([r for r in rows if r["table"] == "T10"]) == 4 * 2 * 2  # maps x strategies x configurations


def test_relative_out_embeds_every_figure(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = reproduce("rel/out", reps=1, only="T9,F5,F6", workers=1, progress=False)
    md = (tmp_path / "rel/out/report.md").read_text()
    html = (tmp_path / "rel/out/report.html").read_text()
    assert set(res.figures) == {"F5", "F6"}
    for name in ("F5", "F6"):
        assert f"![{name}](figures/{name}.png)" in md
        assert (tmp_path / "rel/out/figures" / f"{name}.png").is_file()
    assert "missing figure" not in html and html.count("data:image/png;base64,") == 2
    # F6 says which seed it shows and why, from the recorded Table 10 episodes
    f6 = md.split("### F6", 1)[1].split("###", 1)[0]
    assert "Seed 0" in f6 and "chosen by rule" in f6


def _verdicts(path) -> list[tuple]:
    s = json.loads(path.read_text())
    return [(c["id"], c["scope"], c["map"], c["verdict"]) for c in s["comparisons"]]


def test_two_runs_give_the_same_verdicts(tmp_path):
    # Table 9 at 10 repetitions: node counts are deterministic, and the planner times (interleaved,
    # thread CPU, min of k, two passes) must not move a verdict between two runs
    a = reproduce(tmp_path / "a", reps=10, only="T9", workers=1, progress=False, figures=False)
    b = reproduce(tmp_path / "b", reps=10, only="T9", workers=2, progress=False, figures=False)
    va, vb = _verdicts(a.files["summary"]), _verdicts(b.files["summary"])
    assert va == vb
    assert {v[0] for v in va} >= {"C1", "C2", "C3", "C4", "C5"}
    timing = [c for c in json.loads(a.files["summary"].read_text())["comparisons"] if c["id"] == "C2"]
    assert timing and all(c["timing_halves_pct"] is not None for c in timing)
    assert "pass-to-pass difference" in a.files["md"].read_text()
