"""Navigation scenarios: the map, the query, the moving obstacles and every choice of an episode.

A :class:`Scenario` is a frozen, picklable dataclass; ``dataclasses.replace(s, strategy=...)``
gives a variant. Its defaults are the paper's experiment on the built-in home map (SPEC section 7):
start (0.5, 0.5) m, goal (7.5, 7.1) m, two obstacles shuttling across the global path, adaptive
JPS + look-ahead + fuzzy DWA, 60 s limit, 0.2 m goal tolerance. The paper's own obstacle positions
are not published; ours are chosen so that each obstacle's segment crosses the planned path (one in
the living room, one in the top-right room), which a test checks.

Scenario files (YAML ``.yaml``/``.yml`` or TOML ``.toml``; JSON also accepted) have the keys below;
every key is optional, missing ones take the defaults, with one exception: the default obstacles
are the paper's two on the home map, so a file that names another map and no ``obstacles`` gets
no obstacles (``obstacles: []`` says the same explicitly). A map path is relative to the file.
Files are read by :mod:`homenav.formats` (safe and bounded: at most ``HOMENAV_MAX_DOCUMENT_BYTES``,
no code runs, no alias bombs); ``limits.time_s`` is at most :func:`homenav.limits.max_time_limit_s`
(``HOMENAV_MAX_TIME_LIMIT_S``, one hour by default), since an episode preallocates its log.

.. code-block:: yaml

    name: paper-home
    map: home                      # built-in name or a map file (.map/.yaml/.json/.png)
    map_resolution_m: 0.05         # only for formats without their own resolution
    unknown: occupied              # or free: what a ROS map's unknown cells become
    start: [0.5, 0.5]              # metres
    goal: [7.5, 7.1]
    start_heading_deg: 45          # or start_heading_rad; default: facing the first waypoint
    seed: 0
    obstacles:
      - {start: [0.6, 2.1], end: [4.0, 2.1], radius_m: 0.2, speed_mps: [0.5, 1.0]}
    obstacle_redraw_period_s: 1.0
    obstacle_motion: shuttle       # or one-pass, one-pass-stay (homenav.sim.obstacles.MOTIONS)
    robot: {radius_m: 0.15, v_max_mps: 0.8}      # any RobotConfig field
    planner: adaptive-jps          # or {name: adaptive-jps, alpha: 0.25}
    strategy: {name: look-ahead, base_distance_m: 1.2}
    policy: fuzzy
    dwa: {horizon_s: 2.0}          # DWAConfig fields; pipeline, generator, critics, selectors
    limits: {time_s: 60, goal_tolerance_m: 0.2, sensing_range_m: 3.0}

:meth:`Scenario.validate` checks what needs the map (start, goal and obstacle endpoints free and
inside, no obstacle on the robot at the start, names known) and raises
:class:`homenav.errors.ScenarioError`, :class:`~homenav.errors.QueryError` or
:class:`~homenav.errors.InvalidParameterError` naming the problem.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from homenav.coordination import STRATEGY_NAMES
from homenav.errors import (
    HomenavError,
    InvalidParameterError,
    MapFormatError,
    QueryError,
    ScenarioError,
    check_finite,
    check_non_negative,
    check_positive,
    shorten,
    unknown_name,
)
from homenav.formats import kind_of, read_document
from homenav.limits import check_seed, max_time_limit_s
from homenav.local.robot import RobotConfig
from homenav.maps.distance import CONTACT_TOLERANCE_M, segment_clearance_m
from homenav.maps.grid import GridMap
from homenav.sim.obstacles import ObstacleSpec
from homenav.sim.pieces import (
    build_navigator_config,
    build_planner,
    build_policy,
    build_strategy,
    check_pieces,
    split_dwa_params,
)

#: The paper-scenario obstacles on the home map (metres): living room, top-right room.
PAPER_OBSTACLES = (
    ObstacleSpec((0.6, 2.1), (4.0, 2.1)),
    ObstacleSpec((6.65, 5.9), (6.65, 7.1)),
)


@dataclass(frozen=True)
class Scenario:
    """Everything one navigation episode needs (all positions in world metres)."""

    name: str = "paper-home"
    #: a built-in map name, a map file path, or a :class:`GridMap` itself
    map: str | GridMap = "home"
    map_resolution_m: float | None = None
    start_xy_m: tuple[float, float] | None = (0.5, 0.5)
    goal_xy_m: tuple[float, float] | None = (7.5, 7.1)
    start_heading_rad: float | None = None
    obstacles: tuple[ObstacleSpec, ...] = PAPER_OBSTACLES
    obstacle_redraw_period_s: float = 1.0
    #: how the obstacles move between their ends (:data:`homenav.sim.obstacles.MOTIONS`): ``"shuttle"``
    #: back and forth (SPEC's reading), ``"one-pass"`` start to end once, then gone from the world,
    #: ``"one-pass-stay"`` start to end once, then standing at the end
    obstacle_motion: str = "shuttle"
    robot: RobotConfig = field(default_factory=RobotConfig)
    planner: str = "adaptive-jps"
    planner_params: dict = field(default_factory=dict)
    strategy: str = "look-ahead"
    strategy_params: dict = field(default_factory=dict)
    policy: str = "fuzzy"
    policy_params: dict = field(default_factory=dict)
    dwa_params: dict = field(default_factory=dict)
    seed: int = 0
    time_limit_s: float = 60.0
    goal_tolerance_m: float = 0.2
    sensing_range_m: float = 3.0
    #: The global path is planned on the map inflated by this radius (None: the robot's radius), so
    #: that it keeps the robot's body off the walls; 0 plans on the raw grid, as the paper's Table 9.
    plan_inflation_m: float | None = None
    #: The named navigation configuration (:mod:`homenav.sim.presets`): ``"default"`` (everything
    #: that makes the robot arrive) or ``"paper"`` (the paper's method); it fills the DWA and
    #: navigator parameters that ``dwa_params`` / ``navigator_params`` leave unset.
    config: str = "default"
    #: :class:`homenav.sim.navigator.NavigatorConfig` fields (rotation shim, recovery, guide).
    navigator_params: dict = field(default_factory=dict)
    #: What the unknown cells of a map loaded from a file become: ``"occupied"`` (the safe
    #: default) or ``"free"`` (only ROS maps have unknown cells; a GridMap is used as given).
    unknown: str = "occupied"

    def __post_init__(self) -> None:
        if not isinstance(self.map, GridMap):
            if not isinstance(self.map, str | os.PathLike) or not os.fspath(self.map):
                raise ScenarioError(
                    f"scenario map must be a built-in name, a file path or a GridMap, got {self.map!r}")
            object.__setattr__(self, "map", os.fspath(self.map))
        for key in ("start_xy_m", "goal_xy_m"):
            v = getattr(self, key)
            if v is not None:
                object.__setattr__(self, key, _pair(key, v))
        if self.start_heading_rad is not None:
            h = check_finite("start_heading_rad", self.start_heading_rad)
            object.__setattr__(self, "start_heading_rad", h)
        obs = tuple(self.obstacles)
        if not all(isinstance(o, ObstacleSpec) for o in obs):
            raise ScenarioError("scenario obstacles must be ObstacleSpec objects")
        object.__setattr__(self, "obstacles", obs)
        if not isinstance(self.robot, RobotConfig):
            raise ScenarioError(f"scenario robot must be a RobotConfig, got {type(self.robot).__name__}")
        if not isinstance(self.unknown, str) or self.unknown not in ("occupied", "free"):
            raise ScenarioError(f"scenario unknown must be free or occupied, got {shorten(self.unknown)}")
        for key in ("planner", "strategy", "policy"):
            if not isinstance(getattr(self, key), str):
                raise ScenarioError(f"scenario {key} must be a name, got {getattr(self, key)!r}")
        from homenav.sim.presets import PRESETS

        if self.config not in PRESETS:
            raise unknown_name("configuration", self.config, PRESETS)
        for key in ("planner_params", "strategy_params", "policy_params", "dwa_params", "navigator_params"):
            v = getattr(self, key)
            if not isinstance(v, dict):
                raise ScenarioError(f"scenario {key} must be a mapping, got {v!r}")
            object.__setattr__(self, key, dict(v))
        if self.strategy not in STRATEGY_NAMES:
            raise unknown_name("waypoint strategy", self.strategy, STRATEGY_NAMES)
        from homenav.sim.obstacles import MOTIONS

        if self.obstacle_motion not in MOTIONS:
            raise unknown_name("obstacle motion", self.obstacle_motion, MOTIONS)
        object.__setattr__(self, "seed", check_seed("scenario seed", self.seed, ScenarioError))
        for key in ("time_limit_s", "goal_tolerance_m", "sensing_range_m", "obstacle_redraw_period_s"):
            object.__setattr__(self, key, check_positive(key, getattr(self, key)))
        if self.time_limit_s > max_time_limit_s():  # an episode preallocates its log for the whole limit
            from homenav.limits import over_limit

            raise over_limit("time_limit_s", f"{self.time_limit_s:g} s", f"{max_time_limit_s():g} s",
                             "HOMENAV_MAX_TIME_LIMIT_S")
        if self.map_resolution_m is not None:
            res = check_positive("map_resolution_m", self.map_resolution_m)
            object.__setattr__(self, "map_resolution_m", res)
        if self.plan_inflation_m is not None:
            infl = check_non_negative("plan_inflation_m", self.plan_inflation_m)
            object.__setattr__(self, "plan_inflation_m", infl)

    def effective_dwa_params(self) -> dict:
        """The DWA parameters the episode uses: the configuration's, overridden by ``dwa_params``."""
        from homenav.sim.presets import PRESETS

        return {**PRESETS[self.config].get("dwa", {}), **self.dwa_params}

    def effective_strategy_params(self) -> dict:
        """The waypoint strategy's parameters: the configuration's for this strategy, overridden by
        ``strategy_params``."""
        from homenav.sim.presets import PRESETS

        return {**PRESETS[self.config].get("strategy", {}).get(self.strategy, {}), **self.strategy_params}

    def effective_navigator_params(self) -> dict:
        """The navigator parameters the episode uses: the configuration's, overridden by
        ``navigator_params``."""
        from homenav.sim.presets import PRESETS

        return {**PRESETS[self.config].get("navigator", {}), **self.navigator_params}

    @property
    def inflation_m(self) -> float:
        """The inflation radius the global path is planned with."""
        return self.robot.radius_m if self.plan_inflation_m is None else self.plan_inflation_m

    # ------------------------------------------------------------------ map
    def load_grid(self) -> GridMap:
        """The scenario's map (loaded once per process per map spec; a GridMap as given)."""
        if isinstance(self.map, GridMap):
            return self.map
        return _load_grid(self.map, self.map_resolution_m, self.unknown)

    @property
    def map_label(self) -> str:
        """The map as text: its spec, or a GridMap's name."""
        if isinstance(self.map, GridMap):
            return self.map.name or f"<{self.map.rows} x {self.map.cols} grid>"
        return self.map

    def resolved(self) -> Scenario:
        """This scenario with the start and goal filled in from the built-in map's defaults if missing."""
        if self.start_xy_m is not None and self.goal_xy_m is not None:
            return self
        from homenav.maps import BUILTIN_NAMES, load_builtin

        if isinstance(self.map, GridMap) or self.map not in BUILTIN_NAMES:
            missing = "start" if self.start_xy_m is None else "goal"
            raise ScenarioError(
                f"scenario on map '{self.map_label}' needs a {missing} in metres (only built-in maps have "
                f"defaults): give --{missing} X,Y on the command line or '{missing}: [x, y]' in a "
                "scenario file"
            )
        b = load_builtin(self.map)
        return dataclasses.replace(self, start_xy_m=self.start_xy_m or b.start_xy_m,
                                   goal_xy_m=self.goal_xy_m or b.goal_xy_m)

    def validate(self) -> Scenario:
        """Check everything that needs the map and the registries; returns the resolved scenario."""
        s = self.resolved()
        assert s.start_xy_m is not None and s.goal_xy_m is not None  # resolved() fills both or raises
        grid = s.load_grid()
        r = s.robot.radius_m
        for what, xy in (("start", s.start_xy_m), ("goal", s.goal_xy_m)):
            _check_point(grid, xy, what)
        tol = CONTACT_TOLERANCE_M
        d_start = segment_clearance_m(grid, s.start_xy_m, cap_m=r + 1.0)
        if r > 0 and d_start < r - tol:
            raise ScenarioError(
                f"start {_fmt(s.start_xy_m)} is {d_start:.3f} m from the nearest wall, closer than the "
                f"robot radius {r:g} m: the robot would start inside the wall"
            )
        d_goal = segment_clearance_m(grid, s.goal_xy_m, cap_m=r + 1.0)
        if r > 0 and d_goal < r - tol:
            _check_goal_reachable(s, grid, d_goal)
        for k, o in enumerate(s.obstacles):
            for end in ("start", "end"):
                xy = getattr(o, f"{end}_xy_m")
                _check_point(grid, xy, f"obstacle {k} {end}", err=ScenarioError)
                if segment_clearance_m(grid, xy, cap_m=o.radius_m) < o.radius_m - tol:
                    raise ScenarioError(
                        f"obstacle {k} {end} {_fmt(xy)} is closer than its radius {o.radius_m:g} m to a wall"
                    )
            gap = math.hypot(o.start_xy_m[0] - s.start_xy_m[0], o.start_xy_m[1] - s.start_xy_m[1])
            if gap < o.radius_m + r:
                raise ScenarioError(
                    f"obstacle {k} starts at {_fmt(o.start_xy_m)}, overlapping the robot at the start "
                    f"{_fmt(s.start_xy_m)} (centres {gap:.3f} m apart < {o.radius_m + r:g} m)"
                )
        check_pieces((s.strategy, s.effective_strategy_params()), (s.planner, s.planner_params),
                     (s.policy, s.policy_params), s.effective_dwa_params(), s.effective_navigator_params())
        return s


