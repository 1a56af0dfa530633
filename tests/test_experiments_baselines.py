"""Strong fixed-weight baselines (tuned, fuzzy-mean), the readings scopes and the sweeps, end to end.

Runtime: about a minute on 2 cores (tiny tuning grids, 2 repetitions).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from homenav.errors import InvalidParameterError
from homenav.experiments import configs
from homenav.experiments.baselines import (
    TuningSpec,
    episode_objective,
    simplex_grid,
    tune_baselines,
    tuning_dir,
)
from homenav.experiments.reproduce import reproduce
from homenav.local.types import Weights

TINY = TuningSpec(grid_divisions=2, train_maps=("layout:9001:40x40",), train_seeds=(10_000, 10_001),
                  screen_seeds=1, keep=2)


def _fake_run(calls):
    """A runner whose episodes are a known function of the job: success when beta is near 0.5,
    faster with more gamma; the fuzzy controller's weights (0.2, 0.6, 0.2) / (0.4, 0.4, 0.2) by seed."""

    def run(jobs):
        calls.append(len(jobs))
        out = {}
        for j in jobs:
            cfg = j.config
            if cfg["policy"] == "fuzzy":
                w = (0.2, 0.6, 0.2) if j.seed % 2 == 0 else (0.4, 0.4, 0.2)
                res = {"success": True, "navigation_time_s": 30.0, "weight_steps": 100 * (1 + j.seed % 2),
                       "alpha_mean": w[0], "beta_mean": w[1], "gamma_mean": w[2]}
            else:
                pp = cfg.get("policy_params", {"alpha": 1 / 7, "beta": 4 / 7, "gamma": 2 / 7})
                ok = abs(pp["beta"] - 0.5) < 0.01
                res = {"success": ok, "navigation_time_s": 40.0 - 10 * pp["gamma"],
                       "final_goal_distance_m": 5.0 * (1 - pp["alpha"]), "plan_length_m": 10.0}
            out[j.key] = {"result": res}
        return out

    return run


def test_tuned_is_the_best_training_objective_and_fuzzy_mean_the_step_weighted_mean():
    calls = []
    spec = TuningSpec(grid_divisions=4, train_maps=("layout:9001:40x40", "layout:9002:40x40"),
                      train_seeds=(10_000, 10_001, 10_002), screen_seeds=1, keep=3)
    b = tune_baselines(_fake_run(calls), "paper", spec, ("any",), tuned=True, use_cache=False)
    # beta = 0.5 arrives; among those, more gamma is faster: (0, 0.5, 0.5)
    assert b.tuned == Weights(0.0, 0.5, 0.5)
    # screening: 15 points x 2 maps x 1 seed with the classic weights on every training episode;
    # finalists: 3 x 2 maps x 2 more seeds; then the fuzzy controller on every training episode
    assert calls == [15 * 2 + 2 * 3, 3 * 2 * 2, 2 * 3]
    assert b.episodes == sum(calls)
    # fuzzy mean weighted by steps: seeds 10000, 10002 (100 steps) vs 10001 (200 steps) on each map
    exp = (np.array([0.2, 0.6, 0.2]) * 200 + np.array([0.4, 0.4, 0.2]) * 200) / 400
    assert b.fuzzy_mean["any"].as_tuple() == pytest.approx(tuple(exp))
    best = [c for c in b.candidates if "objective" in c]
    assert len(best) == 3 and max(c["objective"] for c in best) == pytest.approx(
        episode_objective({"success": True, "navigation_time_s": 35.0}, 0.25))


def test_ties_go_to_the_grid_point_nearest_the_classic_weights():
    def run(jobs):  # every episode fails the same way: nothing to tell the weights apart
        return {j.key: {"result": {"success": False, "final_goal_distance_m": 3.0, "plan_length_m": 9.0,
                                   "weight_steps": 1, "alpha_mean": 0.3, "beta_mean": 0.4, "gamma_mean": 0.3}}
                for j in jobs}

    b = tune_baselines(run, "paper", TuningSpec(grid_divisions=10, train_maps=("layout:9001:40x40",),
                                                train_seeds=(10_000,), keep=2), ("any",), use_cache=False)
    assert b.tuned.as_tuple() == pytest.approx((0.1, 0.6, 0.3))  # nearest to 1/7, 4/7, 2/7 on the grid


