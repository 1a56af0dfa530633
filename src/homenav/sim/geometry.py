"""Exact distances between discs/segments and the occupied cell squares of a grid.

A cell ``(r, c)`` is the closed axis-aligned square of side ``resolution_m`` given by
:class:`homenav.maps.GridMap`. For a segment P0-P1 and a square the distance is 0 if they
intersect (Liang-Barsky clipping), otherwise the minimum of the endpoint-to-square distances and
the square-corner-to-segment distances (for two disjoint convex sets in the plane the closest pair
involves a vertex of one of them). Only the cells in the segment's bounding box widened by
``cap_m`` are visited, so a query costs O((L/res + 2 cap/res)^2) cell tests; the result is capped
at ``cap_m`` (``cap_m`` is returned when no occupied cell is nearer). Cells outside the map do not
count as obstacles here: every map homenav navigates is walled, and the episode separately refuses
a robot that leaves the grid.

Used for robot-disc collision (a zero-length segment), clearance, and the look-ahead line-of-sight
test. :func:`segment_grid_distance` is the numba kernel; :func:`segment_grid_distance_py` is the
pure-Python reference the tests compare it with.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from homenav.maps.grid import GridMap


@numba.njit(cache=True)
def _point_segment_dist(px, py, x0, y0, x1, y1):
    dx = x1 - x0
    dy = y1 - y0
    L2 = dx * dx + dy * dy
    t = 0.0
    if L2 > 0.0:
        t = ((px - x0) * dx + (py - y0) * dy) / L2
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
    qx = x0 + t * dx - px
    qy = y0 + t * dy - py
    return math.sqrt(qx * qx + qy * qy)


@numba.njit(cache=True)
def _point_box_dist(px, py, xl, xh, yl, yh):
    ex = 0.0
    if px < xl:
        ex = xl - px
    elif px > xh:
        ex = px - xh
    ey = 0.0
    if py < yl:
        ey = yl - py
    elif py > yh:
        ey = py - yh
    return math.sqrt(ex * ex + ey * ey)


@numba.njit(cache=True)
def _segment_hits_box(x0, y0, x1, y1, xl, xh, yl, yh):
    # Liang-Barsky: clip the parameter interval [0, 1] against the four slabs.
    t0 = 0.0
    t1 = 1.0
    dx = x1 - x0
    dy = y1 - y0
    ps = (-dx, dx, -dy, dy)
    qs = (x0 - xl, xh - x0, y0 - yl, yh - y0)
    for k in range(4):
        p = ps[k]
        q = qs[k]
        if p == 0.0:
            if q < 0.0:
                return False
        else:
            t = q / p
            if p < 0.0:
                if t > t1:
                    return False
                if t > t0:
                    t0 = t
            else:
                if t < t0:
                    return False
                if t < t1:
                    t1 = t
    return True


@numba.njit(cache=True)
def _segment_box_dist(x0, y0, x1, y1, xl, xh, yl, yh):
    if _segment_hits_box(x0, y0, x1, y1, xl, xh, yl, yh):
        return 0.0
    d = min(_point_box_dist(x0, y0, xl, xh, yl, yh), _point_box_dist(x1, y1, xl, xh, yl, yh))
    d = min(d, _point_segment_dist(xl, yl, x0, y0, x1, y1))
    d = min(d, _point_segment_dist(xl, yh, x0, y0, x1, y1))
    d = min(d, _point_segment_dist(xh, yl, x0, y0, x1, y1))
    d = min(d, _point_segment_dist(xh, yh, x0, y0, x1, y1))
    return d


@numba.njit(cache=True)
def segment_grid_distance(occ, res, ox, oy, x0, y0, x1, y1, cap):
    """Distance from segment (x0,y0)-(x1,y1) to the nearest occupied cell square, capped at ``cap``."""
    rows = occ.shape[0]
    cols = occ.shape[1]
    xmin = min(x0, x1) - cap
    xmax = max(x0, x1) + cap
    ymin = min(y0, y1) - cap
    ymax = max(y0, y1) + cap
    c_lo = max(0, int(math.floor((xmin - ox) / res)))
    c_hi = min(cols - 1, int(math.floor((xmax - ox) / res)))
    r_lo = max(0, int(math.floor(rows - (ymax - oy) / res)))
    r_hi = min(rows - 1, int(math.floor(rows - (ymin - oy) / res)))
    best = cap
    for r in range(r_lo, r_hi + 1):
        yl = oy + (rows - 1 - r) * res
        yh = yl + res
        for c in range(c_lo, c_hi + 1):
            if not occ[r, c]:
                continue
            xl = ox + c * res
            d = _segment_box_dist(x0, y0, x1, y1, xl, xl + res, yl, yh)
            if d < best:
                best = d
                if best == 0.0:
                    return 0.0
    return best


def segment_grid_distance_py(grid: GridMap, p0, p1, cap: float) -> float:
    """Pure-Python reference of :func:`segment_grid_distance`: every occupied cell, no pruning."""
    (x0, y0), (x1, y1) = (float(v) for v in p0), (float(v) for v in p1)
    best = float(cap)
    res = grid.resolution_m
    ox, oy = grid.origin_xy_m
    for r, c in zip(*np.nonzero(grid.occupied), strict=True):
        xl = float(ox + int(c) * res)
        yl = float(oy + (grid.rows - 1 - int(r)) * res)
        xh, yh = xl + res, yl + res
        # Intersection by dense parameter test is not exact; use the analytic clip instead.
        if _clip_py(x0, y0, x1, y1, xl, xh, yl, yh):
            return 0.0
        ds = [_pbox_py(x0, y0, xl, xh, yl, yh), _pbox_py(x1, y1, xl, xh, yl, yh)]
        ds += [_pseg_py(cx, cy, x0, y0, x1, y1) for cx in (xl, xh) for cy in (yl, yh)]
        best = min(best, *ds)
    return best


def _pseg_py(px, py, x0, y0, x1, y1):
    dx, dy = x1 - x0, y1 - y0
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0 else min(1.0, max(0.0, ((px - x0) * dx + (py - y0) * dy) / L2))
    return math.hypot(x0 + t * dx - px, y0 + t * dy - py)


def _pbox_py(px, py, xl, xh, yl, yh):
    return math.hypot(max(xl - px, 0.0, px - xh), max(yl - py, 0.0, py - yh))


def _clip_py(x0, y0, x1, y1, xl, xh, yl, yh):
    t0, t1 = 0.0, 1.0
    for p, q in ((x0 - x1, x0 - xl), (x1 - x0, xh - x0), (y0 - y1, y0 - yl), (y1 - y0, yh - y0)):
        if p == 0:
            if q < 0:
                return False
            continue
        t = q / p
        if p < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 > t1:
            return False
    return True


def grid_distance(grid: GridMap, p0, p1=None, cap: float = 3.0) -> float:
    """Distance in metres from point ``p0`` (or segment ``p0``-``p1``) to the nearest occupied cell."""
    if p1 is None:
        p1 = p0
    return float(
        segment_grid_distance(
            grid.occupied, grid.resolution_m, grid.origin_xy_m[0], grid.origin_xy_m[1],
            float(p0[0]), float(p0[1]), float(p1[0]), float(p1[1]), float(cap),
        )
    )


def point_polyline_distance(points_xy: np.ndarray, polyline_xy: np.ndarray) -> np.ndarray:
    """Distance of each of ``points_xy`` (n, 2) to the polyline ``polyline_xy`` (k, 2); vectorised."""
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    q = np.asarray(polyline_xy, dtype=float).reshape(-1, 2)
    if len(q) == 1:
        return np.hypot(*(p - q[0]).T)
    a, b = q[:-1], q[1:]
    ab = b - a
    L2 = np.einsum("ij,ij->i", ab, ab)
    out = np.full(len(p), np.inf)
    # Chunk over points so that memory stays O(chunk x segments).
    for s in range(0, len(p), 512):
        pp = p[s:s + 512, None, :]
        t = np.einsum("nij,ij->ni", pp - a[None], ab) / np.where(L2 > 0, L2, 1.0)
        t = np.clip(t, 0.0, 1.0)
        proj = a[None] + t[..., None] * ab[None]
        out[s:s + 512] = np.sqrt(((pp - proj) ** 2).sum(-1)).min(axis=1)
    return out
