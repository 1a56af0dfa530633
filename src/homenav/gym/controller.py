"""A policy of :class:`homenav.gym.HomeNavEnv`'s observations, run inside homenav's own episodes."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from homenav.gym.observation import ActionMap, ObservationConfig, Observer


class PolicyController:
    """``controller(episode) -> (v, omega)``: the command a policy of observations gives.

    An :class:`~homenav.sim.episode.Episode` controller (the ``controller`` of
    :func:`homenav.sim.run_episode` and of :func:`homenav.experiments.evaluate.run_tasks`): it builds
    the observation :class:`~homenav.gym.HomeNavEnv` would give for the episode's current step,
    calls ``policy(observation)`` and maps its action as the environment does. The episode clips
    the command to the dynamic window.

    Parameters
    ----------
    policy : callable
        ``policy(observation dict) -> action`` (e.g. a trained model's ``predict`` wrapped).
    observation : ObservationConfig, optional
        Must be the one the policy was trained with.
    action : {"continuous", "discrete"}
    discrete_samples : (int, int)
    name : str
        The label of the benchmark rows (their ``policy`` column).

    Examples
    --------
    >>> import dataclasses
    >>> from homenav.sim import Scenario, run_episode
    >>> def towards_waypoint(obs):                     # a stand-in for a learned policy
    ...     x, y = obs["waypoint"]
    ...     return [0.3, max(-0.5, min(0.5, 2.0 * float(y)))]
    >>> s = dataclasses.replace(Scenario(), obstacles=(), time_limit_s=3.0)
    >>> r = run_episode(s, controller=PolicyController(towards_waypoint))
    >>> r.metrics.steps, int(r.log.mode[0])            # 5: an external command
    (30, 5)
    """

    def __init__(self, policy: Callable[[dict], Any], observation: ObservationConfig | None = None,
                 action: str = "continuous", discrete_samples: tuple[int, int] = (11, 21),
                 name: str = "learned"):
        self.policy = policy
        self.observation = ObservationConfig() if observation is None else observation
        self.kind = action
        self.discrete_samples = discrete_samples
        self.name = name
        self._cache: tuple | None = None

    def _maps(self, episode) -> tuple[Observer, ActionMap]:
        key = (episode.robot, episode.scenario.sensing_range_m)
        if self._cache is None or self._cache[0] != key:
            self._cache = (key, Observer(self.observation, episode.robot, episode.scenario.sensing_range_m),
                           ActionMap(episode.robot, self.kind, self.discrete_samples))
        return self._cache[1], self._cache[2]

    def __call__(self, episode) -> tuple[float, float]:
        observer, actions = self._maps(episode)
        return actions.command(self.policy(observer(episode)), episode.state)
