"""DWA study: which documented DWA readings make static navigation work (docs/dwa_study.md).

Criterion (functional, never the paper's tables): success rate, then mean time, of STATIC episodes
(no moving obstacles) over a TRAINING set of random free, reachable start/goal queries on the
built-in home map and on generated layouts (:func:`homenav.tasks.layouts.generate_home`),
seeds 1000-1999. The chosen configuration is then reported on a disjoint TEST set (seeds 2000+),
on the two ROS maps (turtlebot3_world, aws_small_house) as a sanity check, and -- for information
only -- on the same test queries with the scenario's moving obstacles (two obstacles laid across
each global path by :func:`homenav.tasks.layouts.crossing_obstacle_paths`).

Moving obstacles (``--dynamic``, docs/dwa_study.md "Moving obstacles"): success WITH the moving
obstacles on a TRAINING set -- the paper's scenario on the home map (seeds 1000-1049) and the training
queries with two crossing obstacles (query k: seed 1000 + k) -- then on the TEST set (seeds 2000+);
``--static`` re-runs the static sets beside it.

Run: ``.venv/bin/python benchmarks/dwa_study.py [--quick] [--configs NAME,...] [--test] [--moving]``;
``... --dynamic [--static] [--test] --configs default,maxclear``. Every configuration runs on
the paper's method (``config="paper"``) with its DWA replaced: the readings studied are the DWA's.
One process, sequential (the machine is shared).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import hashlib
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from homenav.maps import load_builtin, write_map
from homenav.maps.grid import GridMap
from homenav.sim import Scenario, run_episode
from homenav.tasks.layouts import choose_queries, generate_home, largest_free_component

QUERY_CLEARANCE_M = 0.3
POLICIES = ("fixed", "fuzzy", "pso")
STRATEGIES = ("look-ahead", "all-jump-points")

def _spec(generator=None, selectors=None, cap_m=None, reach=False, **config) -> dict:
    """SPEC's literal DWA (the ``spec`` pipeline) with the study's readings: the generator's arrival
    radius, the selectors, the clearance cap, the velocity's saturation, DWAConfig fields."""
    d: dict = {"pipeline": "spec", **config}
    if generator:
        d["generator"] = generator
    if selectors:
        d["selectors"] = selectors
    critics = {}
    if cap_m is not None:
        critics["clearance"] = {"cap_m": cap_m}
    if reach:
        critics["velocity"] = {"saturation": "reachable"}
    if critics:
        d["critics"] = critics
    return d


_ARRIVAL = {"arrival_radius_m": 0.3}
_RECOVER = ["best", "stall-recovery", "stop"]
#: Configurations tried: name -> (dwa_params, strategy_params). "spec" is SPEC section 4 literally;
#: "default" is the ``paper`` pipeline, the readings the study chose. (Three levers the study tried and
#: found no gain in -- a DWA without the (0, 0) sample, a larger clearance cap for moving discs, their
#: prediction held after a shorter time or swept both ways -- were deleted with their candidates.)
CONFIGS: dict[str, tuple[dict, dict]] = {
    "spec": (_spec(), {}),
    "spec+arrival": (_spec(_ARRIVAL), {}),
    "arrival+recover": (_spec(_ARRIVAL, _RECOVER), {}),
    "arrival+reach": (_spec(_ARRIVAL, reach=True), {}),
    "arrival+reach+recover": (_spec(_ARRIVAL, _RECOVER, reach=True), {}),
    "arrival+reach+recover+cap0.15": (_spec(_ARRIVAL, _RECOVER, 0.15, True), {}),
    "arrival+reach+recover+cap0.1": (_spec(_ARRIVAL, _RECOVER, 0.1, True), {}),
    "arrival+reach+recover+cap0.2": (_spec(_ARRIVAL, _RECOVER, 0.2, True), {}),
    "arrival+reach+recover+cap0.3": (_spec(_ARRIVAL, _RECOVER, 0.3, True), {}),
    "arrival+reach+recover+cap0.15+minmax": (
        _spec(_ARRIVAL, _RECOVER, 0.15, True, normalisation="minmax"), {}),
    "arrival+reach+recover+cap0.15+h3": (_spec(_ARRIVAL, _RECOVER, 0.15, True, horizon_s=3.0), {}),
    "default": ({"pipeline": "paper"}, {}),
    # The defaults before the escape fallback (the rows labelled 'default' in the static study and
    # the first moving-obstacle tables of docs/dwa_study.md).
    "static-default": ({"pipeline": "paper", "selectors": _RECOVER}, {}),
    # Moving-obstacle fallbacks, each on top of the static defaults (docs/dwa_study.md, "Moving obstacles").
    "escape": ({"pipeline": "paper", "selectors": ["best", "stall-recovery", "escape", "stop"]}, {}),
    "maxclear": ({"pipeline": "paper", "selectors": ["best", "stall-recovery", "max-clearance", "stop"]}, {}),
}


