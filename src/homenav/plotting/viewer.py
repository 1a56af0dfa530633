"""The episode viewer: one self-contained HTML page that replays navigation episodes in a browser.

:func:`write_viewer` writes a page (no network, no server, nothing to install) that shows the map,
the inflated map the global path was planned on, the path and its jump (or turning) points, the
waypoints and the one being tracked, the robot's footprint and heading, the moving obstacles, and,
where they were recorded, the DWA's sampled rollouts with the chosen one, at every control step. A
time slider, play/pause and a speed choice move through the episode; plots of v, omega and the
weights (alpha, beta, gamma) follow it with a cursor; the pointer shows world coordinates and the
cell under it. Several runs (``homenav navigate --compare``) are layers that can be switched on
and off.

The page's input is plain data, decoupled from the episode loop: a :class:`ViewerRun` per run
(:func:`run_from_episode` builds one from a :class:`homenav.sim.EpisodeResult`), the map, and
optionally its inflated map. The data is embedded as JSON with zlib-compressed, base64-encoded
numeric arrays, which the page's own script (``data/viewer.js``, written for homenav, no
third-party code) inflates with the browser's ``DecompressionStream``.

Size. Per step the page stores ~16 float32 values per run (pose, command, weights, obstacles), so
a 60 s episode costs tens of kB; the map costs one bit per cell before compression. DWA rollouts
dominate when present: they are stored to 5 mm, delta-coded along each rollout (consecutive
points differ by a few centimetres, so a value fits a byte), and thinned (every k-th sample per step, the
chosen one always kept) when they would exceed ``max_sample_bytes``; the page says so. A map of
more than ``max_map_cells`` cells is shown downsampled by an integer factor (a block is occupied if
any of its cells is), with a note; robot, paths and obstacles keep full precision.

Cost: writing is linear in steps x obstacles + map cells + rollout points, dominated by zlib
(``benchmarks/bench_viewer.py``: 0.4 s CPU and 0.7 MB for a 60 s episode with every sample, 2 ms
and 55 kB without). The page draws one frame in O(visible runs x (path + obstacles + samples of
the step)); the map is one pre-rendered image scaled without smoothing.
"""

from __future__ import annotations

import base64
import json
import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, cast

import numpy as np

from homenav.errors import InvalidParameterError
from homenav.fileio import atomic_write_text
from homenav.maps.grid import GridMap
from homenav.plotting.names import point_label
from homenav.plotting.view import view_limits_of

#: Colours of runs 1, 2, ... (the figures' order, so a run looks the same in both).
RUN_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
#: Default largest map embedded cell for cell (1024 x 1024).
MAX_MAP_CELLS = 1 << 20
#: Default budget for the DWA rollouts of all runs together, in bytes of the page.
MAX_SAMPLE_BYTES = 1_200_000
FORMAT_VERSION = 1
#: Resolution of the stored DWA rollouts (half a pixel at 100 pixels per metre).
SAMPLE_UNIT_M = 0.005


