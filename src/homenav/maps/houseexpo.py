"""HouseExpo floor plans (Li et al., arXiv:1903.09845) as occupancy grids.

Two sources:

* the JSON plans: ``verts`` is one closed polygon (metres) bounding the free space; walls are its
  boundary, interior walls are thin indentations of it, doorways are gaps. :func:`read_houseexpo_json`
  rasterises it conservatively: a cell is free only if it lies entirely inside the polygon, i.e.
  its centre is inside and no polygon edge crosses the cell's interior. So walls thinner than a
  cell still block (they would vanish under centre sampling) and free space shrinks by at most one
  cell along each wall. A ring of ``margin_cells`` occupied cells surrounds the plan's bounding box.
  The inside test is an even-odd scanline fill through the cell centres, O(cells + crossings);
  the edges are marked piece by piece (at most 64 cells a piece), O(outline length in cells).
  Limits: the grid at most :func:`homenav.limits.max_cells` cells, the outline at most a
  sixteenth of that many cells long (both raised by ``HOMENAV_MAX_CELLS``); the file is read by
  :mod:`homenav.formats` (at most ``HOMENAV_MAX_DOCUMENT_BYTES``). Memory: about 10 bytes a cell at peak.
* the PNG renders (100 px/m; 255 free, 0 wall / outside the polygon, 128 canvas padding):
  :func:`read_houseexpo_png` (at most :func:`homenav.limits.max_pixels` pixels in, at most
  :func:`homenav.limits.max_cells` cells out) crops to the non-padding part and downsamples to
  ``resolution_m`` with the conservative rule "a coarse cell is occupied if any fine pixel in it
  is not free".
  The render is centred on its canvas, so the original metric offset is lost: the origin is the
  lower-left corner of the crop, ``(0, 0)`` unless given.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import cast

import numpy as np

from homenav.errors import InvalidParameterError, MapFormatError, check_positive, shorten
from homenav.formats import read_document
from homenav.maps.grid import GridMap, check_map_size, max_cells

DEFAULT_RESOLUTION_M = 0.1
DEFAULT_MARGIN_CELLS = 1
PNG_PX_PER_M = 100
PNG_FREE, PNG_WALL, PNG_PAD = 255, 0, 128


# ------------------------------------------------------------------------------------------- JSON
def read_houseexpo_json(
    path,
    resolution_m: float = DEFAULT_RESOLUTION_M,
    margin_cells: int = DEFAULT_MARGIN_CELLS,
    name: str | None = None,
) -> GridMap:
    """Rasterise a HouseExpo JSON plan (see the module doc). World coordinates are the plan's.

    Parameters
    ----------
    path : str or os.PathLike
        The plan (``{"id": ..., "verts": [[x, y], ...], ...}``).
    resolution_m : float
        Cell edge in metres.
    margin_cells : int
        Occupied cells around the plan's bounding box.
    name : str, optional
        The grid's name (default: the plan's ``id``, else the file stem).

    Returns
    -------
    GridMap

    Raises
    ------
    MapFormatError
        A malformed plan, naming the file and key.
    InvalidParameterError
        Bad parameters, or a plan too large at this resolution (the message names the file).

    Examples
    --------
    >>> import json, os, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "p.json")
    ...     plan = {"id": "sq", "verts": [[0, 0], [0.4, 0], [0.4, 0.2], [0, 0.2]]}
    ...     _ = open(p, "w").write(json.dumps(plan))
    ...     g = read_houseexpo_json(p)
    >>> g.shape, int((~g.occupied).sum()), g.name
    ((4, 6), 8, 'sq')
    """
    path = Path(path)
    res = check_positive("resolution_m", resolution_m)
    if isinstance(margin_cells, bool) or not isinstance(margin_cells, (int, np.integer)) or margin_cells < 0:
        raise InvalidParameterError(f"margin_cells must be an integer >= 0, got {margin_cells!r}")
    verts, plan_id = _read_plan(path)
    lo = verts.min(axis=0)
    hi = verts.max(axis=0)
    m = int(margin_cells)
    limit = max_cells()
    with np.errstate(over="ignore"):
        span = (hi - lo) / res  # inf for coordinates near +-1e308
    if not np.isfinite(span).all() or span.max() > limit or m > limit:
        raise InvalidParameterError(
            f"{path}: the plan spans {shorten(float(hi[0] - lo[0]))} x {shorten(float(hi[1] - lo[1]))} m, "
            f"more than the limit of {limit} cells at {res} m; use a coarser resolution "
            "(or set HOMENAV_MAX_CELLS)"
        )
    cols = max(int(math.ceil(span[0] - 1e-9)) + 2 * m, 1)
    rows = max(int(math.ceil(span[1] - 1e-9)) + 2 * m, 1)
    if rows * cols > limit:
        raise InvalidParameterError(
            f"{path}: {rows} x {cols} cells at {res} m exceeds the limit of {limit}; "
            "use a coarser resolution (or set HOMENAV_MAX_CELLS)"
        )
    outline = float(np.abs(np.diff(np.vstack([verts, verts[:1]]), axis=0)).sum() / res)
    if outline > limit / 16:
        raise InvalidParameterError(
            f"{path}: the plan's outline is {outline:.0f} cells long at {res} m, more than the limit of "
            f"{limit // 16} (a sixteenth of HOMENAV_MAX_CELLS); use a coarser resolution"
        )
    origin = (float(lo[0]) - m * res, float(lo[1]) - m * res)
    occ = rasterise_polygon(verts, rows, cols, res, origin)
    return GridMap(occ, res, origin, (plan_id or path.stem) if name is None else name)


def _read_plan(path: Path) -> tuple[np.ndarray, str | None]:
    doc = read_document(path, "json")
    if not isinstance(doc, dict) or "verts" not in doc:
        raise MapFormatError(path, "required key is missing (not a HouseExpo plan?)", key="verts")
    raw = doc["verts"]
    if not isinstance(raw, list) or not all(
        isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
        for v in raw
    ):
        raise MapFormatError(path, f"must be a list of [x, y] pairs, got {shorten(raw)}", key="verts")
    try:
        verts = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError):  # ragged pairs
        raise MapFormatError(path, "must be a list of [x, y] pairs", key="verts") from None
    if verts.ndim != 2 or verts.shape[1] != 2 or len(verts) < 3:
        raise MapFormatError(path, f"must be at least 3 [x, y] pairs, got shape {verts.shape}", key="verts")
    if not np.isfinite(verts).all():
        raise MapFormatError(path, "holds a non-finite coordinate", key="verts")
    plan_id = doc.get("id")
    return verts, plan_id if isinstance(plan_id, str) else None


def rasterise_polygon(
    verts: np.ndarray, rows: int, cols: int, resolution_m: float, origin_xy_m: tuple[float, float]
) -> np.ndarray:
    """Occupancy ``(rows, cols)``: False exactly where a cell lies entirely inside the polygon.

    ``verts`` is a closed polygon (first vertex not repeated, or repeated: both work), even-odd rule.
    A cell is free when its centre is inside (scanline parity) and no edge crosses its open square.

    >>> bool(rasterise_polygon(np.array([[0, 0], [3, 0], [3, 2], [0, 2]]), 2, 3, 1.0, (0.0, 0.0)).any())
    False
    """
    res = float(resolution_m)
    ox, oy = origin_xy_m
    # continuous cell coordinates u = x / res, v = y / res from the origin
    uv = (np.asarray(verts, dtype=np.float64) - (ox, oy)) / res
    inside = _centres_inside(uv, rows, cols)
    closed = np.vstack([uv, uv[:1]])
    for (u0, v0), (u1, v1) in zip(closed[:-1], closed[1:], strict=True):
        # long edges in pieces: each piece's bounding box, which _mark_segment tests cell by
        # cell, stays small; a cell meets the edge exactly when it meets one of its pieces
        pieces = max(1, int(math.ceil(max(abs(u1 - u0), abs(v1 - v0)) / _PIECE_CELLS)))
        t = np.linspace(0.0, 1.0, pieces + 1)
        pu, pv = u0 + t * (u1 - u0), v0 + t * (v1 - v0)
        pu[-1], pv[-1] = u1, v1
        for k in range(pieces):
            _mark_segment(inside, float(pu[k]), float(pv[k]), float(pu[k + 1]), float(pv[k + 1]), clear=True)
    return ~inside


_PIECE_CELLS = 64
_CROSSINGS_PER_CHUNK = 1 << 22


def _centres_inside(uv: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """Even-odd test of every cell centre against the polygon ``uv`` (cell units), by scanlines.

    Row ``r`` has its centres at ``v = rows - r - 0.5``. An edge crosses that line when
    ``min(v0, v1) <= v < max(v0, v1)`` (the usual half-open rule: a vertex on the line counts
    once); each crossing at ``u`` flips the parity of every centre ``c + 0.5 > u``. The flips are
    accumulated per row with an XOR prefix scan: O(cells + crossings), 2 bytes a cell.
    """
    flips = np.zeros((rows, cols + 1), dtype=np.uint8)
    closed = np.vstack([uv, uv[:1]])
    u0, v0, u1, v1 = closed[:-1, 0], closed[:-1, 1], closed[1:, 0], closed[1:, 1]
    keep = v0 != v1
    u0, v0, u1, v1 = u0[keep], v0[keep], u1[keep], v1[keep]
    vmin, vmax = np.minimum(v0, v1), np.maximum(v0, v1)
    b_lo = np.clip(np.ceil(vmin - 0.5), 0, rows).astype(np.int64)  # b = row counted from the bottom
    b_hi = np.clip(np.ceil(vmax - 0.5), 0, rows).astype(np.int64)  # exclusive
    counts = b_hi - b_lo
    ends = np.cumsum(counts)
    start = 0
    while start < len(counts):
        # a chunk of edges with a bounded number of crossings (memory stays flat)
        stop = int(np.searchsorted(ends, (ends[start - 1] if start else 0) + _CROSSINGS_PER_CHUNK, "right"))
        stop = max(stop, start + 1)
        sl = slice(start, stop)
        n = counts[sl]
        e = np.repeat(np.arange(start, stop), n)
        if len(e):
            first = np.repeat(np.cumsum(n) - n, n)
            b = b_lo[e] + (np.arange(len(e)) - first)
            y = b + 0.5
            u = u0[e] + (y - v0[e]) * ((u1[e] - u0[e]) / (v1[e] - v0[e]))
            c = np.clip(np.floor(u + 0.5), 0, cols).astype(np.int64)
            flat = (rows - 1 - b) * (cols + 1) + c
            odd = np.bincount(flat, minlength=rows * (cols + 1)).astype(np.uint8) & 1
            flips ^= odd.reshape(rows, cols + 1)
        start = stop
    return np.bitwise_xor.accumulate(flips, axis=1)[:, :cols].astype(bool)


def _mark_segment(
    touched: np.ndarray, u0: float, v0: float, u1: float, v1: float, clear: bool = False
) -> None:
    """Set (``clear``: reset) every cell whose open unit square meets segment (u0, v0)-(u1, v1).

    Cell units. A segment that only runs along a cell's border (a wall on a grid line) does not
    mark that cell: it still lies entirely inside the closed polygon. ``_EPS`` absorbs the rounding
    of metre coordinates such as 0.1 / 0.1.
    """
    rows, cols = touched.shape
    eps = _EPS
    c_lo = max(int(math.floor(min(u0, u1))) - 1, 0)
    c_hi = min(int(math.floor(max(u0, u1))) + 1, cols - 1)
    b_lo = max(int(math.floor(min(v0, v1))) - 1, 0)  # b = row counted from the bottom
    b_hi = min(int(math.floor(max(v0, v1))) + 1, rows - 1)
    if c_lo > c_hi or b_lo > b_hi:
        return
    cc, bb = np.meshgrid(np.arange(c_lo, c_hi + 1), np.arange(b_lo, b_hi + 1))
    # Separating axis theorem for an open square and a segment: the axes are x and y (strict
    # overlap of the extents) and the segment's normal (all 4 corners on one side, touching allowed).
    overlap = (
        (max(u0, u1) > cc + eps)
        & (min(u0, u1) < cc + 1 - eps)
        & (max(v0, v1) > bb + eps)
        & (min(v0, v1) < bb + 1 - eps)
    )
    du, dv = u1 - u0, v1 - v0
    norm = math.hypot(du, dv)
    if norm == 0.0:
        hit = overlap
    else:
        corners = ((0, 0), (1, 0), (0, 1), (1, 1))
        s = np.stack([(du * (bb + cv - v0) - dv * (cc + cu - u0)) / norm for cu, cv in corners])
        hit = overlap & ~((s >= -eps).all(axis=0) | (s <= eps).all(axis=0))
    touched[rows - 1 - bb[hit], cc[hit]] = not clear


_EPS = 1e-7


# -------------------------------------------------------------------------------------------- PNG
def read_houseexpo_png(
    path,
    resolution_m: float = DEFAULT_RESOLUTION_M,
    px_per_m: int = PNG_PX_PER_M,
    origin_xy_m: tuple[float, float] = (0.0, 0.0),
    name: str | None = None,
) -> GridMap:
    """Downsample a HouseExpo PNG render to ``resolution_m`` (see the module doc).

    ``resolution_m * px_per_m`` must be a whole number of pixels per cell.
    """
    from homenav.maps.ros import decode_error, open_pillow, quiet_decoder

    path = Path(path)
    res = check_positive("resolution_m", resolution_m)
    factor = round(res * px_per_m)
    if factor < 1 or abs(factor - res * px_per_m) > 1e-6:
        raise InvalidParameterError(
            f"resolution_m {resolution_m} must be a whole multiple of the render's "
            f"{1 / px_per_m:g} m per pixel"
        )
    with quiet_decoder() as c_messages:
        try:
            with open_pillow(path) as im:
                if im.mode not in ("L", "P", "RGB", "RGBA", "LA", "1"):
                    raise MapFormatError(path, f"unsupported image mode {im.mode!r} for a HouseExpo render")
                px = np.asarray(im.convert("L"))
        except MapFormatError:
            raise
        except Exception as e:  # a decoder failing on a damaged file (see ros.decode_error)
            raise decode_error(path, e, c_messages()) from None
    plan = px != PNG_PAD
    if not plan.any():
        raise MapFormatError(path, "the image holds only padding (value 128): no floor plan")
    r_idx = np.flatnonzero(plan.any(axis=1))
    c_idx = np.flatnonzero(plan.any(axis=0))
    crop = px[r_idx[0] : r_idx[-1] + 1, c_idx[0] : c_idx[-1] + 1]
    check_map_size(-(-crop.shape[0] // factor), -(-crop.shape[1] // factor), path, "downsampled map size")
    return downsample_free(crop == PNG_FREE, factor, res, origin_xy_m, path.stem if name is None else name)


def downsample_free(
    free: np.ndarray, factor: int, resolution_m: float, origin_xy_m=(0.0, 0.0), name: str = ""
) -> GridMap:
    """Coarse grid from a fine free mask: a coarse cell is free only if all its fine pixels are.

    The fine raster is padded with non-free pixels at the bottom and right to a multiple of
    ``factor``; the top-left corner is kept aligned (image row 0 = map top).
    """
    h, w = free.shape
    H, W = -(-h // factor), -(-w // factor)
    padded = np.zeros((H * factor, W * factor), dtype=bool)
    padded[:h, :w] = free
    # a 2-D array (numpy's stubs type a reduction over an axis tuple as np.bool | NDArray)
    coarse_free = cast(np.ndarray, padded.reshape(H, factor, W, factor).all(axis=(1, 3)))
    return GridMap(~coarse_free, resolution_m, origin_xy_m, name)


def is_houseexpo_render(path) -> bool:
    """True if ``path`` looks like a HouseExpo render: greyscale, canvas padding 128 in the corners."""
    from homenav.maps.ros import open_pillow, quiet_decoder

    try:
        # an oversized or damaged image is not a render; the plain reader then reports why
        with quiet_decoder(), open_pillow(path) as im:
            if im.mode != "L":
                return False
            w, h = im.size
            corners = [im.getpixel(p) for p in ((0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1))]
    except Exception:  # noqa: BLE001 - any failure to decode means "not a render"
        return False
    return all(c == PNG_PAD for c in corners)
