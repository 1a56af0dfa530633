"""The job functions the runner ships to workers: one planner query, one simulated episode.

Each depends only on its job (map id, configuration, seed), so results are identical wherever
they run. Maps are resolved once per process (:func:`resolve_map`): the built-in home map as
shipped; a generated layout (``layout:SEED:RxC``) regenerated from its seed; a file (``file:PATH``)
loaded and, if finer than 0.2 m, coarsened to 0.2 m (a coarse cell is blocked if any fine cell is,
so paths stay free at the fine scale; the robot is 0.3 m wide, so finer grids only cost time).
Non-built-in maps are written once per process to a temporary Moving AI file so a
:class:`homenav.sim.scenario.Scenario` can name them.

Planner timing: every planner is run once on the query before the timed call (numba compiles on
first use per process); ``time_ms`` is the median of the planner's own ``time_s`` over
:data:`TIMED_CALLS` identical calls (node counts are the same in every call).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from homenav.errors import HomenavError
from homenav.experiments import configs
from homenav.experiments.layouts import choose_queries, coarsen, crossing_obstacle_paths, generate_home
from homenav.experiments.runner import Job
from homenav.maps.grid import GridMap

WORK_RESOLUTION_M = 0.2
#: clearance of the generated start/goal cells: robot radius 0.15 m plus a margin
QUERY_CLEARANCE_M = 0.3
#: searches per timing repeat (the recorded time is their median)
TIMED_CALLS = 5


@dataclass(frozen=True)
class MapInfo:
    map_id: str
    grid: GridMap
    spec: str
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
        s = tuple(int(v) for v in g.world_to_cell(b.start_xy_m))
        t = tuple(int(v) for v in g.world_to_cell(b.goal_xy_m))
        return MapInfo(map_id, g, "home", None, s, t, tuple(b.start_xy_m), tuple(b.goal_xy_m))
    grid = _load_other(map_id)
    spec = _materialise(map_id, grid)
    # the fixed query is navigated (T10, T11): both ends free on the planning grid, reachable there
    ((s, t),) = choose_queries(grid, 1, seed=configs.PAIRS_SEED + 1, clearance_m=QUERY_CLEARANCE_M,
                               inflation_m=robot_radius_m())
    sxy = tuple(float(v) for v in grid.cell_to_world(s))
    gxy = tuple(float(v) for v in grid.cell_to_world(t))
    return MapInfo(map_id, grid, spec, grid.resolution_m, s, t, sxy, gxy)


def _load_other(map_id: str) -> GridMap:
    if map_id.startswith("layout:"):
        _, seed, size = map_id.split(":")
        r, c = (int(v) for v in size.split("x"))
        g = generate_home(int(seed), r, c, WORK_RESOLUTION_M)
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
    from homenav.experiments.layouts import largest_free_component

    # only the largest free region is used: unreachable pockets are walled off
    occ = g.occupied | ~largest_free_component(g.occupied)
    return GridMap(occ, g.resolution_m, (0.0, 0.0), configs.map_label(map_id))


def _materialise(map_id: str, grid: GridMap) -> str:
    from homenav.maps import read_map, write_map

    digest = hashlib.sha256(map_id.encode() + grid.occupied.tobytes()).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / "homenav-maps" / f"{configs.map_label(map_id)}-{digest}.map"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        write_map(path, grid)
    back = read_map(path, grid.resolution_m)
    if not np.array_equal(back.occupied, grid.occupied):  # pragma: no cover - writer/reader mismatch
        raise HomenavError(f"map file {path} does not round-trip")
    return str(path)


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


def plan_job(job: Job) -> dict:
    cfg = job.config
    info = resolve_map(cfg["map"])
    if cfg["query"] == "fixed":
        s, t = info.fixed_start, info.fixed_goal
    else:
        s, t = query_pairs(cfg["map"], int(cfg["n_pairs"]))[job.seed]
    planner = _planner(cfg["planner"], tuple(sorted(cfg["params"].items())))
    planner.plan(info.grid, s, t)  # warm-up: numba compilation and caches are not search time
    # one timing repeat = the median of TIMED_CALLS identical searches: single microsecond-scale
    # calls on a shared machine are dominated by scheduler noise
    runs = [planner.plan(info.grid, s, t) for _ in range(TIMED_CALLS)]
    r = runs[0]
    time_s = float(np.median([x.time_s for x in runs]))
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
        "time_ms": time_s * 1e3,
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
    from homenav.sim.episode import planning_grid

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
    """The :class:`homenav.sim.scenario.Scenario` of an episode job configuration."""
    from homenav.sim.scenario import Scenario

    info = resolve_map(cfg["map"])
    policy_params: dict = {}
    if "perturb" in cfg:
        policy_params = {
            "perturb_seed": int(cfg["perturb"]["seed"]),
            "perturb_fraction": float(cfg["perturb"]["fraction"]),
        }
    dwa_params: dict = {}
    if cfg.get("dwa") == "spec":
        from homenav.local.dwa import DWAConfig

        # every field of the literal reading, so nothing falls back to the (different) defaults
        dwa_params = {f.name: getattr(DWAConfig.spec(), f.name) for f in dataclasses.fields(DWAConfig)}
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
    )


def episode_job(job: Job) -> dict:
    from homenav.sim.episode import run_episode

    t0 = time.perf_counter()
    res = run_episode(build_scenario(job.config, job.seed), job.seed)
    out = {}
    for k, v in res.metrics.as_dict().items():
        if isinstance(v, (bool, np.bool_)):
            out[k] = bool(v)
        elif isinstance(v, (int, np.integer)):
            out[k] = int(v)
        elif isinstance(v, (float, np.floating)):
            out[k] = float(v)
        else:
            out[k] = str(v)
    out["wall_s"] = time.perf_counter() - t0
    return out


def execute(job: Job) -> dict:
    """Dispatch on ``job.kind`` (the function the reproduction runs on every job)."""
    if job.kind == "plan":
        return plan_job(job)
    if job.kind == "episode":
        return episode_job(job)
    raise HomenavError(f"unknown job kind '{job.kind}'")


#: result columns that measure wall-clock time (excluded when comparing runs for equality)
TIMING_COLUMNS = ("time_ms", "wall_s", "plan_time_s")
