"""Figures and the episode viewer.

``style`` holds the shared map drawing (``draw_grid`` and friends) every figure uses; ``names`` the
one name of each concept that tables and figures share; ``viewer`` writes the interactive episode
page. The map-drawing names below are loaded on first use, so that importing
:mod:`homenav.plotting.names` does not import Matplotlib.
"""

from __future__ import annotations

import importlib

__all__ = ["COLORS", "cells_mask", "draw_cells", "draw_grid", "draw_path", "draw_points", "draw_start_goal"]


def __getattr__(name: str):
    if name in __all__:
        return getattr(importlib.import_module("homenav.plotting.style"), name)
    raise AttributeError(f"module 'homenav.plotting' has no attribute {name!r}")
