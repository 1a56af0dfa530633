"""Episode jobs use the Scenario defaults; the SPEC-literal DWA rows really get DWAConfig.spec();
the report lists the DWA departures read from the code; the code digest is part of the fingerprint.

Runtime: about 2 s (no episodes are run).
"""

from __future__ import annotations

import dataclasses

import pytest

from homenav.errors import InvalidParameterError
from homenav.experiments import configs
from homenav.experiments.jobs import build_scenario, map_obstacles, resolve_map
from homenav.experiments.report import dwa_departures, dwa_section
from homenav.local.dwa import DWAConfig
from homenav.sim.scenario import Scenario, _make_dwa_config


def _dwa_of(scenario: Scenario) -> DWAConfig:
    return _make_dwa_config({"sensing_range_m": scenario.sensing_range_m, **scenario.dwa_params})


def test_every_default_episode_row_uses_the_scenario_defaults():
    rows = configs.build_rows(configs.SIM_TABLES, 1)
    default = Scenario()
    assert rows
    for r in rows:
        s = build_scenario(r.config, 0)
        assert s.inflation_m == default.inflation_m == default.robot.radius_m > 0
        assert s.plan_inflation_m is None  # not pinned: a change of the default is picked up
        if r.scope == configs.SPEC_DWA_SCOPE:
            assert _dwa_of(s) == DWAConfig.spec()
        else:
            assert s.dwa_params == {} and _dwa_of(s) == DWAConfig()


def test_table11_has_a_spec_literal_scope_on_the_main_map_only():
    rows = configs.build_rows(("T11",), 2, ("home", "layout:0:40x40"))
    spec = [r for r in rows if r.scope == configs.SPEC_DWA_SCOPE]
    assert sorted(r.label for r in spec) == ["fixed", "fuzzy", "pso"]
    assert {r.map for r in spec} == {"home"}
    default = {r.label: r for r in rows if r.scope == "episodes" and r.map == "home"}
    for r in spec:  # paired with the default rows: same seeds, same everything but the DWA
        assert r.seeds == default[r.label].seeds
        assert {k: v for k, v in r.config.items() if k != "dwa"} == default[r.label].config
    with pytest.raises(InvalidParameterError, match="unknown DWA preset"):
        configs.episode_config("home", "look-ahead", 1.2, "fuzzy", dwa="ros")


def test_dwa_departures_are_read_from_the_code():
    deps = {name: (ours, lit) for name, ours, lit, _ in dwa_departures()}
    ours, lit = DWAConfig(), DWAConfig.spec()
    for f in dataclasses.fields(DWAConfig):
        a, b = getattr(ours, f.name), getattr(lit, f.name)
        assert (f.name in deps) == (a != b)
        if a != b:
            assert deps[f.name] == (a, b)
    text = "\n".join(dwa_section())
    assert "docs/dwa_study.md" in text and "DWAConfig.spec()" in text
    for name in deps:
        assert f"`{name}`" in text


def test_generated_map_query_and_obstacles_are_valid_for_the_planning_grid():
    from homenav.sim.episode import planning_grid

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
