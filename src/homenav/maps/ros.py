"""ROS map_server maps: a YAML file plus an image (PGM, PNG, ...), read and written.

Reference: ROS ``map_server`` (wiki.ros.org/map_server) and Nav2 ``nav2_map_server`` map_io.

YAML keys: ``image`` (path relative to the YAML file), ``resolution`` (m/pixel), ``origin``
``[x, y, yaw]`` (world pose of the image's lower-left pixel corner) are required. ``negate``
(0/1, default 0), ``occupied_thresh`` (default 0.65), ``free_thresh`` (default 0.196) and
``mode`` (``trinary`` default, ``scale``, ``raw``) are optional, with map_saver's defaults.

Pixel rule, as map_server's: ``v`` is the pixel value (colour images: mean of the colour
channels), ``v = 255 - v`` if ``negate``;

* ``trinary`` / ``scale``: ``p = (255 - v) / 255``; ``p > occupied_thresh`` -> occupied,
  ``p < free_thresh`` -> free, otherwise unknown. map_server's ``scale`` mode would give the
  in-between cells a graded occupancy; a boolean grid cannot hold it, so they are unknown here
  too (neither confidently free nor occupied). In ``scale`` mode a fully transparent pixel is
  unknown, as in map_server.
* ``raw``: ``v`` is the occupancy in percent (0..100), anything above 100 (255 = -1) is unknown;
  ``p = v / 100`` is then thresholded as above.

Unknown cells become occupied (``unknown="occupied"``, the safe default for planning) or free
(``unknown="free"``).

Image row 0 is the top (max y) of the map, which is also GridMap row 0, so the image is used
as is. A non-zero ``origin`` yaw cannot be represented by :class:`GridMap` (axis-aligned): it is
refused unless ``ignore_yaw=True``, which drops it with a warning (world coordinates are then
those of the unrotated map).

PGM (``P5`` binary and ``P2`` ASCII, comments allowed, maxval up to 65535) is read by the small
parser here; other formats go through Pillow. Declared image sizes above
:data:`homenav.maps.grid.MAX_CELLS` are refused before allocating.
"""

from __future__ import annotations

import math
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
import yaml

from homenav.errors import InvalidParameterError, MapFormatError
from homenav.maps.grid import MAX_CELLS, GridMap

MODES = ("trinary", "scale", "raw")
DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.196
#: Pixel values :func:`write_ros_map` uses (as map_saver does).
FREE_VALUE = 254
OCCUPIED_VALUE = 0


# ------------------------------------------------------------------------------------- reading
def read_ros_map(
    yaml_path, unknown: str = "occupied", ignore_yaw: bool = False, name: str | None = None
) -> GridMap:
    """Read a map_server YAML + image into a :class:`GridMap` (see the module doc for the rules)."""
    if unknown not in ("occupied", "free"):
        raise InvalidParameterError(f"unknown must be 'occupied' or 'free', got {unknown!r}")
    yaml_path = Path(yaml_path)
    meta = _read_yaml(yaml_path)
    image_path, res, origin, yaw, negate, occ_th, free_th, mode = _parse_meta(yaml_path, meta)
    if yaw != 0.0:
        if not ignore_yaw:
            raise MapFormatError(
                yaml_path,
                f"origin yaw {yaw!r} is not 0; rotated maps are not supported (pass ignore_yaw=True "
                "to drop the rotation)",
                key="origin",
            )
        warnings.warn(f"{yaml_path}: origin yaw {yaw} ignored; the map is used unrotated", stacklevel=2)
    values, alpha = read_image_array(image_path)
    v = values.astype(np.float64)
    if negate:
        v = 255.0 - v
    if mode == "raw":
        unknown_mask = v > 100.0
        p = v / 100.0
    else:
        p = (255.0 - v) / 255.0
        unknown_mask = np.zeros(v.shape, dtype=bool)
        if mode == "scale" and alpha is not None:
            unknown_mask |= alpha == 0
    occupied = (p > occ_th) & ~unknown_mask
    free = (p < free_th) & ~unknown_mask
    unknown_cells = ~(occupied | free)
    occ = occupied | unknown_cells if unknown == "occupied" else occupied
    return GridMap(occ, res, origin, yaml_path.stem if name is None else name)


