"""The navigation benchmark: does the robot arrive, and if not, why? (``homenav evaluate``)

A *suite* is a list of episodes, one per (map, start/goal pair or seed, configuration, policy):

* **static pairs** on any map: seeded start/goal pairs connected on the planning grid
  (:mod:`homenav.experiments.pairs`), no moving obstacles;
* **crossing movers** (``movers=K``): the same pairs with ``K`` shuttling obstacles laid across
  each pair's global path (:func:`homenav.experiments.layouts.crossing_obstacle_paths`);
* the **paper scenario** (map ``paper``): the built-in home map's fixed query with the paper's two
  shuttling obstacles, one episode per seed;
* **generated layouts** (map ``layouts:N`` or ``layouts:A-B``): seeded home layouts
  (:func:`homenav.experiments.layouts.generate_home`), one pair each, its ends at least 40 % of
  the free area's diagonal apart (as the reproduction's layout queries,
  :func:`homenav.experiments.layouts.choose_queries`): the pair crosses the home, so movers laid
  across its path at one and two thirds of it cross it apart from each other and from its ends.

Every episode ends in one cause of :mod:`homenav.sim.diagnosis` (reached, stall, oscillation,
wall/mover collision, timeout while progressing, no path, refused). Per map group and
configuration the summary gives the arrival rate with a 95 % Wilson interval, the mean time and
speed of the arrivals, travelled length over global path length, the minimum clearance and the
count per cause.

Time limit: by default ``max(60 s, 4 x global path length / v_max)`` per episode (``auto``), so a
long pair on a large building map is not cut short by the paper's 60 s meant for an 8 m home;
a fixed limit can be given.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np

from homenav.errors import HomenavError, InvalidParameterError, shorten
from homenav.experiments.pairs import NavPair, sample_pairs
from homenav.maps.grid import GridMap

#: the episode columns of episodes.csv, in order
EPISODE_COLUMNS = (
    "group", "map", "pair", "seed", "config", "policy", "movers", "movers_placed", "cause", "outcome",
    "detail",
    "cause_t_s", "cause_x_m", "cause_y_m", "start_x_m", "start_y_m", "goal_x_m", "goal_y_m",
    "time_s", "time_limit_s", "travelled_m", "plan_length_m", "length_ratio", "speed_fraction",
    "clearance_min_m", "clearance_mean_m", "recovery_steps", "fallback_steps", "wall_s",
)
LAYOUT_SIZE = (40, 40)
LAYOUT_RESOLUTION_M = 0.2


@dataclass(frozen=True)
class MapEntry:
    """One map of a suite: ``spec`` loads it (a name, a path, or ``layout:SEED``); ``group`` pools rows;
    ``unknown``: what a ROS map's unknown cells become (``"occupied"`` or ``"free"``)."""

    spec: str
    label: str
    group: str
    unknown: str = "occupied"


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


# ------------------------------------------------------------------ maps
def expand_maps(specs: Iterable[str], data_dir: Path | None = None) -> list[MapEntry]:
    """The maps named by ``specs``: a map file or built-in name, ``ros`` (every shared ROS map),
    ``houseexpo`` (every shared HouseExpo plan), ``paper`` (the paper scenario), ``layouts:N`` or
    ``layouts:A-B`` (generated layouts with those seeds)."""
    from homenav.maps import BUILTIN_NAMES

    out: list[MapEntry] = []
    for spec in specs:
        spec = spec.strip()
        if not spec:
            raise InvalidParameterError("empty map name in --map")
        if spec in ("ros", "houseexpo"):
            out.extend(_shared_set(spec, data_dir))
        elif spec == "paper":
            out.append(MapEntry("home", "paper", "paper"))
        elif spec.startswith("layouts"):
            out.extend(_layouts(spec))
        elif spec in BUILTIN_NAMES:
            out.append(MapEntry(spec, spec, spec))
        else:
            p = Path(spec).expanduser()
            if not p.is_file():
                raise InvalidParameterError(
                    f"map '{spec}': no such file, and not one of the names home, paper, ros, houseexpo, "
                    "layouts:N, layouts:A-B")
            out.append(MapEntry(str(p.resolve()), _label(p), _label(p)))
    return out


