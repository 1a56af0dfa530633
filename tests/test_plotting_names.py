"""One name per concept: the plan table, its JSON and the figures call a planner's path points
the same ("jump points" for JPS planners, "turning points" for the others); and the plotting
modules' docstring examples run. Runtime: ~3 s."""

from __future__ import annotations

import doctest
import importlib
import json

import pytest

from homenav.cli import main
from homenav.plotting.names import JUMP_POINTS, TURNING_POINTS, point_label


def test_point_label_follows_the_planner_kind():
    from homenav.search import PLANNER_NAMES

    for name in PLANNER_NAMES:
        assert point_label(name) == (JUMP_POINTS if name in ("jps", "adaptive-jps") else TURNING_POINTS)


def _table(out: str) -> tuple[str, dict[str, list[str]]]:
    lines = out.splitlines()
    header = next(ln for ln in lines if ln.startswith("planner"))
    rows = {ln.split()[0]: ln.split() for ln in lines[lines.index(header) + 2:] if ln.strip()
            and not ln.startswith(("wrote", "map "))}
    return header, rows


def test_plan_table_json_and_figure_agree(tmp_path, capsys):
    fig = tmp_path / "plan.png"
    assert main(["plan", "--map", "home", "--compare", "dijkstra,jps", "--plot", str(fig)]) == 0
    header, rows = _table(capsys.readouterr().out)
    assert "jump points" in header and "turning points" in header
    assert header.index(JUMP_POINTS) < header.index(TURNING_POINTS)
    # each row fills the column of its own kind and shows "-" in the other
    jps, dij = rows["jps"], rows["dijkstra"]
    assert jps[8] != "-" and jps[9] == "-" and dij[8] == "-" and dij[9] != "-"
    assert main(["plan", "--map", "home", "--compare", "dijkstra,jps", "--json"]) == 0
    objs = {o["planner"]: o for o in map(json.loads, capsys.readouterr().out.splitlines())}
    assert objs["jps"]["point_kind"] == JUMP_POINTS and objs["dijkstra"]["point_kind"] == TURNING_POINTS
    assert int(jps[8]) == objs["jps"]["jump_points"]
    assert int(dij[9]) == objs["dijkstra"]["jump_points"]
    # one planner kind: one column, named for it
    assert main(["plan", "--map", "home", "--planner", "astar"]) == 0
    header, rows = _table(capsys.readouterr().out)
    assert TURNING_POINTS in header and JUMP_POINTS not in header


def test_trajectory_legend_names_points_by_the_planner():
    import dataclasses

    from homenav.plotting.navigation import trajectory_figure
    from homenav.sim import Scenario, run_episode

    s = dataclasses.replace(Scenario(), planner="dijkstra", planner_params={}, time_limit_s=0.5)
    fig = trajectory_figure(s.load_grid(), [run_episode(s)])
    labels = {t.get_text() for t in fig.legends[0].get_texts()}
    assert TURNING_POINTS in labels and JUMP_POINTS not in labels


@pytest.mark.parametrize("module", ["names", "style", "planning", "navigation", "fuzzy", "view", "viewer"])
def test_docstring_examples_run(module):
    mod = importlib.import_module(f"homenav.plotting.{module}")
    failed, attempted = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert failed == 0
    if module in ("names", "style", "fuzzy", "view", "viewer"):
        assert attempted > 0
