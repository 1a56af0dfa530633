"""Regressions from the navigation benchmark: every failure cause found there, now arriving.

Each case is one the landed method failed (docs/navigation.md): a doorway stall on a HouseExpo plan,
a start exactly one robot radius from a wall, a collision at the end of a mover's lane in the
paper scenario, a goal closer to a wall than the robot radius.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from homenav.errors import ScenarioError
from homenav.maps import GridMap
from homenav.sim import Scenario, run_episode
from homenav.sim.route import plan_path


def _static(map_spec: str, start, goal, **kw) -> Scenario:
    return dataclasses.replace(Scenario(), name="regression", map=map_spec, start_xy_m=start, goal_xy_m=goal,
                               obstacles=(), **kw)


@pytest.mark.shared_data
def test_doorway_stall_on_a_houseexpo_plan_now_arrives(shared_data):
    # the landed main stopped at this doorway's frame after 6 s and never moved on
    png = str(shared_data / "houseexpo" / "png" / "08d4ecc49835d0bd677138765d90a035.png")
    r = run_episode(_static(png, (7.65, 1.55), (1.15, 3.35)), 1001)
    assert r.outcome == "reached", r.metrics.reason
    assert r.metrics.navigation_time_s < 40


@pytest.mark.shared_data
def test_start_exactly_one_radius_from_a_wall_moves_and_arrives(shared_data):
    png = str(shared_data / "houseexpo" / "png" / "17bed9df1e0c637ade13359e6fb90dee.png")
    s = _static(png, (3.45, 3.05), (5.95, 6.25))
    from homenav.maps.distance import segment_clearance_m

    assert segment_clearance_m(s.load_grid(), s.start_xy_m, cap_m=1.0) == pytest.approx(0.15, abs=1e-6)
    r = run_episode(s, 0)
    assert r.metrics.path_length_m > 1.0 and r.outcome == "reached", r.metrics.reason


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_paper_scenario_lane_end_collisions_now_arrive(seed):
    # the landed method hit obstacle 1 at the end of its lane, at the last corner before the goal
    r = run_episode(Scenario(), seed)
    assert r.outcome == "reached", r.metrics.reason
    assert r.metrics.clearance_min_m > 0


def _room(res: float = 0.05, size_m: float = 3.0) -> GridMap:
    n = int(round(size_m / res))
    occ = np.zeros((n, n), dtype=bool)
    occ[:2, :] = occ[-2:, :] = occ[:, :2] = occ[:, -2:] = True      # 0.1 m walls
    return GridMap(occ, res, name="room")


@pytest.mark.parametrize("y", [1.5, 1.5 + 1e-15, 1.5 - 1e-15])
def test_a_start_at_the_radius_is_allowed_whatever_its_last_bits(y):
    g = _room()
    s = _static(g, (0.25, y), (2.0, 1.5))          # 0.15 m from the wall face x = 0.1
    assert s.validate().start_xy_m == (0.25, y)
    assert run_episode(s, 0).outcome == "reached"


def test_a_start_inside_the_radius_is_refused_with_the_distances():
    with pytest.raises(ScenarioError, match=r"start \(0.2, 1.5\) m is 0.100 m from the nearest wall, closer "
                                            r"than the robot radius 0.15 m"):
        _static(_room(), (0.2, 1.5), (2.0, 1.5)).validate()


def test_a_goal_closer_to_a_wall_than_the_radius_is_reached_within_the_tolerance():
    g = _room()
    s = _static(g, (2.0, 1.5), (0.175, 1.5))        # 0.075 m from the wall: no robot centre fits there
    plan, path = plan_path(s.validate())
    assert plan.found and np.hypot(*(path[-1] - np.array(s.goal_xy_m))) <= s.goal_tolerance_m
    r = run_episode(s, 0)
    assert r.outcome == "reached", r.metrics.reason


def test_a_goal_no_robot_position_comes_near_enough_is_refused_not_unreachable():
    occ = _room().occupied.copy()
    occ[20:40, 30:34] = True                         # a 0.2 m post ...
    occ[29:31, 31:33] = False                        # ... with a 0.1 m hole in it
    g = GridMap(occ, 0.05, name="posts")
    with pytest.raises(ScenarioError, match=r"goal .* from the nearest wall, closer than the robot radius .* "
                                            r"no position the robot's centre can hold lies within the goal "
                                            r"tolerance 0.1 m"):
        _static(g, (0.5, 0.5), tuple(g.cell_to_world((30, 32))), goal_tolerance_m=0.1).validate()


def _wall_with_two_gaps(pinch: bool = True, door: bool = True) -> GridMap:
    """A 6 m x 4 m room at 0.1 m (Willow Garage's resolution) split by a wall at x = 3 m, with a
    pinch exactly the robot's diameter wide (3 cells: its middle cell's centre lies exactly one
    radius from both sides) on the straight line from start to goal and a 0.8 m door 1.2 m below."""
    occ = np.zeros((40, 60), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[:, 30] = True
    if pinch:
        occ[19:22, 30] = False
    if door:
        occ[30:38, 30] = False
    return GridMap(occ, 0.1, name="two-gaps")


def _ends(g: GridMap):
    return tuple(g.cell_to_world((20, 10))), tuple(g.cell_to_world((20, 50)))


#: a margin just above the inscribed cells, as the default configuration plans with (docs/navigation.md)
_OFF_INSCRIBED = {"plan_margins_m": (0.01,)}


def test_the_route_keeps_off_a_gap_the_body_only_touches_through_when_a_door_exists():
    # Willow Garage's one failure: a route through cells exactly one radius from walls on both sides
    from homenav.local.guide import bilinear
    from homenav.maps.distance import static_clearance_many
    from homenav.sim.episode import Episode

    g = _wall_with_two_gaps()
    start, goal = _ends(g)
    s = _static(g, start, goal, navigator_params=_OFF_INSCRIBED).validate()
    assert plan_path(s)[0].length_m == pytest.approx(4.0)          # the plain grid admits the pinch
    ep = Episode(s, 0)
    ep.reset()
    assert ep.route_margin_m > 0
    path = ep.path_xy
    assert static_clearance_many(g, path[1:-1]).min() > s.robot.radius_m + 0.05   # through the door
    # the navigation function the DWA follows is over the route's grid: it falls along the route
    # (over the plain grid it would point back at the pinch, and the robot stopped at the detour)
    field_ = ep.navigator.goal_field
    values = np.array([bilinear(g, field_, p) for p in path])
    assert np.all(np.diff(values) < 1e-9)
    r = run_episode(s, 0)
    assert r.outcome == "reached", r.metrics.reason


def test_without_another_way_the_route_still_takes_the_gap_and_arrives():
    g = _wall_with_two_gaps(door=False)
    start, goal = _ends(g)
    s = _static(g, start, goal, navigator_params=_OFF_INSCRIBED).validate()
    from homenav.sim.episode import Episode

    ep = Episode(s, 0)
    ep.reset()
    assert ep.route_margin_m == 0.0                                  # fell back to the plain grid
    r = run_episode(s, 0)
    assert r.outcome == "reached", r.metrics.reason


@pytest.mark.shared_data
@pytest.mark.parametrize("policy", ["fuzzy", "fixed"])
def test_the_willow_garage_pinch_pair_arrives_with_routes_off_the_inscribed_cells(shared_data, policy):
    # the one static failure of the default configuration in the final benchmark (docs/navigation.md):
    # a stall (fuzzy) or an oscillation (fixed) at a 0.3 m diagonal gap the route ran through
    yaml = str(shared_data / "ros" / "willow_garage" / "willow-2010-02-18-0.10.yaml")
    s = _static(yaml, (47.25, 44.25), (29.35, 16.25), policy=policy, time_limit_s=197.7,
                navigator_params=_OFF_INSCRIBED)
    r = run_episode(s, 4)
    assert r.outcome == "reached", r.metrics.reason
