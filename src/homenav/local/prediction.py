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

Estimated movers (a tracker's, ``ObstacleSnapshot.velocity_sd_mps`` given) wobble about their
line and their velocities are noisy, so they are learned from their *measured* positions (the
estimates taken back by their ``age_s``: a filter's estimate runs on past every turn): the line is
the principal axis of those positions (refitted as they spread); a track starts over only when the
mover is more than :data:`LANE_TOLERANCE_M` (or three position standard deviations) off it; the
direction is the sign of the displacement along it over the last ``_DIRECTION_WINDOW_S`` (none while
that is within :data:`DIRECTION_MIN_M` or three deviations -- at a known turning point, away from
it); the speeds are displacements over turn-free windows, each counted only once no turn has been
seen for ``_TURN_SEEN_LATE_S`` after it, and their spread is the spread of those speeds less what
the windows' position noise adds to it. Exact movers (the simulator's truth) keep the rules above.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from homenav.errors import check_non_negative
from homenav.local.context import MoverPrediction
from homenav.local.types import ObstacleSnapshot
from homenav.registry import Registry

_PARALLEL = 0.05  # |sin| between the velocity and the learned line beyond which the track restarts
#: an estimated mover this far off its learned line (m) left it: the track starts over
LANE_TOLERANCE_M = 0.3
#: the positions of an estimated track span this much (m) before its line is refitted to them
_REFIT_SPAN_M = 0.5
#: an estimated mover's direction: its displacement along its line over this long (s) ...
_DIRECTION_WINDOW_S = 0.5
_DIRECTION_STEPS = 8  # measurements kept at most
#: measurements after a turn before its speed counts again
_SINCE_TURN = 3
#: a turn is seen up to this long (s) after it happened: a speed counts once this old without one
_TURN_SEEN_LATE_S = 0.8
#: ... when larger than this (m) and three position standard deviations
DIRECTION_MIN_M = 0.1
#: an estimated mover's speed: its displacement over at least this long a window (s) without a turn
_SPEED_WINDOW_S = 0.4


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
    #: of an estimated track: the sums of its positions (n, x, y, xx, xy, yy) for the line's fit
    moments: np.ndarray | None = None

    def s(self, p: np.ndarray) -> float:
        return float(np.dot(p - self.origin, self.u))

    def off_line_m(self, p: np.ndarray) -> float:
        q = p - self.origin
        return abs(float(q[0] * self.u[1] - q[1] * self.u[0]))

    def refit(self) -> None:
        """The line through the positions' centroid along their principal axis (an estimated track,
        once they spread); the stretch seen and the turning points carried over to the new line."""
        m = self.moments
        assert m is not None
        n = m[0]
        cx, cy = m[1] / n, m[2] / n
        sxx, sxy, syy = m[3] / n - cx * cx, m[4] / n - cx * cy, m[5] / n - cy * cy
        major = 0.5 * (sxx + syy) + math.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy)
        if 12.0 * major < _REFIT_SPAN_M ** 2:  # a uniform spread of length L has variance L^2 / 12
            return
        u = np.array([sxy, major - sxx]) if abs(sxy) > 1e-12 else (
            np.array([1.0, 0.0]) if sxx >= syy else np.array([0.0, 1.0]))
        u /= np.hypot(*u)
        if np.dot(u, self.u) < 0:
            u = -u
        c = np.array([cx, cy])

        def moved(s: float) -> float:
            return float(np.dot(self.origin + s * self.u - c, u))

        self.s_min, self.s_max = moved(self.s_min), moved(self.s_max)
        self.lo_end = None if self.lo_end is None else moved(self.lo_end)
        self.hi_end = None if self.hi_end is None else moved(self.hi_end)
        self.origin, self.u = c, u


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
        if snapshot.velocity_sd_mps is not None:
            self._observe_estimates(snapshot)
            return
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

    def _observe_estimates(self, snapshot: ObstacleSnapshot) -> None:
        """:meth:`observe` of estimated movers (module docstring)."""
        pos = np.asarray(snapshot.positions_xy_m, dtype=float).reshape(-1, 2)
        vel = np.asarray(snapshot.velocities_xy_mps, dtype=float).reshape(-1, 2)
        n = len(pos)
        psd = np.zeros(n) if snapshot.position_sd_m is None else np.asarray(snapshot.position_sd_m, float)
        age = np.zeros(n) if snapshot.age_s is None else np.asarray(snapshot.age_s, float)
        now = snapshot.time_s
        for j, tid in enumerate(snapshot.track_ids):
            v = vel[j]
            p = pos[j] - age[j] * v  # where it was measured: an estimate runs on past a turn
            t = math.nan if now is None else now - float(age[j])
            tr = self.tracks.get(int(tid))
            if tr is not None and tr.off_line_m(p) > max(LANE_TOLERANCE_M, 3.0 * psd[j]):
                tr = None
            if tr is None:
                speed = float(np.hypot(*v))
                u = v / speed if speed > 1e-9 else np.array([1.0, 0.0])
                tr = _Track(p.copy(), u, moments=np.zeros(6))
                tr.extra["recent"] = deque(maxlen=_DIRECTION_STEPS)
                self.tracks[int(tid)] = tr
            recent = tr.extra["recent"]
            if recent and recent[-1][0] == t:
                continue  # the same measurement (no scan since the last step)
            m = tr.moments
            assert m is not None
            m += (1.0, p[0], p[1], p[0] * p[0], p[0] * p[1], p[1] * p[1])
            tr.refit()
            recent.append((t, p.copy()))
            while len(recent) > 2 and not t - recent[1][0] < _DIRECTION_WINDOW_S:
                recent.popleft()
            s = tr.s(p)
            # the direction from the displacement over the last measurements (positions are far
            # better known than velocities), none while it is within the noise
            t0, p0 = recent[0]
            moved = s - tr.s(p0)
            d = float(np.sign(moved)) if abs(moved) > max(DIRECTION_MIN_M, 3.0 * psd[j]) else 0.0
            since = tr.extra.get("since_turn", _SINCE_TURN)
            if tr.seen and d != 0.0 and tr.last_dir != 0.0 and d != tr.last_dir:
                if tr.last_dir > 0:
                    tr.hi_end = max(tr.s_max, s)
                else:
                    tr.lo_end = min(tr.s_min, s)
                since = 0
            tr.extra["since_turn"] = since + 1
            tr.s_min, tr.s_max = (min(tr.s_min, s), max(tr.s_max, s)) if tr.seen else (s, s)
            walking = d != 0.0
            if walking:
                tr.last_dir = d
            elif tr.hi_end is not None and s > tr.hi_end - 3.0 * DIRECTION_MIN_M:
                d = -1.0  # turning at a known end: it goes back
            elif tr.lo_end is not None and s < tr.lo_end + 3.0 * DIRECTION_MIN_M:
                d = 1.0
            tr.extra["d"] = d
            # its walking speed from the displacement over a window without a turn (a filter's
            # velocity is noisy, and passes through 0 at every turn)
            span = t - t0
            pending = tr.extra.setdefault("pending", [])
            if since == 0:  # a turn just seen: the windows of the last moments straddled it
                pending[:] = [q for q in pending if q[0] < t - _TURN_SEEN_LATE_S]
            if span >= _SPEED_WINDOW_S and since >= _SINCE_TURN and walking:
                speed = abs(moved) / span
                tr.extra["speed"] = speed
                # the window's own noise: two positions' errors over its span
                pending.append((t, speed, 2.0 * float(psd[j]) ** 2 / (span * span)))
            while pending and pending[0][0] <= t - _TURN_SEEN_LATE_S:  # no turn came: it counts
                _, v_s, noise = pending.pop(0)
                tr.v_sum += v_s
                tr.v_sq += v_s * v_s
                tr.extra["noise"] = tr.extra.get("noise", 0.0) + noise
                tr.extra["walks"] = tr.extra.get("walks", 0) + 1
            tr.seen += 1

    def segments(self, snapshot: ObstacleSnapshot, times_s: np.ndarray) -> np.ndarray:
        """``(m, k, 4)``: for each perceived mover and instant, the ends ``(ax, ay, bx, by)`` of the
        segment of its line it can occupy then (a point for an untracked or still mover)."""
        pos = np.asarray(snapshot.positions_xy_m, dtype=float).reshape(-1, 2)
        vel = np.asarray(snapshot.velocities_xy_mps, dtype=float).reshape(-1, 2)
        times = np.asarray(times_s, dtype=float).reshape(-1)
        out = np.empty((len(pos), len(times), 4))
        noisy = snapshot.velocity_sd_mps is not None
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
            if noisy:
                d = tr.extra.get("d", 0.0)
                # an estimate extrapolated past a known turning point is turning there
                s0 = min(max(s0, -math.inf if tr.lo_end is None else tr.lo_end),
                         math.inf if tr.hi_end is None else tr.hi_end)
            else:
                d = float(np.sign(np.dot(v, tr.u))) if speed > 1e-9 else 0.0
            if noisy:
                n = tr.extra.get("walks", 0)
                speed = tr.extra.get("speed", speed)
                if n == 0:  # no walk measured yet: its estimate, as uncertain as itself
                    mean, sd = speed, max(speed, self.min_speed_sd_mps)
                else:
                    # the spread of its speeds, less what the windows' position noise adds to it
                    mean = tr.v_sum / n
                    var = tr.v_sq / n - mean * mean - tr.extra.get("noise", 0.0) / n
                    sd = max(math.sqrt(max(var, 0.0)), self.min_speed_sd_mps)
            else:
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
