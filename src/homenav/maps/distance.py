"""Distances to obstacles: the one module every layer measures clearance and line of sight with.

Static obstacles are the occupied cells' **squares** (not their centres), so a point 0.05 m in front
of a wall face is 0.05 m from it. **The map edge is a wall** everywhere: every cell outside the map
counts as occupied, so a point inside the map is never farther from an obstacle than from the edge,
and a point outside the map (or inside an occupied cell) has clearance 0. (This is also how the
local obstacle density counts the outside, and how ROS treats the space beyond a map.) The DWA's
rollouts, the simulator's collisions, the clearance metrics, the scenario checks and the look-ahead
line-of-sight test all use this module, so they agree on every point.

Points -- exact, by a per-grid candidate index (not an approximation of a distance transform):

1. Pad the grid with one ring of occupied cells (the edge wall). Only *boundary* occupied cells
   (those with a free 4-neighbour) can hold the nearest point of the obstacle union to a free point,
   because that point lies on an edge between an occupied and a free cell.
2. For every free cell ``F`` take ``q``, the boundary cell whose centre is nearest to ``F``'s centre
   (``scipy.ndimage.distance_transform_edt``), and ``U = max over F's 4 corners of dist(corner, square q)``
   (point–square distance is convex, so its maximum over ``F`` is at a corner). For any point ``p``
   in ``F`` the nearest square ``s*`` satisfies ``dist(F, s*) <= dist(p, s*) <= dist(p, q) <= U``,
   so the candidates of ``F`` are exactly the boundary cells whose square is within ``U`` of ``F``'s
   square. This list is small (a few cells near a wall, O(sqrt(D)) along a straight wall at
   distance ``D`` cells) and found once per grid by scanning the annulus of centre distances
   ``[D, U + sqrt 2]`` around the cell (``D`` = its EDT value: no boundary centre is nearer).
3. A query locates its cell and returns the minimum exact point–square distance over the list.

Segments (line of sight, swept discs): the distance from segment P0-P1 to a square is 0 if they
intersect (Liang-Barsky clipping), otherwise the minimum of the endpoint-to-square distances and
the square-corner-to-segment distances (for two disjoint convex sets in the plane the closest pair
involves a vertex of one of them). Only the cells in the segment's bounding box widened by the cap
are visited: O((L/res + 2 cap/res)^2). The map edge: the map is a convex rectangle, so the
distance of a segment inside it to the outside is the smaller of its endpoints' (0 if an endpoint is
outside).

Moving obstacles are discs (:func:`disc_clearance_m`). :func:`point_polyline_distance` measures
the distance of points to a polyline (the global path: tracking error, path critics).

Sectors (the nearest obstacle *ahead*, for the fuzzy controller's distance input): the distance
from a point ``p`` to the part of the obstacles inside the circular sector of half-angle ``h``
(0 < h <= 90 deg) around a heading, i.e. ``min |x - p|`` over ``x`` in (obstacle) ∩ (cone at ``p``).
For h <= 90 deg the cone is the intersection of two half-planes, so a square ∩ cone is a convex
polygon (the square clipped by both, Sutherland-Hodgman) and its distance from ``p`` is 0 if ``p``
lies in the square, else the least point-segment distance over the polygon's edges
(:func:`sector_clearance_m`; squares outside the map count as occupied, the map edge is a wall).
For a disc, the nearest point of disc ∩ cone is the disc's nearest point if that lies in the cone,
else where a boundary ray of the cone enters the disc (:func:`disc_sector_clearance_m`).
References: :func:`sector_clearance_reference` enumerates the candidate points of every square
(corners in the cone, boundary-ray entries, perpendicular feet on the edges) in plain Python.

Complexity: index build O(sum over free cells of U) once per grid (cached per GridMap; a few ms
for the 40 x 40 home map); a point query O(candidates). The numba kernels here are checked in the
tests against brute-force references (:func:`static_clearance_reference`,
:func:`segment_clearance_reference`) over every occupied square and the map edge.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage

from homenav.errors import InvalidParameterError
from homenav.maps.grid import GridMap, MarkedGrid


@dataclass(frozen=True, eq=False)
class ClearanceIndex:
    """Per-grid candidate lists (CSR) for exact clearance queries, in padded-grid cells.

    ``padded_occ`` is the occupancy with one extra ring of occupied cells; cell ``(i, j)`` of it is
    map cell ``(i - 1, j - 1)``. Continuous padded coordinates of a world point are
    ``row = r0 + ry * y``, ``col = c0 + cx * x`` (affine taken from ``GridMap.world_to_grid_float``).
    """

    padded_occ: np.ndarray
    offsets: np.ndarray
    cand_rows: np.ndarray
    cand_cols: np.ndarray
    cand_centres: np.ndarray  # (m, 2) float (row + 0.5, col + 0.5) of each candidate, for the kernel
    affine: np.ndarray  # (r0, ry, c0, cx)
    resolution_m: float


#: Distances within this of a bound count as on it (m): a start or goal exactly one robot radius
#: from a wall is allowed whatever the last bits of its coordinates, a robot in contact may move
#: away, and a collision needs a penetration deeper than this.
CONTACT_TOLERANCE_M = 1e-6

_INDEX_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def clearance_index(grid: GridMap) -> ClearanceIndex:
    """The (cached) :class:`ClearanceIndex` of ``grid`` (of its base map for a
    :class:`~homenav.maps.grid.MarkedGrid`: its marks are measured apart, :func:`marks_clearance`)."""
    if isinstance(grid, MarkedGrid) and grid.base is not None:
        grid = grid.base
    idx = _INDEX_CACHE.get(grid)
    if idx is None:
        idx = _build_index(grid)
        _INDEX_CACHE[grid] = idx
    return idx


def _build_index(grid: GridMap) -> ClearanceIndex:
    occ = np.pad(grid.occupied, 1, constant_values=True)
    free = ~occ
    nb_free = np.zeros_like(occ)
    nb_free[1:, :] |= free[:-1, :]
    nb_free[:-1, :] |= free[1:, :]
    nb_free[:, 1:] |= free[:, :-1]
    nb_free[:, :-1] |= free[:, 1:]
    boundary = occ & nb_free
    if not free.any():
        # Nothing free: every query is in an obstacle; lists stay empty.
        near = np.zeros((2, *occ.shape), dtype=np.int64)
    else:
        _, near = ndimage.distance_transform_edt(~boundary, return_indices=True)
    near = near.astype(np.int64)
    offsets, rows, cols = _build_lists(occ, boundary, near[0], near[1])
    centres = np.ascontiguousarray(np.stack([rows + 0.5, cols + 0.5], axis=1), dtype=np.float64)
    # Affine world -> padded grid coordinates, obtained from GridMap (the one place for conversion).
    g0 = grid.world_to_grid_float(np.array([0.0, 0.0]))
    g1 = grid.world_to_grid_float(np.array([1.0, 1.0]))
    affine = np.array([g0[0] + 1.0, g1[0] - g0[0], g0[1] + 1.0, g1[1] - g0[1]], dtype=np.float64)
    for a in (occ, offsets, rows, cols, centres, affine):
        a.setflags(write=False)
    return ClearanceIndex(occ, offsets, rows, cols, centres, affine, float(grid.resolution_m))


@numba.njit(cache=True)
def _point_square(pr: float, pc: float, i: int, j: int) -> float:
    """Distance (cells) from continuous point (pr, pc) to the square [i, i+1) x [j, j+1)."""
    dr = abs(pr - (i + 0.5)) - 0.5
    dc = abs(pc - (j + 0.5)) - 0.5
    if dr < 0.0:
        dr = 0.0
    if dc < 0.0:
        dc = 0.0
    return math.sqrt(dr * dr + dc * dc)


@numba.njit(cache=True)
def _square_square(i: int, j: int, k: int, m: int) -> float:
    dr = abs(i - k) - 1
    dc = abs(j - m) - 1
    if dr < 0:
        dr = 0
    if dc < 0:
        dc = 0
    return math.sqrt(float(dr * dr + dc * dc))


@numba.njit(cache=True)
def _scan(i, j, u, d_in, boundary, rows, cols, pos, fill):
    """Boundary cells whose square is within ``u`` of cell (i, j)'s square; count, or store from ``pos``.

    Only the annulus ``d_in <= centre distance <= u + sqrt(2)`` can hold them: no boundary centre is
    nearer than ``d_in`` (the EDT value), and squares within ``u`` have centres within ``u + sqrt 2``.
    Scanning it row by row costs O(u) per cell instead of the O(u^2) of the whole box.
    """
    n_r, n_c = boundary.shape
    r_out = u + math.sqrt(2.0) + 1e-9
    r_in = d_in - 1e-9
    reach = int(math.floor(r_out))
    cnt = 0
    for k in range(max(0, i - reach), min(n_r, i + reach + 1)):
        dy = float(k - i)
        half = int(math.floor(math.sqrt(max(r_out * r_out - dy * dy, 0.0))))
        hole = -1  # |dx| <= hole lies inside the inner disc
        if r_in > abs(dy):
            hole = int(math.ceil(math.sqrt(r_in * r_in - dy * dy))) - 1
        for side in range(2):
            lo = hole + 1 if side == 0 else max(hole + 1, 1)
            for a in range(lo, half + 1):
                m = j + a if side == 0 else j - a
                if m < 0 or m >= n_c or not boundary[k, m]:
                    continue
                if _square_square(i, j, k, m) <= u + 1e-9:
                    if fill:
                        rows[pos + cnt] = k
                        cols[pos + cnt] = m
                    cnt += 1
    return cnt


@numba.njit(cache=True)
def _build_lists(occ, boundary, near_r, near_c):
    n_r, n_c = occ.shape
    counts = np.zeros(n_r * n_c + 1, dtype=np.int64)
    bound = np.zeros(n_r * n_c)
    inner = np.zeros(n_r * n_c)
    dummy = np.empty(0, dtype=np.int64)
    for i in range(n_r):
        for j in range(n_c):
            if occ[i, j]:
                continue
            qi = near_r[i, j]
            qj = near_c[i, j]
            u = 0.0
            for ci in (i, i + 1):
                for cj in (j, j + 1):
                    d = _point_square(float(ci), float(cj), qi, qj)
                    if d > u:
                        u = d
            bound[i * n_c + j] = u
            inner[i * n_c + j] = math.sqrt(float((qi - i) ** 2 + (qj - j) ** 2))
            counts[i * n_c + j + 1] = _scan(i, j, u, inner[i * n_c + j], boundary, dummy, dummy, 0, False)
    offsets = np.cumsum(counts)
    rows = np.empty(offsets[-1], dtype=np.int64)
    cols = np.empty(offsets[-1], dtype=np.int64)
    for i in range(n_r):
        for j in range(n_c):
            if not occ[i, j]:
                c = i * n_c + j
                _scan(i, j, bound[c], inner[c], boundary, rows, cols, offsets[c], True)
    return offsets, rows, cols


@numba.njit(cache=True, inline="always")
def static_clearance_kernel(x, y, occ, offsets, cand_centres, affine, resolution_m, cap_m):
    """Clearance (m) of world point (x, y) to occupied squares / map edge, at most ``cap_m``.

    0 inside an obstacle or outside the map (and for NaN). ``cap_m = inf`` for the exact value.
    """
    pr = affine[0] + affine[1] * y
    pc = affine[2] + affine[3] * x
    n_r, n_c = occ.shape
    best2 = 0.0
    # One exit, branch-free squared distances, one sqrt: this is the hot path of every rollout, and
    # data-dependent branches here cost more than the arithmetic they would skip.
    if pr >= 0.0 and pc >= 0.0 and pr < n_r and pc < n_c:
        i = int(pr)
        j = int(pc)
        if not occ[i, j]:
            cell = i * n_c + j
            cap = cap_m / resolution_m
            best2 = cap * cap
            for t in range(offsets[cell], offsets[cell + 1]):
                dr = max(abs(pr - cand_centres[t, 0]) - 0.5, 0.0)
                dc = max(abs(pc - cand_centres[t, 1]) - 0.5, 0.0)
                best2 = min(best2, dr * dr + dc * dc)
    return math.sqrt(best2) * resolution_m


@numba.njit(cache=True)
def _static_clearance_many(xy, occ, offsets, cand_centres, affine, resolution_m):
    out = np.empty(xy.shape[0])
    for n in range(xy.shape[0]):
        out[n] = static_clearance_kernel(xy[n, 0], xy[n, 1], occ, offsets, cand_centres, affine, resolution_m,
                                         np.inf)
    return out


def _as_points(xy, what: str = "xy") -> np.ndarray:
    try:
        p = np.asarray(xy, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{what} must be numeric (x, y) pairs, got {xy!r}") from None
    if p.ndim == 1:
        p = p.reshape(1, -1)
    if p.ndim != 2 or p.shape[1] != 2:
        raise InvalidParameterError(f"{what} must have shape (2,) or (n, 2), got {np.shape(xy)}")
    if not np.isfinite(p).all():
        raise InvalidParameterError(f"{what} must be finite, got a NaN or infinite coordinate")
    return np.ascontiguousarray(p)


def static_clearance_m(grid: GridMap, xy) -> float:
    """Distance (m) from world point ``xy`` to the nearest occupied square or the map edge.

    0 inside an occupied cell or outside the map. Exact (floating-point) point–square distance. On a
    :class:`~homenav.maps.grid.MarkedGrid` the marked cells' squares count too.
    """
    p = _as_points(xy)
    if p.shape[0] != 1:
        raise InvalidParameterError(f"xy must be one (x, y) point, got shape {np.shape(xy)}")
    ix = clearance_index(grid)
    d = float(
        static_clearance_kernel(
            p[0, 0], p[0, 1], ix.padded_occ, ix.offsets, ix.cand_centres, ix.affine, ix.resolution_m, np.inf
        )
    )
    if isinstance(grid, MarkedGrid) and len(grid.marks):
        d = min(d, float(_marks_clearance(p, grid.marks_xy_m, 0.5 * grid.resolution_m)[0]))
    return d


def static_clearance_many(grid: GridMap, xy_array) -> np.ndarray:
    """:func:`static_clearance_m` for each row of an ``(n, 2)`` array (numba, one call)."""
    p = _as_points(xy_array, "xy_array")
    ix = clearance_index(grid)
    d = _static_clearance_many(
        p, ix.padded_occ, ix.offsets, ix.cand_centres, ix.affine, ix.resolution_m
    )
    if isinstance(grid, MarkedGrid) and len(grid.marks):
        d = np.minimum(d, _marks_clearance(p, grid.marks_xy_m, 0.5 * grid.resolution_m))
    return d


@numba.njit(cache=True)
def _marks_clearance(xy, centres, half):
    """Distance of each point ``xy`` ``(n, 2)`` to the nearest of the squares of half side ``half``
    centred at ``centres`` ``(k, 2)`` (world metres; ``inf`` with none)."""
    out = np.full(xy.shape[0], np.inf)
    for n in range(xy.shape[0]):
        best2 = np.inf
        for q in range(centres.shape[0]):
            dx = max(abs(xy[n, 0] - centres[q, 0]) - half, 0.0)
            dy = max(abs(xy[n, 1] - centres[q, 1]) - half, 0.0)
            best2 = min(best2, dx * dx + dy * dy)
        out[n] = math.sqrt(best2)
    return out


def marks_clearance(xy, centres_xy_m, half_m: float) -> np.ndarray:
    """Distance of each point ``xy`` ``(n, 2)`` to the nearest square of half side ``half_m`` centred
    at ``centres_xy_m`` ``(k, 2)`` (the marked cells of a :class:`~homenav.maps.grid.MarkedGrid`).

    >>> marks_clearance([[0.0, 0.0], [1.0, 0.05]], [[1.0, 0.0]], 0.05).round(6).tolist()
    [0.95, 0.0]
    """
    centres = np.ascontiguousarray(centres_xy_m, dtype=np.float64).reshape(-1, 2)
    return _marks_clearance(_as_points(xy), centres, float(half_m))


def static_clearance_reference(grid: GridMap, xy) -> float:
    """Brute-force reference: minimum over every occupied square and the map edge (pure numpy)."""
    p = _as_points(xy)[0]
    left, right, bottom, top = grid.extent_m()
    x, y = float(p[0]), float(p[1])
    cell = grid.world_to_cell(p)
    if not grid.is_free(cell):
        return 0.0
    edge = max(0.0, min(x - left, right - x, y - bottom, top - y))
    occ = np.argwhere(grid.occupied)
    if len(occ) == 0:
        return float(edge)
    centres = grid.cell_to_world(occ)
    h = grid.resolution_m / 2.0
    dx = np.maximum(np.abs(x - centres[:, 0]) - h, 0.0)
    dy = np.maximum(np.abs(y - centres[:, 1]) - h, 0.0)
    return float(min(edge, np.sqrt(dx * dx + dy * dy).min()))


def disc_clearance_m(xy, centres_xy_m, radii_m) -> float:
    """Distance (m) from world point ``xy`` to the nearest disc surface (moving obstacles).

    0 inside a disc; ``inf`` with no discs. ``centres_xy_m`` is ``(m, 2)``, ``radii_m`` ``(m,)``.
    """
    p = _as_points(xy)[0]
    pos = np.asarray(centres_xy_m, dtype=np.float64).reshape(-1, 2)
    if len(pos) == 0:
        return math.inf
    r = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    d = np.hypot(pos[:, 0] - p[0], pos[:, 1] - p[1]) - r
    return float(max(0.0, d.min()))


# ------------------------------------------------------------------ segments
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
def _edge_dist(x, y, left, right, bottom, top):
    if x < left or x > right or y < bottom or y > top:
        return 0.0
    return min(x - left, right - x, y - bottom, top - y)


@numba.njit(cache=True)
def segment_clearance_kernel(occ, res, ox, oy, x0, y0, x1, y1, cap):
    """Distance from segment (x0,y0)-(x1,y1) to the occupied squares and the map edge, <= ``cap``."""
    rows = occ.shape[0]
    cols = occ.shape[1]
    best = min(cap, _edge_dist(x0, y0, ox, ox + cols * res, oy, oy + rows * res),
               _edge_dist(x1, y1, ox, ox + cols * res, oy, oy + rows * res))
    if best <= 0.0:
        return 0.0
    xmin = min(x0, x1) - best
    xmax = max(x0, x1) + best
    ymin = min(y0, y1) - best
    ymax = max(y0, y1) + best
    c_lo = max(0, int(math.floor((xmin - ox) / res)))
    c_hi = min(cols - 1, int(math.floor((xmax - ox) / res)))
    r_lo = max(0, rows - 1 - int(math.floor((ymax - oy) / res)))
    r_hi = min(rows - 1, rows - 1 - int(math.floor((ymin - oy) / res)))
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


def segment_clearance_m(grid: GridMap, p0, p1=None, cap_m: float = 3.0) -> float:
    """Distance in metres from point ``p0`` (or segment ``p0``-``p1``) to the nearest occupied
    square or the map edge, at most ``cap_m``.

    Parameters
    ----------
    grid : GridMap
    p0, p1 : (x, y)
        The segment's ends in world metres (``p1`` omitted: the point ``p0``).
    cap_m : float
        Largest value returned (the search is bounded by it).

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.maps import GridMap
    >>> occ = np.zeros((10, 10), dtype=bool); occ[:, 5] = True   # a wall x in [0.5, 0.6] m
    >>> round(segment_clearance_m(GridMap(occ, 0.1), (0.2, 0.5), (0.2, 0.8)), 12)  # wall 0.3, edge 0.2
    0.2
    """
    if p1 is None:
        p1 = p0
    return float(segment_clearance_kernel(
        grid.occupied, grid.resolution_m, grid.origin_xy_m[0], grid.origin_xy_m[1],
        float(p0[0]), float(p0[1]), float(p1[0]), float(p1[1]), float(cap_m)))


def segment_clearance_reference(grid: GridMap, p0, p1, cap_m: float) -> float:
    """Pure-Python reference of :func:`segment_clearance_m`: every occupied square, no pruning."""
    (x0, y0), (x1, y1) = (float(v) for v in p0), (float(v) for v in p1)
    left, right, bottom, top = grid.extent_m()

    def edge(x, y):
        if not (left <= x <= right and bottom <= y <= top):
            return 0.0
        return min(x - left, right - x, y - bottom, top - y)

    best = min(float(cap_m), edge(x0, y0), edge(x1, y1))
    res = grid.resolution_m
    ox, oy = grid.origin_xy_m
    for r, c in zip(*np.nonzero(grid.occupied), strict=True):
        xl = float(ox + int(c) * res)
        yl = float(oy + (grid.rows - 1 - int(r)) * res)
        xh, yh = xl + res, yl + res
        if _clip_py(x0, y0, x1, y1, xl, xh, yl, yh):
            return 0.0
        ds = [_pbox_py(x0, y0, xl, xh, yl, yh), _pbox_py(x1, y1, xl, xh, yl, yh)]
        ds += [_pseg_py(cx, cy, x0, y0, x1, y1) for cx in (xl, xh) for cy in (yl, yh)]
        best = min(best, *ds)
    return max(best, 0.0)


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


# ------------------------------------------------------------------ sectors
def _check_sector(heading_rad: float, half_angle_rad: float, cap_m: float) -> tuple[float, float, float]:
    for name, v in (("heading_rad", heading_rad), ("half_angle_rad", half_angle_rad), ("cap_m", cap_m)):
        if not math.isfinite(float(v)):
            raise InvalidParameterError(f"sector {name} must be finite, got {v!r}")
    if not 0.0 < float(half_angle_rad) <= math.pi / 2 + 1e-12:
        raise InvalidParameterError(
            f"sector half_angle_rad must be in (0, pi/2] (a convex sector), got {half_angle_rad!r}")
    if float(cap_m) <= 0:
        raise InvalidParameterError(f"sector cap_m must be > 0, got {cap_m!r}")
    return float(heading_rad), min(float(half_angle_rad), math.pi / 2), float(cap_m)


@numba.njit(cache=True)
def _clip_halfplane(xs, ys, n, ax, ay, px, py, out_x, out_y):
    """Sutherland-Hodgman: the polygon (xs, ys)[:n] cut to ``a . (q - p) >= 0``; returns the count."""
    m = 0
    for i in range(n):
        j = (i + 1) % n
        si = ax * (xs[i] - px) + ay * (ys[i] - py)
        sj = ax * (xs[j] - px) + ay * (ys[j] - py)
        if si >= 0.0:
            out_x[m] = xs[i]
            out_y[m] = ys[i]
            m += 1
        if (si >= 0.0) != (sj >= 0.0):
            t = si / (si - sj)
            out_x[m] = xs[i] + t * (xs[j] - xs[i])
            out_y[m] = ys[i] + t * (ys[j] - ys[i])
            m += 1
    return m


@numba.njit(cache=True)
def _cone_box_dist(px, py, lx, ly, rx, ry, xl, xh, yl, yh, bx, by, cx, cy):
    """Distance from apex ``p`` to (box ∩ cone); ``inf`` if they do not meet. ``(lx, ly)`` /
    ``(rx, ry)``: inward normals of the cone's two half-planes; ``b*``, ``c*``: scratch (8,)."""
    if xl <= px <= xh and yl <= py <= yh:
        return 0.0
    bx[0], by[0] = xl, yl
    bx[1], by[1] = xh, yl
    bx[2], by[2] = xh, yh
    bx[3], by[3] = xl, yh
    n = _clip_halfplane(bx, by, 4, lx, ly, px, py, cx, cy)
    if n == 0:
        return np.inf
    n = _clip_halfplane(cx, cy, n, rx, ry, px, py, bx, by)
    if n == 0:
        return np.inf
    best = np.inf
    for i in range(n):
        j = (i + 1) % n
        d = _point_segment_dist(px, py, bx[i], by[i], bx[j], by[j])
        if d < best:
            best = d
    return best


