"""How the local planner predicts the movers it perceives: chosen by name (:data:`PREDICTORS`).

* ``constant-velocity`` -- the paper's ``p + v t`` (the rollout kernel computes it inline);
* ``frozen`` -- the movers held where they are seen;
* ``lane`` -- :class:`LanePredictor`, below: one segment of each mover's line per instant.

Each has ``predict(snapshot, times_s, grid) -> MoverPrediction`` (once per control step, in time
order: ``lane`` learns from the track) and ``reset()``.

Where each moving obstacle can be over the DWA's horizon, by :class:`LanePredictor`:

The paper's DWA predicts a perceived disc at constant velocity, ``p + v t``. People in a home turn
back, and a disc that does at the end of its lane walks into a robot that planned to pass behind
it -- the most common collision of the paper's scenario. :class:`LanePredictor` instead keeps a
track of every mover it perceives (by its ``ObstacleSnapshot.ids``) and learns, from the
track alone, the line it moves on, the speeds it has been seen at and the points where it has been
seen to turn back. For each future instant ``t`` it predicts the *interval* of that line the mover
can occupy: the distance it travels by then is its current speed for the first half of
``speed_correlation_s``, then the mean observed speed, give or take ``sigmas`` standard deviations
of the observed speeds times ``sqrt(t * speed_correlation_s)`` (speeds that change about every
``speed_correlation_s`` seconds add up like a random walk) plus ``margin_m``; that stretch is
folded at the turning points it knows:

* both turning points known: the mover shuttles between them;
* only the one ahead known: it turns there, and beyond the other end nothing is assumed;
* the one ahead unknown (it is going where it has not been): it may turn back at any moment, so
  the interval covers ``p +- v_max t`` on both sides.

The DWA checks every rollout against the discs swept along these intervals (capsules), for
collisions and for clearance. A mover may come back along its line -- between the turning points
it has been seen at, and, beyond one not seen yet, as far as the line runs before a wall -- so the
strip of that lane (:meth:`LanePredictor.lanes`, as wide as the two bodies) is no place to stop:
the DWA admits no rollout that ends in it, unless it gets out of a strip the robot is already in.
This learns nothing a robot could not see: positions and velocities over time. Cost: O(movers x
instants) per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from homenav.errors import check_non_negative
from homenav.local.context import MoverPrediction
from homenav.local.types import ObstacleSnapshot
from homenav.registry import Registry

_PARALLEL = 0.05  # |sin| between the velocity and the learned line beyond which the track restarts


@dataclass
class _Track:
    origin: np.ndarray
    u: np.ndarray
    s_min: float = 0.0
    s_max: float = 0.0
    lo_end: float | None = None
    hi_end: float | None = None
    last_dir: float = 0.0
    v_sum: float = 0.0
    v_sq: float = 0.0
    seen: int = 0
    extra: dict = field(default_factory=dict)

    def s(self, p: np.ndarray) -> float:
        return float(np.dot(p - self.origin, self.u))


class MoverPredictor(Protocol):
    """A mover prediction (module docstring)."""

    name: str

    def reset(self) -> None:
        """Forget what was learned (a new episode)."""
        ...

    def predict(self, snapshot: ObstacleSnapshot, times_s: np.ndarray, grid=None) -> MoverPrediction:
        """The movers' prediction at ``times_s`` after this step (called once per step, in order)."""
        ...


PREDICTORS: Registry[MoverPredictor] = Registry("mover prediction")


@PREDICTORS.register_class
class ConstantVelocityPredictor:
    """The paper's prediction: each mover keeps its velocity, ``p + v t``."""

    name = "constant-velocity"
    _PREDICTION = MoverPrediction()

    def reset(self) -> None:
        pass

    def predict(self, snapshot: ObstacleSnapshot, times_s: np.ndarray, grid=None) -> MoverPrediction:
        return self._PREDICTION


@PREDICTORS.register_class
class FrozenPredictor:
    """Each mover held where it is seen."""

    name = "frozen"
    _PREDICTION = MoverPrediction("frozen")

    def reset(self) -> None:
        pass

    def predict(self, snapshot: ObstacleSnapshot, times_s: np.ndarray, grid=None) -> MoverPrediction:
        return self._PREDICTION