def _label(p: Path) -> str:
    return p.parent.name if p.stem in ("map",) else p.stem


def _shared_set(name: str, data_dir: Path | None) -> list[MapEntry]:
    from homenav.maps.shared_data import shared_data_dir

    root = Path(data_dir) if data_dir is not None else shared_data_dir()
    if name == "ros":
        files = sorted((root / "ros").glob("*/*.yaml"))
        entries = [MapEntry(str(f), f.parent.name, f.parent.name) for f in files]
    else:
        files = sorted((root / "houseexpo" / "json").glob("*.json")) + sorted(
            (root / "houseexpo" / "png").glob("*.png"))
        entries = [MapEntry(str(f), f.stem[:8], "houseexpo") for f in files]
    if not entries:
        raise InvalidParameterError(f"no shared {name} maps under {root} (set HOMENAV_DATA)")
    return entries


_LAYOUTS = re.compile(r"^layouts:(\d+)(?:-(\d+))?$")
_LAYOUT = re.compile(r"^layout:(\d{1,18})$")


def _layout_seed(spec: str) -> int:
    """The seed of one generated layout's spec ``layout:SEED`` (as suites and pairs files name it)."""
    m = _LAYOUT.match(spec)
    if not m:
        raise InvalidParameterError(f"map {shorten(spec)}: expected layout:SEED, SEED an integer >= 0")
    return int(m.group(1))


def _layout_entry(seed: int) -> MapEntry:
    return MapEntry(f"layout:{seed}", f"layout-{seed}", "layouts")


def _layouts(spec: str) -> list[MapEntry]:
    m = _LAYOUTS.match(spec)
    if not m:
        raise InvalidParameterError(f"map '{spec}': expected layouts:N or layouts:A-B (seeds)")
    a, b = int(m.group(1)), m.group(2)
    seeds = range(a) if b is None else range(a, int(b) + 1)
    if len(seeds) == 0:
        raise InvalidParameterError(f"map '{spec}': an empty range of layout seeds")
    if len(seeds) > 100_000:
        raise InvalidParameterError(f"map '{spec}': at most 100000 layouts, got {len(seeds)}")
    return [_layout_entry(s) for s in seeds]


@functools.lru_cache(maxsize=32)
def load_entry_grid(spec: str, unknown: str = "occupied") -> GridMap:
    """The grid of a :class:`MapEntry` spec (cached per process); ``unknown`` as
    :func:`homenav.maps.load_map` takes it."""
    if spec.startswith("layout:"):
        from homenav.experiments.layouts import generate_home

        seed = _layout_seed(spec)
        return generate_home(seed, *LAYOUT_SIZE, LAYOUT_RESOLUTION_M, name=f"layout-{seed}")
    from homenav.maps import load_map

    return load_map(spec, unknown=unknown)


# ------------------------------------------------------------------ tasks
def build_tasks(entries: list[MapEntry], pairs_per_map: int, seed: int, configs: list[str],
                policies: list[str], movers: int, time_limit_s: float | None,
                pairs: list[NavPair] | None = None, inflation_m: float = 0.15,
                unknown: str = "occupied") -> list[Task]:
    """The episodes of a suite (``pairs`` given: exactly those, on the maps they name; ``unknown``
    applies to the maps of the pairs that ``entries`` do not name)."""
    out: list[Task] = []
    by_spec = {e.spec: e for e in entries}

    def add(entry, i, pair, s):
        for cfg in configs:
            for pol in policies:
                out.append(Task(entry, i, pair, s, cfg, pol, -1 if entry.group == "paper" else movers,
                                time_limit_s))

    if pairs is not None:
        for i, p in enumerate(pairs):
            entry = by_spec.get(p.map) or _entry_of_pair_spec(p.map, unknown)
            add(entry, i, p, seed + i if p.seed is None else p.seed)
        return out
    for entry in entries:
        if entry.group == "paper":
            for k in range(pairs_per_map):
                add(entry, k, None, seed + k)
            continue
        grid = load_entry_grid(entry.spec, entry.unknown)
        for i, p in enumerate(entry_pairs(entry, grid, pairs_per_map, seed, inflation_m)):
            add(entry, i, p, seed + i)
    return out


