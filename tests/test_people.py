"""The social force model of home walkers (homenav.sim.people): kernels against their references,
the hard wall rule, routing through doorways, seeding, validation, the robot, groups and scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError, ScenarioError
from homenav.maps import GridMap, load_builtin
from homenav.maps.distance import clearance_index, static_clearance_many
from homenav.sim import people_kernels as K
from homenav.sim.obstacles import MovingObstacles
from homenav.sim.people import (
    INTERACTIONS,
    People,
    PeopleConfig,
    PersonSpec,
    circle_crossing,
    hallway_head_on,
    home_places,
    kitchen,
    route_carrots,
    standing_person,
    walking_pair,
)
from homenav.tasks.layouts import generate_home

HOME = load_builtin("home").grid


def open_map(rows=40, cols=40, res=0.2):
    return GridMap(np.zeros((rows, cols), dtype=bool), res, name="open")


def law(name, **kw):
    return PeopleConfig(interaction=name, **kw).law_vector()


# ---------------------------------------------------------------- kernels vs references
@pytest.mark.parametrize("name", INTERACTIONS)
def test_pair_law_kernel_matches_reference(name):
    lp = law(name)
    rng = np.random.default_rng(7)
    for _ in range(40):
        k = 6
        pos = rng.uniform(0, 4, (k, 2))
        vel = rng.uniform(-1.3, 1.3, (k, 2))
        ang = rng.uniform(-np.pi, np.pi, k)
        e = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        e[0] = 0.0  # a standing person has no desired direction
        ref = pair_reference = K.pair_accel_reference(lp, pos, vel, e)
        for i in range(k):
            for j in range(k):
                if i == j:
                    continue
                got = K.pair_accel(lp, *pos[i], *vel[i], *e[i], *pos[j], *vel[j], *e[j])
                np.testing.assert_allclose(got, ref[i, j], rtol=1e-12, atol=1e-14)
        assert np.abs(pair_reference).sum() > 0


def test_pair_laws_repel():
    # a standing pair: every law pushes i away from j, along the line between them
    for name in INTERACTIONS:
        lp = law(name)
        ax, ay = K.pair_accel(lp, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.8, 0.0, 0.0, 0.0, 0.0, 0.0)
        assert ax < 0 and abs(ay) < 1e-12, name


def test_hm95_standing_value():
    # two people standing 0.6 m apart: b = |r|, f = (V0/sigma) exp(-|r|/sigma), in sight
    lp = law("helbing-molnar-1995")
    ax, _ = K.pair_accel(lp, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert ax == pytest.approx(-2.1 / 0.3 * math.exp(-0.6 / 0.3), rel=1e-12)
    # behind i (out of its 100 deg field of view): weight c = 0.5
    bx, _ = K.pair_accel(lp, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert bx == pytest.approx(0.5 * ax, rel=1e-12)


@given(x=st.floats(-0.5, 8.5), y=st.floats(-0.5, 8.5))
@settings(max_examples=300, deadline=None)
def test_nearest_wall_matches_brute_force_and_distance_module(x, y):
    ix = clearance_index(HOME)
    d, qx, qy = K.nearest_wall(x, y, ix.padded_occ, ix.offsets, ix.cand_centres, ix.affine, ix.resolution_m)
    rd, rqx, rqy = K.nearest_wall_reference(HOME, x, y)
    assert d == pytest.approx(rd, abs=1e-12)
    assert d == static_clearance_many(HOME, np.array([[x, y]]))[0]  # the distance module's, bit for bit
    if d > 1e-9:
        # the point is at that distance and on the obstacles' boundary (an occupied square or the edge)
        assert math.hypot(x - qx, y - qy) == pytest.approx(d, abs=1e-12)
        assert static_clearance_many(HOME, np.array([[qx, qy]]))[0] <= 1e-9


def test_carrots_kernel_matches_reference():
    grid = generate_home(5, 16, 16, 0.2)
    blocked = grid.inflated(0.2)
    free = np.argwhere(~blocked.occupied)
    rng = np.random.default_rng(1)
    for g in free[rng.choice(len(free), 3, replace=False)]:
        gx, gy = grid.cell_to_world(g)
        from homenav.search.cost_to_go import cost_to_go

        dist = cost_to_go(blocked, tuple(g)) / grid.resolution_m
        got = K.build_carrots(grid.occupied, blocked.occupied, dist, 0.2, 0.0, 0.0, 0.2, 10.0, gx, gy)
        ref = K.build_carrots_reference(grid, blocked.occupied, dist, 0.2, 10.0, gx, gy)
        np.testing.assert_allclose(got, ref, atol=1e-12)
        assert np.isfinite(got).sum() > len(free)  # every free cell, and the near-wall ones, steer


def _state(people):
    return (people._st.copy(), people._goal.copy(), people._mode.copy(), people._timer.copy())


@pytest.mark.parametrize("name", INTERACTIONS)
def test_advance_kernel_matches_reference(name):
    cfg = PeopleConfig(interaction=name, js_strength_mps2=1.0)
    specs = [PersonSpec((1.0, 1.0), goals_xy_m=((7.0, 7.0),), speed_mps=1.2),
             PersonSpec((2.5, 3.0), goals_xy_m=((1.0, 1.2),), speed_mps=0.9, group=3),
             PersonSpec((2.5, 3.7), speed_mps=1.0, group=3),
             PersonSpec((3.0, 2.0), goals_xy_m=((1.2, 6.0),), speed_mps=1.1)]
    a = People(specs, HOME, cfg, rng=4)
    b = People(specs, HOME, cfg, rng=4)
    robot = np.array([3.0, 2.0, 0.3, 0.1, 0.15, 1.0])
    rows, cols = HOME.shape
    ix = a._index
    for _ in range(40):
        done_a = K.advance_people(4, 0.05, a._st, a._fp, a._goal, a._mode, a._leader, a._timer, a._carrots,
                                  rows, cols, robot, a._lp, ix.padded_occ, ix.offsets, ix.cand_centres,
                                  ix.affine, ix.resolution_m)
        done_b = K.advance_people_reference(4, 0.05, b._st, b._fp, b._goal, b._mode, b._leader, b._timer,
                                            b._carrots, HOME, robot, b._lp)
        assert done_a == done_b
        np.testing.assert_allclose(a._st, b._st, rtol=0, atol=1e-9)
        if done_a[1] >= 0:
            a._handle(done_a[1])
            b._handle(done_b[1])
    assert np.abs(a._st[:, :2] - np.array([s.start_xy_m for s in specs])).max() > 1.0  # they walked


# ------------------------------------------------------------------------ the hard wall rule
def _walk(grid, n, seed, steps=300, interaction="helbing-molnar-1995", robot=True, check=None):
    free = np.argwhere(~grid.inflated(0.3).occupied)
    rng = np.random.default_rng(seed)
    starts = []
    for c in rng.permutation(len(free)):
        xy = grid.cell_to_world(free[c])
        if all(math.hypot(*(xy - s)) > 0.7 for s in starts):
            starts.append(xy)
        if len(starts) == n:
            break
    specs = [PersonSpec(tuple(s), radius_m=float(rng.uniform(0.2, 0.3)), pause_range_s=(0.0, 2.0))
             for s in starts]
    people = People(specs, grid, PeopleConfig(interaction=interaction, inattentive_share=0.5), rng=seed)
    rxy = np.array(starts[0]) + 0.5
    for _ in range(steps):
        if robot:
            people.advance(0.1, robot=(*rxy, 0.4, 0.0, 0.15))
        else:
            people.advance(0.1)
        if check is not None:
            check(people)
    return people


@pytest.mark.parametrize("grid", [HOME, generate_home(11, 40, 40, 0.2)], ids=["home", "layout"])
@pytest.mark.parametrize("interaction", INTERACTIONS)
def test_people_never_enter_walls_and_keep_their_speed_cap(grid, interaction):
    worst = [math.inf]

    def check(people):
        act = people.active
        gap = static_clearance_many(grid, people.positions_xy_m) - people.radii_m
        worst[0] = min(worst[0], float(gap[act].min()))
        sp = np.hypot(*people.velocities_xy_mps.T)
        assert (sp <= 1.3 * people.preferred_speeds_mps + 1e-9).all()

    people = _walk(grid, 10, seed=3, steps=250, interaction=interaction, check=check)
    assert worst[0] >= -1e-6
    assert np.isfinite(people.positions_xy_m).all()


def test_wall_rule_holds_when_pushed_hard():
    # a person driven straight at a wall by a strong pull, from 0.05 m away: never inside
    grid = open_map(20, 20)
    cfg = PeopleConfig(wall_strength_m2ps2=0.0)  # no wall force at all: only the hard rule
    people = People([PersonSpec((1.0, 0.3), goals_xy_m=((1.0, 3.0),), speed_mps=2.5)], grid, cfg, rng=0)
    people._goal[0] = (1.0, -5.0)  # steer into the bottom edge
    people._carrots[0] = np.array([1.0, -5.0])
    for _ in range(50):
        people.advance(0.1)
        assert static_clearance_many(grid, people.positions_xy_m)[0] >= 0.25 - 1e-9
    assert people.positions_xy_m[0, 1] == pytest.approx(0.25, abs=1e-6)  # pressed against it, not in it


# --------------------------------------------------------------------------- routing
def test_person_walks_through_doorways_to_another_room():
    # from the bottom-left room to the top-right one: the only way is through the doorways of row 18
    start, goal = (1.0, 1.0), (7.0, 7.0)
    spec = PersonSpec(start, goals_xy_m=(goal,), speed_mps=1.0, pause_range_s=(100, 100))
    people = People([spec], HOME, rng=0)
    track = []
    for _ in range(400):
        people.advance(0.1)
        track.append(people.positions_xy_m[0])
    track = np.array(track)
    assert math.hypot(*(track[-1] - goal)) < 0.3
    cells = HOME.world_to_cell(track)
    crossing = cells[:, 0] == 18  # the wall row between the halves of the flat
    assert crossing.any() and not HOME.occupied[cells[crossing, 0], cells[crossing, 1]].any()


def test_route_carrots_are_reachable_points_nearer_the_goal():
    from homenav.search.cost_to_go import cost_to_go

    carrots = route_carrots(HOME, (7.0, 7.0), 0.25)
    blocked = HOME.inflated(0.25)
    dist = cost_to_go(blocked, tuple(HOME.world_to_cell((7.0, 7.0))))
    free = np.argwhere(np.isfinite(dist))
    assert len(free) > 400
    for r, c in free:
        p = carrots[r * HOME.cols + c]
        assert np.isfinite(p).all()
        q = HOME.world_to_cell(p)
        assert dist[q[0], q[1]] < dist[r, c] or dist[r, c] == 0
    assert route_carrots(HOME, (7.0, 7.0), 0.25) is carrots  # cached


def test_home_places_are_free_and_of_each_kind():
    places = home_places(HOME, 0.25)
    blocked = HOME.inflated(0.25).occupied
    for kind in ("room", "surface", "doorway"):
        pts = places.of(kind)
        assert len(pts) >= 2
        cells = HOME.world_to_cell(pts)
        assert not blocked[cells[:, 0], cells[:, 1]].any()
    # the two doorways of the wall across the flat (row 18, cols 6-9 and 30-33) are found
    door_cells = HOME.world_to_cell(places.doorway_xy_m)
    assert ((door_cells[:, 0] == 18) & (door_cells[:, 1] >= 6) & (door_cells[:, 1] <= 9)).any()
    clear = static_clearance_many(HOME, places.room_xy_m)
    assert (clear >= 0.55).all()


# ------------------------------------------------------------------------------- seeding
def test_same_seed_same_walk_bit_for_bit_and_another_seed_another():
    def run(seed):
        p = _walk(HOME, 6, seed=5, steps=200, robot=True)
        q = People(p.specs, HOME, p.config, rng=seed)
        out = []
        for _ in range(200):
            q.advance(0.1, robot=(2.0, 2.0, 0.2, 0.0, 0.15))
            out.append(np.concatenate([q.positions_xy_m.ravel(), q.velocities_xy_mps.ravel()]))
        return np.array(out), q.preferred_speeds_mps

    a, sa = run(1)
    b, sb = run(1)
    c, sc = run(2)
    assert a.tobytes() == b.tobytes() and sa.tobytes() == sb.tobytes()
    assert not np.array_equal(a, c)


def test_drawn_speeds_and_inattentive_share_follow_their_distributions():
    # 400 people standing on an empty 20 m x 20 m floor (no route needed while they wait)
    grid = open_map(100, 100)
    specs = [PersonSpec((0.5 + (k % 20), 0.5 + (k // 20)), initial_pause_s=3600.0) for k in range(400)]
    people = People(specs, grid, PeopleConfig(inattentive_share=0.3, max_fill=0.5), rng=9)
    share = 1 - people.reactive.mean()
    sd = math.sqrt(0.3 * 0.7 / 400)
    assert abs(share - 0.3) < 4 * sd
    v = people.preferred_speeds_mps
    assert v.min() >= 0.6 and v.max() <= 1.3
    assert abs(v.mean() - 0.95) < 4 * (0.7 / math.sqrt(12)) / math.sqrt(400)


def test_each_person_draws_the_same_goals_whatever_the_robot_does():
    specs = [PersonSpec((1.0, 1.0)), PersonSpec((3.0, 2.0)), PersonSpec((1.2, 6.0))]
    alone, shared = People(specs, HOME, rng=8), People(specs, HOME, rng=8)
    for k in range(900):
        alone.advance(0.1)
        shared.advance(0.1, robot=(2.0 + 1.5 * math.sin(0.01 * k), 2.5, 0.0, 0.0, 0.15))
    a = {(leg.person, leg.index): leg.goal_xy_m for leg in alone.legs}
    b = {(leg.person, leg.index): leg.goal_xy_m for leg in shared.legs}
    common = set(a) & set(b)
    assert len(common) >= 9 and all(a[k] == b[k] for k in common)
    assert [leg.end_s for leg in alone.legs] != [leg.end_s for leg in shared.legs]  # the robot mattered


def test_time_lost_to_a_robot_in_the_way():
    from homenav.sim.social_metrics import time_lost_from_legs

    grid = open_map(30, 60)
    spec = PersonSpec((1.1, 3.1), goals_xy_m=((11.1, 3.1), (1.1, 3.1)), speed_mps=1.0, pause_range_s=(1, 1))
    alone, shared = People([spec], grid, rng=0), People([spec], grid, rng=0)
    for _ in range(300):
        alone.advance(0.1)
        shared.advance(0.1, robot=(6.1, 3.1, 0.0, 0.0, 0.3))  # standing on the person's line
    t = time_lost_from_legs(shared.legs, alone.legs)
    assert len(t.per_leg_s) >= 2 and t.unfinished == 0
    assert (t.per_leg_s > 0.05).all()  # the detour around it, both ways
    assert alone.legs[0].time_s == pytest.approx(10.0 / 1.0, rel=0.15)


# ------------------------------------------------------------------------ goals and pauses
def test_pauses_at_goals_last_their_drawn_time():
    grid = open_map(30, 30)
    spec = PersonSpec((1.0, 1.0), goals_xy_m=((4.0, 1.0), (1.0, 1.0)), speed_mps=1.0,
                      pause_range_s=(2.0, 3.0))
    people = People([spec], grid, rng=2)
    runs, run = [], 0.0
    for _ in range(600):
        people.advance(0.1)
        if people.paused[0]:
            run += 0.1
        elif run:
            runs.append(run)
            run = 0.0
    assert len(runs) >= 5
    assert min(runs) >= 2.0 - 0.11 and max(runs) <= 3.0 + 0.11


def test_drawn_goals_come_from_places_and_a_non_repeating_person_leaves():
    people = People([PersonSpec((1.0, 1.0), pause_range_s=(0.0, 0.5))], HOME, rng=3)
    pts = np.concatenate([home_places(HOME, 0.25).of(k) for k in ("room", "surface", "doorway")])
    seen = set()
    for _ in range(600):
        people.advance(0.1)
        g = tuple(people.goals_xy_m[0])
        assert np.isclose(pts, g).all(axis=1).any()
        seen.add(g)
    assert len(seen) >= 3
    (spec,) = standing_person((1.0, 1.0), 1.0, exit_xy_m=(2.0, 1.6))
    leaver = People([spec], HOME, rng=0)
    for _ in range(60):
        leaver.advance(0.1)
    assert not leaver.active[0]
    assert leaver.snapshot().positions_xy_m.shape == (1, 2)


def test_standing_person_stands_then_leaves():
    (spec,) = standing_person((1.0, 1.0), 3.0)
    people = People([spec], HOME, rng=1)
    for _ in range(29):
        people.advance(0.1)
        assert people.positions_xy_m[0] == pytest.approx((1.0, 1.0))
    for _ in range(30):
        people.advance(0.1)
    assert math.hypot(*(people.positions_xy_m[0] - (1.0, 1.0))) > 0.5


# ------------------------------------------------------------------------------- the robot
def _head_on(reactive, interaction="helbing-molnar-1995"):
    grid = open_map(30, 60)
    spec = PersonSpec((1.1, 3.1), goals_xy_m=((11.1, 3.1),), speed_mps=1.0, reactive=reactive)
    people = People([spec], grid, PeopleConfig(interaction=interaction), rng=0)
    robot = (6.1, 3.1, 0.0, 0.0, 0.2)  # standing on the person's line (a row of cell centres)
    ys, sep = [], math.inf
    for _ in range(120):
        people.advance(0.1, robot=robot)
        p = people.positions_xy_m[0]
        ys.append(p[1])
        sep = min(sep, math.hypot(p[0] - 6.1, p[1] - 3.1) - 0.45)
    return np.array(ys), sep


@pytest.mark.parametrize("interaction", INTERACTIONS)
def test_reactive_people_avoid_the_robot_and_inattentive_ones_do_not(interaction):
    ys, sep = _head_on(False, interaction)
    assert np.abs(ys - 3.1).max() < 1e-9 and sep < 0  # walks straight into it
    if interaction == "johansson-2007":
        return  # its fitted strength (0.04 m/s^2) is too weak to swerve in 5 m: see docs/people.md
    ys, sep = _head_on(True, interaction)
    assert np.abs(ys - 3.1).max() > 0.2


def test_robot_none_means_no_robot_and_bad_robot_is_refused():
    people = People([PersonSpec((1.0, 1.0), goals_xy_m=((4.0, 1.0),))], HOME, rng=0)
    with pytest.raises(InvalidParameterError, match="robot"):
        people.advance(0.1, robot=(1.0, 2.0, 0.0))
    with pytest.raises(InvalidParameterError, match="robot"):
        people.advance(0.1, robot=(1.0, float("nan"), 0.0, 0.0, 0.2))
    with pytest.raises(InvalidParameterError, match="dt"):
        people.advance(-0.1)


# --------------------------------------------------------------------------------- groups
def test_walking_pair_stays_together():
    specs = walking_pair((1.0, 1.0), ((4.0, 3.0), (1.0, 1.0)), speed_mps=1.0)
    people = People(specs, HOME, rng=0)
    far = 0.0
    for _ in range(300):
        people.advance(0.1)
        a, b = people.positions_xy_m
        far = max(far, math.hypot(*(a - b)))
    assert far < 1.6
    assert (people.goals_xy_m[0] == people.goals_xy_m[1]).all()


# ------------------------------------------------------------------------------ interface
def test_interface_matches_moving_obstacles():
    for name in ("positions_xy_m", "velocities_xy_mps", "active", "advance", "snapshot"):
        assert hasattr(MovingObstacles, name) and hasattr(People, name)
    people = People([PersonSpec((1.0, 1.0)), PersonSpec((3.0, 1.6))], HOME, rng=0)
    snap = people.snapshot()
    assert snap.positions_xy_m.shape == (2, 2) and snap.radii_m.tolist() == [0.25, 0.25]
    assert snap.track_ids.tolist() == [0, 1]
    people.advance(0.13)
    people.advance(0.07)
    assert people.t_s == pytest.approx(0.2) and people._steps == 4
    p = people.positions_xy_m
    p[:] = 0
    assert people.positions_xy_m.any()  # a copy


# ------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw, field", [
    ({"speed_mps": -1.0}, "speed_mps"), ({"speed_mps": float("nan")}, "speed_mps"),
    ({"relaxation_s": -0.5}, "relaxation_s"), ({"radius_m": 2.0}, "radius_m"),
    ({"speed_range_mps": (1.2, 0.8)}, "speed_range_mps"), ({"pause_range_s": (-1, 2)}, "pause_range_s"),
    ({"goals_xy_m": ((1.0,),)}, "goals_xy_m"), ({"group": -2}, "group"), ({"reactive": "yes"}, "reactive"),
])
def test_person_spec_refuses_bad_values(kw, field):
    with pytest.raises(InvalidParameterError, match=field):
        PersonSpec((1.0, 1.0), **kw)


@pytest.mark.parametrize("kw, field", [
    ({"interaction": "boids"}, "interaction"), ({"step_s": 0.5}, "step_s"),
    ({"inattentive_share": 1.5}, "share"),
    ({"hm_range_m": 0.0}, "hm_range_m"), ({"place_weights": (0, 0, 0)}, "place_weights"),
])
def test_config_refuses_bad_values(kw, field):
    with pytest.raises(InvalidParameterError, match=field):
        PeopleConfig(**kw)


def test_bad_scenes_are_refused_before_anything_runs():
    with pytest.raises(ScenarioError, match="goal 0 .* in a wall"):
        People([PersonSpec((1.0, 1.0), goals_xy_m=((0.1, 0.1),))], HOME)
    with pytest.raises(ScenarioError, match="start .* in a wall"):
        People([PersonSpec((2.5, 0.5))], HOME)
    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 10] = True  # two closed halves
    halves = GridMap(occ, 0.2, name="halves")
    with pytest.raises(ScenarioError, match="cannot be reached"):
        People([PersonSpec((1.0, 1.0), goals_xy_m=((3.0, 1.0),))], halves)
    with pytest.raises(ScenarioError, match="overlaps person 0"):
        People([PersonSpec((1.0, 1.0)), PersonSpec((1.2, 1.0))], HOME)
    crowd = [PersonSpec((0.5 + 0.6 * (k % 6), 0.5 + 0.6 * (k // 6)), radius_m=0.25) for k in range(36)]
    with pytest.raises(ScenarioError, match="max_fill"):
        People(crowd, open_map(20, 20))
    with pytest.raises(ScenarioError, match="no goals of its own"):
        People([PersonSpec((1.0, 1.0), group=1), PersonSpec((2.0, 1.0), goals_xy_m=((3.0, 1.0),), group=1)],
               open_map())


# ---------------------------------------------------------------------------------- scenes
def test_circle_crossing_is_crowdnavs():
    specs = circle_crossing(5, 4.0, rng=3, centre_xy_m=(10.0, 10.0))
    starts = np.array([s.start_xy_m for s in specs]) - 10.0
    goals = np.array([s.goals_xy_m[0] for s in specs]) - 10.0
    np.testing.assert_allclose(goals, -starts)
    r = np.hypot(*starts.T)
    assert (np.abs(r - 4.0) <= 0.5 * math.sqrt(2) + 1e-9).all()
    for i in range(5):
        for j in range(i):
            assert math.hypot(*(starts[i] - starts[j])) >= 0.8 - 1e-9
    people = People(specs, open_map(100, 100), rng=0)
    nearest = np.full(5, np.inf)
    for _ in range(200):
        people.advance(0.1)
        nearest = np.minimum(nearest, np.hypot(*(people.positions_xy_m - 10.0 - goals).T))
    assert (nearest <= 0.25).all()  # everyone got across


def test_hallway_head_on_walks_the_route_backwards():
    route = [(0.5, 0.5), (2.0, 0.5), (3.5, 0.5)]
    (spec,) = hallway_head_on(open_map(5, 20), route)
    assert spec.start_xy_m == (3.5, 0.5) and spec.goals_xy_m == ((0.5, 0.5),) and not spec.repeat


def test_kitchen_people_shuttle_between_counters():
    specs = kitchen(HOME, [(1.5, 7.4), (4.3, 7.4), (7.1, 6.6)], k=2, pause_range_s=(1.0, 1.0))
    people = People(specs, HOME, rng=0)
    goals = set()
    for _ in range(400):
        people.advance(0.1)
        goals.add(tuple(people.goals_xy_m[0]))
    assert len(goals) == 3
