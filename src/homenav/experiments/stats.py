"""Statistics of the reproduction: summaries, paired tests, equivalence tests, Holm, verdicts.

* :func:`describe`: n, mean, sample standard deviation (ddof 1) and the t-based 95 % confidence
  interval ``mean ± t_{0.975, n-1} · sd / sqrt(n)`` of a sample.
* :func:`paired_ttest`: the paper's paired t-test (``scipy.stats.ttest_rel``) on the per-seed
  differences, with the t-based CI of the mean difference and Cohen's d_z = mean(diff) / sd(diff).
* :func:`mcnemar_exact`: McNemar's exact test for paired 0/1 outcomes: a two-sided binomial test
  (p = 1/2) on the discordant pairs only.
* :func:`newcombe_paired_ci`: Newcombe's square-and-add score interval (his method 10, Stat. Med.
  17:2635, 1998; Fagerland, Lydersen & Laake, *Statistical Analysis of Contingency Tables*, ch. 8)
  for the difference of two paired proportions: the two Wilson score intervals combined with the
  continuity-corrected correlation of the pairs. Unlike the Wald interval it does not shrink to a point
  when no pair is discordant.
* :func:`tost_paired` / :func:`tost_paired_binary`: equivalence tests (TOST, two one-sided tests):
  H0 "the mean difference is at least ``margin`` away from 0" is rejected when both one-sided
  tests reject. For a continuous metric the two one-sided tests are paired t-tests
  (``scipy.stats.ttest_rel`` with ``alternative``) of ``b ± margin`` against ``a``; for a 0/1 metric
  the p-value is the smallest α at which the (1 − 2α) Newcombe interval lies inside
  (−margin, margin), found by bisection.
* :func:`holm`: Holm's step-down adjustment of a family of p-values.
* :func:`verdict`: the verdict rule of the report (see its docstring), on effects relative to the
  baseline mean and on Holm-adjusted p-values.

Degenerate samples (n < 2, zero variance, all differences identical) never produce NaN warnings:
the result carries a ``note`` saying what happened, and the p-value is set by the obvious rule
(identical samples: p = 1; a constant non-zero difference: p = 0, d_z = ±inf; TOST on a constant
difference: p = 0 inside the margin, 1 outside). Everything is O(n) except Holm, O(m log m), and the
binary TOST, O(n + 60) (60 bisection steps).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as _st

from homenav.errors import InvalidParameterError

CONFIDENCE = 0.95
#: significance level of every test of the report (the paper's)
ALPHA = 0.05
#: equivalence margin, in per cent of the baseline mean, of "no effect": at most this ...
EQUIVALENCE_MARGIN_PCT = 5.0
#: ... and at most this fraction of the paper's claimed change, so "no effect" always excludes it
EQUIVALENCE_PAPER_FRACTION = 0.5

#: every verdict :func:`verdict` can give, in the order the report explains them
VERDICTS = (
    "reproduces",
    "same direction, smaller",
    "same direction, larger",
    "no effect",
    "opposite",
    "differs",
    "inconclusive",
    "untested",
)


@dataclass(frozen=True)
class Summary:
    n: int
    mean: float
    sd: float
    ci_low: float
    ci_high: float
    note: str = ""

    def as_dict(self) -> dict:
        return {"n": self.n, "mean": self.mean, "sd": self.sd, "ci_low": self.ci_low,
                "ci_high": self.ci_high, "note": self.note}


@dataclass(frozen=True)
class PairedTest:
    """Paired comparison of ``b`` against ``a`` (differences ``b - a``); ``ci_*``: the t-based 95 %
    CI of the mean difference."""

    n: int
    mean_a: float
    mean_b: float
    mean_diff: float
    t: float
    p: float
    dz: float
    note: str = ""
    ci_low: float = math.nan
    ci_high: float = math.nan

    @property
    def pct_change(self) -> float:
        return 100.0 * self.mean_diff / self.mean_a if self.mean_a != 0 else float("nan")


@dataclass(frozen=True)
class McNemar:
    """McNemar's exact test on paired successes: ``n10`` = a succeeded and b failed, ``n01`` = reverse."""

    n: int
    n01: int
    n10: int
    p: float
    note: str = ""


