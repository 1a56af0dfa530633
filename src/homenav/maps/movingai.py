"""Moving AI benchmark formats: ``.map`` grids and ``.scen`` scenario files.

Reference: N. Sturtevant, "Benchmarks for Grid-Based Pathfinding", IEEE TCIAIG 4(2), 2012,
and https://movingai.com/benchmarks/formats.html.

``.map``: four header lines (``type octile``, ``height H``, ``width W``, ``map``; ``height`` and
``width`` may come in either order), then ``H`` rows of exactly ``W`` terrain characters. Row 0 of
the file is row 0 of the :class:`GridMap` (the top of the map as drawn), so a Moving AI cell
``(x, y)`` is the GridMap cell ``(row=y, col=x)``.

Terrain codes:

* passable: ``.`` (ground), ``G`` (ground), ``S`` (swamp: passable from ground);
* blocked: ``@`` and ``O`` (out of bounds), ``T`` (trees);
* ``W`` (water) is "passable only from water" in the benchmark definition. A home robot cannot
  drive through water and homenav's grid is plain free/occupied, so water is read as **blocked**.
  This changes no benchmark answer for a query whose start and goal are on ground (a path can
  never enter water from ground), which is the only kind homenav runs.

The reader accepts LF or CRLF line ends, a missing final newline and trailing blank lines. It
refuses, with a :class:`~homenav.errors.MapFormatError` naming the file and line: a missing or
malformed header, a declared size above :func:`homenav.limits.max_cells` (``HOMENAV_MAX_CELLS``;
checked on the header, before anything is allocated or the grid is read), rows of the wrong
length, too few or too many rows, and unknown characters. Parsing is O(cells) with numpy (a
512 x 512 map takes milliseconds) and reads only the declared size (about 5 bytes a cell).

``.scen``: a ``version 1`` line, then one query per line, 9 TAB-separated fields
``bucket map map_width map_height start_x start_y goal_x goal_y optimal_length``. Two dialects
exist (see shared/data/SOURCES.md): current movingai.com files print the length with 8 decimals
(``dialect="movingai"``, compare within ~1e-5), older hog2 copies round it to 6 significant
digits (``dialect="hog2"``, compare within max(5e-3, 1e-5 * length)). The dialect is decided per
file from the printed lengths; every query carries the matching absolute ``tolerance``. A
``.scen`` file is read whole, so it may be at most :func:`homenav.limits.max_text_bytes` bytes
(``HOMENAV_MAX_TEXT_BYTES``, 4 MiB: about 75,000 queries; the largest benchmark file is 0.7 MB).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

import numpy as np

from homenav.errors import MapFormatError, os_reason, shorten
from homenav.fileio import atomic_write_text, check_input_file, read_input
from homenav.limits import max_text_bytes
from homenav.maps.grid import GridMap, check_map_size

PASSABLE = frozenset(".GS")
BLOCKED = frozenset("@OTW")

# Byte -> 0 free, 1 blocked, 2 not a terrain code. One table lookup classifies a whole map.
_CODE = np.full(256, 2, dtype=np.uint8)
for _ch in PASSABLE:
    _CODE[ord(_ch)] = 0
for _ch in BLOCKED:
    _CODE[ord(_ch)] = 1

_HEADER_LINES = 4


# ------------------------------------------------------------------------------------------ .map
def read_map(path, resolution_m: float = 1.0, name: str | None = None) -> GridMap:
    """Read a Moving AI ``.map`` file into a :class:`GridMap` (origin (0, 0)).

    ``resolution_m`` is the edge of one cell in metres (1.0 makes metres equal cells, which is how
    the benchmark lengths are measured). ``name`` defaults to the file stem.
    """
    path = check_input_file(path)
    try:
        fh = open(path, "rb")
    except OSError as e:
        raise MapFormatError(path, f"cannot open: {os_reason(e)}") from None
    try:
        with fh:
            height, width = _read_header(fh, path)
            # Bound the read by the declared size so a lying header cannot make us read gigabytes.
            body = fh.read(height * (width + 2) + 4096)
            extra = fh.read(1)
    except OSError as e:
        raise MapFormatError(path, f"cannot read: {os_reason(e)}") from None
    lines = body.split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()  # the final newline
    rows = [ln[:-1] if ln.endswith(b"\r") else ln for ln in lines]
    first = _HEADER_LINES + 1  # file line number of grid row 0
    if len(rows) < height:
        raise MapFormatError(
            path, f"header declares height {height} but the file has only {len(rows)} grid rows",
            line=first + len(rows),
        )
    for i in range(height, len(rows)):
        if rows[i].strip():
            raise MapFormatError(path, f"more grid rows than the declared height {height}", line=first + i)
    if extra.strip():
        raise MapFormatError(path, f"more grid rows than the declared height {height}", line=first + height)
    rows = rows[:height]
    for i, row in enumerate(rows):
        if len(row) != width:
            raise MapFormatError(
                path, f"grid row {i} has {len(row)} characters, expected width {width}", line=first + i
            )
    codes = _CODE[np.frombuffer(b"".join(rows), dtype=np.uint8)].reshape(height, width)
    bad = np.argwhere(codes == 2)
    if len(bad):
        r, c = (int(v) for v in bad[0])
        ch = rows[r][c : c + 1].decode("latin-1")
        raise MapFormatError(
            path,
            f"unknown terrain character {ch!r} at column {c} (valid: . G S passable; @ O T W blocked)",
            line=first + r,
        )
    return GridMap(codes == 1, resolution_m, (0.0, 0.0), path.stem if name is None else name)


def _read_header(fh, path: Path) -> tuple[int, int]:
    """Parse the 4 header lines from ``fh``; return (height, width) after the size check."""
    header: list[str] = []
    for _ in range(_HEADER_LINES):
        raw = fh.readline(256)
        if not raw:
            break
        header.append(raw.decode("latin-1").rstrip("\r\n"))
    if not header or header[0].split()[:1] != ["type"]:
        raise MapFormatError(path, "expected 'type octile' as the first line (not a Moving AI .map?)", line=1)
    typ = header[0].split()
    if len(typ) != 2 or typ[1].lower() != "octile":
        raise MapFormatError(path, f"unsupported map type {header[0]!r}; expected 'type octile'", line=1)
    dims: dict[str, int] = {}
    for lineno in (2, 3):
        if len(header) < lineno:
            raise MapFormatError(path, "header ends early; expected 'height H' and 'width W'", line=lineno)
        parts = header[lineno - 1].split()
        if len(parts) != 2 or parts[0] not in ("height", "width") or parts[0] in dims:
            raise MapFormatError(
                path, f"expected 'height H' or 'width W', got {header[lineno - 1]!r}", line=lineno
            )
        if not re.fullmatch(r"\d+", parts[1]) or int(parts[1]) <= 0:
            raise MapFormatError(
                path, f"{parts[0]} must be a positive integer, got {parts[1]!r}", line=lineno
            )
        dims[parts[0]] = int(parts[1])
    if len(header) < 4 or header[3].strip() != "map":
        got = repr(header[3]) if len(header) >= 4 else "end of file"
        raise MapFormatError(path, f"expected the line 'map' before the grid, got {got}", line=4)
    height, width = dims["height"], dims["width"]
    try:
        check_map_size(height, width, path, "declared size")
    except MapFormatError as e:
        raise MapFormatError(path, str(e).removeprefix(f"{path}: "), line=2) from None
    return height, width


def format_map(grid: GridMap) -> str:
    """The ``.map`` text of ``grid``: ``.`` free, ``@`` occupied, LF line ends, final newline."""
    chars = np.where(grid.occupied, ord("@"), ord(".")).astype(np.uint8)
    body = b"\n".join(row.tobytes() for row in chars).decode("ascii")
    return f"type octile\nheight {grid.rows}\nwidth {grid.cols}\nmap\n{body}\n"


def write_map(path, grid: GridMap) -> None:
    """Write ``grid`` as a Moving AI ``.map`` (atomically). Resolution and origin are not stored."""
    atomic_write_text(path, format_map(grid))


# ----------------------------------------------------------------------------------------- .scen
#: Absolute tolerance for 8-decimal lengths (they differ from exact doubles by up to ~3e-7).
TOL_MOVINGAI = 1e-5
#: For 6-significant-digit lengths: max(TOL_HOG2_ABS, TOL_HOG2_REL * length).
TOL_HOG2_ABS = 5e-3
TOL_HOG2_REL = 1e-5

_EIGHT_DECIMALS = re.compile(r"\d+\.\d{8}")
_INTEGER = re.compile(r"-?\d{1,18}")
_SEVEN_INTEGERS = re.compile(r"-?\d{1,18}(?:\t-?\d{1,18}){6}")


@dataclass(frozen=True)
class ScenarioQuery:
    """One line of a ``.scen`` file.

    ``start_xy`` / ``goal_xy`` are Moving AI ``(x, y)`` = (column, row) as written in the file;
    ``start_cell`` / ``goal_cell`` are the same points as GridMap ``(row, col)``. ``optimal_length``
    is in cells (straight 1, diagonal sqrt 2, no corner cutting). ``tolerance`` is the absolute
    difference a correct optimal planner may show against ``optimal_length`` given the file's
    printed precision. ``line`` is the 1-based line number in the file.
    """

    bucket: int
    map_name: str
    map_width: int
    map_height: int
    start_cell: tuple[int, int]
    goal_cell: tuple[int, int]
    start_xy: tuple[int, int]
    goal_xy: tuple[int, int]
    optimal_length: float
    tolerance: float
    dialect: str
    line: int

    @property
    def map_basename(self) -> str:
        """The map field's file name (hog2 files give a path such as ``maps/dao/arena.map``)."""
        return PurePosixPath(self.map_name.replace("\\", "/")).name

    def matches(self, cost: float) -> bool:
        """True if ``cost`` equals ``optimal_length`` within ``tolerance``."""
        return abs(float(cost) - self.optimal_length) <= self.tolerance


