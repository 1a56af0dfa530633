"""Helpers for the local layer's tests: rollouts, critic judgements and DWA steps in one call."""

from __future__ import annotations

from homenav.local.context import StepContext
from homenav.local.dwa import DWA, DWAConfig
from homenav.local.generators import make_generator
from homenav.local.pipelines import PIPELINES
from homenav.local.robot import RobotConfig

ROBOT = RobotConfig()


def context(grid, state, waypoint, robot=ROBOT, **fields) -> StepContext:
    return StepContext(state, waypoint, grid, robot, **fields)


def roll(grid, state, waypoint, model="ramp", v_samples=7, w_samples=9, robot=ROBOT, generator=None,
         config=None, **fields):
    """The rollouts of one step from ``state`` toward ``waypoint`` (``generator``: its options)."""
    cfg = config or DWAConfig(v_samples=v_samples, omega_samples=w_samples)
    gen = make_generator(model, robot, cfg, **(generator or {}))
    return gen.roll(context(grid, state, waypoint, robot, **fields))


def judge(critic, rollouts, ctx: StepContext):
    """``critic``'s judgement of ``rollouts`` in the step ``ctx``."""
    critic.prepare(ctx)
    return critic.score(rollouts)


def dwa(pipeline: str = "paper", changes: dict | None = None, robot=ROBOT, **config) -> DWA:
    """The built-in pipeline ``pipeline`` changed as a scenario's dwa mapping would change it."""
    p = PIPELINES[pipeline] if not changes else PIPELINES[pipeline].overridden(changes)
    return DWA(DWAConfig(**config), robot, p)


def evaluate(d: DWA, state, waypoint, grid, obstacles=None, reference=False, **fields):
    return d.evaluate(d.context(state, waypoint, grid, obstacles, **fields), reference=reference)
