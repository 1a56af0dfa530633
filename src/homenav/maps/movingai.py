"""Moving AI benchmark formats: ``.map`` grids and ``.scen`` scenario files.

INTERIM minimal reader (the maps work item hardens it: every terrain code, CRLF, missing final
newline, malformed headers with file/line errors, size limits, writer, .scen reader).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from homenav.maps.grid import GridMap

PASSABLE = frozenset(".GS")


def read_map(path, resolution_m: float = 1.0, name: str | None = None) -> GridMap:
    path = Path(path)
    lines = path.read_text().splitlines()
    height = int(lines[1].split()[1])
    width = int(lines[2].split()[1])
    rows = lines[4 : 4 + height]
    occ = np.array([[ch not in PASSABLE for ch in row[:width]] for row in rows], dtype=bool)
    return GridMap(occ, resolution_m, (0.0, 0.0), name or path.stem)