@dataclass(frozen=True, eq=False)
class StepSamples:
    """The DWA's sampled trajectories of one control step.

    Attributes:
        rollouts_xy_m: ``(n_samples, n_points, 2)`` positions along each sample's rollout, metres
            (extra trailing columns such as a heading are ignored).
        chosen_index: the sample whose command was applied; -1 if none was (no admissible sample).
        admissible: optional ``(n_samples,)`` bools; inadmissible samples are drawn differently.
    """

    rollouts_xy_m: np.ndarray
    chosen_index: int = -1
    admissible: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class ViewerRun:
    """One run as the viewer shows it: plain arrays, ``n`` control steps.

    Attributes:
        label: the run's name in the page (e.g. ``"policy=fuzzy"``).
        outcome / reason: how the run ended and why, in words (shown; the reason is the message
            for a run with no steps).
        dt_s: the control period.
        robot_radius_m: the robot's footprint radius.
        start_xy_m / goal_xy_m: the query.
        trajectory_xy_m: ``(n + 1, 2)`` robot positions at ``t = 0, dt, ..., n dt``.
        theta_rad: ``(n + 1,)`` headings at the same instants.
        v_mps / omega_radps: ``(n,)`` the command chosen at each step.
        alpha / beta / gamma: ``(n,)`` the DWA weights used at each step.
        waypoint_index: ``(n,)`` index into ``waypoints_xy_m`` of the waypoint tracked.
        waypoints_xy_m: ``(m, 2)`` the strategy's waypoints.
        path_xy_m / jump_points_xy_m: the global path and its points (``point_kind`` names them).
        obstacle_xy_m: ``(n + 1, k, 2)`` moving-obstacle centres; ``obstacle_radii_m`` ``(k,)``.
        samples: optional, one :class:`StepSamples` per step (``n`` of them).
        perception: optional, what a LiDAR robot perceived (:func:`perception_layers`): its pose
            estimate, its scans, its tracks and its local map's marks.
        world_cells_xy_m: optional ``(c, 2)`` centres of the world's cells the map lacks (unmapped
            objects, closed doors).
    """

    label: str
    outcome: str
    reason: str
    dt_s: float
    robot_radius_m: float
    start_xy_m: tuple[float, float]
    goal_xy_m: tuple[float, float]
    trajectory_xy_m: np.ndarray
    theta_rad: np.ndarray
    v_mps: np.ndarray
    omega_radps: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    waypoint_index: np.ndarray
    waypoints_xy_m: np.ndarray
    path_xy_m: np.ndarray
    jump_points_xy_m: np.ndarray
    obstacle_xy_m: np.ndarray
    obstacle_radii_m: np.ndarray
    point_kind: str = "jump points"
    samples: tuple[StepSamples, ...] | None = None
    perception: dict | None = None
    world_cells_xy_m: np.ndarray | None = None

    @property
    def n_steps(self) -> int:
        """Control steps: one fewer than the poses."""
        return len(self.trajectory_xy_m) - 1


def run_from_episode(result, label: str | None = None, samples=None) -> ViewerRun:
    """The :class:`ViewerRun` of a :class:`homenav.sim.EpisodeResult`.

    Parameters
    ----------
    result : homenav.sim.EpisodeResult
        A finished episode (any outcome, zero steps included).
    label : str, optional
        The run's name in the page (default ``"strategy / policy"``).
    samples : sequence, optional
        The DWA's samples, one entry per step: a :class:`StepSamples`, or a pair
        ``(rollouts (n_samples, n_points, >=2), chosen_index)``, or a
        :class:`homenav.local.dwa.DWAEvaluation` kept with ``keep_trajectories=True`` together
        with its chosen index as such a pair. Default: the samples the episode recorded
        (``run_episode(..., record_samples=True)``), if any.

    Returns
    -------
    ViewerRun

    Raises
    ------
    InvalidParameterError
        If ``samples`` does not hold one entry per step or an entry has the wrong shape.

    Examples
    --------
    >>> import dataclasses
    >>> from homenav.sim import Scenario, run_episode
    >>> r = run_episode(dataclasses.replace(Scenario(), policy="fixed", time_limit_s=0.3))
    >>> run = run_from_episode(r)
    >>> run.n_steps, run.trajectory_xy_m.shape, run.label
    (3, (4, 2), 'look-ahead / fixed')
    """
    s = result.scenario
    log = result.log
    n = len(log)
    if samples is None and getattr(result, "samples", None) is not None:
        samples = [StepSamples(np.zeros((0, 1, 2)), -1, None) if rec is None else StepSamples(*rec)
                   for rec in result.samples]
    theta = np.append(np.asarray(log.theta_rad, dtype=float), float(result.final_state.theta_rad))
    # the waypoints as logged, in order of first use: a replan replaces the navigator's list, so
    # the logged indices alone may point past the first plan's waypoints
    if n:
        logged = np.stack([np.asarray(log.waypoint_x_m, float), np.asarray(log.waypoint_y_m, float)], axis=1)
        wp_xy, first, wp_index = np.unique(logged, axis=0, return_index=True, return_inverse=True)
        order = np.argsort(first)
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        wp_xy, wp_index = wp_xy[order], rank[np.asarray(wp_index).reshape(-1)].astype(np.int64)
    else:
        wp_xy = np.asarray(result.waypoints_xy_m, dtype=float).reshape(-1, 2)
        wp_index = np.zeros(0, dtype=np.int64)
    return ViewerRun(
        label=label if label is not None else f"{s.strategy} / {s.policy}",
        outcome=str(result.metrics.outcome),
        reason=str(result.metrics.reason),
        dt_s=float(s.robot.dt_s),
        robot_radius_m=float(s.robot.radius_m),
        start_xy_m=(float(s.start_xy_m[0]), float(s.start_xy_m[1])),
        goal_xy_m=(float(s.goal_xy_m[0]), float(s.goal_xy_m[1])),
        trajectory_xy_m=np.asarray(result.trajectory_xy_m, dtype=float).reshape(n + 1, 2),
        theta_rad=theta,
        v_mps=np.asarray(log.v_mps, dtype=float),
        omega_radps=np.asarray(log.omega_radps, dtype=float),
        alpha=np.asarray(log.alpha, dtype=float),
        beta=np.asarray(log.beta, dtype=float),
        gamma=np.asarray(log.gamma, dtype=float),
        waypoint_index=wp_index,
        waypoints_xy_m=wp_xy,
        path_xy_m=np.asarray(result.path_xy_m, dtype=float).reshape(-1, 2),
        jump_points_xy_m=np.asarray(result.jump_points_xy_m, dtype=float).reshape(-1, 2),
        obstacle_xy_m=np.asarray(result.obstacle_xy_m, dtype=float).reshape(n + 1, -1, 2),
        obstacle_radii_m=np.asarray(result.obstacle_radii_m, dtype=float).reshape(-1),
        point_kind=point_label(s.planner),
        samples=_normalise_samples(samples, n),
        perception=perception_layers(result),
        world_cells_xy_m=_world_cells(s),
    )