@PREDICTORS.register_class
class LanePredictor:
    """Tracks movers and predicts their reachable interval of line per instant (module docstring)."""

    name = "lane"

    def __init__(self, sigmas: float = 2.0, speed_correlation_s: float = 1.0, margin_m: float = 0.1,
                 min_speed_sd_mps: float = 0.05):
        self.sigmas = check_non_negative("prediction sigmas", sigmas)
        self.speed_correlation_s = check_non_negative("prediction speed_correlation_s", speed_correlation_s)
        self.margin_m = check_non_negative("prediction margin_m", margin_m)
        self.min_speed_sd_mps = check_non_negative("prediction min_speed_sd_mps", min_speed_sd_mps)
        self.tracks: dict[int, _Track] = {}

    def reset(self) -> None:
        self.tracks.clear()

    def predict(self, snapshot: ObstacleSnapshot, times_s: np.ndarray, grid=None) -> MoverPrediction:
        """Learn from ``snapshot``, then the segments of every mover at ``times_s`` and their lanes
        (the constant-velocity prediction when no mover is perceived)."""
        self.observe(snapshot)
        if not len(snapshot):
            return ConstantVelocityPredictor._PREDICTION
        return MoverPrediction("segments", self.segments(snapshot, times_s),
                               self.lanes(snapshot, grid, snapshot.radii_m))

    def observe(self, snapshot: ObstacleSnapshot) -> None:
        """Update the tracks with one snapshot (call once per control step, in time order)."""
        pos = np.asarray(snapshot.positions_xy_m, dtype=float).reshape(-1, 2)
        vel = np.asarray(snapshot.velocities_xy_mps, dtype=float).reshape(-1, 2)
        for j, tid in enumerate(snapshot.track_ids):
            p, v = pos[j], vel[j]
            speed = float(np.hypot(*v))
            tr = self.tracks.get(int(tid))
            if tr is not None and speed > 1e-9 and abs(tr.u[0] * v[1] - tr.u[1] * v[0]) > _PARALLEL * speed:
                tr = None  # not moving along its line any more: start over
            if tr is None:
                u = v / speed if speed > 1e-9 else np.array([1.0, 0.0])
                tr = _Track(p.copy(), u)
                self.tracks[int(tid)] = tr
            s = tr.s(p)
            d = float(np.sign(np.dot(v, tr.u))) if speed > 1e-9 else 0.0
            if tr.seen and d != 0.0 and tr.last_dir != 0.0 and d != tr.last_dir:
                # it turned back since the last step, at its farthest point that way
                if tr.last_dir > 0:
                    tr.hi_end = max(tr.s_max, s)
                else:
                    tr.lo_end = min(tr.s_min, s)
            tr.s_min, tr.s_max = (min(tr.s_min, s), max(tr.s_max, s)) if tr.seen else (s, s)
            if d != 0.0:
                tr.last_dir = d
            tr.v_sum += speed
            tr.v_sq += speed * speed
            tr.seen += 1

    def segments(self, snapshot: ObstacleSnapshot, times_s: np.ndarray) -> np.ndarray:
        """``(m, k, 4)``: for each perceived mover and instant, the ends ``(ax, ay, bx, by)`` of the
        segment of its line it can occupy then (a point for an untracked or still mover)."""
        pos = np.asarray(snapshot.positions_xy_m, dtype=float).reshape(-1, 2)
        vel = np.asarray(snapshot.velocities_xy_mps, dtype=float).reshape(-1, 2)
        times = np.asarray(times_s, dtype=float).reshape(-1)
        out = np.empty((len(pos), len(times), 4))
        for j, tid in enumerate(snapshot.track_ids):
            tr = self.tracks.get(int(tid))
            p, v = pos[j], vel[j]
            if tr is None:
                q = p[None, :] + times[:, None] * v[None, :]
                out[j, :, 0:2] = q
                out[j, :, 2:4] = q
                continue
            s0 = tr.s(p)
            speed = float(np.hypot(*v))
            d = float(np.sign(np.dot(v, tr.u))) if speed > 1e-9 else 0.0
            mean = tr.v_sum / tr.seen
            sd = max(math.sqrt(max(tr.v_sq / tr.seen - mean * mean, 0.0)), self.min_speed_sd_mps)
            tau = self.speed_correlation_s
            for k, t in enumerate(times):
                t1 = min(t, tau / 2)
                dist = speed * t1 + mean * (t - t1)
                spread = self.sigmas * sd * math.sqrt(max(t - t1, 0.0) * tau) + self.margin_m
                lo, hi = self._interval(tr, s0, d, max(dist - spread, 0.0), dist + spread)
                out[j, k, 0:2] = tr.origin + lo * tr.u
                out[j, k, 2:4] = tr.origin + hi * tr.u
        return out

    def lanes(self, snapshot: ObstacleSnapshot, grid=None, radii_m=None, reach_m: float = 4.0) -> np.ndarray:
        """``(m, 4)``: for each perceived mover the stretch of its line it may walk, as
        ``(ax, ay, bx, by)``: between its known turning points; beyond a turning point not seen yet,
        on to where its line meets a wall (with ``grid``; at most ``reach_m``), since it may come back
        from anywhere it can go. NaN for an untracked or standing mover."""
        out = np.full((len(snapshot), 4), np.nan)
        radii = np.zeros(len(snapshot)) if radii_m is None else np.asarray(radii_m, dtype=float)
        pos = np.asarray(snapshot.positions_xy_m, dtype=float).reshape(-1, 2)
        for j, tid in enumerate(snapshot.track_ids):
            tr = self.tracks.get(int(tid))
            if tr is None or tr.last_dir == 0.0:
                continue
            lo, hi = tr.s_min, tr.s_max
            s_now = tr.s(pos[j])
            if tr.lo_end is not None:
                lo = tr.lo_end
            elif grid is not None:
                lo = s_now - _free_run(grid, pos[j], -tr.u, radii[j], reach_m + (s_now - lo))
            if tr.hi_end is not None:
                hi = tr.hi_end
            elif grid is not None:
                hi = s_now + _free_run(grid, pos[j], tr.u, radii[j], reach_m + (hi - s_now))
            out[j, 0:2] = tr.origin + lo * tr.u
            out[j, 2:4] = tr.origin + hi * tr.u
        return out

    @staticmethod
    def _interval(tr: _Track, s0: float, d: float, t_lo: float, t_hi: float) -> tuple[float, float]:
        """Hull of the positions after travelling between ``t_lo`` and ``t_hi`` metres from ``s0``."""
        if d == 0.0:
            return s0 - t_hi, s0 + t_hi  # standing: it may start either way
        ahead = tr.hi_end if d > 0 else tr.lo_end
        behind = tr.lo_end if d > 0 else tr.hi_end
        if ahead is None:
            return s0 - t_hi, s0 + t_hi
        pts = [_fold(s0, d, x, ahead, behind) for x in (t_lo, t_hi)]
        # the fold's turning points inside (t_lo, t_hi) are extremes of the image
        first = abs(ahead - s0)
        if behind is None:
            if t_lo < first < t_hi:
                pts.append(ahead)
        else:
            span = abs(ahead - behind)
            if span <= 1e-9:
                return ahead, ahead
            x = first
            turn_at = [ahead, behind]
            i = 0
            while x < t_hi:
                if x > t_lo:
                    pts.append(turn_at[i % 2])
                x += span
                i += 1
        return min(pts), max(pts)


