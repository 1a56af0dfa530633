"""A 2-D LiDAR model: exact ray casts made noisy the way a low-cost spinning range finder is.

What it computes: one :class:`Scan` per call, from the sensor's true pose against the *truth* -- a
:class:`~homenav.maps.GridMap` in which everything that stops a beam (the map's walls, unmapped
boxes, closed doors) is occupied -- and the moving obstacles as discs. The exact range of each beam
comes from :func:`homenav.maps.raycast.range_scan` (Amanatides & Woo grid traversal plus closed-form
ray-disc intersections), so a beam stops at the first occupied square, the map edge or a mover: what
lies behind a wall or behind a person is not seen. Then, per beam, independently:

1. with probability ``dropout_prob`` the beam returns nothing, with probability ``spurious_prob``
   (the two exclusive) it returns a spurious short reading, uniform in
   ``[range_min_m, min(true range, range_max_m)]`` (dust, a glint, the robot's own mast); else
2. a hit (true range below ``range_max_m``) is read as ``r + sigma(r) * N(0, 1)`` with
   ``sigma(r) = max(range_sigma_m, range_sigma_fraction * r)``;
3. the reading is rounded to a multiple of ``quantisation_m`` (0: not rounded);
4. a reading outside ``[range_min_m, range_max_m]`` is no return.

**No return is** ``+inf`` (ROS REP 117's convention for "nothing detected"), never NaN; a
:class:`Scan` refuses NaN ranges. The sensor sits at the robot's centre; beam angles are relative
to the robot's heading (``angle_offset_deg`` turns the whole fan).

Noise model and datasheets. A datasheet's "accuracy +-x mm up to y m, +-z % beyond" is read as a
bound holding for about 95 % of readings, i.e. +-2 sigma: ``range_sigma_m = x / 2`` and
``range_sigma_fraction = z / 200``. The rule ``max(absolute, proportional)`` makes the
proportional part take over at ``x / z`` (in units of 100 m), close to the datasheet's break ``y``
for the sensors below; between the two the model's sigma is the larger, never the smaller. Where a
datasheet gives both accuracy (bias included) and precision (repeatability), the random noise
modelled here is the precision. Dropout and spurious rates are not on these datasheets: the
presets' 1 % and 0.1 % are our assumptions for indoor use (dark or shiny surfaces), labelled so.

* ``lds-01`` -- ROBOTIS LDS-01 (Hitachi-LG HLS-LFCD2), TurtleBot3's original sensor. ROBOTIS
  e-Manual, TurtleBot3 appendix "LDS-01": range 120-3,500 mm; precision +-10 mm (120-499 mm),
  +-3.5 % (500-3,500 mm); 300 rpm (5 Hz); 360 deg at 1 deg; distances in whole millimetres.
  Here: sigma 5 mm / 1.75 % (break at 0.29 m), 360 beams, quantised to 1 mm.
* ``lds-02`` -- ROBOTIS LDS-02 (TurtleBot3 since 2022). ROBOTIS e-Manual, TurtleBot3 appendix
  "LDS-02": range 160-8,000 mm; accuracy +-10 mm (160-300 mm), +-3.0 % (300-6,000 mm), +-5 %
  (6-8 m); 5 Hz or above; 360 deg at 1 deg. Here: sigma 5 mm / 1.5 % (break at 0.33 m; beyond 6 m
  the model's 1.5 % is below the datasheet's 2.5 %), 360 beams, 1 mm.
* ``rplidar-a1m8`` -- Slamtec RPLIDAR A1M8, datasheet "RPLIDAR A1 Introduction and Datasheet"
  (rev. 3.0, 2020): range 0.15-12 m (white objects); distance *resolution* < 0.5 mm below 1.5 m,
  < 1 % of the distance over the whole range; 1 deg at the typical 5.5 Hz. The datasheet states
  no accuracy, so the 1 % is taken as the +-2 sigma bound (sigma 0.5 % of the range, at least
  1 mm); the protocol reports quarter millimetres (quantised to 0.25 mm).
* ``ideal`` -- LDS-01's geometry with no noise, dropout, spurious returns or rounding, and no
  minimum range: the exact ranges (what the simulator used before).

Complexity: O(cells crossed + movers) per beam (the ray cast), O(1) per beam for the noise.
:func:`exact_ranges_reference` is a plain-Python ray caster the tests compare the compiled one with.

References: A. Amanatides and A. Woo, "A fast voxel traversal algorithm for ray tracing",
Eurographics 1987; S. Thrun, W. Burgard and D. Fox, *Probabilistic Robotics*, MIT Press 2005,
section 6.3 (the beam model: Gaussian hit noise, random short readings, max-range failures);
ROS REP 117 (informational distance measurements).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from homenav.errors import InvalidParameterError, check_finite, shorten, unknown_name
from homenav.maps.grid import GridMap
from homenav.maps.raycast import beam_angles, range_scan
from homenav.perception._common import as_generator, as_pose, check_count, check_field, check_probability

__all__ = ["LIDAR_PRESETS", "Lidar", "LidarConfig", "Scan", "exact_ranges_reference"]


@dataclass(frozen=True)
class LidarConfig:
    """A 2-D LiDAR's geometry and noise (SI units; angles of the fan in degrees).

    Attributes
    ----------
    fov_deg : float
        Field of view, in (0, 360]; 360 is a full turn without a repeated beam.
    n_beams : int
        Beams per scan, in [1, 4096].
    range_min_m, range_max_m : float
        Readings outside ``[range_min_m, range_max_m]`` are no return; ``range_min_m`` in [0, 1],
        ``range_max_m`` in (0, 100] and above ``range_min_m``.
    rate_hz : float
        Scans per second, in (0, 100] (the caller decides when to scan; :attr:`period_s`).
    range_sigma_m : float
        Absolute part of the Gaussian range noise, in [0, 0.5].
    range_sigma_fraction : float
        Proportional part (sigma per metre of range), in [0, 0.2]; the noise's sigma is
        ``max(range_sigma_m, range_sigma_fraction * r)``.
    dropout_prob, spurious_prob : float
        Per-beam probabilities of no return and of a spurious short return, each in [0, 1], their
        sum at most 1.
    quantisation_m : float
        Readings are rounded to multiples of it, in [0, 0.1]; 0 for none.
    angle_offset_deg : float
        Rotation of the whole fan from the robot's heading, in [-180, 180].
    name : str
        A label (the preset's name).

    Examples
    --------
    >>> c = LidarConfig.preset("lds-01")
    >>> c.n_beams, c.range_max_m, c.period_s
    (360, 3.5, 0.2)
    >>> round(c.sigma_m(2.0), 4)          # 1.75 % of 2 m
    0.035
    >>> LidarConfig(range_sigma_m=-0.01)
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: LidarConfig.range_sigma_m must be in [0, 0.5], got -0.01
    """

    fov_deg: float = 360.0
    n_beams: int = 360
    range_min_m: float = 0.12
    range_max_m: float = 3.5
    rate_hz: float = 5.0
    range_sigma_m: float = 0.0
    range_sigma_fraction: float = 0.0
    dropout_prob: float = 0.0
    spurious_prob: float = 0.0
    quantisation_m: float = 0.0
    angle_offset_deg: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        own = "LidarConfig"
        checks = {
            "fov_deg": (0.0, 360.0, True),
            "range_min_m": (0.0, 1.0, False),
            "range_max_m": (0.0, 100.0, True),
            "rate_hz": (0.0, 100.0, True),
            "range_sigma_m": (0.0, 0.5, False),
            "range_sigma_fraction": (0.0, 0.2, False),
            "quantisation_m": (0.0, 0.1, False),
            "angle_offset_deg": (-180.0, 180.0, False),
        }
        for name, (lo, hi, lo_open) in checks.items():
            value = check_field(own, name, getattr(self, name), lo, hi, lo_open=lo_open)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "n_beams", check_count(own, "n_beams", self.n_beams, 1, 4096))
        for name in ("dropout_prob", "spurious_prob"):
            object.__setattr__(self, name, check_probability(own, name, getattr(self, name)))
        if self.dropout_prob + self.spurious_prob > 1.0:
            raise InvalidParameterError(
                f"{own}.dropout_prob + spurious_prob must be at most 1, got "
                f"{self.dropout_prob:g} + {self.spurious_prob:g}")
        if self.range_max_m <= self.range_min_m:
            raise InvalidParameterError(
                f"{own}.range_max_m ({self.range_max_m:g}) must exceed range_min_m ({self.range_min_m:g})")
        if not isinstance(self.name, str):
            raise InvalidParameterError(f"{own}.name must be a string, got {shorten(self.name)}")

    @property
    def period_s(self) -> float:
        """Time between scans, ``1 / rate_hz``."""
        return 1.0 / self.rate_hz

    def sigma_m(self, range_m: float) -> float:
        """The range noise's standard deviation at ``range_m``."""
        return max(self.range_sigma_m, self.range_sigma_fraction * abs(float(range_m)))

    def beam_angles_rad(self) -> np.ndarray:
        """The beams' angles relative to the robot's heading (a new array)."""
        fan = beam_angles(self.n_beams, math.radians(self.fov_deg))
        return fan + math.radians(self.angle_offset_deg)

    @classmethod
    def preset(cls, name: str, **overrides: object) -> LidarConfig:
        """The preset ``name`` (:data:`LIDAR_PRESETS`), with any field overridden.

        Raises
        ------
        homenav.errors.InvalidParameterError
            An unknown name (the message lists the valid ones) or an invalid override.

        Examples
        --------
        >>> LidarConfig.preset("rplidar-a1m8", n_beams=720).n_beams
        720
        >>> LidarConfig.preset("lds-03")                   # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        homenav.errors.InvalidParameterError: unknown lidar preset 'lds-03'; valid ... names: ideal, ...
        """
        if not isinstance(name, str) or name not in LIDAR_PRESETS:
            raise unknown_name("lidar preset", str(name), LIDAR_PRESETS)
        known = {f.name for f in fields(cls)}
        bad = sorted(set(overrides) - known)
        if bad:
            raise InvalidParameterError(
                f"LidarConfig has no field {bad[0]!r}; fields: {', '.join(sorted(known))}")
        return replace(LIDAR_PRESETS[name], **overrides)  # type: ignore[arg-type]


#: The named LiDAR models (module docstring: sources and how their figures became sigmas).
LIDAR_PRESETS: dict[str, LidarConfig] = {
    "ideal": LidarConfig(range_min_m=0.0, name="ideal"),
    "lds-01": LidarConfig(360.0, 360, 0.12, 3.5, 5.0, 0.005, 0.0175, 0.01, 0.001, 0.001, name="lds-01"),
    "lds-02": LidarConfig(360.0, 360, 0.16, 8.0, 5.0, 0.005, 0.015, 0.01, 0.001, 0.001, name="lds-02"),
    "rplidar-a1m8": LidarConfig(360.0, 360, 0.15, 12.0, 5.5, 0.001, 0.005, 0.01, 0.001, 0.00025,
                                name="rplidar-a1m8"),
}


@dataclass(frozen=True, eq=False)
class Scan:
    """One LiDAR scan: beam angles and ranges at a time.

    Attributes
    ----------
    time_s : float
        When the scan was taken (the whole scan at one instant: no motion within a sweep).
    angles_rad : numpy.ndarray
        ``(n,)`` beam angles relative to the sensor's (the robot's) heading. Read-only.
    ranges_m : numpy.ndarray
        ``(n,)`` ranges; ``+inf`` where a beam returned nothing, else in
        ``[range_min_m, range_max_m]``. Read-only.
    range_min_m, range_max_m : float
        The sensor's limits.

    Examples
    --------
    >>> s = Scan(0.0, np.radians([0.0, 90.0, 180.0]), np.array([1.0, np.inf, 2.0]), 0.1, 3.5)
    >>> s.valid.tolist()
    [True, False, True]
    >>> s.points_xy_m((1.0, 1.0, np.pi / 2)).round(9).tolist()   # facing +y
    [[1.0, 2.0], [1.0, -1.0]]
    """

    time_s: float
    angles_rad: np.ndarray
    ranges_m: np.ndarray
    range_min_m: float
    range_max_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "time_s", check_finite("Scan.time_s", self.time_s))
        a = np.array(self.angles_rad, dtype=np.float64).reshape(-1)
        r = np.array(self.ranges_m, dtype=np.float64).reshape(-1)
        if a.shape != r.shape or len(a) == 0:
            raise InvalidParameterError(
                f"Scan needs as many ranges as angles (at least one), got {len(r)} and {len(a)}")
        if not np.isfinite(a).all():
            raise InvalidParameterError("Scan.angles_rad must be finite")
        lo = check_finite("Scan.range_min_m", self.range_min_m)
        hi = check_finite("Scan.range_max_m", self.range_max_m)
        if not 0.0 <= lo < hi:
            raise InvalidParameterError(f"Scan range limits must satisfy 0 <= min < max, got {lo:g}, {hi:g}")
        fin = np.isfinite(r)
        if np.isnan(r).any() or (r == -np.inf).any():
            raise InvalidParameterError("Scan.ranges_m: no return is +inf, never NaN or -inf")
        if fin.any() and (r[fin].min() < lo or r[fin].max() > hi):
            raise InvalidParameterError(f"Scan.ranges_m must lie in [{lo:g}, {hi:g}] or be +inf")
        a.setflags(write=False)
        r.setflags(write=False)
        object.__setattr__(self, "angles_rad", a)
        object.__setattr__(self, "ranges_m", r)
        object.__setattr__(self, "range_min_m", lo)
        object.__setattr__(self, "range_max_m", hi)

    @property
    def valid(self) -> np.ndarray:
        """``(n,)`` bool: the beams that returned a range."""
        return np.isfinite(self.ranges_m)

    def points_xy_m(self, pose) -> np.ndarray:
        """World points ``(k, 2)`` of the valid returns (in beam order) seen from ``pose``.

        Parameters
        ----------
        pose : (x_m, y_m, theta_rad)
            The sensor's pose: the true one, or an estimate (the points then move with its error).

        Returns
        -------
        numpy.ndarray
            ``(k, 2)`` float64, ``k`` = the number of valid beams.

        Raises
        ------
        homenav.errors.InvalidParameterError
            A pose that is not three finite numbers.
        """
        x, y, th = as_pose(pose)
        ok = self.valid
        r = self.ranges_m[ok]
        a = self.angles_rad[ok] + th
        return np.stack([x + r * np.cos(a), y + r * np.sin(a)], axis=1)


