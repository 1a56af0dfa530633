"""The critic interface: small objects that judge every rollout of a DWA step, chosen by name.

A critic is built once per local planner and then, every control step, ``prepare(ctx)`` is called
once with the step's :class:`~homenav.local.context.StepContext` and ``score(rollouts)`` judges
the :class:`~homenav.local.trajectories.Rollouts`. ``score`` returns either

* a **term** -- an array ``(n,)`` in [0, 1], higher better, which the DWA normalises over the
  admissible samples and weighs by the critic's scale (a fixed number, or one of the weight
  policy's ``alpha``, ``beta``, ``gamma``: the paper's heading, clearance and velocity), or
* a :class:`Veto` -- which rollouts it admits (a constraint, like Nav2's critics that reject a
  trajectory), and, where it measured one, the clearance it judged them by (the fallbacks rank
  rollouts by the least clearance any critic saw).

This is the shape of Nav2's DWB (dwb_core's trajectory critics: ``prepare`` once per cycle, then a
score per trajectory, each with a scale). A critic registers itself in :data:`CRITICS` by class
decorator; the registry finds every module of this package on first use, so a new critic is one
module here (docs/architecture.md walks through one), or :func:`register_critic` for one of your
own elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from homenav.registry import Registry

if TYPE_CHECKING:
    from homenav.local.context import StepContext
    from homenav.local.trajectories import Rollouts

#: the weight policy's weights a critic can be weighed by (the paper's three terms)
POLICY_WEIGHTS = ("alpha", "beta", "gamma")


@dataclass(frozen=True, eq=False)
class Veto:
    """A constraint's verdict on every rollout: ``admissible`` ``(n,)`` bool; ``clearance_m``
    ``(n,)`` the least clearance it judged them by, when it measured one beyond the rollout's own
    (None otherwise)."""

    admissible: np.ndarray
    clearance_m: np.ndarray | None = None


class Critic(Protocol):
    """A DWA critic (module docstring)."""

    name: str

    def prepare(self, ctx: StepContext) -> None:
        """Take what this step's judgement needs from the context (called once per step)."""
        ...

    def score(self, rollouts: Rollouts) -> np.ndarray | Veto:
        """The term of every rollout (``(n,)`` in [0, 1], higher better) or a :class:`Veto`."""
        ...


#: every critic by name; the modules of this package are imported on first use
CRITICS: Registry[Critic] = Registry("DWA critic", discover="homenav.local.critics")


def register_critic(cls: type) -> type:
    """Register a critic class (it has ``name``, ``prepare`` and ``score``) under its ``name``; also
    usable as a class decorator.

    Examples
    --------
    >>> class Still:
    ...     name = "prefer-still-example"
    ...     def prepare(self, ctx): pass
    ...     def score(self, rollouts): return (rollouts.v_mps == 0).astype(float)
    >>> _ = register_critic(Still)
    >>> make_critic("prefer-still-example").name
    'prefer-still-example'
    """
    return CRITICS.register_class(cls)


def make_critic(name: str, **params) -> Critic:
    """The critic registered as ``name``, built with ``params``.

    Raises
    ------
    homenav.errors.InvalidParameterError
        An unknown name or parameter (the message lists the valid ones), or a bad value.

    Examples
    --------
    >>> make_critic("path-distance", scale_m=0.5).name
    'path-distance'
    """
    return CRITICS.make(name, **params)
