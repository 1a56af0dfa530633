"""What the robot knows of the world in an episode: the truth, or what its LiDAR and odometry tell it.

``sensing: ground-truth`` (the paper's setting and the default) hands the navigator the true pose and
every mover within sensing range, exactly, through walls. ``sensing: lidar`` hides the truth:

* **actuation and odometry** -- the base executes the command through the velocity motion model
  (latency, first-order response, the alpha noise: :class:`homenav.perception.odometry.MotionNoise`);
  its wheel encoders read the executed velocities with calibration errors and noise, and dead
  reckoning integrates them into a drifting pose (:class:`~homenav.perception.odometry.Odometry`);
* **the scan** -- every ``1 / rate_hz`` a LiDAR scan from the *true* pose against the *true* world (the
  map plus unmapped objects and closed doors, and the movers as discs), so what is behind a wall or
  a person is not seen (:class:`homenav.perception.lidar.Lidar`);
* **localisation** -- the scan matched against the known map corrects the odometry, as AMCL's
  ``map -> odom`` transform (:class:`homenav.perception.localization.Localizer`), with an uncertainty;
* **movers** -- returns the map does not explain, clustered and tracked by Kalman filters
  (:class:`homenav.perception.tracking.Tracker`): positions, velocities and their covariances,
  predicted from the scan's time to the control step's;
* **the local map** -- a rolling obstacle grid marked and cleared by the scans
  (:class:`homenav.perception.local_grid.LocalGrid`), returns of moving tracks not marked; its cells
  that the map does not have are the marks of the navigator's view of the world
  (:class:`homenav.maps.grid.MarkedGrid`): the DWA checks rollouts against them and a blocked route
  is replanned round them.

The navigator acts on the estimate; collisions and metrics are judged on the truth
(:mod:`homenav.sim.episode`). Everything is seeded from the episode's seed. Cost per control step
with a 360-beam scan: see ``benchmarks/bench_perception.py`` and ``benchmarks/bench_episode.py``.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import numpy as np

from homenav.errors import InvalidParameterError, shorten, unknown_name
from homenav.local.robot import RobotConfig, RobotState, arc_step, wrap_angle
from homenav.local.types import ObstacleSnapshot
from homenav.maps.distance import marks_clearance
from homenav.maps.grid import GridMap
from homenav.perception.lidar import LidarConfig
from homenav.perception.local_grid import LocalGridConfig
from homenav.perception.localization import LocalizerConfig
from homenav.perception.odometry import MotionNoiseConfig
from homenav.perception.tracking import TrackerConfig

if TYPE_CHECKING:
    from homenav.perception.lidar import Scan
    from homenav.perception.tracking import Tracks

#: ``sensing`` modes (module docstring)
SENSING_MODES = ("ground-truth", "lidar")
#: a tracked mover faster than this is a mover: its returns do not mark the local map
MOVING_TRACK_MPS = 0.2
#: returns this close to a moving track's disc belong to it
TRACK_MARGIN_M = 0.1
#: a return this close to a marked cell's square is explained by it (not a mover candidate)
MARK_EXPLAINS_M = 0.05
#: the growth of the position uncertainty per metre driven without a scan-match fix (wheel
#: odometry's error is typically 1-3 % of the distance; the robot assumes the upper end)
DRIFT_STD_PER_M = 0.03
#: ... and of the heading, per metre driven and per radian turned (two wheels' 0.2 % radius errors
#: turn the heading by up to about 0.03 rad a metre on a 16 cm track; the track's 1 % error, 0.01 rad
#: a radian turned)
DRIFT_RAD_PER_M = 0.03
DRIFT_RAD_PER_RAD = 0.01


@dataclass(frozen=True)
class SensingConfig:
    """How the robot senses the world (module docstring).

    Attributes
    ----------
    mode : {"ground-truth", "lidar"}
    lidar : LidarConfig
        The LiDAR (a preset name or a mapping of its fields with an optional ``preset`` in files).
    motion_noise : MotionNoiseConfig
        Actuation and encoder noise (a preset name: ``none``, ``low``, ``typical``).
    localization : bool
        Correct the odometry by matching scans against the map (False: dead reckoning alone).
    localizer : LocalizerConfig
        The scan matcher (a mapping of its fields in files). homenav's default uses a scan from 8
        returns on (the matcher's own default wants 20): where a short-range LiDAR sees one wall,
        matching it against that wall, under the odometry's prior, still fixes the heading and the
        distance to the wall, which is most of dead reckoning's error.
    tracker : TrackerConfig
    local_grid : LocalGridConfig
    pose_margin_sigmas : float
        The robot keeps this many standard deviations of its pose uncertainty as clearance where the
        passage allows it, in [0, 5].
    compensate_latency : bool
        Drive the base through a model of it (its latency and first-order response, known from
        ``motion_noise``): decide each command from the state predicted to when it takes effect --
        the pose integrated over the commands still queued in the base, the velocity the base will
        have then, the movers moved on as tracked -- and send the command that brings the base to
        the chosen velocity in one period (a first-order base gets ``1 / (1 - exp(-dt / tau))``
        times the change). False: decide from the estimate now and send the choice as it is.
    """

    mode: str = "ground-truth"
    lidar: LidarConfig | str = "lds-01"
    motion_noise: MotionNoiseConfig | str = "typical"
    localization: bool = True
    localizer: LocalizerConfig | None = None
    tracker: TrackerConfig | None = None
    local_grid: LocalGridConfig | None = None
    pose_margin_sigmas: float = 2.0
    compensate_latency: bool = True

    def __post_init__(self) -> None:
        from homenav.limits import check_value

        if self.mode not in SENSING_MODES:
            raise unknown_name("sensing mode", str(self.mode), SENSING_MODES)
        object.__setattr__(self, "lidar", _config_of("sensing lidar", self.lidar, LidarConfig))
        object.__setattr__(self, "motion_noise",
                           _config_of("sensing motion_noise", self.motion_noise, MotionNoiseConfig))
        object.__setattr__(self, "tracker", _config_of("sensing tracker", self.tracker, TrackerConfig))
        object.__setattr__(self, "localizer", LocalizerConfig(min_points=8) if self.localizer is None else
                           _config_of("sensing localizer", self.localizer, LocalizerConfig))
        object.__setattr__(self, "local_grid",
                           _config_of("sensing local_grid", self.local_grid, LocalGridConfig))
        for key in ("localization", "compensate_latency"):
            if not isinstance(getattr(self, key), bool):
                raise InvalidParameterError(f"sensing {key} must be true or false, got "
                                            f"{shorten(getattr(self, key))}")
        object.__setattr__(self, "pose_margin_sigmas",
                           check_value("sensing.pose_margin_sigmas", self.pose_margin_sigmas))

    @classmethod
    def coerce(cls, value) -> SensingConfig:
        """From a SensingConfig, a mode name, ``lidar:PRESET``, or a mapping of the fields.

        >>> SensingConfig.coerce("lidar:rplidar-a1m8").lidar.name
        'rplidar-a1m8'
        """
        if isinstance(value, SensingConfig):
            return value
        if isinstance(value, str):
            mode, _, preset = value.partition(":")
            return cls(mode, preset) if preset else cls(mode)
        if isinstance(value, dict):
            names = {f.name for f in dataclasses.fields(cls)}
            bad = [k for k in value if k not in names]
            if bad:
                raise InvalidParameterError(
                    f"sensing has no key {shorten(bad[0])}; valid: {', '.join(sorted(names))}")
            return cls(**value)
        raise InvalidParameterError(f"sensing must be ground-truth, lidar, lidar:PRESET or a mapping, got "
                                    f"{shorten(value)}")

    @property
    def hides_truth(self) -> bool:
        return self.mode != "ground-truth"

    # the parts as their types (each is one after __post_init__)
    @property
    def lidar_config(self) -> LidarConfig:
        return cast(LidarConfig, self.lidar)

    @property
    def motion_config(self) -> MotionNoiseConfig:
        return cast(MotionNoiseConfig, self.motion_noise)

    @property
    def tracker_config(self) -> TrackerConfig:
        return cast(TrackerConfig, self.tracker)

    @property
    def localizer_config(self) -> LocalizerConfig:
        return cast(LocalizerConfig, self.localizer)

    @property
    def local_grid_config(self) -> LocalGridConfig:
        return cast(LocalGridConfig, self.local_grid)


def _config_of(what: str, value, cls):
    """``value`` as a ``cls`` (None: the default; a preset name; a mapping of fields, ``preset`` first)."""
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    has_presets = hasattr(cls, "preset")
    if isinstance(value, str) and has_presets:
        return cls.preset(value)
    if isinstance(value, dict):
        d = dict(value)
        preset = d.pop("preset", None)
        if preset is not None and has_presets:
            return cls.preset(preset, **d)
        try:
            return cls(**d)
        except TypeError as exc:
            raise InvalidParameterError(f"bad {what} fields {shorten(value)}: {exc}") from None
    raise InvalidParameterError(f"{what} must be a preset name or a mapping of fields, got {shorten(value)}")


@dataclass(frozen=True, eq=False)
class Perceived:
    """What the robot knows at one control step.

    Attributes
    ----------
    state : RobotState
        Its pose estimate and the velocities it measures.
    movers : ObstacleSnapshot
        The movers it perceives (the truth within sensing range, or its confirmed tracks).
    view : GridMap or None
        The map it checks rollouts against: the known map, with what its scans saw marked (None:
        the map itself, the world has nothing it lacks).
    pose_std_m : float
        The standard deviation of its position estimate (0 with the truth).
    scan, tracks : the latest scan and tracker output (None with the truth).
    covariances_m2 : (m, 2, 2)
        The position covariances of ``movers`` (zeros with the truth).
    ahead : (RobotState, ObstacleSnapshot) or None
        The robot and the movers predicted to when the command decided now takes effect (the
        base's latency: :attr:`RobotSensing.lead_s`); None: now (no latency).
    """

    state: RobotState
    movers: ObstacleSnapshot
    view: GridMap | None
    pose_std_m: float = 0.0
    scan: Scan | None = None
    tracks: Tracks | None = None
    covariances_m2: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    ahead: tuple[RobotState, ObstacleSnapshot] | None = None

    @property
    def decide_state(self) -> RobotState:
        """The state a command is decided from (``ahead``'s, else ``state``)."""
        return self.state if self.ahead is None else self.ahead[0]

    @property
    def decide_movers(self) -> ObstacleSnapshot:
        return self.movers if self.ahead is None else self.ahead[1]


class RobotSensing:
    """The LiDAR robot's senses over one episode (module docstring).

    Parameters
    ----------
    config : SensingConfig
        With ``mode="lidar"``.
    known_grid : GridMap
        The map the robot has (what it plans and localises on).
    robot : RobotConfig
    start : RobotState
        The true start (known exactly: the odometry starts there).
    seed_seq : numpy.random.SeedSequence
        The episode's sensing stream.
    """

    def __init__(self, config: SensingConfig, known_grid: GridMap, robot: RobotConfig, start: RobotState,
                 seed_seq: np.random.SeedSequence):
        from homenav.perception import (
            Lidar,
            LocalGrid,
            Localizer,
            MotionNoise,
            Odometry,
            Tracker,
            WheelEncoders,
        )

        lidar_ss, motion_ss, encoder_ss = seed_seq.spawn(3)
        self.config = config
        self.grid = known_grid
        self.robot = robot
        lidar, noise, track = config.lidar_config, config.motion_config, config.tracker_config
        self.lidar = Lidar(lidar, np.random.default_rng(lidar_ss))
        self.motion = MotionNoise(noise, np.random.default_rng(motion_ss), robot)
        self.encoders = WheelEncoders(noise, np.random.default_rng(encoder_ss))
        self.odometry = Odometry((start.x_m, start.y_m, start.theta_rad))
        self.localizer = Localizer(known_grid, config.localizer_config) if config.localization else None
        self.tracker = Tracker(dataclasses.replace(
            track, range_sd_m=max(track.range_sd_m, lidar.range_sigma_m),
            angular_resolution_rad=float(np.radians(lidar.fov_deg)) / lidar.n_beams))
        self.local = LocalGrid(known_grid, config.local_grid_config)
        self.scan_every = max(1, int(round(1.0 / (lidar.rate_hz * robot.dt_s))))
        self._measured = (0.0, 0.0)
        k = int(round(noise.latency_s / robot.dt_s)) if config.compensate_latency else 0
        #: how far ahead of the estimate a command is decided from (s): the base's latency
        self.lead_s = k * robot.dt_s
        # the controller's model of its base: the commands queued in it, the velocity it follows
        self._queue: deque[tuple[float, float]] = deque(maxlen=k + 1)
        self._held = (0.0, 0.0)
        self._model = (0.0, 0.0)
        self._base_then = (0.0, 0.0)  # the model's velocity when the command decided now takes effect
        self._gain = -math.expm1(-robot.dt_s / noise.tau_s) if noise.tau_s > 0.0 else 1.0
        self._latency_steps = k
        self._tracks = None
        self._scan = None
        self._view: GridMap = known_grid
        self._pose_std = 0.0
        self._since_fix_m = 0.0
        self._since_fix_rad = 0.0
        self._heading_std = 0.0
        #: per mover in the world at the last scan: enough of its surface was in the beams to track it
        self.visible = np.zeros(0, dtype=bool)

    # ------------------------------------------------------------------ acting
    def actuate(self, true_state: RobotState, v_mps: float, omega_radps: float, dt_s: float) -> RobotState:
        """The true state after commanding ``(v, omega)`` for ``dt_s``; the odometry integrates what
        the encoders read of the executed motion."""
        if self.config.compensate_latency and self._gain < 1.0:
            # the command that brings the base's velocity to the chosen one within the period
            bv, bw = self._base_then
            r = self.robot
            v_mps = min(max(bv + (v_mps - bv) / self._gain, r.v_min_mps), r.v_max_mps)
            w_max = r.omega_max_radps
            omega_radps = min(max(bw + (omega_radps - bw) / self._gain, -w_max), w_max)
        q = self._queue
        q.append((v_mps, omega_radps))
        if len(q) == q.maxlen:
            self._held = q[0]
        g = self._gain
        self._model = (self._model[0] + g * (self._held[0] - self._model[0]),
                       self._model[1] + g * (self._held[1] - self._model[1]))
        nxt, ex = self.motion.step(true_state, v_mps, omega_radps, dt_s)
        v_m, w_m = self.encoders.measure(ex.v_mps, ex.omega_radps)
        self.odometry.update(v_m, w_m, dt_s)
        self._measured = (v_m, w_m)
        self._since_fix_m += abs(v_m) * dt_s
        self._since_fix_rad += abs(w_m) * dt_s
        return nxt

    @property
    def pose_std_m(self) -> float:
        """The standard deviation of the position estimate: the last scan match's, grown with the
        distance ``d`` driven since by :data:`DRIFT_STD_PER_M` per metre and by the heading's
        error carried along it, ``sigma_theta d + DRIFT_RAD_PER_M d^2 / 2`` (dead reckoning alone:
        from 0 at the start)."""
        d = self._since_fix_m
        return self._pose_std + (DRIFT_STD_PER_M + self._heading_std) * d + 0.5 * DRIFT_RAD_PER_M * d * d

    @property
    def heading_std_rad(self) -> float:
        """The standard deviation of the heading estimate, grown as :attr:`pose_std_m` is."""
        return (self._heading_std + DRIFT_RAD_PER_M * self._since_fix_m
                + DRIFT_RAD_PER_RAD * self._since_fix_rad)

    # ------------------------------------------------------------------ sensing
    def perceive(self, k: int, t_s: float, true_state: RobotState, world) -> Perceived:
        """What the robot knows at step ``k`` (a scan is taken every ``scan_every`` steps)."""
        if k % self.scan_every == 0:
            self._scan_now(t_s, true_state, world)
        est = self.estimate_pose()
        # the encoders' noise can read past the limits the base holds the wheels to
        r = self.robot
        v = min(max(self._measured[0], r.v_min_mps), r.v_max_mps)
        w = min(max(self._measured[1], -r.omega_max_radps), r.omega_max_radps)
        state = RobotState(est[0], est[1], est[2], v, w)
        ahead = None
        if self.config.compensate_latency:
            ahead = (self._ahead(state), self._movers_at(t_s + self.lead_s))
        return Perceived(state, self._movers_at(t_s), self._view, self.pose_std_m, self._scan, self._tracks,
                         self._covariances(), ahead)

    def _ahead(self, state: RobotState) -> RobotState:
        """The pose of ``state`` carried through the commands the base has queued (oldest first),
        each under the first-order response, to when the next command takes effect; the velocities
        those of the controller's model of its base (the encoders' noise left out)."""
        r = self.robot
        dt, gain, k = r.dt_s, self._gain, self._latency_steps
        queued = list(self._queue)[1:] if len(self._queue) == self._queue.maxlen else list(self._queue)
        pending = ([(0.0, 0.0)] * (k - len(queued)) + queued)[-k:] if k else []
        x, y, th = state.x_m, state.y_m, state.theta_rad
        v, w = self._model
        for cv, cw in pending:
            v += gain * (cv - v)
            w += gain * (cw - w)
            x, y, th = arc_step(x, y, th, v, w, dt)
        v = min(max(v, r.v_min_mps), r.v_max_mps)
        w = min(max(w, -r.omega_max_radps), r.omega_max_radps)
        self._base_then = (v, w)
        return RobotState(x, y, wrap_angle(th), v, w)

    def estimate_pose(self) -> tuple[float, float, float]:
        """The robot's pose estimate now (the odometry under the localiser's correction)."""
        odom = self.odometry.pose
        return self.localizer.pose(odom) if self.localizer is not None else odom

    def _scan_now(self, t_s: float, true_state: RobotState, world) -> None:
        movers_xy, radii = world.movers_in_world()
        true_pose = (true_state.x_m, true_state.y_m, true_state.theta_rad)
        exact = self.lidar.exact_ranges_m(world.grid, true_pose, movers_xy, radii)
        scan = self.lidar.read(exact, t_s)
        self._scan = scan
        self.visible = movers_seen(exact, self.lidar.angles_rad, true_pose, movers_xy, radii,
                                   self.config.lidar_config.range_max_m, self.tracker.config.min_points)
        if self.localizer is not None:
            loc = self.localizer.update(self.odometry.pose, scan, (self.pose_std_m, self.heading_std_rad))
            if loc.matched:
                self._pose_std = float(math.hypot(loc.std_x_m, loc.std_y_m))
                self._heading_std = float(loc.std_theta_rad)
                self._since_fix_m = self._since_fix_rad = 0.0
        pose = self.estimate_pose()
        points = scan.points_xy_m(pose)
        marks = self._view.marks_xy_m if hasattr(self._view, "marks_xy_m") else np.zeros((0, 2))
        explained = (marks_clearance(points, marks, 0.5 * self.grid.resolution_m) < MARK_EXPLAINS_M
                     if len(marks) and len(points) else None)
        tracks = self.tracker.update(points, pose[:2], t_s, self.grid, explained)
        self._tracks = tracks
        self.local.update(scan, pose, self._moving_returns(points, tracks))
        self._view = self.grid.with_marks(self.local.observed_occupied())

    def _moving_returns(self, points: np.ndarray, tracks) -> np.ndarray | None:
        """Per valid return: it belongs to a moving track (so it does not mark the local map)."""
        if not len(tracks) or not len(points):
            return None
        speed = np.hypot(tracks.velocities_xy_mps[:, 0], tracks.velocities_xy_mps[:, 1])
        moving = speed > MOVING_TRACK_MPS
        if not moving.any():
            return None
        c, r = tracks.positions_xy_m[moving], tracks.radii_m[moving]
        d = np.hypot(points[:, None, 0] - c[None, :, 0], points[:, None, 1] - c[None, :, 1]) - r[None, :]
        return (d < TRACK_MARGIN_M).any(axis=1)

    def _movers_at(self, t_s: float) -> ObstacleSnapshot:
        """The confirmed tracks, predicted at constant velocity from the scan's time to ``t_s``."""
        tr = self._tracks
        if tr is None:
            return ObstacleSnapshot()
        snap = tr.snapshot()
        if not len(snap):
            return snap
        lag = max(0.0, t_s - tr.time_s)
        pos = snap.positions_xy_m + lag * snap.velocities_xy_mps
        c = tr.confirmed
        pcov, vcov = tr.position_cov_m2[c], tr.velocity_cov_m2ps2[c]
        vsd = np.sqrt(0.5 * (vcov[:, 0, 0] + vcov[:, 1, 1]))
        psd = np.sqrt(0.5 * (pcov[:, 0, 0] + pcov[:, 1, 1]))  # at the scan (``age_s`` before now)
        age = lag + np.asarray(tr.unseen_s)[c]
        return ObstacleSnapshot(pos, snap.velocities_xy_mps, snap.radii_m, snap.ids, psd, vsd, age, t_s)

    def _covariances(self) -> np.ndarray:
        tr = self._tracks
        if tr is None:
            return np.zeros((0, 2, 2))
        return tr.position_cov_m2[tr.confirmed]


#: a beam's exact end this close to a disc's surface hit that disc
_ON_SURFACE_M = 1e-3


def movers_seen(exact_ranges_m: np.ndarray, angles_rad: np.ndarray, pose, movers_xy_m: np.ndarray,
                radii_m: np.ndarray, range_max_m: float, min_points: int) -> np.ndarray:
    """Per mover: at least ``min_points`` beams of a noise-free scan end on its disc (the truth of
    which movers a tracker could see; hidden behind a wall, a person or out of range: False).

    >>> a = np.radians(np.arange(0.0, 360.0, 1.0))
    >>> exact = np.full(360, 3.5); exact[[0, 1, 359]] = 0.8      # three beams on a disc 1 m ahead
    >>> movers_seen(exact, a, (0.0, 0.0, 0.0), np.array([[1.0, 0.0], [0.0, 2.0]]), np.array([0.2, 0.2]),
    ...             3.5, 2).tolist()
    [True, False]
    """
    n = len(radii_m)
    if n == 0:
        return np.zeros(0, dtype=bool)
    x, y, th = pose
    hit = exact_ranges_m < range_max_m
    a = angles_rad[hit] + th
    r = exact_ranges_m[hit]
    px, py = x + r * np.cos(a), y + r * np.sin(a)
    d = (np.hypot(px[:, None] - movers_xy_m[None, :, 0], py[:, None] - movers_xy_m[None, :, 1])
         - radii_m[None, :])
    on = np.abs(d) < _ON_SURFACE_M
    return on.sum(axis=0) >= max(1, int(min_points))


class TruthMarks:
    """What the simulator tells a ground-truth robot of the world's changes (unmapped objects,
    closed doors): every cell the map lacks whose centre has come within ``range_m`` of the robot,
    as the movers are (through walls), remembered once seen.

    >>> from homenav.maps.grid import GridMap
    >>> g = GridMap(np.zeros((10, 10), dtype=bool), 0.1)
    >>> occ = g.occupied.copy(); occ[5, 9] = True
    >>> tm = TruthMarks(g, g.with_occupied(occ), 0.3)
    >>> len(tm.view((0.05, 0.95)).marks), len(tm.view((0.75, 0.45)).marks)
    (0, 1)
    """

    def __init__(self, known: GridMap, world: GridMap, range_m: float):
        self.known = known
        extra = np.argwhere(world.occupied & ~known.occupied)
        self._cells = extra
        self._xy = known.cell_to_world(extra).reshape(-1, 2) if len(extra) else np.zeros((0, 2))
        self._seen = np.zeros(len(extra), dtype=bool)
        self._range = float(range_m)
        self._view: GridMap = known.with_marks(np.zeros((0, 2), dtype=np.int64))

    def view(self, xy) -> GridMap:
        """The map with what the robot at ``xy`` knows marked."""
        if len(self._cells):
            near = np.hypot(self._xy[:, 0] - xy[0], self._xy[:, 1] - xy[1]) <= self._range
            if (near & ~self._seen).any():
                self._seen |= near
                self._view = self.known.with_marks(self._cells[self._seen])
        return self._view


@dataclass(frozen=True, eq=False)
class PerceptionLog:
    """What a LiDAR robot perceived over an episode (:attr:`EpisodeResult.perception`).

    Attributes
    ----------
    est_xy_m : (n + 1, 2)
        The pose estimate at each pose of the trajectory (the true one is ``trajectory_xy_m``).
    est_theta_rad, pose_std_m : (n + 1,)
        Its heading and the standard deviation of its position.
    scan_steps : (s,) int
        The control steps at which a scan was taken; ``scan_time_s`` their times.
    angles_rad : (b,)
        The beams' angles relative to the heading; ``ranges_m`` ``(s, b)`` float32 the scans
        (``inf``: no return); ``range_max_m`` the sensor's limit.
    tracks : list of ObstacleSnapshot
        The confirmed tracks after each scan; ``track_cov_m2`` their position covariances ``(m, 2, 2)``.
    truth : list of TruthStep
        The true movers at each scan (``visible``: enough beams ended on them to be tracked).
    marks : list of (k, 2) int arrays
        After each scan, the cells the local grid holds occupied that the map does not have.
    """

    est_xy_m: np.ndarray
    est_theta_rad: np.ndarray
    pose_std_m: np.ndarray
    scan_steps: np.ndarray
    scan_time_s: np.ndarray
    angles_rad: np.ndarray
    ranges_m: np.ndarray
    range_max_m: float
    tracks: list
    track_cov_m2: list
    truth: list
    marks: list

    def pose_error_m(self, trajectory_xy_m: np.ndarray) -> np.ndarray:
        """``(n + 1,)`` the distance between the estimated and the true position."""
        return np.hypot(*(self.est_xy_m - trajectory_xy_m).T)

    def tracking_errors(self, match_m: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity errors of every track matched to a mover at the scans
        (:func:`homenav.perception.tracking.tracking_errors`; empty with under two scans)."""
        from homenav.perception.tracking import tracking_errors

        if len(self.truth) < 2:
            return np.zeros(0), np.zeros(0)
        return tracking_errors(self.truth, self.tracks, match_m)

    def first_marked_s(self, cells) -> float:
        """When the local map first held one of ``cells`` ``(k, 2)`` occupied (NaN: never)."""
        want = {(int(r), int(c)) for r, c in np.asarray(cells, dtype=np.int64).reshape(-1, 2)}
        for t, marks in zip(self.scan_time_s, self.marks, strict=True):
            if any((int(r), int(c)) in want for r, c in marks):
                return float(t)
        return math.nan

    def tracking_quality(self, match_m: float = 0.5):
        """The CLEAR-MOT quality of the tracks at the scans
        (:func:`homenav.perception.tracking.tracking_quality`); None with under two scans."""
        from homenav.perception.tracking import tracking_quality

        if len(self.truth) < 2:
            return None
        return tracking_quality(self.truth, self.tracks, match_m)


class PerceptionRecorder:
    """Collects a :class:`PerceptionLog` over an episode of ``max_steps`` steps."""

    def __init__(self, max_steps: int, sensing: RobotSensing):
        cap = max_steps + 2
        self.sensing = sensing
        self.est = np.zeros((cap, 3))
        self.std = np.zeros(cap)
        self.scan_steps: list[int] = []
        self.ranges: list[np.ndarray] = []
        self.tracks: list = []
        self.cov: list = []
        self.truth: list = []
        self.marks: list = []
        self._last_scan: Scan | None = None

    def record(self, k: int, perceived: Perceived, world) -> None:
        """Step ``k``'s estimate, and the scan if one was taken at it."""
        st = perceived.state
        self.est[k] = st.x_m, st.y_m, st.theta_rad
        self.std[k] = perceived.pose_std_m
        scan = perceived.scan
        if scan is None or scan is self._last_scan:
            return
        from homenav.perception.tracking import TruthStep

        self._last_scan = scan
        self.scan_steps.append(k)
        self.ranges.append(np.asarray(scan.ranges_m, dtype=np.float32))
        tracks = perceived.tracks
        assert tracks is not None  # a scan is always tracked
        self.tracks.append(tracks.snapshot())
        self.cov.append(tracks.position_cov_m2[tracks.confirmed].copy())
        obs = world.obstacles
        act = obs.active
        ids = np.nonzero(act)[0]
        self.truth.append(TruthStep(scan.time_s, obs.positions_xy_m[act], obs.velocities_xy_mps[act], ids,
                                    self.sensing.visible))
        view = perceived.view
        self.marks.append(np.array(getattr(view, "marks", np.zeros((0, 2), dtype=np.int64))))

    def final(self, k: int, perceived_pose: tuple[float, float, float], std_m: float) -> None:
        self.est[k] = perceived_pose
        self.std[k] = std_m

    def log(self, n: int, dt_s: float) -> PerceptionLog:
        """The log of an episode of ``n`` steps."""
        lidar = self.sensing.lidar
        steps = np.array(self.scan_steps, dtype=np.int64)
        beams = len(lidar.angles_rad)
        ranges = np.stack(self.ranges) if self.ranges else np.zeros((0, beams), dtype=np.float32)
        return PerceptionLog(self.est[: n + 1, :2].copy(), self.est[: n + 1, 2].copy(),
                             self.std[: n + 1].copy(), steps, steps * dt_s, np.array(lidar.angles_rad),
                             ranges, float(lidar.config.range_max_m), self.tracks, self.cov, self.truth,
                             self.marks)