@dataclass(frozen=True)
class Equivalence:
    """A TOST equivalence test: ``p`` = max of the two one-sided p-values (nan: not testable)."""

    n: int
    margin: float
    p_lower: float
    p_upper: float
    p: float
    note: str = ""


def _clean(x) -> np.ndarray:
    a = np.asarray(x, dtype=float).ravel()
    if not np.all(np.isfinite(a)):
        bad = int((~np.isfinite(a)).sum())
        raise InvalidParameterError(f"statistics need finite values; got {bad} NaN/inf")
    return a


def _pair(a, b) -> tuple[np.ndarray, np.ndarray]:
    xa, xb = _clean(a), _clean(b)
    if xa.shape != xb.shape:
        raise InvalidParameterError(f"paired samples must have equal length, got {xa.size} and {xb.size}")
    return xa, xb


def constant_difference(d: np.ndarray, xa: np.ndarray, xb: np.ndarray) -> bool:
    """Whether every paired difference is the same up to rounding of the inputs (then the tests
    decide exactly instead of dividing by a variance made of rounding errors)."""
    scale = max(1.0, float(np.max(np.abs(xa))), float(np.max(np.abs(xb))))
    return float(np.ptp(d)) <= 1e-12 * scale


def _binary_pair(a, b) -> tuple[np.ndarray, np.ndarray]:
    xa = np.asarray(a).astype(bool).ravel()
    xb = np.asarray(b).astype(bool).ravel()
    if xa.shape != xb.shape:
        raise InvalidParameterError(f"paired samples must have equal length, got {xa.size} and {xb.size}")
    return xa, xb