@numba.njit(cache=True)
def sector_clearance_kernel(occ, res, ox, oy, x, y, heading, half_angle, cap):
    """Distance from ``(x, y)`` to the occupied squares (and the outside of the map) within the
    sector ``|angle - heading| <= half_angle``, at most ``cap`` (see :func:`sector_clearance_m`)."""
    rows = occ.shape[0]
    cols = occ.shape[1]
    # inward normals of the two boundary rays (left ray at heading + h, right ray at heading - h)
    lx = math.sin(heading + half_angle)
    ly = -math.cos(heading + half_angle)
    rx = -math.sin(heading - half_angle)
    ry = math.cos(heading - half_angle)
    bx = np.empty(8)
    by = np.empty(8)
    cx = np.empty(8)
    cy = np.empty(8)
    best = cap
    c_lo = int(math.floor((x - cap - ox) / res)) - 1
    c_hi = int(math.floor((x + cap - ox) / res)) + 1
    r_top = rows - 1 - int(math.floor((y + cap - oy) / res)) - 1
    r_bot = rows - 1 - int(math.floor((y - cap - oy) / res)) + 1
    for r in range(r_top, r_bot + 1):
        yl = oy + (rows - 1 - r) * res
        yh = yl + res
        for c in range(c_lo, c_hi + 1):
            inside = 0 <= r < rows and 0 <= c < cols
            if inside and not occ[r, c]:
                continue
            xl = ox + c * res
            xh = xl + res
            if _point_box_dist(x, y, xl, xh, yl, yh) >= best:
                continue
            d = _cone_box_dist(x, y, lx, ly, rx, ry, xl, xh, yl, yh, bx, by, cx, cy)
            if d < best:
                best = d
                if best == 0.0:
                    return 0.0
    return best