class Lidar:
    """A seeded LiDAR (:class:`LidarConfig`) producing :class:`Scan` objects from the truth.

    Parameters
    ----------
    config : LidarConfig or str
        The model, or a preset name (:data:`LIDAR_PRESETS`).
    rng : numpy.random.Generator or int
        Where every random draw comes from (a seed makes one); the same seed gives the same scans.
    reference : bool
        Cast the rays with the plain-Python :func:`exact_ranges_reference` instead of the compiled
        caster (for the tests and the benchmark; the same ranges, slowly).

    Examples
    --------
    >>> occ = np.zeros((20, 20), dtype=bool); occ[:, 15] = True       # a wall at x = 1.5 m
    >>> lidar = Lidar(LidarConfig.preset("ideal", n_beams=4), rng=0)
    >>> s = lidar.scan(GridMap(occ, 0.1), (0.5, 1.0, 0.0), t_s=0.2)
    >>> s.ranges_m.round(6).tolist()                                   # E, N, W, S
    [1.0, 1.0, 0.5, 1.0]
    >>> float(lidar.scan(GridMap(occ, 0.1), (0.5, 1.0, 0.0), [(1.0, 1.0)], [0.2]).ranges_m[0].round(6))
    0.3
    """

    def __init__(self, config: LidarConfig | str, rng: np.random.Generator | int, reference: bool = False):
        if isinstance(config, str):
            config = LidarConfig.preset(config)
        if not isinstance(config, LidarConfig):
            raise InvalidParameterError(
                f"config must be a LidarConfig or a preset name, got {shorten(config)}")
        self.config = config
        self.rng = as_generator(rng)
        self.reference = bool(reference)
        self._angles = config.beam_angles_rad()
        self._angles.setflags(write=False)

    @property
    def angles_rad(self) -> np.ndarray:
        """The beams' angles relative to the heading (read-only)."""
        return self._angles

    def exact_ranges_m(self, world_grid: GridMap, true_pose, movers_xy_m=None,
                       movers_radii_m=None) -> np.ndarray:
        """The noise-free ranges, capped at ``range_max_m`` (a capped beam hit nothing).

        Arguments as :meth:`scan`. This is the truth a scan's readings are drawn around.
        """
        pose = as_pose(true_pose, "true_pose")
        cast = exact_ranges_reference if self.reference else range_scan
        return cast(world_grid, pose, self._angles, self.config.range_max_m, movers_xy_m, movers_radii_m)

    def scan(self, world_grid: GridMap, true_pose, movers_xy_m=None, movers_radii_m=None,
             t_s: float = 0.0) -> Scan:
        """One scan from ``true_pose`` against the world.

        Parameters
        ----------
        world_grid : GridMap
            The truth: the map plus whatever is not on it (unmapped boxes, closed doors) occupied.
        true_pose : (x_m, y_m, theta_rad)
            The sensor's true pose.
        movers_xy_m, movers_radii_m : array-like, optional
            Moving obstacles as discs: ``(m, 2)`` centres and ``(m,)`` radii (metres).
        t_s : float
            The scan's time stamp.

        Returns
        -------
        Scan
            Ranges ``+inf`` where no return.

        Raises
        ------
        homenav.errors.InvalidParameterError
            A non-finite pose or time, or movers of mismatched shapes.
        """
        return self.read(self.exact_ranges_m(world_grid, true_pose, movers_xy_m, movers_radii_m), t_s)

    def read(self, exact_ranges_m: np.ndarray, t_s: float = 0.0) -> Scan:
        """The scan the sensor reports of the noise-free ranges ``exact_ranges_m``
        (:meth:`exact_ranges_m`): ``scan(...)`` is ``read(exact_ranges_m(...))``, with the same draws.

        >>> lidar = Lidar("ideal", rng=0)
        >>> exact = np.full(len(lidar.angles_rad), 2.0)
        >>> float(lidar.read(exact, 0.5).ranges_m[0])
        2.0
        """
        t = check_finite("t_s", t_s)
        true = np.asarray(exact_ranges_m, dtype=np.float64)
        if true.shape != self._angles.shape:
            raise InvalidParameterError(f"exact_ranges_m must hold {len(self._angles)} ranges, got shape "
                                        f"{true.shape}")
        c = self.config
        n = len(true)
        hit = true < c.range_max_m
        if c.range_sigma_m > 0.0 or c.range_sigma_fraction > 0.0:
            sigma = np.maximum(c.range_sigma_m, c.range_sigma_fraction * true)
            read = true + sigma * self.rng.standard_normal(n)
        else:
            read = true.copy()
        read[~hit] = np.inf
        if c.dropout_prob > 0.0 or c.spurious_prob > 0.0:
            u = self.rng.random(n)
            spurious = (u >= c.dropout_prob) & (u < c.dropout_prob + c.spurious_prob)
            short = c.range_min_m + self.rng.random(n) * (true - c.range_min_m)
            read = np.where(spurious, short, read)
            read[u < c.dropout_prob] = np.inf
        if c.quantisation_m > 0.0:
            read = np.round(read / c.quantisation_m) * c.quantisation_m
        read[(read < c.range_min_m) | (read > c.range_max_m)] = np.inf
        return Scan(t, self._angles, read, c.range_min_m, c.range_max_m)


