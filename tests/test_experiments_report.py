"""Report pieces on synthetic samples: outcome counts, success-only cells say their n, Table 7's
time deviation is judged only with enough arrivals.

Runtime: well under a second.
"""

from __future__ import annotations

from homenav.experiments.report import _cell, outcome_counts
from homenav.experiments.stats import describe
from homenav.experiments.tables import MIN_ARRIVALS, robustness


def _ep(outcome: str, t: float | None, reason: str = "") -> dict:
    return {"outcome": outcome, "reason": reason, "success": outcome == "reached", "navigation_time_s": t}


def test_outcome_counts_tell_obstacle_from_wall_hits():
    eps = [_ep("reached", 20.0), _ep("collision", None, "robot hit moving obstacle 1 at (1, 2) m"),
           _ep("collision", None, "robot hit a wall at (3, 4) m"), _ep("timeout", None), _ep("no-path", None)]
    assert outcome_counts(eps) == {"reached": 1, "hit a moving obstacle": 1, "hit a wall": 1, "timed out": 1,
                                   "no path": 1}


def test_cells_with_fewer_values_than_the_table_say_their_n():
    assert _cell(describe([1.0, 2.0, 3.0]), 50).endswith("(n = 3)")
    assert "(n = " not in _cell(describe([1.0, 2.0, 3.0]), 3)
    assert _cell(describe([]), 50) == "–"


def _t7(nominal: list[dict], sets: dict[str, list[dict]]) -> dict:
    out = {("T7", "episodes", "home", "nominal"): nominal}
    out.update({("T7", "episodes", "home", k): v for k, v in sets.items()})
    return out


def test_table7_times_are_judged_only_with_enough_arrivals():
    many = [_ep("reached", 20.0 + 0.01 * k) for k in range(MIN_ARRIVALS)] + [_ep("timeout", None)] * 40
    slower = [_ep("reached", 25.0 + 0.01 * k) for k in range(MIN_ARRIVALS)] + [_ep("timeout", None)] * 40
    rb = robustness(_t7(many, {"perturbed set 1": slower}))
    assert rb.verdict == "partly" and rb.max_time_dev_pct > 20 and rb.max_success_dev_pp == 0
    same = [_ep("reached", 20.0 + 0.01 * k) for k in range(MIN_ARRIVALS)] + [_ep("timeout", None)] * 40
    assert robustness(_t7(many, {"perturbed set 1": same})).verdict == "holds"
    # two arrivals, 25 % slower: too few to judge times, success alone decides
    few = [_ep("reached", 20.0), _ep("reached", 21.0)] + [_ep("timeout", None)] * 48
    few_slow = [_ep("reached", 25.0), _ep("reached", 26.0)] + [_ep("timeout", None)] * 48
    rb = robustness(_t7(few, {"perturbed set 1": few_slow}))
    assert rb.verdict == "holds (success only)" and "not judged" in rb.note
    worse = [_ep("timeout", None)] * 50  # 2 of 50 -> 0 of 50: 4 points
    assert robustness(_t7(few, {"perturbed set 1": worse})).verdict == "does not hold (success)"