def sector_clearance_m(grid: GridMap, xy, heading_rad: float, half_angle_rad: float,
                       cap_m: float = 3.0) -> float:
    """Distance (m) from ``xy`` to the nearest static obstacle *ahead*: the occupied squares and the
    outside of the map inside the sector ``|angle - heading_rad| <= half_angle_rad`` centred on
    ``xy``, at most ``cap_m``.

    Parameters
    ----------
    grid : GridMap
    xy : (x, y)
        The sector's apex in world metres (the robot's centre).
    heading_rad : float
        The sector's axis (the robot's heading), radians from +x.
    half_angle_rad : float
        Half the opening, in (0, pi/2] (the sector must be convex).
    cap_m : float
        Largest value returned (nothing in the sector nearer than this).

    Returns
    -------
    float
        0 if ``xy`` lies in an occupied square or outside the map.

    Raises
    ------
    InvalidParameterError
        A half-angle outside (0, pi/2], a non-positive cap or a non-finite argument.

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.maps import GridMap
    >>> occ = np.zeros((10, 10), dtype=bool); occ[0:5, 8] = True  # a wall x in [0.8, 0.9], y >= 0.5
    >>> g = GridMap(occ, 0.1)
    >>> round(sector_clearance_m(g, (0.5, 0.7), 0.0, np.radians(45)), 12)  # straight at the wall
    0.3
    >>> round(sector_clearance_m(g, (0.5, 0.3), 0.0, np.radians(45)), 12)  # its corner, 45 deg up
    0.360555127546
    >>> round(sector_clearance_m(g, (0.5, 0.3), np.pi / 2, np.radians(10)), 12)  # up: the map edge
    0.7
    """
    heading, half, cap = _check_sector(heading_rad, half_angle_rad, cap_m)
    p = _as_points(xy)
    if p.shape[0] != 1:
        raise InvalidParameterError(f"xy must be one (x, y) point, got shape {np.shape(xy)}")
    return float(sector_clearance_kernel(grid.occupied, grid.resolution_m, grid.origin_xy_m[0],
                                         grid.origin_xy_m[1], p[0, 0], p[0, 1], heading, half, cap))


