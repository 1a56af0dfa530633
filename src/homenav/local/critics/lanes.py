"""``mover-lanes``: every rollout must leave the robot somewhere safe after the horizon.

The rollouts are checked for 2 s only, and a robot that ends one inside a mover's lane is hit just
after: the movers do not yield. With the movers predicted on segments of their lanes
(:class:`homenav.local.prediction.LanePredictor`), a rollout is admissible only if, after its
horizon, the robot can either

* **stop** where it ends and stand there for ``hold_s``: the end keeps clear of every lane's strip
  (the two bodies' reach plus ``margin_m``) -- or gets out of a strip the robot is in now -- and of
  every predicted mover for ``hold_s`` more checks; or
* **drive on** straight at its end speed and be out of every strip within ``commit_s``, meeting no
  predicted mover and no wall on the way -- so that two lanes side by side can be crossed in one go.

Without predicted segments (the paper's constant-velocity prediction) it admits everything.
Cost: O(n x (lanes + movers) x (hold + commit checks)).
"""

from __future__ import annotations

import math

import numpy as np

from homenav.limits import check_value
from homenav.local.critics.base import CRITICS, Veto
from homenav.maps.distance import points_segment_distance, static_clearance_many


@CRITICS.register_class
class MoverLanesCritic:
    """Vetoes rollouts that leave the robot in a mover's way after the horizon (module docstring)."""

    name = "mover-lanes"
    veto = True

    def __init__(self, hold_s: float = 1.0, commit_s: float = 2.0, margin_m: float = 0.05):
        self.hold_s = check_value("dwa.critics.mover-lanes.hold_s", hold_s)
        self.commit_s = check_value("dwa.critics.mover-lanes.commit_s", commit_s)
        self.margin_m = check_value("dwa.critics.mover-lanes.margin_m", margin_m)

    @property
    def beyond_horizon_s(self) -> float:
        """How far past the rollouts' horizon the movers must be predicted."""
        return max(self.hold_s, self.commit_s)

    def prepare(self, ctx) -> None:
        self._ctx = ctx

    def score(self, rollouts) -> Veto:
        ctx = self._ctx
        seg = ctx.segments
        lanes = ctx.prediction.lanes
        n_steps = rollouts.n_steps
        if seg is None or not (seg.shape[1] > n_steps or lanes is not None):
            return Veto(np.ones(len(rollouts), dtype=bool))
        rad = ctx.movers[2]
        lanes = (np.full((len(rad), 4), np.nan) if lanes is None
                 else np.asarray(lanes, dtype=float).reshape(-1, 4))
        dt = rollouts.dt_s
        return Veto(after_horizon_ok(
            rollouts, ctx.grid, seg[:, n_steps:], lanes, rad, ctx.robot.radius_m, self.margin_m, dt,
            int(math.ceil(self.hold_s / dt - 1e-9)), int(math.ceil(self.commit_s / dt - 1e-9))))


def after_horizon_ok(ro, grid, seg: np.ndarray, lanes: np.ndarray, rad: np.ndarray, robot_radius_m: float,
                     margin_m: float, dt_s: float, n_hold: int, n_commit: int) -> np.ndarray:
    """``(n,)`` the rollouts that stop safely or drive on out of every strip (module docstring);
    ``seg`` ``(m, k, 4)`` the predicted segments for the checks after the horizon, ``lanes`` ``(m, 4)``
    (NaN rows: no lane), ``n_hold`` / ``n_commit`` in checks."""
    n = len(ro)
    end = ro.end_poses
    here = np.array(ro.state.xy, dtype=float)
    reach = rad + robot_radius_m + margin_m
    live = [j for j in range(len(lanes)) if np.isfinite(lanes[j]).all()]

    def strip_free(p: np.ndarray) -> np.ndarray:  # p (n, 2): outside every lane strip
        ok = np.ones(len(p), dtype=bool)
        for j in live:
            ok &= points_segment_distance(p, lanes[j, :2], lanes[j, 2:]) >= reach[j]
        return ok

    def movers_clear(p: np.ndarray, k: int) -> np.ndarray:  # p (n, 2) vs predicted discs at check k
        ok = np.ones(len(p), dtype=bool)
        for j in range(len(rad)):
            ok &= points_segment_distance(p, seg[j, k, :2], seg[j, k, 2:]) > rad[j] + robot_radius_m
        return ok

    # stop at the end and stand there
    stop = np.ones(n, dtype=bool)
    for j in live:
        a, b = lanes[j, :2], lanes[j, 2:]
        d_end = points_segment_distance(end[:, :2], a, b)
        d_now = float(points_segment_distance(here[None], a, b)[0])
        stop &= (d_end >= reach[j]) | ((d_now < reach[j]) & (d_end > d_now + 1e-9))
    for k in range(min(n_hold, seg.shape[1])):
        stop &= movers_clear(end[:, :2], k)
    if n_commit <= 0:
        return stop
    # drive on straight at the end speed until out of every strip
    v_end = ro.v_mps if ro.v_profile is None else ro.v_profile[:, -1]
    heading = np.stack([np.cos(end[:, 2]), np.sin(end[:, 2])], axis=1)
    alive = ~stop
    out = np.zeros(n, dtype=bool)
    for k in range(min(n_commit, seg.shape[1])):
        if not alive.any():
            break
        p = end[:, :2] + heading * (v_end * dt_s * (k + 1))[:, None]
        alive &= movers_clear(p, k) & (static_clearance_many(grid, p) > robot_radius_m)
        free = alive & strip_free(p)
        out |= free
        alive &= ~free
    return stop | out
