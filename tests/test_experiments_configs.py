"""Episode jobs name their configuration and reading; SPEC-literal DWA rows get the ``spec`` pipeline;
the report lists the DWA departures read from the code; the code digest is part of the fingerprint.

Runtime: about 2 s (no episodes are run).
"""

from __future__ import annotations

import pytest

from homenav.errors import HomenavError, InvalidParameterError
from homenav.experiments import configs
from homenav.experiments.jobs import build_scenario, map_obstacles, resolve_map
from homenav.experiments.report import dwa_departures, dwa_section
from homenav.local.dwa import DWAConfig
from homenav.local.pipelines import PIPELINES
from homenav.sim.pieces import split_dwa_params
from homenav.sim.scenario import Scenario


def _dwa_of(scenario: Scenario):
    return split_dwa_params({"sensing_range_m": scenario.sensing_range_m, **scenario.effective_dwa_params()})


def test_every_episode_row_names_its_configuration_and_reading_explicitly():
    rows = [r for r in configs.build_rows(configs.SIM_TABLES, 1) if r.kind == "episode"]
    default = Scenario()
    assert {r.scope for r in rows} == {"paper", "default", configs.SPEC_DWA_SCOPE} | {
        rd.scope for rd in configs.READINGS}
    for r in rows:
        s = build_scenario(r.config, 0)
        # the configuration is the job's, never the Scenario's default by omission
        assert "config" in r.config and s.config == r.config["config"]
        assert s.config == ("default" if r.scope == "default" else "paper")
        assert s.inflation_m == default.inflation_m == default.robot.radius_m > 0
        assert s.plan_inflation_m is None  # not pinned: a change of the default is picked up
        if r.scope == configs.SPEC_DWA_SCOPE:
            assert _dwa_of(s) == (DWAConfig(), PIPELINES["spec"])
        else:
            assert s.dwa_params == {} and _dwa_of(s) == (DWAConfig(), PIPELINES[s.config])
        reading = next((rd for rd in configs.READINGS if rd.scope == r.scope), None)
        assert s.obstacle_motion == (reading.motion if reading and reading.motion else "shuttle")
        if s.strategy == "look-ahead":
            want = dict(reading.strategy_params) if reading else {}
            assert s.strategy_params.get("switch_rule") == want.get("switch_rule")
        if s.policy == "fuzzy":
            want = dict(reading.fuzzy_params) if reading else {}
            assert s.policy_params.get("distance_input") == want.get("distance_input")
        with pytest.raises(HomenavError, match="navigation configuration"):
            build_scenario({k: v for k, v in r.config.items() if k != "config"}, 0)


def test_reading_rows_differ_from_the_paper_rows_only_by_their_reading():
    rows = configs.build_rows(configs.SIM_TABLES, 2)
    paper_rows = {(r.table, r.map, r.label): r for r in rows if r.scope == "paper"}
    for rd in configs.READINGS:
        mine = [r for r in rows if r.scope == rd.scope]
        assert {r.table for r in mine} == set(rd.tables)
        for r in mine:
            base = paper_rows[(r.table, r.map, r.label)].config
            assert r.seeds == paper_rows[(r.table, r.map, r.label)].seeds  # paired by seed
            diff = {k for k in set(base) | set(r.config) if base.get(k) != r.config.get(k)}
            assert diff <= {"strategy_params", "motion", "policy_params"}
    # default rows: the same jobs but the configuration
    for r in rows:
        if r.scope == "default":
            p = paper_rows[(r.table, r.map, r.label)].config
            assert {**r.config, "config": "paper"} == p


def test_table11_has_a_spec_literal_scope_on_the_main_map_only():
    rows = configs.build_rows(("T11",), 2, ("home", "layout:0:40x40"))
    spec = [r for r in rows if r.scope == configs.SPEC_DWA_SCOPE]
    assert sorted(r.label for r in spec) == ["fixed", "fuzzy", "pso"]
    assert {r.map for r in spec} == {"home"}
    default = {r.label: r for r in rows if r.scope == "paper" and r.map == "home"}
    for r in spec:  # paired with the paper rows: same seeds, same everything but the DWA
        assert r.seeds == default[r.label].seeds
        assert {k: v for k, v in r.config.items() if k != "dwa"} == default[r.label].config
    with pytest.raises(InvalidParameterError, match="unknown DWA preset"):
        configs.episode_config("home", "look-ahead", 1.2, "fuzzy", dwa="ros")
    with pytest.raises(InvalidParameterError, match="valid configuration names: default, paper"):
        configs.episode_config("home", "look-ahead", 1.2, "fuzzy", config="fast")