def disc_sector_clearance_m(xy, heading_rad: float, half_angle_rad: float, centres_xy_m, radii_m,
                            cap_m: float = 3.0) -> float:
    """Distance (m) from ``xy`` to the nearest disc surface inside the sector
    ``|angle - heading_rad| <= half_angle_rad`` centred on ``xy``, at most ``cap_m`` (0 inside a
    disc; ``cap_m`` with no disc in the sector). Arguments as :func:`sector_clearance_m` and
    :func:`disc_clearance_m`."""
    heading, half, cap = _check_sector(heading_rad, half_angle_rad, cap_m)
    p = _as_points(xy)[0]
    pos = np.asarray(centres_xy_m, dtype=np.float64).reshape(-1, 2)
    rad = np.asarray(radii_m, dtype=np.float64).reshape(-1)
    if len(pos) != len(rad):
        raise InvalidParameterError(f"{len(pos)} disc centres but {len(rad)} radii")
    best = cap
    rays = [(math.cos(heading + s * half), math.sin(heading + s * half)) for s in (-1.0, 1.0)]
    for (cx, cy), r in zip(pos - p, rad, strict=True):
        dc = math.hypot(cx, cy)
        if dc <= r:
            return 0.0
        off = abs(math.remainder(math.atan2(cy, cx) - heading, 2 * math.pi))
        if off <= half:
            best = min(best, dc - r)
            continue
        for ux, uy in rays:
            t = cx * ux + cy * uy
            perp2 = dc * dc - t * t
            if perp2 <= r * r:
                t_in = t - math.sqrt(r * r - perp2)
                if t + math.sqrt(r * r - perp2) >= 0.0:
                    best = min(best, max(0.0, t_in))
    return float(best)


