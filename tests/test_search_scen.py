"""Proof on the Moving AI benchmarks: every scenario line, the file's optimal length as oracle.

JPS (classic, with ``goal_shortcut=True`` and with ``prune=True``) and adaptive JPS (default,
reopening; and with ``prune=True``) run on every line of every .scen file; A* and the adaptive
JPS without reopening on every line too, except that on the 12 120-line maze file (where A* expands
~60 000 nodes per query) they run a seeded sample of 1 500 lines unless HOMENAV_FULL_PROOF=1;
Dijkstra on a seeded sample of 200 lines per map. docs/adaptive_jps.md reports that the
(1 + alpha) bound held without reopening on every line; this test checks that claim. Large files
are split into chunks so ``pytest -n 2`` balances them.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from homenav.maps import read_map, read_scen, scen_map_path
from homenav.search import make_planner

pytestmark = [pytest.mark.shared_data, pytest.mark.slow]

FILES = [
    "dao/arena.map.scen", "dao/arena2.map.scen", "dao/den312d.map.scen", "dao/lak303d.map.scen",
    "mapf/room-32-32-4-random-1.scen", "mapf/room-64-64-8-random-1.scen", "maze/maze512-1-0.map.scen",
    "random/random512-10-0.map.scen", "room/8room_000.map.scen", "room/16room_000.map.scen",
    "room/32room_000.map.scen", "room/64room_000.map.scen", "street/Berlin_0_256.map.scen",
    "street/Berlin_0_512.map.scen",
]
CHUNKS = {"maze/maze512-1-0.map.scen": 6, "random/random512-10-0.map.scen": 2, "room/8room_000.map.scen": 2}
MAZE_ASTAR_SAMPLE = 1500
ALPHA = 0.25
FULL = os.environ.get("HOMENAV_FULL_PROOF", "") == "1"

_cache: dict = {}


def _load(shared_data: Path, rel: str):
    if rel not in _cache:
        path = shared_data / "movingai" / rel
        queries = read_scen(path)
        _cache[rel] = (queries, read_map(scen_map_path(path, queries)))
    return _cache[rel]


CASES = [(rel, k, CHUNKS.get(rel, 1)) for rel in FILES for k in range(CHUNKS.get(rel, 1))]


def test_every_scenario_file_is_covered(shared_data):
    root = shared_data / "movingai"
    found = {p.relative_to(root).as_posix() for p in root.glob("*/*.scen")}
    assert found == set(FILES)


@pytest.mark.parametrize(("rel", "chunk", "nchunks"), CASES, ids=[f"{r}[{k}]" for r, k, _ in CASES])
def test_jps_astar_adaptive_on_every_line(shared_data, rel, chunk, nchunks):
    queries, grid = _load(shared_data, rel)
    mine = queries[chunk::nchunks]
    jps = make_planner("jps")
    jps_p = make_planner("jps", prune=True)
    jps_s = make_planner("jps", goal_shortcut=True)
    adaptive_p = make_planner("adaptive-jps", alpha=ALPHA, prune=True)
    astar = make_planner("astar")
    adaptive = make_planner("adaptive-jps", alpha=ALPHA)
    no_reopen = make_planner("adaptive-jps", alpha=ALPHA, reopen=False)
    assert adaptive.reopen  # the default is the proved variant
    astar_lines = set(range(len(mine)))
    if rel.startswith("maze/") and not FULL:
        rng = np.random.default_rng(2)
        astar_lines = set(rng.choice(len(mine), MAZE_ASTAR_SAMPLE // nchunks, replace=False).tolist())
    bad = []
    for i, q in enumerate(mine):
        r = jps.plan(grid, q.start_cell, q.goal_cell)
        if not (r.found and q.matches(r.cost_cells)):
            bad.append(("jps", q.line, r.cost_cells, q.optimal_length))
        r = jps_p.plan(grid, q.start_cell, q.goal_cell)
        if not (r.found and q.matches(r.cost_cells)):
            bad.append(("jps prune", q.line, r.cost_cells, q.optimal_length))
        r = jps_s.plan(grid, q.start_cell, q.goal_cell)
        if not (r.found and q.matches(r.cost_cells)):
            bad.append(("jps goal shortcut", q.line, r.cost_cells, q.optimal_length))
        a = adaptive_p.plan(grid, q.start_cell, q.goal_cell)
        if not (a.found and q.optimal_length - q.tolerance <= a.cost_cells
                <= (1 + ALPHA) * q.optimal_length + q.tolerance):
            bad.append(("adaptive-jps prune", q.line, a.cost_cells, q.optimal_length))
        a = adaptive.plan(grid, q.start_cell, q.goal_cell)
        if not (a.found and a.cost_cells <= (1 + ALPHA) * q.optimal_length + q.tolerance):
            bad.append(("adaptive-jps", q.line, a.cost_cells, q.optimal_length))
        if a.cost_cells < q.optimal_length - q.tolerance:
            bad.append(("adaptive-jps below optimal", q.line, a.cost_cells, q.optimal_length))
        if i in astar_lines:
            b = no_reopen.plan(grid, q.start_cell, q.goal_cell)
            if not (b.found and b.cost_cells <= (1 + ALPHA) * q.optimal_length + q.tolerance):
                bad.append(("adaptive-jps reopen=False", q.line, b.cost_cells, q.optimal_length))
            s = astar.plan(grid, q.start_cell, q.goal_cell)
            if not (s.found and q.matches(s.cost_cells)):
                bad.append(("astar", q.line, s.cost_cells, q.optimal_length))
    assert not bad, bad[:10]


@pytest.mark.parametrize("rel", FILES)
def test_dijkstra_on_a_sample_of_200_lines(shared_data, rel):
    queries, grid = _load(shared_data, rel)
    rng = np.random.default_rng(1)
    idx = rng.choice(len(queries), min(200, len(queries)), replace=False)
    dijkstra = make_planner("dijkstra")
    bad = []
    for i in idx:
        q = queries[i]
        r = dijkstra.plan(grid, q.start_cell, q.goal_cell)
        if not (r.found and q.matches(r.cost_cells)):
            bad.append((q.line, r.cost_cells, q.optimal_length))
    assert not bad, bad[:10]