def _world_cells(scenario) -> np.ndarray | None:
    if not (getattr(scenario, "unmapped", ()) or getattr(scenario, "closed_doors", ())):
        return None
    grid = scenario.load_grid()
    extra = np.argwhere(scenario.world_grid().occupied & ~grid.occupied)
    return grid.cell_to_world(extra).reshape(-1, 2)


def perception_layers(result) -> dict | None:
    """The viewer's perception layers of an episode (None with ground-truth sensing): the pose
    estimate ``est_xy_m`` ``(n + 1, 2)``; per scan (at steps ``scan_steps``) its returns as world
    points seen from the estimate, the confirmed tracks ``(x, y, radius, 2-sigma ellipse a, b,
    angle)`` and the local map's marked cells (centres); the cell size ``cell_m``."""
    pl = getattr(result, "perception", None)
    if pl is None:
        return None
    grid = result.scenario.load_grid()
    pts, tracks, marks = [], [], []
    for i, k in enumerate(pl.scan_steps):
        r = pl.ranges_m[i].astype(np.float64)
        ok = np.isfinite(r)
        a = pl.angles_rad[ok] + pl.est_theta_rad[k]
        x, y = pl.est_xy_m[k]
        pts.append(np.stack([x + r[ok] * np.cos(a), y + r[ok] * np.sin(a)], axis=1))
        snap, cov = pl.tracks[i], pl.track_cov_m2[i]
        rows = []
        for j in range(len(snap)):
            w, v = np.linalg.eigh(cov[j]) if len(cov) > j else (np.zeros(2), np.eye(2))
            sd = 2.0 * np.sqrt(np.maximum(w, 0.0))
            rows.append([*snap.positions_xy_m[j], snap.radii_m[j], sd[1], sd[0],
                         math.atan2(v[1, 1], v[0, 1])])
        tracks.append(np.array(rows, dtype=float).reshape(-1, 6))
        m = np.asarray(pl.marks[i]).reshape(-1, 2)
        marks.append(grid.cell_to_world(m).reshape(-1, 2) if len(m) else np.zeros((0, 2)))
    return {"est_xy_m": np.asarray(pl.est_xy_m, dtype=float), "scan_steps": np.asarray(pl.scan_steps),
            "points": pts, "tracks": tracks, "marks": marks, "cell_m": float(grid.resolution_m)}


def _ragged(parts: list, cols: int, dtype: str) -> dict:
    """Rows of per-scan arrays as one array and its counts (for the page)."""
    counts = np.array([len(p) for p in parts], dtype=np.int64)
    rows = np.concatenate([np.asarray(p, dtype=float).reshape(-1, cols) for p in parts]) if parts else \
        np.zeros((0, cols))
    return {"counts": _array(counts, "i4"), "rows": _array(rows, dtype)}