def _free_run(grid, p: np.ndarray, u: np.ndarray, radius_m: float, max_m: float,
              step_m: float = 0.05) -> float:
    """How far a disc of ``radius_m`` at ``p`` can move along ``u`` before touching a wall (<= ``max_m``)."""
    from homenav.maps.distance import static_clearance_many

    d = np.arange(step_m, max_m + step_m, step_m)
    pts = p[None, :] + d[:, None] * u[None, :]
    clear = static_clearance_many(grid, pts) >= radius_m
    if clear.all():
        return float(max_m)
    return float(d[int(np.argmin(clear))] - step_m)


def _fold(s0: float, d: float, x: float, ahead: float, behind: float | None) -> float:
    """Position after travelling ``x`` metres from ``s0`` in direction ``d``, turning at ``ahead``
    (and then at ``behind``, if known, and so on)."""
    first = abs(ahead - s0)
    if x <= first:
        return s0 + d * x
    x -= first
    if behind is None:
        return ahead - d * x
    span = abs(ahead - behind)
    if span <= 1e-9:
        return ahead
    n, r = divmod(x, span)
    # after an even number of spans past the first turn it is heading back toward ``behind``
    if int(n) % 2 == 0:
        return ahead - d * r
    return behind + d * r


#: the mover predictions by name
PREDICTOR_NAMES = PREDICTORS.names


def make_predictor(name: str, **params):
    """The mover prediction ``name`` (one of :data:`PREDICTOR_NAMES`) built with ``params``.

    Examples
    --------
    >>> make_predictor("lane", sigmas=1.0).sigmas
    1.0
    """
    return PREDICTORS.make(name, **params)
