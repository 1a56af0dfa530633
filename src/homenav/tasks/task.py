"""Tasks: the episodes a benchmark runs, and the scenario each one is.

A :class:`Task` is one benchmark episode: a map (:class:`~homenav.tasks.maps.MapEntry`), a
start/goal pair (:mod:`homenav.tasks.pairs`; None for the paper scenario's fixed query), an
episode seed, a configuration, a weight policy, a number of crossing movers and a time limit.
:func:`build_tasks` makes a suite of them; :func:`scenario_of` turns one into a
:class:`~homenav.sim.scenario.Scenario` -- the paper scenario, or the pair on its map with
:func:`crossing_movers` laid across its global path -- and :func:`with_time_limit` gives it its
limit (by default ``max(60 s, 4 x global path length / v_max)``: :func:`auto_time_limit_s`).
``homenav evaluate``, ``homenav navigate --map`` and the Gymnasium environment build their
scenarios here; this is the one place to add a family of tasks.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from homenav.maps.grid import GridMap
from homenav.tasks.maps import MapEntry, entry_of, load_grid
from homenav.tasks.pairs import NavPair, connected_free_cells, sample_pairs


@dataclass(frozen=True)
class Task:
    """One benchmark episode."""

    entry: MapEntry
    pair_index: int
    pair: NavPair | None  # None: the paper scenario's fixed query
    seed: int
    config: str
    policy: str
    movers: int  # crossing movers; -1: the paper scenario's shuttling obstacles
    time_limit_s: float | None  # None: auto
    sensing: str = "ground-truth"  # homenav.sim.sensing.SensingConfig.coerce's text
    world: str = ""  # what the map lacks: "", "unmapped:K", "door[:alt|:none]" (tasks.world_changes)


def build_tasks(entries: list[MapEntry], pairs_per_map: int, seed: int, configs: list[str],
                policies: list[str], movers: int, time_limit_s: float | None,
                pairs: list[NavPair] | None = None, inflation_m: float = 0.15,
                unknown: str = "occupied", sensing: str = "ground-truth", world: str = "") -> list[Task]:
    """The episodes of a suite (``pairs`` given: exactly those, on the maps they name; ``unknown``
    applies to the maps of the pairs that ``entries`` do not name; ``sensing`` and ``world`` as
    :class:`Task`'s)."""
    out: list[Task] = []
    by_spec = {e.spec: e for e in entries}

    def add(entry, i, pair, s):
        for cfg in configs:
            for pol in policies:
                out.append(Task(entry, i, pair, s, cfg, pol, -1 if entry.group == "paper" else movers,
                                time_limit_s, sensing, world))

    if pairs is not None:
        for i, p in enumerate(pairs):
            entry = by_spec.get(p.map) or entry_of(p.map, unknown)
            add(entry, i, p, seed + i if p.seed is None else p.seed)
        return out
    for entry in entries:
        if entry.group == "paper":
            for k in range(pairs_per_map):
                add(entry, k, None, seed + k)
            continue
        grid = load_grid(entry.spec, entry.unknown)
        for i, p in enumerate(entry_pairs(entry, grid, pairs_per_map, seed, inflation_m)):
            add(entry, i, p, seed + i)
    return out


def read_pairs_files(paths, unknown: str = "occupied") -> list[NavPair]:
    """The pairs of the pairs files ``paths`` in order, each row checked on its map before anything
    runs: the map loads (``paper``: the paper scenario, its home map and obstacles with the row's
    start and goal, as ``--map paper`` runs it), start and goal lie inside it and off its walls, and
    the paper scenario's obstacles leave the start free.

    Raises
    ------
    homenav.errors.MapFormatError, homenav.errors.QueryError
        A malformed file (:func:`homenav.tasks.pairs.read_pairs_with_lines`), or a row whose map does
        not load or whose start or goal does not fit it; the message names the file and the line.
    """
    from homenav.errors import HomenavError, MapFormatError, cut
    from homenav.tasks.pairs import check_pair_on_map, read_pairs_with_lines

    out: list[NavPair] = []
    for path in paths:
        for line, p in read_pairs_with_lines(path):
            try:
                entry = entry_of(p.map, unknown)
                grid = load_grid(entry.spec, entry.unknown)
            except HomenavError as exc:
                raise MapFormatError(path, cut(exc, 500), line=line) from None
            check_pair_on_map(p, grid, f"{path}, line {line}")
            if entry.group == "paper":
                task = Task(entry, 0, p, 0 if p.seed is None else p.seed, "default", "fuzzy", -1, None)
                try:
                    scenario_of(task).validate()
                except HomenavError as exc:
                    raise MapFormatError(path, f"on the paper scenario: {cut(exc, 500)}", line=line) from None
            out.append(p)
    return out


def entry_pairs(entry: MapEntry, grid: GridMap, n: int, seed: int, inflation_m: float) -> list[NavPair]:
    """The seeded pairs of one map of a suite (a generated layout: one pair across the home)."""
    if entry.group == "layouts":
        xy = grid.cell_to_world(connected_free_cells(grid, inflation_m))
        diag = float(np.hypot(*(xy.max(0) - xy.min(0)))) if len(xy) else 0.0
        return sample_pairs(grid, 1, seed, inflation_m, map_spec=entry.spec, min_separation_m=0.4 * diag)
    return sample_pairs(grid, n, seed, inflation_m, map_spec=entry.spec)


def suite_pairs(tasks: list[Task]) -> list[NavPair]:
    """The distinct pairs of ``tasks`` in order, each with its episode's seed (for the pairs file:
    any of its rows run alone replays that episode)."""
    seen: dict = {}
    for t in tasks:
        if t.pair is not None:
            p = dataclasses.replace(t.pair, seed=t.seed)
            seen.setdefault((t.entry.spec, p), p)
    return list(seen.values())


def scenario_of(task: Task):
    """The :class:`homenav.sim.Scenario` of a task (movers laid across its path and the world's
    changes on it if asked; its time limit still the Scenario's: :func:`with_time_limit` sets the
    task's)."""
    return scenario_and_world(task)[0]


def scenario_and_world(task: Task):
    """``(scenario, world label)`` of a task (:func:`scenario_of`;
    :func:`homenav.tasks.world_changes.with_world_changes`'s label)."""
    from homenav.sim.presets import apply_config
    from homenav.sim.scenario import Scenario

    base = Scenario()
    if task.pair is None:  # the paper scenario: the built-in home query and obstacles
        s = dataclasses.replace(base, seed=task.seed, policy=task.policy)
    elif task.entry.group == "paper":  # a pair on the paper scenario: its map and obstacles, the pair's query
        s = dataclasses.replace(base, seed=task.seed, policy=task.policy, start_xy_m=task.pair.start_xy_m,
                                goal_xy_m=task.pair.goal_xy_m)
    else:
        grid = load_grid(task.entry.spec, task.entry.unknown)
        s = dataclasses.replace(base, name=task.entry.label, map=grid, start_xy_m=task.pair.start_xy_m,
                                goal_xy_m=task.pair.goal_xy_m, obstacles=(), seed=task.seed,
                                policy=task.policy)
    s = apply_config(s, task.config)
    if task.movers > 0:
        s = dataclasses.replace(s, obstacles=crossing_movers(s, task.movers))
    label = ""
    if task.world:
        from homenav.tasks.world_changes import with_world_changes

        s, label = with_world_changes(s, task.world, task.seed)
    if task.sensing != "ground-truth":
        s = dataclasses.replace(s, sensing=task.sensing)
    return s, label


#: half-length range of a crossing mover's lane (m): at least 1.5 m long. A mover shuttling on a
#: lane of length L crossed near its middle keeps the crossing clear for about 2 (L/2 - w) / v
#: seconds a period (w = 0.4 m, the reach of the two bodies plus a margin; v ~ 0.75 m/s), and a robot
#: needs about a second at speed to cross the 0.8 m strip: a shorter lane across a doorway is a
#: blockade that leaves no gap (docs/navigation.md), not a person crossing the path
CROSSING_HALF_LENGTH_M = (0.75, 1.6)


def crossing_movers(scenario, count: int) -> tuple:
    """``count`` shuttling obstacles across the global path of ``scenario`` (deterministic), each on a
    lane of :data:`CROSSING_HALF_LENGTH_M` laid across the path where the free space allows it
    (:func:`homenav.tasks.layouts.crossing_obstacle_paths` in its ``transversal`` mode only: at
    most 1 m of the path within a body's reach of the lane, never a lane along the path, which in a
    corridor is a blockade; fewer movers if nowhere allows)."""
    from homenav.maps.distance import segment_clearance_m
    from homenav.sim.obstacles import ObstacleSpec
    from homenav.sim.pieces import build_navigator_config
    from homenav.sim.route import plan_path
    from homenav.tasks.layouts import crossing_obstacle_paths

    grid = scenario.load_grid()
    # across the route the robot will take (its configuration's safety margins, not the refinement:
    # the refined course stays within a metre of this route)
    margins = build_navigator_config(scenario.effective_navigator_params()).plan_margins_m
    plan, path_xy = plan_path(scenario, margins_m=margins)
    if not plan.found:
        return ()
    radius = ObstacleSpec((0.0, 0.0), (1.0, 0.0)).radius_m
    r = scenario.robot.radius_m
    segs = crossing_obstacle_paths(
        grid, path_xy, count=count, clearance_m=radius + 0.02, half_length_m=CROSSING_HALF_LENGTH_M,
        modes=("transversal",),
        distance_fn=lambda xy: segment_clearance_m(grid, xy, cap_m=1.0),
        avoid_xy_m=(scenario.start_xy_m, scenario.goal_xy_m), avoid_m=radius + r + 0.1,
    )
    return tuple(ObstacleSpec(a, b, radius_m=radius) for a, b in segs)


def auto_time_limit_s(plan_length_m: float, v_max_mps: float) -> float:
    """The default limit: ``max(60 s, 4 x plan length / v_max)``, at most
    :func:`homenav.limits.max_time_limit_s` (an hour unless raised).

    >>> auto_time_limit_s(10.0, 0.8), auto_time_limit_s(100.0, 0.8), auto_time_limit_s(1e6, 0.8)
    (60.0, 500.0, 3600.0)
    """
    from homenav.limits import max_time_limit_s

    return min(max(60.0, 4.0 * plan_length_m / v_max_mps), max_time_limit_s())


def with_time_limit(scenario, time_limit_s: float | None):
    """``scenario`` (validated) with ``time_limit_s``, or with :func:`auto_time_limit_s` of its global
    path when None."""
    s = scenario.validate()
    if time_limit_s is None:
        from homenav.sim.route import plan_path

        plan, _ = plan_path(s)
        time_limit_s = auto_time_limit_s(plan.length_m if plan.found else 0.0, s.robot.v_max_mps)
    return dataclasses.replace(s, time_limit_s=time_limit_s)