def describe(x, confidence: float = CONFIDENCE) -> Summary:
    """Mean, sd and t-based confidence interval of ``x`` (finite values only).

    Parameters
    ----------
    x : array_like
        The sample.
    confidence : float
        Level of the interval.

    Returns
    -------
    Summary

    Raises
    ------
    InvalidParameterError
        If ``x`` holds NaN or inf.

    Examples
    --------
    >>> s = describe([1.0, 2.0, 3.0])
    >>> s.n, s.mean, s.sd
    (3, 2.0, 1.0)
    """
    a = _clean(x)
    n = a.size
    if n == 0:
        nan = float("nan")
        return Summary(0, nan, nan, nan, nan, "no data")
    mean = float(a.mean())
    if n == 1:
        return Summary(1, mean, float("nan"), float("nan"), float("nan"), "n = 1: no spread")
    sd = float(a.std(ddof=1))
    if sd == 0.0 or np.all(a == a[0]):
        return Summary(n, mean, 0.0, mean, mean, "all values identical")
    half = float(_st.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    return Summary(n, mean, sd, mean - half, mean + half)


def paired_ttest(a, b, confidence: float = CONFIDENCE) -> PairedTest:
    """Paired t-test of ``b`` against ``a`` (same length, paired by position, i.e. by seed).

    Parameters
    ----------
    a, b : array_like
        Baseline and treatment values, paired by position.
    confidence : float
        Level of the CI of the mean difference.

    Returns
    -------
    PairedTest
        Two-sided ``scipy.stats.ttest_rel(b, a)``, the CI of ``mean(b - a)`` and d_z.

    Raises
    ------
    InvalidParameterError
        If the lengths differ or a value is not finite.

    Examples
    --------
    >>> r = paired_ttest([1.0, 2.0, 3.0], [2.0, 3.0, 4.5])
    >>> round(r.mean_diff, 3), r.p < 0.05
    (1.167, True)
    """
    xa, xb = _pair(a, b)
    n = xa.size
    d = xb - xa
    nan = float("nan")
    if n < 2:
        return PairedTest(n, float(xa.mean()) if n else nan, float(xb.mean()) if n else nan,
                          float(d.mean()) if n else nan, nan, nan, nan, f"n = {n}: no test")
    md = float(d.mean())
    if constant_difference(d, xa, xb):
        if abs(md) <= 1e-12 * max(1.0, float(np.max(np.abs(xa)))):
            return PairedTest(n, float(xa.mean()), float(xb.mean()), 0.0, 0.0, 1.0, 0.0,
                              "identical in every pair", 0.0, 0.0)
        inf = math.copysign(math.inf, md)
        return PairedTest(n, float(xa.mean()), float(xb.mean()), md, inf, 0.0, inf,
                          "constant non-zero difference in every pair", md, md)
    res = _st.ttest_rel(xb, xa)
    sd = float(d.std(ddof=1))
    half = float(_st.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    return PairedTest(n, float(xa.mean()), float(xb.mean()), md, float(res.statistic), float(res.pvalue),
                      md / sd, "", md - half, md + half)


def mcnemar_exact(a, b) -> McNemar:
    """McNemar's exact two-sided test for paired 0/1 outcomes ``a`` and ``b``.

    Parameters
    ----------
    a, b : array_like of bool or 0/1
        Paired outcomes.

    Returns
    -------
    McNemar
        Discordant counts and the exact two-sided p-value (1 without discordant pairs).

    Raises
    ------
    InvalidParameterError
        If the lengths differ.

    Examples
    --------
    >>> r = mcnemar_exact([1, 1, 0, 0], [1, 0, 1, 1])
    >>> (r.n10, r.n01, r.p)
    (1, 2, 1.0)
    """
    xa, xb = _binary_pair(a, b)
    n10 = int(np.sum(xa & ~xb))
    n01 = int(np.sum(~xa & xb))
    k = n01 + n10
    if k == 0:
        return McNemar(int(xa.size), n01, n10, 1.0, "no discordant pairs")
    p = float(_st.binomtest(min(n01, n10), k, 0.5, alternative="two-sided").pvalue)
    return McNemar(int(xa.size), n01, n10, min(1.0, p))


def _wilson(successes: int, n: int, z: float) -> tuple[float, float]:
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def _newcombe(n11: int, n10: int, n01: int, n00: int, z: float) -> tuple[float, float]:
    """CI of p_b - p_a; ``n10``: a only succeeded, ``n01``: b only (the McNemar convention)."""
    n = n11 + n10 + n01 + n00
    pb, pa = (n11 + n01) / n, (n11 + n10) / n
    lb, ub = _wilson(n11 + n01, n, z)
    la, ua = _wilson(n11 + n10, n, z)
    den = (n11 + n01) * (n10 + n00) * (n11 + n10) * (n01 + n00)
    # the pairs' correlation, with Newcombe's continuity correction: a small positive association
    # (at most n/2 in the cross-product) counts as none, which keeps the interval conservative
    cross = n11 * n00 - n01 * n10
    if den == 0 or 0 <= cross <= n / 2:
        phi = 0.0
    else:
        phi = (cross - n / 2 if cross > 0 else cross) / math.sqrt(den)
    d = pb - pa
    lo = d - math.sqrt(max(0.0, (pb - lb) ** 2 - 2 * phi * (pb - lb) * (ua - pa) + (ua - pa) ** 2))
    hi = d + math.sqrt(max(0.0, (ub - pb) ** 2 - 2 * phi * (ub - pb) * (pa - la) + (pa - la) ** 2))
    return max(-1.0, lo), min(1.0, hi)


def pair_counts(xa: np.ndarray, xb: np.ndarray) -> tuple[int, int, int, int]:
    return (int(np.sum(xa & xb)), int(np.sum(xa & ~xb)), int(np.sum(~xa & xb)), int(np.sum(~xa & ~xb)))


def newcombe_paired_ci(a, b, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Newcombe's hybrid score CI (method 10) of ``mean(b) - mean(a)`` for paired 0/1 outcomes.

    Parameters
    ----------
    a, b : array_like of bool or 0/1
        Paired outcomes (baseline, treatment).
    confidence : float
        Level of the interval, in (0, 1).

    Returns
    -------
    (float, float)
        Lower and upper bound of the difference of proportions; (nan, nan) for no pairs.

    Raises
    ------
    InvalidParameterError
        If the lengths differ or ``confidence`` is outside (0, 1).

    Examples
    --------
    >>> lo, hi = newcombe_paired_ci([1] * 10, [1] * 10)
    >>> round(lo, 3), round(hi, 3)
    (-0.278, 0.278)
    """
    if not 0.0 < confidence < 1.0:
        raise InvalidParameterError(f"confidence must be in (0, 1), got {confidence!r}")
    xa, xb = _binary_pair(a, b)
    if xa.size == 0:
        return (math.nan, math.nan)
    z = float(_st.norm.ppf(0.5 + confidence / 2))
    return _newcombe(*pair_counts(xa, xb), z)


def _check_margin(margin) -> float:
    m = float(margin)
    if not math.isfinite(m) or m <= 0:
        raise InvalidParameterError(f"equivalence margin must be a positive number, got {margin!r}")
    return m


def tost_paired(a, b, margin: float) -> Equivalence:
    """Equivalence of paired samples: TOST of ``|mean(b - a)| < margin`` by two one-sided paired
    t-tests (``scipy.stats.ttest_rel``).

    Parameters
    ----------
    a, b : array_like
        Baseline and treatment, paired by position.
    margin : float
        Equivalence margin in the metric's units (> 0).

    Returns
    -------
    Equivalence
        ``p`` below α means the (1 − 2α) CI of the mean difference lies inside (−margin, margin).

    Raises
    ------
    InvalidParameterError
        If the lengths differ, a value is not finite or the margin is not positive.

    Examples
    --------
    >>> e = tost_paired([10.0, 11.0, 12.0, 13.0], [10.1, 10.9, 12.1, 13.0], margin=1.0)
    >>> e.p < 0.05
    True
    """
    m = _check_margin(margin)
    xa, xb = _pair(a, b)
    n = xa.size
    nan = math.nan
    if n < 2:
        return Equivalence(n, m, nan, nan, nan, f"n = {n}: no test")
    d = xb - xa
    if constant_difference(d, xa, xb):
        inside = abs(float(d.mean())) < m
        p = 0.0 if inside else 1.0
        return Equivalence(n, m, p, p, p, "constant difference in every pair")
    lower = _st.ttest_rel(xb + m, xa, alternative="greater")  # H1: mean difference > -margin
    upper = _st.ttest_rel(xb - m, xa, alternative="less")  # H1: mean difference < +margin
    pl, pu = float(lower.pvalue), float(upper.pvalue)
    return Equivalence(n, m, pl, pu, max(pl, pu))


def ci_and_p(ci_at, accept, steps: int = 60) -> float:
    """Smallest α in (0, 0.5] with ``accept(ci_at(1 - 2α))``, by bisection (1.0 if none)."""
    if not accept(ci_at(0.0)):
        return 1.0
    lo, hi = 0.0, 0.5  # accept(hi) holds, the answer is in (lo, hi]
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if accept(ci_at(1.0 - 2.0 * mid)):
            hi = mid
        else:
            lo = mid
    return hi


def newcombe_interval_at(counts: tuple[int, int, int, int], confidence: float) -> tuple[float, float]:
    z = float(_st.norm.ppf(0.5 + confidence / 2)) if confidence > 0 else 0.0
    return _newcombe(*counts, z)


def tost_paired_binary(a, b, margin: float) -> Equivalence:
    """Equivalence of paired 0/1 outcomes: ``|p_b - p_a| < margin`` by the Newcombe interval.

    The p-value is the smallest α at which the (1 − 2α) Newcombe interval lies inside
    (−margin, margin) (the interval form of TOST); 1 if even the point estimate lies outside.

    Parameters
    ----------
    a, b : array_like of bool or 0/1
        Baseline and treatment outcomes, paired by position.
    margin : float
        Margin on the difference of proportions (> 0), e.g. 0.03 for 3 percentage points.

    Returns
    -------
    Equivalence
        ``p_lower`` and ``p_upper`` are the one-sided p-values of the two bounds.

    Raises
    ------
    InvalidParameterError
        If the lengths differ or the margin is not positive.

    Examples
    --------
    >>> tost_paired_binary([1] * 200, [1] * 200, margin=0.05).p < 0.05
    True
    >>> tost_paired_binary([1] * 10, [1] * 10, margin=0.05).p < 0.05
    False
    """
    m = _check_margin(margin)
    xa, xb = _binary_pair(a, b)
    n = int(xa.size)
    if n < 2:
        return Equivalence(n, m, math.nan, math.nan, math.nan, f"n = {n}: no test")
    counts = pair_counts(xa, xb)

    def at(conf: float) -> tuple[float, float]:
        return newcombe_interval_at(counts, conf)

    # each bound's one-sided p: the smallest α at which a (1 - 2α) two-sided bound clears the margin
    pl = ci_and_p(at, lambda ci: ci[0] > -m)
    pu = ci_and_p(at, lambda ci: ci[1] < m)
    return Equivalence(n, m, pl, pu, max(pl, pu))


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (family-wise error control under any dependence).

    Sorted ascending, the j-th smallest of m p-values becomes ``max_{i <= j} min(1, (m - i + 1) p_(i))``.
    NaN entries stay NaN and do not count in m.

    Parameters
    ----------
    pvalues : sequence of float
        The family's raw p-values.

    Returns
    -------
    numpy.ndarray
        Adjusted p-values, in the input order.

    Raises
    ------
    InvalidParameterError
        If a p-value is outside [0, 1].

    Examples
    --------
    >>> holm([0.01, 0.04, 0.03]).round(3).tolist()
    [0.03, 0.06, 0.06]
    """
    p = np.asarray(pvalues, dtype=float).ravel()
    ok = ~np.isnan(p)
    if np.any((p[ok] < 0) | (p[ok] > 1)):
        raise InvalidParameterError("p-values must lie in [0, 1]")
    out = np.full(p.shape, np.nan)
    idx = np.flatnonzero(ok)
    m = idx.size
    if m == 0:
        return out
    order = idx[np.argsort(p[idx], kind="stable")]
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out


def relative_pct(x: float, base: float) -> float:
    """``100 · x / |base|`` (an effect in per cent of the baseline mean); ±inf for base 0.

    Examples
    --------
    >>> relative_pct(-2.0, 8.0), relative_pct(1.0, 0.0)
    (-25.0, inf)
    """
    if math.isnan(x) or math.isnan(base):
        return math.nan
    if base == 0:
        return 0.0 if x == 0 else math.copysign(math.inf, x)
    return 100.0 * x / abs(base)


def equivalence_margin_pct(direction: int, paper_pct: float) -> float:
    """The "no effect" margin of a claim, in per cent of the baseline mean.

    :data:`EQUIVALENCE_MARGIN_PCT` (5 %), or half the paper's claimed change if that is smaller, so
    that "no effect" always excludes the paper's effect; 5 % for claims of no difference.

    Examples
    --------
    >>> equivalence_margin_pct(-1, -68.09), equivalence_margin_pct(1, 2.22), equivalence_margin_pct(0, 17.4)
    (5.0, 1.11, 5.0)
    """
    if direction == 0 or math.isnan(paper_pct) or paper_pct == 0:
        return EQUIVALENCE_MARGIN_PCT
    return min(EQUIVALENCE_MARGIN_PCT, EQUIVALENCE_PAPER_FRACTION * abs(paper_pct))


def verdict(
    direction: int,
    paper_pct: float,
    estimate_pct: float,
    ci_pct: tuple[float, float],
    p_diff: float,
    p_equiv: float,
    alpha: float = ALPHA,
) -> str:
    """The verdict on one of the paper's claims, from our effect and its tests.

    The rule, in order (p-values Holm-adjusted by the caller; effects in per cent of our baseline
    mean; ``ci_pct`` the 95 % CI of our effect):

    1. equivalence shown (``p_equiv < alpha``): **no effect**, even if a difference is also
       significant (it is then smaller than the margin);
    2. difference significant (``p_diff < alpha``): for a claimed increase/decrease, **opposite**
       if our effect has the other sign, else **reproduces** if the paper's change lies in our CI,
       **same direction, smaller** if our whole CI lies between 0 and the paper's change, **same
       direction, larger** if beyond it; for a claimed absence of difference, **differs**;
    3. otherwise **inconclusive** (neither a difference nor equivalence is shown);

    **untested** if neither p-value exists.

    Parameters
    ----------
    direction : int
        The paper's claimed sign: -1 (treatment lower), +1 (higher), 0 (no difference).
    paper_pct : float
        The paper's change in per cent.
    estimate_pct : float
        Our change in per cent of our baseline mean.
    ci_pct : (float, float)
        The 95 % CI of our change, in per cent.
    p_diff, p_equiv : float
        Adjusted p-values of the difference test and of the equivalence test.
    alpha : float
        Significance level.

    Returns
    -------
    str
        One of :data:`VERDICTS`.

    Raises
    ------
    InvalidParameterError
        If ``direction`` is not -1, 0 or 1.

    Examples
    --------
    >>> verdict(-1, -68.09, -12.0, (-19.0, -5.0), p_diff=0.001, p_equiv=0.9)
    'same direction, smaller'
    >>> verdict(-1, -68.09, -60.0, (-75.0, -45.0), p_diff=0.001, p_equiv=1.0)
    'reproduces'
    >>> verdict(-1, -52.94, 0.4, (-1.0, 1.8), p_diff=0.6, p_equiv=0.001)
    'no effect'
    """
    if direction not in (-1, 0, 1):
        raise InvalidParameterError(f"claim direction must be -1, 0 or 1, got {direction!r}")
    diff_ok = not math.isnan(p_diff)
    equiv_ok = not math.isnan(p_equiv)
    if not diff_ok and not equiv_ok:
        return "untested"
    if equiv_ok and p_equiv < alpha:
        return "no effect"
    if diff_ok and p_diff < alpha:
        if direction == 0:
            return "differs"
        if estimate_pct * direction < 0:
            return "opposite"
        lo, hi = ci_pct
        if lo <= paper_pct <= hi:
            return "reproduces"
        # which end of the CI is nearer zero depends on the claimed sign
        nearer_zero_than_paper = hi < paper_pct if direction > 0 else lo > paper_pct
        return "same direction, smaller" if nearer_zero_than_paper else "same direction, larger"
    return "inconclusive"


def agreement(direction: int, verdict_text: str) -> str:
    """Whether a verdict agrees with the paper's claim: ``yes``, ``direction only``, ``no`` or ``–``.

    Examples
    --------
    >>> agreement(-1, "same direction, smaller"), agreement(0, "no effect"), agreement(1, "no effect")
    ('direction only', 'yes', 'no')
    """
    if verdict_text in ("inconclusive", "untested"):
        return "–"
    if direction == 0:
        return "yes" if verdict_text == "no effect" else "no"
    if verdict_text == "reproduces":
        return "yes"
    if verdict_text.startswith("same direction"):
        return "direction only"
    return "no"
