"""Mover tracking from LiDAR returns: which returns are movers, discs from them, tracks over time.

The navigation stack reads movers as discs with positions, velocities and ids
(:class:`homenav.local.types.ObstacleSnapshot`). :class:`Tracker` builds that from range scans,
one call of :meth:`Tracker.update` per scan:

1. **Movers.** A return is a mover candidate if the static map does not explain it: it lies
   farther than ``static_tolerance_m`` from every occupied square and the map edge
   (:func:`homenav.maps.distance.static_clearance_many`, the one distance module), and the caller
   did not mark it explained (``explained``, e.g. by a local obstacle grid). The tolerance covers
   the range noise and the pose error (3 sigma of the noise at least).
2. **Clusters.** Candidates adjacent in scan order form a segment while their distance stays
   within the adaptive breakpoint threshold of Borges & Aldon (2004); a full-circle scan is
   cyclic. Two segments whose facing ends lie within ``2 max_radius_m`` of each other with only
   nearer returns between them (a table leg in front of a person) are one object. A cluster of
   at least ``min_points`` returns, no wider than ``2 max_radius_m``, becomes a disc detection
   (:mod:`homenav.perception.tracking_kernels`).
3. **Disc fit.** A LiDAR sees only the near side of a disc, so the mean of its returns lies about
   ``pi r / 4`` short of the centre. The radius comes from the angular width ``2 beta`` (the
   span of the bearings plus one beam spacing, since each edge beam lies on average half a
   spacing inside the silhouette): ``r = D sin(beta)``, ``D`` the centre's distance. The centre
   is the least-squares circle of that fixed radius through the returns (Gauss-Newton on the
   geometric residuals ``|p - c| - r``), started from the bearing of the middle of the cluster at
   the depth that puts the returns on the disc's visible arc. Noise-free it is exact up to the
   width's beam quantisation (``|dr| <= D dtheta / 2``). If the beam beside an edge returned
   nearer, that edge is occluded: the width is a lower bound, the radius is
   ``default_radius_m`` (or the visible width if larger) and the start is that radius's
   half-angle from the clear edge. Once a track has a radius (the running mean of its detections'
   radii measured with both edges seen clear), its detections are refitted with it, which
   averages out one scan's quantisation.
4. **Measurement noise.** The fit's own covariance, ``s^2 (J'J)^-1`` with ``J`` the unit
   vectors from the centre to the returns and ``s^2`` the residuals' variance (at least the range
   variance ``range_sd_m^2``), plus ``var(r) g g'`` with ``g = (J'J)^-1 J' 1`` (how far the
   centre moves per metre of radius), plus ``min_measurement_sd_m^2`` on both axes. ``var(r)`` is
   the width's quantisation ``(D cos(beta) dtheta)^2 / 24`` (each edge uniform within a spacing),
   ``radius_sd_m^2`` with an occluded edge, and a track's radius variance over its count once
   refitted.
5. **Filter.** Per track a constant-velocity Kalman filter, state ``(x, y, vx, vy)``, driven by
   white acceleration of spectral density ``q = accel_psd_m2ps3``: over a step ``dt``
   ``Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]] (x) I_2`` (Bar-Shalom, Li & Kirubarajan, *Estimation
   with Applications to Tracking and Navigation*, Wiley 2001, section 6.2.2). ``q`` is the
   velocity variance a mover gains per second: the default 0.25 m^2/s^3 lets a person change
   speed by about 0.5 m/s within a second, and tracks a constant-velocity disc to about
   0.07 m/s (docs/tracking.md). Updates use the Joseph form.
6. **Association.** Global nearest neighbour: a pair (track, detection) is admissible if the
   squared Mahalanobis distance ``d^2`` of the detection from the prediction, under the
   innovation covariance ``S = P_pos + R``, is within the chi-square gate with 2 degrees of
   freedom, ``gamma = -2 ln(1 - gate_probability)``; the assignment minimises the sum of
   ``d^2 + ln det S`` (the negative log-likelihood, so that a wide coasting track does not take
   a detection from a precise one) over admissible pairs, solved by
   :func:`scipy.optimize.linear_sum_assignment` (shortest augmenting paths, Crouse, IEEE Trans.
   AES 52(4), 2016). A mover that turns back or stops at once (as the simulator's movers do)
   leaves the gate sized for ``q``: the tracks left without a detection then try the detections
   left over once more, under the covariance predicted with the maneuver density
   ``maneuver_psd_m2ps3``, and keep that covariance if one is taken, so that the velocity is
   learnt anew (the switch to a higher process-noise level of Bar-Shalom et al. 2001, section
   11.2). Cost: gating O(n k), each assignment O(min(n, k)^2 max(n, k)) for n tracks and k
   detections; with a handful of movers, microseconds.
7. **Track management** (M-of-N logic, Blackman & Popoli, *Design and Analysis of Modern Tracking
   Systems*, Artech House 1999, section 6.2): an unassigned detection starts a tentative track
   (velocity 0 with standard deviation ``initial_speed_sd_mps``) unless it overlaps a tracked
   disc (two bodies cannot overlap: it is a second piece of that one); a tentative track is
   confirmed by ``confirm_hits`` detections within its first ``confirm_window`` scans and
   deleted as soon as it cannot be; a confirmed track that is not detected coasts on its
   prediction, its covariance growing by ``Q`` every scan, and is deleted when it has not been
   detected for more than ``max_coast_s``, or sooner, when for ``max_absent_scans`` scans in a
   row its predicted disc was in plain view and empty (at least ``min_points`` returns within its
   angular width, all beyond its centre: the beams went through where it should be; a nearer
   return there means it may be hidden, and it coasts on). A confirmed track gets the next integer id
   (0, 1, ...) of its tracker and keeps it for life. Its radius is the running mean described in
   3, else ``default_radius_m``.

A stationary object the map does not know (a box put down in a room) is detected and tracked like
any other: its track's velocity converges to zero (within the noise, docs/tracking.md), so the
navigation stack sees a standing disc. Returns explained by a local obstacle grid, marked in
``explained``, produce no detections, so such a track coasts out after ``max_coast_s``.

Cost per scan: O(k) for k returns (the clearance query and one compiled pass over the returns),
plus the association. :func:`tracking_quality` measures a tracker over an episode (CLEAR-MOT,
Bernardin & Stiefelhagen 2008).

Examples
--------
>>> import numpy as np
>>> from homenav.maps import GridMap
>>> from homenav.maps.raycast import beam_angles, range_scan
>>> occ = np.zeros((50, 50), dtype=bool); occ[[0, -1], :] = True; occ[:, [0, -1]] = True  # a 5 m room
>>> grid, angles, robot = GridMap(occ, 0.1), beam_angles(360), np.array([1.0, 2.5])
>>> tracker = Tracker()
>>> for k in range(20):                          # a disc (r 0.25 m) crossing 2 m ahead at 0.8 m/s
...     disc = (3.0, 1.5 + 0.08 * k)
...     ranges = range_scan(grid, (*robot, 0.0), angles, 8.0, [disc], [0.25])
...     points = robot + ranges[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
...     tracks = tracker.update(points, robot, 0.1 * k, grid)
>>> snap = tracks.snapshot()
>>> snap.ids.tolist(), snap.positions_xy_m.round(2).tolist(), (snap.velocities_xy_mps.round(2) + 0.0).tolist()
([0], [[3.0, 3.02]], [[0.0, 0.8]])
>>> snap.radii_m.round(2).tolist()
[0.25]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields

import numpy as np
from scipy.optimize import linear_sum_assignment

from homenav.errors import InvalidParameterError, check_finite, check_range, shorten
from homenav.local.types import ObstacleSnapshot
from homenav.maps.distance import static_clearance_many
from homenav.maps.grid import GridMap
from homenav.perception import tracking_kernels as _k

__all__ = [
    "CONFIG_RANGES",
    "Detections",
    "TrackerConfig",
    "Tracker",
    "TrackingQuality",
    "Tracks",
    "TruthStep",
    "detect",
    "tracking_quality",
]

#: the allowed range of every numeric :class:`TrackerConfig` field (what a home robot's LiDAR and
#: the movers of a home can have)
CONFIG_RANGES: dict[str, tuple[float, float]] = {
    "range_sd_m": (0.0, 0.2),
    "angular_resolution_rad": (1e-4, 0.2),
    "static_tolerance_m": (0.0, 1.0),
    "breakpoint_incidence_rad": (0.02, 1.5),
    "min_points": (1, 1000),
    "min_radius_m": (0.01, 1.0),
    "max_radius_m": (0.02, 2.0),
    "default_radius_m": (0.01, 2.0),
    "radius_sd_m": (0.001, 1.0),
    "min_measurement_sd_m": (0.0, 0.5),
    "accel_psd_m2ps3": (1e-4, 100.0),
    "maneuver_psd_m2ps3": (0.0, 10000.0),
    "gate_probability": (0.5, 1.0 - 1e-12),
    "initial_speed_sd_mps": (0.01, 10.0),
    "confirm_hits": (1, 100),
    "confirm_window": (1, 100),
    "max_coast_s": (0.0, 60.0),
    "max_absent_scans": (1, 1000),
}

_INT_FIELDS = ("min_points", "confirm_hits", "confirm_window", "max_absent_scans")
_NOT_GATED = 1e12  # the cost of an inadmissible pair: larger than any sum of admissible costs


@dataclass(frozen=True)
class TrackerConfig:
    """Every parameter of the tracker (module docstring); ranges in :data:`CONFIG_RANGES`.

    Attributes:
        range_sd_m: the LiDAR's range noise (standard deviation), in [0, 0.2] m.
        angular_resolution_rad: the beam spacing, in [1e-4, 0.2] rad (default 1 degree: 360 beams).
        static_tolerance_m: a return farther than this from every occupied square is a mover
            candidate, in [0, 1] m (about 3 sigma of the range noise plus the pose error).
        breakpoint_incidence_rad: the adaptive breakpoint's lambda (the shallowest incidence at
            which a surface still reads as continuous), in [0.02, 1.5] rad, above the beam spacing.
        min_points: the fewest returns a detection has, in [1, 1000].
        min_radius_m, max_radius_m: the radius estimates are clipped to [min, max]; a segment
            wider than ``2 max_radius_m`` is not a mover (an unmapped wall). Within [0.01, 2] m.
        default_radius_m: the radius of a track never seen with both edges clear, in
            [min_radius_m, max_radius_m].
        radius_sd_m: the uncertainty of ``default_radius_m``, in [0.001, 1] m.
        min_measurement_sd_m: added to every detection's standard deviation on both axes
            (what the model leaves out: pose error, shape), in [0, 0.5] m.
        accel_psd_m2ps3: the white-acceleration spectral density q, in [1e-4, 100] m^2/s^3.
        maneuver_psd_m2ps3: the spectral density of the second gate, for a track that misses its
            first (0: no second gate), in [0, 10000] m^2/s^3 and not below ``accel_psd_m2ps3``.
        gate_probability: the probability that a true detection falls within the gate, in
            [0.5, 1 - 1e-12].
        initial_speed_sd_mps: the velocity standard deviation of a new track (per axis), in
            [0.01, 10] m/s.
        confirm_hits, confirm_window: M and N of the M-of-N confirmation, 1 <= M <= N <= 100.
        max_coast_s: a track not detected for longer than this is deleted, in [0, 60] s.
        max_absent_scans: a confirmed track is deleted sooner, after this many consecutive scans
            in which its predicted disc was in plain view and not there, in [1, 1000].
    """

    range_sd_m: float = 0.02
    angular_resolution_rad: float = 2.0 * math.pi / 360.0
    static_tolerance_m: float = 0.1
    breakpoint_incidence_rad: float = math.radians(10.0)
    min_points: int = 3
    min_radius_m: float = 0.05
    max_radius_m: float = 0.4
    default_radius_m: float = 0.2
    radius_sd_m: float = 0.05
    min_measurement_sd_m: float = 0.005
    accel_psd_m2ps3: float = 0.25
    maneuver_psd_m2ps3: float = 30.0
    gate_probability: float = 0.9999
    initial_speed_sd_mps: float = 1.5
    confirm_hits: int = 3
    confirm_window: int = 5
    max_coast_s: float = 2.0
    max_absent_scans: int = 3

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            lo, hi = CONFIG_RANGES[f.name]
            if f.name in _INT_FIELDS:
                is_int = isinstance(value, int | np.integer) and not isinstance(value, bool)
                if not is_int or not lo <= value <= hi:
                    raise InvalidParameterError(
                        f"tracker {f.name} must be an integer in [{lo:g}, {hi:g}], got {shorten(value)}")
                object.__setattr__(self, f.name, int(value))
            else:
                object.__setattr__(self, f.name, check_range(f"tracker {f.name}", value, lo, hi))
        if self.min_radius_m > self.max_radius_m:
            raise InvalidParameterError(f"tracker min_radius_m ({self.min_radius_m:g}) exceeds max_radius_m "
                                        f"({self.max_radius_m:g})")
        if not self.min_radius_m <= self.default_radius_m <= self.max_radius_m:
            raise InvalidParameterError(
                f"tracker default_radius_m must be in [min_radius_m, max_radius_m] = "
                f"[{self.min_radius_m:g}, {self.max_radius_m:g}], got {self.default_radius_m:g}")
        if 0.0 < self.maneuver_psd_m2ps3 < self.accel_psd_m2ps3:
            raise InvalidParameterError(
                f"tracker maneuver_psd_m2ps3 ({self.maneuver_psd_m2ps3:g}) must be 0 or at least "
                f"accel_psd_m2ps3 ({self.accel_psd_m2ps3:g})")
        if self.confirm_hits > self.confirm_window:
            raise InvalidParameterError(f"tracker confirm_hits ({self.confirm_hits}) exceeds confirm_window "
                                        f"({self.confirm_window})")
        if self.breakpoint_incidence_rad <= 1.5 * self.angular_resolution_rad:
            raise InvalidParameterError(
                f"tracker breakpoint_incidence_rad must exceed 1.5 x angular_resolution_rad "
                f"({1.5 * self.angular_resolution_rad:g}), got {self.breakpoint_incidence_rad:g}")

    @property
    def gate(self) -> float:
        """The chi-square gate on the squared Mahalanobis distance (2 degrees of freedom).

        >>> round(TrackerConfig(gate_probability=0.99).gate, 4)
        9.2103
        """
        return -2.0 * math.log1p(-self.gate_probability)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Detections:
    """The discs found in one scan (:func:`detect`); arrays read-only.

    Attributes:
        centres_xy_m: ``(k, 2)`` fitted centres.
        radii_m: ``(k,)`` radius estimates (the default radius where an edge is occluded).
        radius_reliable: ``(k,)`` bool, both edges seen clear (the radius is a measurement).
        n_points: ``(k,)`` returns in each cluster.
        covariances_m2: ``(k, 2, 2)`` the centres' measurement covariances.
        radius_var_m2: ``(k,)`` the variance of the radius estimate (included in the covariance).
        mover_mask: ``(n,)`` bool per return: a mover candidate (the map does not explain it).
        labels: ``(n,)`` int per return: the detection it belongs to, -1 none.
    """

    centres_xy_m: np.ndarray
    radii_m: np.ndarray
    radius_reliable: np.ndarray
    n_points: np.ndarray
    covariances_m2: np.ndarray
    radius_var_m2: np.ndarray
    mover_mask: np.ndarray
    labels: np.ndarray

    def __len__(self) -> int:
        return len(self.radii_m)


def _check_points(points_xy_m) -> np.ndarray:
    try:
        p = np.asarray(points_xy_m, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"points_xy_m must be numeric (k, 2), got {shorten(points_xy_m)}") from None
    if p.size == 0:
        return np.zeros((0, 2))
    if p.ndim != 2 or p.shape[1] != 2:
        raise InvalidParameterError(f"points_xy_m must have shape (k, 2), got {p.shape}")
    if not np.isfinite(p).all():
        bad = int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0])
        raise InvalidParameterError(f"points_xy_m must be finite; row {bad} is {p[bad].tolist()}")
    return np.ascontiguousarray(p)


def _check_xy(name: str, xy) -> tuple[float, float]:
    try:
        arr = np.asarray(xy, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be an (x, y) pair, got {shorten(xy)}") from None
    if arr.shape != (2,):
        raise InvalidParameterError(f"{name} must be an (x, y) pair, got shape {arr.shape}")
    return check_finite(f"{name} x", arr[0]), check_finite(f"{name} y", arr[1])


def detect(points_xy_m, origin_xy_m, grid: GridMap, config: TrackerConfig | None = None,
           explained=None) -> Detections:
    """The mover discs in one scan's returns (steps 1-4 of the module docstring).

    Parameters
    ----------
    points_xy_m : array-like, (k, 2)
        The world points of the scan's valid returns, **in scan order** (increasing or decreasing
        bearing, as the beams were cast; a full circle may start anywhere). Dropped beams and
        beams that hit nothing are simply absent.
    origin_xy_m : (x, y)
        The sensor's position in the world (the pose estimate's).
    grid : GridMap
        The static map.
    config : TrackerConfig, optional
        Default ``TrackerConfig()``.
    explained : array-like of bool, (k,), optional
        Returns already explained by something else (never mover candidates; still occluders).

    Returns
    -------
    Detections

    Raises
    ------
    homenav.errors.InvalidParameterError
        Points not of shape (k, 2) or not finite, an origin not a finite pair, ``explained`` of the
        wrong shape or kind, a grid not a GridMap.

    Examples
    --------
    >>> from homenav.maps import GridMap
    >>> occ = np.zeros((40, 40), dtype=bool); occ[:, 35:] = True     # a wall at x >= 3.5 m
    >>> grid = GridMap(occ, 0.1)
    >>> ang = np.radians(np.arange(-40.0, 41.0))
    >>> wall = np.stack([3.5 * np.ones_like(ang), 2.0 + 3.5 * np.tan(ang)], axis=1)  # origin (0, 2)
    >>> len(detect(wall, (0.0, 2.0), grid))                           # the wall explains all
    0
    """
    cfg = TrackerConfig() if config is None else config
    return _detect(points_xy_m, origin_xy_m, grid, cfg, explained)[0]


def _detect(points_xy_m, origin_xy_m, grid: GridMap, cfg: TrackerConfig,
            explained) -> tuple[Detections, np.ndarray]:
    if not isinstance(grid, GridMap):
        raise InvalidParameterError(f"grid must be a GridMap, got {type(grid).__name__}")
    pts = _check_points(points_xy_m)
    ox, oy = _check_xy("origin_xy_m", origin_xy_m)
    n = len(pts)
    if explained is None:
        known = np.zeros(n, dtype=bool)
    else:
        known = np.asarray(explained)
        if known.dtype != bool or known.shape != (n,):
            raise InvalidParameterError(f"explained must be a bool array of shape ({n},), got "
                                        f"{known.dtype} {known.shape}")
    if n == 0:
        cand = np.zeros(0, dtype=bool)
    else:
        cand = (static_clearance_many(grid, pts) > cfg.static_tolerance_m) & ~known
    out = np.empty((n, _k.N_FEATURES))
    labels = np.empty(n, dtype=np.int64)
    m = 0
    if cand.any():
        m = _k.detect_kernel(pts, ox, oy, cand, cfg.angular_resolution_rad, cfg.range_sd_m,
                             cfg.breakpoint_incidence_rad, cfg.min_points, cfg.min_radius_m, cfg.max_radius_m,
                             cfg.default_radius_m, cfg.radius_sd_m, cfg.min_measurement_sd_m, out, labels)
    else:
        labels.fill(-1)
    rows = out[:m]
    cov = np.empty((m, 2, 2))
    cov[:, 0, 0] = rows[:, _k.D_RXX]
    cov[:, 0, 1] = cov[:, 1, 0] = rows[:, _k.D_RXY]
    cov[:, 1, 1] = rows[:, _k.D_RYY]
    det = Detections(
        _frozen(np.ascontiguousarray(rows[:, _k.D_X:_k.D_Y + 1])), _frozen(rows[:, _k.D_R].copy()),
        _frozen(rows[:, _k.D_RELIABLE] > 0.5), _frozen(rows[:, _k.D_N].astype(np.int64)), _frozen(cov),
        _frozen(rows[:, _k.D_VAR_R].copy()), _frozen(cand), _frozen(labels))
    return det, pts


@dataclass(frozen=True, eq=False)
class Tracks:
    """The tracker's tracks after one scan (:meth:`Tracker.update`); arrays read-only, one row per
    track, confirmed and tentative.

    Attributes:
        time_s: the scan's time.
        ids: ``(n,)`` int64, the confirmed tracks' ids (stable over the tracker's life); -1 for a
            tentative track.
        confirmed: ``(n,)`` bool.
        positions_xy_m, velocities_xy_mps: ``(n, 2)`` the filter's estimates.
        radii_m: ``(n,)`` estimated radius, or the configured default.
        position_cov_m2: ``(n, 2, 2)`` covariance of the position estimate.
        velocity_cov_m2ps2: ``(n, 2, 2)`` covariance of the velocity estimate.
        state_cov: ``(n, 4, 4)`` the whole state's covariance (x, y, vx, vy; SI units).
        unseen_s: ``(n,)`` time since the track's last detection (0: detected in this scan;
            positive: coasting).
        hits: ``(n,)`` detections the track has had.
        detections: the scan's :class:`Detections`.
    """

    time_s: float
    ids: np.ndarray
    confirmed: np.ndarray
    positions_xy_m: np.ndarray
    velocities_xy_mps: np.ndarray
    radii_m: np.ndarray
    position_cov_m2: np.ndarray
    velocity_cov_m2ps2: np.ndarray
    state_cov: np.ndarray
    unseen_s: np.ndarray
    hits: np.ndarray
    detections: Detections = field(repr=False)

    def __len__(self) -> int:
        return len(self.ids)

    def snapshot(self) -> ObstacleSnapshot:
        """The confirmed tracks as the navigation stack reads movers (ids = track ids).

        >>> g = GridMap(np.zeros((3, 3), bool))
        >>> Tracker().update(np.zeros((0, 2)), (0.0, 0.0), 0.0, g).snapshot().ids
        array([], dtype=int64)
        """
        c = self.confirmed
        return ObstacleSnapshot(self.positions_xy_m[c], self.velocities_xy_mps[c], self.radii_m[c],
                                self.ids[c])


def _gnn(x: np.ndarray, P: np.ndarray, det: Detections, gate: float,
         among: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Global nearest neighbour of tracks ``(x, P)`` and detections (``among`` of them): the
    assignment of least total ``d^2 + ln det S`` over pairs within the gate; (track rows,
    detection indices)."""
    z, R = det.centres_xy_m, det.covariances_m2
    if among is not None:
        z, R = np.ascontiguousarray(z[among]), np.ascontiguousarray(R[among])
    d2 = np.empty((len(x), len(z)))
    logdet = np.empty((len(x), len(z)))
    _k.gate_kernel(x, P, z, R, d2, logdet)
    ok = d2 <= gate
    if not ok.any():
        none = np.zeros(0, dtype=np.int64)
        return none, none
    rows, cols = linear_sum_assignment(np.where(ok, d2 + logdet, _NOT_GATED))
    good = ok[rows, cols]
    rows, cols = rows[good].astype(np.int64), cols[good].astype(np.int64)
    return rows, (cols if among is None else among[cols].astype(np.int64))


