"""Dynamic Window Approach (Fox, Burgard & Thrun 1997), as settled in SPEC section 4.

The DWA is a trajectory generator (:mod:`homenav.local.trajectories`: the dynamic window, its
samples and their rollouts) plus a list of critics (:mod:`homenav.local.critics`), the shape of
Nav2's DWB: the paper's ``heading``, ``clearance`` and ``velocity`` critics, weighed by the weight
policy's (alpha, beta, gamma), and any extra critics named in ``DWAConfig.critics``, each with its
own fixed weight. Each control step:

1. Dynamic window ``V_d``: ``v in [max(v_min, v_t - a_max dt), min(v_max, v_t + a_max dt)]``,
   ``omega in [max(-w_max, w_t - alpha_max dt), min(w_max, w_t + alpha_max dt)]``, sampled on a
   ``v_samples x omega_samples`` grid (both ends included).
2. Every sample is rolled out for ``horizon_s`` with constant (v, omega) on exact arcs, checked every
   ``dt`` (:mod:`homenav.local.dwa_kernels`).
3. Terms: ``head = 1 - |heading error at the rollout end w.r.t. the bearing from the end position to
   the waypoint| / pi`` -- except that a rollout which reaches the waypoint (comes within
   ``arrival_radius_m`` of it) is judged at its last check before arriving. Why: the look-ahead
   waypoints are often nearer than a 2 s rollout reaches, and measured at the end a fast rollout
   that drives straight through the waypoint looks back at it (error ~pi), so the heading term
   punished speed itself and the robot crawled. ``arrival_radius_m=0`` is SPEC's literal reading.
   ``dist = min clearance along the rollout (robot surface to static squares and moving discs),
   capped at the sensing range (or ``dist_cap_m`` if smaller), / that cap``; ``vel = v / v_max``.
4. Inadmissible: clearance <= 0 anywhere on the rollout, or ``v > sqrt(2 clearance a_max)``. A robot
   already in contact (clearance within ``CONTACT_TOLERANCE_M`` of 0, e.g. started exactly one radius
   from a wall) may take any rollout that gets no closer than it is: otherwise every sample, standing
   still included, would be inadmissible and the robot could never leave the wall.
5. Each term normalised over the admissible samples (``sum``: divide by the sum, as the classic
   MATLAB DWA example; ``minmax``: (t - min) / (max - min); a term that is all zero or constant
   normalises to 0). Score ``G = alpha head + beta dist + gamma vel + sum_k w_k term_k`` (the extra
   critics, normalised the same way); the best admissible sample wins (ties: the first in sample
   order, v-major ascending).
6. No admissible sample (``fallback="stop"``, SPEC): brake as hard as the window allows (v = 0 when
   ``v_t <= a_max dt``; an instant stop from higher speed would break the acceleration limit) and turn
   toward the waypoint within the window; ``Command.fallback`` is True so the caller can count it.
   ``fallback="max-clearance"`` instead takes the sample with the largest minimum clearance;
   ``fallback="escape"`` (the default) the one whose first predicted collision comes latest.

Departures from SPEC section 4 (defaults; ``DWAConfig.spec()`` restores the literal reading). Exactly
five fields differ between ``DWAConfig()`` and ``DWAConfig.spec()``: ``arrival_radius_m``, ``dist_cap_m``,
``vel_saturation``, ``stall_recovery`` and ``fallback`` (a test checks this list against the code). They were
chosen by a functional criterion -- static success rate, then time, over training queries on the home map
and generated layouts (seeds 1000-1999), reported on disjoint test seeds -- never the paper's tables;
``benchmarks/dwa_study.py`` regenerates the study, docs/dwa_study.md holds its tables:

* heading at arrival (``arrival_radius_m = 0.3``; SPEC: at the rollout's end), see step 3;
* ``dist`` saturates at ``dist_cap_m = 0.1`` m (SPEC: at the 3 m sensing range). Like the classic
  MATLAB DWA example, whose distance score saturates at a small cap, clearance beyond a safety
  margin is not rewarded. Why: in a home every pose is within a metre of something, so an unsaturated
  clearance term (weighted beta ~0.57 by the fuzzy rules near obstacles) made every forward rollout
  worse than standing still, and the robot stalled short of waypoints that sit at corners;
* ``vel`` saturates at the *reachable speed* (``vel_saturation = "reachable"``; SPEC: ``v / v_max``):
  ``min(v, omega_max * R) / v_max`` with ``R = d / (2 sin e)`` the radius of the arc that leaves the
  robot along its heading through the waypoint (``R = d / 2`` when it is behind), the same curvature
  rule as Regulated Pure Pursuit's speed regulation. Why: at omega_max = 30 deg/s the turn radius is
  v / omega_max (0.9 m at 0.45 m/s); rewarding speed the robot cannot turn with made it orbit close
  waypoints and overshoot corridor turns;
* stall recovery (``stall_recovery = True``; SPEC: none): when the robot stands (v and |omega| below
  ``stall_speed_mps`` / 0.05 rad/s) and the best sample keeps it standing, it takes the best admissible
  forward sample instead, or turns in place if none exists (PythonRobotics' DWA turns when stuck).
  ``Command.recovery`` marks it; episodes count it as ``recovery_steps``.
* optional, off by default: ``stationary_sample = "exclude"`` drops the (0, 0) sample while another is
  admissible (ROS base_local_planner rejects trajectories below its minimum speeds); the study found
  no difference once stall recovery is on.
* with no admissible sample, ``fallback = "escape"`` (SPEC: stop and turn): take the sample whose first
  predicted collision comes latest, ties to the larger clearance. Chosen by the moving-obstacle study
  (success WITH the scenario's moving discs on training seeds 1000+, reported on 2000+; static success
  unchanged). Why: the discs do not react and the robot cannot reverse; stopping inside a disc's lane
  when every forward sample is predicted to collide is what ended most moving-obstacle episodes,
  while driving on usually leaves the lane before the disc arrives.
* tried for moving discs and left off by default (the study found no gain over "escape" alone):
  ``dynamic_dist_cap_m`` (disc clearance saturated at its own, larger margin; the kernel keeps the
  static and the moving-disc minima apart, ``DWAEvaluation.min_static_clearance_m`` /
  ``min_dynamic_clearance_m``), ``obstacle_horizon_s`` (discs held after a shorter prediction time),
  ``dynamic_clearance = "swept"`` (clearance to the segment a disc may sweep if it turns back).

Readings of points SPEC section 4 leaves open or cannot mean literally; they hold in ``DWAConfig.spec()``
too:

* ``fallback="stop"`` brakes at the acceleration limit (``v = max(v_min, v_t - a_max dt)``, see step 6),
  not an instant ``v = 0``, which from above ``a_max dt`` = 0.08 m/s would leave the dynamic window;
* collisions and clearances are checked at ``t = dt, 2 dt, ..., horizon`` on the exact arc (SPEC: "rolled
  out ... step dt"), not between checks (at 0.8 m/s they are 8 cm apart);
* static obstacles are the occupied cells' squares, and the map edge is a wall (:mod:`.clearance`);
  the braking speed ``sqrt(2 clearance a_max)`` uses the rollout's minimum clearance to both kinds;
* the heading error is measured against the bearing from the rollout's end position (not its start);
* a term that is 0 on every admissible sample (``sum``) or constant on them (``minmax``) normalises to 0;
* the sampling grid is 11 x 21 (v x omega, both ends included; SPEC gives no number), and a window
  axis narrower than 1e-12 (e.g. v when v_min = v_max) is sampled once.

Cost per step: O(samples x horizon/dt x (static candidates + obstacles)) in one numba call, then
O(samples) numpy. Reference: D. Fox, W. Burgard, S. Thrun, "The dynamic window approach to
collision avoidance", IEEE Robotics & Automation Magazine 4(1), 1997.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from homenav.errors import (
    InvalidParameterError,
    check_finite,
    check_non_negative,
    check_positive,
    unknown_name,
)
from homenav.local.critics import (
    ClearanceCritic,
    Critic,
    CriticInput,
    HeadingCritic,
    VelocityCritic,
    make_critic,
)
from homenav.local.robot import RobotConfig, RobotState, wrap_angle
from homenav.local.trajectories import (
    Rollouts,
    TrajectoryGenerator,
    braking_tail_clearance,
    dynamic_window,
    sample_axis,
    stop_at_goal,
)
from homenav.local.types import Command, ObstacleSnapshot, PolicyContext, WeightPolicy, Weights
from homenav.maps.distance import CONTACT_TOLERANCE_M, disc_clearance_m, static_clearance_m
from homenav.maps.grid import GridMap

NORMALISATIONS = ("sum", "minmax")
OBSTACLE_PREDICTIONS = ("constant-velocity", "frozen")
FALLBACKS = ("stop", "max-clearance", "escape")
STATIONARY = ("keep", "exclude")
VEL_SATURATIONS = ("none", "reachable")
DYNAMIC_CLEARANCES = ("predicted", "swept")
BRAKINGS = ("min-clearance", "along-rollout")

_STALL_OMEGA = 0.05
# the old private name, kept for the tests that sample an axis directly
_axis = sample_axis


def _check_count(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidParameterError(f"DWA {name} must be an integer >= 1, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class CriticSpec:
    """An extra critic of a DWA: its registry ``name``, fixed ``weight`` (>= 0) and ``params``."""

    name: str
    weight: float
    params: tuple[tuple[str, object], ...] = ()

    @classmethod
    def coerce(cls, item) -> CriticSpec:
        """From a CriticSpec, ``(name, weight)``, ``(name, weight, {params})`` or
        ``{"name": ..., "weight": ..., **params}``."""
        if isinstance(item, CriticSpec):
            return item
        if isinstance(item, dict):
            d = dict(item)
            if "name" not in d:
                raise InvalidParameterError(f"a DWA critic needs a 'name', got {item!r}")
            name, weight = d.pop("name"), d.pop("weight", 1.0)
            params = d
        elif isinstance(item, tuple | list) and len(item) in (2, 3):
            name, weight = item[0], item[1]
            params = dict(item[2]) if len(item) == 3 else {}
        else:
            raise InvalidParameterError(
                f"a DWA critic is (name, weight), (name, weight, params) or a mapping, got {item!r}")
        if not isinstance(name, str):
            raise InvalidParameterError(f"DWA critic name must be a string, got {name!r}")
        w = check_non_negative(f"DWA critic '{name}' weight", weight)
        return cls(name, w, tuple(sorted(params.items())))

    def build(self) -> Critic:
        return make_critic(self.name, **dict(self.params))


@dataclass(frozen=True)
class DWAConfig:
    """DWA parameters (SPEC section 4; the defaults are the study's choice, docs/dwa_study.md).

    ``DWAConfig.spec()`` is SPEC section 4 read literally. The departures, each a documented DWA reading:

    * ``arrival_radius_m`` (0.3; SPEC 0): a rollout reaching the waypoint is judged at arrival;
    * ``dist_cap_m`` (0.1 m; SPEC: the sensing range): clearance saturates at a safety margin, as the
      classic MATLAB DWA example's distance score saturates, so clearance beyond it is not rewarded;
    * ``vel_saturation="reachable"`` (SPEC ``"none"``): the velocity term saturates at the speed from
      which the waypoint can still be driven onto with ``|omega| <= omega_max``
      (:func:`reachable_speed_mps`), so speed the robot cannot use to reach it is not rewarded;
    * ``stall_recovery`` (True; SPEC: none): a standing robot whose best sample keeps it standing takes
      the best forward-moving admissible sample instead (or turns in place), ``Command.recovery``;
    * ``stationary_sample="exclude"`` drops the (0, 0) sample while another is admissible (off by default);
    * ``fallback="escape"`` (SPEC ``"stop"``): with no admissible sample, the sample whose first
      predicted collision comes latest (``DWAEvaluation.collision_time_s``), not a stop in a disc's way;
    * for moving discs, options the moving-obstacle study tried and left off: ``dynamic_dist_cap_m``
      (own clearance saturation), ``obstacle_horizon_s`` (prediction held after it),
      ``dynamic_clearance="swept"`` (clearance to the lane a disc may sweep turning back).

    ``critics``: extra critics beside the paper's three, each ``(name, weight)`` or ``(name, weight,
    params)`` (see :mod:`homenav.local.critics`); none by default (the paper's DWA).
    ``rollout_dt_s=None`` uses the robot's control period.
    """

    v_samples: int = 11
    omega_samples: int = 21
    horizon_s: float = 2.0
    sensing_range_m: float = 3.0
    normalisation: str = "sum"
    obstacle_prediction: str = "constant-velocity"
    #: No admissible sample: ``"escape"`` (default) takes the sample whose first predicted collision
    #: comes latest; ``"stop"`` (SPEC) brakes and turns toward the waypoint. Why: the moving discs do
    #: not yield, so a robot that stops where one is predicted to pass is hit (docs/dwa_study.md).
    fallback: str = "escape"
    arrival_radius_m: float = 0.3
    dist_cap_m: float | None = 0.1
    #: Saturation of the clearance to *moving* discs (None: ``dist_cap_m``, one saturation for both).
    #: When set, ``dist = min(sat(static clearance, dist_cap_m), sat(moving clearance, this))``, each
    #: saturated and divided by its own cap. Why: a wall stays where it is, so 0.1 m from it is as good
    #: as 1 m; a disc's predicted position is uncertain (its speed is redrawn, it turns at its ends) and
    #: it does not yield, so a margin of a body length or so is worth keeping, as social/dynamic costmaps
    #: inflate moving obstacles more than static ones.
    dynamic_dist_cap_m: float | None = None
    #: Moving discs are predicted at constant velocity up to this time, then held where they are
    #: (None: the whole rollout horizon).
    obstacle_horizon_s: float | None = None
    #: The moving-disc clearance of the dist term: to the predicted disc (``"predicted"``), or to
    #: the segment it sweeps if it may turn back along its line of motion (``"swept"``, ``p +- v t``).
    #: Collisions and admissibility always use the prediction. Why: a shuttling disc reverses at its
    #: ends and its speed is redrawn, so a lane it just left is not free.
    dynamic_clearance: str = "predicted"
    stationary_sample: str = "keep"
    vel_saturation: str = "reachable"
    stall_recovery: bool = True
    stall_speed_mps: float = 0.02
    rollout_dt_s: float | None = None
    keep_trajectories: bool = False
    use_numba: bool = True
    critics: tuple[CriticSpec, ...] = field(default=())
    #: The braking-speed rule of admissibility: ``"min-clearance"`` (SPEC: ``v <= sqrt(2 a c)``,
    #: c the rollout's minimum clearance, so a robot driving along a wall is held to a crawl) or
    #: ``"along-rollout"`` (Fox et al. 1997: the robot must be able to stop within the free distance
    #: along its own arc; a rollout checked free over the whole horizon always allows that, as the
    #: stopping distance ``v^2 / 2a`` is shorter than ``v T`` for ``v < 2 a T``).
    braking: str = "min-clearance"
    #: With predicted mover segments: a rollout must also leave the robot clear of every mover if it
    #: stopped at the rollout's end and stood there this much longer. Why: the rollout is checked
    #: for 2 s only, and a robot that ends it inside a mover's lane is hit just after -- the mover
    #: does not yield (0: no such check, the paper's DWA).
    mover_hold_s: float = 0.0
    #: Margin kept from a shuttling mover's lane by the end of every rollout (with lanes given).
    lane_margin_m: float = 0.05
    #: With predicted mover segments: a rollout that does not end in a safe place to stop (clear of
    #: lanes, clear for ``mover_hold_s``) is still admissible if, driving on straight at its end
    #: speed, the robot would leave every lane within this long without meeting a mover or a wall
    #: -- so two lanes side by side can be crossed in one go (0: no such continuation).
    mover_commit_s: float = 0.0
    #: ``"constant"`` (SPEC: each sample rolled out at constant (v, omega), sampled in one control
    #: period's window) or ``"ramp"`` (Trajectory Rollout: targets reachable within the horizon,
    #: each rollout accelerating toward its target; :mod:`homenav.local.trajectories`).
    rollout_model: str = "constant"
    #: Judge a rollout that reaches the goal and can brake to a stop clear of everything as if the
    #: robot stopped there (:func:`homenav.local.trajectories.stop_at_goal`; needs the goal passed
    #: to :meth:`DWA.evaluate`). Why: the episode ends on reaching the goal; judged whole, every
    #: forward rollout to a goal beside a wall runs on into it. False: the paper's DWA.
    goal_stop: bool = False
    #: Admit a rollout only if, after its horizon, the robot could still brake to a stop on its last
    #: curvature clear of the walls (:func:`homenav.local.trajectories.braking_tail_clearance`).
    #: Why: without it a rollout may end at speed just short of a wall, and one step later every
    #: sample runs into it (docs/navigation.md). False: the paper's DWA.
    terminal_brake: bool = False
    #: Saturate the clearance term no higher than the clearance the global route keeps within the
    #: horizon's reach (:meth:`homenav.local.critics.paper.ClearanceCritic.static_cap_m`; needs a
    #: guide). Why: in a passage a little wider than the robot, every rollout into it loses
    #: clearance against standing still, and a policy weighing clearance stops at its entrance.
    #: False: the paper's DWA.
    dist_cap_route: bool = False

    @classmethod
    def spec(cls, **overrides) -> DWAConfig:
        """SPEC section 4 read literally: heading at the rollout's end (no arrival rule), dist capped
        at the sensing range only (one cap for walls and discs), sum normalisation, the stationary
        sample kept, no stall recovery, discs predicted over the whole horizon, and with no admissible
        sample: stop and turn toward the waypoint."""
        kw: dict[str, Any] = dict(
            arrival_radius_m=0.0, dist_cap_m=None, normalisation="sum", stationary_sample="keep",
            vel_saturation="none", stall_recovery=False, horizon_s=2.0, v_samples=11, omega_samples=21,
            fallback="stop", dynamic_dist_cap_m=None, obstacle_horizon_s=None,
            dynamic_clearance="predicted")
        kw.update(overrides)
        return cls(**kw)

    def __post_init__(self) -> None:
        _check_count("v_samples", self.v_samples)
        _check_count("omega_samples", self.omega_samples)
        check_positive("DWA horizon_s", self.horizon_s)
        check_positive("DWA sensing_range_m", self.sensing_range_m)
        check_non_negative("DWA arrival_radius_m", self.arrival_radius_m)
        if self.dist_cap_m is not None:
            check_positive("DWA dist_cap_m", self.dist_cap_m)
        if self.dynamic_dist_cap_m is not None:
            check_positive("DWA dynamic_dist_cap_m", self.dynamic_dist_cap_m)
        if self.obstacle_horizon_s is not None:
            check_non_negative("DWA obstacle_horizon_s", self.obstacle_horizon_s)
        if self.rollout_dt_s is not None:
            check_positive("DWA rollout_dt_s", self.rollout_dt_s)
        if self.normalisation not in NORMALISATIONS:
            raise unknown_name("DWA normalisation", self.normalisation, NORMALISATIONS)
        if self.obstacle_prediction not in OBSTACLE_PREDICTIONS:
            raise unknown_name("DWA obstacle prediction", self.obstacle_prediction, OBSTACLE_PREDICTIONS)
        if self.dynamic_clearance not in DYNAMIC_CLEARANCES:
            raise unknown_name("DWA dynamic_clearance", self.dynamic_clearance, DYNAMIC_CLEARANCES)
        if self.fallback not in FALLBACKS:
            raise unknown_name("DWA fallback", self.fallback, FALLBACKS)
        if self.stationary_sample not in STATIONARY:
            raise unknown_name("DWA stationary_sample", self.stationary_sample, STATIONARY)
        if self.rollout_model not in ("constant", "ramp"):
            raise unknown_name("DWA rollout_model", self.rollout_model, ("constant", "ramp"))
        for name in ("goal_stop", "dist_cap_route", "terminal_brake", "stall_recovery"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameterError(f"DWA {name} must be True or False, got {getattr(self, name)!r}")
        if self.braking not in BRAKINGS:
            raise unknown_name("DWA braking", self.braking, BRAKINGS)
        if self.vel_saturation not in VEL_SATURATIONS:
            raise unknown_name("DWA vel_saturation", self.vel_saturation, VEL_SATURATIONS)
        check_positive("DWA stall_speed_mps", self.stall_speed_mps)
        check_non_negative("DWA mover_hold_s", self.mover_hold_s)
        check_non_negative("DWA lane_margin_m", self.lane_margin_m)
        check_non_negative("DWA mover_commit_s", self.mover_commit_s)
        if isinstance(self.critics, str | dict) or not hasattr(self.critics, "__iter__"):
            raise InvalidParameterError(f"DWA critics must be a list of critics, got {self.critics!r}")
        specs = tuple(CriticSpec.coerce(c) for c in self.critics)
        for c in specs:
            c.build()  # an unknown name or parameter fails here, naming the valid ones
        object.__setattr__(self, "critics", specs)

    @property
    def n_samples(self) -> int:
        return self.v_samples * self.omega_samples


@dataclass(frozen=True, eq=False)
class DWAEvaluation:
    """Every sample of one DWA step (arrays of length ``n`` samples, v-major order).

    ``head``/``dist``/``vel`` are the paper critics' raw terms in [0, 1]; ``*_norm`` normalised over
    the admissible samples (0 where inadmissible). ``extra_terms`` maps each extra critic's name to
    its ``(raw, normalised)`` terms and ``extra_score`` is their weighted sum (0 without extra
    critics), added to every weighting's score. ``min_clearance_m``: robot surface to the nearest
    obstacle surface along the rollout, capped at the sensing range; <= 0 means a collision.
    ``end_poses`` ``(n, 3)`` ``(x, y, theta)`` at the horizon; ``trajectories`` ``(n, steps, 3)`` if
    kept, else None. ``window`` is ``(v_lo, v_hi, omega_lo, omega_hi)``. ``heading_error_rad`` /
    ``clearance_m`` are the robot's now (for the weight policies); the limits used are kept for scaling.
    """

    state: RobotState
    waypoint_xy_m: tuple[float, float]
    window: tuple[float, float, float, float]
    v_mps: np.ndarray
    omega_radps: np.ndarray
    head: np.ndarray
    dist: np.ndarray
    vel: np.ndarray
    head_norm: np.ndarray
    dist_norm: np.ndarray
    vel_norm: np.ndarray
    admissible: np.ndarray
    min_clearance_m: np.ndarray
    end_poses: np.ndarray
    trajectories: np.ndarray | None
    dt_s: float
    horizon_s: float
    heading_error_rad: float
    clearance_m: float
    fallback_mode: str = "stop"
    stall_speed_mps: float = 0.0
    v_max_mps: float = 0.8
    omega_max_radps: float = math.radians(30.0)
    sensing_range_m: float = 3.0
    #: per sample: minimum clearance to static squares / to moving discs (each capped like
    #: ``min_clearance_m``), and the time of the first predicted collision (``inf``: none).
    min_static_clearance_m: np.ndarray | None = None
    min_dynamic_clearance_m: np.ndarray | None = None
    collision_time_s: np.ndarray | None = None
    extra_terms: dict = field(default_factory=dict)
    extra_score: np.ndarray | None = None
    rollouts: Rollouts | None = None
    #: the command each sample applies this step (None: ``v_mps`` / ``omega_radps`` themselves; a
    #: ``ramp`` rollout's first step otherwise)
    command_v_mps: np.ndarray | None = None
    command_omega_radps: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.v_mps)

    def command(self, k: int, fallback: bool = False, recovery: bool = False) -> Command:
        """The command sample ``k`` applies now."""
        if self.command_v_mps is None:
            return Command(float(self.v_mps[k]), float(self.omega_radps[k]), fallback, recovery)
        assert self.command_omega_radps is not None  # the commands are set as a pair
        return Command(float(self.command_v_mps[k]), float(self.command_omega_radps[k]), fallback, recovery)

    @property
    def terms_norm(self) -> np.ndarray:
        """``(n, 3)`` normalised (head, dist, vel)."""
        return np.stack([self.head_norm, self.dist_norm, self.vel_norm], axis=1)

    @property
    def offset(self) -> np.ndarray:
        """The extra critics' weighted score of every sample (zeros without extra critics)."""
        return np.zeros(len(self)) if self.extra_score is None else self.extra_score

    @property
    def any_admissible(self) -> bool:
        return bool(self.admissible.any())


def _after_horizon_ok(ro, grid: GridMap, seg: np.ndarray, lanes: np.ndarray, rad: np.ndarray,
                      robot_radius_m: float, margin_m: float, dt_s: float, n_hold: int,
                      n_commit: int) -> np.ndarray:
    """Rollouts that leave the robot safe after the horizon (:class:`DWAConfig` ``mover_hold_s``,
    ``lane_margin_m``, ``mover_commit_s``): either *stop* -- the end keeps clear of every shuttle
    lane's strip (or gets out of a strip the robot is in) and of the predicted discs for ``n_hold``
    more checks -- or *drive on* straight at the end speed and be out of every strip within
    ``n_commit`` checks, meeting no predicted disc and no wall on the way. ``seg``: the predicted
    segments ``(m, k, 4)`` for the checks after the horizon."""
    from homenav.maps.distance import static_clearance_many

    n = len(ro)
    end = ro.end_poses
    here = np.array(ro.state.xy, dtype=float)
    reach = rad + robot_radius_m + margin_m
    live = [j for j in range(len(lanes)) if np.isfinite(lanes[j]).all()]

    def strip_free(p: np.ndarray) -> np.ndarray:  # p (n, 2): outside every lane strip
        ok = np.ones(len(p), dtype=bool)
        for j in live:
            ok &= _points_segment(p, lanes[j, :2], lanes[j, 2:]) >= reach[j]
        return ok

    def movers_clear(p: np.ndarray, k: int) -> np.ndarray:  # p (n, 2) vs predicted discs at check k
        ok = np.ones(len(p), dtype=bool)
        for j in range(len(rad)):
            ok &= _points_segment(p, seg[j, k, :2], seg[j, k, 2:]) > rad[j] + robot_radius_m
        return ok

    # stop at the end and stand there
    stop = np.ones(n, dtype=bool)
    for j in live:
        a, b = lanes[j, :2], lanes[j, 2:]
        d_end = _points_segment(end[:, :2], a, b)
        d_now = float(_points_segment(here[None], a, b)[0])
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


def _points_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    ll = float(ab @ ab)
    t = np.zeros(len(p)) if ll == 0 else np.clip((p - a) @ ab / ll, 0.0, 1.0)
    return np.hypot(*(p - a - t[:, None] * ab).T)


def _normalise(term: np.ndarray, mask: np.ndarray, mode: str) -> np.ndarray:
    out = np.zeros_like(term)
    if not mask.any():
        return out
    t = term[mask]
    if mode == "sum":
        s = t.sum()
        if s > 0:
            out[mask] = t / s
    else:
        lo, hi = t.min(), t.max()
        if hi > lo:
            out[mask] = (t - lo) / (hi - lo)
    return out


def check_obstacles(obstacles: ObstacleSnapshot | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(positions (m, 2), velocities (m, 2), radii (m,))`` as float arrays, validated."""
    if obstacles is None or len(obstacles) == 0:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
    try:
        pos = np.ascontiguousarray(obstacles.positions_xy_m, dtype=np.float64).reshape(-1, 2)
        vel = np.ascontiguousarray(obstacles.velocities_xy_mps, dtype=np.float64).reshape(-1, 2)
        rad = np.ascontiguousarray(obstacles.radii_m, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            "obstacle snapshot arrays must be numeric with shapes (m, 2), (m, 2), (m,)"
        ) from None
    if not (len(pos) == len(vel) == len(rad)):
        raise InvalidParameterError(
            f"obstacle snapshot has {len(pos)} positions, {len(vel)} velocities and {len(rad)} radii"
        )
    if not (np.isfinite(pos).all() and np.isfinite(vel).all() and np.isfinite(rad).all()):
        raise InvalidParameterError("obstacle snapshot contains a NaN or infinite value")
    if (rad < 0).any():
        raise InvalidParameterError(f"obstacle radii must be >= 0, got {rad.tolist()}")
    return pos, vel, rad


class DWA:
    """The DWA local planner for one robot: a trajectory generator plus critics. Stateless between
    steps; see the module docstring."""

    def __init__(self, config: DWAConfig | None = None, robot: RobotConfig | None = None):
        self.config = DWAConfig() if config is None else config
        self.robot = RobotConfig() if robot is None else robot
        if not isinstance(self.config, DWAConfig):
            raise InvalidParameterError(f"config must be a DWAConfig, got {type(self.config).__name__}")
        if not isinstance(self.robot, RobotConfig):
            raise InvalidParameterError(f"robot must be a RobotConfig, got {type(self.robot).__name__}")
        cfg = self.config
        self.generator = TrajectoryGenerator(self.robot, cfg.v_samples, cfg.omega_samples, cfg.horizon_s,
                                             cfg.rollout_dt_s, cfg.rollout_model)
        self.dt_s = self.generator.dt_s
        self.n_steps = self.generator.n_steps
        cap = cfg.sensing_range_m
        dcap = cap if cfg.dist_cap_m is None else min(cfg.dist_cap_m, cap)
        mcap = None if cfg.dynamic_dist_cap_m is None else min(cfg.dynamic_dist_cap_m, cap)
        self.heading = HeadingCritic()
        self.clearance = ClearanceCritic(
            dcap, mcap, route_ahead_m=cfg.horizon_s * self.robot.v_max_mps if cfg.dist_cap_route else None)
        self.velocity = VelocityCritic(cfg.vel_saturation)
        self.extra_critics: list[tuple[Critic, float]] = [(c.build(), c.weight) for c in cfg.critics]

    def hold_times(self) -> np.ndarray:
        """The instants a predictor is asked for: the rollout's checks, then the hold checks."""
        after = max(self.config.mover_hold_s, self.config.mover_commit_s)
        n_hold = int(math.ceil(after / self.dt_s - 1e-9))
        return self.dt_s * np.arange(1, self.n_steps + n_hold + 1)

    # ------------------------------------------------------------------ window
    def window(self, state: RobotState) -> tuple[float, float, float, float]:
        """``(v_lo, v_hi, omega_lo, omega_hi)`` reachable within one control period from ``state``."""
        return dynamic_window(self.robot, state)

    def samples(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """The sampled window as flat ``(v, omega)`` arrays, v-major (v outer, omega inner)."""
        return self.generator.samples(state)

    # ---------------------------------------------------------------- evaluate
    def evaluate(
        self,
        state: RobotState,
        waypoint_xy_m,
        grid: GridMap,
        obstacles: ObstacleSnapshot | None = None,
        *,
        reference: bool = False,
        guide=None,
        last_command: Command | None = None,
        clearance_m: float | None = None,
        obstacle_segments: np.ndarray | None = None,
        obstacle_lanes: np.ndarray | None = None,
        goal_xy_m=None,
        goal_tolerance_m: float | None = None,
    ) -> DWAEvaluation:
        """Roll out and score-terms every sample; ``reference=True`` uses the plain-Python kernel.

        ``guide`` (a :class:`homenav.local.guide.Guide`) and ``last_command`` are what the extra
        critics may need; the paper's critics use neither. ``clearance_m``: the robot's clearance
        now (surface to surface, >= 0) if the caller has already measured it.
        ``obstacle_segments`` (``(m, n_steps + n_hold, 4)``, optional): the predicted segment of each
        perceived disc per check instant (:meth:`hold_times` gives the instants), replacing the
        constant-velocity prediction (:mod:`homenav.local.prediction`). ``obstacle_lanes``
        (``(m, 4)``, NaN rows ignored): the lanes of shuttling discs; no rollout may end within
        the two bodies' reach of one (plus ``lane_margin_m``) unless it leaves a lane the robot is in
        (:func:`_after_horizon_ok`). ``goal_xy_m`` / ``goal_tolerance_m``: the episode's goal, for
        ``goal_stop`` (ignored without it).
        """
        if not isinstance(state, RobotState):
            raise InvalidParameterError(f"state must be a RobotState, got {type(state).__name__}")
        for name in ("x_m", "y_m", "theta_rad", "v_mps", "omega_radps"):
            check_finite(f"robot state {name}", getattr(state, name))
        try:
            wx, wy = (float(c) for c in waypoint_xy_m)
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"waypoint_xy_m must be an (x, y) pair, got {waypoint_xy_m!r}"
            ) from None
        check_finite("waypoint x", wx)
        check_finite("waypoint y", wy)
        pos, vel, rad = check_obstacles(obstacles)
        cfg, rb = self.config, self.robot
        cap = cfg.sensing_range_m
        seg = None
        if obstacle_segments is not None and len(rad):
            seg = np.asarray(obstacle_segments, dtype=np.float64)
            if seg.ndim != 3 or seg.shape[0] != len(rad) or seg.shape[1] < self.n_steps or seg.shape[2] != 4:
                raise InvalidParameterError(
                    f"obstacle_segments must have shape ({len(rad)}, >= {self.n_steps}, 4), got {seg.shape}")
        ro = self.generator.roll(
            state, (wx, wy), grid, pos, vel, rad, cap_m=cap,
            predict=cfg.obstacle_prediction == "constant-velocity", arrival_radius_m=cfg.arrival_radius_m,
            obstacle_horizon_s=math.inf if cfg.obstacle_horizon_s is None else float(cfg.obstacle_horizon_s),
            swept=cfg.dynamic_clearance == "swept", keep_trajectories=cfg.keep_trajectories,
            reference=reference or not cfg.use_numba,
            segments=None if seg is None else seg[:, : self.n_steps],
        )
        if cfg.goal_stop and goal_xy_m is not None and goal_tolerance_m is not None:
            gx, gy = (float(c) for c in goal_xy_m)
            check_finite("goal x", gx)
            check_finite("goal y", gy)
            check_non_negative("goal tolerance", goal_tolerance_m)
            ro = stop_at_goal(ro, (gx, gy), float(goal_tolerance_m), grid, rb.radius_m, rb.accel_max_mps2)

        inp = CriticInput(ro, grid, (pos, vel, rad), rb, guide, last_command)
        head = self.heading.score(inp)
        dist = self.clearance.score(inp)
        velt = self.velocity.score(inp)
        v, w, min_clear = ro.v_mps, ro.omega_radps, ro.min_clearance_m

        heading_now = abs(wrap_angle(state.theta_rad - math.atan2(wy - state.y_m, wx - state.x_m)))
        if wx == state.x_m and wy == state.y_m:
            heading_now = 0.0
        if clearance_m is None:
            clear_now = max(0.0, min(
                static_clearance_m(grid, state.xy),
                disc_clearance_m(state.xy, pos, rad) if len(rad) else math.inf,
            ) - rb.radius_m)
        else:
            clear_now = max(0.0, float(clearance_m))
        if cfg.braking == "min-clearance":
            brake = np.sqrt(2.0 * np.maximum(min_clear, 0.0) * rb.accel_max_mps2)
        else:
            # free along the whole rollout: stopping takes v^2 / 2a, at most the arc length v T
            brake = np.full(len(v), 2.0 * rb.accel_max_mps2 * ro.horizon_s)
        if cfg.terminal_brake:
            tail = braking_tail_clearance(ro, grid, rb.radius_m, rb.accel_max_mps2)
            min_clear = np.minimum(min_clear, tail)
        if clear_now > CONTACT_TOLERANCE_M:
            admissible = (min_clear > 0.0) & (v <= brake + 1e-12)
        else:
            # in contact: any rollout that gets no closer is admissible (standing, turning, leaving)
            admissible = (min_clear > clear_now - CONTACT_TOLERANCE_M) & (v <= brake + 1e-12)
        if seg is not None and (seg.shape[1] > self.n_steps or obstacle_lanes is not None):
            lanes = (np.full((len(rad), 4), np.nan) if obstacle_lanes is None
                     else np.asarray(obstacle_lanes, dtype=float).reshape(-1, 4))
            admissible &= _after_horizon_ok(
                ro, grid, seg[:, self.n_steps:], lanes, rad, rb.radius_m, cfg.lane_margin_m, self.dt_s,
                int(math.ceil(cfg.mover_hold_s / self.dt_s - 1e-9)),
                int(math.ceil(cfg.mover_commit_s / self.dt_s - 1e-9)))
        if cfg.stationary_sample == "exclude":
            still = (np.abs(v) < 1e-9) & (np.abs(w) < 1e-9)
            if (admissible & ~still).any():
                admissible &= ~still
        mode = cfg.normalisation
        extra_terms: dict = {}
        extra_score = None
        if self.extra_critics:
            extra_score = np.zeros(len(v))
            for critic, weight in self.extra_critics:
                raw = critic.score(inp)
                norm = _normalise(raw, admissible, mode)
                extra_terms[critic.name] = (raw, norm)
                extra_score = extra_score + weight * norm
        return DWAEvaluation(
            state=state,
            waypoint_xy_m=(wx, wy),
            window=dynamic_window(rb, state),
            v_mps=v,
            omega_radps=w,
            head=head,
            dist=dist,
            vel=velt,
            head_norm=_normalise(head, admissible, mode),
            dist_norm=_normalise(dist, admissible, mode),
            vel_norm=_normalise(velt, admissible, mode),
            admissible=admissible,
            min_clearance_m=min_clear,
            end_poses=ro.end_poses,
            trajectories=ro.trajectories,
            dt_s=self.dt_s,
            horizon_s=self.n_steps * self.dt_s,
            heading_error_rad=heading_now,
            clearance_m=clear_now,
            fallback_mode=cfg.fallback,
            stall_speed_mps=cfg.stall_speed_mps if cfg.stall_recovery else 0.0,
            v_max_mps=rb.v_max_mps,
            omega_max_radps=rb.omega_max_radps,
            sensing_range_m=cap,
            min_static_clearance_m=ro.min_static_clearance_m,
            min_dynamic_clearance_m=ro.min_dynamic_clearance_m,
            collision_time_s=ro.collision_time_s,
            extra_terms=extra_terms,
            extra_score=extra_score,
            rollouts=ro,
            command_v_mps=None if ro.v_profile is None else ro.command_v_mps,
            command_omega_radps=None if ro.v_profile is None else ro.command_omega_radps,
        )

    # ------------------------------------------------------------------ choose
    def choose(self, evaluation: DWAEvaluation, weights: Weights) -> Command:
        """The best admissible sample under ``weights``, or the fallback command (SPEC section 4)."""
        k = best_index(evaluation, weights)
        if k < 0:
            return self.fallback_command(evaluation)
        ev = evaluation
        stall = ev.stall_speed_mps
        # Standing, and the best sample keeps it standing (|omega| below ~3 deg/s counts as not turning:
        # the window's omega axis converges on 0 without ever sampling it exactly).
        if stall > 0 and ev.v_mps[k] < stall and ev.state.v_mps < stall \
                and abs(ev.omega_radps[k]) < _STALL_OMEGA and abs(ev.state.omega_radps) < _STALL_OMEGA:
            return self.recovery_command(ev, weights)
        return ev.command(k)

    def recovery_command(self, evaluation: DWAEvaluation, weights: Weights) -> Command:
        """Stall recovery: the robot stands and the best sample keeps it standing. Take the best
        admissible sample that moves forward (v >= ``stall_speed_mps``); if none, turn in place --
        toward the waypoint, or at the window's limit when already facing it (PythonRobotics' DWA
        does the latter when stuck). ``Command.recovery`` is set so the episode counts it."""
        ev = evaluation
        fwd = ev.admissible & (ev.v_mps >= ev.stall_speed_mps)
        if fwd.any():
            g = np.where(fwd, scores(ev, weights), -np.inf)
            k = int(np.argmax(g))
            return ev.command(k, recovery=True)
        v_lo, _, w_lo, w_hi = ev.window
        st = ev.state
        wx, wy = ev.waypoint_xy_m
        err = wrap_angle(math.atan2(wy - st.y_m, wx - st.x_m) - st.theta_rad)
        w = w_hi if err >= 0 else w_lo
        return Command(float(v_lo), float(w), False, True)

    def fallback_command(self, evaluation: DWAEvaluation) -> Command:
        """What to do with no admissible sample: brake and turn toward the waypoint (``stop``), or
        the sample with the largest minimum clearance (``max-clearance``), or the sample whose first
        predicted collision comes latest, ties to the larger clearance (``escape``): when a disc
        that does not yield is predicted to run into every sample, stopping where it will hit is the
        worst choice and driving on out of its lane the best one. ``escape`` considers only samples
        whose rollout stays clear of the static map; with none it brakes and turns as ``stop``."""
        ev = evaluation
        if ev.fallback_mode == "max-clearance" and len(ev):
            k = int(np.argmax(ev.min_clearance_m))
            return ev.command(k, fallback=True)
        if ev.fallback_mode == "escape" and len(ev) and ev.collision_time_s is not None:
            # Escaping a disc must not mean driving into a wall: only rollouts that stay clear of
            # the static map qualify; with none, brake and turn as "stop" does.
            clear_of_walls = (ev.min_static_clearance_m > 0.0 if ev.min_static_clearance_m is not None
                              else np.ones(len(ev), dtype=bool))
            if clear_of_walls.any():
                idx = np.flatnonzero(clear_of_walls)
                k = int(idx[np.lexsort((ev.min_clearance_m[idx], ev.collision_time_s[idx]))[-1]])
                return ev.command(k, fallback=True)
        v_lo, _, w_lo, w_hi = evaluation.window
        st = evaluation.state
        wx, wy = evaluation.waypoint_xy_m
        err = wrap_angle(math.atan2(wy - st.y_m, wx - st.x_m) - st.theta_rad)
        w = min(max(err / self.robot.dt_s, w_lo), w_hi)
        return Command(float(v_lo), float(w), True)

    # ------------------------------------------------------------- convenience
    def step(
        self,
        state: RobotState,
        waypoint_xy_m,
        grid: GridMap,
        obstacles: ObstacleSnapshot | None,
        weights: Weights,
    ) -> Command:
        """``choose(evaluate(...), weights)``."""
        return self.choose(self.evaluate(state, waypoint_xy_m, grid, obstacles), weights)

    def step_with_policy(
        self,
        state: RobotState,
        waypoint_xy_m,
        grid: GridMap,
        obstacles: ObstacleSnapshot | None,
        policy: WeightPolicy,
        last_command: Command | None = None,
        density_window: int = 5,
    ) -> tuple[Command, Weights, DWAEvaluation]:
        """One control step with a weight policy: evaluate, ask the policy, choose."""
        ev = self.evaluate(state, waypoint_xy_m, grid, obstacles)
        ctx = policy_context(ev, grid, last_command, density_window, obstacles=obstacles,
                             robot_radius_m=self.robot.radius_m)
        wts = policy.weights(ctx)
        return self.choose(ev, wts), wts, ev


def scores(evaluation: DWAEvaluation, weights: Weights) -> np.ndarray:
    """``G`` of every sample; ``-inf`` where inadmissible."""
    g = (
        weights.alpha * evaluation.head_norm
        + weights.beta * evaluation.dist_norm
        + weights.gamma * evaluation.vel_norm
    )
    if evaluation.extra_score is not None:
        g = g + evaluation.extra_score
    return np.where(evaluation.admissible, g, -np.inf)


def score_matrix(evaluation: DWAEvaluation, weight_rows: np.ndarray) -> np.ndarray:
    """``G`` for many weight vectors at once: ``(p, 3) -> (p, n)``; ``-inf`` where inadmissible."""
    g = np.asarray(weight_rows, dtype=np.float64) @ evaluation.terms_norm.T
    if evaluation.extra_score is not None:
        g = g + evaluation.extra_score[None, :]
    return np.where(evaluation.admissible[None, :], g, -np.inf)


def density_at(grid: GridMap, xy, window: int = 5) -> float:
    """Local obstacle density rho at the cell containing ``xy`` (1 outside the map)."""
    cell = grid.world_to_cell(np.asarray(xy, dtype=float))
    if grid.in_bounds(cell):
        return float(grid.density(window)[int(cell[0]), int(cell[1])])
    return 1.0


def best_index(evaluation: DWAEvaluation, weights: Weights) -> int:
    """Index of the best admissible sample, or -1 if none is admissible."""
    if not isinstance(weights, Weights):
        raise InvalidParameterError(f"weights must be a Weights, got {type(weights).__name__}")
    if not evaluation.any_admissible:
        return -1
    return int(np.argmax(scores(evaluation, weights)))


def policy_context(
    evaluation: DWAEvaluation, grid: GridMap, last_command: Command | None = None, density_window: int = 5,
    density: float | None = None, obstacles: ObstacleSnapshot | None = None,
    robot_radius_m: float | None = None,
) -> PolicyContext:
    """The :class:`PolicyContext` of a step (density at the robot's cell, 1 outside the map, unless
    the caller already has it as ``density``); ``obstacles`` (the movers perceived) and
    ``robot_radius_m`` are passed on for policies that look at them (the fuzzy policy's other
    distance inputs)."""
    st = evaluation.state
    if density is not None:
        rho = float(density)
    else:
        rho = density_at(grid, st.xy, density_window)
    if last_command is None:
        last_command = Command(st.v_mps, st.omega_radps)
    return PolicyContext(
        state=st,
        waypoint_xy_m=evaluation.waypoint_xy_m,
        heading_error_rad=evaluation.heading_error_rad,
        clearance_m=evaluation.clearance_m,
        density=rho,
        evaluation=evaluation,
        last_command=last_command,
        obstacles=obstacles,
        grid=grid,
        robot_radius_m=math.nan if robot_radius_m is None else float(robot_radius_m),
    )
