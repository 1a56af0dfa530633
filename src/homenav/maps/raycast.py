"""The exact ray caster of a range sensor: rays against the occupied squares, the map edge and movers.

Conventions are those of :mod:`homenav.maps.distance` (the one module every layer measures
obstacles with): static obstacles are the occupied cells' **squares**, and **the map edge is a
wall**. A beam from ``(x, y)`` at world angle ``a`` returns the distance to the first point of an
occupied square, of the map edge or of a moving disc, capped at ``max_range_m``; 0 when the origin
itself lies in an occupied cell, outside the map or inside a disc.

Static part: a grid traversal (Amanatides & Woo, "A fast voxel traversal algorithm", 1987) over
the cells the beam passes, O(cells crossed) per beam, in one numba call for all beams. Movers:
the closed-form ray-disc intersection. The tests check every range against
:func:`homenav.maps.distance.segment_clearance_m` (the segment up to the hit is clear, a point just
past it is not).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from homenav.errors import InvalidParameterError, check_positive
from homenav.maps.grid import GridMap

__all__ = ["beam_angles", "range_scan"]


@numba.njit(cache=True)
def _cast(occ, res, ox, oy, x0, y0, angles, max_range, centres, radii, out):  # pragma: no cover - compiled
    _cast_static(occ, res, ox, oy, x0, y0, angles, max_range, out)
    for k in range(angles.shape[0]):
        dx = math.cos(angles[k])
        dy = math.sin(angles[k])
        for j in range(radii.shape[0]):
            rx = centres[j, 0] - x0
            ry = centres[j, 1] - y0
            c2 = rx * rx + ry * ry - radii[j] * radii[j]
            if c2 <= 0.0:  # inside the disc
                out[k] = 0.0
                continue
            b = rx * dx + ry * dy  # the centre's projection on the beam
            disc = b * b - c2
            if b <= 0.0 or disc < 0.0:
                continue
            t = b - math.sqrt(disc)
            if t < out[k]:
                out[k] = t


@numba.njit(cache=True)
def _cast_static(occ, res, ox, oy, x0, y0, angles, max_range, out):  # pragma: no cover - compiled
    rows, cols = occ.shape
    width = cols * res
    height = rows * res
    fx = (x0 - ox) / res  # continuous column
    fy = (y0 - oy) / res  # continuous row counted from the bottom
    for k in range(angles.shape[0]):
        if not (0.0 <= fx < cols and 0.0 <= fy < rows):
            out[k] = 0.0
            continue
        cx = int(fx)
        cy = int(fy)
        if occ[rows - 1 - cy, cx]:
            out[k] = 0.0
            continue
        dx = math.cos(angles[k])
        dy = math.sin(angles[k])
        # the map edge along the beam
        t_edge = max_range
        if dx > 0.0:
            t_edge = min(t_edge, (ox + width - x0) / dx)
        elif dx < 0.0:
            t_edge = min(t_edge, (ox - x0) / dx)
        if dy > 0.0:
            t_edge = min(t_edge, (oy + height - y0) / dy)
        elif dy < 0.0:
            t_edge = min(t_edge, (oy - y0) / dy)
        # traversal: the beam parameter t (metres) at the next column / row boundary
        inf = 1e300
        if dx > 0.0:
            step_x = 1
            t_x = ((cx + 1) - fx) * res / dx
            dt_x = res / dx
        elif dx < 0.0:
            step_x = -1
            t_x = (cx - fx) * res / dx
            dt_x = -res / dx
        else:
            step_x = 0
            t_x = inf
            dt_x = inf
        if dy > 0.0:
            step_y = 1
            t_y = ((cy + 1) - fy) * res / dy
            dt_y = res / dy
        elif dy < 0.0:
            step_y = -1
            t_y = (cy - fy) * res / dy
            dt_y = -res / dy
        else:
            step_y = 0
            t_y = inf
            dt_y = inf
        hit = t_edge
        while True:
            if t_x < t_y:
                t = t_x
                cx += step_x
                t_x += dt_x
            else:
                t = t_y
                cy += step_y
                t_y += dt_y
            if t >= hit or cx < 0 or cx >= cols or cy < 0 or cy >= rows:
                break
            if occ[rows - 1 - cy, cx]:
                hit = t
                break
        out[k] = max(0.0, min(hit, max_range))


def beam_angles(n_beams: int, fov_rad: float = 2.0 * math.pi) -> np.ndarray:
    """``n_beams`` beam angles relative to the heading, evenly over ``fov_rad`` centred on it.

    A full circle (the default) starts at the heading and goes counter-clockwise without repeating
    it; a narrower field spans ``[-fov/2, fov/2]`` with both ends.

    Examples
    --------
    >>> np.degrees(beam_angles(4)).tolist()
    [0.0, 90.0, 180.0, 270.0]
    >>> np.degrees(beam_angles(3, math.pi)).tolist()
    [-90.0, 0.0, 90.0]
    """
    if isinstance(n_beams, bool) or not isinstance(n_beams, int | np.integer) or n_beams < 1:
        raise InvalidParameterError(f"n_beams must be a positive integer, got {n_beams!r}")
    fov = check_positive("fov_rad", fov_rad)
    if fov > 2.0 * math.pi + 1e-12:
        raise InvalidParameterError(f"fov_rad must be at most 2 pi, got {fov_rad!r}")
    if abs(fov - 2.0 * math.pi) <= 1e-12:
        return np.arange(int(n_beams)) * (2.0 * math.pi / n_beams)
    if n_beams == 1:
        return np.zeros(1)
    return np.linspace(-fov / 2.0, fov / 2.0, int(n_beams))


def range_scan(grid: GridMap, pose, angles_rad, max_range_m: float, movers_xy_m=None,
               movers_radii_m=None) -> np.ndarray:
    """Ranges (m) of beams from ``pose`` to the nearest occupied square, map edge or mover disc.

    Parameters
    ----------
    grid : GridMap
        The static map.
    pose : (x_m, y_m, theta_rad)
        The sensor's pose in the world; beam ``k`` points at ``theta_rad + angles_rad[k]``.
    angles_rad : array-like of float
        Beam angles relative to the heading (e.g. :func:`beam_angles`).
    max_range_m : float
        Range returned when nothing is hit within it (> 0).
    movers_xy_m, movers_radii_m : array-like, optional
        Moving obstacles as discs: ``(m, 2)`` centres and ``(m,)`` radii.

    Returns
    -------
    numpy.ndarray
        ``(len(angles_rad),)`` float64 ranges in ``[0, max_range_m]``.

    Raises
    ------
    homenav.errors.InvalidParameterError
        A non-finite pose or angle, a non-positive range, or movers of mismatched shapes.

    Examples
    --------
    >>> occ = np.zeros((10, 10), dtype=bool); occ[:, 7] = True     # a wall at x in [0.7, 0.8] m
    >>> grid = GridMap(occ, 0.1)
    >>> range_scan(grid, (0.25, 0.5, 0.0), beam_angles(4), 2.0).round(6).tolist()  # E, N, W, S
    [0.45, 0.5, 0.25, 0.5]
    >>> range_scan(grid, (0.25, 0.5, 0.0), [0.0], 2.0, [(0.5, 0.5)], [0.1]).round(6).tolist()
    [0.15]
    """
    try:
        x, y, th = (float(v) for v in pose)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"pose must be (x_m, y_m, theta_rad), got {pose!r}") from None
    if not all(math.isfinite(v) for v in (x, y, th)):
        raise InvalidParameterError(f"pose must be finite, got {pose!r}")
    rng = check_positive("max_range_m", max_range_m)
    rel = np.asarray(angles_rad, dtype=np.float64).reshape(-1)
    if not np.isfinite(rel).all():
        raise InvalidParameterError("beam angles must be finite")
    ang = np.ascontiguousarray(rel + th)
    out = np.empty(len(ang))
    if movers_xy_m is not None and len(movers_xy_m):
        c = np.ascontiguousarray(movers_xy_m, dtype=np.float64).reshape(-1, 2)
        r = np.ascontiguousarray(movers_radii_m, dtype=np.float64).reshape(-1)
        if len(r) != len(c):
            raise InvalidParameterError(f"{len(c)} mover centres but {len(r)} radii")
        if not (np.isfinite(c).all() and np.isfinite(r).all()):
            raise InvalidParameterError("mover centres and radii must be finite")
    else:
        c, r = _NO_CENTRES, _NO_RADII
    ox, oy = grid.origin_xy_m
    _cast(grid.occupied, grid.resolution_m, ox, oy, x, y, ang, rng, c, r, out)
    return out


_NO_CENTRES = np.zeros((0, 2))
_NO_RADII = np.zeros(0)