def test_simplex_grid_and_spec_checks():
    g = simplex_grid(10)
    assert len(g) == 66 and all(abs(sum(w) - 1) < 1e-12 and min(w) >= 0 for w in g)
    with pytest.raises(InvalidParameterError, match="grid_divisions"):
        TuningSpec(grid_divisions=0)
    with pytest.raises(InvalidParameterError, match="screen_seeds"):
        TuningSpec(train_seeds=(1,), screen_seeds=2)
    with pytest.raises(InvalidParameterError, match="disjoint"):
        TINY.check_disjoint(("home", "layout:9001:40x40"), (0, 1))
    with pytest.raises(InvalidParameterError, match="disjoint"):
        TINY.check_disjoint(("home",), tuple(range(10_001)))
    TINY.check_disjoint(("home", "layout:0:40x40"), tuple(range(50)))


def test_real_tuning_is_deterministic_and_cached(tmp_path, monkeypatch):
    from homenav.experiments.jobs import execute

    monkeypatch.setenv("HOMENAV_TUNING_DIR", str(tmp_path / "cache"))
    ran = []

    def run(jobs):
        ran.extend(jobs)
        return {j.key: {"result": execute(j)} for j in jobs}

    a = tune_baselines(run, "paper", TINY, ("any",), code="c1")
    n = len(ran)
    assert n == a.episodes == 6 * 1 + 2 * 1 + 2 + 2 and not a.cached
    assert all(j.seed in TINY.train_seeds and j.config["map"] in TINY.train_maps for j in ran)
    assert a.tuned is not None and a.tuned.as_tuple() in [tuple(w) for w in simplex_grid(2)]
    b = tune_baselines(run, "paper", TINY, ("any",), code="c1")  # from the cache: no episode runs
    assert len(ran) == n and b.cached and b.tuned == a.tuned and b.fuzzy_mean == a.fuzzy_mean
    assert {p.name.split("-")[0] for p in tuning_dir().glob("*.json")} == {"tuned", "fuzzy"}
    c = tune_baselines(run, "paper", TINY, ("any",), code="c1", use_cache=False)  # recomputed: the same
    assert c.tuned == a.tuned and c.fuzzy_mean == a.fuzzy_mean and len(ran) == 2 * n
    tune_baselines(run, "paper", TINY, ("any",), code="c2")  # other code: tuned again
    assert len(ran) == 3 * n


def test_reproduction_with_strong_baselines_and_every_reading(tmp_path):
    res = reproduce(tmp_path / "o", reps=2, only="T11", workers=2, progress=False, figures=False,
                    tuning=TINY)
    rows = list(__import__("csv").DictReader(open(res.files["csv"], newline="")))
    scopes = {(r["table"], r["scope"]) for r in rows}
    for rd in configs.READINGS:
        if "T11" in rd.tables:
            assert ("T11", rd.scope) in scopes
    labels = {r["label"] for r in rows if r["scope"] == "paper" and r["table"] == "T11"}
    assert {"fixed", "fuzzy", "pso", "fixed (tuned)", "fixed (fuzzy mean)"} <= labels
    b = json.loads((res.out / "baselines.json").read_text())
    assert b["config"] == "paper" and set(b["fuzzy_mean"]) == {"any", "movers", "ahead"}
    # the evaluation never ran on a training map or seed
    assert not {r["map"] for r in rows} & {configs.map_label(m) for m in TINY.train_maps}
    assert {int(r["seed"]) for r in rows} == {0, 1}
    summ = json.loads(res.files["summary"].read_text())
    strong = [c for c in summ["comparisons"] if c["id"] == "C12s" and c["scope"] == "paper"]
    assert strong and strong[0]["baseline"] in configs.BASELINE_LABELS.values()
    # the strongest is the fixed baseline with the highest success on these seeds
    succ = {}
    for r in rows:
        if r["table"] == "T11" and r["scope"] == "paper" and r["label"].startswith("fixed"):
            succ.setdefault(r["label"], []).append(float(r["success"]))
    top = max(np.mean(v) for v in succ.values())
    assert np.mean(succ[strong[0]["baseline"]]) == top
    assert {c["family"] for c in summ["comparisons"]} >= {"primary", "default", "paper/one-pass"}
    md = res.files["md"].read_text()
    for text in ("## Strong baselines", "## Readings of the paper", "## Configurations", "fixed (tuned)",
                 "against the strongest fixed-weight baseline", "docs/readings.md"):
        assert text in md
    # a rerun into a new folder takes the tuned baselines from the cache: no training episode runs
    again = reproduce(tmp_path / "p", reps=1, only="T11", workers=1, progress=False, figures=False,
                      tuning=TINY, readings="fuzzy-movers")
    assert json.loads((again.out / "baselines.json").read_text())["tuned"] == b["tuned"]
    assert "taken from the tuning cache" in again.files["md"].read_text()


