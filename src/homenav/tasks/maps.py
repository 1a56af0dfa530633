"""Map specs: the one grammar every command reads a map or a set of maps by.

``homenav navigate --map``, ``evaluate --map``, ``reproduce --maps``, a pairs file's ``map`` column
and the Gymnasium environment's ``map=`` all name maps with these words (:func:`expand_maps`):

* a built-in name (``home``) or a map file (``.map``, ``.yaml``, ``.json``, ``.png``, ...; ``file:``
  before a path is allowed);
* ``paper`` -- the paper scenario: the home map with its fixed query and two shuttling obstacles;
* ``layout:SEED`` -- one generated home (:func:`homenav.tasks.layouts.generate_home`, 40 x 40 cells
  at 0.2 m), ``layout:SEED:RxC`` another size, ``layout:SEED:RxC:cLEVEL`` a clutter level;
  ``layouts:N`` the seeds 0..N-1, ``layouts:A-B`` the seeds A..B, ``layouts:N:RxC`` another size;
* ``ros`` -- every shared ROS map (``HOMENAV_DATA/ros/*/*.yaml``), ``ros:NAME`` one of them,
  ``ros-homes`` the two home-like ones (turtlebot3_world, aws_small_house);
* ``houseexpo`` -- every shared HouseExpo plan (JSON plans, then PNG renders), ``houseexpo:N`` the
  first N renders;
* ``shared`` -- ``ros`` and ``houseexpo``.

Each word expands to :class:`MapEntry` rows (what loads the map, its label, the group a benchmark
pools it in); :func:`load_grid` loads one (cached per process). A bare ``layouts`` -- a new layout
at every draw -- is a family only the Gymnasium environment draws from.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from homenav.errors import InvalidParameterError, shorten
from homenav.maps.grid import GridMap

#: size and cell of a generated layout named without one
LAYOUT_SIZE = (40, 40)
LAYOUT_RESOLUTION_M = 0.2
#: the home-like ROS maps of the shared data (``ros-homes``)
ROS_HOMES = ("turtlebot3_world", "aws_small_house")
#: most layouts one spec may name
MAX_LAYOUTS = 100_000
#: the words of the grammar besides names and files (for messages)
WORDS = ("home, paper, layout:SEED, layouts:N, layouts:A-B, ros, ros:NAME, ros-homes, houseexpo, "
         "houseexpo:N, shared")

_LAYOUT = re.compile(r"^layout:(\d{1,18})(?::(\d{1,6})x(\d{1,6}))?(?::c([0-9.eE+-]{1,24}))?$")
_LAYOUTS = re.compile(r"^layouts:(\d{1,18})(?:-(\d{1,18}))?(?::(\d{1,6})x(\d{1,6}))?$")


@dataclass(frozen=True)
class MapEntry:
    """One map of a suite: ``spec`` loads it (:func:`load_grid`); ``label`` names it in tables;
    ``group`` pools rows; ``unknown``: what a ROS map's unknown cells become (``"occupied"`` or
    ``"free"``)."""

    spec: str
    label: str
    group: str
    unknown: str = "occupied"


def layout_spec(seed: int, rows: int = LAYOUT_SIZE[0], cols: int = LAYOUT_SIZE[1],
                clutter: float | None = None) -> str:
    """The spec of one generated layout (the short ``layout:SEED`` for the default size).

    >>> layout_spec(7), layout_spec(7, 60, 60), layout_spec(7, clutter=0.05)
    ('layout:7', 'layout:7:60x60', 'layout:7:40x40:c0.05')
    """
    if (rows, cols) == LAYOUT_SIZE and clutter is None:
        return f"layout:{int(seed)}"
    base = f"layout:{int(seed)}:{int(rows)}x{int(cols)}"
    return base if clutter is None else f"{base}:c{float(clutter):g}"


def parse_layout_spec(spec: str) -> tuple[int, int, int, float | None]:
    """``(seed, rows, cols, clutter or None)`` of a ``layout:...`` spec.

    >>> parse_layout_spec("layout:3"), parse_layout_spec("layout:3:20x30:c0.1")
    ((3, 40, 40, None), (3, 20, 30, 0.1))
    """
    m = _LAYOUT.match(spec)
    if not m:
        raise InvalidParameterError(
            f"map {shorten(spec)}: expected layout:SEED, layout:SEED:RxC or layout:SEED:RxC:cLEVEL "
            "(SEED an integer >= 0)")
    rows, cols = (int(m.group(2)), int(m.group(3))) if m.group(2) else LAYOUT_SIZE
    clutter = None
    if m.group(4) is not None:
        try:
            clutter = float(m.group(4))
        except ValueError:
            raise InvalidParameterError(f"map {shorten(spec)}: the clutter level is not a number") from None
    _check_layout_size(spec, rows, cols)
    return int(m.group(1)), rows, cols, clutter


def _check_layout_size(spec: str, rows: int, cols: int) -> None:
    from homenav.limits import max_cells, over_limit

    if rows < 12 or cols < 12:
        raise InvalidParameterError(f"map {shorten(spec)}: a generated layout has at least 12 x 12 cells")
    if rows * cols > max_cells():
        raise over_limit(f"map {shorten(spec)}: layout size", f"{rows} x {cols} = {rows * cols} cells",
                         f"{max_cells()} cells", "HOMENAV_MAX_CELLS")


def _layouts(spec: str) -> list[MapEntry]:
    m = _LAYOUTS.match(spec)
    if not m:
        raise InvalidParameterError(f"map {shorten(spec)}: expected layouts:N, layouts:A-B or "
                                    "layouts:N:RxC (seeds)")
    a, b = int(m.group(1)), m.group(2)
    seeds = range(a) if b is None else range(a, int(b) + 1)
    rows, cols = (int(m.group(3)), int(m.group(4))) if m.group(3) else LAYOUT_SIZE
    _check_layout_size(spec, rows, cols)
    if len(seeds) == 0:
        raise InvalidParameterError(f"map '{spec}': an empty range of layout seeds")
    if len(seeds) > MAX_LAYOUTS:
        raise InvalidParameterError(f"map '{spec}': at most {MAX_LAYOUTS} layouts, got {len(seeds)}")
    return [layout_entry(s, rows, cols) for s in seeds]


def layout_entry(seed: int, rows: int = LAYOUT_SIZE[0], cols: int = LAYOUT_SIZE[1],
                 clutter: float | None = None) -> MapEntry:
    """The entry of one generated layout (group ``layouts``)."""
    spec = layout_spec(seed, rows, cols, clutter)
    return MapEntry(spec, spec.replace(":", "-", 1).replace(":", "_"), "layouts")


def _label(p: Path) -> str:
    return p.parent.name if p.stem in ("map",) else p.stem


def _data_dir(data_dir) -> Path:
    from homenav.maps.shared_data import shared_data_dir

    return Path(data_dir) if data_dir is not None else shared_data_dir()


def _ros(word: str, data_dir) -> list[MapEntry]:
    root = _data_dir(data_dir)
    files = {f.parent.name: f for f in sorted((root / "ros").glob("*/*.yaml"))}
    if not files:
        raise InvalidParameterError(f"no shared ROS maps under {root / 'ros'} (set HOMENAV_DATA)")
    if word == "ros":
        names = list(files)
    elif word == "ros-homes":
        names = list(ROS_HOMES)
    else:
        names = [word.split(":", 1)[1]]
    missing = [n for n in names if n not in files]
    if missing:
        raise InvalidParameterError(f"map {shorten(word)}: no shared ROS map {', '.join(missing)} under "
                                    f"{root / 'ros'}; there are {', '.join(files)}")
    return [MapEntry(str(files[n]), n, n) for n in names]


def _houseexpo(word: str, data_dir) -> list[MapEntry]:
    root = _data_dir(data_dir) / "houseexpo"
    jsons, pngs = sorted((root / "json").glob("*.json")), sorted((root / "png").glob("*.png"))
    if word == "houseexpo":
        files = jsons + pngs
    else:
        try:
            n = int(word.split(":", 1)[1])
        except ValueError:
            raise InvalidParameterError(
                f"map {shorten(word)}: use houseexpo:N (the first N renders)") from None
        if n < 1:
            raise InvalidParameterError(f"map {shorten(word)}: N must be at least 1")
        files = pngs[:n]
    if not files:
        raise InvalidParameterError(f"no shared HouseExpo maps under {root} (set HOMENAV_DATA)")
    return [MapEntry(str(f), f.stem[:8], "houseexpo") for f in files]


def expand_maps(specs: Iterable[str], data_dir=None) -> list[MapEntry]:
    """The maps the words ``specs`` name (module docstring), in order.

    Raises
    ------
    homenav.errors.InvalidParameterError
        An empty or unknown word, a file that does not exist, a malformed layout range, shared maps
        missing under ``HOMENAV_DATA``.

    Examples
    --------
    >>> [e.spec for e in expand_maps(["home", "layouts:2", "layout:9:20x20"])]
    ['home', 'layout:0', 'layout:1', 'layout:9:20x20']
    """
    from homenav.maps import BUILTIN_NAMES, expand_user

    out: list[MapEntry] = []
    for spec in specs:
        word = spec.strip()
        low = word.lower()
        if not word:
            raise InvalidParameterError("an empty map name")
        if low == "shared":
            out += _ros("ros", data_dir) + _houseexpo("houseexpo", data_dir)
        elif low in ("ros", "ros-homes"):
            out += _ros(low, data_dir)
        elif low.startswith("ros:"):
            out += _ros(word, data_dir)
        elif low == "houseexpo" or low.startswith("houseexpo:"):
            out += _houseexpo(low if low == "houseexpo" else word, data_dir)
        elif low == "paper":
            out.append(MapEntry("home", "paper", "paper"))
        elif low.startswith("layouts:"):
            out += _layouts(low)
        elif low.startswith("layout:"):
            out.append(layout_entry(*parse_layout_spec(low)))
        elif word in BUILTIN_NAMES:
            out.append(MapEntry(word, word, word))
        else:
            p = expand_user(word[5:] if word.startswith("file:") else word)  # "~nobody": kept literal
            if not _is_file(p):
                raise InvalidParameterError(
                    f"unknown map {shorten(word)}: no such file, and not one of {WORDS}")
            out.append(MapEntry(str(p.resolve()), _label(p), _label(p)))
    return out


def _is_file(p: Path) -> bool:
    try:
        return p.is_file()
    except (OSError, ValueError):  # a name the OS refuses (too long), a NUL byte
        return False


def entry_of(spec: str, unknown: str = "occupied") -> MapEntry:
    """The entry of one map a spec names (a pairs file's ``map`` column): a layout keeps its group,
    ``paper`` the paper scenario's home map; a word that names several maps is refused."""
    entries = expand_maps([spec])
    if len(entries) != 1:
        raise InvalidParameterError(f"map {shorten(spec)} names {len(entries)} maps; one is needed here")
    e = entries[0]
    return e if e.group in ("layouts", "paper") else MapEntry(e.spec, e.label, e.group, unknown)


@functools.lru_cache(maxsize=32)
def load_grid(spec: str, unknown: str = "occupied") -> GridMap:
    """The grid of a :class:`MapEntry` spec (cached per process); ``unknown`` as
    :func:`homenav.maps.load_map` takes it.

    >>> load_grid("layout:3").shape, load_grid("layout:3").name
    ((40, 40), 'layout-3')
    """
    if spec.startswith("layout:"):
        from homenav.tasks.layouts import generate_home

        seed, rows, cols, clutter = parse_layout_spec(spec)
        name = layout_entry(seed, rows, cols, clutter).label
        return generate_home(seed, rows, cols, LAYOUT_RESOLUTION_M, clutter=clutter, name=name)
    from homenav.maps import load_map

    return load_map(spec, unknown=unknown)
