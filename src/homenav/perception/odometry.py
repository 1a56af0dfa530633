"""Actuation and odometry noise: what the base does with a command, and what its encoders report.

Three plain pieces, each seeded where it draws:

* :class:`MotionNoise` -- the command ``(v, omega)`` goes through a FIFO of whole control periods
  (``latency_s``), a first-order velocity response (time constant ``tau_s``), the motors' speed
  bounds (``|v| <= v_max``, ``|omega| <= omega_max`` of a :class:`~homenav.local.robot.RobotConfig`,
  if one is given), and then the **velocity motion model** of Thrun, Burgard & Fox,
  *Probabilistic Robotics* (MIT Press 2005), table 5.3, ``sample_motion_model_velocity``, in full::

      v_exec     = v + N(0, alpha1 v^2 + alpha2 omega^2)
      omega_exec = omega + N(0, alpha3 v^2 + alpha4 omega^2)
      gamma      = N(0, alpha5 v^2 + alpha6 omega^2)

  (the variances are those of the book's printed edition, as ir-sim's ``differential_kinematics``
  uses the first four). The base drives the exact arc of ``(v_exec, omega_exec)`` for the period
  and then turns by ``gamma * dt`` (:meth:`MotionNoise.step`). The draws are per control period
  and independent, so the noise is white at the control rate: a finer ``dt`` averages more of it
  per metre. The response and the bounds act on the noise-free actuator state, so the noise does
  not accumulate in it.
* :class:`WheelEncoders` -- what a differential drive's odometry reads of the executed motion: the
  wheel speeds ``v -+ omega b / 2``, each scaled by a fixed calibration error (the true wheel
  radius differs from the nominal one; drawn once per robot, ``wheel_scale_sigma``) plus white
  noise (``encoder_sigma_mps`` per control period: tick quantisation, timing jitter), turned back
  into ``(v, omega)`` with a wheel separation that is itself off by a fixed factor
  (``track_scale_sigma``). The final turn ``gamma`` is slip the wheels do not see. These are the two
  dominant *systematic* odometry errors of Borenstein & Feng (unequal wheel diameters, uncertain
  wheelbase), the reason dead reckoning drifts without bound.
* :class:`Odometry` -- dead reckoning: integrates measured ``(v, omega)`` along exact arcs.

Presets (:data:`MOTION_NOISE_PRESETS`): ``none`` (exact: the executed velocity is the command, the
encoders read it exactly); ``low``; ``typical``, a TurtleBot3-class base (Dynamixel XL430 wheel
servos, wheel radius 33 mm, separation 160 mm, 4,096 ticks per turn):

* alpha1 = alpha4 = 0.01: the executed speed's sigma is 10 % of the commanded speed per 0.1 s
  period (a servo velocity loop with a few per cent ripple on a home floor's friction changes;
  ir-sim's default is 0.03, 17 %); alpha2 = 1e-4 (1 cm/s of speed error per rad/s of turning),
  alpha3 = 0.0025 (0.05 rad/s of turn error per m/s of speed), alpha5 = alpha6 = 1e-4 (unseen
  slip: 1 mrad per period when turning at 1 rad/s);
* latency 0.1 s (one 10 Hz control period: cmd_vel to the OpenCR board and the servo's loop) and
  tau 0.1 s (the servos' velocity profile);
* wheel_scale_sigma = 0.002 (0.2 % radius error of a rubber tyre, uncalibrated: driving 10 m
  straight then turns the odometry's heading by about 0.1 rad), track_scale_sigma = 0.01 (1 % of
  the separation: the tyres' contact patch is about 18 mm wide), encoder_sigma_mps = 0.001 (a tick
  is 0.05 mm, 0.5 mm/s at 10 Hz).

``low`` is a calibrated, stiffer base: a quarter of those variances (half the sigmas),
calibration errors a quarter as large, no latency and tau 0.05 s.

Complexity: O(1) per control period (the FIFO holds ``round(latency_s / dt)`` commands).

References: S. Thrun, W. Burgard, D. Fox, *Probabilistic Robotics*, MIT Press 2005, section 5.3;
J. Borenstein and L. Feng, "Measurement and correction of systematic odometry errors in mobile
robots", IEEE Trans. Robotics and Automation 12(6), 1996; R. Han, ir-sim (the Intelligent Robot
Simulator), ``irsim.lib.algorithm.kinematics``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields, replace
from typing import NamedTuple

import numpy as np

from homenav.errors import InvalidParameterError, check_finite, check_positive, shorten, unknown_name
from homenav.local.robot import RobotConfig, RobotState, arc_step, wrap_angle
from homenav.perception._common import as_generator, as_pose, check_field

__all__ = ["MOTION_NOISE_PRESETS", "Executed", "MotionNoise", "MotionNoiseConfig", "Odometry",
           "WheelEncoders"]


@dataclass(frozen=True)
class MotionNoiseConfig:
    """Actuation and encoder noise of a differential-drive base (SI units).

    Attributes
    ----------
    alpha1, alpha2, alpha3, alpha4, alpha5, alpha6 : float
        The velocity motion model's parameters (module docstring), each in [0, 1]: alpha1
        (dimensionless) and alpha2 ((m/s)^2 per (rad/s)^2) scale the executed speed's variance,
        alpha3 ((rad/s)^2 per (m/s)^2) and alpha4 the turn rate's, alpha5 and alpha6 the final
        turn rate's.
    latency_s : float
        Delay from command to actuation, in [0, 1]; applied as ``round(latency_s / dt)`` whole
        control periods.
    tau_s : float
        Time constant of the first-order velocity response, in [0, 2]; 0 for none.
    wheel_separation_m : float
        Distance between the wheels, in [0.05, 2].
    wheel_scale_sigma : float
        Sigma of each wheel's fixed relative radius error, in [0, 0.1].
    track_scale_sigma : float
        Sigma of the fixed relative error of the separation the odometry assumes, in [0, 0.1].
    encoder_sigma_mps : float
        Sigma of each wheel speed's white noise per control period, in [0, 0.5].
    name : str
        A label (the preset's name).

    Examples
    --------
    >>> c = MotionNoiseConfig.preset("typical")
    >>> c.alpha1, c.latency_s, c.wheel_separation_m
    (0.01, 0.1, 0.16)
    >>> MotionNoiseConfig(alpha2=-1.0)
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: MotionNoiseConfig.alpha2 must be in [0, 1], got -1.0
    """

    alpha1: float = 0.0
    alpha2: float = 0.0
    alpha3: float = 0.0
    alpha4: float = 0.0
    alpha5: float = 0.0
    alpha6: float = 0.0
    latency_s: float = 0.0
    tau_s: float = 0.0
    wheel_separation_m: float = 0.16
    wheel_scale_sigma: float = 0.0
    track_scale_sigma: float = 0.0
    encoder_sigma_mps: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        own = "MotionNoiseConfig"
        ranges = {f"alpha{i}": (0.0, 1.0) for i in range(1, 7)}
        ranges.update(latency_s=(0.0, 1.0), tau_s=(0.0, 2.0), wheel_separation_m=(0.05, 2.0),
                      wheel_scale_sigma=(0.0, 0.1), track_scale_sigma=(0.0, 0.1),
                      encoder_sigma_mps=(0.0, 0.5))
        for name, (lo, hi) in ranges.items():
            object.__setattr__(self, name, check_field(own, name, getattr(self, name), lo, hi))
        if not isinstance(self.name, str):
            raise InvalidParameterError(f"{own}.name must be a string, got {shorten(self.name)}")

    @property
    def alphas(self) -> tuple[float, float, float, float, float, float]:
        """``(alpha1, ..., alpha6)``."""
        return (self.alpha1, self.alpha2, self.alpha3, self.alpha4, self.alpha5, self.alpha6)

    @classmethod
    def preset(cls, name: str, **overrides: object) -> MotionNoiseConfig:
        """The preset ``name`` (:data:`MOTION_NOISE_PRESETS`), with any field overridden.

        Raises
        ------
        homenav.errors.InvalidParameterError
            An unknown name (the message lists the valid ones) or an invalid override.

        Examples
        --------
        >>> MotionNoiseConfig.preset("none").alphas
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        >>> MotionNoiseConfig.preset("rough")
        Traceback (most recent call last):
        ...
        homenav.errors.InvalidParameterError: unknown motion noise preset 'rough'; ...: low, none, typical
        """
        if not isinstance(name, str) or name not in MOTION_NOISE_PRESETS:
            raise unknown_name("motion noise preset", str(name), MOTION_NOISE_PRESETS)
        known = {f.name for f in fields(cls)}
        bad = sorted(set(overrides) - known)
        if bad:
            raise InvalidParameterError(
                f"MotionNoiseConfig has no field {bad[0]!r}; fields: {', '.join(sorted(known))}")
        return replace(MOTION_NOISE_PRESETS[name], **overrides)  # type: ignore[arg-type]


#: The named noise levels (module docstring: what the numbers stand for).
MOTION_NOISE_PRESETS: dict[str, MotionNoiseConfig] = {
    "none": MotionNoiseConfig(name="none"),
    "low": MotionNoiseConfig(0.0025, 2.5e-5, 6.25e-4, 0.0025, 2.5e-5, 2.5e-5, 0.0, 0.05, 0.16, 0.0005, 0.0025,
                             0.0005, name="low"),
    "typical": MotionNoiseConfig(0.01, 1e-4, 0.0025, 0.01, 1e-4, 1e-4, 0.1, 0.1, 0.16, 0.002, 0.01, 0.001,
                                 name="typical"),
}


def _as_config(config: MotionNoiseConfig | str) -> MotionNoiseConfig:
    if isinstance(config, str):
        return MotionNoiseConfig.preset(config)
    if not isinstance(config, MotionNoiseConfig):
        raise InvalidParameterError(
            f"config must be a MotionNoiseConfig or a preset name, got {shorten(config)}")
    return config


class Executed(NamedTuple):
    """What the base did in one control period: the arc's velocities and the unseen final turn."""

    v_mps: float
    omega_radps: float
    gamma_radps: float


class MotionNoise:
    """The base's actuation: latency, first-order response, speed bounds, the alpha noise.

    Parameters
    ----------
    config : MotionNoiseConfig or str
        The noise, or a preset name.
    rng : numpy.random.Generator or int
        Source of the draws (a seed makes one).
    robot : RobotConfig, optional
        Bounds the actuator's speeds by ``v_max_mps`` and ``omega_max_radps`` (both signs).

    Examples
    --------
    >>> exact = MotionNoise("none", rng=0)
    >>> exact.execute(0.3, 0.1, 0.1)
    Executed(v_mps=0.3, omega_radps=0.1, gamma_radps=0.0)
    >>> late = MotionNoise(MotionNoiseConfig(latency_s=0.2), rng=0)     # two periods late
    >>> [late.execute(0.3, 0.0, 0.1).v_mps for _ in range(3)]
    [0.0, 0.0, 0.3]
    """

    def __init__(self, config: MotionNoiseConfig | str, rng: np.random.Generator | int,
                 robot: RobotConfig | None = None):
        self.config = _as_config(config)
        self.rng = as_generator(rng)
        if robot is not None and not isinstance(robot, RobotConfig):
            raise InvalidParameterError(f"robot must be a RobotConfig or None, got {shorten(robot)}")
        self.robot = robot
        self.reset()

    def reset(self, v_mps: float = 0.0, omega_radps: float = 0.0) -> None:
        """Empty the command FIFO and set the actuator's velocities (the robot at rest by default)."""
        self._v = check_finite("v_mps", v_mps)
        self._w = check_finite("omega_radps", omega_radps)
        self._queue: deque[tuple[float, float]] = deque()
        self._held = (self._v, self._w)

    def execute(self, cmd_v: float, cmd_w: float, dt: float) -> Executed:
        """The velocities the base executes in the coming period of ``dt`` seconds.

        Parameters
        ----------
        cmd_v, cmd_w : float
            The command (m/s, rad/s) issued now.
        dt : float
            The control period (s, > 0).

        Returns
        -------
        Executed
            ``(v_mps, omega_radps, gamma_radps)``; with the ``none`` preset exactly the command
            (bounded by the robot's limits if a robot was given).

        Raises
        ------
        homenav.errors.InvalidParameterError
            A non-finite command or a non-positive ``dt``.
        """
        v_cmd = check_finite("cmd_v", cmd_v)
        w_cmd = check_finite("cmd_w", cmd_w)
        dt = check_positive("dt", dt)
        c = self.config
        k = int(round(c.latency_s / dt))
        self._queue.append((v_cmd, w_cmd))
        while len(self._queue) > k + 1:
            self._queue.popleft()
        if len(self._queue) == k + 1:
            self._held = self._queue[0]
        v_target, w_target = self._held
        if c.tau_s > 0.0:
            gain = -math.expm1(-dt / c.tau_s)  # exact for a target held over the period
            self._v += gain * (v_target - self._v)
            self._w += gain * (w_target - self._w)
        else:
            self._v, self._w = v_target, w_target
        if self.robot is not None:
            self._v = min(max(self._v, -self.robot.v_max_mps), self.robot.v_max_mps)
            self._w = min(max(self._w, -self.robot.omega_max_radps), self.robot.omega_max_radps)
        v, w = self._v, self._w
        a1, a2, a3, a4, a5, a6 = c.alphas
        if a1 == a2 == a3 == a4 == a5 == a6 == 0.0:
            return Executed(v, w, 0.0)
        z = self.rng.standard_normal(3)
        v2, w2 = v * v, w * w
        return Executed(v + math.sqrt(a1 * v2 + a2 * w2) * float(z[0]),
                        w + math.sqrt(a3 * v2 + a4 * w2) * float(z[1]),
                        math.sqrt(a5 * v2 + a6 * w2) * float(z[2]))

    def step(self, state: RobotState, cmd_v: float, cmd_w: float, dt: float) -> tuple[RobotState, Executed]:
        """The true state after commanding ``(cmd_v, cmd_w)`` for ``dt``, and what was executed.

        The exact arc of the executed velocities, then the final turn ``gamma * dt``
        (Thrun et al. table 5.3, line 7). The returned state's velocities are the executed ones.

        Examples
        --------
        >>> s, e = MotionNoise("none", rng=0).step(RobotState(0.0, 0.0, 0.0), 0.5, 0.0, 0.1)
        >>> (round(s.x_m, 12), s.y_m, s.theta_rad, s.v_mps)
        (0.05, 0.0, 0.0, 0.5)
        """
        ex = self.execute(cmd_v, cmd_w, dt)
        x, y, th = arc_step(state.x_m, state.y_m, state.theta_rad, ex.v_mps, ex.omega_radps, dt)
        if ex.gamma_radps != 0.0:
            th = wrap_angle(th + ex.gamma_radps * dt)
        return RobotState(x, y, th, ex.v_mps, ex.omega_radps), ex


class WheelEncoders:
    """A differential drive's wheel odometry: the executed velocities as its encoders report them.

    The fixed calibration errors are drawn once, here, from ``rng``; :meth:`measure` adds the
    per-period white noise from the same generator.

    Examples
    --------
    >>> WheelEncoders("none", rng=0).measure(0.2, 0.5)
    (0.2, 0.5)
    >>> enc = WheelEncoders(MotionNoiseConfig(track_scale_sigma=0.05), rng=3)
    >>> v, w = enc.measure(0.2, 0.5)
    >>> round(v, 12), round(w * enc.track_scale, 12)     # turns read off by the track error
    (0.2, 0.5)
    """

    def __init__(self, config: MotionNoiseConfig | str, rng: np.random.Generator | int):
        self.config = _as_config(config)
        self.rng = as_generator(rng)
        c = self.config
        if c.wheel_scale_sigma > 0.0 or c.track_scale_sigma > 0.0:
            z = self.rng.standard_normal(3)
            self.left_scale = 1.0 + c.wheel_scale_sigma * float(z[0])
            self.right_scale = 1.0 + c.wheel_scale_sigma * float(z[1])
            self.track_scale = 1.0 + c.track_scale_sigma * float(z[2])
        else:
            self.left_scale = self.right_scale = self.track_scale = 1.0

    def measure(self, v_mps: float, omega_radps: float) -> tuple[float, float]:
        """``(v, omega)`` as the odometry reads the executed ``(v_mps, omega_radps)`` of one period."""
        v = check_finite("v_mps", v_mps)
        w = check_finite("omega_radps", omega_radps)
        c = self.config
        if self.left_scale == self.right_scale == self.track_scale == 1.0 and c.encoder_sigma_mps == 0.0:
            return v, w
        half = 0.5 * c.wheel_separation_m
        left = (v - w * half) * self.left_scale
        right = (v + w * half) * self.right_scale
        if c.encoder_sigma_mps > 0.0:
            z = self.rng.standard_normal(2)
            left += c.encoder_sigma_mps * float(z[0])
            right += c.encoder_sigma_mps * float(z[1])
        return 0.5 * (left + right), (right - left) / (c.wheel_separation_m * self.track_scale)


class Odometry:
    """Dead reckoning: the pose estimate integrated from measured velocities along exact arcs.

    Examples
    --------
    >>> odo = Odometry((0.0, 0.0, 0.0))
    >>> [round(v, 6) for v in odo.update(0.5, math.pi, 1.0)]    # half a circle of radius 0.5/pi
    [0.0, 0.31831, -3.141593]
    """

    def __init__(self, start_pose):
        self.reset(start_pose)

    def reset(self, pose) -> None:
        """Restart the estimate at ``pose``."""
        self._pose = as_pose(pose, "start_pose")

    @property
    def pose(self) -> tuple[float, float, float]:
        """The current estimate ``(x_m, y_m, theta_rad)``."""
        return self._pose

    def update(self, v_meas: float, w_meas: float, dt: float) -> tuple[float, float, float]:
        """Advance the estimate by measured ``(v_meas, w_meas)`` held for ``dt`` seconds.

        Returns
        -------
        tuple of float
            The new estimate ``(x_m, y_m, theta_rad)``, theta wrapped to [-pi, pi).

        Raises
        ------
        homenav.errors.InvalidParameterError
            A non-finite velocity or a non-positive ``dt``.
        """
        v = check_finite("v_meas", v_meas)
        w = check_finite("w_meas", w_meas)
        dt = check_positive("dt", dt)
        x, y, th = self._pose
        x, y, th = arc_step(x, y, th, v, w, dt)
        self._pose = (x, y, wrap_angle(th))
        return self._pose
