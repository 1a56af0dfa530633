"""What a learned policy sees, and how its actions become commands (no Gymnasium needed here).

:class:`Observer` turns the state of an :class:`homenav.sim.episode.Episode` into the observation
of :class:`homenav.gym.HomeNavEnv` (a dict of float32 arrays, all in the **robot frame**: x ahead,
y to the left, metres, m/s, radians):

``robot`` ``(2,)``
    the velocities applied in the last step ``[v_mps, omega_radps]``.
``waypoint`` ``(2,)``
    the tracked waypoint of the global path (the waypoint strategy's choice) ``[x_m, y_m]``.
``goal`` ``(3,)``
    the goal ``[x_m, y_m]`` and the cost-to-go left to it along the planning grid [m].
``scan`` ``(n_beams,)``
    ranges [m], beams evenly over ``fov_rad`` from the heading, capped at ``scan_range_m``: with
    ``sensing: ground-truth`` an exact range sensor (:func:`homenav.maps.raycast.range_scan`:
    occupied squares, the map edge and the movers); with ``sensing: lidar`` the robot's own noisy
    LiDAR scan (:attr:`homenav.sim.episode.Episode.scan`), each beam the nearest LiDAR beam's range
    (no return: ``scan_range_m``).
``movers`` ``(n_movers, 6)``
    the nearest moving obstacles within sensing range, nearest first, one row each
    ``[x_m, y_m, vx_mps, vy_mps, radius_m, present]`` (velocity: the mover's own, rotated into the
    robot frame); rows past the movers seen are zeros with ``present = 0``.
``patch`` ``(patch_cells, patch_cells)`` (only with ``patch_cells > 0``)
    a robot-centred occupancy patch, the robot facing up (row 0 ahead, column 0 to the left),
    cells of ``patch_resolution_m``: 1 occupied or outside the map, 0 free.

Positions are clipped to ``[-position_limit_m, position_limit_m]`` and velocities to the space
bounds, so every observation lies in :meth:`Observer.space`.

Actions (:class:`ActionMap`): ``continuous`` is ``[v_mps, omega_radps]`` in the robot's limits
``[v_min, v_max] x [-omega_max, omega_max]``; an action outside them is **clipped** to them, and
then, as every external command, to the dynamic window (what the robot can reach within one
control period; :meth:`homenav.sim.episode.Episode.step`); a NaN or infinite action is refused
(:class:`homenav.errors.InvalidParameterError`). ``discrete`` is the index of one of the DWA's
samples of the current dynamic window: ``v_samples x omega_samples`` evenly spaced velocities,
v-major (index ``i`` is v sample ``i // omega_samples``, omega sample ``i % omega_samples``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError, check_positive
from homenav.local.robot import RobotConfig
from homenav.local.types import Command
from homenav.maps.raycast import beam_angles, range_scan

__all__ = ["ActionMap", "ObservationConfig", "Observer"]

#: mover velocities beyond this are clipped in the observation [m/s]
MAX_MOVER_SPEED_MPS = 5.0
#: mover radii beyond this are clipped [m]
MAX_MOVER_RADIUS_M = 2.0


@dataclass(frozen=True)
class ObservationConfig:
    """The observation's shape (module docstring).

    Attributes
    ----------
    n_beams : int
        Beams of the range scan.
    fov_rad : float
        Field of view of the scan (``2 pi``: all around).
    scan_range_m : float or None
        Largest range (None: the scenario's sensing range, 3 m by default).
    n_movers : int
        Rows of the ``movers`` array (0: no ``movers`` key).
    patch_cells : int
        Side of the occupancy patch in cells, odd (0: no ``patch`` key).
    patch_resolution_m : float
        Cell size of the patch.
    position_limit_m : float
        Bound of every position in the observation.
    """

    n_beams: int = 36
    fov_rad: float = 2.0 * math.pi
    scan_range_m: float | None = None
    n_movers: int = 4
    patch_cells: int = 0
    patch_resolution_m: float = 0.1
    position_limit_m: float = 100.0

    def __post_init__(self) -> None:
        for key in ("n_beams", "n_movers", "patch_cells"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
                raise InvalidParameterError(f"observation {key} must be a non-negative integer, got {v!r}")
        if self.n_beams < 1:
            raise InvalidParameterError(f"observation n_beams must be >= 1, got {self.n_beams}")
        if self.patch_cells and self.patch_cells % 2 == 0:
            raise InvalidParameterError(f"observation patch_cells must be odd, got {self.patch_cells}")
        beam_angles(self.n_beams, self.fov_rad)  # validates the field of view
        if self.scan_range_m is not None:
            check_positive("observation scan_range_m", self.scan_range_m)
        check_positive("observation patch_resolution_m", self.patch_resolution_m)
        check_positive("observation position_limit_m", self.position_limit_m)


class Observer:
    """Builds observations of one configuration for episodes of one robot (module docstring).

    Parameters
    ----------
    config : ObservationConfig
    robot : RobotConfig
    sensing_range_m : float
        The scenario's sensing range (movers beyond it are not seen; the default scan range).
    """

    def __init__(self, config: ObservationConfig, robot: RobotConfig, sensing_range_m: float):
        self.config = config
        self.robot = robot
        self.sensing_range_m = float(sensing_range_m)
        self.scan_range_m = float(config.scan_range_m or sensing_range_m)
        self.angles = beam_angles(config.n_beams, config.fov_rad)
        self.v_bound = max(robot.v_max_mps, abs(robot.v_min_mps))

    def space(self):
        """The Gymnasium ``Dict`` space of the observations."""
        from gymnasium import spaces

        c, lim = self.config, self.config.position_limit_m
        f32 = np.float32
        sp = {
            "robot": spaces.Box(np.array([-self.v_bound, -self.robot.omega_max_radps], dtype=f32),
                                np.array([self.v_bound, self.robot.omega_max_radps], dtype=f32), dtype=f32),
            "waypoint": spaces.Box(-lim, lim, (2,), dtype=f32),
            "goal": spaces.Box(np.array([-lim, -lim, 0.0], dtype=f32),
                               np.array([lim, lim, 2 * lim], dtype=f32), dtype=f32),
            "scan": spaces.Box(0.0, self.scan_range_m, (c.n_beams,), dtype=f32),
        }
        if c.n_movers:
            vmax, rmax = MAX_MOVER_SPEED_MPS, MAX_MOVER_RADIUS_M
            lo = np.tile(np.array([-lim, -lim, -vmax, -vmax, 0.0, 0.0], dtype=f32), (c.n_movers, 1))
            hi = np.tile(np.array([lim, lim, vmax, vmax, rmax, 1.0], dtype=f32), (c.n_movers, 1))
            sp["movers"] = spaces.Box(lo, hi, dtype=f32)
        if c.patch_cells:
            sp["patch"] = spaces.Box(0.0, 1.0, (c.patch_cells, c.patch_cells), dtype=f32)
        return spaces.Dict(sp)

    def __call__(self, episode) -> dict[str, np.ndarray]:
        """The observation of ``episode`` at its current step (new arrays every call)."""
        c, lim = self.config, self.config.position_limit_m
        obs = episode.observe()
        st = obs.state
        x0, y0 = st.x_m, st.y_m
        cos_t, sin_t = math.cos(st.theta_rad), math.sin(st.theta_rad)

        def clip(v: float, lo: float, hi: float) -> float:
            return lo if v < lo else hi if v > hi else v

        def to_robot(xy) -> tuple[float, float]:
            dx, dy = xy[0] - x0, xy[1] - y0
            return clip(cos_t * dx + sin_t * dy, -lim, lim), clip(-sin_t * dx + cos_t * dy, -lim, lim)

        gd = obs.goal_distance_m if math.isfinite(obs.goal_distance_m) else 2 * lim
        wb = self.robot.omega_max_radps
        f32 = np.float32
        out = {
            "robot": np.array([clip(st.v_mps, -self.v_bound, self.v_bound),
                               clip(st.omega_radps, -wb, wb)], f32),
            "waypoint": np.array(to_robot(obs.waypoint_xy_m), f32),
            "goal": np.array((*to_robot(obs.goal_xy_m), clip(gd, 0.0, 2 * lim)), f32),
        }
        snap = obs.obstacles
        lidar = getattr(episode, "scan", None)
        if lidar is not None:
            scan = self._resample(lidar)
        else:
            scan = range_scan(episode.grid, (x0, y0, st.theta_rad), self.angles, self.scan_range_m,
                              snap.positions_xy_m, snap.radii_m)
        out["scan"] = scan.astype(f32)
        if c.n_movers:
            movers = np.zeros((c.n_movers, 6), dtype=f32)
            if len(snap):
                rows = []
                for p, v, r in zip(np.asarray(snap.positions_xy_m, dtype=float).reshape(-1, 2),
                                   np.asarray(snap.velocities_xy_mps, dtype=float).reshape(-1, 2),
                                   np.asarray(snap.radii_m, dtype=float).reshape(-1), strict=True):
                    px, py = to_robot(p)
                    vm = MAX_MOVER_SPEED_MPS
                    rows.append((math.hypot(p[0] - x0, p[1] - y0) - r, px, py,
                                 clip(cos_t * v[0] + sin_t * v[1], -vm, vm),
                                 clip(-sin_t * v[0] + cos_t * v[1], -vm, vm),
                                 clip(r, 0.0, MAX_MOVER_RADIUS_M)))
                rows.sort(key=lambda row: row[0])  # nearest surface first (stable for ties)
                for i, row in enumerate(rows[: c.n_movers]):
                    movers[i] = (*row[1:], 1.0)
            out["movers"] = movers
        if c.patch_cells:
            out["patch"] = self._patch(getattr(episode, "known_grid", episode.grid), x0, y0, cos_t, sin_t)
        return out

    def _resample(self, lidar) -> np.ndarray:
        """The LiDAR scan at the observation's beams: each the range of the nearest LiDAR beam
        (angles compared on the circle), no return as the cap."""
        a = np.asarray(lidar.angles_rad, dtype=float)
        key = (len(a), float(a[0]), float(a[-1]))
        if getattr(self, "_beam_key", None) != key:  # the same LiDAR every step: map its beams once
            d = np.abs(np.angle(np.exp(1j * (self.angles[:, None] - a[None, :]))))
            self._beam_key, self._beam_of = key, np.argmin(d, axis=1)
        r = np.asarray(lidar.ranges_m, dtype=float)[self._beam_of]
        return np.minimum(np.where(np.isfinite(r), r, self.scan_range_m), self.scan_range_m)

    def _patch(self, grid, x: float, y: float, cos_t: float, sin_t: float) -> np.ndarray:
        n, res = self.config.patch_cells, self.config.patch_resolution_m
        half = n // 2
        ahead = (half - np.arange(n)) * res  # row 0 ahead
        left = (half - np.arange(n)) * res  # column 0 to the left
        fx, fy = np.meshgrid(ahead, left, indexing="ij")
        wx = x + cos_t * fx - sin_t * fy
        wy = y + sin_t * fx + cos_t * fy
        cells = grid.world_to_cell(np.stack([wx, wy], axis=-1))
        r, col = cells[..., 0], cells[..., 1]
        inside = (r >= 0) & (r < grid.rows) & (col >= 0) & (col < grid.cols)
        occ = np.ones((n, n), dtype=bool)
        occ[inside] = grid.occupied[r[inside], col[inside]]
        return occ.astype(np.float32)


class ActionMap:
    """Actions to commands and back (module docstring: ``continuous`` or ``discrete``).

    Parameters
    ----------
    robot : RobotConfig
    kind : {"continuous", "discrete"}
    discrete_samples : (int, int)
        ``(v_samples, omega_samples)`` of the discrete space.
    """

    KINDS = ("continuous", "discrete")

    def __init__(self, robot: RobotConfig, kind: str = "continuous",
                 discrete_samples: tuple[int, int] = (11, 21)):
        if kind not in self.KINDS:
            raise InvalidParameterError(f"unknown action kind {kind!r}; valid: {', '.join(self.KINDS)}")
        try:
            nv, nw = (int(v) for v in discrete_samples)
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"discrete_samples must be (v_samples, omega_samples), got {discrete_samples!r}") from None
        if nv < 1 or nw < 1:
            raise InvalidParameterError(f"discrete_samples must be positive, got {discrete_samples!r}")
        self.robot, self.kind, self.v_samples, self.omega_samples = robot, kind, nv, nw

    def space(self):
        """The Gymnasium action space."""
        from gymnasium import spaces

        r = self.robot
        if self.kind == "discrete":
            return spaces.Discrete(self.v_samples * self.omega_samples)
        return spaces.Box(np.array([r.v_min_mps, -r.omega_max_radps]),
                          np.array([r.v_max_mps, r.omega_max_radps]), dtype=np.float64)

    def _samples(self, state) -> tuple[np.ndarray, np.ndarray]:
        from homenav.local.trajectories import dynamic_window, sample_axis

        v_lo, v_hi, w_lo, w_hi = dynamic_window(self.robot, state)
        return sample_axis(v_lo, v_hi, self.v_samples), sample_axis(w_lo, w_hi, self.omega_samples)

    def command(self, action, state) -> tuple[float, float]:
        """The ``(v, omega)`` of ``action`` for a robot in ``state`` (continuous: clipped to the limits).

        Raises
        ------
        homenav.errors.InvalidParameterError
            Not a number pair / not a valid index, or not finite.
        """
        r = self.robot
        if self.kind == "discrete":
            a = np.asarray(action)
            if a.size != 1 or not np.issubdtype(a.dtype, np.integer):
                raise InvalidParameterError(f"a discrete action is one integer index, got {action!r}")
            i = int(a.reshape(-1)[0])
            n = self.v_samples * self.omega_samples
            if not 0 <= i < n:
                raise InvalidParameterError(f"discrete action {i} is outside 0 .. {n - 1}")
            vs, ws = self._samples(state)
            return float(vs[min(i // self.omega_samples, len(vs) - 1)]), float(ws[min(i % self.omega_samples,
                                                                                      len(ws) - 1)])
        try:
            a = np.asarray(action, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"a continuous action is [v_mps, omega_radps], got {action!r}") from None
        if a.size != 2:
            raise InvalidParameterError(f"a continuous action is [v_mps, omega_radps], got {action!r}")
        if not np.isfinite(a).all():
            raise InvalidParameterError(f"action must be finite, got {a.tolist()}")
        return (float(min(max(a[0], r.v_min_mps), r.v_max_mps)),
                float(min(max(a[1], -r.omega_max_radps), r.omega_max_radps)))

    def action(self, command: Command | tuple[float, float], state):
        """The action closest to ``command`` (continuous: the command itself, clipped to the limits;
        discrete: the sample of the current window nearest to it, speeds scaled by the limits)."""
        v, w = (command.v_mps, command.omega_radps) if isinstance(command, Command) else command
        if self.kind == "continuous":
            return np.array(self.command((v, w), state))
        vs, ws = self._samples(state)
        iv = int(np.argmin(np.abs(vs - v)))
        iw = int(np.argmin(np.abs(ws - w)))
        return int(iv * self.omega_samples + iw)
