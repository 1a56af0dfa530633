"""``homenav/HomeNav-v0``: one homenav navigation episode as a Gymnasium environment.

Every ``reset()`` builds a :class:`homenav.sim.Scenario` (map, start, goal, moving obstacles) and
starts an :class:`homenav.sim.episode.Episode` on it; every ``step(action)`` is one control period
(0.1 s) of that episode with the action as the robot's command. The global planner and the
waypoint strategy still run (the observation holds the tracked waypoint); the command is the
policy's. Observation and actions: :mod:`homenav.gym.observation`.

Maps (``map=``): a built-in name (``"home"``, the default), a map file, a
:class:`~homenav.maps.GridMap`, ``"layouts"`` (a new seeded home layout of
:func:`homenav.tasks.layouts.generate_home` every reset), ``"shared"`` (one of the shared
real maps, ROS and HouseExpo, under ``HOMENAV_DATA``, drawn every reset) or a list of any of these
(one drawn every reset). Start and goal (``start``/``goal``, metres) default to the built-in map's
query on ``home`` and are otherwise drawn every reset as a connected pair of the planning grid at
least ``min_pair_distance_m`` apart (:func:`homenav.tasks.pairs.sample_pairs`).

Moving obstacles (``obstacles=``): None (the paper's two shuttling obstacles on ``home`` with its
default query, none elsewhere), an integer ``K`` (``K`` movers shuttling across the global path,
:func:`homenav.tasks.task.crossing_movers`), or a tuple of
:class:`~homenav.sim.ObstacleSpec`.

Reward (:class:`RewardConfig`, every term configurable), per step::

    progress_per_m * (cost-to-go before - cost-to-go after)      # metres along the planning grid
    + per_step
    - clearance_per_m * max(0, clearance_below_m - clearance)     # robot surface to nearest obstacle
    + arrival    (on reaching the goal)
    + collision  (on a collision)

``terminated``: the goal was reached or the robot collided; ``truncated``: the time limit
(``time_limit_s``, ``"auto"``: ``max(60 s, 4 x global path length / v_max)``). ``info``: the
outcome, time, cost-to-go, clearance, the command applied, the waypoint index, the episode's seed
and the map's name.

Seeding is Gymnasium's: ``reset(seed=s)`` reseeds the environment's generator, from which every
reset draws the map, the pair and the episode's seed (obstacle speeds), so the same seed and
actions give the same transitions. ``render_mode="rgb_array"``: the map, global path, tracked
waypoint, goal, movers and robot as an ``(H, W, 3)`` uint8 image (numpy only).

The expert: :class:`ExpertPolicy` (or :func:`expert_action`) is homenav's own navigator on the
same episode (the paper's fuzzy DWA with ``policy="fuzzy"``, ``config="paper"``); stepping the
environment with its actions is exactly the episode :func:`homenav.sim.run_episode` runs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from homenav.errors import InvalidParameterError, check_finite, check_non_negative, check_positive
from homenav.gym.observation import ActionMap, ObservationConfig, Observer
from homenav.maps.grid import GridMap
from homenav.sim.episode import Episode
from homenav.sim.scenario import PAPER_OBSTACLES, Scenario

__all__ = ["ExpertPolicy", "HomeNavEnv", "RewardConfig", "expert_action"]


@dataclass(frozen=True)
class RewardConfig:
    """The terms of the per-step reward (module docstring)."""

    progress_per_m: float = 1.0
    per_step: float = -0.01
    clearance_below_m: float = 0.1
    clearance_per_m: float = 0.0
    arrival: float = 10.0
    collision: float = -10.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_finite(f"reward {f.name}", getattr(self, f.name))
        check_non_negative("reward clearance_below_m", self.clearance_below_m)


_MAP_KINDS = ("layouts", "shared")


class HomeNavEnv(gymnasium.Env):
    """A navigation episode as a Gymnasium environment (module docstring).

    Parameters
    ----------
    map : str, GridMap or sequence
        ``"home"``, a map file, a GridMap, ``"layouts"``, ``"shared"``, or a list of these.
    obstacles : None, int or tuple of ObstacleSpec
    start, goal : (x_m, y_m), optional
        Fixed start and goal (both or neither); otherwise the map's default or a drawn pair.
    scenario : Scenario, optional
        The base of every episode's scenario (robot, planner, strategy, weight policy, limits).
    config, policy : str, optional
        Override the base scenario's navigation configuration and weight policy (the expert's).
    time_limit_s : float or "auto"
    action : {"continuous", "discrete"}
    discrete_samples : (int, int)
    reward : RewardConfig, optional
    observation : ObservationConfig, optional
    min_pair_distance_m : float
        Smallest start-goal distance of a drawn pair.
    render_mode : {None, "rgb_array"}
    sensing : str or mapping, optional
        How the robot senses (:class:`homenav.sim.sensing.SensingConfig`; default the base
        scenario's, the truth): with ``"lidar"`` the observation's pose, movers and scan are the
        robot's estimate, tracks and noisy scan, and the expert drives on them too.

    Raises
    ------
    homenav.errors.HomenavError
        A bad map, name or parameter (at construction or, for a drawn map, at ``reset``).

    Examples
    --------
    >>> import homenav.gym, gymnasium
    >>> env = gymnasium.make("homenav/HomeNav-v0", obstacles=0, time_limit_s=5.0)
    >>> obs, info = env.reset(seed=0)
    >>> sorted(obs), obs["scan"].shape
    (['goal', 'movers', 'robot', 'scan', 'waypoint'], (36,))
    >>> obs, reward, terminated, truncated, info = env.step([0.5, 0.0])
    >>> [round(c, 12) for c in info["command"]]  # clipped to what 0.1 s of acceleration allows
    [0.08, 0.0]
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, map: str | GridMap | Sequence = "home", obstacles=None, start=None, goal=None,
                 scenario: Scenario | None = None, config: str | None = None, policy: str | None = None,
                 time_limit_s: float | str = "auto", action: str = "continuous",
                 discrete_samples: tuple[int, int] = (11, 21), reward: RewardConfig | None = None,
                 observation: ObservationConfig | None = None, min_pair_distance_m: float = 2.0,
                 render_mode: str | None = None, sensing=None):
        base = Scenario() if scenario is None else scenario
        if not isinstance(base, Scenario):
            raise InvalidParameterError(f"scenario must be a Scenario, got {type(base).__name__}")
        repl: dict[str, Any] = {}
        if config is not None:
            repl["config"] = config
        if policy is not None:
            repl.update(policy=policy, policy_params={})
        if sensing is not None:  # the robot's own LiDAR: the scan observation is its noisy scan
            repl["sensing"] = sensing
        self._base = dataclasses.replace(base, **repl) if repl else base
        self._maps = self._map_choices(map)
        if (start is None) != (goal is None):
            raise InvalidParameterError("give both start and goal, or neither")
        self._start = None if start is None else _xy("start", start)
        self._goal = None if goal is None else _xy("goal", goal)
        if obstacles is not None and not isinstance(obstacles, int | tuple | list):
            raise InvalidParameterError(
                f"obstacles must be None, a count or ObstacleSpecs, got {obstacles!r}")
        if isinstance(obstacles, bool) or (isinstance(obstacles, int) and obstacles < 0):
            raise InvalidParameterError(f"obstacles must be a non-negative count, got {obstacles!r}")
        self._obstacles = tuple(obstacles) if isinstance(obstacles, list | tuple) else obstacles
        if time_limit_s != "auto":
            time_limit_s = check_positive("time_limit_s", time_limit_s)  # type: ignore[arg-type]
        self._time_limit = time_limit_s
        self._min_pair = check_positive("min_pair_distance_m", min_pair_distance_m)
        self.reward_config = RewardConfig() if reward is None else reward
        if not isinstance(self.reward_config, RewardConfig):
            raise InvalidParameterError(f"reward must be a RewardConfig, got {reward!r}")
        self.observation_config = ObservationConfig() if observation is None else observation
        if not isinstance(self.observation_config, ObservationConfig):
            raise InvalidParameterError(f"observation must be an ObservationConfig, got {observation!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidParameterError(f"unknown render_mode {render_mode!r}; valid: rgb_array")
        self.render_mode = render_mode
        robot = self._base.robot
        self.observer = Observer(self.observation_config, robot, self._base.sensing_range_m)
        self.actions = ActionMap(robot, action, discrete_samples)
        self.observation_space = self.observer.space()
        self.action_space = self.actions.space()
        self.episode: Episode | None = None
        self._renderer = None
        self._last_goal_distance = 0.0
        if len(self._maps) == 1 and self._maps[0] not in _MAP_KINDS:
            self._grid_of(self._maps[0])  # a bad fixed map fails here, with its own message

    # ------------------------------------------------------------------ maps
    @staticmethod
    def _map_choices(spec) -> list:
        if isinstance(spec, str | GridMap):
            items = [spec]
        elif isinstance(spec, Sequence) and spec and all(isinstance(s, str | GridMap) for s in spec):
            items = list(spec)
        else:
            raise InvalidParameterError(
                f"map must be a name, a file, a GridMap, 'layouts', 'shared' or a list of them, got {spec!r}")
        out: list = []
        for s in items:
            if s == "shared":
                from homenav.tasks.maps import expand_maps

                out.extend(e.spec for e in expand_maps(["ros", "houseexpo"]))
            else:
                out.append(s)
        return out

    @staticmethod
    def _grid_of(spec) -> GridMap:
        if isinstance(spec, GridMap):
            return spec
        from homenav.tasks.maps import load_grid

        return load_grid(spec)

    def _draw_scenario(self) -> Scenario:
        rng = self.np_random
        spec = self._maps[int(rng.integers(len(self._maps)))] if len(self._maps) > 1 else self._maps[0]
        if spec == "layouts":
            from homenav.tasks.maps import layout_spec

            spec = layout_spec(int(rng.integers(2**31 - 1)))
        from homenav.maps import BUILTIN_NAMES

        builtin = isinstance(spec, str) and spec in BUILTIN_NAMES
        map_value: str | GridMap = spec if builtin else self._grid_of(spec)
        s = dataclasses.replace(self._base, map=map_value, name=_label(spec))
        if self._start is not None:
            s = dataclasses.replace(s, start_xy_m=self._start, goal_xy_m=self._goal)
            default_query = False
        elif builtin:
            from homenav.maps import load_builtin

            b = load_builtin(spec)
            s = dataclasses.replace(s, start_xy_m=b.start_xy_m, goal_xy_m=b.goal_xy_m)
            default_query = True
        else:
            from homenav.tasks.pairs import sample_pairs

            (pair,) = sample_pairs(s.load_grid(), 1, int(rng.integers(2**31 - 1)), s.inflation_m,
                                   min_separation_m=self._min_pair)
            s = dataclasses.replace(s, start_xy_m=pair.start_xy_m, goal_xy_m=pair.goal_xy_m)
            default_query = False
        obs = self._obstacles
        if obs is None:
            s = dataclasses.replace(s, obstacles=PAPER_OBSTACLES if builtin and default_query else ())
        elif isinstance(obs, int):
            s = dataclasses.replace(s, obstacles=())
            if obs > 0:
                from homenav.tasks.task import crossing_movers

                s = dataclasses.replace(s, obstacles=crossing_movers(s, obs))
        else:
            s = dataclasses.replace(s, obstacles=obs)
        from homenav.tasks.task import with_time_limit

        s = with_time_limit(s, None if self._time_limit == "auto" else float(self._time_limit))
        return dataclasses.replace(s, seed=int(rng.integers(2**31 - 1)))

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a new episode (Gymnasium's ``reset``); ``options`` may hold ``"scenario"``: a
        :class:`Scenario` to run as it is (its own seed) instead of a drawn one."""
        super().reset(seed=seed)
        scenario = (options or {}).get("scenario")
        if scenario is not None:
            if not isinstance(scenario, Scenario):
                raise InvalidParameterError(f"options['scenario'] must be a Scenario, got {scenario!r}")
            s = scenario
        else:
            s = self._draw_scenario()
        ep = Episode(s, s.seed)
        ep.reset()
        if ep.done:
            raise InvalidParameterError(f"no episode on map '{s.map_label}': {ep.reason}")
        self.episode = ep
        self._renderer = None
        obs = self.observer(ep)
        self._last_goal_distance = float(ep.observe().goal_distance_m)
        return obs, self._info(None)

    def step(self, action):
        """One control period with ``action`` as the command (module docstring)."""
        ep = self.episode
        if ep is None:
            from homenav.sim.episode import EpisodeEndedError

            raise EpisodeEndedError("call reset() before step()")
        cmd = self.actions.command(action, ep.state)
        pend = ep.pending
        if pend is not None and (pend.command.v_mps, pend.command.omega_radps) == cmd:
            dec = ep.step()  # the expert's own decision (its weights and mode are logged)
        else:
            dec = ep.step(cmd)
        obs = self.observer(ep)
        o = ep.observe()  # the same observation (computed once per step)
        r = self.reward_config
        gd = float(o.goal_distance_m)
        lim = 2.0 * ep.robot.v_max_mps * ep.dt_s
        progress = (self._last_goal_distance - gd) if math.isfinite(gd + self._last_goal_distance) else 0.0
        self._last_goal_distance = gd
        clearance = o.static_clearance_m - ep.robot.radius_m
        if len(o.obstacles):
            p = np.asarray(o.obstacles.positions_xy_m, dtype=float).reshape(-1, 2)
            near = np.hypot(p[:, 0] - ep.state.x_m, p[:, 1] - ep.state.y_m) - o.obstacles.radii_m
            clearance = min(clearance, float(near.min()) - ep.robot.radius_m)
        clearance = min(clearance, ep.world.sensing_range_m - ep.robot.radius_m)
        reward = (r.progress_per_m * float(np.clip(progress, -lim, lim)) + r.per_step
                  - r.clearance_per_m * max(0.0, r.clearance_below_m - clearance))
        terminated = ep.outcome in ("reached", "collision")
        truncated = ep.outcome == "timeout"
        if ep.outcome == "reached":
            reward += r.arrival
        elif ep.outcome == "collision":
            reward += r.collision
        return obs, float(reward), terminated, truncated, self._info(dec, clearance)

    def _info(self, dec, clearance: float | None = None) -> dict:
        ep = self.episode
        assert ep is not None
        info = {
            "outcome": ep.outcome or "running", "t_s": float(ep.t_s),
            "waypoint_index": int(ep.waypoint_index),
            "goal_distance_m": float(self._last_goal_distance), "episode_seed": int(ep.seed),
            "map": ep.scenario.map_label,
            "clearance_m": float(ep.world.clearance_m(ep.state.xy) if clearance is None else clearance),
        }
        if dec is not None:
            info["command"] = (float(dec.command.v_mps), float(dec.command.omega_radps))
            info["mode"] = dec.mode
        return info

    def expert_action(self):
        """The expert's action now: homenav's navigator on this episode (see :class:`ExpertPolicy`)."""
        ep = self.episode
        if ep is None:
            from homenav.sim.episode import EpisodeEndedError

            raise EpisodeEndedError("call reset() before expert_action()")
        return self.actions.action(ep.decide().command, ep.state)

    def render(self):
        """The current frame as an ``(H, W, 3)`` uint8 array (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array" or self.episode is None:
            return None
        from homenav.gym.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.episode.grid, self.episode.path_xy)
        return self._renderer.frame(self.episode)

    def close(self) -> None:
        self._renderer = None


class ExpertPolicy:
    """homenav's own navigator as a policy on :class:`HomeNavEnv`'s observations.

    ``ExpertPolicy(env)(obs)`` is the action the navigator of ``env``'s current episode takes (the
    weight policy and configuration of the environment's scenario: ``policy="fuzzy"``,
    ``config="paper"`` is the paper's fuzzy DWA). It reads the episode, not only ``obs``: it is the
    reference a learned policy is compared with, not a function of the observation.

    Examples
    --------
    >>> import homenav.gym, gymnasium
    >>> env = gymnasium.make("homenav/HomeNav-v0", config="paper", time_limit_s=3.0)
    >>> expert = ExpertPolicy(env)
    >>> obs, info = env.reset(seed=1)
    >>> done = False
    >>> while not done:
    ...     obs, reward, terminated, truncated, info = env.step(expert(obs))
    ...     done = terminated or truncated
    >>> info["outcome"], info["mode"]
    ('timeout', 'dwa')
    """

    name = "expert"

    def __init__(self, env):
        self.env = env

    def __call__(self, observation=None):
        return expert_action(self.env)


def expert_action(env):
    """The expert's action for ``env`` (a :class:`HomeNavEnv`, wrapped or not) now."""
    return env.unwrapped.expert_action()


def _xy(what: str, v) -> tuple[float, float]:
    try:
        x, y = v
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{what} must be (x_m, y_m), got {v!r}") from None
    return check_finite(f"{what} x", x), check_finite(f"{what} y", y)


def _label(spec) -> str:
    if isinstance(spec, GridMap):
        return spec.name or "grid"
    from pathlib import Path

    p = Path(str(spec))
    return p.parent.name if p.stem == "map" and p.parent.name else p.stem or str(spec)