@dataclass
class _Track:
    id: int
    born_s: float
    last_hit_s: float
    hits: int = 1
    misses: int = 0
    absent: int = 0  # consecutive scans its predicted disc was in plain view and not there
    radius_mean_m: float = 0.0
    radius_var_m2: float = 0.0  # the mean variance of the radius measurements averaged
    radius_count: int = 0

    def add_radius(self, r: float, var: float) -> None:
        self.radius_count = min(self.radius_count + 1, _RADIUS_MEMORY)
        self.radius_mean_m += (r - self.radius_mean_m) / self.radius_count
        self.radius_var_m2 += (var - self.radius_var_m2) / self.radius_count


#: a track's radius is the running mean of its last this many reliable radius measurements
_RADIUS_MEMORY = 30


class Tracker:
    """Multi-target tracker of disc movers from range scans (module docstring).

    Parameters
    ----------
    config : TrackerConfig, optional
        Default ``TrackerConfig()``.

    Examples
    --------
    >>> tr = Tracker(TrackerConfig(max_coast_s=1.0))
    >>> tr.config.max_coast_s, len(tr.update(np.zeros((0, 2)), (0, 0), 0.0, GridMap(np.zeros((2, 2), bool))))
    (1.0, 0)
    """

    def __init__(self, config: TrackerConfig | None = None):
        if config is not None and not isinstance(config, TrackerConfig):
            raise InvalidParameterError(f"config must be a TrackerConfig, got {type(config).__name__}")
        self.config = TrackerConfig() if config is None else config
        self.reset()

    def reset(self) -> None:
        """Forget every track and the time (the next id is 0 again)."""
        self._x = np.zeros((0, 4))
        self._P = np.zeros((0, 4, 4))
        self._meta: list[_Track] = []
        self._t: float | None = None
        self._next_id = 0

    def update(self, points_xy_m, origin_xy_m, t_s: float, grid: GridMap, explained=None) -> Tracks:
        """Predict every track to ``t_s``, associate this scan's detections, update, manage tracks.

        Parameters
        ----------
        points_xy_m, origin_xy_m, grid, explained
            As :func:`detect` (the returns in scan order).
        t_s : float
            The scan's time; strictly after the previous call's.

        Returns
        -------
        Tracks
            Every track after this scan (``Tracks.snapshot()``: the confirmed ones as movers).

        Raises
        ------
        homenav.errors.InvalidParameterError
            A time not after the previous one or not finite, or bad points (:func:`detect`).

        Examples
        --------
        >>> g = GridMap(np.zeros((4, 4), bool))
        >>> tr = Tracker(); _ = tr.update(np.zeros((0, 2)), (0, 0), 1.0, g)
        >>> tr.update(np.zeros((0, 2)), (0, 0), 1.0, g)
        Traceback (most recent call last):
        ...
        homenav.errors.InvalidParameterError: tracker t_s must increase: got 1.0 after 1.0
        """
        t = check_finite("tracker t_s", t_s)
        if self._t is not None and not t > self._t:
            raise InvalidParameterError(f"tracker t_s must increase: got {t!r} after {self._t!r}")
        cfg = self.config
        det, pts = _detect(points_xy_m, origin_xy_m, grid, cfg, explained)
        if self._t is not None and self._meta:
            _k.predict_kernel(self._x, self._P, t - self._t, cfg.accel_psd_m2ps3)
        rows, cols = self._associate(det, 0.0 if self._t is None else t - self._t)
        if len(rows):
            z, R = self._measurements(det, pts, rows, cols)
            _k.update_kernel(self._x, self._P, rows, z, R)
        hit = np.zeros(len(self._meta), dtype=bool)
        hit[rows] = True
        for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
            tr = self._meta[r]
            tr.hits += 1
            tr.last_hit_s = t
            if det.radius_reliable[c]:
                tr.add_radius(float(det.radii_m[c]), float(det.radius_var_m2[c]))
        keep = np.ones(len(self._meta), dtype=bool)
        max_misses = cfg.confirm_window - cfg.confirm_hits
        polar = None
        for i, tr in enumerate(self._meta):
            if hit[i]:
                tr.absent = 0
                continue
            tr.misses += tr.id < 0
            if tr.id >= 0:
                if polar is None:
                    rel = pts - np.asarray(origin_xy_m, dtype=np.float64)
                    polar = np.hypot(rel[:, 0], rel[:, 1]), np.arctan2(rel[:, 1], rel[:, 0])
                tr.absent = tr.absent + 1 if self._in_plain_view(i, origin_xy_m, *polar) else 0
            if (tr.id < 0 and tr.misses > max_misses) or t - tr.last_hit_s > cfg.max_coast_s + 1e-9 \
                    or tr.absent >= cfg.max_absent_scans:
                keep[i] = False
        if not keep.all():
            self._x = self._x[keep]
            self._P = self._P[keep]
            self._meta = [tr for tr, k in zip(self._meta, keep.tolist(), strict=True) if k]
        free = np.ones(len(det), dtype=bool)
        free[cols] = False
        if free.any():
            self._births(det, np.flatnonzero(free), t)
        for tr in self._meta:
            if tr.id < 0 and tr.hits >= cfg.confirm_hits:
                tr.id = self._next_id
                self._next_id += 1
        self._t = t
        return self._output(det, t)

    def _associate(self, det: Detections, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """GNN over the gated pairs; then the tracks left without a detection try the detections
        left over under the maneuver noise (whose predicted covariance they then keep)."""
        none = np.zeros(0, dtype=np.int64)
        if not self._meta or not len(det):
            return none, none
        rows, cols = _gnn(self._x, self._P, det, self.config.gate)
        q_man = self.config.maneuver_psd_m2ps3
        if q_man > 0.0 and dt > 0.0 and len(rows) < min(len(self._meta), len(det)):
            lost = np.setdiff1d(np.arange(len(self._meta)), rows)
            left = np.setdiff1d(np.arange(len(det)), cols)
            P_man = self._P[lost] + _k.process_noise(dt, q_man)
            r2, c2 = _gnn(self._x[lost], P_man, det, self.config.gate, left)
            if len(r2):
                self._P[lost[r2]] = P_man[r2]
                rows = np.concatenate([rows, lost[r2]])
                cols = np.concatenate([cols, c2])
        return rows, cols

    def _measurements(self, det: Detections, pts: np.ndarray, rows: np.ndarray,
                      cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The assigned detections' centres and covariances, refitted with their track's radius
        where the track has measured one (its mean over scans averages out the beam quantisation
        that one scan's width estimate carries)."""
        z = np.ascontiguousarray(det.centres_xy_m[cols])
        R = np.ascontiguousarray(det.covariances_m2[cols])
        known = [m for m, r in enumerate(rows.tolist()) if self._meta[r].radius_count]
        if known:
            tracks = [self._meta[rows[m]] for m in known]
            out = np.empty((len(known), 5))
            _k.refit_kernel(pts, det.labels, cols[known], z[known],
                            np.array([tr.radius_mean_m for tr in tracks]),
                            np.array([tr.radius_var_m2 / tr.radius_count for tr in tracks]),
                            self.config.range_sd_m, self.config.min_measurement_sd_m, out)
            z[known] = out[:, :2]
            R[known, 0, 0] = out[:, 2]
            R[known, 0, 1] = R[known, 1, 0] = out[:, 3]
            R[known, 1, 1] = out[:, 4]
        return z, R

    def _births(self, det: Detections, free: np.ndarray, t: float) -> None:
        cfg = self.config
        pos = [self._x[i, :2] for i in range(len(self._meta))]
        rad = [self._radius(tr) for tr in self._meta]
        xs, Ps = [], []
        for j in free.tolist():
            c = det.centres_xy_m[j]
            r = float(det.radii_m[j])
            if any(math.hypot(c[0] - p[0], c[1] - p[1]) < r + q for p, q in zip(pos, rad, strict=True)):
                continue  # inside a body already tracked: a second detection of it, not a new mover
            x = np.array([c[0], c[1], 0.0, 0.0])
            P = np.zeros((4, 4))
            P[:2, :2] = det.covariances_m2[j]
            P[2, 2] = P[3, 3] = cfg.initial_speed_sd_mps ** 2
            tr = _Track(-1, t, t)
            if det.radius_reliable[j]:
                tr.add_radius(r, float(det.radius_var_m2[j]))
            xs.append(x)
            Ps.append(P)
            self._meta.append(tr)
            pos.append(c)
            rad.append(self._radius(tr))
        if xs:
            self._x = np.concatenate([self._x, np.array(xs)])
            self._P = np.concatenate([self._P, np.array(Ps)])

    def _in_plain_view(self, i: int, origin, rho: np.ndarray, phi: np.ndarray) -> bool:
        """Whether the beams towards track ``i``'s predicted disc all went past its centre: at
        least ``min_points`` returns within its angular half-width, every one farther than the
        centre. A return nearer than that (an occluder, the mover itself undetected) or too few
        returns (dropouts, nothing in range) leave the question open."""
        cx, cy = self._x[i, 0] - float(origin[0]), self._x[i, 1] - float(origin[1])
        depth = math.hypot(cx, cy)
        r = self._radius(self._meta[i])
        if depth <= r:
            return False
        window = np.abs(np.remainder(phi - math.atan2(cy, cx) + math.pi, 2.0 * math.pi) - math.pi) \
            <= math.asin(r / depth)
        return int(window.sum()) >= self.config.min_points and bool((rho[window] > depth).all())

    def _radius(self, tr: _Track) -> float:
        return tr.radius_mean_m if tr.radius_count else self.config.default_radius_m

    def _output(self, det: Detections, t: float) -> Tracks:
        meta = self._meta
        P = self._P.copy()
        return Tracks(
            t,
            _frozen(np.array([tr.id for tr in meta], dtype=np.int64)),
            _frozen(np.array([tr.id >= 0 for tr in meta], dtype=bool)),
            _frozen(self._x[:, :2].copy()),
            _frozen(self._x[:, 2:].copy()),
            _frozen(np.array([self._radius(tr) for tr in meta], dtype=np.float64)),
            _frozen(P[:, :2, :2].copy()),
            _frozen(P[:, 2:, 2:].copy()),
            _frozen(P),
            _frozen(np.array([t - tr.last_hit_s for tr in meta], dtype=np.float64)),
            _frozen(np.array([tr.hits for tr in meta], dtype=np.int64)),
            det,
        )


# ------------------------------------------------------------------ metrics
@dataclass(frozen=True, eq=False)
class TruthStep:
    """The true movers at one step of an episode, for :func:`tracking_quality`.

    Attributes:
        time_s: the step's time.
        positions_xy_m, velocities_xy_mps: ``(m, 2)``.
        ids: ``(m,)`` int, each mover's identity (distinct).
        visible: ``(m,)`` bool, whether the sensor can see the mover (None: all visible).
    """

    time_s: float
    positions_xy_m: np.ndarray
    velocities_xy_mps: np.ndarray
    ids: np.ndarray
    visible: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "time_s", check_finite("truth time_s", self.time_s))
        pos = np.asarray(self.positions_xy_m, dtype=np.float64).reshape(-1, 2)
        vel = np.asarray(self.velocities_xy_mps, dtype=np.float64).reshape(-1, 2)
        ids = np.asarray(self.ids).reshape(-1)
        if not (len(pos) == len(vel) == len(ids)):
            raise InvalidParameterError(f"truth step at {self.time_s:g} s: {len(pos)} positions, {len(vel)} "
                                        f"velocities, {len(ids)} ids")
        if not (np.isfinite(pos).all() and np.isfinite(vel).all()):
            raise InvalidParameterError(f"truth step at {self.time_s:g} s: positions and velocities must be "
                                        "finite")
        if ids.dtype.kind not in "iu" or len(np.unique(ids)) != len(ids):
            raise InvalidParameterError(f"truth step at {self.time_s:g} s: ids must be distinct integers, "
                                        f"got {shorten(ids.tolist())}")
        vis = np.ones(len(ids), dtype=bool) if self.visible is None else np.asarray(self.visible)
        if vis.dtype != bool or vis.shape != (len(ids),):
            raise InvalidParameterError(f"truth step at {self.time_s:g} s: visible must be a bool array of "
                                        f"shape ({len(ids)},)")
        for name, a in (("positions_xy_m", pos), ("velocities_xy_mps", vel), ("ids", ids.astype(np.int64)),
                        ("visible", vis)):
            object.__setattr__(self, name, _frozen(np.array(a)))


@dataclass(frozen=True)
class TrackingQuality:
    """How well a tracker followed the movers of an episode (:func:`tracking_quality`).

    Errors are over the matches of visible movers (NaN without any); the percentile is numpy's
    linear interpolation. Per-minute rates count *events* over ``duration_s``: a missed track is
    a maximal run of steps in which one visible mover has no track, a false track a maximal run of
    steps in which one track matches no mover. ``misses`` / ``false_positives`` count steps
    (CLEAR-MOT's m_t and fp_t summed), ``mota`` = 1 - (misses + false positives + id switches) /
    visible movers, ``motp_m`` the mean position error.
    """

    steps: int
    duration_s: float
    visible: int
    matches: int
    position_error_median_m: float
    position_error_p95_m: float
    velocity_error_median_mps: float
    velocity_error_p95_mps: float
    misses: int
    false_positives: int
    missed_per_min: float
    false_per_min: float
    id_switches: int
    mota: float
    motp_m: float


def _estimate_arrays(est, k: int, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if isinstance(est, Tracks):
        if abs(est.time_s - t) > 1e-6:
            raise InvalidParameterError(
                f"estimates[{k}] is at {est.time_s:g} s but its truth step at {t:g} s")
        est = est.snapshot()
    if not isinstance(est, ObstacleSnapshot):
        raise InvalidParameterError(f"estimates[{k}] must be Tracks or an ObstacleSnapshot, got "
                                    f"{type(est).__name__}")
    ids = est.track_ids
    if len(np.unique(ids)) != len(ids):
        raise InvalidParameterError(f"estimates[{k}]: track ids must be distinct, got {ids.tolist()}")
    return (np.asarray(est.positions_xy_m, dtype=float).reshape(-1, 2),
            np.asarray(est.velocities_xy_mps, dtype=float).reshape(-1, 2), ids)


def _assign(dist: np.ndarray, rows: list[int], cols: list[int], match_m: float) -> list[tuple[int, int]]:
    if not rows or not cols:
        return []
    sub = dist[np.ix_(rows, cols)]
    ok = sub <= match_m
    if not ok.any():
        return []
    r, c = linear_sum_assignment(np.where(ok, sub, _NOT_GATED))
    return [(rows[i], cols[j]) for i, j in zip(r.tolist(), c.tolist(), strict=True) if ok[i, j]]


def tracking_quality(truth: Sequence[TruthStep], estimates: Sequence,
                     match_m: float = 0.5) -> TrackingQuality:
    """CLEAR-MOT measures of a tracker over an episode (Bernardin & Stiefelhagen, "Evaluating
    multiple object tracking performance: the CLEAR MOT metrics", EURASIP J. Image and Video
    Processing 2008:246309).

    Per step the confirmed tracks are matched to the true movers within ``match_m`` (centre
    distance): first every visible mover keeps the track it was last matched to if that track is
    still within ``match_m`` (a correspondence persists, as in CLEAR-MOT), then the remaining
    visible movers and tracks are matched by least total distance (Hungarian), then the remaining
    tracks to the invisible movers. A visible mover matched to another track than at its last
    visible match is an **id switch**; a visible mover without a match is a **miss**; a track
    matched to no mover, visible or not, is a **false positive** (a track coasting on an occluded
    mover is neither right nor wrong). Errors are over the matches of visible movers.
    ``duration_s`` is the span of the step times plus one median step.

    Parameters
    ----------
    truth : sequence of TruthStep
        The true movers per step (at least two steps, times increasing).
    estimates : sequence of Tracks or ObstacleSnapshot
        The tracker's output per step (``Tracks``: its confirmed tracks).
    match_m : float
        The largest centre distance of a match, in (0, 10] m.

    Returns
    -------
    TrackingQuality

    Raises
    ------
    homenav.errors.InvalidParameterError
        Sequences of different lengths or under two steps, times not increasing, a bad ``match_m``.

    Examples
    --------
    >>> truth = [TruthStep(0.1 * k, [(1.0 + 0.1 * k, 0.0)], [(1.0, 0.0)], [7]) for k in range(4)]
    >>> est = [ObstacleSnapshot(np.array([[1.05 + 0.1 * k, 0.0]]), np.array([[0.9, 0.0]]), np.array([0.2]),
    ...                         np.array([3 if k < 2 else 4])) for k in range(4)]
    >>> q = tracking_quality(truth, est)
    >>> round(q.position_error_median_m, 3), round(q.velocity_error_median_mps, 3), q.id_switches
    (0.05, 0.1, 1)
    """
    return _clear_mot(truth, estimates, match_m)[0]


def tracking_errors(truth: Sequence[TruthStep], estimates: Sequence,
                    match_m: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """``(position errors (m), velocity errors (m/s))`` of every match :func:`tracking_quality` makes
    (to pool over episodes). Same arguments and errors.

    >>> truth = [TruthStep(0.1 * k, [(1.0, 0.0)], [(0.0, 0.0)], [1]) for k in range(3)]
    >>> est = [ObstacleSnapshot(np.array([[1.1, 0.0]]), np.zeros((1, 2)), np.array([0.2]), np.array([5]))] * 3
    >>> tracking_errors(truth, est)[0].round(3).tolist()
    [0.1, 0.1, 0.1]
    """
    _, pos, vel = _clear_mot(truth, estimates, match_m)
    return np.array(pos), np.array(vel)


def _clear_mot(truth, estimates, match_m: float) -> tuple[TrackingQuality, list[float], list[float]]:
    match = check_range("match_m", match_m, 1e-9, 10.0)
    truth, estimates = list(truth), list(estimates)
    if len(truth) != len(estimates):
        raise InvalidParameterError(f"{len(truth)} truth steps but {len(estimates)} estimates")
    if len(truth) < 2:
        raise InvalidParameterError(f"tracking_quality needs at least two steps, got {len(truth)}")
    for k, st in enumerate(truth):
        if not isinstance(st, TruthStep):
            raise InvalidParameterError(f"truth[{k}] must be a TruthStep, got {type(st).__name__}")
    times = np.array([st.time_s for st in truth])
    if not (np.diff(times) > 0).all():
        raise InvalidParameterError("truth step times must increase")
    duration = float(times[-1] - times[0] + np.median(np.diff(times)))
    last_match: dict[int, int] = {}  # mover id -> track id at its last visible match
    missing: set[int] = set()  # movers missed at the previous step
    lonely: set[int] = set()  # tracks unmatched at the previous step
    pos_err: list[float] = []
    vel_err: list[float] = []
    visible = misses = fps = switches = miss_events = false_events = 0
    for k, (st, est) in enumerate(zip(truth, estimates, strict=True)):
        e_pos, e_vel, e_ids = _estimate_arrays(est, k, st.time_s)
        dist = np.hypot(st.positions_xy_m[:, None, 0] - e_pos[None, :, 0],
                        st.positions_xy_m[:, None, 1] - e_pos[None, :, 1])
        vis = np.asarray(st.visible).tolist()
        col_of = {int(h): j for j, h in enumerate(e_ids.tolist())}
        pairs: list[tuple[int, int]] = []
        for i, o in enumerate(st.ids.tolist()):
            j = col_of.get(last_match.get(o, -1), -1) if vis[i] else -1
            if j >= 0 and dist[i, j] <= match:
                pairs.append((i, j))
        used_r = {i for i, _ in pairs}
        used_c = {j for _, j in pairs}
        rest_c = [j for j in range(len(e_ids)) if j not in used_c]
        new = _assign(dist, [i for i in range(len(vis)) if vis[i] and i not in used_r], rest_c, match)
        pairs += new
        used_c |= {j for _, j in new}
        hidden = _assign(dist, [i for i in range(len(vis)) if not vis[i]],
                         [j for j in range(len(e_ids)) if j not in used_c], match)
        used_c |= {j for _, j in hidden}
        matched_r = {i for i, _ in pairs}
        for i, j in pairs:
            o, h = int(st.ids[i]), int(e_ids[j])
            if o in last_match and last_match[o] != h:
                switches += 1
            last_match[o] = h
            pos_err.append(float(dist[i, j]))
            vel_err.append(float(np.hypot(*(e_vel[j] - st.velocities_xy_mps[i]))))
        now_missing = {int(st.ids[i]) for i in range(len(vis)) if vis[i] and i not in matched_r}
        now_lonely = {int(e_ids[j]) for j in range(len(e_ids)) if j not in used_c}
        visible += sum(vis)
        misses += len(now_missing)
        fps += len(now_lonely)
        miss_events += len(now_missing - missing)
        false_events += len(now_lonely - lonely)
        missing, lonely = now_missing, now_lonely
    per_min = 60.0 / duration

    def stat(v: list[float], p: float) -> float:
        return float(np.percentile(v, p)) if v else math.nan

    return (TrackingQuality(
        steps=len(truth), duration_s=duration, visible=visible, matches=len(pos_err),
        position_error_median_m=stat(pos_err, 50), position_error_p95_m=stat(pos_err, 95),
        velocity_error_median_mps=stat(vel_err, 50), velocity_error_p95_mps=stat(vel_err, 95),
        misses=misses, false_positives=fps, missed_per_min=miss_events * per_min,
        false_per_min=false_events * per_min, id_switches=switches,
        mota=1.0 - (misses + fps + switches) / visible if visible else math.nan,
        motp_m=float(np.mean(pos_err)) if pos_err else math.nan,
    ), pos_err, vel_err)
