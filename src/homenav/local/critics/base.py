"""The critic interface: a small object that scores every rollout of a DWA step.

A critic's :meth:`~Critic.score` returns one raw term per sample, in [0, 1], higher better. The DWA
normalises each term over the admissible samples (``sum`` or ``minmax``, :mod:`homenav.local.dwa`)
and adds them up, weighted: the paper's three critics (``heading``, ``clearance``, ``velocity``)
by the weight policy's (alpha, beta, gamma), every other critic by its own fixed weight. This is
the shape of Nav2's DWB local planner (a trajectory generator plus a list of critics, each with a
scale), with the paper's critics as the default ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from homenav.local.robot import RobotConfig
from homenav.local.trajectories import Rollouts
from homenav.local.types import Command
from homenav.maps.grid import GridMap

if TYPE_CHECKING:  # for the annotation only: importing the critics does not load the guide
    from homenav.local.guide import Guide


@dataclass(frozen=True, eq=False)
class CriticInput:
    """What a critic may look at in one step.

    Attributes
    ----------
    rollouts : Rollouts
        Every sample with its rollout (clearances, poses, collision time).
    grid : GridMap
        The static map.
    obstacles : tuple of numpy.ndarray
        The perceived moving discs: positions ``(m, 2)``, velocities ``(m, 2)``, radii ``(m,)``.
    robot : RobotConfig
    guide : homenav.local.guide.Guide or None
        The global plan (path, cost-to-go, costmap); None for the paper's DWA.
    last_command : Command or None
        The command applied in the previous step.
    """

    rollouts: Rollouts
    grid: GridMap
    obstacles: tuple[np.ndarray, np.ndarray, np.ndarray]
    robot: RobotConfig
    guide: Guide | None = None
    last_command: Command | None = None


class Critic(Protocol):
    """A DWA critic (module docstring)."""

    name: str

    def score(self, inp: CriticInput) -> np.ndarray:
        """The raw term of every sample, shape ``(n,)``, in [0, 1] (higher is better)."""
        ...
