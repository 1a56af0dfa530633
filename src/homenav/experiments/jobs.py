"""The job functions the runner ships to workers: one planner query, one simulated episode.

Each depends only on its job (map id, configuration, seed), so results are identical wherever
they run. Maps are resolved once per process (:func:`resolve_map`): the built-in home map as
shipped; a generated layout (``layout:SEED:RxC``) regenerated from its seed; a file (``file:PATH``)
loaded and, if finer than 0.2 m, coarsened to 0.2 m (a coarse cell is blocked if any fine cell is,
so paths stay free at the fine scale; the robot is 0.3 m wide, so finer grids only cost time).
A non-built-in map is given to its :class:`homenav.sim.scenario.Scenario` as the GridMap itself.

Planner timing is a job of its own (:func:`timing_job`), one per table, scope, map, seed and pass,
so the planners a table compares are timed in the same process on the same query, interleaved:
after two warm-up calls each (numba compiles on first use per process), :data:`TIMING_ROUNDS`
rounds run every planner once, in the table's order on even rounds and in reverse on odd ones
(ABC CBA ...), so slow drifts of the machine and position in the round fall alike on all of them.
A call's time is its thread CPU time (``PlanResult.cpu_time_s``: the search proper, without the
time the thread spends descheduled by other processes); a planner's time in a job is its minimum
over the rounds (the noise on a shared machine only ever adds time). Every timing job runs in
:data:`TIMING_PASSES` = 2 passes, scheduled apart (the reproduction runs pass 0 before the episodes
and pass 1 after them, possibly in another worker process): a planner row's ``time_ms`` is the
smaller of the two passes' minima, and ``time_ms_a`` / ``time_ms_b`` are the passes themselves, two
repeated measurements whose difference the report states as the noise. :func:`plan_job` records
the counts, path and optimality only.
"""

from __future__ import annotations

import dataclasses
import functools
import gc
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from homenav.errors import HomenavError
from homenav.experiments import configs
from homenav.experiments.runner import Job
from homenav.maps.grid import GridMap
from homenav.tasks.layouts import choose_queries, coarsen, crossing_obstacle_paths, generate_home

WORK_RESOLUTION_M = 0.2
#: clearance of the generated start/goal cells: robot radius 0.15 m plus a margin
QUERY_CLEARANCE_M = 0.3
#: interleaved rounds of a timing job (each planner's time is its minimum over them)
TIMING_ROUNDS = 20
#: repeated passes of every timing job (their difference is the reported noise)
TIMING_PASSES = 2


@dataclass(frozen=True)
class MapInfo:
    map_id: str
    grid: GridMap
    spec: str | GridMap  # what the Scenario's map is: "home" or the grid itself
    resolution_m: float | None
    fixed_start: tuple[int, int]
    fixed_goal: tuple[int, int]
    start_xy_m: tuple[float, float]
    goal_xy_m: tuple[float, float]


@functools.lru_cache(maxsize=64)
def resolve_map(map_id: str) -> MapInfo:
    """The grid, the Scenario map spec and the fixed query of ``map_id`` (cached per process)."""
    if map_id == "home":
        from homenav.maps import load_builtin

        b = load_builtin("home")
        g = b.grid
        (sr, sc), (tr, tc) = g.world_to_cell(b.start_xy_m), g.world_to_cell(b.goal_xy_m)
        s, t = (int(sr), int(sc)), (int(tr), int(tc))
        return MapInfo(map_id, g, "home", None, s, t, b.start_xy_m, b.goal_xy_m)
    grid = _load_other(map_id)
    spec = grid  # a Scenario takes the GridMap itself
    # the fixed query is navigated (T10, T11): both ends free on the planning grid, reachable there
    ((s, t),) = choose_queries(grid, 1, seed=configs.PAIRS_SEED + 1, clearance_m=QUERY_CLEARANCE_M,
                               inflation_m=robot_radius_m())
    (sx, sy), (gx, gy) = grid.cell_to_world(s), grid.cell_to_world(t)
    sxy, gxy = (float(sx), float(sy)), (float(gx), float(gy))
    return MapInfo(map_id, grid, spec, None, s, t, sxy, gxy)