def _materialise(grid: GridMap, label: str) -> str:
    digest = hashlib.sha256(grid.occupied.tobytes()).hexdigest()[:12]
    path = Path(tempfile.gettempdir()) / "homenav-dwa-study" / f"{label}-{digest}.map"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        write_map(path, grid)
    return str(path)


@functools.cache
def _layout(seed: int) -> tuple[str, GridMap]:
    g = generate_home(seed)
    occ = g.occupied | ~largest_free_component(g.occupied)
    g = GridMap(occ, g.resolution_m, (0.0, 0.0), f"layout-{seed}")
    return _materialise(g, f"layout-{seed}"), g


def _query_grid(g: GridMap, inflation_m: float = 0.15) -> GridMap:
    """``g`` with everything outside the largest free region *of the planning grid* (inflated by the
    robot radius, as the episode plans) marked occupied: queries must be reachable as planned."""
    reach = largest_free_component(g.inflated(inflation_m).occupied)
    return GridMap(g.occupied | ~reach, g.resolution_m, g.origin_xy_m, g.name)


def queries(first_seed: int, n_home: int, n_layouts: int) -> list[tuple[str, float | None, tuple, tuple]]:
    """``(map spec, map resolution, start xy, goal xy)``: home queries then one query per layout."""
    out = []
    home = load_builtin("home").grid
    for k in range(n_home):
        ((s, t),) = choose_queries(_query_grid(home), 1, seed=first_seed + k, clearance_m=QUERY_CLEARANCE_M)
        out.append(("home", None, _xy(home, s), _xy(home, t)))
    for k in range(n_layouts):
        spec, g = _layout(first_seed + k)
        ((s, t),) = choose_queries(_query_grid(g), 1, seed=first_seed + k, clearance_m=QUERY_CLEARANCE_M)
        out.append((spec, g.resolution_m, _xy(g, s), _xy(g, t)))
    return out


def ros_queries(data: Path) -> list[tuple[str, float | None, tuple, tuple]]:
    """The ROS maps with the start/goal pairs of tests/test_cli_navigate.py."""
    return [
        (str(data / "ros/turtlebot3_world/map.yaml"), None, (-2.0, -0.5), (1.8, 0.5)),
        (str(data / "ros/aws_small_house/map.yaml"), None, (-3.0, 1.0), (2.0, 2.5)),
    ]


def _xy(g: GridMap, cell) -> tuple[float, float]:
    x, y = g.cell_to_world(np.array(cell))
    return float(x), float(y)


def _moving(spec, res, start, goal):
    from homenav.tasks.layouts import crossing_obstacle_paths

    s = Scenario(map=spec, map_resolution_m=res, start_xy_m=start, goal_xy_m=goal, obstacles=())
    r = run_episode(dataclasses.replace(s, time_limit_s=0.1))
    from homenav.sim.obstacles import ObstacleSpec

    segs = crossing_obstacle_paths(s.load_grid(), r.path_xy_m, 2)
    out = []
    for a, b in segs:
        o = ObstacleSpec(tuple(a), tuple(b))
        try:  # an obstacle that would start on the robot is left out
            dataclasses.replace(s, obstacles=(*out, o)).validate()
        except Exception:
            continue
        out.append(o)
    return tuple(out)


@functools.cache
def _moving_cached(spec, res, start, goal):
    return _moving(spec, res, start, goal)


def run_set(qs, config: str, policy: str, strategy: str, moving: bool = False,
            first_seed: int = 0) -> dict:
    """Run every query once. Static: seed 0 (nothing random but PSO). ``moving``: two crossing
    obstacles per query, query k with seed ``first_seed + k`` (the obstacles' speeds)."""
    dwa, strat = CONFIGS[config]
    ok, times, coll, tout, recov, n = 0, [], 0, 0, 0, 0
    for k, (spec, res, start, goal) in enumerate(qs):
        obstacles = _moving_cached(spec, res, start, goal) if moving else ()
        s = Scenario(name="study", map=spec, map_resolution_m=res, start_xy_m=start, goal_xy_m=goal,
                     obstacles=obstacles, policy=policy, strategy=strategy, strategy_params=dict(strat),
                     dwa_params=dict(dwa), config="paper")
        m = run_episode(s, seed=first_seed + k if moving else 0).metrics
        n += 1
        ok += m.success
        coll += m.outcome == "collision"
        tout += m.outcome == "timeout"
        recov += getattr(m, "recovery_steps", 0)
        if m.success:
            times.append(m.navigation_time_s)
    return {"n": n, "ok": ok, "time": statistics.mean(times) if times else float("nan"), "coll": coll,
            "timeout": tout, "recov": recov}


