"""Simulation: the world (static grid + moving obstacles), scenarios, episodes and their metrics."""

from homenav.sim.episode import Episode, EpisodeEndedError, EpisodeResult, Observation, StepLog, run_episode
from homenav.sim.metrics import OUTCOMES, EpisodeMetrics
from homenav.sim.obstacles import MovingObstacles, ObstacleSpec
from homenav.sim.scenario import PAPER_OBSTACLES, Scenario
from homenav.sim.scenario_file import (
    default_scenario_path,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
)
from homenav.sim.world import World

__all__ = [
    "OUTCOMES",
    "PAPER_OBSTACLES",
    "Episode",
    "EpisodeEndedError",
    "EpisodeMetrics",
    "EpisodeResult",
    "MovingObstacles",
    "ObstacleSpec",
    "Observation",
    "Scenario",
    "StepLog",
    "World",
    "default_scenario_path",
    "load_scenario",
    "run_episode",
    "scenario_from_dict",
    "scenario_to_dict",
]
