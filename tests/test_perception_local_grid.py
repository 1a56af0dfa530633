"""The rolling local obstacle grid: boxes stay, trails clear, kernel == reference, walls kept."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.maps import load_builtin
from homenav.maps.grid import GridMap
from homenav.perception.lidar import Lidar, LidarConfig, Scan
from homenav.perception.local_grid import LocalGrid, LocalGridConfig, update_window_reference

HOME = load_builtin("home").grid


def _room(res: float = 0.1) -> GridMap:
    n = int(round(6.0 / res))
    occ = np.zeros((n, n), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    return GridMap(occ, res)


def _with_box(grid: GridMap, x0: float, y0: float, size: float) -> tuple[GridMap, np.ndarray]:
    """``grid`` plus an unmapped square box with its lower-left corner at (x0, y0)."""
    centres = grid.cell_to_world(np.argwhere(np.ones(grid.shape, bool))).reshape(*grid.shape, 2)
    box = (centres[..., 0] > x0) & (centres[..., 0] < x0 + size) & (centres[..., 1] > y0) & \
        (centres[..., 1] < y0 + size)
    return grid.with_occupied(grid.occupied | box), box


def _circle(t: float) -> tuple[float, float, float]:
    """A robot driving a circle of radius 1 m around (3, 3), facing along it."""
    return 3.0 + math.cos(t), 3.0 + math.sin(t), t + math.pi / 2


def _grown(mask: np.ndarray) -> np.ndarray:
    """``mask`` grown by one cell (its 8-neighbours added)."""
    out = mask.copy()
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            out |= np.roll(np.roll(mask, dr, 0), dc, 1)
    return out


@pytest.mark.parametrize("res", [0.1, 0.05])
def test_a_box_that_stays_is_marked_and_nothing_else(res):
    static = _room(res)
    world, box = _with_box(static, 4.4, 2.8, 0.4)  # 0.4 m outside the robot's circle
    west_face = box & ~np.roll(box, 1, axis=1)  # the column of the box facing the circle
    near = _grown(world.occupied)
    ring = int((_grown(box) & ~box).sum())
    local = LocalGrid(static, LocalGridConfig(size_m=6.0))
    lidar = Lidar("lds-01", 3)
    seen = np.zeros(static.shape, bool)
    false_marks = 0
    for k in range(63):
        pose = _circle(0.1 * k)
        local.update(lidar.scan(world, pose), pose)
        occ = np.zeros(static.shape, bool)
        cells = local.observed_occupied()
        occ[cells[:, 0], cells[:, 1]] = True
        # a box cell once marked stays marked (nothing passes through a box); the face always in
        # view is marked from the second scan on
        if k >= 1:
            assert (occ[seen]).all() and (occ[west_face]).all()
        seen |= occ & box
        # no free cell away from an obstacle is believed occupied
        assert not (occ & ~near).any()
        false_marks += int((occ & ~world.occupied).sum())
    assert seen.sum() > west_face.sum()  # the faces seen at grazing angles from the circle too
    # a cell next to a face may be marked now and then (a reading is a range sigma long or short,
    # and sigma here is up to 4.4 cm): on average a small part of the ring of cells around the box
    assert false_marks / 63 < 0.25 * ring
    merged = local.merged(static)
    assert (merged.occupied >= static.occupied).all() and np.array_equal(merged.occupied & box, seen)


def _cross(local: LocalGrid, lidar: Lidar, static: GridMap, pose) -> None:
    """A mover crossing the room 1.5 m in front of the robot at 0.5 m/s; after each scan, marks
    only near where it is now (what it left behind has been cleared)."""
    for k in range(41):
        mx, my = 2.5, 1.0 + 0.1 * k
        local.update(lidar.scan(static, pose, [(mx, my)], [0.2], t_s=0.2 * k), pose)
        xy = static.cell_to_world(local.observed_occupied())
        if len(xy):
            far = np.hypot(xy[:, 0] - mx, xy[:, 1] - my) > 0.2 + 0.6
            assert not far.any(), (k, xy[far])


def test_a_movers_trail_clears():
    static = _room(0.1)
    pose = (1.0, 3.0, 0.0)
    local = LocalGrid(static)
    lidar = Lidar("lds-02", 1)  # the walls behind the mover's path are within its 8 m
    _cross(local, lidar, static, pose)
    for _ in range(4):  # once it has gone, nothing of its path stays marked
        local.update(lidar.scan(static, pose), pose)
    assert len(local.observed_occupied()) == 0


def test_beyond_the_sensors_range_only_beams_with_no_return_clear_the_trail():
    static = _room(0.1)
    pose = (1.0, 3.0, 0.0)
    lidar = Lidar("lds-01", 1)  # 3.5 m: behind the mover's far end there is nothing within range
    with pytest.raises(AssertionError):
        _cross(LocalGrid(static), lidar, static, pose)
    _cross(LocalGrid(static, LocalGridConfig(clear_no_return=True)), lidar, static, pose)


def test_excluded_returns_are_not_burnt_in_but_still_clear():
    static = _room(0.1)
    lidar = Lidar("lds-01", 2)
    pose = (1.0, 3.0, 0.0)
    marked = LocalGrid(static)
    excluded = LocalGrid(static)
    for k in range(20):
        mover = (2.5, 2.0 + 0.1 * k)
        s = lidar.scan(static, pose, [mover], [0.2])
        pts = s.points_xy_m(pose)
        on_mover = np.hypot(pts[:, 0] - mover[0], pts[:, 1] - mover[1]) < 0.3
        marked.update(s, pose)
        excluded.update(s, pose, exclude=on_mover)
        assert len(excluded.observed_occupied()) == 0
    assert len(marked.observed_occupied()) > 0
    # the per-beam form of the mask does the same
    per_beam = LocalGrid(static)
    s = lidar.scan(static, pose, [(2.5, 3.0)], [0.2])
    ex = pose[0] + s.ranges_m * np.cos(s.angles_rad)
    ey = pose[1] + s.ranges_m * np.sin(s.angles_rad)
    per_beam.update(s, pose, exclude=np.hypot(ex - 2.5, ey - 3.0) < 0.3)
    assert len(per_beam.observed_occupied()) == 0


@pytest.mark.parametrize("reference", [False, True])
def test_a_reading_just_short_of_a_face_ends_behind_it(reference):
    static = _room(0.1)
    cfg = LocalGridConfig(face_tolerance_m=0.03, face_tolerance_fraction=0.0, static_tolerance_m=0.0,
                          static_tolerance_fraction=0.0)
    pose = (1.05, 3.05, 0.0)

    def end_cell(r: float, angle: float = 0.0) -> list[list[int]]:
        local = LocalGrid(static, cfg, reference=reference)
        scan = Scan(0.0, [angle], [r], 0.0, 3.5)
        for _ in range(2):
            local.update(scan, pose)
        return local.observed_occupied().tolist()

    # a face at x = 2.0 m: 2 cm short of it the reading ends in the cell behind the face ...
    assert end_cell(0.93) == [static.world_to_cell((2.05, 3.05)).tolist()]
    # ... 4 cm short (beyond the tolerance) or in the middle of a cell, in its own cell
    assert end_cell(0.91) == [static.world_to_cell((1.95, 3.05)).tolist()]
    assert end_cell(0.90) == [static.world_to_cell((1.95, 3.05)).tolist()]
    # a reading just past a face stays in the cell behind it, even where its beam is about to leave
    # that cell through a corner (the face it hit is the nearer boundary)
    a = math.atan2(0.049, 0.95)  # towards (2.0, 3.099): just below the corner (2.0, 3.1)
    r = math.hypot(0.95, 0.049) + 0.0005
    assert end_cell(r, a) == [static.world_to_cell((2.05, 3.05)).tolist()]


def test_one_spurious_return_does_not_mark_a_cell():
    static = _room(0.1)
    # eight beams, 10 m: the beam ahead reaches the far wall and no other beam passes its cells
    lidar = Lidar(LidarConfig.preset("ideal", n_beams=8, range_max_m=10.0), 0)
    pose = (1.0, 3.05, 0.0)
    s = lidar.scan(static, pose)
    r = s.ranges_m.copy()
    r[0] = 1.0  # a spurious return 1 m ahead
    spurious = Scan(0.0, s.angles_rad, r, s.range_min_m, s.range_max_m)
    cell = static.world_to_cell((2.0 + 0.02, 3.05)).tolist()
    # in an unknown cell: one spurious return does not mark it, a second one in a row does
    fresh = LocalGrid(static)
    fresh.update(spurious, pose)
    assert len(fresh.observed_occupied()) == 0
    fresh.update(spurious, pose)
    assert fresh.observed_occupied().tolist() == [cell]
    # in a cell seen free for a while it takes four in a row
    local = LocalGrid(static)
    for _ in range(6):
        local.update(s, pose)
    for _ in range(3):
        local.update(spurious, pose)
        assert len(local.observed_occupied()) == 0
    local.update(spurious, pose)
    assert local.observed_occupied().tolist() == [cell]


def test_the_window_rolls_with_the_robot_on_the_maps_cells():
    static = _room(0.1)
    world, box = _with_box(static, 2.0, 2.9, 0.2)
    local = LocalGrid(static, LocalGridConfig(size_m=3.0))
    assert local.shape == (31, 31) and local.window_origin_cell is None
    lidar = Lidar("ideal", 0)
    pose = (1.0, 3.05, 0.0)
    for _ in range(2):
        local.update(lidar.scan(world, pose), pose)
    before = {tuple(c) for c in local.observed_occupied()}
    assert before and before <= {tuple(c) for c in np.argwhere(box)}
    row, col = static.world_to_cell(pose[:2])
    assert local.window_origin_cell == (row - 15, col - 15)
    # a step of 3 cells to the left (seeing nothing new): the marks stay on their map cells
    moved = (0.75, 3.05, math.pi)
    empty = Scan(1.0, [0.0], [math.inf], 0.0, 3.5)
    local.update(empty, moved)
    assert local.window_origin_cell == (row - 15, col - 18)
    assert {tuple(c) for c in local.observed_occupied()} == before
    # once they leave the window they are forgotten
    local.update(empty, (0.35, 3.05, 0.0))
    local.update(empty, (1.0, 3.05, 0.0))
    assert len(local.observed_occupied()) == 0


def _segment_crosses(x0, y0, x1, y1, xl, xh, yl, yh) -> bool:
    """Whether the segment passes through the open square (Liang-Barsky with positive overlap)."""
    t0, t1 = 0.0, 1.0
    for p, q in ((x0 - x1, x0 - xl), (x1 - x0, xh - x0), (y0 - y1, y0 - yl), (y1 - y0, yh - y0)):
        if p == 0:
            if q <= 0:
                return False
            continue
        t = q / p
        if p < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
    return t1 - t0 > 1e-9


@pytest.mark.parametrize("seed", range(5))
def test_each_beam_clears_exactly_the_cells_it_crosses_before_its_end(seed):
    rng = np.random.default_rng(seed)
    res, rows, n = 0.1, 40, 21
    for _ in range(30):
        x, y = rng.uniform(1.5, 2.5, 2)
        a = rng.uniform(-math.pi, math.pi)
        r = rng.uniform(0.05, 1.0)
        dx, dy = math.cos(a), math.sin(a)
        cx, cy = math.floor(x / res), math.floor(y / res)
        r0, c0 = rows - 1 - cy - n // 2, cx - n // 2
        L = np.zeros((n, n))
        update_window_reference(L, r0, c0, rows, res, 0.0, 0.0, x, y, [dx], [dy], [r], [r], [False], [0.0],
                                1.0, 1.0, -5.0, 5.0)
        cleared = {(int(i), int(j)) for i, j in np.argwhere(L < 0)}
        ex, ey = x + r * dx, y + r * dy
        end = (rows - 1 - math.floor(ey / res) - r0, math.floor(ex / res) - c0)
        expect = set()
        for i in range(n):
            for j in range(n):
                xl, yl = (c0 + j) * res, (rows - 1 - (r0 + i)) * res
                if (i, j) != end and _segment_crosses(x, y, ex, ey, xl, xl + res, yl, yl + res):
                    expect.add((i, j))
        assert cleared == expect


@st.composite
def _scans(draw):
    rows = draw(st.integers(8, 30))
    cols = draw(st.integers(8, 30))
    res = draw(st.sampled_from([0.05, 0.1, 0.2]))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    occ = rng.random((rows, cols)) < draw(st.floats(0.0, 0.3))
    grid = GridMap(occ, res, (draw(st.floats(-2, 2)), draw(st.floats(-2, 2))))
    cfg = LocalGridConfig(size_m=draw(st.floats(0.5, 4.0)), obstacle_range_m=draw(st.floats(0.1, 3.0)),
                          raytrace_range_m=draw(st.floats(0.1, 3.5)), clear_no_return=draw(st.booleans()),
                          face_tolerance_m=draw(st.floats(0.0, 0.1)),
                          face_tolerance_fraction=draw(st.floats(0.0, 0.05)),
                          static_tolerance_m=draw(st.floats(0.0, 0.2)))
    updates = []
    for _ in range(draw(st.integers(1, 4))):
        ox, oy = grid.origin_xy_m
        x = ox + rng.uniform(-0.2, cols * res + 0.2)
        y = oy + rng.uniform(-0.2, rows * res + 0.2)
        pose = (x, y, float(rng.uniform(-4, 4)))
        nb = int(rng.integers(1, 200))
        if draw(st.booleans()):  # a simulated scan: readings near the faces, as in use
            cfg_l = LidarConfig(n_beams=nb, range_min_m=0.0, range_sigma_m=float(rng.uniform(0, 0.03)),
                                dropout_prob=0.05, spurious_prob=0.02)
            scan = Lidar(cfg_l, seed).scan(grid, pose, rng.uniform(-1, 3, (2, 2)), [0.2, 0.3])
        else:
            ranges = rng.uniform(0.0, 3.5, nb)
            ranges[rng.random(nb) < 0.2] = np.inf
            scan = Scan(0.0, rng.uniform(-math.pi, math.pi, nb), ranges, 0.0, 3.5)
        updates.append((scan, pose, rng.random(nb) < 0.2))
    return grid, cfg, updates


@settings(max_examples=60, deadline=None)
@given(_scans())
def test_the_kernel_equals_the_reference_on_random_scans(case):
    grid, cfg, updates = case
    fast, ref = LocalGrid(grid, cfg), LocalGrid(grid, cfg, reference=True)
    for scan, pose, exclude in updates:
        fast.update(scan, pose, exclude)
        ref.update(scan, pose, exclude)
        assert fast.window_origin_cell == ref.window_origin_cell
        assert np.array_equal(fast.log_odds, ref.log_odds)


@settings(max_examples=40, deadline=None)
@given(_scans())
def test_merged_keeps_every_static_wall_and_adds_the_marks(case):
    grid, cfg, updates = case
    local = LocalGrid(grid, cfg)
    for scan, pose, exclude in updates:
        local.update(scan, pose, exclude)
    merged = local.merged(grid)
    cells = local.observed_occupied()
    expect = grid.occupied.copy()
    expect[cells[:, 0], cells[:, 1]] = True
    assert np.array_equal(merged.occupied, expect)
    assert (merged.occupied | ~grid.occupied).all()
    assert merged.resolution_m == grid.resolution_m and merged.origin_xy_m == grid.origin_xy_m


def test_on_the_home_map_a_moving_robot_keeps_the_merged_map_true():
    world, box = _with_box(HOME, 2.4, 5.0, 0.4)  # an unmapped box in the hall
    assert not (box & HOME.occupied).any() and box.sum() == 4
    local = LocalGrid(HOME)
    lidar = Lidar(LidarConfig.preset("lds-01"), 7)
    for k in range(40):
        pose = (1.4 + 0.02 * k, 4.6, -0.3 + 0.02 * k)
        local.update(lidar.scan(world, pose), pose)
    merged = local.merged(HOME)
    assert (merged.occupied[box]).sum() >= 2  # its faces toward the robot
    assert not (merged.occupied & ~world.occupied).any()


@pytest.mark.parametrize("make, match", [
    (lambda: LocalGridConfig(size_m=0.1), "size_m"),
    (lambda: LocalGridConfig(obstacle_range_m=0.0), "obstacle_range_m"),
    (lambda: LocalGridConfig(raytrace_range_m=math.nan), "raytrace_range_m"),
    (lambda: LocalGridConfig(face_tolerance_m=-0.01), "face_tolerance_m"),
    (lambda: LocalGridConfig(hit_log_odds=0.0), "hit_log_odds"),
    (lambda: LocalGridConfig(min_log_odds=0.0), "min_log_odds"),
    (lambda: LocalGridConfig(occupied_above=5.0), "occupied_above"),
    (lambda: LocalGridConfig(clear_no_return=1), "clear_no_return"),
    (lambda: LocalGrid(np.zeros((3, 3))), "GridMap"),
    (lambda: LocalGrid(_room()).update(Scan(0.0, [0.0], [1.0], 0.0, 3.0), (1.0, math.nan, 0.0)), "pose"),
    (lambda: LocalGrid(_room()).update(Scan(0.0, [0.0, 1.0], [1.0, 2.0], 0.0, 3.0), (1.0, 1.0, 0.0),
                                       exclude=[True, False, True]), "exclude"),
    (lambda: LocalGrid(_room()).merged(HOME), "same shape"),
])
def test_bad_input_names_the_field(make, match):
    with pytest.raises(InvalidParameterError, match=match):
        make()