def _check_goal_reachable(s: Scenario, grid: GridMap, d_goal: float) -> None:
    """A goal closer than the robot radius to a wall: accepted if a position the robot's centre may
    hold (free on the planning grid) lies within the goal tolerance of it, else refused with the
    distances (the episode then plans to the nearest such cell, :mod:`homenav.sim.episode`)."""
    from homenav.sim.route import goal_cells_within

    near = goal_cells_within(grid, grid.inflated(s.inflation_m), s.goal_xy_m, s.goal_tolerance_m)
    if near:
        return
    r = s.robot.radius_m
    raise ScenarioError(
        f"goal {_fmt(s.goal_xy_m)} is {d_goal:.3f} m from the nearest wall, closer than the robot radius "
        f"{r:g} m, and no position the robot's centre can hold lies within the goal tolerance "
        f"{s.goal_tolerance_m:g} m of it"
    )


@functools.lru_cache(maxsize=16)
def _load_grid(spec: str, resolution_m: float | None, unknown: str = "occupied") -> GridMap:
    from homenav.maps import load_map

    return load_map(spec, resolution_m, unknown)


def _fmt(xy) -> str:
    return f"({xy[0]:g}, {xy[1]:g}) m"


def _pair(key: str, v) -> tuple[float, float]:
    try:
        if isinstance(v, str) or len(v) != 2:
            raise TypeError
        return check_finite(key, v[0]), check_finite(key, v[1])
    except (TypeError, IndexError):
        raise ScenarioError(f"scenario {key} must be an (x, y) pair in metres, got {v!r}") from None


