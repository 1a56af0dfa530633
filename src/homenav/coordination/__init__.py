"""Coordination layer: which point of the global path the local planner tracks (SPEC section 3)."""

from homenav.coordination.base import (
    STRATEGY_NAMES,
    WaypointContext,
    WaypointStrategy,
    advance_reached,
    make_strategy,
)
from homenav.coordination.look_ahead import SWITCH_RULES, look_ahead_distance

__all__ = [
    "STRATEGY_NAMES",
    "SWITCH_RULES",
    "WaypointContext",
    "WaypointStrategy",
    "advance_reached",
    "look_ahead_distance",
    "make_strategy",
]