def test_strong_baseline_rows_join_the_paper_scopes_only():
    from homenav.experiments.baselines import Baselines, TuningSpec
    from homenav.local.types import Weights

    b = Baselines("paper", TuningSpec(), Weights(0.2, 0.5, 0.3),
                  {"any": Weights(0.3, 0.6, 0.1), "movers": Weights(0.3, 0.4, 0.3)})
    rows = configs.build_rows(("T10", "T11"), 2, readings=configs.READING_NAMES, baselines=b)
    labels = {}
    for r in rows:
        labels.setdefault((r.table, r.scope), set()).add(r.label)
    assert {"fixed (tuned)", "fixed (fuzzy mean)"} <= labels[("T11", "paper")]
    fusion = {"all-jump-points + fixed (tuned)", "all-jump-points + fixed (fuzzy mean)"}
    assert fusion <= labels[("T10", "paper")]
    assert "fixed (tuned)" not in labels[("T11", "default")]
    by = {(r.table, r.scope, r.label): r.config for r in rows}
    assert by[("T11", "paper", "fixed (tuned)")]["policy_params"] == {"alpha": 0.2, "beta": 0.5, "gamma": 0.3}
    # the fuzzy-mean baseline of a fuzzy reading is that reading's mean
    assert by[("T11", "paper/fuzzy-movers", "fixed (fuzzy mean)")]["policy_params"]["beta"] == 0.4
    assert by[("T11", "paper", "fixed (fuzzy mean)")]["policy_params"]["beta"] == 0.6
    # no mean for the 'ahead' reading: no such row there
    assert "fixed (fuzzy mean)" not in labels[("T11", "paper/fuzzy-ahead")]
    # the tuned weights are the same job in every scope that shares the reading's settings
    assert by[("T11", "paper/fuzzy-ahead", "fixed (tuned)")] == by[("T11", "paper", "fixed (tuned)")]


def test_dwa_departures_are_read_from_the_code():
    deps = {name: (ours, lit) for name, ours, lit, _ in dwa_departures()}
    ours, lit = PIPELINES["paper"].as_data(), PIPELINES["spec"].as_data()
    assert set(deps) == {"generator", "critic clearance", "critic velocity", "selectors"}
    assert deps["generator"] == (ours["generator"], lit["generator"])
    assert deps["selectors"] == (ours["selectors"], lit["selectors"])
    mine = {c["name"]: c for c in ours["critics"]}
    for name in ("heading", "collision", "braking"):  # the same in both: not a departure
        assert f"critic {name}" not in deps and mine[name] == {c["name"]: c for c in lit["critics"]}[name]
    text = "\n".join(dwa_section())
    assert "docs/dwa_study.md" in text and "`spec` pipeline" in text
    for name in deps:
        assert f"`{name}`" in text


def test_generated_map_query_and_obstacles_are_valid_for_the_planning_grid():
    from homenav.sim.route import planning_grid

    for k in range(4):
        map_id = f"layout:{k}:40x40"
        info = resolve_map(map_id)
        plan = info.grid.inflated(0.15)
        assert not plan.occupied[info.fixed_start] and not plan.occupied[info.fixed_goal]
        cfg = configs.episode_config(map_id, "look-ahead", 1.2, "fuzzy")
        s = build_scenario(cfg, 0)
        s.validate()  # start/goal/obstacle ends free, clear of walls, no obstacle on the robot
        from homenav.search import make_planner

        assert make_planner("jps").plan(planning_grid(info.grid, 0.15), info.fixed_start,
                                        info.fixed_goal).found
        assert len(map_obstacles(map_id)) >= 1


def test_code_digest_is_in_the_fingerprint(tmp_path, monkeypatch):
    from homenav.experiments import reproduce as rep

    seen = {}

    def fake_prepare(out, options, force=False):
        seen.update(options)
        raise InvalidParameterError("stop here")

    monkeypatch.setattr(rep, "prepare_output", fake_prepare)
    with pytest.raises(InvalidParameterError, match="stop here"):
        rep.reproduce(tmp_path / "o", reps=1, only="T4", workers=1, progress=False)
    assert seen["code"] == rep.code_digest() and len(seen["code"]) == 16