def _check_point(grid: GridMap, xy, what: str, err=QueryError) -> None:
    left, right, bottom, top = grid.extent_m()
    x, y = xy
    label = f" '{grid.name}'" if grid.name else ""
    if not (left <= x < right and bottom <= y < top):
        raise err(
            f"{what} {_fmt(xy)} is outside the map{label} "
            f"(x in [{left:g}, {right:g}), y in [{bottom:g}, {top:g}))"
        )
    r, c = (int(v) for v in grid.world_to_cell(xy))
    if grid.occupied[r, c]:
        raise err(f"{what} {_fmt(xy)} is in an obstacle (cell row {r}, col {c}) of the map{label}")


# ------------------------------------------------------------------ files
_TOP_KEYS = {
    "name", "map", "map_resolution_m", "start", "goal", "start_heading_deg", "start_heading_rad", "seed",
    "obstacles", "obstacle_redraw_period_s", "obstacle_motion", "robot", "planner", "strategy", "policy",
    "dwa", "limits", "plan_inflation_m", "config", "navigator", "unknown",
}
_LIMIT_KEYS = {"time_s": "time_limit_s", "goal_tolerance_m": "goal_tolerance_m",
               "sensing_range_m": "sensing_range_m"}
_OBSTACLE_KEYS = {"start", "end", "radius_m", "speed_mps"}


