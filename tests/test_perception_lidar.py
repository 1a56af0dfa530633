"""The LiDAR model: noise statistics over seeded scans, occlusion, presets, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homenav.errors import InvalidParameterError
from homenav.maps.distance import static_clearance_many
from homenav.maps.grid import GridMap
from homenav.maps.raycast import beam_angles, range_scan
from homenav.perception.lidar import LIDAR_PRESETS, Lidar, LidarConfig, Scan, exact_ranges_reference


def _room(rows: int = 40, cols: int = 50, res: float = 0.1) -> GridMap:
    """A closed room with a pillar: every beam from inside hits something within 6.5 m."""
    occ = np.zeros((rows, cols), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[12:16, 30:33] = True
    return GridMap(occ, res)


POSE = (1.6, 2.1, 0.4)


def _errors(config: LidarConfig, n_scans: int, seed: int = 0):
    grid = _room()
    lidar = Lidar(config, seed)
    exact = lidar.exact_ranges_m(grid, POSE)
    reads = np.array([lidar.scan(grid, POSE).ranges_m for _ in range(n_scans)])
    return exact, reads


def test_gaussian_noise_has_the_modelled_mean_and_sigma_in_both_regimes():
    # sigma = max(absolute, fraction * r): beams shorter than 0.03 / 0.015 = 2 m are in the
    # absolute regime, longer ones in the proportional one; check each against its own sigma
    cfg = LidarConfig(n_beams=180, range_min_m=0.0, range_max_m=10.0, range_sigma_m=0.03,
                      range_sigma_fraction=0.015)
    exact, reads = _errors(cfg, 400)
    sigma = np.maximum(0.03, 0.015 * exact)
    z = (reads - exact) / sigma  # every beam hits (closed room, range 10 m)
    assert np.isfinite(z).all()
    for regime in (exact < 1.9, exact > 2.1):
        zr = z[:, regime].ravel()
        n = zr.size
        assert n > 5000
        assert abs(zr.mean()) < 4.0 / math.sqrt(n)
        assert abs(zr.var() - 1.0) < 4.0 * math.sqrt(2.0 / n)
    # the errors of different beams and scans are independent: neighbours uncorrelated
    corr = np.corrcoef(z[:, :-1].ravel(), z[:, 1:].ravel())[0, 1]
    assert abs(corr) < 4.0 / math.sqrt(z[:, :-1].size)


def test_dropout_and_spurious_rates_and_the_spurious_distribution():
    p_drop, p_spur = 0.1, 0.05
    cfg = LidarConfig(n_beams=200, range_min_m=0.1, range_max_m=10.0, dropout_prob=p_drop,
                      spurious_prob=p_spur)
    exact, reads = _errors(cfg, 300)
    n = reads.size
    dropped = np.isinf(reads)
    # noise-free otherwise: a finite reading is exact or a spurious short one
    full = np.broadcast_to(exact, reads.shape)
    short = np.isfinite(reads) & (reads < full - 1e-12)
    kept = np.isfinite(reads) & ~short
    assert np.array_equal(reads[kept], full[kept])
    for rate, p in ((dropped.mean(), p_drop), (short.mean(), p_spur)):
        assert abs(rate - p) < 4.0 * math.sqrt(p * (1 - p) / n)
    # spurious readings are uniform on [range_min, true range]
    u = ((reads - 0.1) / (exact - 0.1))[short]
    assert u.min() >= 0.0 and u.max() <= 1.0
    assert abs(u.mean() - 0.5) < 4.0 * math.sqrt(1.0 / 12.0 / u.size)
    assert abs(u.var() - 1.0 / 12.0) < 4.0 * math.sqrt(1.0 / 180.0 / u.size)  # var((U - 1/2)^2) = 1/180


def test_quantisation_rounds_to_the_step():
    cfg = LidarConfig(n_beams=90, range_min_m=0.0, range_max_m=10.0, quantisation_m=0.01, range_sigma_m=0.003)
    exact, reads = _errors(cfg, 50)
    steps = reads / 0.01
    assert np.allclose(steps, np.round(steps), atol=1e-9)
    # noise-free: exactly the exact range rounded
    lidar = Lidar(LidarConfig(n_beams=90, range_min_m=0.0, range_max_m=10.0, quantisation_m=0.05), 1)
    grid = _room()
    got = lidar.scan(grid, POSE).ranges_m
    assert np.allclose(got, np.round(lidar.exact_ranges_m(grid, POSE) / 0.05) * 0.05, rtol=0, atol=1e-12)


def test_readings_outside_the_limits_are_no_return():
    grid = _room()
    lidar = Lidar(LidarConfig(n_beams=360, range_min_m=0.8, range_max_m=2.0), 0)
    pose = (0.6, 2.1, 0.4)
    exact = lidar.exact_ranges_m(grid, pose)
    s = lidar.scan(grid, pose)
    assert (exact < 0.8).any() and (exact >= 2.0).any() and ((exact > 0.8) & (exact < 2.0)).any()
    assert np.isinf(s.ranges_m[(exact < 0.8) | (exact >= 2.0)]).all()
    inside = (exact >= 0.8) & (exact < 2.0)
    assert np.array_equal(s.ranges_m[inside], exact[inside])
    assert not np.isnan(s.ranges_m).any()


def test_returns_lie_on_the_obstacles_seen_from_the_true_pose():
    grid = _room()
    s = Lidar(LidarConfig.preset("ideal", range_max_m=10.0), 0).scan(grid, POSE, [(2.5, 2.5)], [0.25])
    pts = s.points_xy_m(POSE)
    assert len(pts) == s.valid.sum() == 360
    on_static = static_clearance_many(grid, pts) <= 1e-9
    on_mover = np.abs(np.hypot(pts[:, 0] - 2.5, pts[:, 1] - 2.5) - 0.25) <= 1e-9
    assert (on_static | on_mover).all() and on_mover.sum() > 10
    # from another pose the points move rigidly with it
    moved = s.points_xy_m((POSE[0] + 1.0, POSE[1], POSE[2]))
    assert np.allclose(moved - pts, [1.0, 0.0])


def _box(grid: GridMap) -> GridMap:
    """``grid`` with a 4 x 4 box at x in [4.0, 4.4] m, y in [1.8, 2.2] m (not on the map)."""
    return grid.with_occupied(grid.occupied | np.pad(np.ones((4, 4), bool), ((18, 18), (40, 16))))


def test_what_is_behind_a_wall_is_not_seen():
    occ = np.zeros((40, 60), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    open_room = GridMap(occ.copy(), 0.1)
    occ[5:35, 30] = True  # a wall at x in [3.0, 3.1] m, y in [0.5, 3.5] m
    walled = GridMap(occ, 0.1)
    pose = (1.5, 2.0, 0.0)
    lidar = Lidar("ideal", 0)
    # in the open the box is seen ...
    assert not np.array_equal(lidar.scan(open_room, pose).ranges_m,
                              lidar.scan(_box(open_room), pose).ranges_m)
    # ... behind the wall it changes no beam, nor does a mover there
    base = lidar.scan(walled, pose).ranges_m
    assert np.array_equal(base, lidar.scan(_box(walled), pose).ranges_m)
    assert np.array_equal(base, lidar.scan(walled, pose, [(4.5, 2.0)], [0.3]).ranges_m)


def test_a_mover_hides_what_is_behind_it():
    open_room = GridMap(np.pad(np.zeros((38, 58), bool), 1, constant_values=True), 0.1)
    box = _box(open_room)
    pose = (1.5, 2.0, 0.0)
    lidar = Lidar("ideal", 0)
    a = np.arctan2(np.sin(lidar.angles_rad), np.cos(lidar.angles_rad))
    mover = ([(2.6, 2.0)], [0.3])
    shadow = np.abs(a) < math.asin(0.3 / 1.1) - 1e-3
    on_box = np.abs(a) < math.atan2(0.2, 2.5)  # the beams that reach the box's face without the mover
    seen = lidar.scan(box, pose).ranges_m
    assert on_box.sum() >= 5 and np.allclose(seen[on_box] * np.cos(a[on_box]), 2.5)
    hidden = lidar.scan(box, pose, *mover).ranges_m
    assert (hidden[shadow] < 1.1).all()
    assert np.array_equal(hidden, lidar.scan(open_room, pose, *mover).ranges_m)


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_ray_cast_equals_the_plain_python_reference(seed):
    rng = np.random.default_rng(seed)
    grid = GridMap(rng.random((25, 35)) < 0.15, 0.1, (-1.0, 0.5))
    angles = beam_angles(120)
    for _ in range(10):
        pose = (rng.uniform(-1.2, 2.7), rng.uniform(0.3, 3.2), rng.uniform(-4, 4))
        movers = rng.uniform(-1, 2.5, (3, 2)) + [0, 1.0]
        radii = rng.uniform(0.05, 0.3, 3)
        exact = range_scan(grid, pose, angles, 2.0, movers, radii)
        assert np.array_equal(exact, exact_ranges_reference(grid, pose, angles, 2.0, movers, radii))


def test_a_reference_lidar_draws_the_same_scans():
    grid = _room()
    fast, slow = Lidar("lds-01", 8), Lidar("lds-01", 8, reference=True)
    for pose in (POSE, (3.5, 1.0, -2.0)):
        movers = ([(2.5, 2.5)], [0.25])
        a, b = fast.scan(grid, pose, *movers), slow.scan(grid, pose, *movers)
        assert np.array_equal(a.ranges_m, b.ranges_m)


def test_same_seed_same_scans():
    grid = _room()
    a, b, c = Lidar("lds-01", 5), Lidar("lds-01", 5), Lidar("lds-01", 6)
    for t in range(3):
        sa, sb, sc = (lidar.scan(grid, POSE, t_s=0.2 * t) for lidar in (a, b, c))
        assert np.array_equal(sa.ranges_m, sb.ranges_m) and sa.time_s == sb.time_s == 0.2 * t
        assert not np.array_equal(sa.ranges_m, sc.ranges_m)
    g = np.random.default_rng(9)
    assert Lidar("lds-02", g).rng is g


def test_presets_load_with_their_datasheet_figures():
    assert set(LIDAR_PRESETS) == {"ideal", "lds-01", "lds-02", "rplidar-a1m8"}
    for name in LIDAR_PRESETS:
        cfg = LidarConfig.preset(name)
        assert cfg.name == name and cfg.fov_deg == 360.0 and cfg.n_beams == 360
    lds01 = LidarConfig.preset("lds-01")
    assert (lds01.range_min_m, lds01.range_max_m, lds01.rate_hz) == (0.12, 3.5, 5.0)
    # +-10 mm below 0.5 m and +-3.5 % beyond, read as 2 sigma
    assert lds01.sigma_m(0.2) == pytest.approx(0.005) and lds01.sigma_m(2.0) == pytest.approx(0.035)
    lds02 = LidarConfig.preset("lds-02")
    assert (lds02.range_min_m, lds02.range_max_m) == (0.16, 8.0) and lds02.sigma_m(4.0) == pytest.approx(0.06)
    a1 = LidarConfig.preset("rplidar-a1m8")
    assert (a1.range_min_m, a1.range_max_m, a1.rate_hz, a1.quantisation_m) == (0.15, 12.0, 5.5, 0.00025)
    ideal = LidarConfig.preset("ideal")
    assert ideal.sigma_m(3.0) == 0.0 and ideal.dropout_prob == ideal.spurious_prob == 0.0
    assert LidarConfig.preset("lds-01", n_beams=720).n_beams == 720
    # a narrower fan is centred on the heading, the offset turns it
    c = LidarConfig(fov_deg=90.0, n_beams=3, angle_offset_deg=10.0)
    assert np.degrees(c.beam_angles_rad()).tolist() == pytest.approx([-35.0, 10.0, 55.0])


@pytest.mark.parametrize("make, match", [
    (lambda: LidarConfig(range_sigma_m=-0.01), "range_sigma_m"),
    (lambda: LidarConfig(range_sigma_fraction=-0.1), "range_sigma_fraction"),
    (lambda: LidarConfig(fov_deg=400.0), "fov_deg"),
    (lambda: LidarConfig(fov_deg=0.0), "fov_deg"),
    (lambda: LidarConfig(n_beams=0), "n_beams"),
    (lambda: LidarConfig(n_beams=5000), "n_beams"),
    (lambda: LidarConfig(n_beams=2.5), "n_beams"),
    (lambda: LidarConfig(n_beams=True), "n_beams"),
    (lambda: LidarConfig(dropout_prob=1.5), "dropout_prob"),
    (lambda: LidarConfig(dropout_prob=0.6, spurious_prob=0.6), "dropout_prob \\+ spurious_prob"),
    (lambda: LidarConfig(range_min_m=2.0, range_max_m=1.5), "range_min_m must be in"),
    (lambda: LidarConfig(range_min_m=0.5, range_max_m=0.4), "range_max_m"),
    (lambda: LidarConfig(rate_hz=math.nan), "rate_hz"),
    (lambda: LidarConfig(quantisation_m=-0.001), "quantisation_m"),
    (lambda: LidarConfig(angle_offset_deg=270.0), "angle_offset_deg"),
    (lambda: LidarConfig.preset("lds-9"), "valid lidar preset names: ideal, lds-01, lds-02, rplidar-a1m8"),
    (lambda: LidarConfig.preset("lds-01", beams=3), "no field 'beams'"),
    (lambda: Lidar("lds-01", rng=-1), "rng"),
    (lambda: Lidar(3, rng=0), "config"),
    (lambda: Lidar("ideal", 0).scan(_room(), (1.0, math.nan, 0.0)), "true_pose"),
    (lambda: Lidar("ideal", 0).scan(_room(), (1.0, 1.0)), "true_pose"),
    (lambda: Lidar("ideal", 0).scan(_room(), (1.0, 1.0, 0.0), t_s=math.inf), "t_s"),
    (lambda: Lidar("ideal", 0).scan(_room(), (1.0, 1.0, 0.0), [(2.0, 2.0)], [0.1, 0.2]), "radii"),
    (lambda: Scan(0.0, [0.0, 1.0], [1.0, math.nan], 0.1, 3.0), "never NaN"),
    (lambda: Scan(0.0, [0.0, 1.0], [1.0], 0.1, 3.0), "as many ranges"),
    (lambda: Scan(0.0, [0.0], [5.0], 0.1, 3.0), "must lie in"),
    (lambda: Scan(0.0, [0.0], [1.0], 0.1, 3.0).points_xy_m((0.0, 0.0, math.inf)), "pose"),
])
def test_bad_input_names_the_field(make, match):
    with pytest.raises(InvalidParameterError, match=match):
        make()


def test_scan_arrays_are_read_only_copies():
    r = np.array([1.0, np.inf])
    s = Scan(0.0, [0.0, 1.0], r, 0.1, 3.0)
    r[0] = 2.0
    assert s.ranges_m[0] == 1.0
    with pytest.raises(ValueError):
        s.ranges_m[0] = 0.5
