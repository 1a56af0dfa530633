"""Scan-to-map localisation: bounded drift over a drive, kernel == reference, movers ignored."""

from __future__ import annotations

import math

import numpy as np
import pytest

import homenav
from homenav.errors import InvalidParameterError
from homenav.local.robot import RobotConfig, RobotState, wrap_angle
from homenav.maps import load_builtin
from homenav.maps.distance import static_clearance_m
from homenav.maps.grid import GridMap
from homenav.perception.lidar import Lidar, LidarConfig, Scan
from homenav.perception.localization import (
    Localizer,
    LocalizerConfig,
    distance_field,
    match_reference,
    match_scan,
)
from homenav.perception.odometry import MotionNoise, Odometry, WheelEncoders

HOME = load_builtin("home").grid


def _route(grid: GridMap) -> np.ndarray:
    """A loop through the home map's rooms (metres), planned on the map inflated by 0.25 m."""
    inflated = grid.inflated(0.25)
    stops = [(0.5, 0.5), (7.5, 7.1), (2.5, 5.5), (6.9, 1.5), (0.5, 0.5)]
    legs = [homenav.plan(inflated, tuple(inflated.world_to_cell(a)), tuple(inflated.world_to_cell(b)),
                         planner="jps").path for a, b in zip(stops[:-1], stops[1:], strict=True)]
    return grid.cell_to_world(np.concatenate(legs))


def _drive(seed: int, seconds: float = 120.0, correct: bool = True):
    """Follow the route (pure pursuit on the true pose) with typical actuation and encoder noise,
    an LDS-01 at 5 Hz, two people walking about and an unmapped box; return per control step the
    estimate's and the bare odometry's position and heading errors."""
    path = _route(HOME)
    world = HOME.with_occupied(HOME.occupied | np.pad(np.ones((2, 2), bool), ((28, 10), (22, 16))))
    rng = np.random.default_rng(seed)
    noise = MotionNoise("typical", rng, RobotConfig(v_max_mps=0.26, omega_max_radps=1.8))
    encoders = WheelEncoders("typical", rng)
    lidar = Lidar("lds-01", rng)
    state = RobotState(path[0, 0], path[0, 1], math.atan2(path[1, 1] - path[0, 1], path[1, 0] - path[0, 0]))
    odometry = Odometry((state.x_m, state.y_m, state.theta_rad))
    localizer = Localizer(HOME)
    errors, drift, idx, dt = [], [], 0, 0.1
    for k in range(1, int(round(seconds / dt)) + 1):
        while idx < len(path) - 1 and math.hypot(path[idx, 0] - state.x_m, path[idx, 1] - state.y_m) < 0.3:
            idx += 1
        if idx >= len(path) - 1:
            idx, path = 0, path[::-1].copy()
        bearing = wrap_angle(math.atan2(path[idx, 1] - state.y_m, path[idx, 0] - state.x_m) - state.theta_rad)
        v = 0.2 if abs(bearing) < 0.8 else 0.0
        w = max(-1.0, min(1.0, 2.0 * math.sin(bearing) / 0.3 * max(v, 0.1)))
        state, executed = noise.step(state, v, w, dt)
        odom = odometry.update(*encoders.measure(executed.v_mps, executed.omega_radps), dt)
        if correct and k % 2 == 0:
            t = k * dt
            people = [(3.0 + 1.5 * math.sin(0.3 * t), 2.0), (5.0, 5.5 + 1.0 * math.sin(0.4 * t))]
            truth = (state.x_m, state.y_m, state.theta_rad)
            localizer.update(odom, lidar.scan(world, truth, people, [0.25, 0.25], t_s=t))
        est = localizer.pose(odom)
        for out, p in ((errors, est), (drift, odom)):
            out.append((math.hypot(p[0] - state.x_m, p[1] - state.y_m),
                        abs(wrap_angle(p[2] - state.theta_rad))))
    return np.array(errors), np.array(drift)


@pytest.mark.parametrize("seed", [0, 1])
def test_the_pose_error_stays_bounded_over_a_two_minute_drive(seed):
    errors, drift = _drive(seed)
    # without correction the dead reckoning drifts: decimetres and degrees, growing with time
    assert drift[:, 0].max() > 0.10 and np.degrees(drift[:, 1]).max() > 3.0
    assert drift[-200:, 0].mean() > 3.0 * drift[:200, 0].mean()
    # with a scan-to-map correction every 0.2 s the error stays below 5 cm and 3 degrees
    assert errors[:, 0].max() < 0.05 and np.degrees(errors[:, 1]).max() < 3.0
    assert errors[:, 0].mean() < 0.01


def test_without_scans_the_localizer_is_the_odometry():
    errors, drift = _drive(0, seconds=30.0, correct=False)
    assert np.array_equal(errors, drift)


