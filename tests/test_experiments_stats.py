"""Statistics against hand-computed values and scipy; degenerate cases say so without warnings.

Also: Newcombe's paired interval, TOST and Holm by hand; the verdict rule on constructed data with
known answers (through tables.compare and Holm); the modules' doctests. Runtime: a few seconds.
"""

from __future__ import annotations

import doctest
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sst

from homenav.errors import InvalidParameterError
from homenav.experiments import jobs, stats, tables
from homenav.experiments.paper import CLAIMS, FULL, TABLE9, TABLE10, TABLE11, Claim, paper_value, pct_change
from homenav.experiments.stats import (
    agreement,
    describe,
    equivalence_margin_pct,
    holm,
    mcnemar_exact,
    newcombe_paired_ci,
    paired_ttest,
    tost_paired,
    tost_paired_binary,
    verdict,
)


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


def test_paired_ttest_ci_by_hand():
    a = np.array([10.0, 12.0, 9.0, 11.0, 10.5])
    b = np.array([9.0, 11.5, 8.0, 10.0, 10.0])
    r = paired_ttest(a, b)
    half = 2.7764451051977987 * math.sqrt(0.075) / math.sqrt(5)  # t_{0.975, 4} * sd / sqrt(n)
    assert r.ci_low == pytest.approx(-0.8 - half) and r.ci_high == pytest.approx(-0.8 + half)
    shift = paired_ttest([1.0, 2.0, 3.0], [2.0, 3.0, 4.0])
    assert shift.ci_low == shift.ci_high == 1.0


def test_tost_is_two_one_sided_t_tests_by_hand():
    a = np.array([10.0, 11.0, 12.0, 13.0, 14.0])
    d = np.array([0.3, -0.1, 0.2, 0.4, 0.0])
    b = a + d
    e = tost_paired(a, b, margin=0.5)
    se = d.std(ddof=1) / math.sqrt(5)
    t_lower = (d.mean() + 0.5) / se  # H0: mean d <= -0.5
    t_upper = (d.mean() - 0.5) / se  # H0: mean d >= +0.5
    assert e.p_lower == pytest.approx(sst.t.sf(t_lower, 4))
    assert e.p_upper == pytest.approx(sst.t.cdf(t_upper, 4))
    assert e.p == max(e.p_lower, e.p_upper)
    # a constant difference decides exactly
    assert tost_paired([1.0, 2.0], [1.2, 2.2], margin=0.5).p == 0.0
    assert tost_paired([1.0, 2.0], [1.7, 2.7], margin=0.5).p == 1.0
    with pytest.raises(InvalidParameterError, match="margin"):
        tost_paired([1.0, 2.0], [1.0, 2.0], margin=0.0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-5, 5), min_size=3, max_size=30), st.floats(0.05, 3.0))
def test_tost_rejects_exactly_when_the_90_ci_is_inside_the_margin(ds, margin):
    d = np.array(ds)
    if np.all(d == d[0]):
        return
    a = np.arange(len(d), dtype=float)
    e = tost_paired(a, a + d, margin)
    ci = paired_ttest(a, a + d, confidence=0.90)
    inside = -margin < ci.ci_low and ci.ci_high < margin
    if abs(e.p - 0.05) > 1e-9:
        assert (e.p < 0.05) == inside


def _wilson_by_roots(x: int, n: int, z: float) -> tuple[float, float]:
    # the Wilson interval is the set of p with (x/n - p)^2 <= z^2 p (1 - p) / n: a quadratic in p
    ph = x / n
    coeffs = [1 + z * z / n, -(2 * ph + z * z / n), ph * ph]
    lo, hi = sorted(np.roots(coeffs).real)
    return max(0.0, lo), min(1.0, hi)


def test_newcombe_paired_interval_by_hand():
    z = sst.norm.ppf(0.975)
    # 10 pairs: 5 both succeed, 1 only a, 3 only b, 1 neither; cross product 5*1 - 1*3 = 2 <= n/2: phi = 0
    a = [1] * 5 + [1] + [0] * 3 + [0]
    b = [1] * 5 + [0] + [1] * 3 + [0]
    pa, pb = 0.6, 0.8
    la, ua = _wilson_by_roots(6, 10, z)
    lb, ub = _wilson_by_roots(8, 10, z)
    lo, hi = newcombe_paired_ci(a, b)
    assert lo == pytest.approx(0.2 - math.hypot(pb - lb, ua - pa))
    assert hi == pytest.approx(0.2 + math.hypot(ub - pb, pa - la))
    # 40 pairs: 20 both, 2 only a, 5 only b, 13 neither; cross 260 - 10 = 250 > n/2 = 20:
    # phi = (250 - 20) / sqrt(25 * 15 * 22 * 18)
    a = [1] * 20 + [1] * 2 + [0] * 5 + [0] * 13
    b = [1] * 20 + [0] * 2 + [1] * 5 + [0] * 13
    pa, pb, phi = 22 / 40, 25 / 40, 230 / math.sqrt(25 * 15 * 22 * 18)
    la, ua = _wilson_by_roots(22, 40, z)
    lb, ub = _wilson_by_roots(25, 40, z)
    lo, hi = newcombe_paired_ci(a, b)
    d = pb - pa
    x, y = pb - lb, ua - pa
    assert lo == pytest.approx(d - math.sqrt(x * x - 2 * phi * x * y + y * y))
    x, y = ub - pb, pa - la
    assert hi == pytest.approx(d + math.sqrt(x * x - 2 * phi * x * y + y * y))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.booleans(), st.booleans()), min_size=1, max_size=60))