def _load_other(map_id: str) -> GridMap:
    if map_id.startswith("layout:"):
        seed, r, c, clutter = parse_layout_id(map_id)
        g = generate_home(seed, r, c, WORK_RESOLUTION_M, clutter=clutter)
    elif map_id.startswith("file:"):
        from homenav.maps import load_map

        path = Path(map_id[5:])
        if path.suffix.lower() in (".png", ".json"):
            g = load_map(path, WORK_RESOLUTION_M)
        else:
            g = load_map(path)
        if g.resolution_m < WORK_RESOLUTION_M - 1e-9:
            g = coarsen(g, round(WORK_RESOLUTION_M / g.resolution_m) * g.resolution_m)
    else:
        raise HomenavError(f"unknown map id '{map_id}'")
    from homenav.tasks.layouts import largest_free_component

    # only the largest free region is used: unreachable pockets are walled off
    occ = g.occupied | ~largest_free_component(g.occupied)
    return GridMap(occ, g.resolution_m, (0.0, 0.0), configs.map_label(map_id))


def parse_layout_id(map_id: str) -> tuple[int, int, int, float | None]:
    """``(seed, rows, cols, clutter or None)`` of a layout map id
    (:func:`homenav.experiments.configs.layout_id`, the map grammar's ``layout:SEED:RxC[:cLEVEL]``)."""
    from homenav.tasks.maps import parse_layout_spec

    try:
        return parse_layout_spec(map_id)
    except HomenavError as exc:
        raise HomenavError(f"bad layout map id '{map_id}': {exc}") from None


@functools.lru_cache(maxsize=64)
def query_pairs(map_id: str, n: int) -> tuple:
    """The ``n`` seeded random start/goal pairs of ``map_id`` (query index = seed of a pairs job)."""
    info = resolve_map(map_id)
    # searched on the raw grid, as the paper's Table 9
    return tuple(choose_queries(info.grid, n, seed=configs.PAIRS_SEED, clearance_m=0.0, inflation_m=0.0))


@functools.lru_cache(maxsize=64)
def _planner(name: str, params_key: tuple):
    from homenav.search import make_planner

    return make_planner(name, **dict(params_key))


@functools.lru_cache(maxsize=4096)
def _optimal_cost(map_id: str, s: tuple, t: tuple) -> float:
    r = _planner("dijkstra", ()).plan(resolve_map(map_id).grid, s, t)
    return float(r.cost_cells)


def _query(cfg: dict, seed: int) -> tuple[MapInfo, tuple, tuple]:
    info = resolve_map(cfg["map"])
    if cfg["query"] == "fixed":
        return info, info.fixed_start, info.fixed_goal
    s, t = query_pairs(cfg["map"], int(cfg["n_pairs"]))[seed]
    return info, s, t


def plan_job(job: Job) -> dict:
    """One planner query: counts, path cost and optimality (timing: :func:`timing_job`)."""
    cfg = job.config
    info, s, t = _query(cfg, job.seed)
    planner = _planner(cfg["planner"], tuple(sorted(cfg["params"].items())))
    r = planner.plan(info.grid, s, t)
    opt = _optimal_cost(cfg["map"], s, t)
    return {
        "start_row": s[0],
        "start_col": s[1],
        "goal_row": t[0],
        "goal_col": t[1],
        "found": bool(r.found),
        "cost_cells": float(r.cost_cells),
        "length_m": float(r.length_m),
        "expanded": int(r.expanded),
        "generated": int(r.generated),
        "touched": int(r.touched),
        "efficiency": float(r.efficiency()),
        "jump_points": len(r.jump_points),
        "optimal_cost_cells": opt,
        "suboptimality": float(r.cost_cells / opt) if opt > 0 else 1.0,
        "optimal": bool(abs(r.cost_cells - opt) <= 1e-9 * max(1.0, opt)),
    }


@dataclass(frozen=True)
class TimingGroup:
    """The planners of one table, scope and map, timed together: one timing job per seed."""

    table: str
    scope: str
    map: str
    labels: tuple[str, ...]
    jobs: tuple[Job, ...]  #: pass 0, one per seed
    repeats: tuple[Job, ...]  #: pass 1, one per seed