def read_scen(path) -> list[ScenarioQuery]:
    """Read a Moving AI ``.scen`` file (either dialect) into a list of :class:`ScenarioQuery`.

    Blank lines are skipped. A bad version line, a line without 9 fields, a non-integer
    coordinate, a point outside the declared map size or a non-finite/negative length raises a
    :class:`MapFormatError` naming the file and line; so does a file above the size limit.
    """
    path = Path(path)
    try:
        text = read_input(path, max_text_bytes(), "HOMENAV_MAX_TEXT_BYTES").decode("utf-8")
    except UnicodeDecodeError as e:
        raise MapFormatError(path, f"not a text file ({e.reason} at byte {e.start})") from None
    lines = text.splitlines()
    if not lines or lines[0].split() != ["version", "1"]:
        got = shorten(lines[0]) if lines else "an empty file"
        raise MapFormatError(path, f"expected 'version 1' as the first line, got {got}", line=1)
    raw: list[tuple[int, list[str]]] = []
    for i, text_line in enumerate(lines[1:], start=2):
        if not text_line.strip():
            continue
        fields = text_line.split("\t") if "\t" in text_line else text_line.split()
        fields = [f.strip() for f in fields]
        if len(fields) != 9:
            raise MapFormatError(
                path, f"expected 9 TAB-separated fields, got {len(fields)}: {text_line[:80]!r}", line=i
            )
        raw.append((i, fields))
    dialect = "movingai" if raw and all(_EIGHT_DECIMALS.fullmatch(f[8]) for _, f in raw) else "hog2"
    return [_parse_query(path, i, f, dialect) for i, f in raw]


