"""Scenario files: YAML, TOML or JSON in the layout :mod:`homenav.sim.scenario` documents.

:func:`load_scenario` reads a file (through the bounded, safe readers of :mod:`homenav.formats`),
:func:`scenario_from_dict` turns its mapping into a :class:`~homenav.sim.scenario.Scenario` --
every key checked where it enters, so that an error names the file and the key -- and
:func:`scenario_to_dict` writes a scenario back in the same layout (for records and round trips).
"""

from __future__ import annotations

import dataclasses
import math
import os
from importlib import resources
from pathlib import Path
from typing import Any

from homenav.errors import HomenavError, InvalidParameterError, MapFormatError, shorten
from homenav.formats import kind_of, read_document
from homenav.limits import RANGES
from homenav.local.robot import RobotConfig
from homenav.sim.obstacles import ObstacleSpec
from homenav.sim.pieces import (
    build_dwa,
    build_navigator_config,
    build_planner,
    build_policy,
    build_strategy,
)
from homenav.sim.scenario import Scenario

_TOP_KEYS = {
    "name", "map", "map_resolution_m", "start", "goal", "start_heading_deg", "start_heading_rad", "seed",
    "obstacles", "obstacle_redraw_period_s", "obstacle_motion", "robot", "planner", "strategy", "policy",
    "dwa", "limits", "plan_inflation_m", "config", "navigator", "unknown", "sensing", "unmapped",
    "closed_doors",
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
    """A :class:`Scenario` from the file layout of :mod:`homenav.sim.scenario`; ``path`` for messages
    and relative map paths. Every key is read and checked where it enters, so an error names it."""
    path = Path(path)
    for key in data:
        if key not in _TOP_KEYS:
            raise MapFormatError(path, f"unknown key; valid keys: {', '.join(sorted(_TOP_KEYS))}",
                                 key=_key(key))
    f = _FieldReader(path)
    kw: dict = {}
    for reader in (_read_where, _read_query, _read_movers, _read_pieces, _read_limits, _read_world):
        kw.update(reader(data, f, kw))
    _check_pieces_named(kw, path)
    try:
        return Scenario(**kw)
    except HomenavError as exc:
        raise MapFormatError(path, str(exc)) from None


def _read_where(data: dict, f: _FieldReader, kw: dict) -> dict:
    """``name``, ``map``, ``unknown``, ``map_resolution_m``, ``plan_inflation_m``."""
    out: dict = {}
    if "name" in data:
        n = data["name"]
        if isinstance(n, bool) or not isinstance(n, str | int | float) or len(str(n)) > _MAX_NAME_CHARS:
            raise f.bad("name", f"must be a text of at most {_MAX_NAME_CHARS} characters, got {shorten(n)}")
        out["name"] = str(n)
    if "map" in data:
        m = data["map"]
        if not isinstance(m, str) or not m or "\0" in m:
            raise f.bad("map", f"must be a built-in map name or a file path, got {shorten(m)}")
        from homenav.maps import BUILTIN_NAMES

        if m not in BUILTIN_NAMES and not Path(m).is_absolute():
            m = str((f.path.parent / m).resolve())
        out["map"] = m
    if "unknown" in data:
        u = data["unknown"]
        if not isinstance(u, str) or u not in ("occupied", "free"):
            raise f.bad("unknown", f"must be free or occupied, got {shorten(u)}")
        out["unknown"] = u
    for key in ("map_resolution_m", "plan_inflation_m"):
        if key in data:
            out[key] = f.ranged(key, data[key])
    return out


def _read_query(data: dict, f: _FieldReader, kw: dict) -> dict:
    """``start``, ``goal``, the start heading (degrees or radians) and ``seed``."""
    out: dict = {}
    for key, field_name in (("start", "start_xy_m"), ("goal", "goal_xy_m")):
        if key in data:
            out[field_name] = f.pair(key, data[key])
    if "start_heading_deg" in data and "start_heading_rad" in data:
        raise f.bad("start_heading_deg", "give start_heading_deg or start_heading_rad, not both")
    if "start_heading_deg" in data:
        out["start_heading_rad"] = math.radians(f.ranged("start_heading_deg", data["start_heading_deg"]))
    if "start_heading_rad" in data:
        out["start_heading_rad"] = f.ranged("start_heading_rad", data["start_heading_rad"])
    if "seed" in data:
        out["seed"] = f.ranged("seed", data["seed"])
    return out


def _read_movers(data: dict, f: _FieldReader, kw: dict) -> dict:
    """``obstacles``, ``obstacle_redraw_period_s``, ``obstacle_motion`` (no obstacles off the home map
    unless given: the default ones are placed on it)."""
    out: dict = {}
    if "obstacle_redraw_period_s" in data:
        out["obstacle_redraw_period_s"] = f.ranged("obstacle_redraw_period_s",
                                                   data["obstacle_redraw_period_s"])
    if "obstacle_motion" in data:
        from homenav.sim.obstacles import MOTIONS

        m = data["obstacle_motion"]
        if m not in MOTIONS:
            raise f.bad("obstacle_motion", f"unknown obstacle motion {m!r}; valid obstacle motion names: "
                        f"{', '.join(sorted(MOTIONS))}")
        out["obstacle_motion"] = m
    if "obstacles" in data:
        out["obstacles"] = _read_obstacles(data["obstacles"], f.path)
    elif kw.get("map", "home") != "home":
        out["obstacles"] = ()
    return out


def _read_pieces(data: dict, f: _FieldReader, kw: dict) -> dict:
    """``robot``, ``planner``, ``strategy``, ``policy``, ``dwa``, ``config``, ``navigator``."""
    out: dict = {}
    if "robot" in data:
        out["robot"] = _read_robot(data["robot"], f.path)
    for key in ("planner", "strategy", "policy"):
        if key in data:
            out[key], out[f"{key}_params"] = _read_choice(key, data[key], f.path)
    for key, field_name in (("dwa", "dwa_params"), ("navigator", "navigator_params")):
        if key in data:
            d = data[key]
            if not isinstance(d, dict):
                raise f.bad(key, f"must be a mapping of {key} parameters, got {shorten(d)}")
            out[field_name] = dict(d)
    if "config" in data:
        from homenav.sim.presets import CONFIG_NAMES

        c = data["config"]
        if c not in CONFIG_NAMES:
            raise f.bad("config", f"unknown configuration {c!r}; valid configuration names: "
                        f"{', '.join(sorted(CONFIG_NAMES))}")
        out["config"] = c
    return out


def _read_limits(data: dict, f: _FieldReader, kw: dict) -> dict:
    """``limits``: ``time_s``, ``goal_tolerance_m``, ``sensing_range_m``."""
    out: dict = {}
    if "limits" not in data:
        return out
    lim = data["limits"]
    if not isinstance(lim, dict):
        raise f.bad("limits", f"must be a mapping with keys {', '.join(_LIMIT_KEYS)}, got {shorten(lim)}")
    for k, v in lim.items():
        if k not in _LIMIT_KEYS:
            raise f.bad(f"limits.{_key(k)}", f"unknown key; valid keys: {', '.join(_LIMIT_KEYS)}")
        out[_LIMIT_KEYS[k]] = f.ranged(f"limits.{k}", v)  # the time limit: HOMENAV_MAX_TIME_LIMIT_S
    return out


def _read_world(data: dict, f: _FieldReader, kw: dict) -> dict:
    """``sensing`` (a mode, ``lidar:PRESET`` or a mapping), ``unmapped`` (objects the map does not
    have: ``{centre: [x, y], size_m: [w, h], name: ...}``) and ``closed_doors`` (``[x1, y1, x2, y2]``
    or ``{a: [x, y], b: [x, y]}``)."""
    from homenav.sim.sensing import SensingConfig
    from homenav.sim.world import ClosedDoor, UnmappedObject

    out: dict = {}
    if "sensing" in data:
        try:
            out["sensing"] = SensingConfig.coerce(data["sensing"])
        except HomenavError as exc:
            raise f.bad("sensing", str(exc)) from None
    if "unmapped" in data:
        items = data["unmapped"]
        if not isinstance(items, list):
            raise f.bad("unmapped", f"must be a list of objects, got {shorten(items)}")
        objs = []
        for k, o in enumerate(items):
            key = f"unmapped[{k}]"
            if not isinstance(o, dict) or "centre" not in o or set(o) - {"centre", "size_m", "name"}:
                raise f.bad(key, f"must be a mapping with centre and optionally size_m, name, "
                            f"got {shorten(o)}")
            size = f.pair(f"{key}.size_m", o["size_m"], "unmapped[].size_m") if "size_m" in o else (0.4, 0.4)
            try:
                centre = f.pair(f"{key}.centre", o["centre"], "unmapped[].centre")
                objs.append(UnmappedObject(centre, size, str(o.get("name", "box"))[:60]))
            except HomenavError as exc:
                raise f.bad(key, str(exc)) from None
        out["unmapped"] = tuple(objs)
    if "closed_doors" in data:
        items = data["closed_doors"]
        if not isinstance(items, list):
            raise f.bad("closed_doors", f"must be a list of doors, got {shorten(items)}")
        doors = []
        for k, d in enumerate(items):
            key = f"closed_doors[{k}]"
            if isinstance(d, dict) and set(d) == {"a", "b"}:
                a = f.pair(f"{key}.a", d["a"], "closed_doors[]")
                b = f.pair(f"{key}.b", d["b"], "closed_doors[]")
            elif isinstance(d, list) and len(d) == 4:
                a, b = f.pair(key, d[:2], "closed_doors[]"), f.pair(key, d[2:], "closed_doors[]")
            else:
                raise f.bad(key, f"must be [x1, y1, x2, y2] or {{a: [x, y], b: [x, y]}}, got {shorten(d)}")
            doors.append(ClosedDoor(a, b))
        out["closed_doors"] = tuple(doors)
    return out


def _check_pieces_named(kw: dict, path: Path) -> None:
    """Names and parameters need no map: build each piece once here, so that the error names the key."""
    checks = (("planner", build_planner), ("strategy", build_strategy), ("policy", build_policy))
    for key, make in checks:
        if key in kw:
            try:
                make(kw[key], kw[f"{key}_params"])
            except HomenavError as exc:
                raise MapFormatError(path, str(exc), key=key) from None
    robot = kw.get("robot", RobotConfig())
    for key, field_name, build in (("dwa", "dwa_params", lambda p: build_dwa(p, robot)),
                                   ("navigator", "navigator_params", build_navigator_config)):
        if field_name in kw:
            try:
                build(kw[field_name])
            except HomenavError as exc:
                raise MapFormatError(path, str(exc), key=key) from None


_MAX_NAME_CHARS = 200


def _key(k: object) -> str:
    """A key as it may appear in a message (keys in files are short; a fuzzed one may not be)."""
    text = " ".join(str(k).split())
    return text if len(text) <= 40 else text[:37] + "..."


class _FieldReader:
    """Reads one scenario file's values; every error names the file and the key."""

    def __init__(self, path: Path):
        self.path = path

    def bad(self, key: str, msg: str) -> MapFormatError:
        return MapFormatError(self.path, msg, key=key)

    def ranged(self, key: str, v, table: str | None = None):
        """``v`` if it lies in the range of :data:`homenav.limits.RANGES` ``table`` (default ``key``)."""
        x, complaint = RANGES[table or key].verdict(v)
        if complaint:
            raise MapFormatError(self.path, complaint, key=key)
        return x

    def pair(self, key: str, v, table: str | None = None) -> tuple[float, float]:
        """An ``[x, y]`` pair, each within the range ``table`` (default ``key``)."""
        if not isinstance(v, list | tuple) or len(v) != 2:
            raise MapFormatError(self.path, f"must be an [x, y] pair in metres, got {shorten(v)}", key=key)
        return self.ranged(key, v[0], table), self.ranged(key, v[1], table)


def _read_obstacles(v, path: Path) -> tuple[ObstacleSpec, ...]:
    f = _FieldReader(path)
    if not isinstance(v, list):
        raise MapFormatError(path, f"must be a list of obstacles, got {shorten(v)}", key="obstacles")
    f.ranged("obstacles", len(v), "obstacles (count)")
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
        kw: dict[str, Any] = {"start_xy_m": f.pair(f"{key}.start", o["start"], "obstacles[].start"),
                              "end_xy_m": f.pair(f"{key}.end", o["end"], "obstacles[].end")}
        if "radius_m" in o:
            kw["radius_m"] = f.ranged(f"{key}.radius_m", o["radius_m"], "obstacles[].radius_m")
        if "speed_mps" in o:
            lo, hi = f.pair(f"{key}.speed_mps", o["speed_mps"], "obstacles[].speed_mps")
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
    kw = {k: f.ranged(f"robot.{k}", x) for k, x in v.items()}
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
    out: dict[str, Any] = {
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
    if s.sensing.hides_truth:
        c = s.sensing
        out["sensing"] = {"mode": c.mode, "lidar": dataclasses.asdict(c.lidar_config),
                          "motion_noise": dataclasses.asdict(c.motion_config), "localization": c.localization,
                          "pose_margin_sigmas": c.pose_margin_sigmas}
    if s.unmapped:
        out["unmapped"] = [{"centre": list(o.centre_xy_m), "size_m": list(o.size_m), "name": o.name}
                           for o in s.unmapped]
    if s.closed_doors:
        out["closed_doors"] = [[*d.a_xy_m, *d.b_xy_m] for d in s.closed_doors]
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