def run_paper(seeds, config: str, policy: str, strategy: str) -> dict:
    """The paper's scenario on the home map (its two moving obstacles) once per seed."""
    dwa, strat = CONFIGS[config]
    ok, times, coll, tout = 0, [], 0, 0
    for seed in seeds:
        s = Scenario(policy=policy, strategy=strategy, strategy_params=dict(strat),
                     dwa_params=dict(dwa), config="paper")
        m = run_episode(s, seed=seed).metrics
        ok += m.success
        coll += m.outcome == "collision"
        tout += m.outcome == "timeout"
        if m.success:
            times.append(m.navigation_time_s)
    return {"n": len(seeds), "ok": ok, "time": statistics.mean(times) if times else float("nan"),
            "coll": coll, "timeout": tout}


def moving_study(a, train, test) -> int:
    """``--dynamic``: success WITH moving obstacles. Train: the paper scenario, seeds 1000-1049 (1000-1009
    with --quick), plus the training queries with two crossing obstacles; test: the same from 2000+.
    Static success of the training (and test) queries is re-run beside it."""
    n_paper = 10 if a.quick else 50
    cols = ["config", "policy", "strategy", "paper train ok", "coll", "tout", "t_s",
            "query train ok", "coll", "tout", "t_s", "static train ok"]
    if test:
        cols += ["paper test ok", "coll", "tout", "t_s", "query test ok", "coll", "tout", "t_s",
                 "static test ok"]
    cols += ["wall_s"]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))

    def cells(r):
        return [f"{r['ok']}/{r['n']}", str(r["coll"]), str(r["timeout"]), f"{r['time']:.1f}"]

    for config in a.configs.split(","):
        for policy in a.policies.split(","):
            for strategy in a.strategies.split(","):
                t0 = time.perf_counter()
                row = [config, policy, strategy]
                row += cells(run_paper(range(1000, 1000 + n_paper), config, policy, strategy))
                row += cells(run_set(train, config, policy, strategy, moving=True, first_seed=1000))
                st = run_set(train, config, policy, strategy) if a.static else None
                row += [f"{st['ok']}/{st['n']}" if st else "-"]
                if test:
                    row += cells(run_paper(range(2000, 2000 + n_paper), config, policy, strategy))
                    row += cells(run_set(test, config, policy, strategy, moving=True, first_seed=2000))
                    st = run_set(test, config, policy, strategy) if a.static else None
                    row += [f"{st['ok']}/{st['n']}" if st else "-"]
                row += [f"{time.perf_counter() - t0:.0f}"]
                print("| " + " | ".join(row) + " |", flush=True)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="4 home + 4 layout queries per set (else 10 + 20)")
    ap.add_argument("--configs", default=",".join(CONFIGS))
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--strategies", default=",".join(STRATEGIES))
    ap.add_argument("--test", action="store_true", help="also the TEST set (seeds 2000+) and the ROS maps")
    ap.add_argument("--moving", action="store_true", help="also the TEST set with moving obstacles")
    ap.add_argument("--data", default="/work/shared/data", help="the shared data folder (ROS maps)")
    ap.add_argument("--dynamic", action="store_true",
                    help="the moving-obstacle study: success WITH moving obstacles (train; --test adds test)")
    ap.add_argument("--static", action="store_true", help="with --dynamic: also re-run the static sets")
    a = ap.parse_args(argv)
    nh, nl = (4, 4) if a.quick else (10, 20)
    train = queries(1000, nh, nl)
    test = queries(2000, nh, nl) if (a.test or a.moving) else []
    if a.dynamic:
        run_episode(dataclasses.replace(Scenario(), time_limit_s=0.5))  # compile first
        return moving_study(a, train, test)
    ros = ros_queries(Path(a.data)) if a.test and Path(a.data).is_dir() else []
    run_episode(dataclasses.replace(Scenario(), time_limit_s=0.5))  # compile first
    cols = ["config", "policy", "strategy", "train ok", "train t_s", "coll"]
    if test:
        cols += ["test ok", "test t_s", "coll"]
    if ros:
        cols += ["ROS ok"]
    if a.moving:
        cols += ["moving ok", "coll"]
    cols += ["recov", "wall_s"]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for config in a.configs.split(","):
        for policy in a.policies.split(","):
            for strategy in a.strategies.split(","):
                t0 = time.perf_counter()
                tr = run_set(train, config, policy, strategy)
                row = [config, policy, strategy, f"{tr['ok']}/{tr['n']}", f"{tr['time']:.1f}",
                       str(tr["coll"])]
                rec = tr["recov"]
                if test:
                    te = run_set(test, config, policy, strategy)
                    row += [f"{te['ok']}/{te['n']}", f"{te['time']:.1f}", str(te["coll"])]
                    rec += te["recov"]
                if ros:
                    ro = run_set(ros, config, policy, strategy)
                    row += [f"{ro['ok']}/{ro['n']}"]
                if a.moving:
                    mo = run_set(test, config, policy, strategy, moving=True)
                    row += [f"{mo['ok']}/{mo['n']}", str(mo["coll"])]
                row += [str(rec), f"{time.perf_counter() - t0:.0f}"]
                print("| " + " | ".join(row) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