def _normalise_samples(samples, n: int) -> tuple[StepSamples, ...] | None:
    if samples is None:
        return None
    samples = list(samples)
    if len(samples) != n:
        raise InvalidParameterError(f"viewer samples: expected one entry per step ({n}), got {len(samples)}")
    out = []
    for k, item in enumerate(samples):
        if isinstance(item, StepSamples):
            roll, chosen, adm = item.rollouts_xy_m, item.chosen_index, item.admissible
        else:
            try:
                roll, chosen = item
            except (TypeError, ValueError):
                raise InvalidParameterError(
                    f"viewer samples, step {k}: expected a StepSamples or (rollouts, chosen_index), "
                    f"got {type(item).__name__}") from None
            adm = None
            if hasattr(roll, "trajectories"):  # a DWAEvaluation
                adm = np.asarray(roll.admissible, dtype=bool)
                roll = roll.trajectories
                if roll is None:
                    raise InvalidParameterError(
                        f"viewer samples, step {k}: the DWA evaluation kept no trajectories "
                        "(DWAConfig(keep_trajectories=True))")
        roll = np.asarray(roll, dtype=float)
        if roll.ndim != 3 or roll.shape[2] < 2 or (roll.size and not np.isfinite(roll[..., :2]).all()):
            raise InvalidParameterError(
                f"viewer samples, step {k}: rollouts must be a finite (n_samples, n_points, 2) array, "
                f"got shape {roll.shape}")
        chosen = int(chosen)
        if not -1 <= chosen < len(roll):
            raise InvalidParameterError(
                f"viewer samples, step {k}: chosen index {chosen} outside 0..{len(roll) - 1} (or -1)")
        if adm is not None:
            adm = np.asarray(adm, dtype=bool).reshape(-1)
            if len(adm) != len(roll):
                raise InvalidParameterError(
                    f"viewer samples, step {k}: {len(adm)} admissible flags for {len(roll)} samples")
        out.append(StepSamples(roll[..., :2], chosen, adm))
    points = {s.rollouts_xy_m.shape[1] for s in out if len(s.rollouts_xy_m)}
    if len(points) > 1:
        raise InvalidParameterError(
            f"viewer samples: rollouts of one run must have one length, got {sorted(points)}")
    return tuple(out)


# --------------------------------------------------------------------------- encoding
def _array(a: np.ndarray, dtype: str) -> dict:
    """A numeric array as page data: little-endian ``dtype``, zlib-compressed, base64."""
    arr = np.ascontiguousarray(np.asarray(a).astype(np.dtype(dtype).newbyteorder("<")))
    return {"d": dtype, "s": list(arr.shape), "z": base64.b64encode(zlib.compress(arr.tobytes(), 6)).decode()}


def _f4(a) -> dict:
    return _array(np.asarray(a, dtype=float), "f4")


