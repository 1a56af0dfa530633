"""DWA critics, chosen by name: each a small object scoring every rollout of a step.

The paper's critics ``heading``, ``clearance`` and ``velocity`` are built by the DWA from its
configuration and weighed by the weight policy; the others are added by name with a fixed weight
(``DWAConfig(critics=(("progress", 0.5), ...))``): ``progress``, ``path-distance``, ``costmap``,
``movers``, ``oscillation``. :func:`make_critic` builds one; an unknown name or parameter raises,
listing the valid ones.
"""

from __future__ import annotations

from homenav.local.critics.base import Critic, CriticInput
from homenav.local.critics.obstacles import CostmapCritic, MoverClearanceCritic, OscillationCritic
from homenav.local.critics.paper import ClearanceCritic, HeadingCritic, VelocityCritic, reachable_speed_mps
from homenav.local.critics.path import PathDistanceCritic, ProgressCritic
from homenav.registry import Registry

CRITICS: Registry[Critic] = Registry("DWA critic")
for _cls in (ProgressCritic, PathDistanceCritic, CostmapCritic, MoverClearanceCritic, OscillationCritic):
    CRITICS.register(_cls.name, _cls)
#: the critics that can be added by name (the paper's three are part of every DWA)
CRITIC_NAMES = CRITICS.names
#: the paper's critics, weighed by the weight policy
PAPER_CRITICS = ("heading", "clearance", "velocity")


def make_critic(name: str, **params) -> Critic:
    """The critic registered as ``name`` (one of :data:`CRITIC_NAMES`), built with ``params``."""
    return CRITICS.make(name, **params)


__all__ = [
    "CRITIC_NAMES",
    "PAPER_CRITICS",
    "ClearanceCritic",
    "CostmapCritic",
    "Critic",
    "CriticInput",
    "HeadingCritic",
    "MoverClearanceCritic",
    "OscillationCritic",
    "PathDistanceCritic",
    "ProgressCritic",
    "VelocityCritic",
    "make_critic",
    "reachable_speed_mps",
]