def default_scenario_path() -> Path:
    """The shipped scenario file of the paper's experiment (equal to ``Scenario()``)."""
    return Path(str(resources.files("homenav.sim") / "data" / "paper_home.yaml"))


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read a scenario file (YAML, TOML or JSON by suffix); errors name the file and the key.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.yaml``/``.yml``, ``.toml`` or ``.json`` file with the keys of the module doc.

    Returns
    -------
    Scenario
        Not yet validated against its map (see :meth:`Scenario.validate`).

    Raises
    ------
    MapFormatError
        A missing, unreadable, oversized or malformed file, an unknown key or a bad value.

    Examples
    --------
    >>> s = load_scenario(default_scenario_path())
    >>> s.name, s.map, len(s.obstacles)
    ('paper-home', 'home', 2)
    """
    path = Path(path)
    kind = kind_of(path)
    if kind is None:
        raise MapFormatError(path, f"unknown scenario format {path.suffix or '(none)'!r}; "
                             "use .yaml, .toml or .json")
    data = read_document(path, kind)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise MapFormatError(path, f"a scenario must be a mapping of keys, got {type(data).__name__}")
    return scenario_from_dict(data, path)


def scenario_from_dict(data: dict, path: str | os.PathLike = "<scenario>") -> Scenario:
    """A :class:`Scenario` from the file layout above; ``path`` for messages and relative map paths."""
    path = Path(path)

    def bad(key: str, msg: str):
        return MapFormatError(path, msg, key=key)

    for key in data:
        if key not in _TOP_KEYS:
            raise bad(_key(key), f"unknown key; valid keys: {', '.join(sorted(_TOP_KEYS))}")
    kw: dict = {}
    try_field = _FieldReader(path)
    if "name" in data:
        n = data["name"]
        if isinstance(n, bool) or not isinstance(n, str | int | float) or len(str(n)) > _MAX_NAME_CHARS:
            raise bad("name", f"must be a text of at most {_MAX_NAME_CHARS} characters, got {shorten(n)}")
        kw["name"] = str(n)
    if "map" in data:
        m = data["map"]
        if not isinstance(m, str) or not m or "\0" in m:
            raise bad("map", f"must be a built-in map name or a file path, got {shorten(m)}")
        from homenav.maps import BUILTIN_NAMES

        if m not in BUILTIN_NAMES and not Path(m).is_absolute():
            m = str((path.parent / m).resolve())
        kw["map"] = m
    if "unknown" in data:
        u = data["unknown"]
        if not isinstance(u, str) or u not in ("occupied", "free"):
            raise bad("unknown", f"must be free or occupied, got {shorten(u)}")
        kw["unknown"] = u
    if "map_resolution_m" in data:
        kw["map_resolution_m"] = try_field.positive("map_resolution_m", data["map_resolution_m"])
    if "plan_inflation_m" in data:
        v = try_field.number("plan_inflation_m", data["plan_inflation_m"])
        if v < 0:
            raise bad("plan_inflation_m", f"must be >= 0, got {v!r}")
        kw["plan_inflation_m"] = v
    for key, field_name in (("start", "start_xy_m"), ("goal", "goal_xy_m")):
        if key in data:
            kw[field_name] = try_field.pair(key, data[key])
    if "start_heading_deg" in data and "start_heading_rad" in data:
        raise bad("start_heading_deg", "give start_heading_deg or start_heading_rad, not both")
    if "start_heading_deg" in data:
        deg = try_field.number("start_heading_deg", data["start_heading_deg"])
        kw["start_heading_rad"] = math.radians(deg)
    if "start_heading_rad" in data:
        kw["start_heading_rad"] = try_field.number("start_heading_rad", data["start_heading_rad"])
    if "seed" in data:
        s = data["seed"]
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise bad("seed", f"must be a non-negative integer, got {shorten(s)}")
        kw["seed"] = s
    if "obstacle_redraw_period_s" in data:
        kw["obstacle_redraw_period_s"] = try_field.positive("obstacle_redraw_period_s",
                                                            data["obstacle_redraw_period_s"])
    if "obstacle_motion" in data:
        from homenav.sim.obstacles import MOTIONS

        m = data["obstacle_motion"]
        if m not in MOTIONS:
            raise bad("obstacle_motion", f"unknown obstacle motion {m!r}; valid obstacle motion names: "
                      f"{', '.join(sorted(MOTIONS))}")
        kw["obstacle_motion"] = m
    if "obstacles" in data:
        kw["obstacles"] = _read_obstacles(data["obstacles"], path)
    elif kw.get("map", "home") != "home":
        kw["obstacles"] = ()  # the default obstacles are placed on the home map only
    if "robot" in data:
        kw["robot"] = _read_robot(data["robot"], path)
    for key in ("planner", "strategy", "policy"):
        if key in data:
            kw[key], kw[f"{key}_params"] = _read_choice(key, data[key], path)
    if "dwa" in data:
        d = data["dwa"]
        if not isinstance(d, dict):
            raise bad("dwa", f"must be a mapping of DWA parameters, got {shorten(d)}")
        kw["dwa_params"] = dict(d)
    if "config" in data:
        from homenav.sim.presets import CONFIG_NAMES

        c = data["config"]
        if c not in CONFIG_NAMES:
            raise bad("config", f"unknown configuration {c!r}; valid configuration names: "
                      f"{', '.join(sorted(CONFIG_NAMES))}")
        kw["config"] = c
    if "navigator" in data:
        d = data["navigator"]
        if not isinstance(d, dict):
            raise bad("navigator", f"must be a mapping of navigator parameters, got {d!r}")
        try:
            build_navigator_config(d)
        except HomenavError as exc:
            raise bad("navigator", str(exc)) from None
        kw["navigator_params"] = dict(d)
    if "limits" in data:
        lim = data["limits"]
        if not isinstance(lim, dict):
            raise bad("limits", f"must be a mapping with keys {', '.join(_LIMIT_KEYS)}, got {shorten(lim)}")
        for k, v in lim.items():
            if k not in _LIMIT_KEYS:
                raise bad(f"limits.{_key(k)}", f"unknown key; valid keys: {', '.join(_LIMIT_KEYS)}")
            kw[_LIMIT_KEYS[k]] = try_field.positive(f"limits.{k}", v)
        if "time_limit_s" in kw and kw["time_limit_s"] > max_time_limit_s():
            raise bad("limits.time_s", f"must be at most {max_time_limit_s():g} s, got "
                      f"{kw['time_limit_s']:g} (set HOMENAV_MAX_TIME_LIMIT_S to raise the limit)")
    # Names and parameters need no map: check them here, so that the error names the key.
    checks = (("planner", build_planner), ("strategy", build_strategy), ("policy", build_policy))
    for key, make in checks:
        if key in kw:
            try:
                make(kw[key], kw[f"{key}_params"])
            except HomenavError as exc:
                raise bad(key, str(exc)) from None
    if "dwa_params" in kw:
        try:
            split_dwa_params(kw["dwa_params"])
        except HomenavError as exc:
            raise bad("dwa", str(exc)) from None
    try:
        return Scenario(**kw)
    except HomenavError as exc:
        raise MapFormatError(path, str(exc)) from None


_MAX_NAME_CHARS = 200


def _key(k: object) -> str:
    """A key as it may appear in a message (keys in files are short; a fuzzed one may not be)."""
    text = " ".join(str(k).split())
    return text if len(text) <= 40 else text[:37] + "..."


class _FieldReader:
    def __init__(self, path: Path):
        self.path = path

    def number(self, key: str, v) -> float:
        if not isinstance(v, bool) and isinstance(v, int | float):
            try:
                x = float(v)
            except OverflowError:  # an int beyond a double (scenario_from_dict called directly)
                x = math.inf
            if math.isfinite(x):
                return x
        raise MapFormatError(self.path, f"must be a finite number, got {shorten(v)}", key=key)

    def positive(self, key: str, v) -> float:
        x = self.number(key, v)
        if x <= 0:
            raise MapFormatError(self.path, f"must be > 0, got {shorten(v)}", key=key)
        return x

    def pair(self, key: str, v) -> tuple[float, float]:
        if not isinstance(v, list | tuple) or len(v) != 2:
            raise MapFormatError(self.path, f"must be an [x, y] pair in metres, got {shorten(v)}", key=key)
        return self.number(key, v[0]), self.number(key, v[1])


def _read_obstacles(v, path: Path) -> tuple[ObstacleSpec, ...]:
    f = _FieldReader(path)
    if not isinstance(v, list):
        raise MapFormatError(path, f"must be a list of obstacles, got {shorten(v)}", key="obstacles")
    out = []
    for k, o in enumerate(v):
        key = f"obstacles[{k}]"
        if not isinstance(o, dict):
            raise MapFormatError(path, f"must be a mapping with start and end, got {shorten(o)}", key=key)
        for sub in o:
            if sub not in _OBSTACLE_KEYS:
                raise MapFormatError(path, f"unknown key; valid keys: {', '.join(sorted(_OBSTACLE_KEYS))}",
                                     key=f"{key}.{_key(sub)}")
        for sub in ("start", "end"):
            if sub not in o:
                raise MapFormatError(path, "missing", key=f"{key}.{sub}")
        kw: dict[str, Any] = {"start_xy_m": f.pair(f"{key}.start", o["start"]),
                              "end_xy_m": f.pair(f"{key}.end", o["end"])}
        if "radius_m" in o:
            kw["radius_m"] = f.positive(f"{key}.radius_m", o["radius_m"])
        if "speed_mps" in o:
            lo, hi = f.pair(f"{key}.speed_mps", o["speed_mps"])
            if not 0 <= lo <= hi or hi <= 0:
                raise MapFormatError(
                    path, f"must be [min, max] with 0 <= min <= max, max > 0, got {shorten(o['speed_mps'])}",
                    key=f"{key}.speed_mps")
            kw["speed_min_mps"], kw["speed_max_mps"] = lo, hi
        out.append(ObstacleSpec(**kw))
    return tuple(out)


def _read_robot(v, path: Path) -> RobotConfig:
    if not isinstance(v, dict):
        raise MapFormatError(path, f"must be a mapping of RobotConfig fields, got {shorten(v)}", key="robot")
    names = {f.name for f in dataclasses.fields(RobotConfig)}
    for k in v:
        if k not in names:
            raise MapFormatError(path, f"unknown key; valid keys: {', '.join(sorted(names))}",
                                 key=f"robot.{_key(k)}")
    f = _FieldReader(path)
    kw = {k: f.number(f"robot.{k}", x) for k, x in v.items()}
    try:
        return RobotConfig(**kw)
    except InvalidParameterError as exc:
        raise MapFormatError(path, str(exc), key="robot") from None


def _read_choice(key: str, v, path: Path) -> tuple[str, dict]:
    if isinstance(v, str):
        return v, {}
    if isinstance(v, dict):
        if "name" not in v or not isinstance(v["name"], str):
            raise MapFormatError(path, f"a mapping needs a 'name' string, got {shorten(v)}",
                                 key=f"{key}.name")
        params = {k: x for k, x in v.items() if k != "name"}
        return v["name"], params
    raise MapFormatError(path, f"must be a name or a mapping with 'name' and parameters, got {shorten(v)}",
                         key=key)


def scenario_to_dict(s: Scenario) -> dict:
    """The file layout of :func:`load_scenario` for ``s`` (for metrics records and round trips)."""
    out = {
        "name": s.name, "map": s.map_label, "start": list(s.start_xy_m) if s.start_xy_m else None,
        "goal": list(s.goal_xy_m) if s.goal_xy_m else None, "seed": s.seed,
        "obstacles": [{"start": list(o.start_xy_m), "end": list(o.end_xy_m), "radius_m": o.radius_m,
                       "speed_mps": [o.speed_min_mps, o.speed_max_mps]} for o in s.obstacles],
        "obstacle_redraw_period_s": s.obstacle_redraw_period_s,
        "obstacle_motion": s.obstacle_motion,
        "robot": dataclasses.asdict(s.robot),
        "planner": {"name": s.planner, **s.planner_params},
        "strategy": {"name": s.strategy, **s.strategy_params},
        "policy": {"name": s.policy, **s.policy_params},
        "dwa": dict(s.dwa_params),
        "config": s.config,
        "limits": {"time_s": s.time_limit_s, "goal_tolerance_m": s.goal_tolerance_m,
                   "sensing_range_m": s.sensing_range_m},
    }
    if s.navigator_params:
        out["navigator"] = dict(s.navigator_params)
    if s.map_resolution_m is not None:
        out["map_resolution_m"] = s.map_resolution_m
    if s.unknown != "occupied":
        out["unknown"] = s.unknown
    if s.plan_inflation_m is not None:
        out["plan_inflation_m"] = s.plan_inflation_m
    if s.start_heading_rad is not None:
        out["start_heading_rad"] = s.start_heading_rad
    if out["start"] is None:
        del out["start"]
    if out["goal"] is None:
        del out["goal"]
    return out
