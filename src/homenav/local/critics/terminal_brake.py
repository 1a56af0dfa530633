"""``terminal-brake``: a rollout must leave the robot able to brake to a stop clear of the walls.

After its horizon the robot brakes at its acceleration limit on the curvature it ends with
(:func:`homenav.local.trajectories.braking_tail_clearance`); the rollout is admissible only if that
braking tail keeps above the contact threshold too, and the tail's clearance is what the fallbacks
rank it by. Why: without it a rollout may end at speed just short of a wall, and one step later every
sample of the next window runs into it -- the robot grazes the wall with no admissible sample left
(docs/navigation.md, "A wall collision"). Not in the paper's DWA. Cost: one static-clearance query
per rollout and braking step (at most ``v / (a dt)`` steps).
"""

from __future__ import annotations

from homenav.local.critics.base import CRITICS, Veto
from homenav.local.trajectories import braking_tail_clearance


@CRITICS.register_class
class TerminalBrakeCritic:
    """Vetoes rollouts after which the robot could not stop clear of walls (module docstring)."""

    name = "terminal-brake"
    #: scores every checked pose of every rollout (the work estimate of homenav.sim.work counts it)
    reads_poses = True
    veto = True

    def prepare(self, ctx) -> None:
        self._grid = ctx.grid
        self._robot = ctx.robot
        self._threshold_m = ctx.static_threshold_m

    def score(self, rollouts) -> Veto:
        rb = self._robot
        tail = braking_tail_clearance(rollouts, self._grid, rb.radius_m, rb.accel_max_mps2)
        return Veto(tail > self._threshold_m, clearance_m=tail)