def sector_clearance_reference(grid: GridMap, xy, heading_rad: float, half_angle_rad: float,
                               cap_m: float = 3.0) -> float:
    """Plain-Python reference of :func:`sector_clearance_m`: over every occupied square and every
    square of a ring outside the map wide enough for ``cap_m``, the least distance among the
    candidate points of (square ∩ sector) -- square corners inside the sector, the points where the
    sector's two boundary rays meet the square's edges, and the feet of the perpendiculars from
    ``xy`` onto the edges that fall inside the sector (the minimum of a convex polygon's distance
    is at a vertex or such a foot)."""
    x, y = (float(v) for v in _as_points(xy)[0])
    heading, half, cap = float(heading_rad), float(half_angle_rad), float(cap_m)
    res = grid.resolution_m
    ox, oy = grid.origin_xy_m
    ring = int(math.ceil(cap / res)) + 2

    def in_cone(qx, qy):
        dx, dy = qx - x, qy - y
        if dx == 0 and dy == 0:
            return True
        return abs(math.remainder(math.atan2(dy, dx) - heading, 2 * math.pi)) <= half + 1e-12

    def ray_hits(xl, xh, yl, yh, ux, uy):
        out = []
        for (ax, ay), (bx, by) in (((xl, yl), (xh, yl)), ((xh, yl), (xh, yh)), ((xh, yh), (xl, yh)),
                                   ((xl, yh), (xl, yl))):
            ex, ey = bx - ax, by - ay
            den = ux * ey - uy * ex
            if abs(den) < 1e-15:
                continue
            t = ((ax - x) * ey - (ay - y) * ex) / den  # along the ray
            s = ((ax - x) * uy - (ay - y) * ux) / den  # along the edge
            if t >= 0 and -1e-12 <= s <= 1 + 1e-12:
                out.append(t)
        return out

    best = cap
    rays = [(math.cos(heading + s * half), math.sin(heading + s * half)) for s in (-1.0, 1.0)]
    for r in range(-ring, grid.rows + ring):
        for c in range(-ring, grid.cols + ring):
            inside = 0 <= r < grid.rows and 0 <= c < grid.cols
            if inside and not grid.occupied[r, c]:
                continue
            xl = ox + c * res
            yl = oy + (grid.rows - 1 - r) * res
            xh, yh = xl + res, yl + res
            if xl <= x <= xh and yl <= y <= yh:
                return 0.0
            if math.hypot(max(xl - x, 0.0, x - xh), max(yl - y, 0.0, y - yh)) >= best:
                continue  # the whole square is no nearer than what was found
            cands = [math.hypot(qx - x, qy - y) for qx in (xl, xh) for qy in (yl, yh) if in_cone(qx, qy)]
            for ux, uy in rays:
                cands += ray_hits(xl, xh, yl, yh, ux, uy)
            for (ax, ay), (bx, by) in (((xl, yl), (xh, yl)), ((xh, yl), (xh, yh)), ((xh, yh), (xl, yh)),
                                       ((xl, yh), (xl, yl))):
                ex, ey = bx - ax, by - ay
                t = ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)
                if 0 <= t <= 1:
                    fx, fy = ax + t * ex, ay + t * ey
                    if in_cone(fx, fy):
                        cands.append(math.hypot(fx - x, fy - y))
            if cands:
                best = min(best, *cands)
    return float(best)


# ------------------------------------------------------------------ segments and polylines
def points_segment_distance(points_xy: np.ndarray, a_xy, b_xy) -> np.ndarray:
    """Distance of each of ``points_xy`` ``(n, 2)`` to the segment from ``a_xy`` to ``b_xy`` (a point
    when they coincide); vectorised, O(n).

    Examples
    --------
    >>> points_segment_distance(np.array([[0.0, 1.0], [3.0, 0.0], [-1.0, 0.0]]), (0.0, 0.0), (2.0, 0.0))
    array([1., 1., 1.])
    """
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    a = np.asarray(a_xy, dtype=float)
    ab = np.asarray(b_xy, dtype=float) - a
    ll = float(ab @ ab)
    t = np.zeros(len(p)) if ll == 0 else np.clip((p - a) @ ab / ll, 0.0, 1.0)
    return np.hypot(*(p - a - t[:, None] * ab).T)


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