def _entry_of_pair_spec(spec: str, unknown: str) -> MapEntry:
    """The entry of a pairs file's map that ``--map`` did not name (a layout keeps its group)."""
    if spec.startswith("layout:"):
        return _layout_entry(_layout_seed(spec))
    return MapEntry(spec, _label(Path(spec)), _label(Path(spec)), unknown)


def entry_pairs(entry: MapEntry, grid: GridMap, n: int, seed: int, inflation_m: float) -> list[NavPair]:
    """The seeded pairs of one map of a suite (a generated layout: one pair across the home)."""
    if entry.group == "layouts":
        from homenav.experiments.pairs import connected_free_cells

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
    """The :class:`homenav.sim.Scenario` of a task (movers laid across its path if asked)."""
    from homenav.sim.presets import apply_config
    from homenav.sim.scenario import Scenario

    base = Scenario()
    if task.pair is None:  # the paper scenario: the built-in home query and obstacles
        s = dataclasses.replace(base, seed=task.seed, policy=task.policy)
    else:
        grid = load_entry_grid(task.entry.spec, task.entry.unknown)
        s = dataclasses.replace(base, name=task.entry.label, map=grid, start_xy_m=task.pair.start_xy_m,
                                goal_xy_m=task.pair.goal_xy_m, obstacles=(), seed=task.seed,
                                policy=task.policy)
    s = apply_config(s, task.config)
    if task.movers > 0:
        s = dataclasses.replace(s, obstacles=crossing_movers(s, task.movers))
    return s


#: half-length range of a crossing mover's lane (m): at least 1.5 m long. A mover shuttling on a
#: lane of length L crossed near its middle keeps the crossing clear for about 2 (L/2 - w) / v
#: seconds a period (w = 0.4 m, the reach of the two bodies plus a margin; v ~ 0.75 m/s), and a robot
#: needs about a second at speed to cross the 0.8 m strip: a shorter lane across a doorway is a
#: blockade that leaves no gap (docs/navigation.md), not a person crossing the path
CROSSING_HALF_LENGTH_M = (0.75, 1.6)


def crossing_movers(scenario, count: int) -> tuple:
    """``count`` shuttling obstacles across the global path of ``scenario`` (deterministic), each on a
    lane of :data:`CROSSING_HALF_LENGTH_M` laid across the path where the free space allows it
    (:func:`homenav.experiments.layouts.crossing_obstacle_paths` in its ``transversal`` mode only: at
    most 1 m of the path within a body's reach of the lane, never a lane along the path, which in a
    corridor is a blockade; fewer movers if nowhere allows)."""
    from homenav.experiments.layouts import crossing_obstacle_paths
    from homenav.maps.distance import segment_clearance_m
    from homenav.sim.navigator import NavigatorConfig
    from homenav.sim.obstacles import ObstacleSpec
    from homenav.sim.route import plan_path

    grid = scenario.load_grid()
    # across the route the robot will take (its configuration's safety margins, not the refinement:
    # the refined course stays within a metre of this route)
    margins = NavigatorConfig(**scenario.effective_navigator_params()).plan_margins_m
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


