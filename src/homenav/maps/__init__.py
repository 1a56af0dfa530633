"""Occupancy grids and the map file formats homenav reads and writes."""

from homenav.maps.builtin import BUILTIN_NAMES, BuiltinMap, load_builtin
from homenav.maps.grid import GridMap

__all__ = ["BUILTIN_NAMES", "BuiltinMap", "GridMap", "load_builtin"]