def exact_ranges_reference(world_grid: GridMap, pose, angles_rad, max_range_m: float, movers_xy_m=None,
                           movers_radii_m=None) -> np.ndarray:
    """Plain-Python reference of the exact ranges (:func:`homenav.maps.raycast.range_scan`).

    Per beam: walk the cells it enters from the origin's cell, in order (Amanatides & Woo), until
    an occupied cell, the map edge or ``max_range_m``; then the nearest entry into a mover disc.
    0 from inside an occupied cell, outside the map or inside a disc.

    Examples
    --------
    >>> occ = np.zeros((10, 10), dtype=bool); occ[:, 7] = True
    >>> exact_ranges_reference(GridMap(occ, 0.1), (0.25, 0.5, 0.0), [0.0, np.pi], 2.0).round(6).tolist()
    [0.45, 0.25]
    """
    x, y, th = as_pose(pose)
    occ = world_grid.occupied
    rows, cols = occ.shape
    res = world_grid.resolution_m
    ox, oy = world_grid.origin_xy_m
    cap = float(max_range_m)
    centres = np.zeros((0, 2)) if movers_xy_m is None else np.asarray(movers_xy_m, dtype=float).reshape(-1, 2)
    radii = np.zeros(0) if movers_radii_m is None else np.asarray(movers_radii_m, dtype=float).reshape(-1)
    fx, fy = (x - ox) / res, (y - oy) / res
    out = []
    for rel in np.asarray(angles_rad, dtype=float).reshape(-1):
        a = float(rel) + th
        dx, dy = math.cos(a), math.sin(a)
        if not (0.0 <= fx < cols and 0.0 <= fy < rows) or occ[rows - 1 - int(fy), int(fx)]:
            out.append(0.0)
            continue
        edge = [cap]
        if dx:
            edge.append(((ox + cols * res if dx > 0 else ox) - x) / dx)
        if dy:
            edge.append(((oy + rows * res if dy > 0 else oy) - y) / dy)
        hit = min(edge)
        cx, cy = int(fx), int(fy)
        sx, sy = (dx > 0) - (dx < 0), (dy > 0) - (dy < 0)
        t_x = ((cx + 1 - fx) if sx > 0 else (cx - fx)) * res / dx if sx else math.inf
        t_y = ((cy + 1 - fy) if sy > 0 else (cy - fy)) * res / dy if sy else math.inf
        while True:
            if t_x < t_y:
                t, cx, t_x = t_x, cx + sx, t_x + res / abs(dx)
            else:
                t, cy, t_y = t_y, cy + sy, t_y + res / abs(dy)
            if t >= hit or not (0 <= cx < cols and 0 <= cy < rows):
                break
            if occ[rows - 1 - cy, cx]:
                hit = t
                break
        r = max(0.0, min(hit, cap))
        for (mx, my), rad in zip(centres, radii, strict=True):
            rx, ry = mx - x, my - y
            c2 = rx * rx + ry * ry - rad * rad
            if c2 <= 0.0:
                r = 0.0
                continue
            b = rx * dx + ry * dy
            if b > 0.0 and b * b - c2 >= 0.0:
                r = min(r, b - math.sqrt(b * b - c2))
        out.append(r)
    return np.array(out)
