"""Global paths out of homenav, in world metres: nav_msgs/Path-shaped JSON and CSV.

One layout for ``homenav plan --out`` and the ``plan.json`` / ``path.csv`` of ``homenav navigate``:

* ``plan.json`` -- the shape of a ROS nav_msgs/Path, flattened to 2-D::

      {"header": {"frame_id": "map"},
       "units": {"x": "m", "y": "m", "yaw": "rad"},
       "poses": [{"x": 0.5, "y": 0.5, "yaw": 0.785}, ...],
       "planner": "adaptive-jps", "length_m": 11.26, "cost_cells": 56.28,
       "jump_points": 9, "point_kind": "jump points",
       "jump_points_xy_m": [[0.5, 0.5], ...]}

  ``yaw`` of a pose is the heading toward the next pose (the last keeps the one before it);
  ``jump_points`` is a count everywhere in homenav's outputs (the plan table, ``plan --json``,
  ``metrics.json``): the number of ``PlanResult.jump_points``, which are the jump points of a JPS
  planner's search and the turning points of any other planner's path (``point_kind`` says which,
  :func:`homenav.plotting.names.point_label`); their positions are ``jump_points_xy_m``.
* ``path.csv`` -- a header ``x_m,y_m,yaw_rad`` and one row per pose.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from homenav.errors import InvalidParameterError, MapFormatError
from homenav.fileio import atomic_write_text

__all__ = ["PATH_SUFFIXES", "path_csv", "path_document", "path_poses", "read_path", "write_path"]

PATH_SUFFIXES = (".json", ".csv")


def path_poses(path_xy_m) -> np.ndarray:
    """``(n, 3)`` poses ``x, y, yaw``: each point with the heading toward the next.

    Examples
    --------
    >>> path_poses([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)]).round(4).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 1.5708], [1.0, 1.0, 1.5708]]
    """
    xy = np.asarray(path_xy_m, dtype=float).reshape(-1, 2)
    yaw = np.zeros(len(xy))
    if len(xy) >= 2:
        d = np.diff(xy, axis=0)
        yaw[:-1] = np.arctan2(d[:, 1], d[:, 0])
        yaw[-1] = yaw[-2]
    return np.column_stack([xy, yaw])


def path_document(
    path_xy_m,
    *,
    frame_id: str = "map",
    planner: str | None = None,
    length_m: float | None = None,
    cost_cells: float | None = None,
    jump_points_xy_m=None,
) -> dict[str, Any]:
    """The ``plan.json`` object of a path (module docstring).

    Parameters
    ----------
    path_xy_m : (n, 2) array-like
        The path in world metres, start first.
    frame_id : str
        The frame the positions are in.
    planner, length_m, cost_cells, jump_points_xy_m : optional
        The planner's name, the path length [m], its cost [cells] and its jump (or turning) points [m].

    Returns
    -------
    dict

    Examples
    --------
    >>> pts = [(0.5, 0.5), (0.7, 0.5)]
    >>> doc = path_document(pts, planner="jps", jump_points_xy_m=pts)
    >>> doc["header"], doc["poses"][0], doc["jump_points"], doc["point_kind"]
    ({'frame_id': 'map'}, {'x': 0.5, 'y': 0.5, 'yaw': 0.0}, 2, 'jump points')
    """
    poses = path_poses(path_xy_m)
    doc: dict[str, Any] = {
        "header": {"frame_id": str(frame_id)},
        "units": {"x": "m", "y": "m", "yaw": "rad"},
        "poses": [{"x": float(x), "y": float(y), "yaw": float(t)} for x, y, t in poses],
    }
    if planner is not None:
        doc["planner"] = str(planner)
    if length_m is not None:
        doc["length_m"] = float(length_m) if math.isfinite(length_m) else None
    if cost_cells is not None:
        doc["cost_cells"] = float(cost_cells) if math.isfinite(cost_cells) else None
    if jump_points_xy_m is not None:
        from homenav.plotting.names import point_label

        jp = np.asarray(jump_points_xy_m, dtype=float).reshape(-1, 2)
        doc["jump_points"] = len(jp)
        if planner is not None:
            doc["point_kind"] = point_label(planner)
        doc["jump_points_xy_m"] = jp.tolist()
    return doc


def path_csv(path_xy_m) -> str:
    """The ``path.csv`` text of a path: ``x_m,y_m,yaw_rad`` rows (full float precision).

    Examples
    --------
    >>> print(path_csv([(0.0, 0.0), (0.0, 1.0)]), end="")
    x_m,y_m,yaw_rad
    0.0,0.0,1.5707963267948966
    0.0,1.0,1.5707963267948966
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["x_m", "y_m", "yaw_rad"])
    for x, y, t in path_poses(path_xy_m):
        w.writerow([repr(float(x)), repr(float(y)), repr(float(t))])
    return buf.getvalue()


def write_path(path: str | os.PathLike, path_xy_m, **meta: Any) -> Path:
    """Write a path as ``.json`` (:func:`path_document`, ``meta`` its keywords) or ``.csv``, atomically.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    homenav.errors.InvalidParameterError
        Another suffix.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> p = write_path(folder / "plan.json", [(0.5, 0.5), (1.5, 0.5)], planner="jps")
    >>> read_path(p).tolist()
    [[0.5, 0.5, 0.0], [1.5, 0.5, 0.0]]
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in PATH_SUFFIXES:
        raise InvalidParameterError(
            f"path file {p}: unknown suffix {p.suffix or '(none)'!r}; use .json or .csv"
        )
    if p.parent.exists() and not p.parent.is_dir():
        raise InvalidParameterError(f"path file {p}: {p.parent} is not a folder")
    text = (
        json.dumps(path_document(path_xy_m, **meta), indent=1) + "\n"
        if suffix == ".json"
        else path_csv(path_xy_m)
    )
    atomic_write_text(p, text)
    return p


def read_path(path: str | os.PathLike) -> np.ndarray:
    """The ``(n, 3)`` poses ``x, y, yaw`` of a ``plan.json`` or ``path.csv`` file.

    Raises
    ------
    homenav.errors.MapFormatError
        A missing or malformed file (the message names the file and the line or key).
    """
    from homenav.fileio import read_input
    from homenav.limits import max_text_bytes

    p = Path(path)
    try:  # a regular file of at most HOMENAV_MAX_TEXT_BYTES, as every file homenav reads
        text = read_input(p, max_text_bytes(), "HOMENAV_MAX_TEXT_BYTES").decode("utf-8")
    except UnicodeDecodeError as e:
        raise MapFormatError(p, f"not a text file ({e.reason} at byte {e.start})") from None
    if p.suffix.lower() == ".json":
        try:
            doc = json.loads(text)
            poses = doc["poses"]
            return np.array([[float(q["x"]), float(q["y"]), float(q["yaw"])] for q in poses]).reshape(-1, 3)
        except (ValueError, KeyError, TypeError) as exc:
            raise MapFormatError(p, f"not a homenav plan.json: {exc}", key="poses") from None
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or rows[0] != ["x_m", "y_m", "yaw_rad"]:
        raise MapFormatError(p, "expected the header x_m,y_m,yaw_rad", line=1)
    out = []
    for i, r in enumerate(rows[1:], start=2):
        try:
            out.append([float(v) for v in r])
        except ValueError:
            raise MapFormatError(p, f"not three numbers: {r!r}", line=i) from None
        if len(r) != 3:
            raise MapFormatError(p, f"not three numbers: {r!r}", line=i)
    return np.array(out, dtype=float).reshape(-1, 3)