def _read_yaml(yaml_path: Path) -> dict:
    try:
        text = yaml_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MapFormatError(yaml_path, "file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise MapFormatError(yaml_path, f"cannot read: {e}") from None
    try:
        meta = yaml.safe_load(text)
    except yaml.YAMLError as e:
        line = None
        mark = getattr(e, "problem_mark", None)
        if mark is not None:
            line = mark.line + 1
        raise MapFormatError(yaml_path, f"not valid YAML: {getattr(e, 'problem', e)}", line=line) from None
    if not isinstance(meta, dict):
        raise MapFormatError(yaml_path, "expected a YAML mapping with keys image, resolution, origin, ...")
    return meta


def _number(yaml_path: Path, meta: dict, key: str, default=None) -> float:
    if key not in meta:
        if default is None:
            raise MapFormatError(yaml_path, "required key is missing", key=key)
        return default
    v = meta[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise MapFormatError(yaml_path, f"must be a finite number, got {v!r}", key=key)
    return float(v)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _parse_meta(yaml_path: Path, meta: dict):
    if "image" not in meta:
        raise MapFormatError(yaml_path, "required key is missing", key="image")
    image = meta["image"]
    if not isinstance(image, str) or not image.strip():
        raise MapFormatError(yaml_path, f"must be a file name, got {image!r}", key="image")
    image_path = Path(image).expanduser()
    if not image_path.is_absolute():
        image_path = yaml_path.parent / image_path
    if not image_path.is_file():
        raise MapFormatError(yaml_path, f"image file not found: {image_path}", key="image")
    res = _number(yaml_path, meta, "resolution")
    if res <= 0:
        raise MapFormatError(yaml_path, f"must be > 0, got {meta['resolution']!r}", key="resolution")
    if "origin" not in meta:
        raise MapFormatError(yaml_path, "required key is missing", key="origin")
    origin = meta["origin"]
    if (
        not isinstance(origin, (list, tuple))
        or len(origin) not in (2, 3)
        or not all(_is_number(o) for o in origin)
    ):
        raise MapFormatError(
            yaml_path, f"must be [x, y, yaw] with finite numbers, got {origin!r}", key="origin"
        )
    yaw = float(origin[2]) if len(origin) == 3 else 0.0
    negate = meta.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise MapFormatError(yaml_path, f"must be 0 or 1, got {negate!r}", key="negate")
    occ_th = _number(yaml_path, meta, "occupied_thresh", DEFAULT_OCCUPIED_THRESH)
    free_th = _number(yaml_path, meta, "free_thresh", DEFAULT_FREE_THRESH)
    for key, t in (("occupied_thresh", occ_th), ("free_thresh", free_th)):
        if not 0.0 <= t <= 1.0:
            raise MapFormatError(yaml_path, f"must be in [0, 1], got {t!r}", key=key)
    if free_th > occ_th:
        raise MapFormatError(
            yaml_path, f"free_thresh {free_th} is above occupied_thresh {occ_th}", key="free_thresh"
        )
    mode = meta.get("mode", "trinary")
    if mode not in MODES:
        raise MapFormatError(yaml_path, f"must be one of {', '.join(MODES)}, got {mode!r}", key="mode")
    return image_path, res, (float(origin[0]), float(origin[1])), yaw, bool(negate), occ_th, free_th, mode


def read_image_array(path) -> tuple[np.ndarray, np.ndarray | None]:
    """Grey values (float, 0..255, row 0 = top) and alpha (or None) of an image file.

    PGM goes through :func:`read_pgm`; anything else through Pillow, colour averaged over the
    colour channels as map_server does.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            magic = fh.read(2)
    except FileNotFoundError:
        raise MapFormatError(path, "image file not found") from None
    if magic in (b"P5", b"P2"):
        return read_pgm(path).astype(np.float64), None
    return _read_pillow(path)


def open_pillow(path):
    """``PIL.Image.open(path)`` with homenav's size limit checked on the header, before decoding.

    Pillow's own decompression-bomb guard (a warning above about 89 M pixels, an exception above
    twice that) is replaced by :data:`MAX_CELLS`, so every oversized image gives the same
    MapFormatError naming the file instead of a Pillow traceback or warning. Use it as a context
    manager, like ``Image.open``.
    """
    from PIL import Image

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", Image.DecompressionBombWarning)
        try:
            im = Image.open(path)
        except Image.DecompressionBombError:
            # raised on the header's size alone, before any pixel data is read
            raise MapFormatError(
                path, f"declared image size exceeds the limit of {MAX_CELLS} cells"
            ) from None
    w, h = im.size
    if w * h > MAX_CELLS:
        im.close()
        raise MapFormatError(path, f"image size {w} x {h} exceeds the limit of {MAX_CELLS} cells")
    return im


def _read_pillow(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    from PIL import UnidentifiedImageError

    try:
        with open_pillow(path) as im:
            im.load()
            mode = im.mode
            if mode.startswith("I;16"):
                mode = "I;16"  # every 16-bit layout becomes native uint16 through numpy
            if mode in ("1", "L", "P", "RGB", "RGBA", "LA", "I;16", "I", "F"):
                if mode == "P":
                    im = im.convert("RGBA")
                    mode = "RGBA"
                a = np.asarray(im)
            else:
                im = im.convert("RGBA")
                mode = "RGBA"
                a = np.asarray(im)
    except MapFormatError:
        raise
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as e:
        raise MapFormatError(path, f"cannot read image: {e}") from None
    if mode == "1":
        return a.astype(np.float64) * 255.0, None
    if mode in ("I;16", "I", "F"):
        a = a.astype(np.float64)
        top = 65535.0 if mode == "I;16" else max(float(a.max()), 1.0)
        return np.clip(a / top * 255.0, 0, 255), None
    if a.ndim == 2:
        return a.astype(np.float64), None
    alpha = a[..., -1] if mode in ("RGBA", "LA") else None
    colour = a[..., :-1] if alpha is not None else a
    return colour.astype(np.float64).mean(axis=-1), alpha


def read_pgm(path) -> np.ndarray:
    """Pixel values (uint8 0..255, or uint16 for maxval > 255 scaled to 0..255 as float) of a PGM.

    Supports ``P5`` (binary, 8- or 16-bit big-endian) and ``P2`` (ASCII), with ``#`` comments in the
    header. Values are scaled to 0..255 if maxval is not 255. Errors name the file.
    """
    path = Path(path)
    data = path.read_bytes()
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise MapFormatError(path, f"not a PGM file (magic {magic!r}, expected P5 or P2)")
    pos = 2
    tokens: list[int] = []
    while len(tokens) < 3:
        # skip whitespace and comments
        while pos < len(data) and (data[pos : pos + 1].isspace() or data[pos : pos + 1] == b"#"):
            if data[pos : pos + 1] == b"#":
                nl = data.find(b"\n", pos)
                pos = len(data) if nl < 0 else nl + 1
            else:
                pos += 1
        start = pos
        while pos < len(data) and data[pos : pos + 1].isdigit():
            pos += 1
        if start == pos:
            raise MapFormatError(path, "malformed PGM header (expected width, height, maxval)")
        tokens.append(int(data[start:pos]))
    width, height, maxval = tokens
    if width <= 0 or height <= 0:
        raise MapFormatError(path, f"PGM size must be positive, got {width} x {height}")
    if width * height > MAX_CELLS:
        raise MapFormatError(path, f"PGM size {width} x {height} exceeds the limit of {MAX_CELLS} cells")
    if not 0 < maxval < 65536:
        raise MapFormatError(path, f"PGM maxval must be in 1..65535, got {maxval}")
    n = width * height
    if magic == b"P5":
        pos += 1  # exactly one whitespace byte separates the header from the raster
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        need = n * dtype.itemsize
        if len(data) - pos < need:
            raise MapFormatError(
                path, f"PGM raster truncated: {len(data) - pos} bytes for {width} x {height} pixels ({need})"
            )
        a = np.frombuffer(data, dtype=dtype, count=n, offset=pos).reshape(height, width)
    else:
        words = data[pos:].split()
        if len(words) < n:
            raise MapFormatError(
                path, f"P2 raster has {len(words)} values, expected {width} x {height} = {n}"
            )
        try:
            a = np.array([int(w) for w in words[:n]], dtype=np.int64).reshape(height, width)
        except ValueError:
            raise MapFormatError(path, "P2 raster holds a non-integer value") from None
    if int(a.max(initial=0)) > maxval:
        raise MapFormatError(path, f"PGM value {int(a.max())} exceeds maxval {maxval}")
    if maxval == 255:
        return a.astype(np.uint8)
    return a.astype(np.float64) * (255.0 / maxval)


# ------------------------------------------------------------------------------------- writing
def format_pgm(grid: GridMap) -> bytes:
    """Binary PGM (P5) of ``grid``: 254 free, 0 occupied, row 0 = top."""
    px = np.where(grid.occupied, OCCUPIED_VALUE, FREE_VALUE).astype(np.uint8)
    header = f"P5\n# CREATOR: homenav\n{grid.cols} {grid.rows}\n255\n".encode("ascii")
    return header + px.tobytes()


def format_ros_yaml(grid: GridMap, image_name: str) -> str:
    ox, oy = grid.origin_xy_m
    # repr keeps every float bit, so write -> read reproduces resolution and origin exactly.
    return (
        f"image: {image_name}\n"
        "mode: trinary\n"
        f"resolution: {grid.resolution_m!r}\n"
        f"origin: [{ox!r}, {oy!r}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {DEFAULT_OCCUPIED_THRESH}\n"
        f"free_thresh: {DEFAULT_FREE_THRESH}\n"
    )


def write_ros_map(yaml_path, grid: GridMap, image_name: str | None = None) -> None:
    """Write ``grid`` as map_server YAML + PGM beside it (``image_name`` default: ``<stem>.pgm``).

    Both files are written to temporary names first and then renamed, image first; if anything
    fails before the renames neither file changes, and a failure of the second rename removes
    the freshly renamed image again.
    """
    yaml_path = Path(yaml_path)
    image_name = f"{yaml_path.stem}.pgm" if image_name is None else image_name
    if Path(image_name).name != image_name or not image_name:
        raise InvalidParameterError(f"image_name must be a plain file name, got {image_name!r}")
    image_path = yaml_path.parent / image_name
    yaml_path.parent.mkdir(parents=True, exist_ok=True)
    temps: list[str] = []
    try:
        for data in (format_pgm(grid), format_ros_yaml(grid, image_name).encode("utf-8")):
            fd, tmp = tempfile.mkstemp(prefix=".homenav.", suffix=".tmp", dir=yaml_path.parent)
            temps.append(tmp)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        os.replace(temps[0], image_path)
        try:
            os.replace(temps[1], yaml_path)
        except BaseException:
            image_path.unlink(missing_ok=True)
            raise
    finally:
        for tmp in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
