"""ROS map_server maps: a YAML file plus an image (PGM, PNG, ...), read and written.

Reference: ROS ``map_server`` (wiki.ros.org/map_server) and Nav2 ``nav2_map_server`` map_io.

YAML keys: ``image`` (path relative to the YAML file), ``resolution`` (m/pixel), ``origin``
``[x, y, yaw]`` (world pose of the image's lower-left pixel corner) are required. ``negate``
(0/1, default 0), ``occupied_thresh`` (default 0.65), ``free_thresh`` (default 0.196) and
``mode`` (``trinary`` default, ``scale``, ``raw``) are optional, with map_saver's defaults.

Pixel rule: Nav2's ``nav2_map_server`` map_io as released in Humble (``loadMapFromFile``). ROS 1's
map_server gives the same classes in ``trinary`` mode for grey, RGB and RGBA images (it averages
grey + alpha as two channels, lets ``negate`` act in ``raw`` mode and in ``scale`` mode makes only
fully transparent pixels unknown). Each pixel gets one of three classes, free, occupied or unknown
(Nav2's OccupancyGrid values 0, 100 and -1):

* the pixel's brightness ``shade`` in [0, 1] is the mean of its channels over 255. In
  ``trinary`` mode an image with an alpha channel (RGBA, grey + alpha, a palette with a
  transparent entry) counts alpha (255 = opaque) as a fourth channel beside red, green and blue
  (grey + alpha: the grey value three times), so ``shade = (R + G + B + A) / (4 * 255)``: an
  opaque 205 grey is then free and a transparent white pixel unknown. In ``scale`` and ``raw``
  mode only the colour channels are averaged.
* ``trinary`` and ``scale``: the occupancy is ``occ = 1 - shade``, or ``occ = shade`` if
  ``negate``; ``occ > occupied_thresh`` -> occupied, ``occ < free_thresh`` -> free (strict, so a
  value equal to a threshold is unknown), otherwise unknown. In ``scale`` mode every pixel that is
  not fully opaque (alpha < 255) is unknown. Between the thresholds Nav2's ``scale`` mode writes
  the graded occupancy ``rint(100 * (occ - free_thresh) / (occupied_thresh - free_thresh))``;
  where that rounds to 0 or 100 the cell is free or occupied, as in Nav2's grid (with the default
  thresholds a 205 pixel is free in ``scale`` mode), and the graded values 1..99, which a
  three-class grid cannot hold, are unknown (neither confidently free nor occupied).
* ``raw``: ``negate`` and the pixel thresholds do not apply; the grey value rounded to an integer
  is the occupancy in percent, and a value above 100 (205, 255, ...) is unknown. 0 is free, 100
  occupied; a graded value in between is classed as Nav2's map_saver classes a cell when it writes
  a trinary image: at most ``rint(100 * free_thresh)`` free, at least
  ``rint(100 * occupied_thresh)`` occupied, else unknown.

Newer Nav2 releases (Jazzy and later) load the image differently: a luminance-weighted grey
instead of the channel mean, inclusive thresholds (``>=``, ``<=``), and every pixel that is not
fully opaque unknown in ``trinary`` mode too (alpha is no longer averaged in). For a grey image
without alpha, such as every shared ROS map, both give the same classes unless a pixel's
occupancy equals a threshold exactly (impossible for an 8-bit image with the usual thresholds
0.65, 0.196 and 0.25).

The grid keeps the unknown cells as its ``unknown`` mask (:attr:`GridMap.unknown`); in its
``occupied`` array they become occupied (``unknown="occupied"``, the safe default for planning) or
free (``unknown="free"``). :func:`write_ros_map` writes a trinary PGM (0 occupied, 254 free, 205
unknown, thresholds 0.65 / 0.196), so read -> write -> read keeps every cell's class.

Image row 0 is the top (max y) of the map, which is also GridMap row 0, so the image is used
as is. A non-zero ``origin`` yaw cannot be represented by :class:`GridMap` (axis-aligned): it is
refused unless ``ignore_yaw=True``, which drops it with a warning (world coordinates are then
those of the unrotated map).

PGM (``P5`` binary and ``P2`` ASCII, comments allowed, maxval up to 65535) is read by the small
parser here; PNG, BMP, GIF, JPEG, TIFF and the other Netpbm formats go through Pillow, with its
warnings and its C libraries' messages kept off the terminal (a damaged file is one error).
An image is refused on its header, before anything is decoded, above
:func:`homenav.limits.max_pixels` (``HOMENAV_MAX_PIXELS``), and, since one pixel is one cell here,
above :func:`homenav.limits.max_cells` (``HOMENAV_MAX_CELLS``); reading then needs about 25 bytes
a pixel at peak.
"""

