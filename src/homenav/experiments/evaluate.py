"""The navigation benchmark: does the robot arrive, and if not, why? (``homenav evaluate``)

A *suite* is a list of episodes, one per (map, start/goal pair or seed, configuration, policy) --
tasks, :mod:`homenav.tasks.task`:

* **static pairs** on any map: seeded start/goal pairs connected on the planning grid
  (:mod:`homenav.tasks.pairs`), no moving obstacles;
* **crossing movers** (``movers=K``): the same pairs with ``K`` shuttling obstacles laid across
  each pair's global path (:func:`homenav.tasks.layouts.crossing_obstacle_paths`);
* the **paper scenario** (map ``paper``): the built-in home map's fixed query with the paper's two
  shuttling obstacles, one episode per seed;
* **generated layouts** (map ``layouts:N`` or ``layouts:A-B``): seeded home layouts
  (:func:`homenav.tasks.layouts.generate_home`), one pair each, its ends at least 40 % of
  the free area's diagonal apart (as the reproduction's layout queries,
  :func:`homenav.tasks.layouts.choose_queries`): the pair crosses the home, so movers laid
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

import math
import time
from collections.abc import Callable
from typing import cast

import numpy as np

from homenav.errors import HomenavError
from homenav.tasks.task import Task, scenario_and_world, with_time_limit

#: the episode columns of episodes.csv, in order
EPISODE_COLUMNS = (
    "group", "map", "pair", "seed", "config", "policy", "movers", "movers_placed", "cause", "outcome",
    "detail",
    "cause_t_s", "cause_x_m", "cause_y_m", "start_x_m", "start_y_m", "goal_x_m", "goal_y_m",
    "time_s", "time_limit_s", "travelled_m", "plan_length_m", "length_ratio", "speed_fraction",
    "clearance_min_m", "clearance_mean_m", "recovery_steps", "fallback_steps", "wall_s",
    "sensing", "world", "pose_err_mean_m", "pose_err_max_m", "track_pos_med_m", "track_vel_med_mps",
    "missed_per_min", "false_per_min", "change_seen_s", "blocked_after_s",
)
#: the perception columns (NaN for a ground-truth episode)
PERCEPTION_COLUMNS = EPISODE_COLUMNS[EPISODE_COLUMNS.index("pose_err_mean_m"):]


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
           "movers": task.movers, "sensing": task.sensing, "world": task.world}
    row.update({c: math.nan for c in PERCEPTION_COLUMNS})
    try:
        s, row["world"] = scenario_and_world(task)
        s = with_time_limit(s, task.time_limit_s)
        limit = s.time_limit_s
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
    if res.perception is not None:
        row.update(perception_row(res))
    if keep_result:
        row["result"] = res
    return row


def perception_row(res) -> dict:
    """The perception columns of a LiDAR episode, and (keys starting ``_``, not written) its track
    errors and track events for the summary to pool."""
    from homenav.sim.world import door_cells, object_cells

    pl = res.perception
    err = pl.pose_error_m(res.trajectory_xy_m)
    pos, vel = pl.tracking_errors()
    q = pl.tracking_quality()
    out = {"pose_err_mean_m": float(err.mean()), "pose_err_max_m": float(err.max()),
           "track_pos_med_m": float(np.median(pos)) if len(pos) else math.nan,
           "track_vel_med_mps": float(np.median(vel)) if len(vel) else math.nan,
           "missed_per_min": q.missed_per_min if q else math.nan,
           "false_per_min": q.false_per_min if q else math.nan,
           "_track_pos": pos, "_track_vel": vel,
           "_track_events": ((0.0, 0.0, 0.0) if q is None else
                             (q.missed_per_min * q.duration_s / 60.0, q.false_per_min * q.duration_s / 60.0,
                              q.duration_s))}
    s = res.scenario
    if s.unmapped or s.closed_doors:
        grid = s.load_grid()
        cells = [object_cells(grid, o) for o in s.unmapped] + [door_cells(grid, d) for d in s.closed_doors]
        seen = pl.first_marked_s(np.concatenate(cells))
        out["change_seen_s"] = seen
        if res.metrics.outcome == "blocked" and math.isfinite(seen):
            out["blocked_after_s"] = res.metrics.navigation_time_s - seen
    return out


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
    """One summary row per (group, config, policy, movers, sensing, world family)."""
    from homenav.sim.diagnosis import CAUSES

    keys: dict = {}
    for r in rows:
        world = r.get("world", "")  # unmapped:K, door:alt and door:none apart: their targets differ
        keys.setdefault((r["group"], r["config"], r["policy"], r["movers"], r.get("sensing", "ground-truth"),
                         world), []).append(r)
    out = []
    for (group, cfg, pol, movers, sensing, world), rs in keys.items():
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
            "sensing": sensing, "world": world,
        }
        for c in CAUSES[1:]:
            row[c] = sum(1 for r in rs if r["cause"] == c)
        row.update(_perception_summary(rs))
        out.append(row)
    return out


def _perception_summary(rs: list[dict]) -> dict:
    """Pooled over the group's LiDAR episodes: the track errors' median and 95th percentile, the
    missed and false tracks per minute, the largest pose error, and how long after first seeing
    what blocked it a blocked episode ended (the largest)."""
    pos = [r["_track_pos"] for r in rs if "_track_pos" in r]
    vel = [r["_track_vel"] for r in rs if "_track_vel" in r]
    ev = np.array([r["_track_events"] for r in rs if "_track_events" in r]).reshape(-1, 3)
    p = np.concatenate(pos) if pos else np.zeros(0)
    v = np.concatenate(vel) if vel else np.zeros(0)
    minutes = ev[:, 2].sum() / 60.0 if len(ev) else 0.0

    def pct(a, q):
        return float(np.percentile(a, q)) if len(a) else math.nan

    blocked = [r["blocked_after_s"] for r in rs if math.isfinite(r.get("blocked_after_s", math.nan))]
    return {"track_pos_med_m": pct(p, 50), "track_pos_p95_m": pct(p, 95),
            "track_vel_med_mps": pct(v, 50), "track_vel_p95_mps": pct(v, 95),
            "missed_per_min": float(ev[:, 0].sum() / minutes) if minutes > 0 else math.nan,
            "false_per_min": float(ev[:, 1].sum() / minutes) if minutes > 0 else math.nan,
            "pose_err_max_m": max((r["pose_err_max_m"] for r in rs
                                   if math.isfinite(r.get("pose_err_max_m", math.nan))), default=math.nan),
            "blocked_after_max_s": max(blocked, default=math.nan)}


def _mean(v) -> float:
    v = [x for x in v if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else math.nan


def format_summary(summary: list[dict]) -> str:
    """The summary as a Markdown table."""
    from homenav.sim.diagnosis import CAUSES

    extra = any(s.get("sensing", "ground-truth") != "ground-truth" or s.get("world") for s in summary)
    cols = ["group", *(["sensing", "world"] if extra else []), "config", "policy", "movers", "placed",
            "arrived", "rate [95% CI]", "time_s", "len_ratio", "speed>3m", "min_clear_m", *CAUSES[1:]]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for s in summary:
        vals = [s["group"], *([s.get("sensing", ""), s.get("world", "") or "-"] if extra else []),
                s["config"], s["policy"], "paper" if s["movers"] < 0 else str(s["movers"]),
                _f(s["movers_placed_mean"], 2), f"{s['arrived']}/{s['episodes']}",
                f"{s['arrival_rate']:.3f} [{s['ci_low']:.3f}, {s['ci_high']:.3f}]",
                _f(s["mean_time_s"], 1), _f(s["length_ratio"], 2), _f(s["speed_fraction_long"], 2),
                _f(s["clearance_min_m"], 3), *(str(s[c]) for c in CAUSES[1:])]
        lines.append("| " + " | ".join(vals) + " |")
    lidar = [s for s in summary if s.get("sensing", "ground-truth") != "ground-truth"]
    if lidar:
        cols = ["group", "sensing", "world", "config", "policy", "track pos err med / p95 [m]",
                "track vel err med / p95 [m/s]", "missed/min", "false/min", "max pose err [m]",
                "blocked after seeing [s]"]
        lines += ["", "Perception (pooled over the group's episodes):", "",
                  "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for s in lidar:
            lines.append("| " + " | ".join([
                s["group"], s["sensing"], s.get("world") or "-", s["config"], s["policy"],
                f"{_f(s['track_pos_med_m'], 3)} / {_f(s['track_pos_p95_m'], 3)}",
                f"{_f(s['track_vel_med_mps'], 3)} / {_f(s['track_vel_p95_mps'], 3)}",
                _f(s["missed_per_min"], 2), _f(s["false_per_min"], 2), _f(s["pose_err_max_m"], 3),
                _f(s["blocked_after_max_s"], 1)]) + " |")
    return "\n".join(lines)


def _f(v: float, nd: int) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.{nd}f}"
