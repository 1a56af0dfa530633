"""The documented limits on what input can make homenav allocate or run, and the range of every number.

Two kinds of bound live here.

**Resource limits** bound what a file or a flag can make homenav allocate: a map header can
declare any size, a YAML file can nest or alias itself into an exponential document, ``--reps``
multiplies the job list. Past a limit homenav refuses with a :class:`~homenav.errors.HomenavError`
that names the limit and the environment variable that raises it; within the limits every reader
stays well under 2 GB, and so does every command on a map at the limit.

* ``HOMENAV_MAX_CELLS`` (default 4,000,000, e.g. 2000 x 2000: 100 m x 100 m at 5 cm): cells of a
  map built from a file, checked on the header before anything is allocated. Planning takes up to
  about 60 bytes a cell and a whole ``navigate`` episode about 240, so at the limit an episode
  stays near 1 GB;
* ``HOMENAV_MAX_PIXELS`` (16,000,000): pixels of an image decoded, checked on its header before
  decoding (a HouseExpo render, 100 px/m, is downsampled to far fewer cells; the largest we have
  is 3746 x 3268). An image read one pixel per cell obeys both limits;
* ``HOMENAV_MAX_DOCUMENT_BYTES`` (65,536): size of a YAML/JSON/TOML file, and the number of values
  its YAML aliases may expand it to;
* ``HOMENAV_MAX_TEXT_BYTES`` (4,194,304): size of a line-based text file read whole: a Moving AI
  ``.scen`` file (about 75,000 queries, read in about 2 s; the largest benchmark file we have is
  0.7 MB) or a pairs file (``homenav evaluate --pairs-file``; also at most :data:`MAX_PAIRS_ROWS`
  rows);
* ``HOMENAV_MAX_REPS`` (10,000): ``homenav reproduce --reps``;
* ``HOMENAV_MAX_WORKERS`` (4 per CPU core): ``homenav reproduce --workers``;
* ``HOMENAV_MAX_TIME_LIMIT_S`` (3,600): an episode's time limit in seconds.

The limits are read when they are checked, not at import, so setting the variable in a running
process (or a test) takes effect at once.

>>> import os
>>> os.environ["HOMENAV_MAX_CELLS"] = "100"
>>> max_cells()
100
>>> del os.environ["HOMENAV_MAX_CELLS"]
>>> max_cells() == DEFAULT_MAX_CELLS
True

**Ranges** (:data:`RANGES`, one :class:`Range` per numeric field a user can set: scenario, robot,
DWA and its pieces, navigator, recovery, planner, strategy, policy, obstacles, pairs file, the
perception and people models, command-line flags): physical bounds, what a home robot and a home
could have, checked where the value enters with one error that names the field, the value and the
range (``dwa.horizon_s must be in (0, 10] s, got 1e+18``). Every default lies inside its range.
Where fields together set the work of a control step, that work is bounded too
(:data:`MAX_ROLLOUT_CHECKS_PER_STEP`, :data:`MAX_ROLLOUT_CHECKS_PER_S`, :data:`MAX_PSO_EVALUATIONS`),
and a legal configuration expected to run slower than real time is run with one warning line
(:class:`~homenav.errors.SlowConfigWarning`, :func:`homenav.sim.work.step_work`). The table is
printed in ``docs/limits.md`` (:func:`ranges_markdown`; ``python -m homenav.limits docs/limits.md``
rewrites that section).

>>> check_value("dwa.horizon_s", 2.0)
2.0
>>> check_value("dwa.horizon_s", 1e18)
Traceback (most recent call last):
...
homenav.errors.InvalidParameterError: dwa.horizon_s must be in (0, 10] s, got 1e+18
>>> check_value("dwa.v_samples", 2**64 + 1)
Traceback (most recent call last):
...
homenav.errors.InvalidParameterError: dwa.v_samples must be an integer in [1, 5000], got 18446744073709551617
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass

from homenav.errors import InvalidParameterError, shorten

DEFAULT_MAX_CELLS = 4_000_000
DEFAULT_MAX_PIXELS = 16_000_000
DEFAULT_MAX_DOCUMENT_BYTES = 1 << 16
DEFAULT_MAX_TEXT_BYTES = 4 << 20
DEFAULT_MAX_REPS = 10_000
DEFAULT_WORKERS_PER_CORE = 4
DEFAULT_MAX_TIME_LIMIT_S = 3600.0
#: Nesting depth of a YAML/JSON/TOML document (homenav's own files nest 4 deep).
MAX_DOCUMENT_DEPTH = 64
#: Characters of a number in a YAML/JSON/TOML document (a double needs at most 24).
MAX_NUMBER_CHARS = 100
#: Rows of a pairs file (``homenav evaluate --pairs`` draws at most as many per map).
MAX_PAIRS_ROWS = 100_000
#: Characters of one field of a pairs file (a map path; Linux allows 4,096 bytes).
MAX_PAIRS_FIELD_CHARS = 4096

#: Rollout checks of one control step (samples x checks along the horizon): each check is a pose
#: and a clearance, about 0.4 us; at the limit a step takes about 0.8 s and its per-check arrays
#: (poses, profiles) about 50 MB each.
MAX_ROLLOUT_CHECKS_PER_STEP = 2_000_000
#: Rollout checks per simulated second (checks of a step / the control period): at the limit an
#: episode runs about 8 CPU-seconds per simulated second.
MAX_ROLLOUT_CHECKS_PER_S = 20_000_000
#: PSO particle evaluations of a control step (swarm size x iterations), each over the admissible
#: samples.
MAX_PSO_EVALUATIONS = 10_000
#: Moving obstacles of a scenario (each check of each rollout measures every one).
MAX_OBSTACLES = 100
#: Navigator plan margins (each is a global search when the ones before fail).
MAX_PLAN_MARGINS = 8
#: Behaviours in a recovery sequence.
MAX_RECOVERY_BEHAVIOURS = 32
#: The largest seed a file or a flag gives (an unsigned 64-bit integer; numpy takes any size).
MAX_SEED = 2**64 - 1


def _env_number(name: str, default: float, kind=int) -> float:
    text = os.environ.get(name)
    if text is None or not text.strip():
        return default
    try:
        value = kind(text.strip())
    except ValueError:
        raise InvalidParameterError(f"environment variable {name} must be a number, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise InvalidParameterError(f"environment variable {name} must be a finite number > 0, got {text!r}")
    return value


def max_cells() -> int:
    """Largest map (cells) a reader builds from a file, checked on the header before allocating."""
    return int(_env_number("HOMENAV_MAX_CELLS", DEFAULT_MAX_CELLS))


def max_pixels() -> int:
    """Largest image (pixels) decoded, checked on the header before decoding."""
    return int(_env_number("HOMENAV_MAX_PIXELS", DEFAULT_MAX_PIXELS))


def max_document_bytes() -> int:
    """Largest YAML/JSON/TOML file, and the most values its aliases may expand it to."""
    return int(_env_number("HOMENAV_MAX_DOCUMENT_BYTES", DEFAULT_MAX_DOCUMENT_BYTES))


def max_text_bytes() -> int:
    """Largest line-based text file read whole (a Moving AI ``.scen``, a pairs file)."""
    return int(_env_number("HOMENAV_MAX_TEXT_BYTES", DEFAULT_MAX_TEXT_BYTES))


def max_reps() -> int:
    """Most repetitions per configuration of ``homenav reproduce``."""
    return int(_env_number("HOMENAV_MAX_REPS", DEFAULT_MAX_REPS))


def max_workers() -> int:
    """Most local worker processes: more than a few per core only costs memory (~150 MB each)."""
    return int(_env_number("HOMENAV_MAX_WORKERS", DEFAULT_WORKERS_PER_CORE * (os.cpu_count() or 1)))


def max_time_limit_s() -> float:
    """Longest episode time limit in seconds (an episode preallocates its log)."""
    return float(_env_number("HOMENAV_MAX_TIME_LIMIT_S", DEFAULT_MAX_TIME_LIMIT_S, float))


def over_limit(what: str, value: object, limit: object, env: str) -> InvalidParameterError:
    """The error for ``value`` past a limit; it says which variable raises the limit."""
    return InvalidParameterError(f"{what} {value} exceeds the limit of {limit} (set {env} to raise it)")


def check_seed(name: str, value: object, error: type[Exception] = InvalidParameterError) -> int:
    """``value`` as a seed: a non-negative integer (numpy seeds any size), else ``error`` naming ``name``.

    >>> check_seed("seed", 3)
    3
    >>> check_seed("seed", -1)
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: seed must be a non-negative integer, got -1
    """
    import numpy as np

    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise error(f"{name} must be a non-negative integer, got {value!r}")
    return int(value)


def steps_for(time_s: float, dt_s: float) -> int:
    """Control steps of ``dt_s`` in ``time_s`` (at least one): ``ceil(time_s / dt_s)``, a step that
    rounding leaves a hair past a whole number not counted again.

    >>> steps_for(60.0, 0.1), steps_for(0.05, 0.1)
    (600, 1)
    """
    return max(1, int(math.ceil(time_s / dt_s - 1e-9)))


# ============================================================================================ ranges
@dataclass(frozen=True)
class Range:
    """The allowed values of one numeric field.

    Attributes
    ----------
    key : str
        The field as a user writes it: its path in a scenario file (``dwa.horizon_s``), the
        configuration class and field (``LidarConfig.fov_deg``) or the flag (``evaluate --pairs``).
    lo, hi : float
        The bounds; ``hi`` is ignored when ``env`` is set (then read from that variable).
    unit : str
        Shown after the range (``m``, ``s``, ``m/s``, ...).
    lo_open, hi_open : bool
        Whether a bound itself is excluded.
    integer : bool
        Only integers (not booleans, not floats with integral values).
    why : str
        What the bounds stand for (printed in the docs).
    env : str
        An environment variable that sets ``hi`` (a resource limit), with ``hi`` its default.
    hi_doc : str
        ``hi`` as the docs print it, when it depends on the machine (``4 per core``).
    """

    key: str
    lo: float
    hi: float
    unit: str = ""
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    why: str = ""
    env: str = ""
    hi_doc: str = ""

    @property
    def upper(self) -> float:
        """``hi``, or the limit ``env`` sets now (:func:`max_time_limit_s`, ...) if it names one."""
        return _ENV_LIMITS[self.env]() if self.env else self.hi

    def text(self, default: bool = False) -> str:
        """The range as written in messages: ``(0, 10] s``, ``[1, 5000]`` (``default``: with the
        default of an ``env`` limit rather than its value now, as the docs print it)."""
        left, right = "(" if self.lo_open else "[", ")" if self.hi_open else "]"
        unit = f" {self.unit}" if self.unit else ""
        hi = (self.hi_doc or _num(self.hi)) if default else _num(self.upper)
        return f"{left}{_num(self.lo)}, {hi}{right}{unit}"

    def contains(self, v: float) -> bool:
        lo, hi = self.lo, self.upper
        return (v > lo if self.lo_open else v >= lo) and (v < hi if self.hi_open else v <= hi)

    def check(self, value: object, label: str | None = None) -> float:
        """``value`` (as float, or int for an integer field) if it lies in the range, else an
        :class:`~homenav.errors.InvalidParameterError` naming ``label`` (default the key), the value
        and the range."""
        v, complaint = self.verdict(value)
        if complaint:
            raise InvalidParameterError(f"{label or self.key} {complaint}")
        return v

    def verdict(self, value: object) -> tuple[float, str]:
        """``(value, "")`` if ``value`` lies in the range (as :meth:`check` returns it), else
        ``(nan, complaint)``: what is wrong, without the field's name (``must be in (0, 10] s, got
        1e+18``)."""
        import numpy as np

        hint = f" (set {self.env} to raise the limit)" if self.env else ""
        if self.integer:
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or \
                    not self.contains(int(value)):
                return math.nan, f"must be an integer in {self.text()}, got {shorten(value)}{hint}"
            return int(value), ""
        bad = f"must be a number in {self.text()}, got {shorten(value)}"
        if isinstance(value, bool) or isinstance(value, str | bytes):
            return math.nan, bad
        try:
            v = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            return math.nan, bad
        except OverflowError:  # an int beyond a double
            v = math.inf
        if math.isnan(v) or not self.contains(v):  # infinity only where a bound is infinite
            return math.nan, f"must be in {self.text()}, got {shorten(value)}{hint}"
        return v + 0.0, ""  # -0.0 as 0.0: the same number, and numpy's uniform(0, -0.0) refuses it


def _num(x: float) -> str:
    """A bound as text: ``0.5``, ``3600``, ``1e+08``, ``6.28319``, ``18446744073709551615``."""
    if isinstance(x, int):
        return str(x)
    if math.isfinite(x) and x == int(x) and abs(x) < 10**7:
        return str(int(x))
    return f"{x:g}"


_ENV_LIMITS = {"HOMENAV_MAX_TIME_LIMIT_S": max_time_limit_s, "HOMENAV_MAX_REPS": max_reps,
               "HOMENAV_MAX_WORKERS": max_workers}


_PI = math.pi
_TAU = 2.0 * math.pi
_R = Range

# The table. Keys of scenario fields are their paths in a scenario file; those of configuration
# classes not (yet) read from files are the class and field; flags are the command and the flag.
# Ranges are physical first (a home robot, a home, a person); where the work of a step follows
# from a field, its bound keeps that work bounded too.
_TABLE: tuple[Range, ...] = (
    # ----------------------------------------------------------------------- scenario (top level)
    _R("seed", 0, MAX_SEED, integer=True, why="an unsigned 64-bit seed"),
    _R("start", -1e8, 1e8, "m", why="each coordinate; a UTM frame's northing stays below 1e7 m"),
    _R("goal", -1e8, 1e8, "m", why="as start"),
    _R("start_heading_deg", -360, 360, "deg", why="one turn either way"),
    _R("start_heading_rad", -_TAU, _TAU, "rad", why="one turn either way"),
    _R("map_resolution_m", 0.001, 10, "m", why="a cell from 1 mm to 10 m"),
    _R("plan_inflation_m", 0, 1, "m", why="the planning inflation: a home robot's radius plus a margin"),
    _R("obstacle_redraw_period_s", 0.01, 3600, "s", why="at most 100 speed draws per simulated second"),
    _R("obstacles (count)", 0, MAX_OBSTACLES, integer=True,
       why="every rollout check measures every mover"),
    _R("obstacles[].start", -1e8, 1e8, "m", why="as start"),
    _R("obstacles[].end", -1e8, 1e8, "m", why="as start"),
    _R("obstacles[].radius_m", 0, 1, "m", lo_open=True, why="a person, a pet, a trolley"),
    _R("obstacles[].speed_mps", 0, 5, "m/s", why="min and max; walking 1.4 m/s, running indoors 3-5"),
    _R("limits.time_s", 0, DEFAULT_MAX_TIME_LIMIT_S, "s", lo_open=True, env="HOMENAV_MAX_TIME_LIMIT_S",
       why="an episode preallocates its log"),
    _R("limits.goal_tolerance_m", 0, 5, "m", lo_open=True, why="within a room"),
    _R("limits.sensing_range_m", 0, 100, "m", lo_open=True, why="the longest indoor LiDAR"),
    # ------------------------------------------------------------------------------------ robot
    _R("robot.v_max_mps", 0, 3, "m/s", lo_open=True, why="home robots drive at most about 2 m/s"),
    _R("robot.v_min_mps", -3, 3, "m/s", why="negative: reversing; at most v_max_mps"),
    _R("robot.omega_max_radps", 0, _TAU, "rad/s", lo_open=True, why="at most a turn a second"),
    _R("robot.accel_max_mps2", 0, 10, "m/s^2", lo_open=True, why="about 1 g"),
    _R("robot.angular_accel_max_radps2", 0, 20, "rad/s^2", lo_open=True),
    _R("robot.dt_s", 0.01, 1, "s", why="a control loop of 1 to 100 Hz"),
    _R("robot.radius_m", 0, 1, "m", why="0: a point robot (the paper's Table 9)"),
    # -------------------------------------------------------------------------------------- DWA
    _R("dwa.v_samples", 1, 5000, integer=True,
       why="with omega_samples and the horizon's checks: the rollout limits below"),
    _R("dwa.omega_samples", 1, 5000, integer=True, why="as v_samples"),
    _R("dwa.horizon_s", 0, 10, "s", lo_open=True, why="a home robot looks a few seconds ahead"),
    _R("dwa.rollout_dt_s", 0.005, 1, "s", why="the check period (default: the control period)"),
    _R("dwa.sensing_range_m", 0, 100, "m", lo_open=True, why="as limits.sensing_range_m"),
    _R("dwa.generator.arrival_radius_m", 0, 10, "m"),
    _R("dwa.critics.*.scale", 0, 1000, why="a critic's fixed weight"),
    _R("dwa.critics.clearance.cap_m", 0, 100, "m", lo_open=True),
    _R("dwa.critics.costmap.goal_release_m", 0, 10, "m"),
    _R("dwa.critics.mover-lanes.hold_s", 0, 10, "s"),
    _R("dwa.critics.mover-lanes.commit_s", 0, 10, "s"),
    _R("dwa.critics.mover-lanes.margin_m", 0, 1, "m"),
    _R("dwa.critics.movers.margin_m", 0, 5, "m", lo_open=True),
    _R("dwa.critics.oscillation.omega_min_radps", 0, _TAU, "rad/s"),
    _R("dwa.critics.path-distance.scale_m", 0, 10, "m", lo_open=True),
    _R("dwa.selectors.stall-recovery.speed_mps", 0, 1, "m/s", lo_open=True),
    # -------------------------------------------------------------------------------- navigator
    _R("navigator.inflation_radius_m", 0, 3, "m", why="the costmap's inflation (Nav2: 0.55)"),
    _R("navigator.cost_scaling_factor", 0, 100, "1/m", lo_open=True),
    _R("navigator.costmap_penalty", 0, 100),
    _R("navigator.rotate_threshold_rad", 0, _PI, "rad", lo_open=True),
    _R("navigator.rotate_release_rad", 0, _PI, "rad", lo_open=True),
    _R("navigator.carrot_m", 0, 5, "m", lo_open=True, why="the rotation target ahead on the path"),
    _R("navigator.plan_margins_m", 0, 1, "m", why=f"each; at most {MAX_PLAN_MARGINS} margins"),
    _R("navigator.refine_tube_m", 0, 5, "m", lo_open=True),
    _R("navigator.recovery.progress_m", 0, 5, "m", lo_open=True),
    _R("navigator.recovery.window_s", 0, 600, "s", lo_open=True),
    _R("navigator.recovery.spin_rad", 0, _TAU, "rad", lo_open=True),
    _R("navigator.recovery.backup_m", 0, 2, "m"),
    _R("navigator.recovery.backup_speed_mps", 0, 1, "m/s", lo_open=True),
    _R("navigator.recovery.wait_s", 0, 600, "s"),
    _R("navigator.recovery.detour_radius_m", 0, 2, "m", lo_open=True),
    _R("navigator.recovery.detour_ahead_m", 0, 5, "m"),
    # ---------------------------------------------------------------------------------- planner
    _R("planner.alpha", 0, math.sqrt(2.0) - 1.0, why="SPEC section 2: the heuristic stays admissible "
       "up to 1 + alpha"),
    _R("planner.window", 1, 2**31 - 1, integer=True,
       why="odd; boxes are clipped to the map, so the cost does not grow with it"),
    _R("planner.weight", 1, 100, why="weighted A*'s inflation factor"),
    # --------------------------------------------------------------------------------- strategy
    _R("strategy.base_distance_m", 0, 10, "m", lo_open=True),
    _R("strategy.min_distance_m", 0, 10, "m", lo_open=True),
    _R("strategy.reach_tolerance_m", 0, 5, "m", lo_open=True),
    _R("strategy.los_margin_m", 0, 1, "m"),
    _R("strategy.interval_m", 0.05, 50, "m", why="one waypoint per interval of path"),
    # ----------------------------------------------------------------------------------- policy
    _R("policy.alpha", 0, 1, why="fixed: the weights are >= 0 and sum to 1"),
    _R("policy.beta", 0, 1),
    _R("policy.gamma", 0, 1),
    _R("policy.perturb_seed", 0, MAX_SEED, integer=True, why="fuzzy: Table 7's perturbed controller"),
    _R("policy.perturb_fraction", 0, 1, hi_open=True, why="fuzzy: each vertex moves by at most this share"),
    _R("policy.ahead_half_angle_deg", 0, 90, "deg", lo_open=True),
    _R("policy.cap_m", 0, 100, "m", lo_open=True, why="fuzzy: the distance input's clip"),
    _R("policy.seed", 0, MAX_SEED, integer=True, why="pso"),
    _R("policy.swarm_size", 1, 1000, integer=True,
       why=f"pso; swarm_size x iterations at most {MAX_PSO_EVALUATIONS:,}"),
    _R("policy.iterations", 1, 1000, integer=True, why="pso; as swarm_size"),
    _R("policy.inertia", 0, 2, why="pso"),
    _R("policy.c1", 0, 10, why="pso"),
    _R("policy.c2", 0, 10, why="pso"),
    _R("policy.max_speed", 0, 2, lo_open=True, why="pso: the simplex is 1.4 across"),
    _R("policy.progress_weight", -100, 100, why="pso"),
    _R("policy.clearance_weight", -100, 100, why="pso"),
    _R("policy.smoothness_weight", -100, 100, why="pso"),
    # ------------------------------------------------------------------------------- pairs file
    _R("pairs file: start_x_m, start_y_m, goal_x_m, goal_y_m", -1e8, 1e8, "m", why="as start"),
    _R("pairs file: seed", 0, MAX_SEED, integer=True),
    _R("pairs file: rows", 1, MAX_PAIRS_ROWS, integer=True,
       why="and at most HOMENAV_MAX_TEXT_BYTES bytes, 5 or 6 fields a row"),
    # ---------------------------------------------------------------------------- command lines
    _R("navigate --seed", 0, MAX_SEED, integer=True),
    _R("navigate --time-limit", 0, DEFAULT_MAX_TIME_LIMIT_S, "s", lo_open=True,
       env="HOMENAV_MAX_TIME_LIMIT_S"),
    _R("navigate --start, --goal", -1e8, 1e8, "m", why="as start"),
    _R("evaluate --pairs", 1, MAX_PAIRS_ROWS, integer=True),
    _R("evaluate --seed", 0, MAX_SEED, integer=True),
    _R("evaluate --obstacles", 0, 20, integer=True),
    _R("evaluate --workers", 1, DEFAULT_WORKERS_PER_CORE, integer=True, env="HOMENAV_MAX_WORKERS",
       hi_doc="4 per CPU core"),
    _R("evaluate --time-limit", 0, DEFAULT_MAX_TIME_LIMIT_S, "s", lo_open=True,
       env="HOMENAV_MAX_TIME_LIMIT_S", why="or auto"),
    _R("plan --alpha", 0, math.sqrt(2.0) - 1.0, why="as planner.alpha"),
    _R("plan --window", 1, 2**31 - 1, integer=True, why="as planner.window"),
    _R("plan --weight", 1, 100, why="as planner.weight"),
    _R("plan --sample", 1, 10**9, integer=True, why="at most the file's queries are taken"),
    _R("plan --seed", 0, MAX_SEED, integer=True),
    _R("fuzzy --heading", -math.inf, math.inf, "rad", why="not NaN; clipped to the controller's universe"),
    _R("fuzzy --distance", -math.inf, math.inf, "m", why="not NaN; clipped to the controller's universe"),
    _R("fuzzy --surface", 2, 1001, integer=True),
    _R("fuzzy --resolution", 2, 100_001, integer=True),
    _R("fuzzy --perturbed", 0, MAX_SEED, integer=True),
    _R("reproduce --reps", 1, DEFAULT_MAX_REPS, integer=True, env="HOMENAV_MAX_REPS"),
    _R("reproduce --workers", 1, DEFAULT_WORKERS_PER_CORE, integer=True, env="HOMENAV_MAX_WORKERS",
       hi_doc="4 per CPU core"),
    _R("reproduce --connect-timeout", 0, 3600, "s", lo_open=True),
    _R("reproduce --timing-rounds", 2, 1000, integer=True),
    _R("reproduce --tune-grid", 1, 100, integer=True, why="the simplex in steps of 1/N: O(N^2) points"),
    _R("reproduce --tune-seeds", 1, 1000, integer=True),
    _R("reproduce --sweep-layouts", 1, DEFAULT_MAX_REPS, integer=True, env="HOMENAV_MAX_REPS"),
    _R("reproduce --sweep-reps", 1, DEFAULT_MAX_REPS, integer=True, env="HOMENAV_MAX_REPS"),
    # ------------------------------------------------------------ perception (checked in the classes)
    _R("LidarConfig.fov_deg", 0, 360, "deg", lo_open=True),
    _R("LidarConfig.n_beams", 1, 4096, integer=True),
    _R("LidarConfig.range_min_m", 0, 1, "m"),
    _R("LidarConfig.range_max_m", 0, 100, "m", lo_open=True, why="above range_min_m"),
    _R("LidarConfig.rate_hz", 0, 100, "Hz", lo_open=True),
    _R("LidarConfig.range_sigma_m", 0, 0.5, "m"),
    _R("LidarConfig.range_sigma_fraction", 0, 0.2),
    _R("LidarConfig.dropout_prob", 0, 1, why="with spurious_prob at most 1"),
    _R("LidarConfig.spurious_prob", 0, 1),
    _R("LidarConfig.quantisation_m", 0, 0.1, "m"),
    _R("LidarConfig.angle_offset_deg", -180, 180, "deg"),
    _R("LocalGridConfig.size_m", 0.5, 50, "m"),
    _R("LocalGridConfig.obstacle_range_m", 0, 100, "m", lo_open=True),
    _R("LocalGridConfig.raytrace_range_m", 0, 100, "m", lo_open=True),
    _R("LocalGridConfig.face_tolerance_m", 0, 0.5, "m"),
    _R("LocalGridConfig.face_tolerance_fraction", 0, 0.5),
    _R("LocalGridConfig.static_tolerance_m", 0, 1, "m"),
    _R("LocalGridConfig.static_tolerance_fraction", 0, 0.5),
    _R("LocalGridConfig.hit_log_odds", 0, 10, lo_open=True),
    _R("LocalGridConfig.miss_log_odds", 0, 10, lo_open=True),
    _R("LocalGridConfig.min_log_odds", -20, 0, hi_open=True),
    _R("LocalGridConfig.max_log_odds", 0, 20, lo_open=True),
    _R("LocalGridConfig.occupied_above", -20, 20, why="within [min_log_odds, max_log_odds)"),
    _R("LocalizerConfig.explained_m", 0.01, 1, "m"),
    _R("LocalizerConfig.search_xy_m", 0, 2, "m"),
    _R("sensing.pose_margin_sigmas", 0, 5, why="standard deviations of the pose kept as clearance"),
    _R("unmapped[].size_m", 0.05, 5, "m", why="a box to a sofa"),
    _R("unmapped[].centre", -1e8, 1e8, "m", why="as start"),
    _R("closed_doors[]", -1e8, 1e8, "m", why="each end's coordinates, as start"),
    _R("LocalizerConfig.search_step_xy_m", 0, 0.1, "m", lo_open=True),
    _R("LocalizerConfig.search_theta_rad", 0, 0.5, "rad"),
    _R("LocalizerConfig.search_step_theta_rad", 0, 0.1, "rad", lo_open=True),
    _R("LocalizerConfig.search_sigma_m", 0, 0.5, "m", lo_open=True),
    _R("LocalizerConfig.search_points", 1, 4096, integer=True),
    _R("LocalizerConfig.inlier_m", 0, 1, "m", lo_open=True),
    _R("LocalizerConfig.point_sigma_m", 0, 0.5, "m", lo_open=True),
    _R("LocalizerConfig.sigma_floor_m", 0, 0.5, "m", lo_open=True),
    _R("LocalizerConfig.iterations", 1, 50, integer=True),
    _R("LocalizerConfig.prior_sigma_xy_m", 0, 10, "m", lo_open=True),
    _R("LocalizerConfig.prior_sigma_theta_rad", 0, 10, "rad", lo_open=True),
    _R("LocalizerConfig.min_points", 3, 4096, integer=True),
    _R("LocalizerConfig.field_step_m", 0, 0.1, "m", lo_open=True),
    *(_R(f"MotionNoiseConfig.alpha{i}", 0, 1) for i in range(1, 7)),
    _R("MotionNoiseConfig.latency_s", 0, 1, "s"),
    _R("MotionNoiseConfig.tau_s", 0, 2, "s"),
    _R("MotionNoiseConfig.wheel_separation_m", 0.05, 2, "m"),
    _R("MotionNoiseConfig.wheel_scale_sigma", 0, 0.1),
    _R("MotionNoiseConfig.track_scale_sigma", 0, 0.1),
    _R("MotionNoiseConfig.encoder_sigma_mps", 0, 0.5, "m/s"),
    _R("TrackerConfig.range_sd_m", 0, 0.2, "m"),
    _R("TrackerConfig.angular_resolution_rad", 1e-4, 0.2, "rad"),
    _R("TrackerConfig.static_tolerance_m", 0, 1, "m"),
    _R("TrackerConfig.breakpoint_incidence_rad", 0.02, 1.5, "rad"),
    _R("TrackerConfig.min_points", 1, 1000, integer=True),
    _R("TrackerConfig.min_radius_m", 0.01, 1, "m"),
    _R("TrackerConfig.max_radius_m", 0.02, 2, "m"),
    _R("TrackerConfig.default_radius_m", 0.01, 2, "m", why="within [min_radius_m, max_radius_m]"),
    _R("TrackerConfig.radius_sd_m", 0.001, 1, "m"),
    _R("TrackerConfig.min_measurement_sd_m", 0, 0.5, "m"),
    _R("TrackerConfig.accel_psd_m2ps3", 1e-4, 100, "m^2/s^3"),
    _R("TrackerConfig.maneuver_psd_m2ps3", 0, 10000, "m^2/s^3"),
    _R("TrackerConfig.gate_probability", 0.5, 1 - 1e-12),
    _R("TrackerConfig.initial_speed_sd_mps", 0.01, 10, "m/s"),
    _R("TrackerConfig.confirm_hits", 1, 100, integer=True),
    _R("TrackerConfig.confirm_window", 1, 100, integer=True),
    _R("TrackerConfig.max_coast_s", 0, 60, "s"),
    _R("TrackerConfig.max_absent_scans", 1, 1000, integer=True),
    # ---------------------------------------------------------------- people (checked in the classes)
    _R("PersonSpec.speed_mps", 0.1, 2.5, "m/s"),
    _R("PersonSpec.speed_range_mps", 0.1, 2.5, "m/s", why="min and max"),
    _R("PersonSpec.radius_m", 0.1, 0.5, "m"),
    _R("PersonSpec.relaxation_s", 0.05, 5, "s"),
    _R("PersonSpec.pause_range_s", 0, 3600, "s", why="min and max"),
    _R("PersonSpec.initial_pause_s", 0, 3600, "s"),
    _R("PeopleConfig.step_s", 0.005, 0.1, "s"),
    _R("PeopleConfig.hm_strength_m2ps2", 0, 50, "m^2/s^2"),
    _R("PeopleConfig.hm_range_m", 0.05, 3, "m"),
    _R("PeopleConfig.hm_step_s", 0, 5, "s"),
    _R("PeopleConfig.fov_half_angle_deg", 0, 180, "deg"),
    _R("PeopleConfig.fov_outside_weight", 0, 1),
    _R("PeopleConfig.js_strength_mps2", 0, 50, "m/s^2"),
    _R("PeopleConfig.js_range_m", 0.05, 10, "m"),
    _R("PeopleConfig.js_step_s", 0, 5, "s"),
    _R("PeopleConfig.js_anisotropy", 0, 1),
    _R("PeopleConfig.mo_strength_mps2", 0, 50, "m/s^2"),
    _R("PeopleConfig.mo_gamma", 0.05, 2),
    _R("PeopleConfig.mo_n", 0, 10),
    _R("PeopleConfig.mo_n_prime", 0, 10),
    _R("PeopleConfig.mo_lambda", 0, 10),
    _R("PeopleConfig.wall_strength_m2ps2", 0, 100, "m^2/s^2"),
    _R("PeopleConfig.wall_range_m", 0.02, 2, "m"),
    _R("PeopleConfig.group_strength_mps2", 0, 20, "m/s^2"),
    _R("PeopleConfig.evade_bias_deg", 0, 45, "deg"),
    _R("PeopleConfig.inattentive_share", 0, 1),
    _R("PeopleConfig.goal_tolerance_m", 0.02, 1, "m"),
    _R("PeopleConfig.follow_stop_m", 0.1, 5, "m"),
    _R("PeopleConfig.patience_s", 1, 3600, "s"),
    _R("PeopleConfig.lookahead_m", 0.2, 10, "m"),
    _R("PeopleConfig.speed_cap", 1, 3),
    _R("PeopleConfig.max_fill", 0.01, 0.9),
    _R("PeopleConfig.place_weights", 0, 1e6, why="each; not all 0"),
)

#: Every range by key (module docstring).
RANGES: dict[str, Range] = {r.key: r for r in _TABLE}
if len(RANGES) != len(_TABLE):  # pragma: no cover - a duplicated key is a mistake in the table
    raise RuntimeError("homenav.limits: a key appears twice in the table of ranges")


def declare_ranges(*ranges: Range) -> None:
    """Add the ranges of a piece defined outside this table -- a critic module declares its own
    parameters' ranges beside them, so that adding one is that module alone. A key declared twice
    must be declared alike.

    >>> declare_ranges(Range("dwa.critics.my-critic.reach_m", 0, 5, "m"))
    >>> check_value("dwa.critics.my-critic.reach_m", 2.0)
    2.0
    >>> del RANGES["dwa.critics.my-critic.reach_m"]   # (the example leaves the table as it was)
    """
    for r in ranges:
        if not isinstance(r, Range):
            raise TypeError(f"declare_ranges takes Range objects, got {type(r).__name__}")
        old = RANGES.get(r.key)
        if old is not None and old != r:
            raise ValueError(f"range {r.key} is declared twice, differently: {old} and {r}")
        RANGES[r.key] = r


def check_value(key: str, value: object, label: str | None = None) -> float:
    """``value`` checked against the range ``key`` of :data:`RANGES`; the error names ``label``
    (default: the key), the value and the range.

    Parameters
    ----------
    key : str
        A key of :data:`RANGES`.
    value : object
        The value given.
    label : str, optional
        The field as the caller knows it (default the key).

    Returns
    -------
    float or int
        The value (an int for an integer field).

    Raises
    ------
    homenav.errors.InvalidParameterError
        Not a number (an integer where one is needed), NaN, infinite or outside the range.

    Examples
    --------
    >>> check_value("robot.dt_s", 0.1)
    0.1
    >>> check_value("robot.dt_s", 1e-300, "dt_s")
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: dt_s must be in [0.01, 1] s, got 1e-300
    """
    return RANGES[key].check(value, label)


def check_int(key: str, value: object, label: str | None = None) -> int:
    """:func:`check_value` for an integer field (``key`` one with ``integer=True``), typed as int.

    >>> check_int("policy.swarm_size", 20)
    20
    """
    r = RANGES[key]
    if not r.integer:
        raise ValueError(f"homenav.limits: {key} is not an integer field")
    return int(r.check(value, label))


def check_optional(key: str, value: object, label: str | None = None) -> float | None:
    """:func:`check_value`, with None passed through (a field whose None means "not set")."""
    return None if value is None else RANGES[key].check(value, label)


def check_rollout_work(v_samples: int, omega_samples: int, n_checks: int, control_dt_s: float) -> int:
    """The rollout checks of one control step, ``v_samples x omega_samples x n_checks``, if within
    :data:`MAX_ROLLOUT_CHECKS_PER_STEP` and, over the control period ``control_dt_s``, within
    :data:`MAX_ROLLOUT_CHECKS_PER_S`; else an error naming the fields.

    Examples
    --------
    >>> check_rollout_work(11, 21, 20, 0.1)
    4620
    >>> check_rollout_work(5000, 5000, 20, 0.1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: ... = 500000000 rollout checks per control step, more than the ...
    """
    checks = int(v_samples) * int(omega_samples) * int(n_checks)
    what = (f"dwa.v_samples x dwa.omega_samples x checks along the horizon (dwa.horizon_s / rollout_dt_s) "
            f"= {v_samples} x {omega_samples} x {n_checks} = {checks} rollout checks")
    if checks > MAX_ROLLOUT_CHECKS_PER_STEP:
        raise InvalidParameterError(f"{what} per control step, more than the limit of "
                                    f"{MAX_ROLLOUT_CHECKS_PER_STEP}")
    per_s = checks / float(control_dt_s)
    if per_s > MAX_ROLLOUT_CHECKS_PER_S:
        raise InvalidParameterError(
            f"{what} per control step of robot.dt_s = {control_dt_s:g} s are {per_s:.4g} per simulated "
            f"second, more than the limit of {MAX_ROLLOUT_CHECKS_PER_S}")
    return checks


def ranges_markdown() -> str:
    """The table of :data:`RANGES` as Markdown (what ``docs/limits.md`` prints).

    >>> ranges_markdown().splitlines()[0]
    '| field | range | what the bounds stand for |'
    """
    from homenav.local.critics.base import CRITICS

    CRITICS.names  # noqa: B018 - imports every critic module: the ranges they declare join the table
    lines = ["| field | range | what the bounds stand for |", "|---|---|---|"]
    for r in RANGES.values():
        kind = "integer " if r.integer else ""
        env = f" (`{r.env}`)" if r.env else ""
        lines.append(f"| `{r.key}` | {kind}{r.text(default=True)}{env} | {r.why} |")
    return "\n".join(lines) + "\n"


#: The markers of the generated section of ``docs/limits.md``.
DOC_BEGIN = "<!-- begin: generated by `python -m homenav.limits docs/limits.md` -->"
DOC_END = "<!-- end: generated -->"


def write_doc_section(path: str) -> bool:
    """Rewrite the generated section of the Markdown file ``path``; True if it changed."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    head, sep, rest = text.partition(DOC_BEGIN)
    _, sep2, tail = rest.partition(DOC_END)
    if not sep or not sep2:
        raise ValueError(f"{path} has no section between {DOC_BEGIN!r} and {DOC_END!r}")
    new = f"{head}{DOC_BEGIN}\n{ranges_markdown()}{DOC_END}{tail}"
    if new != text:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(new)
    return new != text


if __name__ == "__main__":  # pragma: no cover - the docs' generator
    if len(sys.argv) != 2:
        sys.exit("usage: python -m homenav.limits docs/limits.md")
    from homenav import limits as _module  # the imported module: the one critics declare their ranges in

    print("rewritten" if _module.write_doc_section(sys.argv[1]) else "up to date")
