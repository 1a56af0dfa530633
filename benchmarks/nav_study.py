"""The navigation study: which levers make the robot arrive? (docs/navigation.md holds its tables)

Runs candidate navigation configurations through the navigation benchmark
(:mod:`homenav.experiments.evaluate`) on a TRAIN or a TEST set and prints one summary table per set.
Candidates are named overrides of the ``paper`` configuration (its DWA pipeline's pieces, navigator
and strategy fields), listed in CANDIDATES below; a candidate is registered as a configuration for
the run only. ``K`` is the ``default`` configuration (a test checks that it builds the same DWA).

Sets (maps and seeds disjoint between train and test):

* ``train``: every other shared HouseExpo render (sorted by id, even positions), the first two
  HouseExpo JSON plans, the TurtleBot3 and AWS small-house ROS maps; pairs seed 1000; generated
  layouts 1000-1049 with two crossing movers; the paper scenario with seeds 1000-1049; the
  narrow-passage family (``--parts pinch``, benchmarks/pinch_family.py) seeds 2000-2039.
* ``test``: the other HouseExpo renders and plans, the Nav2 depot and Willow Garage maps, seed 0;
  layouts 0-99; paper seeds 0-99; narrow passages 3000-3039. (The final report of the benchmark
  runs every shared map at seed 0: ``homenav evaluate --map ros --map houseexpo ...``, see
  benchmarks/README.md.)

Usage::

    .venv/bin/python benchmarks/nav_study.py --set train --candidates paper,A,B --parts static --workers 2
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from homenav.experiments import evaluate as ev
from homenav.local.pipelines import PIPELINES
from homenav.maps.shared_data import shared_data_dir
from homenav.sim import presets
from homenav.tasks.maps import MapEntry, load_grid
from homenav.tasks.pairs import sample_pairs
from homenav.tasks.task import Task, entry_pairs

DEG = math.pi / 180

#: the paper configuration's DWA critics (homenav.local.pipelines), before any lever
_PAPER_CRITICS = [c.as_data() for c in PIPELINES["paper"].critics]
#: the path, costmap and oscillation critics of the first round
_PATH = [{"name": "progress", "scale": 1.0}, {"name": "path-distance", "scale": 0.2},
         {"name": "costmap", "scale": 0.3}, {"name": "oscillation", "scale": 0.05}]


def _critics(*extra: dict, braking: str = "min-clearance", vetoes: tuple = (), lanes: bool = False,
             route_cap: bool = False) -> list[dict]:
    """The paper's critics with ``braking``'s rule, the constraints ``vetoes`` (and the mover lanes'),
    the clearance term capped at the route's room if ``route_cap``, then ``extra``."""
    out = [dict(c) for c in _PAPER_CRITICS]
    for c in out:
        if c["name"] == "braking":
            c["rule"] = braking
        if c["name"] == "clearance" and route_cap:
            c["route_cap"] = True
    lane = [{"name": "mover-lanes", "hold_s": 1.0, "commit_s": 2.0, "margin_m": 0.05}] if lanes else []
    return out[:1] + [{"name": v} for v in vetoes] + out[1:2] + lane + out[2:] + list(extra)


_NAV = {"guide": True, "rotate_threshold_rad": 60 * DEG, "recovery": True}
_LOS = {"look-ahead": {"los_margin_m": 0.1}}
#: candidate -> {"dwa": {...}, "navigator": {...}, "strategy": {...}} (overrides of the paper configuration)
CANDIDATES: dict[str, dict] = {
    "paper": {},
    "A": {"dwa": {"critics": _critics(*_PATH)}, "navigator": _NAV},
    # A + the look-ahead's line of sight keeps the robot's body (radius minus half a 0.1 m cell) off walls
    "B": {"dwa": {"critics": _critics(*_PATH)}, "navigator": _NAV, "strategy": _LOS},
    # B + global paths planned with safety margins where the map allows
    "C": {"dwa": {"critics": _critics(*_PATH)}, "navigator": {**_NAV, "plan_margins_m": (0.15, 0.1, 0.05)},
          "strategy": _LOS},
    # C + Fox's braking rule (free distance along the rollout, not its minimum clearance)
    "D": {"dwa": {"critics": _critics(*_PATH, braking="along-rollout")},
          "navigator": {**_NAV, "plan_margins_m": (0.15, 0.1, 0.05)}, "strategy": _LOS},
    # D with the route's least-cost course over the costmap (a 1 m tube) instead of safety margins
    "E": {"dwa": {"critics": _critics(*_PATH, braking="along-rollout")},
          "navigator": {**_NAV, "refine_tube_m": 1.0}, "strategy": _LOS},
    # E + movers predicted on their learned lanes, a 1 s hold check, a 0.5 m margin critic for movers
    "F": {"dwa": {"critics": _critics(*_PATH, {"name": "movers", "scale": 0.5}, braking="along-rollout",
                                      lanes=True),
                  "generator": {"name": "ramp", "arrival_radius_m": 0.3}},
          "navigator": {**_NAV, "refine_tube_m": 1.0, "prediction": "lane"}, "strategy": _LOS},
}


def _plus(base: str, **parts: dict) -> dict:
    """Candidate ``base`` with ``parts`` ({"dwa": {...}, "navigator": {...}}) added to its fields."""
    out = {k: dict(v) for k, v in CANDIDATES[base].items()}
    for k, fields in parts.items():
        out[k] = {**out.get(k, {}), **fields}
    return out


_F_CRITICS = dict(braking="along-rollout", lanes=True)
_MOVERS = {"name": "movers", "scale": 0.5}
_STOP_AT_GOAL = {"name": "ramp", "arrival_radius_m": 0.3, "stop_at_goal": True}
#: the second round (docs/navigation.md): F plus one lever each, and both
# G: routes planned off the inscribed cells first (a 1 cm margin: cells whose centre lies exactly one
#    radius from a wall, where a body touches it, are used only if no route avoids them)
CANDIDATES["G"] = _plus("F", navigator={"plan_margins_m": (0.01,)})
# I: rollouts that reach the goal judged as if the robot stopped there (the generator's stop_at_goal)
CANDIDATES["I"] = _plus("F", dwa={"generator": _STOP_AT_GOAL})
# H = G + I (the second round's default)
CANDIDATES["H"] = _plus("G", dwa={"generator": _STOP_AT_GOAL})
#: the third round: H plus one lever each
# J: rollouts admitted only if the robot could still brake to a stop clear of walls after the horizon
CANDIDATES["J"] = _plus("H", dwa={"critics": _critics(*_PATH, _MOVERS, vetoes=("terminal-brake",),
                                                      **_F_CRITICS)})
# K: J with the clearance term saturated at what the route itself keeps within the horizon's reach
CANDIDATES["K"] = _plus("J", dwa={"critics": _critics(*_PATH, _MOVERS, vetoes=("terminal-brake",),
                                                      route_cap=True, **_F_CRITICS)})  # = default
# a later round: a longer drive-on after the horizon (2 -> 3 s), for routes that cross two lanes
# whose strips touch (no place to wait between them)
CANDIDATES["M"] = _plus("K", dwa={"critics": [
    {**c, "commit_s": 3.0} if c["name"] == "mover-lanes" else c for c in CANDIDATES["K"]["dwa"]["critics"]]})


def static_maps(which: str) -> list[MapEntry]:
    root = shared_data_dir()
    pngs = sorted((root / "houseexpo" / "png").glob("*.png"))
    jsons = sorted((root / "houseexpo" / "json").glob("*.json"))
    ros = {p.parent.name: p for p in sorted((root / "ros").glob("*/*.yaml"))}
    if which == "train":
        hx = pngs[0::2] + jsons[:2]
        rs = [ros["turtlebot3_world"], ros["aws_small_house"]]
    else:
        hx = pngs[1::2] + jsons[2:]
        rs = [ros["nav2_depot"], ros["willow_garage"]]
    return ([MapEntry(str(p), p.stem[:8], "houseexpo") for p in hx]
            + [MapEntry(str(p), p.parent.name, p.parent.name) for p in rs])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--set", choices=("train", "test"), default="train")
    ap.add_argument("--candidates", default="paper,A")
    ap.add_argument("--policies", default="fuzzy")
    ap.add_argument("--parts", default="static,paper,layouts")
    ap.add_argument("--pairs", type=int, default=3, help="pairs per HouseExpo map (ROS maps: 4x)")
    ap.add_argument("--paper-seeds", type=int, default=50)
    ap.add_argument("--layouts", type=int, default=50)
    ap.add_argument("--pinch-maps", type=int, default=40, help="maps of the narrow-passage family")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None, help="folder for episodes CSVs")
    ap.add_argument("--seed", type=int, default=None,
                    help="pairs and paper seed (default: 1000 for train, 0 for test); more training "
                         "pairs: 1001, 1002, ... (keep test seeds below 1000)")
    args = ap.parse_args(argv)
    seed = (1000 if args.set == "train" else 0) if args.seed is None else args.seed
    if args.set == "train" and seed < 1000:
        raise SystemExit("training seeds are 1000 and above (below 1000: test and fresh seeds)")
    cands = args.candidates.split(",")
    for c in cands:
        if c not in CANDIDATES:
            raise SystemExit(f"unknown candidate {c!r}; known: {', '.join(CANDIDATES)}")
        presets.PRESETS[f"study-{c}"] = {k: dict(CANDIDATES[c].get(k, {}))
                                         for k in ("dwa", "navigator", "strategy")}
    configs = [f"study-{c}" for c in cands]
    policies = args.policies.split(",")
    tasks: list[Task] = []
    parts = args.parts.split(",")
    if "static" in parts:
        maps = static_maps(args.set)
        for e in maps:
            n = args.pairs * (4 if e.group != "houseexpo" else 1)
            grid = load_grid(e.spec)
            for i, p in enumerate(sample_pairs(grid, n, seed, 0.15, map_spec=e.spec)):
                for cfg in configs:
                    for pol in policies:
                        tasks.append(Task(e, i, p, seed + i, cfg, pol, 0, None))
    if "pinch" in parts:
        # the narrow-passage family (benchmarks/pinch_family.py): train seeds 2000-2039, test 3000-3039
        import tempfile

        from pinch_family import crossing_pairs, make_family

        first = 2000 if args.set == "train" else 3000
        folder = Path(args.out or tempfile.mkdtemp(prefix="homenav-pinch-")) / f"pinch-{args.set}"
        for spec, meta in make_family(folder, first, first + args.pinch_maps).items():
            e = MapEntry(spec, Path(spec).stem, "pinch")
            grid = load_grid(spec)
            pairs = crossing_pairs(sample_pairs(grid, 60, meta["seed"], 0.15, map_spec=spec), meta, 2)
            for i, p in enumerate(pairs):
                for cfg in configs:
                    for pol in policies:
                        tasks.append(Task(e, i, p, meta["seed"] + i, cfg, pol, 0, None))
    if "paper" in parts:
        e = MapEntry("home", "paper", "paper")
        for k in range(args.paper_seeds):
            for cfg in configs:
                for pol in policies:
                    tasks.append(Task(e, k, None, seed + k, cfg, pol, -1, None))
    if "layouts" in parts:
        lo = 1000 if args.set == "train" else 0
        for s_ in range(lo, lo + args.layouts):
            e = MapEntry(f"layout:{s_}", f"layout-{s_}", "layouts")
            grid = load_grid(e.spec)
            (p,) = entry_pairs(e, grid, 1, seed, 0.15)
            for cfg in configs:
                for pol in policies:
                    tasks.append(Task(e, 0, p, seed, cfg, pol, 2, None))
    t0 = time.time()
    done = [0]

    def tick(n):
        done[0] += n
        if done[0] % 50 == 0 or done[0] == len(tasks):
            print(f"  {done[0]}/{len(tasks)} episodes, {time.time() - t0:.0f} s", file=sys.stderr, flush=True)

    rows = ev.run_tasks(tasks, args.workers, progress=tick)
    for r in rows:
        r["group"] = "houseexpo" if r["group"] == "houseexpo" else r["group"]
    print(f"\n### {args.set} set ({len(rows)} episodes, {time.time() - t0:.0f} s)\n")
    print(ev.format_summary(ev.summarise(rows)))
    fails = [r for r in rows if r["cause"] != "reached"]
    if fails:
        print("\nfailures:")
        for r in fails[:60]:
            print(f"  {r['config']:>14} {r['policy']:>6} {r['map']:>18} pair {r['pair']:>2} {r['cause']:>16} "
                  f"t={r['cause_t_s']:.1f} ({r['cause_x_m']:.2f}, {r['cause_y_m']:.2f}) {r['detail'][:70]}")
    if args.out:
        from homenav.cli.evaluate import _csv

        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{args.set}-episodes.csv").write_text(_csv(rows, ev.EPISODE_COLUMNS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
