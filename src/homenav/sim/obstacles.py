"""Moving obstacles (SPEC section 7): discs moving between two fixed endpoints.

Each obstacle starts at its ``start_xy_m`` heading to ``end_xy_m``. Its speed is drawn uniformly
from ``[speed_min_mps, speed_max_mps]`` (default [0.5, 1.0] m/s) at t = 0 and redrawn every
``redraw_period_s`` (default 1 s); all draws come from one ``numpy.random.Generator`` so a seed
fixes the whole motion. Readings of the paper's "fixed start and end positions" (``motion``,
:data:`MOTIONS`; the reproduction reports ``shuttle`` and ``one-pass``, docs/readings.md):

* ``"shuttle"`` (SPEC's reading, the default): back and forth, reflecting at either end, for the
  whole episode;
* ``"one-pass"``: from start to end once, then gone: a person crossing the room and leaving it.
  From the instant it reaches its end the obstacle is no longer in the world (:attr:`active`
  False: not perceived, no collision, no clearance; its recorded position stays at the end).
  This is the reading the reproduction reports: the paper's scenario has dynamic obstacles only,
  and a mover left standing at an end point we chose would add a static obstacle it never
  describes;
* ``"one-pass-stay"``: from start to end once, then standing still at the end for the rest of the
  episode (velocity 0, still an obstacle).

The speeds are drawn identically under all three (one draw per obstacle per period, whether it
moves or not), so an episode seed gives the same speeds under each reading until an obstacle arrives.
Motion within a step is exact (piecewise straight with reflections or the stop), O(1) per obstacle
per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError, shorten, unknown_name
from homenav.limits import check_value
from homenav.local.types import ObstacleSnapshot

#: the obstacle motion readings (module docstring); the first is SPEC's and the default
MOTIONS = ("shuttle", "one-pass", "one-pass-stay")


@dataclass(frozen=True)
class ObstacleSpec:
    """One moving obstacle: endpoints (metres), radius and speed range."""

    start_xy_m: tuple[float, float]
    end_xy_m: tuple[float, float]
    radius_m: float = 0.2
    speed_min_mps: float = 0.5
    speed_max_mps: float = 1.0

    def __post_init__(self) -> None:
        # ranges: homenav.limits (a person, a pet, a trolley in a home)
        for name, key in (("start_xy_m", "obstacles[].start"), ("end_xy_m", "obstacles[].end")):
            v = getattr(self, name)
            try:
                if isinstance(v, str) or len(v) != 2:
                    raise TypeError
                pair = (check_value(key, v[0], f"obstacle {name}"),
                        check_value(key, v[1], f"obstacle {name}"))
            except (TypeError, IndexError, KeyError):
                raise InvalidParameterError(
                    f"obstacle {name} must be an (x, y) pair, got {shorten(v)}") from None
            object.__setattr__(self, name, pair)
        object.__setattr__(self, "radius_m", check_value("obstacles[].radius_m", self.radius_m,
                                                         "obstacle radius_m"))
        check_value("obstacles[].speed_mps", self.speed_min_mps, "obstacle speed_min_mps")
        check_value("obstacles[].speed_mps", self.speed_max_mps, "obstacle speed_max_mps")
        if self.speed_max_mps <= 0:
            raise InvalidParameterError(
                f"obstacle speed_max_mps must be > 0, got {shorten(self.speed_max_mps)}")
        if self.speed_min_mps > self.speed_max_mps:
            raise InvalidParameterError(
                f"obstacle speed_min_mps ({self.speed_min_mps}) exceeds speed_max_mps ({self.speed_max_mps})"
            )

    @property
    def length_m(self) -> float:
        return math.hypot(self.end_xy_m[0] - self.start_xy_m[0], self.end_xy_m[1] - self.start_xy_m[1])


class MovingObstacles:
    """The mutable state of a set of moving obstacles during one episode (``motion``: one of
    :data:`MOTIONS`)."""

    def __init__(self, specs: tuple[ObstacleSpec, ...], rng: np.random.Generator,
                 redraw_period_s: float = 1.0, motion: str = "shuttle"):
        if motion not in MOTIONS:
            raise unknown_name("obstacle motion", motion, MOTIONS)
        self.motion = motion
        self.specs = tuple(specs)
        self.redraw_period_s = check_value("obstacle_redraw_period_s", redraw_period_s, "redraw_period_s")
        n = len(self.specs)
        self._rng = rng
        self._a = np.array([s.start_xy_m for s in self.specs], dtype=float).reshape(n, 2)
        self._b = np.array([s.end_xy_m for s in self.specs], dtype=float).reshape(n, 2)
        self._len = np.array([s.length_m for s in self.specs], dtype=float)
        self._lo = np.array([s.speed_min_mps for s in self.specs], dtype=float)
        self._hi = np.array([s.speed_max_mps for s in self.specs], dtype=float)
        self.radii_m = np.array([s.radius_m for s in self.specs], dtype=float)
        self._s = np.zeros(n)  # arc position along a->b
        self._dir = np.ones(n)  # +1 towards b, -1 towards a
        self._stopped = np.zeros(n, dtype=bool)  # one-pass: arrived at the end
        self.t_s = 0.0
        self._next_redraw = 0.0
        self._redraw()

    def _redraw(self) -> None:
        self.speeds_mps = self._lo + (self._hi - self._lo) * self._rng.random(len(self.specs))
        self._next_redraw += self.redraw_period_s

    @property
    def positions_xy_m(self) -> np.ndarray:
        u = np.divide(self._s, self._len, out=np.zeros_like(self._s), where=self._len > 0)
        return self._a + u[:, None] * (self._b - self._a)

    @property
    def active(self) -> np.ndarray:
        """Per obstacle, whether it is in the world now (False once a ``one-pass`` mover has left)."""
        if self.motion == "one-pass":
            return ~self._stopped
        return np.ones(len(self.specs), dtype=bool)

    @property
    def velocities_xy_mps(self) -> np.ndarray:
        d = self._b - self._a
        unit = np.divide(d, self._len[:, None], out=np.zeros_like(d), where=self._len[:, None] > 0)
        moving = np.where(self._stopped, 0.0, self._dir * self.speeds_mps)
        return unit * moving[:, None]

    def advance(self, dt: float) -> None:
        """Move every obstacle ``dt`` seconds, redrawing speeds at each redraw instant passed."""
        t_end = self.t_s + dt
        # Split the step at redraw instants so that each speed applies for exactly its period.
        while self._next_redraw < t_end - 1e-12:
            self._move(self._next_redraw - self.t_s)
            self.t_s = self._next_redraw
            self._redraw()
        self._move(t_end - self.t_s)
        self.t_s = t_end

    def _move(self, dt: float) -> None:
        if dt <= 0:
            return
        for k in range(len(self.specs)):
            L = self._len[k]
            if L <= 0:
                continue
            if self.motion != "shuttle":
                self._s[k] = min(L, self._s[k] + self.speeds_mps[k] * dt)
                self._stopped[k] = self._s[k] >= L
                continue
            # Unfold the back-and-forth motion onto a circle of length 2L.
            u = self._s[k] if self._dir[k] > 0 else 2 * L - self._s[k]
            u = (u + self.speeds_mps[k] * dt) % (2 * L)
            if u <= L:
                self._s[k], self._dir[k] = u, 1.0
            else:
                self._s[k], self._dir[k] = 2 * L - u, -1.0

    def snapshot(self) -> ObstacleSnapshot:
        return ObstacleSnapshot(self.positions_xy_m, self.velocities_xy_mps, self.radii_m.copy(),
                                np.arange(len(self.specs)))
