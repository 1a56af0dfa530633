"""Statistics against hand-computed values and scipy; degenerate cases say so without warnings."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sst

from homenav.errors import InvalidParameterError
from homenav.experiments.paper import CLAIMS, FULL, TABLE9, TABLE10, TABLE11, paper_value, pct_change
from homenav.experiments.stats import describe, mcnemar_exact, paired_ttest, verdict


def test_describe_hand_computed():
    s = describe([1.0, 2.0, 3.0, 4.0])
    assert s.n == 4 and s.mean == 2.5
    sd = math.sqrt(((1.5**2) * 2 + (0.5**2) * 2) / 3)
    assert s.sd == pytest.approx(sd)
    half = 3.182446305284263 * sd / 2  # t_{0.975, 3}
    assert s.ci_low == pytest.approx(2.5 - half) and s.ci_high == pytest.approx(2.5 + half)


def test_describe_degenerate_cases_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = describe([3.0] * 5)
        assert (s.sd, s.ci_low, s.ci_high) == (0.0, 3.0, 3.0) and "identical" in s.note
        one = describe([7.0])
        assert one.mean == 7.0 and math.isnan(one.sd) and one.note
        assert describe([]).n == 0
    with pytest.raises(InvalidParameterError):
        describe([1.0, float("nan")])


def test_paired_ttest_matches_scipy_and_dz_by_hand():
    a = np.array([10.0, 12.0, 9.0, 11.0, 10.5])
    b = np.array([9.0, 11.5, 8.0, 10.0, 10.0])
    r = paired_ttest(a, b)
    ref = sst.ttest_rel(b, a)
    assert r.t == pytest.approx(ref.statistic) and r.p == pytest.approx(ref.pvalue)
    d = b - a  # -1, -0.5, -1, -1, -0.5 -> mean -0.8, sd sqrt(0.075)
    assert r.mean_diff == pytest.approx(-0.8)
    assert r.dz == pytest.approx(-0.8 / math.sqrt(0.075))
    assert r.pct_change == pytest.approx(100 * -0.8 / a.mean())
    assert d.size == r.n


def test_paired_ttest_degenerate():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        same = paired_ttest([1, 2, 3], [1, 2, 3])
        assert same.p == 1.0 and same.dz == 0.0 and "identical" in same.note
        shift = paired_ttest([1, 2, 3], [2, 3, 4])
        assert shift.p == 0.0 and shift.dz == math.inf and "constant" in shift.note
        tiny = paired_ttest([1.0], [2.0])
        assert math.isnan(tiny.p) and tiny.note
    with pytest.raises(InvalidParameterError):
        paired_ttest([1, 2], [1, 2, 3])


def test_mcnemar_hand_computed():
    # a succeeds & b fails in 1 pair, reverse in 6: p = 2 * P(X <= 1 | n=7, 1/2) = 2 * 8/128
    a = [1, 0, 0, 0, 0, 0, 0, 1, 1]
    b = [0, 1, 1, 1, 1, 1, 1, 1, 0]
    r = mcnemar_exact(a, b)
    assert (r.n10, r.n01) == (2, 6)
    assert r.p == pytest.approx(2 * (1 + 8 + 28) / 256)
    none = mcnemar_exact([1, 0, 1], [1, 0, 1])
    assert none.p == 1.0 and "discordant" in none.note


@settings(max_examples=40, deadline=None)
@given(st.lists(st.booleans(), min_size=1, max_size=40), st.lists(st.booleans(), min_size=1, max_size=40))
def test_mcnemar_matches_binomial_and_is_symmetric(xs, ys):
    n = min(len(xs), len(ys))
    a, b = np.array(xs[:n]), np.array(ys[:n])
    r, s = mcnemar_exact(a, b), mcnemar_exact(b, a)
    assert r.p == pytest.approx(s.p)
    k = r.n01 + r.n10
    if k:
        assert r.p == pytest.approx(min(1.0, 2 * sst.binom.cdf(min(r.n01, r.n10), k, 0.5)))
    assert 0.0 <= r.p <= 1.0


def test_verdicts():
    a = [10.0, 11, 12, 13, 14, 15]
    lower = paired_ttest(a, [x - 2 + 0.1 * i for i, x in enumerate(a)])
    assert verdict(-1, lower, lower.mean_diff) == "holds"
    assert verdict(+1, lower, lower.mean_diff) == "does not hold"
    assert verdict(0, lower, lower.mean_diff) == "does not hold"
    noisy = paired_ttest(a, [x + (-1) ** i - 0.05 for i, x in enumerate(a)])
    assert noisy.p > 0.05 and verdict(-1, noisy, noisy.mean_diff) == "partly"
    assert verdict(0, noisy, noisy.mean_diff) == "holds"


def test_paper_headlines_follow_from_the_papers_tables():
    c = {x.cid: x for x in CLAIMS}
    assert pct_change(TABLE9["jps"]["expanded"], TABLE9["adaptive-jps"]["expanded"]) == pytest.approx(
        c["C1"].paper_change_pct, abs=0.01
    )
    assert pct_change(TABLE9["jps"]["time_ms"], TABLE9["adaptive-jps"]["time_ms"]) == pytest.approx(
        -52.94, abs=0.01
    )
    assert pct_change(FULL["baseline"]["success"], FULL["full"]["success"]) == pytest.approx(31.43, abs=0.01)
    assert pct_change(
        TABLE10["all-jump-points"]["navigation_time_s"], TABLE11["fuzzy"]["navigation_time_s"]
    ) == pytest.approx(-23.95, abs=0.01)
    for cl in CLAIMS:
        base, treat = (
            paper_value(cl.table, cl.baseline, cl.metric),
            paper_value(cl.table, cl.treatment, cl.metric),
        )
        assert base is not None and treat is not None, cl.cid
        if cl.paper_change_pct:
            assert pct_change(base, treat) == pytest.approx(cl.paper_change_pct, abs=0.02), cl.cid
