"""Maps shipped with homenav, loadable by name (``home``)."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources

from homenav.errors import unknown_name
from homenav.formats import read_document_text
from homenav.maps.grid import GridMap
from homenav.maps.movingai import read_map


@dataclass(frozen=True)
class BuiltinMap:
    """A shipped map with its default query (world metres)."""

    grid: GridMap
    start_xy_m: tuple[float, float]
    goal_xy_m: tuple[float, float]


BUILTIN_NAMES = ("home",)


def load_builtin(name: str) -> BuiltinMap:
    if name not in BUILTIN_NAMES:
        raise unknown_name("built-in map", name, BUILTIN_NAMES)
    base = resources.files("homenav.maps") / "data"
    meta = read_document_text((base / f"{name}.yaml").read_text(), "yaml", f"built-in map {name}")
    with resources.as_file(base / meta["map"]) as p:
        grid = read_map(p, resolution_m=float(meta["resolution"]), name=name)
    return BuiltinMap(grid, tuple(meta["start_xy_m"]), tuple(meta["goal_xy_m"]))