_INT_NAMES = ("bucket", "map_width", "map_height", "start_x", "start_y", "goal_x", "goal_y")


def _parse_query(path: Path, lineno: int, f: list[str], dialect: str) -> ScenarioQuery:
    ints_text = [f[0], *f[2:8]]
    # one match for the seven integer fields (the common case); the slow path names the bad one
    if not _SEVEN_INTEGERS.fullmatch("\t".join(ints_text)):
        for name, text in zip(_INT_NAMES, ints_text, strict=True):
            if not _INTEGER.fullmatch(text):
                raise MapFormatError(
                    path, f"{name} must be an integer of at most 18 digits, got {shorten(text)}", line=lineno
                )
    bucket, w, h, sx, sy, gx, gy = map(int, ints_text)
    if not f[1]:
        raise MapFormatError(path, "empty map name", line=lineno)
    if w <= 0 or h <= 0:
        raise MapFormatError(path, f"map size must be positive, got {w} x {h}", line=lineno)
    for p, x, y in (("start", sx, sy), ("goal", gx, gy)):
        if not (0 <= x < w and 0 <= y < h):
            raise MapFormatError(path, f"{p} ({x}, {y}) is outside the declared {w} x {h} map", line=lineno)
    try:
        length = float(f[8]) if len(f[8]) <= 100 else math.nan
    except ValueError:
        raise MapFormatError(path, f"optimal_length must be a number, got {shorten(f[8])}",
                             line=lineno) from None
    if not math.isfinite(length) or length < 0:
        raise MapFormatError(path, f"optimal_length must be finite and >= 0, got {shorten(f[8])}",
                             line=lineno)
    tol = TOL_MOVINGAI if dialect == "movingai" else max(TOL_HOG2_ABS, TOL_HOG2_REL * length)
    return ScenarioQuery(
        bucket=bucket, map_name=f[1], map_width=w, map_height=h,
        start_cell=(sy, sx), goal_cell=(gy, gx), start_xy=(sx, sy), goal_xy=(gx, gy),
        optimal_length=length, tolerance=tol, dialect=dialect, line=lineno,
    )


def scen_map_path(scen_path, queries: list[ScenarioQuery] | None = None) -> Path:
    """The ``.map`` file a scenario file refers to, looked up beside it by the map field's basename.

    Raises :class:`MapFormatError` if the file names no map, several maps, or a map that is absent.
    """
    scen_path = Path(scen_path)
    queries = read_scen(scen_path) if queries is None else queries
    names = {q.map_basename for q in queries}
    if len(names) != 1:
        what = "no queries" if not names else f"several maps: {', '.join(sorted(names))}"
        raise MapFormatError(scen_path, f"expected queries on exactly one map, found {what}")
    candidate = scen_path.parent / names.pop()
    if not candidate.is_file():
        raise MapFormatError(scen_path, f"its map {candidate.name!r} was not found beside it ({candidate})")
    return candidate


def format_scen(queries: list[ScenarioQuery]) -> str:
    """``.scen`` text (current dialect: 8-decimal lengths) for ``queries``."""
    out = ["version 1"]
    for q in queries:
        out.append(
            "\t".join(
                str(v)
                for v in (q.bucket, q.map_name, q.map_width, q.map_height, *q.start_xy, *q.goal_xy)
            )
            + f"\t{q.optimal_length:.8f}"
        )
    return "\n".join(out) + "\n"


def write_scen(path, queries: list[ScenarioQuery]) -> None:
    """Write ``queries`` as a ``.scen`` file (current dialect), atomically."""
    atomic_write_text(path, format_scen(queries))
