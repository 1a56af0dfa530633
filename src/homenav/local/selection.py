"""Selection: which command a DWA step applies, as a chain of small named pieces.

After the critics have scored every rollout, the DWA hands its evaluation to a chain of selectors
(:data:`SELECTORS`), in order; each sees the score ``G`` of every sample (``-inf`` where
inadmissible) and the choice so far (None at first), and returns the choice that stands -- a
:class:`Choice`, the sample index (-1 for a command that is not a sample) with its command -- or
None. Built in:

* ``best`` -- the best admissible sample (ties: the first in sample order, v-major ascending);
  none when no sample is admissible (SPEC section 4);
* ``stall-recovery`` -- when the robot stands (v below ``speed_mps`` and |omega| below
  :data:`homenav.local.progress.STANDING_OMEGA_RADPS`) and the choice keeps it standing, the best
  admissible sample that moves forward instead, or, if none, a turn in place toward the waypoint
  (PythonRobotics' DWA turns when stuck); ``Command.recovery`` marks it. Not in SPEC;
* ``escape`` -- with nothing chosen: the sample whose first predicted collision comes latest, ties
  to the larger clearance, among the samples whose rollout stays clear of the static map; none if
  there is no such sample. Why: the movers do not yield, and stopping inside a mover's lane when
  every forward sample is predicted to collide is what ended most moving-obstacle episodes, while
  driving on usually leaves the lane before the mover arrives (docs/dwa_study.md);
* ``max-clearance`` -- with nothing chosen: the sample with the largest least clearance;
* ``stop`` -- with nothing chosen: brake as hard as the window allows (v = 0 when ``v_t <= a_max
  dt``; an instant stop from higher speed would break the acceleration limit) and turn toward the
  waypoint within the window (SPEC's fallback).

``escape``, ``max-clearance`` and ``stop`` mark their command ``fallback``. A chain that leaves a
step without a choice ends in ``stop``. Cost: O(samples) each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from homenav.limits import check_value
from homenav.local.progress import is_standing
from homenav.local.robot import wrap_angle
from homenav.local.types import Command
from homenav.registry import Registry

if TYPE_CHECKING:
    from homenav.local.evaluation import DWAEvaluation


@dataclass(frozen=True)
class Choice:
    """A selector's choice: the sample ``index`` (-1: a command that is not a sample) and its ``command``."""

    index: int
    command: Command


class Selector(Protocol):
    """A selection piece (module docstring)."""

    name: str

    def select(self, ev: DWAEvaluation, g: np.ndarray, choice: Choice | None) -> Choice | None:
        """The choice that stands after this piece."""
        ...


SELECTORS: Registry[Selector] = Registry("DWA selector")


def _turn_error(ev: DWAEvaluation) -> float:
    """Signed bearing error from the robot's heading to the waypoint."""
    st = ev.state
    wx, wy = ev.waypoint_xy_m
    return wrap_angle(math.atan2(wy - st.y_m, wx - st.x_m) - st.theta_rad)


@SELECTORS.register_class
class Best:
    """The best admissible sample (module docstring)."""

    name = "best"

    def select(self, ev: DWAEvaluation, g: np.ndarray, choice: Choice | None) -> Choice | None:
        if not ev.any_admissible:
            return None
        k = int(np.argmax(g))
        return Choice(k, ev.command(k))


@SELECTORS.register_class
class StallRecovery:
    """A standing robot that would keep standing moves forward or turns (module docstring)."""

    name = "stall-recovery"

    def __init__(self, speed_mps: float = 0.02):
        self.speed_mps = check_value("dwa.selectors.stall-recovery.speed_mps", speed_mps)

    def select(self, ev: DWAEvaluation, g: np.ndarray, choice: Choice | None) -> Choice | None:
        if choice is None or choice.index < 0:
            return choice
        k, st = choice.index, ev.state
        if not (is_standing(ev.v_mps[k], ev.omega_radps[k], self.speed_mps)
                and is_standing(st.v_mps, st.omega_radps, self.speed_mps)):
            return choice
        fwd = ev.admissible & (ev.v_mps >= self.speed_mps)
        if fwd.any():
            j = int(np.argmax(np.where(fwd, g, -np.inf)))
            return Choice(j, ev.command(j, recovery=True))
        v_lo, _, w_lo, w_hi = ev.window
        w = w_hi if _turn_error(ev) >= 0 else w_lo
        return Choice(-1, Command(float(v_lo), float(w), False, True))


@SELECTORS.register_class
class Escape:
    """With nothing admissible: the latest first collision, clear of walls (module docstring)."""

    name = "escape"

    def select(self, ev: DWAEvaluation, g: np.ndarray, choice: Choice | None) -> Choice | None:
        if choice is not None:
            return choice
        # escaping a mover must not mean driving into a wall
        clear_of_walls = ev.rollouts.min_static_clearance_m > 0.0
        if not clear_of_walls.any():
            return None
        idx = np.flatnonzero(clear_of_walls)
        k = int(idx[np.lexsort((ev.min_clearance_m[idx], ev.rollouts.collision_time_s[idx]))[-1]])
        return Choice(k, ev.command(k, fallback=True))


@SELECTORS.register_class
class MaxClearance:
    """With nothing admissible: the largest least clearance (module docstring)."""

    name = "max-clearance"

    def select(self, ev: DWAEvaluation, g: np.ndarray, choice: Choice | None) -> Choice | None:
        if choice is not None:
            return choice
        k = int(np.argmax(ev.min_clearance_m))
        return Choice(k, ev.command(k, fallback=True))


@SELECTORS.register_class
class Stop:
    """With nothing chosen: brake within the window and turn toward the waypoint (module docstring)."""

    name = "stop"

    def select(self, ev: DWAEvaluation, g: np.ndarray, choice: Choice | None) -> Choice | None:
        if choice is not None:
            return choice
        v_lo, _, w_lo, w_hi = ev.window
        w = min(max(_turn_error(ev) / ev.context.robot.dt_s, w_lo), w_hi)
        return Choice(-1, Command(float(v_lo), float(w), True))


#: the selection pieces by name
SELECTOR_NAMES = SELECTORS.names


def make_selector(name: str, **params) -> Selector:
    """The selection piece ``name`` (one of :data:`SELECTOR_NAMES`) built with ``params``.

    Raises
    ------
    homenav.errors.InvalidParameterError
        An unknown name or parameter, or a bad value.

    Examples
    --------
    >>> make_selector("stall-recovery", speed_mps=0.05).speed_mps
    0.05
    """
    return SELECTORS.make(name, **params)