def test_newcombe_contains_the_estimate_and_is_antisymmetric(pairs):
    a = np.array([p[0] for p in pairs])
    b = np.array([p[1] for p in pairs])
    lo, hi = newcombe_paired_ci(a, b)
    d = b.mean() - a.mean()
    assert -1.0 <= lo <= d + 1e-12 and d - 1e-12 <= hi <= 1.0
    lo2, hi2 = newcombe_paired_ci(b, a)
    assert lo2 == pytest.approx(-hi) and hi2 == pytest.approx(-lo)


def test_binary_tost_p_is_where_the_interval_enters_the_margin():
    a = np.array([1] * 180 + [0] * 20)
    b = a.copy()
    b[:3] = 0  # three pairs lost success
    e = tost_paired_binary(a, b, margin=0.05)
    assert 0 < e.p < 1

    def inside(alpha):
        lo, hi = newcombe_paired_ci(a, b, confidence=1 - 2 * alpha)
        return -0.05 < lo and hi < 0.05

    assert inside(e.p * 1.001) and not inside(e.p * 0.99)
    # few pairs cannot show equivalence even with no discordance
    assert tost_paired_binary([1] * 10, [1] * 10, margin=0.05).p > 0.05
    # a point estimate outside the margin: never equivalent
    assert tost_paired_binary([1, 1, 1, 1], [0, 0, 1, 1], margin=0.05).p == 1.0


def test_holm_against_a_hand_computation():
    # sorted: 0.005 (x4 = 0.02), 0.01 (x3 = 0.03), 0.03 (x2 = 0.06), 0.04 (x1 -> max so far 0.06)
    adj = holm([0.01, 0.04, 0.03, 0.005, float("nan")])
    assert adj[:4].tolist() == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert math.isnan(adj[4])
    assert holm([0.5, 0.6]).tolist() == [1.0, 1.0]  # capped at 1
    with pytest.raises(InvalidParameterError):
        holm([1.5])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=1, max_size=30))
def test_holm_lies_between_raw_and_bonferroni_and_keeps_the_order(ps):
    p = np.array(ps)
    adj = holm(p)
    assert np.all(adj >= p - 1e-15) and np.all(adj <= np.minimum(1, p * len(p)) + 1e-15)
    order = np.argsort(p, kind="stable")
    assert np.all(np.diff(adj[order]) >= -1e-15)


def test_verdict_rule_cases():
    # every branch of the rule on hand-set effects (p-values already adjusted)
    assert verdict(-1, -68.0, -66.0, (-75.0, -58.0), 1e-6, 1.0) == "reproduces"
    assert verdict(-1, -68.0, -12.0, (-19.0, -5.0), 1e-6, 1.0) == "same direction, smaller"
    assert verdict(-1, -68.0, -90.0, (-95.0, -85.0), 1e-6, 1.0) == "same direction, larger"
    assert verdict(+1, 20.0, 5.0, (2.0, 8.0), 1e-6, 1.0) == "same direction, smaller"
    assert verdict(+1, 20.0, 40.0, (30.0, 50.0), 1e-6, 1.0) == "same direction, larger"
    assert verdict(-1, -68.0, 10.0, (5.0, 15.0), 1e-6, 1.0) == "opposite"
    assert verdict(-1, -68.0, 0.5, (-1.0, 2.0), 0.5, 1e-4) == "no effect"
    # a significant difference inside the margin is no effect (rule 1 first)
    assert verdict(-1, -68.0, -1.0, (-1.5, -0.5), 1e-6, 1e-4) == "no effect"
    assert verdict(0, 0.0, 8.0, (4.0, 12.0), 1e-6, 1.0) == "differs"
    assert verdict(0, 0.0, 0.1, (-1.0, 1.2), 0.9, 1e-5) == "no effect"
    assert verdict(-1, -68.0, -30.0, (-90.0, 30.0), 0.2, 0.8) == "inconclusive"
    assert verdict(-1, -68.0, math.nan, (math.nan, math.nan), math.nan, math.nan) == "untested"
    with pytest.raises(InvalidParameterError):
        verdict(2, 1.0, 1.0, (0.0, 2.0), 0.1, 0.1)
    cases = ("reproduces", "same direction, larger", "opposite", "inconclusive")
    assert [agreement(-1, v) for v in cases] == ["yes", "direction only", "no", "–"]
    assert equivalence_margin_pct(-1, -4.0) == 2.0 and equivalence_margin_pct(0, 0.0) == 5.0


