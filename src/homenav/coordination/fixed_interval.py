"""Fixed-interval waypoints (mentioned by the paper as the inferior alternative, paper section 2.3).

Waypoints are points of the global path polyline every ``interval_m`` metres of arc length
(default 1.0 m), the goal last; the robot tracks each until within ``reach_tolerance_m``.
O(k) preparation for a k-cell path, O(1) amortised per step.
"""

from __future__ import annotations

import numpy as np

from homenav.coordination.base import WaypointContext, advance_reached
from homenav.limits import check_value


class FixedInterval:
    name = "fixed-interval"

    def __init__(self, interval_m: float = 1.0, reach_tolerance_m: float = 0.3):
        self.interval_m = check_value("strategy.interval_m", interval_m)
        self.reach_tolerance_m = check_value("strategy.reach_tolerance_m", reach_tolerance_m)

    def waypoints(self, path_xy_m: np.ndarray, jump_points_xy_m: np.ndarray) -> np.ndarray:
        return resample_polyline(path_xy_m, self.interval_m)

    def select(self, ctx: WaypointContext) -> int:
        return advance_reached(ctx, self.reach_tolerance_m)

    def __repr__(self) -> str:
        return f"FixedInterval(interval_m={self.interval_m}, reach_tolerance_m={self.reach_tolerance_m})"


def resample_polyline(path_xy_m: np.ndarray, interval_m: float) -> np.ndarray:
    """Points at arc length interval, 2*interval, ... along the polyline, then its end point."""
    p = np.asarray(path_xy_m, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return p.copy()
    seg = np.hypot(*np.diff(p, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    marks = np.arange(interval_m, total, interval_m)
    # Drop a mark that would sit almost on the goal (a switch for nothing).
    marks = marks[total - marks > 1e-9 + 0.25 * interval_m]
    pts = np.column_stack([np.interp(marks, s, p[:, 0]), np.interp(marks, s, p[:, 1])])
    return np.vstack([pts, p[-1:]])