def run_task(task: Task, keep_result: bool = False, controller=None) -> dict:
    """Run one episode and diagnose it; a dict of :data:`EPISODE_COLUMNS` (plus ``result``).

    ``controller(episode) -> (v, omega) or None`` (e.g. :class:`homenav.gym.PolicyController`)
    drives the robot instead of the navigator; the row's ``policy`` is then its ``name``."""
    from homenav.sim.diagnosis import diagnose
    from homenav.sim.episode import run_episode

    t0 = time.perf_counter()
    row = {"group": task.entry.group, "map": task.entry.label, "pair": task.pair_index, "seed": task.seed,
           "config": task.config,
           "policy": task.policy if controller is None else str(getattr(controller, "name", "controller")),
           "movers": task.movers}
    try:
        s = scenario_of(task)
        s = s.validate()
        if task.time_limit_s is None:
            from homenav.sim.route import plan_path

            plan, _ = plan_path(s)
            limit = auto_time_limit_s(plan.length_m if plan.found else 0.0, s.robot.v_max_mps)
        else:
            limit = task.time_limit_s
        s = dataclasses.replace(s, time_limit_s=limit)
        res = run_episode(s, task.seed, controller=controller)
        row["movers_placed"] = len(s.obstacles)
    except HomenavError as exc:
        d = diagnose("refused", str(exc), np.zeros(0), np.zeros((0, 2)), np.zeros(0))
        sx, sy = task.pair.start_xy_m if task.pair else (math.nan, math.nan)
        gx, gy = task.pair.goal_xy_m if task.pair else (math.nan, math.nan)
        row.update(movers_placed=0, cause=d.cause, outcome="refused", detail=d.detail, cause_t_s=0.0,
                   cause_x_m=math.nan,
                   cause_y_m=math.nan, start_x_m=sx, start_y_m=sy, goal_x_m=gx, goal_y_m=gy,
                   time_s=0.0, time_limit_s=task.time_limit_s or math.nan, travelled_m=0.0,
                   plan_length_m=math.nan, length_ratio=math.nan, speed_fraction=math.nan,
                   clearance_min_m=math.nan, clearance_mean_m=math.nan, recovery_steps=0,
                   fallback_steps=0, wall_s=time.perf_counter() - t0)
        if keep_result:
            row["result"] = None
        return row
    m = res.metrics
    # Episode.result() always records the cost-to-go (None is only the field's default)
    gd = cast(np.ndarray, res.goal_distance_m)
    t = np.arange(len(res.trajectory_xy_m)) * s.robot.dt_s
    d = diagnose(m.outcome, m.reason, t, res.trajectory_xy_m, gd, collision_kind=m.collision_with or None)
    plan_len = m.plan_length_m if m.plan_found else math.nan
    reached = m.outcome == "reached"
    row.update(
        cause=d.cause, outcome=m.outcome, detail=d.detail or m.reason, cause_t_s=d.t_s, cause_x_m=d.x_m,
        cause_y_m=d.y_m, start_x_m=s.start_xy_m[0], start_y_m=s.start_xy_m[1], goal_x_m=s.goal_xy_m[0],
        goal_y_m=s.goal_xy_m[1], time_s=m.navigation_time_s, time_limit_s=limit, travelled_m=m.path_length_m,
        plan_length_m=plan_len,
        length_ratio=m.path_length_m / plan_len if reached and plan_len > 0 else math.nan,
        speed_fraction=(plan_len / m.navigation_time_s / s.robot.v_max_mps
                        if reached and m.navigation_time_s > 0 else math.nan),
        clearance_min_m=m.clearance_min_m, clearance_mean_m=m.clearance_mean_m,
        recovery_steps=m.recovery_steps, fallback_steps=m.fallback_steps, wall_s=time.perf_counter() - t0,
    )
    if keep_result:
        row["result"] = res
    return row


