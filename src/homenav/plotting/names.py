"""The names tables and figures give the same concepts (no Matplotlib here, so the plain-text
commands can use them without loading it)."""

from __future__ import annotations

#: What a planner's ``PlanResult.jump_points`` are called, in tables and figures alike: JPS planners
#: return the jump points of their search, the others the turning points of their path.
JUMP_POINTS = "jump points"
TURNING_POINTS = "turning points"


def point_label(planner: str) -> str:
    """The name of ``PlanResult.jump_points`` for the planner registered as ``planner``.

    One name per concept across tables and figures: ``"jump points"`` for the JPS planners (the
    points their search jumped between), ``"turning points"`` for every other planner (the cells
    where their path changes direction).

    Parameters
    ----------
    planner : str
        A planner's registry name (``PlanResult.planner``).

    Returns
    -------
    str
        :data:`JUMP_POINTS` or :data:`TURNING_POINTS`.

    Examples
    --------
    >>> point_label("adaptive-jps"), point_label("dijkstra")
    ('jump points', 'turning points')
    """
    return JUMP_POINTS if "jps" in str(planner) else TURNING_POINTS