from __future__ import annotations

import math
import os
import re
import sys
import tempfile
import threading
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from homenav.errors import InvalidParameterError, MapFormatError, cut, os_reason, shorten
from homenav.fileio import atomic_write_files, check_input_file
from homenav.formats import read_document
from homenav.limits import max_pixels
from homenav.maps.grid import GridMap, check_map_size

MODES = ("trinary", "scale", "raw")
DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.196
#: Pixel values :func:`write_ros_map` uses (as map_saver does).
FREE_VALUE = 254
OCCUPIED_VALUE = 0
UNKNOWN_VALUE = 205
#: The image formats Pillow may try (others are not occupancy maps; fewer decoders, less risk).
PILLOW_FORMATS = ("PNG", "BMP", "GIF", "JPEG", "TIFF", "PPM")
#: A PGM header (magic, width, height, maxval, comments) must end within this many bytes.
PGM_HEADER_BYTES = 65536
#: Largest P2 raster text per pixel: 5 digits and a separator, generously padded.
_P2_BYTES_PER_PIXEL = 16


# ------------------------------------------------------------------------------------- reading
def read_ros_map(
    yaml_path, unknown: str = "occupied", ignore_yaw: bool = False, name: str | None = None
) -> GridMap:
    """Read a map_server YAML + image into a :class:`GridMap` (see the module doc for the rules).

    Parameters
    ----------
    yaml_path : str or os.PathLike
        The map's YAML file; its ``image`` is relative to it.
    unknown : {"occupied", "free"}
        What unknown cells become.
    ignore_yaw : bool
        Drop a non-zero origin yaw (with a warning) instead of refusing the map.
    name : str, optional
        The grid's name (default: the YAML file's stem).

    Returns
    -------
    GridMap

    Raises
    ------
    MapFormatError
        A malformed, oversized or unreadable YAML or image, naming the file and key.
    InvalidParameterError
        A bad ``unknown``.

    Examples
    --------
    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     write_ros_map(os.path.join(d, "m.yaml"), GridMap(np.eye(2, dtype=bool), 0.05, (1.0, 2.0)))
    ...     g = read_ros_map(os.path.join(d, "m.yaml"))
    >>> g.occupied.tolist(), g.resolution_m, g.origin_xy_m
    ([[True, False], [False, True]], 0.05, (1.0, 2.0))
    """
    if unknown not in ("occupied", "free"):
        raise InvalidParameterError(f"unknown must be 'occupied' or 'free', got {unknown!r}")
    yaml_path = Path(yaml_path)
    meta = _read_yaml(yaml_path)
    image_path, res, origin, yaw, negate, occ_th, free_th, mode = _parse_meta(yaml_path, meta)
    if yaw != 0.0:
        if not ignore_yaw:
            raise MapFormatError(
                yaml_path,
                f"origin yaw {yaw!r} is not 0; rotated maps are not supported (set the yaw to 0 in the "
                "file to use the map unrotated, world axes along the image's, or pass ignore_yaw=True to "
                "read_ros_map)",
                key="origin",
            )
        warnings.warn(f"{yaml_path}: origin yaw {yaw} ignored; the map is used unrotated", stacklevel=2)
    v, alpha = read_image_array(image_path)  # a fresh float64 array: worked on in place
    occupied, free = nav2_classes(v, alpha, mode, negate, occ_th, free_th)
    del v, alpha
    unknown_mask = ~(occupied | free)
    occ = ~free if unknown == "occupied" else occupied  # "occupied": occupied or unknown
    return GridMap(occ, res, origin, yaml_path.stem if name is None else name, unknown_mask)