def _room() -> GridMap:
    occ = np.zeros((40, 50), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[12:16, 30:33] = True
    occ[25:27, 8:20] = True
    return GridMap(occ, 0.1)


@pytest.mark.parametrize("seed", range(4))
def test_the_kernel_equals_the_reference(seed):
    rng = np.random.default_rng(seed)
    grid = _room() if seed % 2 else HOME
    lidar = Lidar("lds-01", seed)
    free = np.argwhere(grid.distance_field_m() > 0.3)
    for _ in range(3):
        x, y = grid.cell_to_world(free[rng.integers(len(free))]) + rng.uniform(-0.05, 0.05, 2)
        th = rng.uniform(-math.pi, math.pi)
        scan = lidar.scan(grid, (x, y, th), [(x + 0.7, y)], [0.2])
        prior = (x + rng.normal(0, 0.02), y + rng.normal(0, 0.02), th + rng.normal(0, 0.01))
        a, b = match_scan(grid, scan, prior), match_reference(grid, scan, prior)
        assert a.matched == b.matched and a.n_points == b.n_points
        assert np.allclose(a.pose, b.pose, rtol=0, atol=1e-12)
        assert np.allclose(a.cov, b.cov, rtol=1e-9, atol=0)


@pytest.mark.parametrize("offset", [(0.03, -0.02, 1.0), (-0.02, 0.0, -1.5), (0.0, 0.04, 0.5),
                                    (0.05, 0.05, 0.0)])
def test_an_exact_scan_corrects_an_offset_prior(offset):
    grid = _room()
    truth = (2.0, 1.6, 0.7)
    scan = Lidar("ideal", 0).scan(grid, truth)
    prior = (truth[0] + offset[0], truth[1] + offset[1], truth[2] + math.radians(offset[2]))
    est = match_scan(grid, scan, prior)
    assert est.matched and est.n_points > 300
    assert math.hypot(est.x_m - truth[0], est.y_m - truth[1]) < 1e-3
    assert abs(wrap_angle(est.theta_rad - truth[2])) < math.radians(0.05)


def test_returns_far_from_the_map_get_no_weight():
    grid = _room()
    truth = (2.0, 1.6, 0.7)
    lidar = Lidar(LidarConfig.preset("lds-01"), 2)
    people = [(2.6, 1.6), (2.0, 2.3), (1.4, 1.2), (2.4, 0.9)]
    scan = lidar.scan(grid, truth, people, [0.2] * 4)
    pts = scan.points_xy_m(truth)
    on_people = np.min([np.hypot(pts[:, 0] - px, pts[:, 1] - py) for px, py in people], axis=0) < 0.25
    assert on_people.mean() > 0.3  # a third of the returns are people
    prior = (truth[0] + 0.02, truth[1] - 0.015, truth[2] + 0.01)
    est = match_scan(grid, scan, prior)
    assert est.matched and est.n_points <= int((~on_people).sum())
    assert math.hypot(est.x_m - truth[0], est.y_m - truth[1]) < 0.01
    assert abs(wrap_angle(est.theta_rad - truth[2])) < math.radians(0.5)
    # with the gate wide open the people pull the estimate off
    loose = match_scan(grid, scan, prior, LocalizerConfig(explained_m=1.0, inlier_m=1.0))
    assert math.hypot(loose.x_m - truth[0], loose.y_m - truth[1]) > 2 * math.hypot(est.x_m - truth[0],
                                                                                    est.y_m - truth[1])


def test_too_few_map_returns_leave_the_prior():
    empty = GridMap(np.zeros((100, 100), dtype=bool), 0.1)
    scan = Lidar(LidarConfig.preset("ideal", range_max_m=2.0), 0).scan(empty, (5.0, 5.0, 0.0))
    assert not scan.valid.any()
    cfg = LocalizerConfig(prior_sigma_xy_m=0.2, prior_sigma_theta_rad=0.3)
    est = match_scan(empty, scan, (5.01, 4.99, 0.1), cfg)
    assert not est.matched and est.n_points == 0 and est.pose == (5.01, 4.99, 0.1)
    assert (est.std_x_m, est.std_y_m, est.std_theta_rad) == pytest.approx((0.2, 0.2, 0.3))


def test_a_corridor_pins_the_pose_across_it_but_not_along_it():
    occ = np.zeros((12, 200), dtype=bool)
    occ[[0, -1], :] = True  # two walls along x, 1 m apart, 20 m long: no end in range
    grid = GridMap(occ, 0.1)
    truth = (10.0, 0.6, 0.0)
    scan = Lidar("lds-01", 0).scan(grid, truth)
    est = match_scan(grid, scan, (10.03, 0.62, 0.01))
    assert est.matched
    assert abs(est.y_m - 0.6) < 0.005 and abs(est.theta_rad) < math.radians(0.5)
    assert est.x_m == pytest.approx(10.03, abs=0.01)  # along the corridor the prior stays
    assert est.std_x_m > 10 * est.std_y_m and est.std_x_m == pytest.approx(0.1, rel=0.05)


def test_the_uncertainty_is_about_the_size_of_the_error():
    grid = _room()
    lidar = Lidar("lds-01", 11)
    rng = np.random.default_rng(11)
    free = np.argwhere(grid.distance_field_m() > 0.4)
    z = []
    for _ in range(60):
        x, y = grid.cell_to_world(free[rng.integers(len(free))])
        th = rng.uniform(-math.pi, math.pi)
        prior = (x + rng.normal(0, 0.01), y + rng.normal(0, 0.01), th)
        est = match_scan(grid, lidar.scan(grid, (x, y, th)), prior)
        z += [(est.x_m - x) / est.std_x_m, (est.y_m - y) / est.std_y_m,
              wrap_angle(est.theta_rad - th) / est.std_theta_rad]
    # the normalised errors' spread is about one: neither over- nor under-confident by a factor of 2
    assert 0.5 < np.std(z) < 2.0


def test_the_distance_field_is_signed_and_exact_at_its_nodes():
    grid = _room()
    f = distance_field(grid, 0.05)
    assert f.step_m == pytest.approx(0.05) and distance_field(grid, 0.05) is f  # cached per grid
    rng = np.random.default_rng(0)
    ny, nx = f.values.shape
    # the free cells as obstacles, on a grid reaching well beyond the map (its edge is no surface)
    free = GridMap(np.pad(~grid.occupied, 20, constant_values=False), 0.1, (-2.0, -2.0))
    for _ in range(300):
        j, i = int(rng.integers(ny)), int(rng.integers(nx))
        x, y = f.x0_m + i * f.step_m, f.y0_m + j * f.step_m
        v = f.values[j, i]
        if static_clearance_m(grid, (x, y)) > 0.0:  # in free space: the distance to the obstacles
            assert v == pytest.approx(static_clearance_m(grid, (x, y)), abs=1e-12)
        elif 0 <= x - grid.origin_xy_m[0] < 5.0 and 0 <= y - grid.origin_xy_m[1] < 4.0:
            # in a wall: minus the distance to the free cells (the complement's obstacles)
            assert v == pytest.approx(-static_clearance_m(free, (x, y)), abs=1e-12)
        else:
            assert v <= 0.0  # beyond the map edge
    # between the nodes the interpolation is exact across a flat face
    assert f.at([(0.5, 0.125), (0.5, 0.1), (0.5, 0.0875)]).tolist() == pytest.approx([0.025, 0.0, -0.0125])
    assert np.isnan(f.at([(-5.0, 0.0)])).all()


def test_the_localizer_keeps_the_map_to_odometry_correction():
    grid = _room()
    loc = Localizer(grid)
    assert loc.correction == (0.0, 0.0, 0.0) and loc.pose((1.0, 2.0, 0.5)) == (1.0, 2.0, 0.5)
    loc.reset((2.0, 1.0, math.pi / 2), (1.0, 0.0, 0.0))  # odometry (1, 0, 0) is map (2, 1, 90 deg)
    assert np.allclose(loc.pose((1.0, 0.0, 0.0)), (2.0, 1.0, math.pi / 2))
    assert np.allclose(loc.pose((2.0, 0.0, 0.0)), (2.0, 2.0, math.pi / 2))  # 1 m on in odometry's x
    truth = (2.0, 1.6, 0.7)
    scan = Lidar("ideal", 0).scan(grid, truth)
    odom = (0.3, 0.55, 0.7 - math.pi / 2)  # maps to (1.45, 1.3): off by metres, beyond the search
    loc.reset((truth[0] + 0.02, truth[1] - 0.01, truth[2] + 0.01), odom)
    est = loc.update(odom, scan)
    assert est.matched and loc.last is est and np.allclose(loc.pose(odom), truth, atol=1e-3)
    # a scan that does not match leaves the correction as it was
    before = loc.correction
    loc.update(odom, Scan(0.0, [0.0], [math.inf], 0.1, 3.5))
    assert loc.correction == before and not loc.last.matched


@pytest.mark.parametrize("make, match", [
    (lambda: LocalizerConfig(explained_m=0.0), "explained_m"),
    (lambda: LocalizerConfig(search_xy_m=-0.01), "search_xy_m"),
    (lambda: LocalizerConfig(search_step_theta_rad=0.5), "search_step_theta_rad"),
    (lambda: LocalizerConfig(inlier_m=math.nan), "inlier_m"),
    (lambda: LocalizerConfig(iterations=0), "iterations"),
    (lambda: LocalizerConfig(min_points=2), "min_points"),
    (lambda: LocalizerConfig(search_points=1.5), "search_points"),
    (lambda: LocalizerConfig(prior_sigma_xy_m=0.0), "prior_sigma_xy_m"),
    (lambda: match_scan(_room(), Scan(0.0, [0.0], [1.0], 0.1, 3.5), (1.0, math.nan, 0.0)), "prior_pose"),
    (lambda: match_scan(_room(), [1.0, 2.0], (1.0, 1.0, 0.0)), "Scan"),
    (lambda: match_scan(_room(), Scan(0.0, [0.0], [1.0], 0.1, 3.5), (1.0, 1.0, 0.0), config=3), "config"),
    (lambda: distance_field(np.zeros((3, 3))), "GridMap"),
    (lambda: Localizer("home"), "GridMap"),
    (lambda: Localizer(_room()).reset((0.0, 0.0, math.inf), (0.0, 0.0, 0.0)), "map_pose"),
])
def test_bad_input_names_the_field(make, match):
    with pytest.raises(InvalidParameterError, match=match):
        make()
