"""Clearance: exact distance from world points to the nearest obstacle surface.

Static obstacles are the occupied cells' **squares** (not their centres), so a point 0.05 m in front
of a wall face is 0.05 m from it. The map edge counts as a wall: every cell outside the map is
treated as occupied, so a point inside the map is never farther from an obstacle than from the edge,
and a point outside the map (or inside an occupied cell) has clearance 0.

Method (exact, not an approximation of a distance transform):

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

Complexity: index build O(sum over free cells of U) once per grid (cached per GridMap; a few ms
for the 40 x 40 home map); a query O(candidates). Moving obstacles are discs:
:func:`obstacle_clearance_m` is the distance to the nearest disc surface.

The numba kernels here are checked in the tests against :func:`static_clearance_reference`, a
brute force over every occupied square and the map edge.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage

from homenav.errors import InvalidParameterError
from homenav.local.types import ObstacleSnapshot
from homenav.maps.grid import GridMap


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


_INDEX_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def clearance_index(grid: GridMap) -> ClearanceIndex:
    """The (cached) :class:`ClearanceIndex` of ``grid``."""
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

    0 inside an occupied cell or outside the map. Exact (floating-point) point–square distance.
    """
    p = _as_points(xy)
    if p.shape[0] != 1:
        raise InvalidParameterError(f"xy must be one (x, y) point, got shape {np.shape(xy)}")
    ix = clearance_index(grid)
    return float(
        static_clearance_kernel(
            p[0, 0], p[0, 1], ix.padded_occ, ix.offsets, ix.cand_centres, ix.affine, ix.resolution_m, np.inf
        )
    )


def static_clearance_many(grid: GridMap, xy_array) -> np.ndarray:
    """:func:`static_clearance_m` for each row of an ``(n, 2)`` array (numba, one call)."""
    p = _as_points(xy_array, "xy_array")
    ix = clearance_index(grid)
    return _static_clearance_many(
        p, ix.padded_occ, ix.offsets, ix.cand_centres, ix.affine, ix.resolution_m
    )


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


def obstacle_clearance_m(xy, obstacles: ObstacleSnapshot) -> float:
    """Distance (m) from world point ``xy`` to the nearest moving-obstacle disc surface.

    0 inside a disc; ``inf`` with no obstacles.
    """
    p = _as_points(xy)[0]
    if len(obstacles) == 0:
        return math.inf
    pos = np.asarray(obstacles.positions_xy_m, dtype=np.float64).reshape(-1, 2)
    r = np.asarray(obstacles.radii_m, dtype=np.float64).reshape(-1)
    d = np.hypot(pos[:, 0] - p[0], pos[:, 1] - p[1]) - r
    return float(max(0.0, d.min()))
