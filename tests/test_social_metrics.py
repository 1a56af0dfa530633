"""Social navigation metrics (homenav.sim.social_metrics) on hand-made runs with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.maps import GridMap
from homenav.sim import social_metrics as sm
from homenav.sim.people import People, PersonSpec

DT = 0.1


def line(x0, x1, n, y=0.0):
    """n + 1 samples from (x0, y) to (x1, y)."""
    return np.stack([np.linspace(x0, x1, n + 1), np.full(n + 1, y)], axis=1)


def still(xy, n):
    return np.tile(np.asarray(xy, float), (n + 1, 1, 1))


def test_separation_of_a_pass_by():
    robot = line(-2.0, 2.0, 40)  # through x = 0 at sample 20
    people = still([[0.0, 1.0]], 40)
    d = sm.separations_m(robot, people, 0.2, [0.3])
    assert d.shape == (41, 1)
    assert sm.min_separation_m(robot, people, 0.2, [0.3]) == pytest.approx(0.5, abs=1e-12)
    assert int(np.argmin(d[:, 0])) == 20
    assert sm.min_separation_m(robot, np.zeros((41, 0, 2)), 0.2, []) == math.inf
    inactive = np.zeros((41, 1), dtype=bool)
    assert sm.min_separation_m(robot, people, 0.2, [0.3], active=inactive) == math.inf


def _contact(robot_v, person_v, n=10):
    """Robot and person on the x axis closing at the given speeds; contact when 0.45 m apart."""
    t = np.arange(n + 1) * DT
    rx = -1.0 + robot_v * t
    px = 1.0 - person_v * t
    robot = np.stack([rx, 0 * t], axis=1)
    people = np.stack([px, 0 * t], axis=1)[:, None, :]
    rv = np.tile([robot_v, 0.0], (n + 1, 1))
    pv = np.tile([-person_v, 0.0], (n + 1, 1))[:, None, :]
    return sm.collisions(robot, rv, people, pv, 0.2, [0.25], DT)


@pytest.mark.parametrize("robot_v, person_v, fault", [
    (1.8, 0.0, True),    # drives into a standing person
    (0.0, 1.8, False),   # a person walks into the robot standing still
    (1.2, 0.6, True),    # both closing, the robot faster
    (0.6, 1.2, False),   # both closing, the person faster
    (-0.3, 2.2, False),  # the robot backing away
])
def test_collision_fault(robot_v, person_v, fault):
    c = _contact(robot_v, person_v)
    assert len(c.events) == 1  # one contact however many samples it lasts
    e = c.events[0]
    assert e.robot_at_fault is fault
    assert e.robot_closing_mps == pytest.approx(robot_v) and e.person_closing_mps == pytest.approx(person_v)
    assert (c.robot_at_fault, c.other) == ((1, 0) if fault else (0, 1))
    minutes = 10 * DT / 60
    assert c.robot_at_fault_per_min == pytest.approx(c.robot_at_fault / minutes)
    # contact begins at the first sample where the gap 2 - (vr + vp) t is below 0.45
    first = math.floor(1.55 / (robot_v + person_v) / DT) + 1
    assert e.sample == first and e.time_s == pytest.approx(first * DT)


@given(cr=st.floats(-2, 2), cp=st.floats(-2, 2))
@settings(max_examples=200, deadline=None)
def test_fault_rule_is_robot_closing_faster(cr, cp):
    # robot at the origin, person touching it at a random bearing, velocities along the bearing
    a = 1.234
    u = np.array([math.cos(a), math.sin(a)])
    robot = np.zeros((2, 2))
    people = np.tile(0.4 * u, (2, 1, 1))  # overlap: 0.4 < 0.45
    people[0, 0] = 3 * u  # apart at sample 0
    c = sm.collisions(robot, np.tile(cr * u, (2, 1)), people, np.tile(-cp * u, (2, 1, 1)), 0.2, [0.25], DT)
    assert len(c.events) == 1
    assert c.events[0].robot_at_fault is (cr > 0 and cr > cp)


def test_two_contacts_count_twice_and_inactive_people_never_collide():
    robot = np.zeros((7, 2))
    people = still([[0.3, 0.0]], 6)
    people[[0, 3, 6], 0, 0] = 2.0  # touching at samples 1-2 and 4-5
    vel = np.zeros((7, 1, 2))
    c = sm.collisions(robot, np.zeros((7, 2)), people, vel, 0.2, [0.25], DT)
    assert [e.sample for e in c.events] == [1, 4]
    assert not sm.collisions(robot, np.zeros((7, 2)), people, vel, 0.2, [0.25], DT,
                             active=np.zeros((7, 1), bool)).any


def test_time_in_danger_is_crowdnavs_discomfort():
    n = 20
    robot = np.zeros((n + 1, 2))
    people = still([[2.0, 0.0]], n)
    people[5:9, 0, 0] = 0.45 + 0.1  # surface gap 0.1 m < 0.2 for 4 samples
    people[9, 0, 0] = 0.45 + 0.2  # exactly 0.2: not below it
    d = sm.time_in_danger(robot, people, 0.2, [0.25], DT)
    assert d.time_s == pytest.approx(4 * DT) and d.fraction == pytest.approx(4 / n)
    people[0, 0, 0] = 0.5  # sample 0 is the start, not a step: not counted
    assert sm.time_in_danger(robot, people, 0.2, [0.25], DT).time_s == pytest.approx(4 * DT)
    assert sm.time_in_danger(robot, people, 0.2, [0.25], DT, threshold_m=0.15).time_s == pytest.approx(4 * DT)
    assert sm.time_in_danger(robot, people, 0.2, [0.25], DT, threshold_m=0.05).time_s == 0.0


def test_intrusions_count_entries_into_the_intimate_zone():
    n = 60  # 6 s
    robot = np.zeros((n + 1, 2))
    people = still([[3.0, 0.0], [3.0, 1.0]], n)
    people[10:20, 0, 0] = 0.45 + 0.3  # inside 0.45 m for a while: one intrusion
    people[30:31, 0, 0] = 0.45 + 0.1  # a second one
    people[40:50, 1] = (0.0, 0.45 + 0.44)  # the other person: a third
    assert sm.intrusions_per_min(robot, people, 0.2, [0.25, 0.25], DT) == pytest.approx(3 / (n * DT / 60))
    assert sm.intrusions_per_min(robot, people, 0.2, [0.25, 0.25], DT, threshold_m=0.2) == pytest.approx(
        1 / (n * DT / 60))


def test_time_lost():
    t = sm.time_lost([10.0, 12.0, 8.0, np.nan, np.nan], [10.0, 10.5, 9.0, 7.0, np.nan])
    np.testing.assert_allclose(t.per_leg_s[:3], [0.0, 1.5, -1.0])
    assert t.total_s == pytest.approx(0.5) and t.mean_s == pytest.approx(0.5 / 3) and t.unfinished == 1
    with pytest.raises(InvalidParameterError, match="same legs"):
        sm.time_lost([1.0], [1.0, 2.0])
    with pytest.raises(InvalidParameterError, match=">= 0"):
        sm.time_lost([-1.0], [1.0])


def test_path_irregularity():
    assert sm.path_irregularity_rad_per_m(line(0, 3, 30), (3.0, 0.0)) == 0.0
    # a zig-zag: up 1, right 1, down 1, right 1, ... with the goal straight ahead
    pts = [(0, 0)]
    for k in range(4):
        x, y = pts[-1]
        pts += [(x, y + (1 if k % 2 == 0 else -1)), (x + 1, y + (1 if k % 2 == 0 else -1))]
    xy = np.array(pts, float)
    # headings: 90, 0, -90, 0, 90, 0, -90, 0 deg: 7 turns of 90 deg; the first heading is 90 deg off
    expected = (7 * math.pi / 2 - math.pi / 2) / 8.0
    assert sm.path_irregularity_rad_per_m(xy, (4.0, 0.0)) == pytest.approx(expected)
    # turning in place counts when the headings are given: one full turn on a straight path
    n = 10
    heading = np.concatenate([np.linspace(0, 2 * math.pi, 5), np.full(n - 4, 2 * math.pi)])
    val = sm.path_irregularity_rad_per_m(line(0, 1, n), (1.0, 0.0), heading_rad=heading)
    assert val == pytest.approx(2 * math.pi / 1.0)
    # starting off facing away: the turn toward the goal is necessary, not irregular
    heading = np.concatenate([[math.pi / 2], np.zeros(n)])
    assert sm.path_irregularity_rad_per_m(line(0, 1, n), (1.0, 0.0), heading_rad=heading) == 0.0


def test_jerk():
    t = np.arange(21) * DT
    assert sm.jerk(np.stack([0.5 + 2.0 * t, 0 * t], axis=1), DT).max_mps3 == pytest.approx(0.0, abs=1e-9)
    v = np.stack([np.cos(t), np.sin(t)], axis=1)  # turning at 1 rad/s: |v''| = 1
    j = sm.jerk(v, DT)
    assert j.mean_mps3 == pytest.approx(1.0, rel=1e-2) and j.rms_mps3 == pytest.approx(1.0, rel=1e-2)
    assert sm.jerk(v[:2], DT) == sm.Jerk(0.0, 0.0, 0.0)


def test_bad_input_is_refused():
    with pytest.raises(InvalidParameterError, match="people_xy_m"):
        sm.separations_m(np.zeros((3, 2)), np.zeros((4, 1, 2)), 0.2, [0.25])
    with pytest.raises(InvalidParameterError, match="robot_xy_m"):
        sm.separations_m(np.full((3, 2), np.nan), np.zeros((3, 1, 2)), 0.2, [0.25])
    with pytest.raises(InvalidParameterError, match="people_radii_m"):
        sm.separations_m(np.zeros((3, 2)), np.zeros((3, 1, 2)), 0.2, [0.25, 0.3])
    with pytest.raises(InvalidParameterError, match="dt_s"):
        sm.time_in_danger(np.zeros((3, 2)), np.zeros((3, 1, 2)), 0.2, [0.25], 0.0)
    with pytest.raises(InvalidParameterError, match="robot_radius_m"):
        sm.min_separation_m(np.zeros((3, 2)), np.zeros((3, 1, 2)), -1.0, [0.25])


def _record(reactive):
    """A robot driving straight at 0.5 m/s along a person's line, the person walking toward it."""
    grid = GridMap(np.zeros((30, 60), dtype=bool), 0.2)
    people = People([PersonSpec((10.1, 3.1), goals_xy_m=((1.1, 3.1),), speed_mps=1.0, reactive=reactive)],
                    grid, rng=0)
    n = 120
    robot = line(2.0, 2.0 + 0.5 * n * DT, n, 3.1)
    rv = np.tile([0.5, 0.0], (n + 1, 1))
    pxy, pv = [people.positions_xy_m], [people.velocities_xy_mps]
    for k in range(n):
        people.advance(DT, robot=(*robot[k], 0.5, 0.0, 0.2))
        pxy.append(people.positions_xy_m)
        pv.append(people.velocities_xy_mps)
    return sm.social_metrics(robot, rv, np.array(pxy), np.array(pv), 0.2, people.radii_m, DT, (8.0, 3.1))


def test_metrics_of_a_simulated_meeting():
    careless = _record(False)
    careful = _record(True)
    assert careless.collisions.any and careless.min_separation_m < 0
    assert careless.collisions.other == 1  # the person, faster, walked into the robot
    assert not careful.collisions.any and careful.min_separation_m > 0
    assert careful.danger.time_s < careless.danger.time_s
    assert careful.path_irregularity_rad_per_m == 0.0 and careful.jerk.max_mps3 == 0.0
