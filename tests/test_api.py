"""The public API: homenav.plan / homenav.navigate, lazy imports, the registries, the docstring
examples of the modules this API adds and the README's Library section (run as doctests)."""

from __future__ import annotations

import dataclasses
import doctest
import importlib
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import homenav
from homenav.errors import InvalidParameterError, QueryError

README = Path(__file__).resolve().parents[1] / "README.md"
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE

MODULES = ["homenav", "homenav.registry", "homenav.extras", "homenav.pathio", "homenav.maps.raycast",
           "homenav.sim.episode", "homenav.local", "homenav.local.policies", "homenav.coordination.base",
           "homenav.search"]
OPTIONAL = {"homenav.gym": "gymnasium", "homenav.gym.env": "gymnasium", "homenav.gym.controller": "gymnasium",
            "homenav.rosbag": "rosbags"}


@pytest.mark.parametrize("name", MODULES + list(OPTIONAL))
def test_docstring_examples_run(name):
    if name in OPTIONAL:
        pytest.importorskip(OPTIONAL[name], reason=f"{name} needs {OPTIONAL[name]} (an optional extra)")
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=FLAGS)
    assert result.attempted > 0, f"no examples in {name}"
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_readme_library_section_runs():
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Library"): text.index("\n## ", text.index("## Library") + 5)]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    examples = [b for b in blocks if b.lstrip().startswith(">>>")]
    assert len(examples) >= 2
    parser, runner = doctest.DocTestParser(), doctest.DocTestRunner(optionflags=FLAGS)
    for i, block in enumerate(examples):
        test = parser.get_doctest(block, {}, f"README Library block {i}", str(README), 0)
        runner.run(test)
    assert runner.failures == 0 and runner.tries > 5


def test_import_homenav_loads_no_layer():
    code = ("import sys, homenav; print(sorted(m for m in sys.modules if m.startswith('homenav'))); "
            "print('numpy' in sys.modules, 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    mods, heavy = out.splitlines()
    assert mods == "['homenav', 'homenav.errors']"
    assert heavy == "False False"


def test_plan_takes_a_grid_or_a_bool_array():
    from homenav.maps import GridMap

    occ = np.zeros((6, 6), dtype=bool)
    occ[2, :5] = True
    r = homenav.plan(occ, (0, 0), (5, 0))
    assert r.found and r.planner == "adaptive-jps" and r.length_m == pytest.approx(r.cost_cells)
    r2 = homenav.plan(GridMap(occ, 0.5), (0, 0), (5, 0), planner="dijkstra")
    assert r2.cost_cells == pytest.approx(r.cost_cells) and r2.length_m == pytest.approx(0.5 * r2.cost_cells)
    assert homenav.plan(occ, (0, 0), (5, 0), resolution_m=0.1).length_m == pytest.approx(0.1 * r.cost_cells)
    with pytest.raises(InvalidParameterError, match="bool array"):
        homenav.plan(occ.astype(int), (0, 0), (5, 0))
    with pytest.raises(InvalidParameterError, match="has its own"):
        homenav.plan(GridMap(occ, 0.5), (0, 0), (5, 0), resolution_m=0.1)
    with pytest.raises(QueryError, match="obstacle"):
        homenav.plan(occ, (2, 0), (5, 0))
    with pytest.raises(InvalidParameterError, match="valid planner names"):
        homenav.plan(occ, (0, 0), (5, 0), planner="rrt")


def test_navigate_takes_a_scenario_fields_or_a_file(tmp_path):
    from homenav.sim import Scenario, run_episode, scenario_to_dict

    s = dataclasses.replace(Scenario(), time_limit_s=3.0, policy="fixed")
    ref = run_episode(s, 2)
    for arg, kw in ((s, {}), ({"time_limit_s": 3.0, "policy": "fixed"}, {}), (None, {"time_limit_s": 3.0,
                                                                                     "policy": "fixed"})):
        r = homenav.navigate(arg, 2, **kw)
        np.testing.assert_array_equal(r.trajectory_xy_m, ref.trajectory_xy_m)
    import yaml

    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(scenario_to_dict(s)))
    np.testing.assert_array_equal(homenav.navigate(f, 2).trajectory_xy_m, ref.trajectory_xy_m)
    from homenav.maps import load_map

    r = homenav.navigate({"map": load_map("home"), "obstacles": (), "time_limit_s": 1.0})
    assert len(r.log) == 10
    with pytest.raises(InvalidParameterError, match="unknown scenario field 'speed'"):
        homenav.navigate(speed=2.0)
    with pytest.raises(InvalidParameterError, match="scenario must be"):
        homenav.navigate(42)


def test_lazy_names_and_layer_exports():
    assert homenav.GridMap.__name__ == "GridMap" and callable(homenav.load_map)
    assert homenav.Scenario().planner == "adaptive-jps"
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        homenav.nope  # noqa: B018
    import homenav.local as local

    assert {"DWA", "DWAConfig", "RobotConfig", "make_policy", "Weights"} <= set(local.__all__)
    assert local.DWAConfig().v_samples > 0
    with pytest.raises(AttributeError):
        local.nope  # noqa: B018


def test_one_registry_for_planners_strategies_and_policies():
    from homenav.coordination import STRATEGY_NAMES, make_strategy
    from homenav.coordination.base import STRATEGIES
    from homenav.local.critics import CRITICS
    from homenav.local.policies import POLICIES, POLICY_NAMES, make_policy
    from homenav.registry import Registry
    from homenav.search import PLANNER_NAMES, PLANNERS

    for reg, names in ((PLANNERS, PLANNER_NAMES), (STRATEGIES, STRATEGY_NAMES), (POLICIES, POLICY_NAMES)):
        assert isinstance(reg, Registry) and reg.names == names and len(reg) == len(names)
        listed = f"valid {reg.kind} names: {', '.join(sorted(names))}"
        with pytest.raises(InvalidParameterError, match=listed):
            reg.make("nonsense")
    assert isinstance(CRITICS, Registry)
    with pytest.raises(InvalidParameterError, match="weight policy 'fixed' has no parameter 'swarm'"):
        make_policy("fixed", swarm=3)
    with pytest.raises(InvalidParameterError, match="waypoint strategy 'look-ahead' has no parameter"):
        make_strategy("look-ahead", speed=1)


def test_lazy_registry_entries_import_on_first_use():
    code = ("import sys; from homenav.local.policies import POLICY_NAMES; "
            "print('homenav.local.policies.pso' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
    from homenav.registry import Registry

    reg = Registry("thing")
    reg.register("sqrt", "math:sqrt")
    assert reg.factory("sqrt")(9.0) == 3.0
    with pytest.raises(ValueError, match="twice"):
        reg.register("sqrt", "math:sqrt")
    with pytest.raises(ValueError, match="module:attribute"):
        reg.register("bad", "math.sqrt")
