"""Navigation scenarios: the map, the query, the moving obstacles and every choice of an episode.

A :class:`Scenario` is a frozen, picklable dataclass; ``dataclasses.replace(s, strategy=...)``
gives a variant. Its defaults are the paper's experiment on the built-in home map (SPEC section 7):
start (0.5, 0.5) m, goal (7.5, 7.1) m, two obstacles shuttling across the global path, adaptive
JPS + look-ahead + fuzzy DWA, 60 s limit, 0.2 m goal tolerance. The paper's own obstacle positions
are not published; ours are chosen so that each obstacle's segment crosses the planned path (one in
the living room, one in the top-right room), which a test checks.

Scenario files (YAML ``.yaml``/``.yml`` or TOML ``.toml``; JSON also accepted; read and written by
:mod:`homenav.sim.scenario_file`) have the keys below;
every key is optional, missing ones take the defaults, with one exception: the default obstacles
are the paper's two on the home map, so a file that names another map and no ``obstacles`` gets
no obstacles (``obstacles: []`` says the same explicitly). A map path is relative to the file.
Files are read by :mod:`homenav.formats` (safe and bounded: at most ``HOMENAV_MAX_DOCUMENT_BYTES``,
no code runs, no alias bombs); every number is checked against its range in
:data:`homenav.limits.RANGES` (docs/limits.md) -- ``limits.time_s`` is at most
:func:`homenav.limits.max_time_limit_s` (``HOMENAV_MAX_TIME_LIMIT_S``, one hour by default), since an
episode preallocates its log.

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

from homenav.coordination import STRATEGY_NAMES
from homenav.errors import (
    QueryError,
    ScenarioError,
    shorten,
    unknown_name,
)
from homenav.limits import check_optional, check_seed, check_value
from homenav.local.robot import RobotConfig
from homenav.maps.distance import CONTACT_TOLERANCE_M, segment_clearance_m
from homenav.maps.grid import GridMap
from homenav.sim.obstacles import ObstacleSpec
from homenav.sim.pieces import (
    check_pieces,
)
from homenav.sim.sensing import SensingConfig
from homenav.sim.world import ClosedDoor, UnmappedObject, world_grid

#: The paper-scenario obstacles on the home map (metres): living room, top-right room.
PAPER_OBSTACLES = (
    ObstacleSpec((0.6, 2.1), (4.0, 2.1)),
    ObstacleSpec((6.65, 5.9), (6.65, 7.1)),
)


#: the numeric fields checked against :data:`homenav.limits.RANGES` (field -> key of the table)
_RANGE_KEYS = {"time_limit_s": "limits.time_s", "goal_tolerance_m": "limits.goal_tolerance_m",
               "sensing_range_m": "limits.sensing_range_m",
               "obstacle_redraw_period_s": "obstacle_redraw_period_s", "map_resolution_m": "map_resolution_m",
               "plan_inflation_m": "plan_inflation_m"}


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
    #: :class:`homenav.sim.navigator_config.NavigatorConfig` fields (rotation shim, recovery, guide).
    navigator_params: dict = field(default_factory=dict)
    #: What the unknown cells of a map loaded from a file become: ``"occupied"`` (the safe
    #: default) or ``"free"`` (only ROS maps have unknown cells; a GridMap is used as given).
    unknown: str = "occupied"
    #: How the robot senses the world (:class:`homenav.sim.sensing.SensingConfig`): the truth
    #: (``"ground-truth"``, the paper's setting) or a LiDAR with odometry (``"lidar"``).
    sensing: SensingConfig = field(default_factory=SensingConfig)
    #: Static objects in the world that the map does not have (:class:`homenav.sim.world.UnmappedObject`).
    unmapped: tuple[UnmappedObject, ...] = ()
    #: Doors closed in the world, open on the map (:class:`homenav.sim.world.ClosedDoor`).
    closed_doors: tuple[ClosedDoor, ...] = ()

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
            h = check_value("start_heading_rad", self.start_heading_rad)
            object.__setattr__(self, "start_heading_rad", h)
        obs = tuple(self.obstacles)
        if not all(isinstance(o, ObstacleSpec) for o in obs):
            raise ScenarioError("scenario obstacles must be ObstacleSpec objects")
        check_value("obstacles (count)", len(obs), "number of obstacles")
        object.__setattr__(self, "obstacles", obs)
        object.__setattr__(self, "sensing", SensingConfig.coerce(self.sensing))
        for key, cls in (("unmapped", UnmappedObject), ("closed_doors", ClosedDoor)):
            items = tuple(getattr(self, key))
            if not all(isinstance(o, cls) for o in items):
                raise ScenarioError(f"scenario {key} must be {cls.__name__} objects")
            object.__setattr__(self, key, items)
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
        check_value("seed", self.seed, "scenario seed")
        # ranges: homenav.limits (the time limit's is HOMENAV_MAX_TIME_LIMIT_S: an episode
        # preallocates its log for the whole limit)
        for key, table_key in _RANGE_KEYS.items():
            check = check_optional if key in ("map_resolution_m", "plan_inflation_m") else check_value
            object.__setattr__(self, key, check(table_key, getattr(self, key), key))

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
        _check_world_changes(s, grid)
        check_pieces((s.strategy, s.effective_strategy_params()), (s.planner, s.planner_params),
                     (s.policy, s.policy_params), s.effective_dwa_params(), s.effective_navigator_params(),
                     s.robot)
        return s

    def world_grid(self) -> GridMap:
        """The world's truth: the map with the unmapped objects and closed doors in it."""
        return world_grid(self.load_grid(), self.unmapped, self.closed_doors)


def _check_world_changes(s: Scenario, grid: GridMap) -> None:
    """Unmapped objects and closed doors inside the map, and clear of the robot's start and goal."""
    from homenav.maps.distance import static_clearance_m

    for k, o in enumerate(s.unmapped):
        _check_point(grid, o.centre_xy_m, f"unmapped object {k} centre", err=ScenarioError)
    for k, d in enumerate(s.closed_doors):
        for end in ("a", "b"):
            xy = getattr(d, f"{end}_xy_m")
            left, right, bottom, top = grid.extent_m()
            if not (left <= xy[0] <= right and bottom <= xy[1] <= top):
                raise ScenarioError(f"closed door {k} end {end} {_fmt(xy)} is outside the map")
    if not s.unmapped and not s.closed_doors:
        return
    world = s.world_grid()
    r = s.robot.radius_m
    for what, xy in (("start", s.start_xy_m), ("goal", s.goal_xy_m)):
        if static_clearance_m(world, xy) < r - CONTACT_TOLERANCE_M:
            raise ScenarioError(f"an unmapped object or closed door is on the robot at the {what} {_fmt(xy)} "
                                f"(closer than its radius {r:g} m)")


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
        table = "start" if key == "start_xy_m" else "goal"
        return check_value(table, v[0], key), check_value(table, v[1], key)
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
