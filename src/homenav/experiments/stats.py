"""Statistics of the reproduction: summaries, paired t-tests, McNemar's exact test, effect sizes.

* :func:`describe`: n, mean, sample standard deviation (ddof 1) and the t-based 95 % confidence
  interval ``mean ± t_{0.975, n-1} · sd / sqrt(n)`` of a sample.
* :func:`paired_ttest`: the paper's paired t-test (``scipy.stats.ttest_rel``) on the per-seed
  differences, with the paired effect size Cohen's d_z = mean(diff) / sd(diff).
* :func:`mcnemar_exact`: McNemar's exact test for paired 0/1 outcomes: a two-sided binomial test
  (p = 1/2) on the discordant pairs only.

Degenerate samples (n < 2, zero variance, all differences identical) never produce NaN warnings:
the result carries a ``note`` saying what happened, and the p-value is set by the obvious rule
(identical samples: p = 1; a constant non-zero difference: p = 0, d_z = ±inf). All O(n).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats as _st

from homenav.errors import InvalidParameterError

CONFIDENCE = 0.95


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
    """Paired comparison of ``b`` against ``a`` (differences ``b - a``)."""

    n: int
    mean_a: float
    mean_b: float
    mean_diff: float
    t: float
    p: float
    dz: float
    note: str = ""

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


def _clean(x) -> np.ndarray:
    a = np.asarray(x, dtype=float).ravel()
    if not np.all(np.isfinite(a)):
        bad = int((~np.isfinite(a)).sum())
        raise InvalidParameterError(f"statistics need finite values; got {bad} NaN/inf")
    return a


def describe(x, confidence: float = CONFIDENCE) -> Summary:
    """Mean, sd and t-based confidence interval of ``x`` (finite values only)."""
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


def paired_ttest(a, b) -> PairedTest:
    """Paired t-test of ``b`` against ``a`` (same length, paired by position, i.e. by seed)."""
    xa, xb = _clean(a), _clean(b)
    if xa.shape != xb.shape:
        raise InvalidParameterError(f"paired samples must have equal length, got {xa.size} and {xb.size}")
    n = xa.size
    d = xb - xa
    nan = float("nan")
    if n < 2:
        return PairedTest(n, float(xa.mean()) if n else nan, float(xb.mean()) if n else nan,
                          float(d.mean()) if n else nan, nan, nan, nan, f"n = {n}: no test")
    md = float(d.mean())
    if np.all(d == d[0]):
        if d[0] == 0:
            return PairedTest(n, float(xa.mean()), float(xb.mean()), 0.0, 0.0, 1.0, 0.0,
                              "identical in every pair")
        inf = math.copysign(math.inf, md)
        return PairedTest(n, float(xa.mean()), float(xb.mean()), md, inf, 0.0, inf,
                          "constant non-zero difference in every pair")
    res = _st.ttest_rel(xb, xa)
    sd = float(d.std(ddof=1))
    return PairedTest(n, float(xa.mean()), float(xb.mean()), md, float(res.statistic), float(res.pvalue),
                      md / sd)


def mcnemar_exact(a, b) -> McNemar:
    """McNemar's exact two-sided test for paired 0/1 outcomes ``a`` and ``b``."""
    xa = np.asarray(a).astype(bool).ravel()
    xb = np.asarray(b).astype(bool).ravel()
    if xa.shape != xb.shape:
        raise InvalidParameterError(f"paired samples must have equal length, got {xa.size} and {xb.size}")
    n10 = int(np.sum(xa & ~xb))
    n01 = int(np.sum(~xa & xb))
    k = n01 + n10
    if k == 0:
        return McNemar(int(xa.size), n01, n10, 1.0, "no discordant pairs")
    p = float(_st.binomtest(min(n01, n10), k, 0.5, alternative="two-sided").pvalue)
    return McNemar(int(xa.size), n01, n10, min(1.0, p))


def verdict(direction: int, test: PairedTest | McNemar, diff: float, alpha: float = 0.05) -> str:
    """Plain verdict on a claim of sign ``direction`` given a test and the mean difference (b - a).

    * direction ±1: "holds" if significant in the claimed direction; "does not hold" if significant
      the other way or no difference at all; "partly" if the mean moves the claimed way without
      significance.
    * direction 0 (the paper claims no difference): "holds" if not significant, else "does not hold".
    """
    p = test.p
    if math.isnan(p):
        return "untested"
    sig = p < alpha
    if direction == 0:
        return "holds" if not sig else "does not hold"
    same = diff * direction > 0
    if sig and same:
        return "holds"
    if same:
        return "partly"
    return "does not hold"
