"""Waypoint strategies and the exact segment/grid geometry they use. Runtime: a few seconds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.coordination import STRATEGY_NAMES, WaypointContext, look_ahead_distance, make_strategy
from homenav.coordination.fixed_interval import resample_polyline
from homenav.errors import InvalidParameterError
from homenav.maps import GridMap, load_builtin
from homenav.maps.distance import (
    point_polyline_distance,
    segment_clearance_kernel,
    segment_clearance_m,
    segment_clearance_reference,
)

HOME = load_builtin("home").grid
coord = st.floats(0.0, 8.0, allow_nan=False)


@settings(max_examples=150, deadline=None)
@given(coord, coord, coord, coord, st.floats(0.0, 1.0))
def test_segment_distance_kernel_matches_reference(x0, y0, x1, y1, cap):
    g = HOME
    k = segment_clearance_kernel(g.occupied, g.resolution_m, *g.origin_xy_m, x0, y0, x1, y1, cap)
    ref = segment_clearance_reference(g, (x0, y0), (x1, y1), cap)
    assert k == pytest.approx(ref, abs=1e-12)


def test_segment_distance_known_values():
    occ = np.zeros((9, 9), dtype=bool)
    occ[4, 4] = True  # square x in [4, 5], y in [4, 5] at 1 m cells; the map edge is 0 / 9 m
    g = GridMap(occ, 1.0)
    assert segment_clearance_m(g, (2.5, 4.5), cap_m=5) == pytest.approx(1.5)
    assert segment_clearance_m(g, (2.5, 2.5), cap_m=5) == pytest.approx(math.hypot(1.5, 1.5))
    assert segment_clearance_m(g, (2.5, 4.5), (6.5, 4.5), cap_m=5) == 0.0  # passes through
    assert segment_clearance_m(g, (2.5, 5.5), (6.5, 5.5), cap_m=5) == pytest.approx(0.5)
    # a diagonal through the square's corner touches it
    assert segment_clearance_m(g, (3.0, 6.0), (6.0, 3.0), cap_m=5) == pytest.approx(0.0, abs=1e-12)
    assert segment_clearance_m(g, (2.5, 2.5), cap_m=1.0) == 1.0  # capped


def test_segment_distance_counts_the_map_edge_as_a_wall():
    g = GridMap(np.zeros((9, 9), dtype=bool), 1.0)  # no obstacle at all
    assert segment_clearance_m(g, (0.5, 4.5), cap_m=5) == pytest.approx(0.5)
    assert segment_clearance_m(g, (1.0, 0.25), (7.0, 0.25), cap_m=5) == pytest.approx(0.25)
    assert segment_clearance_m(g, (4.5, 4.5), cap_m=9) == pytest.approx(4.5)
    assert segment_clearance_m(g, (-1.0, 4.5), (4.5, 4.5), cap_m=5) == 0.0  # leaves the map


def test_point_polyline_distance_brute_force():
    rng = np.random.default_rng(0)
    poly = rng.uniform(0, 5, (7, 2))
    pts = rng.uniform(0, 5, (50, 2))
    got = point_polyline_distance(pts, poly)
    ts = np.linspace(0, 1, 2001)
    dense = np.concatenate([a + ts[:, None] * (b - a) for a, b in zip(poly[:-1], poly[1:], strict=True)])
    brute = np.min(np.hypot(*(pts[:, None] - dense[None]).transpose(2, 0, 1)), axis=1)
    assert np.all(got <= brute + 1e-12) and np.allclose(got, brute, atol=3e-3)


def test_registry_and_bad_params():
    assert set(STRATEGY_NAMES) == {"all-jump-points", "look-ahead", "fixed-interval"}
    for n in STRATEGY_NAMES:
        assert make_strategy(n).name == n
    with pytest.raises(InvalidParameterError, match="all-jump-points, fixed-interval, look-ahead"):
        make_strategy("nearest")
    with pytest.raises(InvalidParameterError):
        make_strategy("look-ahead", base_distance_m=0)
    with pytest.raises(InvalidParameterError):
        make_strategy("fixed-interval", interval_m=float("nan"))
    with pytest.raises(InvalidParameterError):
        make_strategy("all-jump-points", reach_tolerance_m=-1)
    # an unknown parameter is a user error naming the valid ones (the one registry helper)
    with pytest.raises(InvalidParameterError, match="has no parameter 'nonsense'; valid: base_distance_m"):
        make_strategy("look-ahead", nonsense=1)


def test_look_ahead_distance_formula():
    assert look_ahead_distance(0.8, 0.8, 0.0, 1.2, 0.3) == pytest.approx(1.2)
    assert look_ahead_distance(0.4, 0.8, 0.0, 1.2, 0.3) == pytest.approx(0.6)
    assert look_ahead_distance(0.8, 0.8, 1.0, 1.2, 0.3) == pytest.approx(0.6)
    assert look_ahead_distance(0.0, 0.8, 0.2, 1.2, 0.3) == pytest.approx(0.3)  # clamped to D_min
    assert look_ahead_distance(0.4, 0.8, 0.25, 1.2, 0.3) == pytest.approx(1.2 * 0.5 / 1.25)


def _ctx(xy, v, idx, wp, rho=0.0, grid=HOME):
    return WaypointContext(tuple(xy), v, 0.8, rho, idx, np.asarray(wp, float), grid)


def _oracle(ctx, base=1.2, reach=0.3):
    """Brute force of SPEC section 3 with a dense-sampled line of sight."""
    wp = ctx.waypoints_xy_m
    i0 = ctx.current_index
    while i0 < len(wp) - 1 and math.dist(wp[i0], ctx.robot_xy_m) <= reach:
        i0 += 1
    dp = look_ahead_distance(ctx.v_mps, ctx.v_max_mps, ctx.density, base, max(reach, ctx.grid.resolution_m))
    best = i0
    for i in range(i0 + 1, len(wp)):
        if math.dist(wp[i], ctx.robot_xy_m) <= dp:
            ts = np.linspace(0, 1, 400)
            seg = np.asarray(ctx.robot_xy_m) + ts[:, None] * (wp[i] - np.asarray(ctx.robot_xy_m))
            cells = ctx.grid.world_to_cell(seg)
            if not ctx.grid.occupied[cells[:, 0], cells[:, 1]].any():
                best = i
    return best


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 0.8), st.integers(0, 8))
def test_look_ahead_matches_oracle_and_never_goes_back(seed, v, idx):
    rng = np.random.default_rng(seed)
    free = np.argwhere(~HOME.occupied)
    wp = HOME.cell_to_world(free[rng.integers(0, len(free), 9)])
    robot = HOME.cell_to_world(free[rng.integers(0, len(free))]) + rng.uniform(-0.09, 0.09, 2)
    ctx = _ctx(robot, v, idx, wp)
    got = make_strategy("look-ahead").select(ctx)
    assert idx <= got < len(wp)
    exp = _oracle(ctx)
    # The sampled oracle can miss a grazing corner touch; it never sees a blocked segment as clear.
    if got != exp:
        seg_d = segment_clearance_m(HOME, robot, wp[exp], cap_m=0.05)
        assert seg_d <= 1e-9, (got, exp)


def test_look_ahead_skips_intermediate_points_in_the_open():
    wp = [(1.0, 1.5), (1.3, 1.5), (1.6, 1.5), (1.9, 1.5), (7.5, 7.1)]
    la = make_strategy("look-ahead")
    assert la.select(_ctx((0.9, 1.5), 0.8, 0, wp)) == 3  # all within 1.2 m in a free row
    assert la.select(_ctx((0.9, 1.5), 0.0, 0, wp)) == 1  # D_min 0.3: 1.3 is 0.4 away -> passes only 0
    aj = make_strategy("all-jump-points")
    assert aj.select(_ctx((0.9, 1.5), 0.8, 0, wp)) == 1
    assert aj.select(_ctx((0.5, 0.5), 0.8, 0, wp)) == 0


def test_look_ahead_respects_walls():
    # The point behind the wall at x = 3.2..3.4 is within 1.2 m but hidden.
    wp = [(3.05, 5.9), (3.5, 5.9), (7.5, 7.1)]
    assert HOME.occupied[tuple(HOME.world_to_cell((3.3, 5.9)))]
    got = make_strategy("look-ahead").select(_ctx((2.7, 5.9), 0.8, 0, wp))
    assert got == 0


def test_goal_is_never_passed():
    wp = [(1.0, 1.0), (1.1, 1.0)]
    for n in STRATEGY_NAMES:
        assert make_strategy(n).select(_ctx((1.1, 1.0), 0.8, 1, wp)) == 1


def test_fixed_interval_spacing():
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 2.5]])
    pts = resample_polyline(path, 1.0)
    assert np.allclose(pts, [[1, 0], [2, 0], [3, 0], [3, 1], [3, 2], [3, 2.5]])
    wps = make_strategy("fixed-interval", interval_m=1.0).waypoints(path, path[[0, 2]])
    assert np.allclose(wps[-1], [3, 2.5])
    assert np.allclose(make_strategy("look-ahead").waypoints(path, path), path[1:])


def test_on_arrival_keeps_the_waypoint_until_reached_then_jumps_in_one_switch():
    wp = [(1.0, 1.5), (1.3, 1.5), (1.6, 1.5), (1.9, 1.5), (7.5, 7.1)]
    per_step = make_strategy("look-ahead")
    arrival = make_strategy("look-ahead", switch_rule="on-arrival")
    # not yet within the reach tolerance of waypoint 0: per-step jumps ahead, on-arrival keeps it
    assert per_step.select(_ctx((0.5, 1.5), 0.8, 0, wp)) == 2  # 1.6 is 1.1 m away
    assert arrival.select(_ctx((0.5, 1.5), 0.8, 0, wp)) == 0
    # within reach of 0: jump to the farthest visible within D_p (1.2 m at full speed)
    assert arrival.select(_ctx((0.9, 1.5), 0.8, 0, wp)) == 3
    # standing (D_p at its floor 0.3 m): only the next one
    assert arrival.select(_ctx((0.9, 1.5), 0.0, 0, wp)) == 1
    # having jumped to 3, the waypoints behind stay passed and 3 is kept until reached
    assert arrival.select(_ctx((1.2, 1.5), 0.8, 3, wp)) == 3


def _drive_switches(strategy, wp, speed=0.8):
    """Switches counted as the episode does, along a straight drive through ``wp``."""
    xs = np.arange(0.4, 7.0, 0.08)
    idx, switches = 0, 0
    for x in xs:
        new = strategy.select(_ctx((x, 1.5), speed, idx, wp))
        assert new >= idx
        switches += new != idx
        idx = new
    return switches


def test_on_arrival_switches_fewer_times_than_per_step_and_fewer_with_a_larger_base_distance():
    # jump points 0.4 m apart on a free row of the home map's living room (arrival is 0.3 m short
    # of a waypoint, so at D_p = 1.2 m two more are in reach, at 0.5 m none)
    wp = [(x, 1.5) for x in np.arange(1.0, 4.6, 0.4)] + [(7.5, 7.1)]
    for x, _ in wp[:-1]:
        assert not HOME.occupied[tuple(HOME.world_to_cell((x, 1.5)))]
    n_per_step = _drive_switches(make_strategy("look-ahead"), wp)
    small = _drive_switches(make_strategy("look-ahead", switch_rule="on-arrival", base_distance_m=0.5), wp)
    large = _drive_switches(make_strategy("look-ahead", switch_rule="on-arrival", base_distance_m=1.2), wp)
    huge = _drive_switches(make_strategy("look-ahead", switch_rule="on-arrival", base_distance_m=2.0), wp)
    assert huge < large < small <= n_per_step
    # per-step counts every jump point that enters the D_p circle (one at a time here)
    assert n_per_step == len(wp) - 1


def test_unknown_switch_rule_lists_the_valid_ones():
    with pytest.raises(InvalidParameterError, match="on-arrival, per-step"):
        make_strategy("look-ahead", switch_rule="sometimes")