def nav2_classes(
    grey: np.ndarray, alpha: np.ndarray | None, mode: str, negate: bool, occupied_thresh: float,
    free_thresh: float,
) -> tuple[np.ndarray, np.ndarray]:
    """``(occupied, free)`` bool masks of an image by the module doc's rule; the rest is unknown.

    ``grey`` is the mean of the colour channels (0..255, float64; used in place), ``alpha`` the
    alpha channel (0..255) or None for an image without one.
    """
    if mode == "raw":
        # the grey value itself is the occupancy in percent; negate and thresholds of the pixel do
        # not apply. A graded value 1..99 is classed as Nav2's map_saver classes it for a trinary
        # image: <= rint(100 free_thresh) free, >= rint(100 occupied_thresh) occupied.
        value = np.floor(grey + 0.5, out=grey)  # std::round of a non-negative value
        free_max = float(np.rint(free_thresh * 100.0))
        occ_min = float(np.rint(occupied_thresh * 100.0))
        inside = value <= 100.0
        occupied = (value >= occ_min) & inside
        free = value <= free_max
        occupied &= ~free  # map_saver tests free first (free_thresh == occupied_thresh)
        return occupied, free
    if mode == "trinary" and alpha is not None:
        # trinary averages alpha (255 = opaque) in with the three colour channels
        shade = np.rint(grey * 3.0, out=grey)
        shade += alpha
        shade /= 4.0 * 255.0
    else:
        shade = np.divide(grey, 255.0, out=grey)
    occ = shade if negate else np.subtract(1.0, shade, out=shade)
    occupied = occ > occupied_thresh
    free = occ < free_thresh
    if mode == "scale" and occupied_thresh > free_thresh:
        # the graded band: Nav2's value rint(100 (occ - ft) / (ot - ft)) is 0 (free) or 100
        # (occupied) at its ends; the graded values 1..99 between stay unknown
        band = ~(occupied | free)
        graded = np.rint((occ[band] - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
        free[band] = graded <= 0.0
        occupied[band] = graded >= 100.0
    if mode == "scale" and alpha is not None:
        opaque = alpha >= 255.0
        occupied &= opaque
        free &= opaque
    return occupied, free


def _read_yaml(yaml_path: Path) -> dict:
    meta = read_document(yaml_path, "yaml")
    if not isinstance(meta, dict):
        raise MapFormatError(yaml_path, "expected a YAML mapping with keys image, resolution, origin, ...")
    return meta


def _number(yaml_path: Path, meta: dict, key: str, default=None) -> float:
    if key not in meta:
        if default is None:
            raise MapFormatError(yaml_path, "required key is missing", key=key)
        return default
    v = meta[key]
    if not _is_number(v):
        raise MapFormatError(yaml_path, f"must be a finite number, got {shorten(v)}", key=key)
    return float(v)


def _is_number(v) -> bool:
    # the document reader keeps integers within a double's range, so float() cannot overflow
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _parse_meta(yaml_path: Path, meta: dict):
    if "image" not in meta:
        raise MapFormatError(yaml_path, "required key is missing", key="image")
    image = meta["image"]
    if not isinstance(image, str) or not image.strip() or "\0" in image:
        raise MapFormatError(yaml_path, f"must be a file name, got {shorten(image)}", key="image")
    image_path = Path(image).expanduser()
    if not image_path.is_absolute():
        image_path = yaml_path.parent / image_path
    try:
        check_input_file(image_path, "image file")
    except MapFormatError as e:
        reason = str(e).removeprefix(f"{image_path}: ")
        if reason == "image file not found":
            reason = f"image file not found: {image_path}"
        else:
            reason = f"image {shorten(str(image_path), 200)}: {reason}"
        raise MapFormatError(yaml_path, reason, key="image") from None
    res = _number(yaml_path, meta, "resolution")
    if res <= 0:
        raise MapFormatError(yaml_path, f"must be > 0, got {shorten(meta['resolution'])}", key="resolution")
    if "origin" not in meta:
        raise MapFormatError(yaml_path, "required key is missing", key="origin")
    origin = meta["origin"]
    if (
        not isinstance(origin, (list, tuple))
        or len(origin) not in (2, 3)
        or not all(_is_number(o) for o in origin)
    ):
        raise MapFormatError(
            yaml_path, f"must be [x, y, yaw] with finite numbers, got {shorten(origin)}", key="origin"
        )
    yaw = float(origin[2]) if len(origin) == 3 else 0.0
    negate = meta.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise MapFormatError(yaml_path, f"must be 0 or 1, got {shorten(negate)}", key="negate")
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
    if not isinstance(mode, str) or mode not in MODES:
        raise MapFormatError(yaml_path, f"must be one of {', '.join(MODES)}, got {shorten(mode)}", key="mode")
    return image_path, res, (float(origin[0]), float(origin[1])), yaw, bool(negate), occ_th, free_th, mode


@contextmanager
def _open_regular(path: Path):
    """``path`` opened for binary reading, never blocking on a FIFO; OS errors name the file."""
    check_input_file(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as e:
        raise MapFormatError(path, f"cannot read: {os_reason(e)}") from None
    with os.fdopen(fd, "rb") as fh:
        yield fh


def read_image_array(path) -> tuple[np.ndarray, np.ndarray | None]:
    """Grey values (float64, 0..255, row 0 = top) and alpha (or None) of an image file.

    PGM goes through :func:`read_pgm`; anything else through Pillow (formats
    :data:`PILLOW_FORMATS`), colour averaged over the colour channels as map_server does. The
    returned grey array is the caller's to modify.

    Raises
    ------
    MapFormatError
        Missing, unreadable, oversized (:func:`~homenav.limits.max_pixels`, and
        :func:`~homenav.limits.max_cells` since a pixel is a cell) or undecodable file.
    """
    path = Path(path)
    try:
        with _open_regular(path) as fh:
            magic = fh.read(2)
    except OSError as e:
        raise MapFormatError(path, f"cannot read: {os_reason(e)}") from None
    if magic in (b"P5", b"P2"):
        return np.asarray(read_pgm(path), dtype=np.float64).copy(), None
    return _read_pillow(path)


_FD2_LOCK = threading.RLock()


@contextmanager
def quiet_decoder():
    """Silence an image decoder: Python warnings (Pillow's "Corrupt EXIF data" and the like) and
    what C libraries print straight to file descriptor 2 (libtiff's "ZIPDecode: Decoding
    error ..."). Yields a function returning the captured C text, for an error message; whether
    the image loads or not, nothing reaches the terminal. File descriptor 2 belongs to the whole
    process, so decodes in several threads take turns (otherwise one could restore another's sink)."""
    with _FD2_LOCK, _fd2_to_sink() as captured:
        yield captured


@contextmanager
def _fd2_to_sink():
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):  # no usable fd 2 (an embedded interpreter)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield lambda: ""
        return
    with tempfile.TemporaryFile() as sink, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        os.dup2(sink.fileno(), 2)
        try:
            def captured() -> str:
                sink.seek(0)
                return sink.read(4096).decode("utf-8", "replace")

            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def open_pillow(path):
    """``PIL.Image.open(path)`` with homenav's size limit checked on the header, before decoding.

    Only :data:`PILLOW_FORMATS` are tried. Pillow's own decompression-bomb guard (a warning above
    about 89 M pixels, an exception above twice that) is replaced by
    :func:`~homenav.limits.max_pixels`, so every oversized image gives the same MapFormatError
    naming the file instead of a Pillow traceback or warning. Use it as a context manager, like
    ``Image.open``. Decoding errors are the caller's to convert (see :func:`decode_error`).
    """
    from PIL import Image

    path = Path(path)
    check_input_file(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            im = Image.open(path, formats=PILLOW_FORMATS)
        except Image.DecompressionBombError:
            # raised on the header's size alone, before any pixel data is read
            raise MapFormatError(
                path, f"declared image size exceeds the limit of {max_pixels()} pixels "
                "(set HOMENAV_MAX_PIXELS to raise it)"
            ) from None
    w, h = im.size
    try:
        check_map_size(h, w, path, "image size", width_first=True, pixels=True)
    except MapFormatError:
        im.close()
        raise
    return im


def decode_error(path, exc: BaseException, c_messages: str = "") -> MapFormatError:
    """The MapFormatError for an image Pillow could not open or decode.

    Pillow raises many kinds of exception on a damaged file (OSError, SyntaxError, ValueError,
    struct.error, IndexError, ...): every one of them means "this file cannot be decoded".
    """
    text = cut(exc, 240) if str(exc).strip() else type(exc).__name__
    first_c = next((ln.strip() for ln in c_messages.splitlines() if ln.strip()), "")
    if first_c and first_c not in text:
        text += f" ({cut(first_c, 120)})"
    return MapFormatError(path, f"cannot read image: {text}")


def _read_pillow(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    with quiet_decoder() as c_messages:
        try:
            with open_pillow(path) as im:
                check_map_size(im.size[1], im.size[0], path, "image size", width_first=True)  # px = cells
                im.load()
                mode = im.mode
                if mode.startswith("I;16"):
                    mode = "I;16"  # every 16-bit layout becomes native uint16 through numpy
                if mode not in ("1", "L", "RGB", "RGBA", "LA", "I;16", "I", "F"):
                    # palette and other layouts: RGBA only if the image has transparency (an alpha
                    # band or a transparent palette entry), as an image library reports it
                    has_alpha = "A" in im.getbands() or "a" in im.getbands() or "transparency" in im.info
                    mode = "RGBA" if has_alpha else "RGB"
                    im = im.convert(mode)
                a = np.asarray(im)
        except MapFormatError:
            raise
        except Exception as e:  # a decoder failing on a damaged file: see decode_error
            raise decode_error(path, e, c_messages()) from None
    if mode == "1":
        return a.astype(np.float64) * 255.0, None
    if mode in ("I;16", "I", "F"):
        with np.errstate(invalid="ignore"):  # a signalling NaN in a float TIFF raises "invalid" on cast
            a = a.astype(np.float64)
        a[~np.isfinite(a)] = 0.0  # a float TIFF may hold NaN or inf: no grey value
        top = 65535.0 if mode == "I;16" else max(float(a.max(initial=0.0)), 1.0)
        a *= 255.0 / top
        return np.clip(a, 0, 255, out=a), None
    if a.ndim == 2:
        return a.astype(np.float64), None
    alpha = a[..., -1].copy() if mode in ("RGBA", "LA") else None
    colour = a[..., :-1] if alpha is not None else a
    # the channel mean without a float copy of every channel (same value as astype().mean())
    grey = np.add.reduce(colour, axis=-1, dtype=np.float64)
    grey /= colour.shape[-1]
    return grey, alpha


def read_pgm(path) -> np.ndarray:
    """Pixel values (uint8 0..255, or uint16 for maxval > 255 scaled to 0..255 as float) of a PGM.

    Supports ``P5`` (binary, 8- or 16-bit big-endian) and ``P2`` (ASCII), with ``#`` comments in the
    header. Values are scaled to 0..255 if maxval is not 255. Only the declared raster is read
    (a P2 raster may take at most 16 bytes of text per pixel), in bounded pieces, so memory stays
    near the size of the result. Errors name the file.

    Raises
    ------
    MapFormatError
        Not a PGM, a malformed or oversized header, a truncated raster, a value above maxval.
    """
    path = Path(path)
    try:
        with _open_regular(path) as fh:
            head = fh.read(PGM_HEADER_BYTES)
            magic = head[:2]
            if magic not in (b"P5", b"P2"):
                raise MapFormatError(path, f"not a PGM file (magic {magic!r}, expected P5 or P2)")
            width, height, maxval, pos = _pgm_header(path, head)
            n = width * height
            if magic == b"P5":
                pos += 1  # exactly one whitespace byte separates the header from the raster
                dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
                need = n * dtype.itemsize
                fh.seek(pos)
                raster = fh.read(need)
                if len(raster) < need:
                    raise MapFormatError(
                        path,
                        f"PGM raster truncated: {len(raster)} bytes for {width} x {height} pixels ({need})",
                    )
                a = np.frombuffer(raster, dtype=dtype, count=n).reshape(height, width)
            else:
                fh.seek(pos)
                limit = n * _P2_BYTES_PER_PIXEL + PGM_HEADER_BYTES
                body = fh.read(limit + 1)
                if len(body) > limit:
                    raise MapFormatError(
                        path, f"P2 raster is longer than {limit} bytes for {width} x {height} pixels"
                    )
                a = _parse_p2(path, body, n, maxval).reshape(height, width)
    except OSError as e:
        raise MapFormatError(path, f"cannot read: {os_reason(e)}") from None
    if int(a.max(initial=0)) > maxval:
        raise MapFormatError(path, f"PGM value {int(a.max())} exceeds maxval {maxval}")
    if maxval == 255:
        return a.astype(np.uint8)
    return a.astype(np.float64) * (255.0 / maxval)


_PGM_DIGITS = 10  # a width, height or maxval longer than this is refused before int()


def _pgm_header(path: Path, head: bytes) -> tuple[int, int, int, int]:
    """(width, height, maxval, position after maxval) from the first bytes of a PGM."""
    pos = 2
    tokens: list[int] = []
    n = len(head)
    while len(tokens) < 3:
        while pos < n and (head[pos : pos + 1].isspace() or head[pos : pos + 1] == b"#"):
            if head[pos : pos + 1] == b"#":
                nl = head.find(b"\n", pos)
                pos = n if nl < 0 else nl + 1
            else:
                pos += 1
        start = pos
        while pos < n and head[pos : pos + 1].isdigit() and pos - start <= _PGM_DIGITS:
            pos += 1
        if start == pos:
            if n >= PGM_HEADER_BYTES:
                raise MapFormatError(path, f"PGM header longer than {PGM_HEADER_BYTES} bytes")
            raise MapFormatError(path, "malformed PGM header (expected width, height, maxval)")
        if pos - start > _PGM_DIGITS:
            raise MapFormatError(path, f"malformed PGM header (a number longer than {_PGM_DIGITS} digits)")
        tokens.append(int(head[start:pos]))
    width, height, maxval = tokens
    if width <= 0 or height <= 0:
        raise MapFormatError(path, f"PGM size must be positive, got {width} x {height}")
    check_map_size(height, width, path, "PGM size", width_first=True)
    if not 0 < maxval < 65536:
        raise MapFormatError(path, f"PGM maxval must be in 1..65535, got {maxval}")
    return width, height, maxval, pos


_NOT_P2 = re.compile(rb"[^0-9 \t\n\r\v\f]")
_P2_CHUNK = 1 << 18


def _parse_p2(path: Path, body: bytes, n: int, maxval: int) -> np.ndarray:
    """The first ``n`` values of a P2 raster, parsed in pieces of about 256 KB (uint32)."""
    bad = _NOT_P2.search(body)
    if bad is not None:
        raise MapFormatError(path, "P2 raster holds a non-integer value")
    out = np.empty(n, dtype=np.uint32)
    got = 0
    pos = 0
    while got < n and pos < len(body):
        end = min(pos + _P2_CHUNK, len(body))
        while end < len(body) and not body[end : end + 1].isspace():
            end += 1  # never split a number
        words = body[pos:end].split()
        pos = end
        if not words:
            continue
        words = words[: n - got]
        a = np.array(words)
        if a.dtype.itemsize > 5:  # more than 5 digits: above 65535 unless they are leading zeros
            a = np.char.lstrip(a, b"0")
            a[a == b""] = b"0"
            if int(np.char.str_len(a).max()) > 5:
                raise MapFormatError(path, f"PGM value above 65535 exceeds maxval {maxval}")
        out[got : got + len(words)] = a.astype(np.int64)
        got += len(words)
    if got < n:
        raise MapFormatError(path, f"P2 raster has {got} values, expected {n}")
    return out


# ------------------------------------------------------------------------------------- writing
def format_pgm(grid: GridMap) -> bytes:
    """Binary PGM (P5) of ``grid``: 254 free, 0 occupied, 205 unknown (``grid.unknown``), row 0 = top."""
    px = np.where(grid.occupied, OCCUPIED_VALUE, FREE_VALUE).astype(np.uint8)
    if grid.unknown is not None:
        px[grid.unknown] = UNKNOWN_VALUE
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

    Both files go through :func:`homenav.fileio.atomic_write_files`: written and synced under
    temporary names first, then renamed, image first; if anything fails before the renames
    neither file changes, and a failure of the second rename removes the freshly renamed image
    again.

    Raises
    ------
    InvalidParameterError
        ``image_name`` is not a plain file name.
    OutputError
        The files cannot be written.
    """
    yaml_path = Path(yaml_path)
    image_name = f"{yaml_path.stem}.pgm" if image_name is None else image_name
    if Path(image_name).name != image_name or not image_name:
        raise InvalidParameterError(f"image_name must be a plain file name, got {image_name!r}")
    image_path = yaml_path.parent / image_name
    atomic_write_files([
        (image_path, format_pgm(grid)),
        (yaml_path, format_ros_yaml(grid, image_name).encode("utf-8")),
    ])