def timing_groups(rows, rounds: int = TIMING_ROUNDS) -> list[TimingGroup]:
    """One :class:`TimingGroup` per (table, scope, map) of the planner rows in ``rows``.

    Parameters
    ----------
    rows : list of homenav.experiments.configs.Row
        The reproduction's rows; those of kind ``plan`` are grouped, in row order.
    rounds : int
        Interleaved rounds per timing job (at least 2: the noise estimate needs two halves).

    Returns
    -------
    list of TimingGroup

    Raises
    ------
    InvalidParameterError
        If ``rounds`` is below 2, or rows of one group differ in map, query or seeds.

    Examples
    --------
    >>> from homenav.experiments.configs import build_rows
    >>> g = timing_groups(build_rows(("T9",), 2))[0]
    >>> g.table, g.scope, g.labels[:2], len(g.jobs), g.repeats[1].config["pass"]
    ('T9', 'fixed', ('dijkstra', 'astar-euclidean'), 2, 1)
    """
    from homenav.errors import InvalidParameterError

    if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 2:
        raise InvalidParameterError(f"timing rounds must be an integer >= 2, got {rounds!r}")
    grouped: dict[tuple, list] = {}
    for r in rows:
        if r.kind == "plan":
            grouped.setdefault((r.table, r.scope, r.map), []).append(r)
    out = []
    for (table, scope, map_id), rs in grouped.items():
        first = rs[0]
        for r in rs[1:]:
            same = (r.config["map"], r.config["query"], r.config["n_pairs"], r.seeds) == (
                first.config["map"], first.config["query"], first.config["n_pairs"], first.seeds)
            if not same:
                raise InvalidParameterError(
                    f"rows of {table}/{scope}/{map_id} differ in map, query or seeds; cannot time together")
        cfg = {
            "table": table,
            "scope": scope,
            "map": first.config["map"],
            "query": first.config["query"],
            "n_pairs": first.config["n_pairs"],
            "planners": [[r.label, r.config["planner"], r.config["params"]] for r in rs],
            "rounds": rounds,
        }
        passes = [tuple(Job.make("timing", {**cfg, "pass": k}, s) for s in first.seeds)
                  for k in range(TIMING_PASSES)]
        out.append(TimingGroup(table, scope, map_id, tuple(r.label for r in rs), *passes))
    return out


def timing_job(job: Job) -> dict:
    """Time a table's planners on one query, interleaved, on thread CPU time (see module docstring).

    Returns ``{"time_ms": {label: minimum over the rounds}, "expanded": {label: count}, "rounds": k}``.
    """
    cfg = job.config
    info, s, t = _query(cfg, job.seed)
    labels = [lab for lab, _, _ in cfg["planners"]]
    planners = [_planner(name, tuple(sorted(params.items()))) for _, name, params in cfg["planners"]]
    k = int(cfg["rounds"])
    expanded = {}
    for lab, p in zip(labels, planners, strict=True):
        p.plan(info.grid, s, t)
        expanded[lab] = int(p.plan(info.grid, s, t).expanded)
    times = np.empty((k, len(planners)))
    order = list(range(len(planners)))
    # a collection inside one call would be charged to that planner
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        for r in range(k):
            for i in (order if r % 2 == 0 else order[::-1]):
                times[r, i] = planners[i].plan(info.grid, s, t).cpu_time_s
    finally:
        if was_enabled:
            gc.enable()
    return {
        "time_ms": {lab: float(times[:, i].min()) * 1e3 for i, lab in enumerate(labels)},
        "expanded": expanded,
        "rounds": k,
    }


# ---------------------------------------------------------------- episodes
@functools.lru_cache(maxsize=64)
def map_obstacles(map_id: str) -> tuple:
    """Moving-obstacle specs of ``map_id``: the paper scenario's on home, else two crossing the path."""
    from homenav.sim.obstacles import ObstacleSpec
    from homenav.sim.scenario import PAPER_OBSTACLES

    if map_id == "home":
        return tuple(PAPER_OBSTACLES)
    from homenav.maps.distance import segment_clearance_m
    from homenav.sim.route import planning_grid

    info = resolve_map(map_id)
    # the path the episode will plan: on the grid inflated by the robot radius
    plan_grid = planning_grid(info.grid, robot_radius_m(), info.fixed_start, info.fixed_goal)
    r = _planner("adaptive-jps", (("alpha", configs.ALPHA), ("window", configs.WINDOW))).plan(
        plan_grid, info.fixed_start, info.fixed_goal
    )
    radius = ObstacleSpec((0.0, 0.0), (1.0, 0.0)).radius_m
    segs = crossing_obstacle_paths(
        info.grid, info.grid.cell_to_world(r.path), count=2, clearance_m=radius + 0.02,
        distance_fn=lambda xy: segment_clearance_m(info.grid, xy, cap_m=1.0),
        avoid_xy_m=(info.start_xy_m, info.goal_xy_m), avoid_m=radius + robot_radius_m() + 0.1,
    )
    return tuple(ObstacleSpec(a, b, radius_m=radius) for a, b in segs)


