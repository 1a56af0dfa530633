"""Occupancy grids and the map file formats homenav reads and writes.

:func:`load_map` is the one entry point the CLI and the experiments use: a built-in name
(``home``) or a path whose suffix picks the reader.
"""

from __future__ import annotations

import os
from pathlib import Path

from homenav.errors import InvalidParameterError, cut
from homenav.fileio import check_input_file
from homenav.maps.builtin import BUILTIN_NAMES, BuiltinMap, load_builtin
from homenav.maps.grid import GridMap
from homenav.maps.houseexpo import is_houseexpo_render, read_houseexpo_json, read_houseexpo_png
from homenav.maps.image import read_image
from homenav.maps.movingai import ScenarioQuery, read_map, read_scen, scen_map_path, write_map, write_scen
from homenav.maps.ros import read_ros_map, write_ros_map

__all__ = [
    "BUILTIN_NAMES",
    "BuiltinMap",
    "GridMap",
    "IMAGE_SUFFIXES",
    "MAP_SUFFIXES",
    "ScenarioQuery",
    "load_builtin",
    "load_map",
    "read_houseexpo_json",
    "read_houseexpo_png",
    "read_image",
    "read_map",
    "read_ros_map",
    "read_scen",
    "scen_map_path",
    "write_map",
    "write_ros_map",
    "write_scen",
]

IMAGE_SUFFIXES = (".png", ".pgm", ".bmp", ".gif", ".jpg", ".jpeg", ".tif", ".tiff", ".ppm", ".pbm")
MAP_SUFFIXES = (".map", ".yaml", ".yml", ".json", *IMAGE_SUFFIXES)


def load_map(spec: str | os.PathLike, resolution_m: float | None = None) -> GridMap:
    """A :class:`GridMap` from a built-in name or a file, chosen by suffix.

    * a name in :data:`BUILTIN_NAMES` (``home``): the shipped map (its own resolution);
    * ``.map``: Moving AI grid, ``resolution_m`` default 1.0 (metres = cells);
    * ``.yaml`` / ``.yml``: ROS map_server map (its resolution; unknown cells occupied);
    * ``.json``: HouseExpo plan, ``resolution_m`` default 0.1;
    * an image (``.png``, ``.pgm``, ...): a HouseExpo render (greyscale with 128 padding in the
      corners) is downsampled, ``resolution_m`` default 0.1; any other image is one cell per pixel,
      dark = occupied, ``resolution_m`` default 0.05.

    Formats that carry their own resolution (built-in, YAML) refuse a different ``resolution_m``.
    """
    if resolution_m is not None:
        from homenav.errors import check_positive

        resolution_m = check_positive("resolution_m", resolution_m)
    try:
        text = os.fspath(spec)
    except TypeError:
        raise InvalidParameterError(f"map must be a built-in name or a file path, got {spec!r}") from None
    if text in BUILTIN_NAMES:
        grid = load_builtin(text).grid
        _check_same_resolution(text, grid, resolution_m)
        return grid
    path = expand_user(text)
    suffix = path.suffix.lower()
    if suffix not in MAP_SUFFIXES:
        shown = text if len(text) <= 300 else text[:297] + "..."
        if not path.suffix and not _exists(path):
            raise InvalidParameterError(
                f"unknown map '{shown}': not a built-in map ({', '.join(BUILTIN_NAMES)}) and no such file"
            )
        suffix_shown = cut(path.suffix, 40) or "(none)"
        raise InvalidParameterError(
            f"cannot tell the format of map file '{shown}' from its suffix {suffix_shown!r}; "
            f"known suffixes: {', '.join(MAP_SUFFIXES)}"
        )
    check_input_file(path)
    if suffix == ".map":
        return read_map(path, 1.0 if resolution_m is None else resolution_m)
    if suffix in (".yaml", ".yml"):
        grid = read_ros_map(path)
        _check_same_resolution(text, grid, resolution_m)
        return grid
    if suffix == ".json":
        return read_houseexpo_json(path, 0.1 if resolution_m is None else resolution_m)
    if is_houseexpo_render(path):
        return read_houseexpo_png(path, 0.1 if resolution_m is None else resolution_m)
    return read_image(path) if resolution_m is None else read_image(path, resolution_m)


def expand_user(text: str | os.PathLike) -> Path:
    """``Path(text)`` with a leading ``~`` expanded where the home folder is known (else as given).

    >>> expand_user("~nobody-such-user/a.map").name
    'a.map'
    """
    try:
        return Path(text).expanduser()
    except RuntimeError:  # "~someone" without such a user: keep it literal, the file check reports it
        return Path(text)


def _exists(path: Path) -> bool:
    try:
        os.stat(path)
    except (OSError, ValueError):  # ValueError: an embedded NUL byte
        return False
    return True


def _check_same_resolution(spec: str, grid: GridMap, resolution_m: float | None) -> None:
    if resolution_m is not None and abs(resolution_m - grid.resolution_m) > 1e-12 * grid.resolution_m:
        raise InvalidParameterError(
            f"map '{spec}' has its own resolution {grid.resolution_m:g} m; "
            f"resolution_m={resolution_m:g} cannot be applied to it"
        )
