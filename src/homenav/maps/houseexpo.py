"""HouseExpo floor plans (Li et al., arXiv:1903.09845) as occupancy grids.

Two sources:

* the JSON plans: ``verts`` is one closed polygon (metres) bounding the free space; walls are its
  boundary, interior walls are thin indentations of it, doorways are gaps. :func:`read_houseexpo_json`
  rasterises it conservatively: a cell is free only if it lies entirely inside the polygon, i.e.
  its centre is inside and no polygon edge crosses the cell's interior. So walls thinner than a
  cell still block (they would vanish under centre sampling) and free space shrinks by at most one
  cell along each wall. A ring of ``margin_cells`` occupied cells surrounds the plan's bounding box.
  Cost: O(cells) for the inside test plus O(cells on each edge's bounding box) for the edges.
* the PNG renders (100 px/m; 255 free, 0 wall / outside the polygon, 128 canvas padding):
  :func:`read_houseexpo_png` crops to the non-padding part and downsamples to ``resolution_m``
  with the conservative rule "a coarse cell is occupied if any fine pixel in it is not free".
  The render is centred on its canvas, so the original metric offset is lost: the origin is the
  lower-left corner of the crop, ``(0, 0)`` unless given.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from homenav.errors import InvalidParameterError, MapFormatError, check_positive
from homenav.maps.grid import MAX_CELLS, GridMap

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
    """Rasterise a HouseExpo JSON plan (see the module doc). World coordinates are the plan's."""
    path = Path(path)
    res = check_positive("resolution_m", resolution_m)
    if isinstance(margin_cells, bool) or not isinstance(margin_cells, (int, np.integer)) or margin_cells < 0:
        raise InvalidParameterError(f"margin_cells must be an integer >= 0, got {margin_cells!r}")
    verts, plan_id = _read_plan(path)
    lo = verts.min(axis=0)
    hi = verts.max(axis=0)
    m = int(margin_cells)
    cols = int(math.ceil((hi[0] - lo[0]) / res - 1e-9)) + 2 * m
    rows = int(math.ceil((hi[1] - lo[1]) / res - 1e-9)) + 2 * m
    cols, rows = max(cols, 1), max(rows, 1)
    if rows * cols > MAX_CELLS:
        raise InvalidParameterError(
            f"{path}: {rows} x {cols} cells at {res} m exceeds the limit of {MAX_CELLS}; "
            "use a coarser resolution"
        )
    origin = (float(lo[0]) - m * res, float(lo[1]) - m * res)
    occ = rasterise_polygon(verts, rows, cols, res, origin)
    return GridMap(occ, res, origin, (plan_id or path.stem) if name is None else name)


def _read_plan(path: Path) -> tuple[np.ndarray, str | None]:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise MapFormatError(path, "file not found") from None
    except (UnicodeDecodeError, OSError) as e:
        raise MapFormatError(path, f"cannot read: {e}") from None
    except json.JSONDecodeError as e:
        raise MapFormatError(path, f"not valid JSON: {e.msg}", line=e.lineno) from None
    if not isinstance(doc, dict) or "verts" not in doc:
        raise MapFormatError(path, "required key is missing (not a HouseExpo plan?)", key="verts")
    try:
        verts = np.asarray(doc["verts"], dtype=np.float64)
    except (TypeError, ValueError):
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
    """
    res = float(resolution_m)
    ox, oy = origin_xy_m
    # Centre inside test, on continuous cell coordinates u = x / res, v = y / res from the origin.
    uv = (np.asarray(verts, dtype=np.float64) - (ox, oy)) / res
    cu = np.arange(cols) + 0.5
    cv = (rows - 1 - np.arange(rows)) + 0.5  # row r has its centre at v = rows - r - 0.5
    gu, gv = np.meshgrid(cu, cv)
    # matplotlib's point-in-polygon is the well-tested one; imported here so that loading other
    # maps does not pay for matplotlib.
    from matplotlib.path import Path as MplPath

    inside = MplPath(uv).contains_points(np.column_stack([gu.ravel(), gv.ravel()])).reshape(rows, cols)
    touched = np.zeros((rows, cols), dtype=bool)
    closed = np.vstack([uv, uv[:1]])
    for (u0, v0), (u1, v1) in zip(closed[:-1], closed[1:], strict=True):
        _mark_segment(touched, u0, v0, u1, v1)
    return ~(inside & ~touched)


def _mark_segment(touched: np.ndarray, u0: float, v0: float, u1: float, v1: float) -> None:
    """Set every cell whose open unit square meets segment (u0, v0)-(u1, v1) (cell units).

    A segment that only runs along a cell's border (a wall on a grid line) does not mark that
    cell: it still lies entirely inside the closed polygon. ``_EPS`` absorbs the rounding of
    metre coordinates such as 0.1 / 0.1.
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
    touched[rows - 1 - bb[hit], cc[hit]] = True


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
    from PIL import UnidentifiedImageError

    from homenav.maps.ros import open_pillow

    path = Path(path)
    res = check_positive("resolution_m", resolution_m)
    factor = round(res * px_per_m)
    if factor < 1 or abs(factor - res * px_per_m) > 1e-6:
        raise InvalidParameterError(
            f"resolution_m {resolution_m} must be a whole multiple of the render's "
            f"{1 / px_per_m:g} m per pixel"
        )
    try:
        with open_pillow(path) as im:
            if im.mode not in ("L", "P", "RGB", "RGBA", "LA", "1"):
                raise MapFormatError(path, f"unsupported image mode {im.mode!r} for a HouseExpo render")
            px = np.asarray(im.convert("L"))
    except FileNotFoundError:
        raise MapFormatError(path, "file not found") from None
    except MapFormatError:
        raise
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as e:
        raise MapFormatError(path, f"cannot read image: {e}") from None
    plan = px != PNG_PAD
    if not plan.any():
        raise MapFormatError(path, "the image holds only padding (value 128): no floor plan")
    r_idx = np.flatnonzero(plan.any(axis=1))
    c_idx = np.flatnonzero(plan.any(axis=0))
    crop = px[r_idx[0] : r_idx[-1] + 1, c_idx[0] : c_idx[-1] + 1]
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
    coarse_free = padded.reshape(H, factor, W, factor).all(axis=(1, 3))
    return GridMap(~coarse_free, resolution_m, origin_xy_m, name)


def is_houseexpo_render(path) -> bool:
    """True if ``path`` looks like a HouseExpo render: greyscale, canvas padding 128 in the corners."""
    from homenav.maps.ros import open_pillow

    try:
        # an oversized image is not a render; the plain reader then reports its size
        with open_pillow(path) as im:
            if im.mode != "L":
                return False
            w, h = im.size
            corners = [im.getpixel(p) for p in ((0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1))]
    except (OSError, ValueError, SyntaxError):
        return False
    return all(c == PNG_PAD for c in corners)