def robot_radius_m() -> float:
    """The robot radius of the scenarios (the planning inflation by default)."""
    from homenav.local.robot import RobotConfig

    return RobotConfig().radius_m


def build_scenario(cfg: dict, seed: int):
    """The :class:`homenav.sim.scenario.Scenario` of an episode job configuration.

    Everything an episode of the reproduction depends on is set here from the job, explicitly: the
    map (its query and its movers, :func:`map_obstacles`), adaptive JPS with the paper's alpha and
    window, the job's strategy, policy and their parameters, the named navigation configuration
    (``cfg["config"]``, required: ``paper`` or ``default``, :mod:`homenav.sim.presets`), the
    obstacle motion (``cfg["motion"]``, default ``shuttle``) and, for ``dwa: spec``, the ``spec`` DWA
    pipeline (SPEC section 4 literally, :mod:`homenav.local.pipelines`). The rest (robot, limits,
    planning inflation = robot radius) is ``Scenario()``'s.
    """
    from homenav.sim.scenario import Scenario

    if "config" not in cfg:
        raise HomenavError(f"episode job without a navigation configuration ('config'): {cfg!r}")
    info = resolve_map(cfg["map"])
    policy_params: dict = dict(cfg.get("policy_params", {}))
    if "perturb" in cfg:
        policy_params.update({
            "perturb_seed": int(cfg["perturb"]["seed"]),
            "perturb_fraction": float(cfg["perturb"]["fraction"]),
        })
    dwa_params: dict = {}
    if cfg.get("dwa") == "spec":
        dwa_params = {"pipeline": "spec"}
    elif cfg.get("dwa") is not None:
        raise HomenavError(f"unknown DWA preset {cfg['dwa']!r} in episode job")
    base = Scenario()
    return dataclasses.replace(
        base,
        name=f"{configs.map_label(cfg['map'])}",
        map=info.spec,
        map_resolution_m=info.resolution_m,
        start_xy_m=info.start_xy_m,
        goal_xy_m=info.goal_xy_m,
        obstacles=map_obstacles(cfg["map"]),
        planner="adaptive-jps",
        planner_params={"alpha": configs.ALPHA, "window": configs.WINDOW},
        strategy=cfg["strategy"],
        strategy_params=dict(cfg["strategy_params"]),
        policy=cfg["policy"],
        policy_params=policy_params,
        dwa_params=dwa_params,
        seed=int(seed),
        config=cfg["config"],
        obstacle_motion=cfg.get("motion", "shuttle"),
    )


def episode_job(job: Job) -> dict:
    """One episode: its metrics, the policy's mean weights and the wall time."""
    from homenav.sim.episode import run_episode
    from homenav.sim.navigator import MODES

    t0 = time.perf_counter()
    res = run_episode(build_scenario(job.config, job.seed), job.seed)
    out: dict[str, bool | int | float | str] = {}
    for k, v in res.metrics.as_dict().items():
        if isinstance(v, (bool, np.bool_)):
            out[k] = bool(v)
        elif isinstance(v, (int, np.integer)):
            out[k] = int(v)
        elif isinstance(v, (float, np.floating)):
            out[k] = float(v)
        else:
            out[k] = str(v)
    # the weights the policy gave, averaged over the steps the DWA chose (the fuzzy-mean baseline)
    log = res.log
    dwa_steps = np.asarray(log.mode) == MODES.index("dwa")
    out["weight_steps"] = int(dwa_steps.sum())
    for k in ("alpha", "beta", "gamma"):
        v = np.asarray(getattr(log, k))[dwa_steps]
        out[f"{k}_mean"] = float(v.mean()) if len(v) else float("nan")
    out["wall_s"] = time.perf_counter() - t0
    return out


def execute(job: Job) -> dict:
    """Dispatch on ``job.kind`` (the function the reproduction runs on every job)."""
    if job.kind == "plan":
        return plan_job(job)
    if job.kind == "episode":
        return episode_job(job)
    if job.kind == "timing":
        return timing_job(job)
    raise HomenavError(f"unknown job kind '{job.kind}'")


#: result columns that measure wall-clock time (excluded when comparing runs for equality)
TIMING_COLUMNS = ("time_ms", "time_ms_a", "time_ms_b", "wall_s", "plan_time_s")
