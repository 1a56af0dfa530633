"""The ``keep-right`` critic (the example of docs/architecture.md, "Adding a critic"): in a corridor it
rewards ending right of the route; elsewhere it is neutral; in a pipeline it steers the robot right."""

from __future__ import annotations

import numpy as np
import pytest

from homenav.errors import InvalidParameterError
from homenav.local.critics import CRITICS, make_critic
from homenav.local.guide import Guide
from homenav.local.robot import RobotState
from homenav.local.types import Weights
from homenav.maps import GridMap
from local_helpers import context, dwa, evaluate, judge, roll


def _corridor(width_cells: int = 10) -> GridMap:
    """8 m x 4 m at 0.1 m: a corridor ``width_cells`` wide along x in the middle, open rooms at both ends."""
    occ = np.zeros((40, 80), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    lo = 20 - width_cells // 2
    occ[:lo, 25:55] = occ[lo + width_cells:, 25:55] = True
    return GridMap(occ, 0.1)


def _guide(grid):
    path = np.array([[0.5, 2.0], [7.5, 2.0]])   # along the corridor's middle, heading +x
    return Guide(grid, path, (7.5, 2.0), np.zeros(grid.shape))


def test_in_a_corridor_the_rollouts_ending_right_of_the_route_score_higher():
    g = _corridor()
    guide = _guide(g)
    st = RobotState(4.0, 2.0, 0.0, 0.4, 0.0)
    ro = roll(g, st, (6.0, 2.0), "constant", 5, 11, guide=guide)
    s = judge(make_critic("keep-right"), ro, context(g, st, (6.0, 2.0), guide=guide))
    lateral = 2.0 - ro.end_poses[:, 1]                    # right of +x is -y
    assert s.shape == (len(ro),) and (s >= 0).all() and (s <= 1).all()
    k_best = int(np.argmax(s))
    assert lateral[k_best] > 0.05                         # the best ends on the right
    left, right = lateral < -0.05, (lateral > 0.05) & (lateral < 0.3)
    assert left.any() and right.any() and s[right].mean() > s[left].mean()


def test_outside_a_corridor_or_without_a_guide_it_is_neutral():
    g = _corridor()
    guide = _guide(g)
    st = RobotState(1.5, 2.0, 0.0, 0.4, 0.0)                 # in the open room before the corridor
    ro = roll(g, st, (2.0, 2.0), "constant", 5, 11, guide=guide)
    assert (judge(make_critic("keep-right"), ro, context(g, st, (2.0, 2.0), guide=guide)) == 1.0).all()
    assert (judge(make_critic("keep-right"), ro, context(g, st, (2.0, 2.0))) == 1.0).all()
    # the same critic judges a narrower room a corridor (the threshold is its parameter)
    narrow = make_critic("keep-right", corridor_width_m=3.0)
    assert (judge(narrow, ro, context(g, st, (2.0, 2.0), guide=guide)) < 1.0).any()


def test_in_a_pipeline_it_steers_the_robot_right_in_the_corridor():
    g = _corridor()
    guide = _guide(g)
    base = dwa("paper")
    keep = dwa("paper", {"critics": [*[c.as_data() for c in base.pipeline.critics],
                                     {"name": "keep-right", "scale": 1.0}]})
    st = RobotState(3.0, 2.0, 0.0, 0.4, 0.0)
    w = Weights(0.3, 0.2, 0.5)
    c0 = base.choose(evaluate(base, st, (5.0, 2.0), g, guide=guide), w)
    c1 = keep.choose(evaluate(keep, st, (5.0, 2.0), g, guide=guide), w)
    assert c1.omega_radps < c0.omega_radps - 1e-9        # a right turn (negative omega) relative to without


def test_it_is_registered_by_its_module_alone_and_checks_its_parameters():
    assert "keep-right" in CRITICS.names
    with pytest.raises(InvalidParameterError, match="scale_m"):
        make_critic("keep-right", scale_m=0.0)
    with pytest.raises(InvalidParameterError, match="offset_m"):
        make_critic("keep-right", offset_m=-0.1)
