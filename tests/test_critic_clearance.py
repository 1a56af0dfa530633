"""The ``clearance`` critic (the paper's "dist"): saturated at its cap, and with ``route_cap`` at what
the route keeps (:meth:`homenav.local.critics.clearance.ClearanceCritic.static_cap_m`; docs/navigation.md)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.local.critics.clearance import ROUTE_CAP_FLOOR_M, ClearanceCritic
from homenav.local.dwa import DWAConfig
from homenav.local.guide import Guide
from homenav.local.robot import RobotState
from homenav.maps import GridMap
from homenav.maps.distance import static_clearance_reference
from local_helpers import context, dwa, evaluate, judge, roll


def _gap_room(gap_cells: int = 4) -> GridMap:
    """6 m x 3 m at 0.1 m, bordered; a wall at x = 3.0-3.1 m with a gap of ``gap_cells`` in its middle."""
    occ = np.zeros((30, 60), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    lo = 15 - gap_cells // 2
    occ[:lo, 30] = occ[lo + gap_cells:, 30] = True
    return GridMap(occ, 0.1)


def _guide(grid, path):
    return Guide(grid, np.asarray(path, dtype=float), tuple(path[-1]), np.zeros(grid.shape))


def test_the_route_clearance_ahead_is_the_least_wall_distance_of_the_route_in_the_window():
    g = _gap_room(4)
    path = np.array([[0.5, 1.5], [5.5, 1.5]])
    guide = _guide(g, path)
    # brute force over the path sampled finely
    xs = np.linspace(0.5, 5.5, 1001)
    d = np.array([static_clearance_reference(g, (x, 1.5)) for x in xs])
    for x0, ahead, back in [(1.0, 1.6, 0.3), (2.5, 1.6, 0.3), (3.05, 0.2, 0.3), (4.5, 1.6, 0.3)]:
        win = (xs >= x0 - back - 1e-9) & (xs <= x0 + ahead + 1e-9)
        s = x0 - 0.5                                     # the robot's arc length along the route
        assert guide.route_clearance_at(s, ahead, back) == pytest.approx(d[win].min(), abs=0.03)
    assert guide.route_clearance_at(2.55, 0.2, 0.3) == pytest.approx(0.2)   # inside the gap


def test_the_route_position_is_the_trackers_projection_also_on_a_u_turn():
    """One projection of the robot on the route: on a U-turn round a wall the leg the robot is on
    counts, not the nearest point of the other leg behind the wall."""
    occ = np.zeros((30, 60), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[14:16, 1:50] = True                              # a thin wall between two legs
    g = GridMap(occ, 0.1)
    path = np.array([[0.5, 1.0], [5.5, 1.0], [5.5, 2.0], [0.5, 2.0]])  # out below the wall, back above it
    guide = _guide(g, path)
    for x in np.linspace(0.6, 5.4, 25):                 # drive the first leg, projecting every step
        s = guide.tracker.update((x, 1.05))
        assert s == pytest.approx(x - 0.5, abs=1e-9)
    # the projection the critics read is the tracker's, history and all: tracked onto the way back
    # (s = 9.5 is (2.0, 2.0)), it stays there although the first leg's point is nearer
    guide.tracker.s_m = 9.0
    ctx = context(g, RobotState(2.0, 1.05, 0.0), (5.5, 1.0), guide=guide)
    assert ctx.route_position_m == pytest.approx(9.5, abs=1e-9)


def _input(grid, state, guide):
    """The rollouts (clearances capped at 0.1 m) and the step's context (its route position the
    robot's x less the route's start: the route runs along y = 1.5 from x = 0.5)."""
    ro = roll(grid, state, (5.5, 1.5), "ramp", config=DWAConfig(v_samples=5, omega_samples=7,
                                                                 sensing_range_m=0.1), guide=guide)
    s = None if guide is None else state.x_m - 0.5
    return ro, context(grid, state, (5.5, 1.5), guide=guide, route_s_m=s)


def _cap(critic, inp) -> float:
    ro, ctx = inp
    critic.prepare(ctx)
    return critic.static_cap_m(ro)


@settings(max_examples=30, deadline=None)
@given(x=st.floats(0.5, 5.5), gap=st.integers(3, 8))
def test_the_cap_is_the_route_room_clipped_to_the_floor_and_the_fixed_cap(x, gap):
    g = _gap_room(gap)
    guide = _guide(g, [[0.5, 1.5], [5.5, 1.5]])
    inp = _input(g, RobotState(x, 1.5, 0.0, 0.2, 0.0), guide)
    crit = ClearanceCritic(0.1, route_cap=True)   # the horizon's reach: 2 s x 0.8 m/s = 1.6 m
    room = guide.route_clearance_at(x - 0.5, 1.6, 0.3) - 0.15
    cap = _cap(crit, inp)
    assert cap == pytest.approx(min(0.1, max(room, ROUTE_CAP_FLOOR_M)))
    score = crit.score(inp[0])
    assert np.allclose(score, np.clip(inp[0].min_clearance_m, 0.0, cap) / cap)
    # never above the fixed cap: off the narrow stretch, the paper's term as it was
    assert cap <= 0.1
    if room >= 0.1:
        assert np.array_equal(score, judge(ClearanceCritic(0.1), inp[0], inp[1]))


def test_without_a_guide_or_the_option_the_cap_is_the_fixed_one():
    g = _gap_room(4)
    inp = _input(g, RobotState(2.5, 1.5, 0.0, 0.2, 0.0), None)
    assert _cap(ClearanceCritic(0.1, route_cap=True), inp) == 0.1
    inp2 = _input(g, RobotState(2.5, 1.5, 0.0, 0.2, 0.0), _guide(g, [[0.5, 1.5], [5.5, 1.5]]))
    assert _cap(ClearanceCritic(0.1), inp2) == 0.1
    # no cap, or a larger one: the sensing range (SPEC's reading), here the rollouts' 0.1 m
    assert _cap(ClearanceCritic(), inp2) == 0.1 and _cap(ClearanceCritic(0.5), inp2) == 0.1


def test_before_a_narrow_gap_rollouts_into_it_are_no_longer_scored_below_standing():
    g = _gap_room(4)                                    # 0.4 m: 0.05 m each side of the robot
    guide = _guide(g, [[0.5, 1.5], [5.5, 1.5]])
    state = RobotState(2.6, 1.5, 0.0, 0.0, 0.0)
    base = {"generator": "ramp", "critics": {"braking": {"rule": "along-rollout"}}}
    plain = dwa("paper", base)
    capped = dwa("paper", {**base, "critics": {"braking": {"rule": "along-rollout"},
                                               "clearance": {"route_cap": True}}})
    e0 = evaluate(plain, state, (3.5, 1.5), g, guide=guide)
    e1 = evaluate(capped, state, (3.5, 1.5), g, guide=guide)
    ahead = e0.admissible & (e0.v_mps > 0.1) & (np.abs(e0.omega_radps) < 1e-9)
    still = e0.admissible & (e0.v_mps == 0.0) & (np.abs(e0.omega_radps) < 1e-9)
    assert ahead.any() and still.any()
    d0, d1 = e0.term("clearance"), e1.term("clearance")
    assert d0[ahead].max() < d0[still].max()          # the paper's cap: entering loses
    assert d1[ahead].max() == pytest.approx(d1[still].max())   # capped: no loss


@pytest.mark.parametrize("kw, match", [(dict(route_cap=1), "route_cap"), (dict(cap_m=0.0), "cap_m"),
                                       (dict(cap_m=float("nan")), "cap_m")])
def test_bad_options_are_refused_by_name(kw, match):
    with pytest.raises(InvalidParameterError, match=match):
        ClearanceCritic(**kw)