def _claim(direction: int, paper_pct: float, metric: str = "expanded") -> Claim:
    return Claim("CX", "T9", metric, "base", "treat", paper_pct, direction, None)


def _lists(a, b):
    la = [{"seed": i, "expanded": float(x), "success": bool(x)} for i, x in enumerate(a)]
    lb = [{"seed": i, "expanded": float(y), "success": bool(y)} for i, y in enumerate(b)]
    return la, lb


def _judged(claim, a, b):
    c = tables.compare(claim, *_lists(a, b), "pairs", "home")
    tables.apply_holm([c])
    return c


def test_the_rule_on_constructed_samples_with_known_answers():
    rng = np.random.default_rng(7)
    base = rng.uniform(80, 120, 50)
    noise = rng.normal(0, 1, 50)
    paper_c1 = _claim(-1, -68.09)
    # b is 32 % of a: the paper's -68 % lies in our CI
    assert _judged(paper_c1, base, 0.32 * base + noise).verdict == "reproduces"
    assert _judged(paper_c1, base, 0.88 * base + noise).verdict == "same direction, smaller"
    assert _judged(paper_c1, base, 0.10 * base + 0.1 * noise).verdict == "same direction, larger"
    assert _judged(paper_c1, base, 1.20 * base + noise).verdict == "opposite"
    # within +-0.3 % of a: equivalence inside the 5 % margin
    assert _judged(paper_c1, base, base * (1 + 0.003 * noise)).verdict == "no effect"
    # four wildly noisy pairs show neither
    assert _judged(paper_c1, [100, 10, 50, 80], [20, 90, 40, 30]).verdict == "inconclusive"
    no_diff = _claim(0, 0.0)
    assert _judged(no_diff, base, base * (1 + 0.003 * noise)).verdict == "no effect"
    assert _judged(no_diff, base, 1.10 * base + noise).verdict == "differs"
    c = _judged(paper_c1, base, 0.88 * base + noise)
    assert c.ci_pct[0] < c.change_pct < c.ci_pct[1] and c.change_pct == pytest.approx(
        100 * ((0.88 * base + noise).mean() / base.mean() - 1))


def test_success_claims_use_mcnemar_and_newcombe():
    claim = _claim(+1, 31.43, "success")
    a = [1] * 15 + [0] * 35
    b = [1] * 15 + [1] * 30 + [0] * 5  # 30 pairs gained success, none lost: 0.3 -> 0.9, +200 %
    c = _judged(claim, a, b)
    assert isinstance(c.test, stats.McNemar) and (c.test.n01, c.test.n10) == (30, 0)
    lo, hi = newcombe_paired_ci(a, b)
    assert c.ci_pct == pytest.approx((100 * lo / 0.3, 100 * hi / 0.3))
    assert c.verdict == "same direction, larger" and c.agrees == "direction only"
    same = _judged(claim, [1] * 40 + [0] * 10, [1] * 40 + [0] * 10)
    assert same.verdict == "inconclusive"  # 50 concordant pairs cannot show |d| < 0.05 * 0.8


def test_holm_over_the_family_can_withdraw_a_verdict():
    rng = np.random.default_rng(3)
    a = rng.uniform(90, 110, 12)
    b = a * 0.8 + rng.normal(0, 25, 12)  # p about 0.005: significant alone, not among 42 tests
    claim = _claim(-1, -20.0)
    alone = _judged(claim, a, b)
    assert alone.p_adj == pytest.approx(holm([alone.p, alone.equiv.p])[0])
    assert alone.p_adj < 0.05 and alone.verdict == "reproduces"
    family = [tables.compare(claim, *_lists(a, b), "pairs", "home")]
    family += [tables.compare(claim, *_lists(a, a + rng.normal(0, 5, 12)), "pairs", f"m{k}")
               for k in range(20)]
    tables.apply_holm(family)
    ps = [c.p for c in family] + [c.equiv.p for c in family]
    assert tables.holm_family_size(family) == 42
    assert family[0].p_adj == pytest.approx(holm(ps)[0]) and family[0].p_adj > 0.05
    assert family[0].verdict == "inconclusive"


def test_doctests_of_the_statistics_and_experiment_modules():
    from homenav.experiments import figures, report

    for mod in (stats, jobs, figures, report):
        res = doctest.testmod(mod)
        assert res.failed == 0 and res.attempted > 0, mod.__name__