def test_sweep_over_clutter_and_size_reports_each_condition(tmp_path):
    res = reproduce(tmp_path / "s", reps=1, only="T9", workers=2, progress=False, figures=True,
                    readings="none", baselines="classic", sweep="clutter=0:0.1:2,size=20",
                    sweep_layouts=1, sweep_reps=2)
    rows = list(__import__("csv").DictReader(open(res.files["csv"], newline="")))
    sweep_scopes = {r["scope"] for r in rows if r["scope"].startswith("sweep:")}
    assert sweep_scopes == {"sweep:clutter=0", "sweep:clutter=0.1", "sweep:size=20"}
    assert {r["map"] for r in rows if r["scope"] == "sweep:clutter=0.1"} == {"layout-500-c0.1"}
    md = res.files["md"].read_text()
    sweep_md = md.split("## When does each claim hold: sweeps", 1)[1].split("\n## ", 1)[0]
    assert "| 0.1 | 1 | 10.00 |" in sweep_md  # the clutter reached, in % of the cells
    assert "C1 (expanded" in sweep_md and "C12 (success" in sweep_md
    assert (res.out / "figures" / "sweep_C1.png").is_file() and "![sweep_C1](figures/sweep_C1.png)" in md
    # sweep conditions are not the main tables' sections and not the verdicts of record
    assert "sweep:" not in md.split("## Tables", 1)[1].split("## Readings", 1)[0]
    summ = json.loads(res.files["summary"].read_text())
    assert all(c["family"] == c["scope"] for c in summ["comparisons"] if c["scope"].startswith("sweep:"))


@pytest.mark.shared_data
def test_sweep_over_the_real_maps(shared_data, tmp_path):
    sweep = configs.parse_sweep("real=1", 1, 1, shared_data)
    labels = [lv.level for lv in sweep.levels]
    assert len(labels) == len(list((shared_data / "ros").glob("*/map.yaml"))) + 1
    assert {"turtlebot3_world", "aws_small_house"} <= set(labels)


@pytest.mark.shared_data
def test_sweep_over_the_real_maps_runs_each_map_as_its_own_condition(shared_data, tmp_path, monkeypatch):
    monkeypatch.setenv("HOMENAV_DATA", str(shared_data))
    res = reproduce(tmp_path / "r", reps=1, only="T9", workers=2, progress=False, figures=True,
                    readings="none", baselines="classic", sweep="real=0", sweep_layouts=1, sweep_reps=1)
    ros = sorted(p.parent.name for p in (shared_data / "ros").glob("*/map.yaml"))
    rows = list(__import__("csv").DictReader(open(res.files["csv"], newline="")))
    by_scope: dict[str, set] = {}
    for r in rows:
        if r["scope"].startswith("sweep:"):
            by_scope.setdefault(r["scope"], set()).add((r["table"], r["map"]))
    # one condition per real map (no HouseExpo render with real=0), each with its own search and episodes
    assert sorted(by_scope) == [f"sweep:real={m}" for m in ros]
    for scope, got in by_scope.items():
        name = scope.split("=", 1)[1]
        assert {t for t, _ in got} == {"T9", "T10", "T11"} and {m for _, m in got} == {name}
    md = res.files["md"].read_text()
    section = md.split("## When does each claim hold: sweeps", 1)[1]
    assert "### real home maps" in section
    for m in ros:
        assert f"| {m} | 1 | – |" in section  # the one map; no furniture fraction for a real map
    assert (res.out / "figures" / "sweep_C1.png").is_file()
    summ = json.loads(res.files["summary"].read_text())
    fams = {c["family"] for c in summ["comparisons"] if c["scope"].startswith("sweep:")}
    assert fams == set(by_scope)