# ------------------------------------------------------------------ running
def run_tasks(tasks: list[Task], workers: int = 1, progress: Callable[[int], None] | None = None,
              on_failure: Callable[[Task, dict], None] | None = None, controller=None) -> list[dict]:
    """Run every task (in ``workers`` processes); rows in task order. ``on_failure(task, row)``
    gets each failed episode's row with its ``result`` (in this process). ``controller``: see
    :func:`run_task` (with ``workers > 1`` it must pickle)."""
    rows: list[dict | None] = [None] * len(tasks)
    if workers <= 1 or len(tasks) <= 1:
        for i, t in enumerate(tasks):
            rows[i] = _run_and_report(t, on_failure, controller)
            if progress:
                progress(1)
        return [r for r in rows if r is not None]
    import concurrent.futures as cf
    import multiprocessing as mp

    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futs = {pool.submit(run_task, t, False, controller): i for i, t in enumerate(tasks)}
        for f in cf.as_completed(futs):
            i = futs[f]
            row = f.result()
            if on_failure is not None and row["cause"] not in ("reached", "refused"):
                # rerun in this process for the figure: episodes are deterministic
                row = _run_and_report(tasks[i], on_failure, controller)
            rows[i] = row
            if progress:
                progress(1)
    return [r for r in rows if r is not None]


def _run_and_report(task: Task, on_failure, controller=None) -> dict:
    row = run_task(task, keep_result=on_failure is not None, controller=controller)
    res = row.pop("result", None)
    if on_failure is not None and res is not None and row["cause"] != "reached":
        on_failure(task, {**row, "result": res})
    return row


# ------------------------------------------------------------------ summary
def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion ``k / n`` (``(nan, nan)`` for ``n = 0``)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def summarise(rows: list[dict], long_pair_m: float = 3.0) -> list[dict]:
    """One summary row per (group, config, policy, movers)."""
    from homenav.sim.diagnosis import CAUSES

    keys: dict = {}
    for r in rows:
        keys.setdefault((r["group"], r["config"], r["policy"], r["movers"]), []).append(r)
    out = []
    for (group, cfg, pol, movers), rs in keys.items():
        n = len(rs)
        arrived = [r for r in rs if r["cause"] == "reached"]
        k = len(arrived)
        lo, hi = wilson_interval(k, n)
        long_ = [r["speed_fraction"] for r in arrived if r["plan_length_m"] > long_pair_m]
        row = {
            "group": group, "config": cfg, "policy": pol, "movers": movers, "episodes": n, "arrived": k,
            "arrival_rate": k / n if n else math.nan, "ci_low": lo, "ci_high": hi,
            "mean_time_s": _mean([r["time_s"] for r in arrived]),
            "length_ratio": _mean([r["length_ratio"] for r in arrived]),
            "speed_fraction_long": _mean(long_),
            "clearance_min_m": min((r["clearance_min_m"] for r in rs if math.isfinite(r["clearance_min_m"])),
                                   default=math.nan),
            "movers_placed_mean": _mean([float(r.get("movers_placed", 0)) for r in rs]),
        }
        for c in CAUSES[1:]:
            row[c] = sum(1 for r in rs if r["cause"] == c)
        out.append(row)
    return out


def _mean(v) -> float:
    v = [x for x in v if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else math.nan


def format_summary(summary: list[dict]) -> str:
    """The summary as a Markdown table."""
    from homenav.sim.diagnosis import CAUSES

    cols = ["group", "config", "policy", "movers", "placed", "arrived", "rate [95% CI]", "time_s",
            "len_ratio", "speed>3m", "min_clear_m", *CAUSES[1:]]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for s in summary:
        vals = [s["group"], s["config"], s["policy"], "paper" if s["movers"] < 0 else str(s["movers"]),
                _f(s["movers_placed_mean"], 2), f"{s['arrived']}/{s['episodes']}",
                f"{s['arrival_rate']:.3f} [{s['ci_low']:.3f}, {s['ci_high']:.3f}]",
                _f(s["mean_time_s"], 1), _f(s["length_ratio"], 2), _f(s["speed_fraction_long"], 2),
                _f(s["clearance_min_m"], 3), *(str(s[c]) for c in CAUSES[1:])]
        lines.append("| " + " | ".join(vals) + " |")
    return "\n".join(lines)


def _f(v: float, nd: int) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.{nd}f}"
