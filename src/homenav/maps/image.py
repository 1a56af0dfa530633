"""A plain image (PNG, PGM, BMP, ...) as an occupancy grid: dark pixels are obstacles.

One pixel is one cell; image row 0 is the top of the map (GridMap row 0). A pixel's grey value
``v`` (0..255; colour images: mean of the colour channels) is occupied when
``v / 255 < threshold``; with ``invert=True`` light pixels (``v / 255 >= threshold``) are.
Fully transparent pixels are occupied (outside the drawing). The lower-left corner is ``origin_xy_m``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from homenav.errors import InvalidParameterError, check_range
from homenav.maps.grid import GridMap
from homenav.maps.ros import read_image_array

#: Metres per pixel when the caller gives none (a common scan-map resolution).
DEFAULT_RESOLUTION_M = 0.05


def read_image(
    path,
    resolution_m: float = DEFAULT_RESOLUTION_M,
    threshold: float = 0.5,
    invert: bool = False,
    origin_xy_m: tuple[float, float] = (0.0, 0.0),
    name: str | None = None,
) -> GridMap:
    """Read an image file into a :class:`GridMap` (see the module doc for the pixel rule).

    Raises
    ------
    MapFormatError
        A missing, unreadable, oversized (:func:`homenav.limits.max_pixels`,
        :func:`homenav.limits.max_cells`) or damaged image.
    InvalidParameterError
        A bad ``threshold``, ``invert``, ``resolution_m`` or ``origin_xy_m``.
    """
    threshold = check_range("threshold", threshold, 0.0, 1.0)
    if not isinstance(invert, bool):
        raise InvalidParameterError(f"invert must be True or False, got {invert!r}")
    path = Path(path)
    grey, alpha = read_image_array(path)
    light = np.divide(grey, 255.0, out=grey)  # in place: the array is ours
    occ = light >= threshold if invert else light < threshold
    if alpha is not None:
        occ |= alpha == 0
    return GridMap(occ, resolution_m, origin_xy_m, path.stem if name is None else name)
