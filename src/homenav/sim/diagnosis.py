"""Why an episode failed: the failure taxonomy of the navigation benchmark.

Every episode ends in exactly one *cause*:

``reached``
    the goal was reached.
``refused``
    the start or goal was refused before the episode (in a wall, too close to one, outside the map).
``no-path``
    the global planner found no path.
``wall-collision`` / ``mover-collision``
    the robot touched a static obstacle (or left the map) / a moving obstacle.
``unseen-collision``
    (a robot sensing through a LiDAR) it hit something that was not in its perception the step
    before: a wall neither on its map nor in its local map, a mover it had no track of.
``blocked``
    what the robot saw blocks its route (a box, a closed door) and no other route is known: the
    episode ends :data:`homenav.sim.navigator.BLOCKED_AFTER_S` after it first saw so.
``stall``
    time ran out and, over the last ``window_s`` seconds, the robot neither got ``min_progress_m``
    closer to the goal (along the map) nor travelled ``oscillation_length_m``: it stood, or crept.
``oscillation``
    time ran out without that progress although the robot travelled at least
    ``oscillation_length_m`` in that window: it moved back and forth, or circled.
``timeout-progressing``
    time ran out while the robot was still getting closer to the goal: the time limit was short
    for this robot, not a fault of the method.

Progress is measured by the *cost-to-go* to the goal (:mod:`homenav.search.cost_to_go`: distance
along the planning grid, through doorways, not through walls), so a robot that slides along a wall
toward a goal behind it is not counted as progressing. The thresholds are parameters; the
defaults (10 s, 0.3 m, 1.0 m) are about two robot diameters of progress in 10 s, far below any
working speed, and were fixed before the benchmark was run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from homenav.local.progress import window_progress_m
from homenav.maps.grid import GridMap

#: every cause an episode can end in, in the order the benchmark tables list them
CAUSES = ("reached", "stall", "oscillation", "wall-collision", "mover-collision", "unseen-collision",
          "blocked", "timeout-progressing", "no-path", "refused")
#: the causes that count as a failure
FAILURES = CAUSES[1:]


@dataclass(frozen=True)
class Diagnosis:
    """The cause an episode ended in, when, and where (world metres; NaN when not applicable)."""

    cause: str
    t_s: float
    x_m: float
    y_m: float
    detail: str = ""

    @property
    def failed(self) -> bool:
        return self.cause != "reached"


def fill_unreachable(field: np.ndarray, resolution_m: float) -> np.ndarray:
    """``field`` with each non-finite cell set to the nearest finite cell's value plus the distance
    to it (so a pose inside the planning inflation still has a cost-to-go); all-inf stays inf."""
    from scipy import ndimage

    finite = np.isfinite(field)
    if finite.all() or not finite.any():
        return field
    dist, (ir, ic) = ndimage.distance_transform_edt(~finite, return_indices=True)
    return np.where(finite, field, field[ir, ic] + dist * resolution_m)


def goal_distance_field(planning_grid: GridMap, goal_cell) -> np.ndarray:
    """Cost-to-go (metres) to ``goal_cell`` over ``planning_grid``, defined on every cell.

    Cells the planning grid blocks but a robot can still occupy (within one radius of a wall) take
    the value of the nearest reachable cell plus the distance to it; cells with no reachable cell
    at all stay ``inf``.
    """
    from homenav.search.cost_to_go import cost_to_go

    return fill_unreachable(cost_to_go(planning_grid, goal_cell), planning_grid.resolution_m)


def sample_field(grid: GridMap, field: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """``field`` at the cells containing the world points ``xy`` (``(n, 2)``); ``inf`` outside the map."""
    cells = grid.world_to_cell(np.asarray(xy, dtype=float).reshape(-1, 2))
    r, c = cells[:, 0], cells[:, 1]
    inside = (r >= 0) & (r < grid.rows) & (c >= 0) & (c < grid.cols)
    out = np.full(len(cells), np.inf)
    out[inside] = field[r[inside], c[inside]]
    return out


def diagnose(outcome: str, reason: str, t_s: np.ndarray, xy_m: np.ndarray, goal_distance_m: np.ndarray,
             window_s: float = 10.0, min_progress_m: float = 0.3, oscillation_length_m: float = 1.0,
             collision_kind: str | None = None) -> Diagnosis:
    """The :class:`Diagnosis` of one episode.

    Parameters
    ----------
    outcome : str
        The episode's outcome (``reached``, ``collision``, ``blocked``, ``timeout``, ``no-path``).
    reason : str
        Its reason text (a collision's names what was hit).
    t_s : array (n,)
        Times of the poses in ``xy_m`` (seconds from the start).
    xy_m : array (n, 2)
        Robot positions over the episode.
    goal_distance_m : array (n,)
        Cost-to-go to the goal at each pose.
    window_s, min_progress_m, oscillation_length_m : float
        The stall/oscillation thresholds (module docstring).
    collision_kind : {"wall", "mover", "unseen"}, optional
        What a collision hit; read from ``reason`` when not given.

    Returns
    -------
    Diagnosis
    """
    t = np.asarray(t_s, dtype=float)
    xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
    gd = np.asarray(goal_distance_m, dtype=float)
    end_t = float(t[-1]) if len(t) else 0.0
    end_x, end_y = (float(xy[-1, 0]), float(xy[-1, 1])) if len(xy) else (math.nan, math.nan)
    if outcome == "reached":
        return Diagnosis("reached", end_t, end_x, end_y)
    if outcome == "no-path":
        return Diagnosis("no-path", 0.0, end_x, end_y, reason)
    if outcome == "refused":
        return Diagnosis("refused", 0.0, math.nan, math.nan, reason)
    if outcome == "blocked":
        return Diagnosis("blocked", end_t, end_x, end_y, reason)
    if outcome == "collision":
        kind = collision_kind or ("mover" if "moving obstacle" in reason else "wall")
        return Diagnosis(f"{kind}-collision", end_t, end_x, end_y, reason)
    if outcome != "timeout":
        raise ValueError(f"unknown outcome {outcome!r}")
    gained, best, k0 = window_progress_m(t, gd, window_s)
    if gained >= min_progress_m:
        return Diagnosis("timeout-progressing", end_t, end_x, end_y,
                         f"{gained:.2f} m closer in the last {window_s:g} s; {float(best[-1]):.2f} m to go")
    seg = np.diff(xy[k0:], axis=0)
    travelled = float(np.hypot(seg[:, 0], seg[:, 1]).sum()) if len(seg) else 0.0
    # where the robot got stuck: the start of the window without progress
    last_gain = np.nonzero(best[:-1] - best[-1] >= min_progress_m)[0]
    k_stuck = int(last_gain[-1]) + 1 if len(last_gain) else 0
    wx, wy = float(xy[k_stuck, 0]), float(xy[k_stuck, 1])
    since = float(t[k_stuck])
    if travelled >= oscillation_length_m:
        return Diagnosis("oscillation", since, wx, wy,
                         f"travelled {travelled:.2f} m in the last {window_s:g} s without getting "
                         f"{min_progress_m:g} m closer; {float(best[-1]):.2f} m to go")
    return Diagnosis("stall", since, wx, wy,
                     f"no progress since t = {since:.1f} s at ({wx:.2f}, {wy:.2f}) m; "
                     f"{float(best[-1]):.2f} m to go")