def downsample_factor(rows: int, cols: int, max_cells: int) -> int:
    """The smallest integer block size ``f`` with ``ceil(rows / f) * ceil(cols / f) <= max_cells``.

    Examples
    --------
    >>> downsample_factor(40, 40, 1 << 20), downsample_factor(4000, 3000, 1 << 20)
    (1, 4)
    """
    if max_cells < 1:
        raise InvalidParameterError(f"max_map_cells must be >= 1, got {max_cells}")
    f = max(1, math.isqrt(max(rows * cols // max_cells, 1)))
    while math.ceil(rows / f) * math.ceil(cols / f) > max_cells:
        f += 1
    return f


def _block_any(mask: np.ndarray, f: int) -> np.ndarray:
    """``mask`` in blocks of ``f x f`` cells, True where any cell is (walls never vanish)."""
    if f == 1:
        return mask
    r, c = mask.shape
    R, C = math.ceil(r / f), math.ceil(c / f)
    padded = np.zeros((R * f, C * f), dtype=bool)
    padded[:r, :c] = mask
    # a 2-D array (numpy's stubs type a reduction over an axis tuple as np.bool | NDArray)
    return cast(np.ndarray, padded.reshape(R, f, C, f).any(axis=(1, 3)))


def _map_data(grid: GridMap, inflated: GridMap | None, max_cells: int) -> tuple[dict, list[str]]:
    notes = []
    f = downsample_factor(grid.rows, grid.cols, max_cells)
    occ = _block_any(grid.occupied, f)
    infl = None
    if inflated is not None:
        if inflated.shape != grid.shape:
            raise InvalidParameterError(
                f"inflated map shape {inflated.shape} does not match the map {grid.shape}")
        infl = _block_any(inflated.occupied & ~grid.occupied, f) & ~occ
    if f > 1:
        notes.append(
            f"The map ({grid.rows} x {grid.cols} cells at {grid.resolution_m:g} m) is too large to embed "
            f"cell by cell (more than {max_cells:,} cells): it is shown in blocks of {f} x {f} cells "
            f"({occ.shape[0]} x {occ.shape[1]}), a block dark if any of its cells is occupied. "
            "Robot, paths and obstacles are drawn at full precision.")
    rows, cols = occ.shape
    top = grid.origin_xy_m[1] + grid.rows * grid.resolution_m
    data = {
        "name": grid.name,
        "rows": rows, "cols": cols, "factor": f,
        "full_rows": grid.rows, "full_cols": grid.cols,
        "resolution_m": grid.resolution_m,
        # world position of the image's top-left corner; block (i, j) spans f cells from there
        "left_m": grid.origin_xy_m[0], "top_m": top,
        "origin_xy_m": list(grid.origin_xy_m),
        "occupied": _array(np.packbits(occ, axis=None), "u1"),
        "inflated": _array(np.packbits(infl, axis=None), "u1") if infl is not None else None,
    }
    return data, notes


def _int_array(a: np.ndarray) -> dict:
    """An integer array in the narrowest of int8/int16/int32 that holds it."""
    m = int(np.abs(a).max(initial=0))
    if m >= 2**31:
        raise InvalidParameterError("viewer samples: rollout coordinates beyond +-2e7 m")
    return _array(a, "i1" if m < 2**7 else "i2" if m < 2**15 else "i4")


def _encode_samples(samples: tuple[StepSamples, ...], robot_xy_m: np.ndarray, budget: int
                    ) -> tuple[dict, int]:
    """The rollouts of one run, thinned by a stride until they fit ``budget`` bytes of base64.

    Each rollout is stored in units of :data:`SAMPLE_UNIT_M` relative to the robot's position at
    its step, as the differences between consecutive points (the robot's position first), one
    plane per coordinate and point: consecutive points of a rollout lie a few centimetres apart,
    so the values fit a byte and runs of equal values compress well (the 231 samples a step of a
    34 s episode take 0.36 MB).
    """
    stride = 1
    while True:
        counts, chosen, blocks, adm = [], [], [], []
        for k, smp in enumerate(samples):
            n = len(smp.rollouts_xy_m)
            keep = np.arange(0, n, stride)
            if smp.chosen_index >= 0 and smp.chosen_index % stride:
                keep = np.sort(np.append(keep, smp.chosen_index))
            counts.append(len(keep))
            chosen.append(int(np.searchsorted(keep, smp.chosen_index)) if smp.chosen_index >= 0 else -1)
            if len(keep):
                rel = np.round((smp.rollouts_xy_m[keep] - robot_xy_m[k]) / SAMPLE_UNIT_M).astype(np.int64)
                blocks.append(np.diff(rel, axis=1, prepend=0))
            adm.append(np.ones(len(keep), dtype=bool) if smp.admissible is None else smp.admissible[keep])
        pts = blocks[0].shape[1] if blocks else 0
        delta = np.concatenate(blocks) if blocks else np.zeros((0, pts, 2), dtype=np.int64)
        planes = np.ascontiguousarray(np.transpose(delta, (2, 1, 0)))  # (coordinate, point, sample)
        enc: dict[str, Any] = {
            "counts": _array(np.array(counts), "i4"), "chosen": _array(np.array(chosen), "i4"),
            "n_points": int(pts), "unit_m": SAMPLE_UNIT_M, "delta": _int_array(planes),
            "admissible": _array(np.concatenate(adm) if adm else np.zeros(0, bool), "u1"),
            "stride": stride, "total": int(sum(len(x.rollouts_xy_m) for x in samples))}
        size = len(enc["delta"]["z"])
        if size <= budget or stride >= 4096:
            return enc, stride
        stride = max(stride + 1, int(math.ceil(stride * size / budget)))


def _run_data(run: ViewerRun, color: str, sample_budget: int) -> tuple[dict, list[str]]:
    n = run.n_steps
    notes = []
    for name in ("v_mps", "omega_radps", "alpha", "beta", "gamma", "waypoint_index"):
        if len(getattr(run, name)) != n:
            raise InvalidParameterError(f"viewer run '{run.label}': {name} has {len(getattr(run, name))} "
                                        f"entries for {n} steps")
    if n < 0 or np.shape(run.trajectory_xy_m)[1:] != (2,):
        raise InvalidParameterError(f"viewer run '{run.label}': trajectory_xy_m must be (n + 1, 2) with at "
                                    f"least the start, got shape {np.shape(run.trajectory_xy_m)}")
    for name, want in (("theta_rad", (n + 1,)),):
        if np.shape(getattr(run, name)) != want:
            raise InvalidParameterError(f"viewer run '{run.label}': {name} has shape "
                                        f"{np.shape(getattr(run, name))}, expected {want}")
    obs = np.asarray(run.obstacle_xy_m, dtype=float)
    k = len(run.obstacle_radii_m)
    if obs.shape != (n + 1, k, 2):
        raise InvalidParameterError(f"viewer run '{run.label}': obstacle_xy_m has shape {obs.shape}, "
                                    f"expected {(n + 1, k, 2)}")
    wp = np.asarray(run.waypoint_index, dtype=np.int64)
    if n and (wp.min() < 0 or wp.max() >= len(run.waypoints_xy_m)):
        raise InvalidParameterError(f"viewer run '{run.label}': waypoint_index outside the "
                                    f"{len(run.waypoints_xy_m)} waypoints")
    if not math.isfinite(run.dt_s) or run.dt_s <= 0:
        raise InvalidParameterError(f"viewer run '{run.label}': dt_s must be > 0, got {run.dt_s!r}")
    data = {
        "label": run.label, "color": color, "outcome": run.outcome, "reason": run.reason,
        "dt_s": run.dt_s, "n_steps": n, "robot_radius_m": run.robot_radius_m,
        "start_xy_m": list(run.start_xy_m), "goal_xy_m": list(run.goal_xy_m), "point_kind": run.point_kind,
        "xy": _f4(run.trajectory_xy_m), "theta": _f4(run.theta_rad),
        "v": _f4(run.v_mps), "omega": _f4(run.omega_radps),
        "alpha": _f4(run.alpha), "beta": _f4(run.beta), "gamma": _f4(run.gamma),
        "waypoint_index": _array(wp, "i4"), "waypoints": _f4(run.waypoints_xy_m),
        "path": _f4(run.path_xy_m), "points": _f4(run.jump_points_xy_m),
        "obstacles": _f4(obs), "obstacle_radii_m": [float(r) for r in run.obstacle_radii_m],
        "samples": None, "perception": None,
        "world_cells": None if run.world_cells_xy_m is None else _f4(run.world_cells_xy_m),
    }
    P = run.perception
    if P is not None:
        if np.shape(P["est_xy_m"]) != (n + 1, 2):
            raise InvalidParameterError(f"viewer run '{run.label}': est_xy_m has shape "
                                        f"{np.shape(P['est_xy_m'])}, expected {(n + 1, 2)}")
        data["perception"] = {
            "est": _f4(P["est_xy_m"]), "scan_steps": _array(np.asarray(P["scan_steps"]), "i4"),
            "cell_m": P["cell_m"],
            # returns stored to a centimetre (two bytes a coordinate within 327 m of the origin)
            "points": _ragged([np.round(np.asarray(p) * 100.0) for p in P["points"]], 2, "i2")
            if _fits_cm(P["points"]) else _ragged(P["points"], 2, "f4"),
            "points_unit_m": 0.01 if _fits_cm(P["points"]) else 1.0,
            "tracks": _ragged(P["tracks"], 6, "f4"), "marks": _ragged(P["marks"], 2, "f4")}
    if run.samples is not None:
        if len(run.samples) != n:
            raise InvalidParameterError(
                f"viewer run '{run.label}': {len(run.samples)} sample sets for {n} steps")
        robot = np.asarray(run.trajectory_xy_m, dtype=float)
        enc, stride = _encode_samples(run.samples, robot, sample_budget)
        data["samples"] = enc
        if stride > 1:
            notes.append(f"{run.label}: the DWA's samples are thinned to every {stride}th of each step "
                         f"(the chosen one always kept) to keep the page small.")
    return data, notes


def _fits_cm(parts) -> bool:
    return all(not len(p) or float(np.abs(p).max()) < 327.0 for p in parts)


def _page(payload: dict) -> str:
    pkg = resources.files("homenav.plotting") / "data"
    template = (pkg / "viewer.html").read_text(encoding="utf-8")
    css = (pkg / "viewer.css").read_text(encoding="utf-8")
    js = (pkg / "viewer.js").read_text(encoding="utf-8")
    # "</" would end the <script> element early; JSON allows "<\/" for it
    blob = json.dumps(payload, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    title = payload["title"].replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return (template.replace("{{TITLE}}", title).replace("/*{{CSS}}*/", css)
            .replace("/*{{JS}}*/", js.replace("</script", "<\\/script")).replace("{{DATA}}", blob))


def write_viewer(path, runs: Sequence, grid: GridMap, inflated: GridMap | None = None, *,
                 title: str | None = None, max_map_cells: int = MAX_MAP_CELLS,
                 max_sample_bytes: int = MAX_SAMPLE_BYTES) -> Path:
    """Write the self-contained episode viewer page to ``path`` (atomically) and return the path.

    Parameters
    ----------
    path : str or os.PathLike
        The HTML file to write (e.g. ``out/viewer.html``); its folder is created.
    runs : sequence of ViewerRun or EpisodeResult
        One or more runs on ``grid``; an :class:`~homenav.sim.EpisodeResult` is converted with
        :func:`run_from_episode` (no samples). A run with no steps (no path, start refused) is
        shown with its reason.
    grid : homenav.maps.GridMap
        The map the runs drove on (the raw map).
    inflated : homenav.maps.GridMap, optional
        The inflated map the global path was planned on (its extra cells are a layer).
    title : str, optional
        The page title (default: the map's name and the runs' labels).
    max_map_cells : int
        A larger map is shown downsampled, with a note (default :data:`MAX_MAP_CELLS`).
    max_sample_bytes : int
        Budget for all runs' DWA rollouts together; beyond it they are thinned, with a note.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InvalidParameterError
        If ``runs`` is empty, a run's arrays disagree in length, or ``inflated`` does not match
        ``grid``.

    Examples
    --------
    >>> import dataclasses, tempfile, pathlib
    >>> from homenav.sim import Scenario, run_episode
    >>> sc = dataclasses.replace(Scenario(), policy="fixed", time_limit_s=1.0)
    >>> grid = sc.load_grid()
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "viewer.html"
    >>> p = write_viewer(out, [run_episode(sc)], grid, grid.inflated(0.15))
    >>> p.read_text().startswith("<!DOCTYPE html>"), p.stat().st_size < 200_000
    (True, True)
    """
    runs = list(runs)
    if not runs:
        raise InvalidParameterError("write_viewer needs at least one run")
    if not isinstance(grid, GridMap):
        raise InvalidParameterError(f"write_viewer needs a GridMap, got {type(grid).__name__}")
    runs = [r if isinstance(r, ViewerRun) else run_from_episode(r) for r in runs]
    map_data, notes = _map_data(grid, inflated, int(max_map_cells))
    with_samples = sum(r.samples is not None for r in runs)
    budget = int(max_sample_bytes) // max(with_samples, 1)
    run_data = []
    for i, r in enumerate(runs):
        d, more = _run_data(r, RUN_COLORS[i % len(RUN_COLORS)], budget)
        run_data.append(d)
        notes += more
    for r in runs:
        if r.n_steps == 0:
            notes.append(f"{r.label}: no steps to replay ({r.outcome}): {r.reason}")
    if title is None:
        title = f"{grid.name or 'map'}: " + ", ".join(r.label for r in runs)
    payload = {"version": FORMAT_VERSION, "title": title, "notes": notes, "map": map_data,
               "view_m": list(_view_limits(grid, runs)), "runs": run_data}
    path = Path(path)
    atomic_write_text(path, _page(payload))
    return path


def _view_limits(grid: GridMap, runs: Sequence[ViewerRun]):
    pts = []
    for r in runs:
        pts += [r.trajectory_xy_m, r.path_xy_m, np.array([r.start_xy_m, r.goal_xy_m], dtype=float),
                r.obstacle_xy_m.reshape(-1, 2)]
    return view_limits_of(grid, pts)
