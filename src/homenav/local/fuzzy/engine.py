"""A small Mamdani fuzzy inference engine, vectorised and with a numba fast path.

What it computes
----------------
Inputs are crisp numbers, one per input :class:`Variable`. Each is first **clipped** into its
variable's universe ``[lo, hi]`` (so ``+inf`` means "as large as the universe allows"; NaN is
refused with :class:`~homenav.errors.InvalidParameterError` naming the input). Then, per the
classic Mamdani scheme:

1. fuzzify: membership of the input in each of its variable's sets (triangles, trapezoids);
2. AND: a rule's firing strength is the **min** of its antecedents' memberships;
3. implication: each consequent set is cut (**min**) at the rule's firing strength;
4. aggregation: the cut sets of one output are combined with **max** (over rules and sets);
5. defuzzification: the **centroid** of the aggregate over the output's sampled universe.

Centroid on a sampled universe
------------------------------
Each output universe is sampled at ``resolution`` evenly spaced points (1,001 on [0, 1] by
default). A set's membership is its sampled values, linearly interpolated between samples. The
aggregate is evaluated at the samples and at every point where a set's interpolated membership
crosses its cut level (so the flat tops of the cuts are exact), and its centroid is that of the
piecewise-linear curve through these points (trapezoid moments, exact for that curve). At its own
crossing point a set is its cut level (not its interpolated value, which for a tiny level on a
falling edge keeps only a few digits), and a crossing point that rounds onto a sample is kept
there. Aggregates below 2^-256 are scaled by 2^512 (exactly; the centroid does not change) so that
subnormal levels keep their digits. The tests check kernel and reference against exact rational
arithmetic on the same samples.

This is precisely what scikit-fuzzy's ``ControlSystemSimulation`` (``defuzzify_method='centroid'``,
AND = ``np.fmin``, accumulation = ``np.fmax``, consequent weight 1) computes on the same output
universe, which is why the tests can demand agreement to 1e-6 with it. Differences from
scikit-fuzzy, all deliberate:

- scikit-fuzzy fuzzifies an input by interpolating its sets *sampled on the input universe*; here
  the sets are evaluated exactly (identical when the input samples include every vertex);
- if no rule fires for an output (its aggregate is zero everywhere) scikit-fuzzy raises
  (``EmptyMembershipError``) or, when lenient, silently omits the output; here the output is its
  variable's ``empty_value`` (default: the universe midpoint), and :meth:`MamdaniController.fired`
  tells whether that happened;
- NaN inputs are refused (scikit-fuzzy propagates them);
- at tiny firing strengths (below ~1e-8) scikit-fuzzy interpolates each set at its crossing
  points and drops those that round onto a sample, which costs it digits (seen in the tests'
  cases: off by 4.6e-6 at a level of 2e-12, by 0.5 at 1.2e-52); here they stay exact to ~1e-15.

Complexity
----------
Per input vector, with ``S`` sets per input variable, ``R`` rules, ``K`` sets per output and ``N``
output samples: fuzzification O(S), rules O(R), and per output O(K² + K log N + V) where ``V`` is
the number of samples at which two or more active sets overlap (for the paper's sets about 40 %
of ``N``). Area and moment of the sampled polyline are linear in the samples: where one set is
alone they come from prefix sums (built once, O(n_out·K·N) memory), the cut-crossing points are
found by binary search, and only the overlaps are visited sample by sample. A batch of ``n``
inputs costs ``n`` times that.

Implementation
--------------
:func:`_infer_kernel` (numba, ``cache=True``) does the work for the single-call and batch paths;
:meth:`MamdaniController.infer_reference` is a plain numpy implementation of the same definition
(explicit union of points, interpolation, trapezoid centroid; O(K·N) per output) that the tests
compare the kernel against.

Reference: E. H. Mamdani and S. Assilian, "An experiment in linguistic synthesis with a fuzzy
logic controller", Int. J. Man-Machine Studies 7 (1975) 1-13; scikit-fuzzy's ``skfuzzy.control``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np

from homenav.errors import InvalidParameterError, check_finite, unknown_name

__all__ = [
    "Triangle",
    "Trapezoid",
    "Variable",
    "Rule",
    "rule",
    "MamdaniController",
    "DEFAULT_RESOLUTION",
]

#: default number of samples of each output universe
DEFAULT_RESOLUTION = 1001


# --------------------------------------------------------------------------------------------
# Membership sets
# --------------------------------------------------------------------------------------------


def _check_vertices(kind: str, vals: tuple[float, ...]) -> None:
    for v in vals:
        if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
            raise InvalidParameterError(f"{kind} vertices must be finite numbers, got {vals}")
    if any(vals[i] > vals[i + 1] for i in range(len(vals) - 1)):
        raise InvalidParameterError(f"{kind} vertices must be ordered (non-decreasing), got {vals}")


def _trapezoid_np(x: np.ndarray, a: float, b: float, c: float, d: float) -> np.ndarray:
    """Membership of ``x`` in the trapezoid (a, b, c, d); the same case split as :func:`_trap`."""
    x = np.asarray(x, dtype=np.float64)
    y = np.zeros_like(x)
    rise = (x >= a) & (x < b)
    y[rise] = (x[rise] - a) / (b - a)
    fall = (x > c) & (x <= d)
    y[fall] = (d - x[fall]) / (d - c)
    y[(x >= b) & (x <= c)] = 1.0
    return y


class _SetOps:
    """What triangles and trapezoids share: both are evaluated as trapezoids."""

    def with_vertices(self, vertices: Iterable[float]):
        return type(self)(*(float(v) for v in vertices))

    if TYPE_CHECKING:  # each set defines it (declared here for membership)
        def as_trapezoid(self) -> tuple[float, float, float, float]: ...

    def membership(self, x) -> np.ndarray:
        """Membership degree of each ``x`` (array in, array out)."""
        return _trapezoid_np(x, *self.as_trapezoid())


@dataclass(frozen=True)
class Triangle(_SetOps):
    """Triangular membership set with feet ``a``, ``c`` and peak ``b`` (``a <= b <= c``).

    ``a == b`` or ``b == c`` gives a shoulder (membership 1 at the shared vertex).
    """

    a: float
    b: float
    c: float

    def __post_init__(self) -> None:
        _check_vertices("triangle", (self.a, self.b, self.c))

    @property
    def vertices(self) -> tuple[float, ...]:
        return (self.a, self.b, self.c)

    def as_trapezoid(self) -> tuple[float, float, float, float]:
        return (float(self.a), float(self.b), float(self.b), float(self.c))


@dataclass(frozen=True)
class Trapezoid(_SetOps):
    """Trapezoidal membership set: 0 outside [a, d], 1 on [b, c], linear between (``a<=b<=c<=d``)."""

    a: float
    b: float
    c: float
    d: float

    def __post_init__(self) -> None:
        _check_vertices("trapezoid", (self.a, self.b, self.c, self.d))

    @property
    def vertices(self) -> tuple[float, ...]:
        return (self.a, self.b, self.c, self.d)

    def as_trapezoid(self) -> tuple[float, float, float, float]:
        return (float(self.a), float(self.b), float(self.c), float(self.d))


MembershipSet = Triangle | Trapezoid


@dataclass(frozen=True)
class Variable:
    """A linguistic variable: a name, a universe ``[lo, hi]`` and named sets inside it.

    Attributes:
        name: the variable's name (used in rules and error messages).
        lo, hi: the universe; inputs are clipped into it, outputs are sampled on it.
        sets: ``(label, set)`` pairs, in display order.
        empty_value: for an output, the result when no rule fires (default: universe midpoint).
    """

    name: str
    lo: float
    hi: float
    sets: tuple[tuple[str, MembershipSet], ...]
    empty_value: float | None = None

    def __post_init__(self) -> None:
        lo = check_finite(f"{self.name} universe lower bound", self.lo)
        hi = check_finite(f"{self.name} universe upper bound", self.hi)
        if not lo < hi:
            raise InvalidParameterError(f"variable {self.name!r}: universe needs lo < hi, got [{lo}, {hi}]")
        object.__setattr__(self, "sets", tuple((str(k), s) for k, s in self.sets))
        if not self.sets:
            raise InvalidParameterError(f"variable {self.name!r} has no sets")
        labels = [k for k, _ in self.sets]
        if len(set(labels)) != len(labels):
            raise InvalidParameterError(f"variable {self.name!r} has duplicate set labels {labels}")
        for label, s in self.sets:
            if not isinstance(s, (Triangle, Trapezoid)):
                raise InvalidParameterError(f"set {self.name}.{label} must be a Triangle or Trapezoid")
            if min(s.vertices) < lo or max(s.vertices) > hi:
                raise InvalidParameterError(
                    f"set {self.name}.{label} {s.vertices} leaves the universe [{lo:g}, {hi:g}]"
                )
        if self.empty_value is not None:
            v = check_finite(f"{self.name} empty_value", self.empty_value)
            if not lo <= v <= hi:
                raise InvalidParameterError(f"{self.name} empty_value {v} is outside [{lo:g}, {hi:g}]")

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(k for k, _ in self.sets)

    @property
    def empty_result(self) -> float:
        return 0.5 * (self.lo + self.hi) if self.empty_value is None else float(self.empty_value)

    def index(self, label: str) -> int:
        for i, (k, _) in enumerate(self.sets):
            if k == label:
                return i
        raise unknown_name(f"set of variable '{self.name}'", label, self.labels)

    def get(self, label: str) -> MembershipSet:
        return self.sets[self.index(label)][1]


@dataclass(frozen=True)
class Rule:
    """IF all ``antecedents`` (variable, set) hold (AND = min) THEN every ``consequents`` (variable, set)."""

    antecedents: tuple[tuple[str, str], ...]
    consequents: tuple[tuple[str, str], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "antecedents", tuple((str(v), str(s)) for v, s in self.antecedents))
        object.__setattr__(self, "consequents", tuple((str(v), str(s)) for v, s in self.consequents))
        if not self.antecedents or not self.consequents:
            raise InvalidParameterError(f"a rule needs antecedents and consequents, got {self}")
        for part in (self.antecedents, self.consequents):
            names = [v for v, _ in part]
            if len(set(names)) != len(names):
                raise InvalidParameterError(f"rule names a variable twice: {part}")


def rule(when: Mapping[str, str], then: Mapping[str, str]) -> Rule:
    """``rule({"e": "S", "d": "N"}, {"alpha": "M", "beta": "L"})`` -> :class:`Rule`."""
    return Rule(tuple(when.items()), tuple(then.items()))


# --------------------------------------------------------------------------------------------
# numba kernel
# --------------------------------------------------------------------------------------------
#
# Tables (built once by MamdaniController):
#   in_vert (n_in, S, 4) trapezoid vertices of each input set (a triangle is (a, b, b, c));
#   in_nsets (n_in,), in_lohi (n_in, 2) universes;
#   rule_ante (R, n_in) set index per input, -1 = input not in the rule; rule_cons (R, n_out) idem;
#   out_tab (n_out, K, N) sampled output sets; out_idx (n_out, K, 4) = support [s0, s1] (samples
#   outside are 0) and peak [p0, p1] (samples equal to the set's sampled maximum) of each set;
#   grid (N,) the output samples; pw (4, N + 1): prefix sums of the per-sample area and moment
#   weights (rows 0, 1) and the weights themselves (rows 2, 3); pt (n_out, K, 2, N + 1): prefix
#   sums of those weights times each sampled set.


#: aggregates whose top level is below _TINY_LEVEL are scaled by _TINY_SCALE (see _infer_row)
_TINY_LEVEL = 2.0**-256
_TINY_SCALE = 2.0**512


@numba.njit(cache=True)
def _trap(x, a, b, c, d):
    if x < a or x > d:
        return 0.0
    if x >= b and x <= c:
        return 1.0
    if x < b:
        return (x - a) / (b - a)
    return (d - x) / (d - c)


@numba.njit(cache=True)
def _seg_moments(x1, x2, y1, y2):
    """(area, first moment) of the trapezoid under the segment (x1, y1)-(x2, y2)."""
    h = x2 - x1
    return 0.5 * h * (y1 + y2), h * h * (y1 + 2.0 * y2) / 6.0 + 0.5 * h * x1 * (y1 + y2)


@numba.njit(cache=True)
def _agg_at(x, i, o, grid, out_tab, cut, active, n_act, own):
    """The aggregate at ``x`` inside segment ``i``, where set ``own`` crosses its cut level.

    Set ``own`` is its cut level there by definition. Interpolating it instead would cancel
    catastrophically for a tiny level on a falling edge (``0.8 + slope·(x - x_i)`` ~ 1e-12 keeps
    only ~4 digits), and the flat top running up to that point would inherit the error. The other
    sets are interpolated (as np.interp).
    """
    y = cut[o, own]
    for k in range(n_act):
        t = active[k]
        if t == own:
            continue
        f0 = out_tab[o, t, i]
        slope = (out_tab[o, t, i + 1] - f0) / (grid[i + 1] - grid[i])
        y = max(y, min(cut[o, t], slope * (x - grid[i]) + f0))
    return y


@numba.njit(cache=True)
def _agg_sample(i, o, out_tab, cut, active, n_act):
    y = 0.0
    for k in range(n_act):
        t = active[k]
        y = max(y, min(cut[o, t], out_tab[o, t, i]))
    return y


@numba.njit(cache=True)
def _tab_sum(q, o, t, i0, i1, pw, pt, out_tab, sc):
    """sum over samples i0..i1 of weight_q[i]·sc·tab_t[i] (q: 0 area, 1 moment)."""
    if i1 < i0:
        return 0.0
    if i1 - i0 < 32:
        # directly: a prefix-sum difference has an absolute error ~1e-17, which would swamp the
        # few tiny samples below a tiny cut level; long runs below the level are never tiny
        s = 0.0
        for i in range(i0, i1 + 1):
            s += pw[2 + q, i] * (sc * out_tab[o, t, i])
        return s
    return sc * (pt[o, t, q, i1 + 1] - pt[o, t, q, i0])


@numba.njit(cache=True)
def _clipped_sum(q, o, t, w, i0, i1, plat, pw, pt, out_tab, sc):
    """sum over samples i0..i1 of weight_q[i]·sc·min(w, tab_t[i]), by prefix sums (q: 0 area, 1 moment)."""
    a = max(i0, plat[t, 0])
    b = min(i1, plat[t, 1])
    if a > b:
        return _tab_sum(q, o, t, i0, i1, pw, pt, out_tab, sc)
    # where the set is at or above its cut level (samples a..b) it counts as w
    return (_tab_sum(q, o, t, i0, a - 1, pw, pt, out_tab, sc) + (sc * w) * (pw[q, b + 1] - pw[q, a])
            + _tab_sum(q, o, t, b + 1, i1, pw, pt, out_tab, sc))


@numba.njit(cache=True)
def _infer_row(x, in_vert, in_nsets, in_lohi, rule_ante, rule_cons, out_tab, out_idx, grid, pw, pt, empty,
               res, fired, mu, cut, active, plat, cross_x, cross_i, cross_t, bounds):
    """One input vector ``x`` -> ``res`` and ``fired`` (n_outputs,); the rest is scratch space."""
    n_in = x.shape[0]
    n_rules = rule_ante.shape[0]
    n_out = out_tab.shape[0]
    n_terms = out_tab.shape[1]
    for i in range(n_in):
        xi = min(max(x[i], in_lohi[i, 0]), in_lohi[i, 1])
        for s in range(in_nsets[i]):
            mu[i, s] = _trap(xi, in_vert[i, s, 0], in_vert[i, s, 1], in_vert[i, s, 2], in_vert[i, s, 3])
    cut[:, :] = 0.0
    for r in range(n_rules):
        w = 1.0
        for i in range(n_in):
            s = rule_ante[r, i]
            if s >= 0 and mu[i, s] < w:
                w = mu[i, s]
        if w > 0.0:
            for o in range(n_out):
                t = rule_cons[r, o]
                if t >= 0 and w > cut[o, t]:
                    cut[o, t] = w

    for o in range(n_out):
        res[o] = empty[o]
        fired[o] = False
        n_act = 0
        for t in range(n_terms):
            if cut[o, t] > 0.0 and out_idx[o, t, 1] > out_idx[o, t, 0]:
                active[n_act] = t
                n_act += 1
        if n_act == 0:
            continue
        # The centroid is unchanged by scaling the aggregate. Below 2^-256 the products of levels
        # and sample weights (h/2, h²/6, ...) head for the subnormals, where they keep only a few
        # bits (a level of 1e-323 has two): such aggregates are scaled by 2^512, exactly.
        sc = 1.0
        top = 0.0
        for k in range(n_act):
            top = max(top, cut[o, active[k]])
        if top < _TINY_LEVEL:
            sc = _TINY_SCALE
        n_cross = 0
        n_bounds = 0
        for k in range(n_act):
            t = active[k]
            w = cut[o, t]
            s0, s1, p0, p1 = out_idx[o, t, 0], out_idx[o, t, 1], out_idx[o, t, 2], out_idx[o, t, 3]
            bounds[n_bounds] = s0
            bounds[n_bounds + 1] = s1 + 1
            n_bounds += 2
            plat[t, 0] = 1
            plat[t, 1] = 0
            if out_tab[o, t, p0] < w:
                continue
            # The samples at or above the cut level form one run [L, R] (sampled convex sets rise
            # on [s0, p0] and fall on [p1, s1]); one binary search per side finds its ends. Where the
            # interpolated set crosses the level (the corners of the cut's flat top) scikit-fuzzy adds
            # a point; so do we, with the same formula. A corner that rounds onto a sample is kept
            # (the segment beyond it has zero width): for a tiny level on a falling edge the corner
            # lies within an ulp of the next sample, and dropping it would turn the flat top over
            # that segment into a slope (centroid off by ~0.1 at a level of 1e-52).
            lo, hi = s0, p0  # first i in [s0, p0] with tab[i] >= w
            while lo < hi:
                mid = (lo + hi) // 2
                if out_tab[o, t, mid] >= w:
                    hi = mid
                else:
                    lo = mid + 1
            plat[t, 0] = lo
            if lo > s0:
                i = lo - 1
                y0, y1 = out_tab[o, t, i], out_tab[o, t, i + 1]
                px = grid[i] + (w - y0) * (grid[i + 1] - grid[i]) / (y1 - y0)
                cross_x[n_cross] = min(max(px, grid[i]), grid[i + 1])
                cross_i[n_cross] = i
                cross_t[n_cross] = t
                n_cross += 1
            lo, hi = p1, s1  # last j in [p1, s1] with tab[j] >= w
            while lo < hi:
                mid = (lo + hi + 1) // 2
                if out_tab[o, t, mid] >= w:
                    lo = mid
                else:
                    hi = mid - 1
            plat[t, 1] = lo
            if lo < s1:
                i = lo
                y0, y1 = out_tab[o, t, i], out_tab[o, t, i + 1]
                px = grid[i] + (w - y0) * (grid[i + 1] - grid[i]) / (y1 - y0)
                cross_x[n_cross] = min(max(px, grid[i]), grid[i + 1])
                cross_i[n_cross] = i
                cross_t[n_cross] = t
                n_cross += 1
        # Area and moment of the polyline through the sampled aggregate are sample-weighted sums.
        # Split the samples at the active sets' support ends: where one set alone is non-zero its
        # clipped sum comes from prefix sums; only where supports overlap is the max taken per sample.
        for m in range(1, n_bounds):
            v = bounds[m]
            j = m - 1
            while j >= 0 and bounds[j] > v:
                bounds[j + 1] = bounds[j]
                j -= 1
            bounds[j + 1] = v
        sum_a = 0.0
        sum_m = 0.0
        for m in range(n_bounds - 1):
            u = bounds[m]
            v = bounds[m + 1]
            if u >= v:
                continue
            n_cov = 0
            only = -1
            for k in range(n_act):
                t = active[k]
                if out_idx[o, t, 0] <= u and v <= out_idx[o, t, 1] + 1:
                    n_cov += 1
                    only = t
            if n_cov == 0:
                continue
            if n_cov == 1:
                sum_a += _clipped_sum(0, o, only, cut[o, only], u, v - 1, plat, pw, pt, out_tab, sc)
                sum_m += _clipped_sum(1, o, only, cut[o, only], u, v - 1, plat, pw, pt, out_tab, sc)
                continue
            for i in range(u, v):
                y = sc * _agg_sample(i, o, out_tab, cut, active, n_act)
                sum_a += pw[2, i] * y
                sum_m += pw[3, i] * y
        # ... then each segment holding crossing points is replaced by its pieces through them
        for m in range(1, n_cross):  # insertion sort: at most two points per set
            vx = cross_x[m]
            vi = cross_i[m]
            vt = cross_t[m]
            j = m - 1
            # by segment, then position: a corner clamped onto a sample must stay with its segment
            while j >= 0 and (cross_i[j] > vi or (cross_i[j] == vi and cross_x[j] > vx)):
                cross_x[j + 1] = cross_x[j]
                cross_i[j + 1] = cross_i[j]
                cross_t[j + 1] = cross_t[j]
                j -= 1
            cross_x[j + 1] = vx
            cross_i[j + 1] = vi
            cross_t[j + 1] = vt
        k = 0
        while k < n_cross:
            i = cross_i[k]
            ya = sc * _agg_sample(i, o, out_tab, cut, active, n_act)
            yend = sc * _agg_sample(i + 1, o, out_tab, cut, active, n_act)
            a, mom = _seg_moments(grid[i], grid[i + 1], ya, yend)
            sum_a -= a
            sum_m -= mom
            xa = grid[i]
            while k < n_cross and cross_i[k] == i:
                xb = cross_x[k]
                yb = sc * _agg_at(xb, i, o, grid, out_tab, cut, active, n_act, cross_t[k])
                a, mom = _seg_moments(xa, xb, ya, yb)
                sum_a += a
                sum_m += mom
                xa = xb
                ya = yb
                k += 1
            a, mom = _seg_moments(xa, grid[i + 1], ya, yend)
            sum_a += a
            sum_m += mom
        if sum_a > 0.0:
            res[o] = sum_m / sum_a
            fired[o] = True


@numba.njit(cache=True)
def _infer_kernel(xs, in_vert, in_nsets, in_lohi, rule_ante, rule_cons, out_tab, out_idx, grid, pw, pt,
                  empty, res, fired):
    """Rows of ``xs`` (n, n_inputs) -> ``res`` (n, n_outputs) and ``fired`` (n, n_outputs)."""
    n_out, n_terms, n_samples = out_tab.shape
    mu = np.zeros((in_vert.shape[0], in_vert.shape[1]))
    cut = np.zeros((n_out, n_terms))
    active = np.zeros(n_terms, dtype=np.int64)
    plat = np.zeros((n_terms, 2), dtype=np.int64)
    cross_x = np.zeros(2 * n_terms)
    cross_i = np.zeros(2 * n_terms, dtype=np.int64)
    cross_t = np.zeros(2 * n_terms, dtype=np.int64)
    bounds = np.zeros(2 * n_terms, dtype=np.int64)
    for r in range(xs.shape[0]):
        _infer_row(xs[r], in_vert, in_nsets, in_lohi, rule_ante, rule_cons, out_tab, out_idx, grid, pw, pt,
                   empty, res[r], fired[r], mu, cut, active, plat, cross_x, cross_i, cross_t,
                   bounds)


@numba.njit(cache=True)
def _infer_one(x, in_vert, in_nsets, in_lohi, rule_ante, rule_cons, out_tab, out_idx, grid, pw, pt, empty):
    """One input vector -> (n_outputs,) results (the single-call fast path)."""
    res = np.empty((1, out_tab.shape[0]))
    fired = np.empty((1, out_tab.shape[0]), dtype=np.bool_)
    _infer_kernel(x.reshape((1, x.shape[0])), in_vert, in_nsets, in_lohi, rule_ante, rule_cons, out_tab,
                  out_idx, grid, pw, pt, empty, res, fired)
    return res[0]


# --------------------------------------------------------------------------------------------
# Controller
# --------------------------------------------------------------------------------------------


def _sample_weights(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-sample weights: area = w_area·y and moment = w_moment·y of the polyline through (grid, y)."""
    h = np.diff(grid)
    w_area = np.zeros_like(grid)
    w_moment = np.zeros_like(grid)
    # segment i contributes h/2·(y_i + y_{i+1}) to the area and
    # h²/6·(y_i + 2 y_{i+1}) + h/2·x_i·(y_i + y_{i+1}) to the moment
    w_area[:-1] += 0.5 * h
    w_area[1:] += 0.5 * h
    w_moment[:-1] += h * h / 6.0 + 0.5 * h * grid[:-1]
    w_moment[1:] += h * h / 3.0 + 0.5 * h * grid[:-1]
    return w_area, w_moment


class MamdaniController:
    """A Mamdani controller: input and output :class:`Variable` s and :class:`Rule` s.

    Args:
        inputs: input variables, in the order :meth:`infer` takes them.
        outputs: output variables, in the order results are returned.
        rules: the rule base; every name must refer to a variable and one of its sets.
        resolution: samples of each output universe (>= 2; default 1,001).

    The object is immutable after construction; the membership and rule tables are built once.
    """

    def __init__(self, inputs: Sequence[Variable], outputs: Sequence[Variable], rules: Sequence[Rule],
                 resolution: int = DEFAULT_RESOLUTION):
        if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or resolution < 2:
            raise InvalidParameterError(f"resolution must be an integer >= 2, got {resolution!r}")
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)
        self.rules = tuple(rules)
        self.resolution = int(resolution)
        if not self.inputs or not self.outputs or not self.rules:
            raise InvalidParameterError("a controller needs at least one input, one output and one rule")
        names = [v.name for v in self.inputs + self.outputs]
        if len(set(names)) != len(names):
            raise InvalidParameterError(f"variable names must be unique, got {names}")
        in_pos = {v.name: i for i, v in enumerate(self.inputs)}
        out_pos = {v.name: i for i, v in enumerate(self.outputs)}

        n_in, n_out = len(self.inputs), len(self.outputs)
        max_sets = max(len(v.sets) for v in self.inputs)
        n_terms = max(len(v.sets) for v in self.outputs)
        self._in_vert = np.zeros((n_in, max_sets, 4))
        self._in_nsets = np.array([len(v.sets) for v in self.inputs], dtype=np.int64)
        self._in_lohi = np.array([[v.lo, v.hi] for v in self.inputs], dtype=np.float64)
        for i, v in enumerate(self.inputs):
            for s, (_, ms) in enumerate(v.sets):
                self._in_vert[i, s] = ms.as_trapezoid()

        self._rule_ante = np.full((len(self.rules), n_in), -1, dtype=np.int64)
        self._rule_cons = np.full((len(self.rules), n_out), -1, dtype=np.int64)
        for r, ru in enumerate(self.rules):
            for var, label in ru.antecedents:
                if var not in in_pos:
                    raise unknown_name(f"input variable (rule {r + 1})", var, in_pos)
                self._rule_ante[r, in_pos[var]] = self.inputs[in_pos[var]].index(label)
            for var, label in ru.consequents:
                if var not in out_pos:
                    raise unknown_name(f"output variable (rule {r + 1})", var, out_pos)
                self._rule_cons[r, out_pos[var]] = self.outputs[out_pos[var]].index(label)

        # All outputs share the sample count; each is sampled on its own universe.
        self._grids = np.array([np.linspace(v.lo, v.hi, self.resolution) for v in self.outputs])
        self._out_tab = np.zeros((n_out, n_terms, self.resolution))
        self._out_idx = np.zeros((n_out, n_terms, 4), dtype=np.int64)
        for o, v in enumerate(self.outputs):
            for t, (_, ms) in enumerate(v.sets):
                tab = ms.membership(self._grids[o])
                self._out_tab[o, t] = tab
                nz = np.flatnonzero(tab > 0)
                if nz.size:
                    top = np.flatnonzero(tab == tab.max())
                    self._out_idx[o, t] = (max(nz[0] - 1, 0), min(nz[-1] + 1, self.resolution - 1),
                                           top[0], top[-1])
        self._empty = np.array([v.empty_result for v in self.outputs])
        # prefix sums of the per-sample area/moment weights, alone and times each sampled set
        # (rows 0, 1: prefix sums of the area and moment weights; rows 2, 3: the weights)
        self._pw = np.zeros((n_out, 4, self.resolution + 1))
        self._pt = np.zeros((n_out, n_terms, 2, self.resolution + 1))
        for o, g in enumerate(self._grids):
            for q, wq in enumerate(_sample_weights(g)):
                self._pw[o, q, 1:] = np.cumsum(wq)
                self._pw[o, 2 + q, :-1] = wq
                self._pt[o, :, q, 1:] = np.cumsum(wq * self._out_tab[o], axis=1)
        # The kernel takes one grid; different output universes need one kernel call per output.
        self._split_outputs = len({(v.lo, v.hi) for v in self.outputs}) != 1
        self._in_names = tuple(v.name for v in self.inputs)
        self._n_in = n_in
        self._tables = (self._in_vert, self._in_nsets, self._in_lohi, self._rule_ante, self._rule_cons)
        self._one_args = self._tables + (self._out_tab, self._out_idx, self._grids[0], self._pw[0], self._pt,
                                         self._empty)
        for arr in (*self._tables, self._out_tab, self._out_idx, self._grids, self._pw, self._pt,
                    self._empty):
            arr.setflags(write=False)

    # -- properties ----------------------------------------------------------------------------

    @property
    def input_names(self) -> tuple[str, ...]:
        return self._in_names

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.outputs)

    def output_universe(self, index: int = 0) -> np.ndarray:
        """The sampled universe of output ``index`` (a copy)."""
        return self._grids[index].copy()

    # -- inference -----------------------------------------------------------------------------

    def _run(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = xs.shape[0]
        n_out = len(self.outputs)
        res = np.empty((n, n_out))
        fired = np.empty((n, n_out), dtype=np.bool_)
        if not self._split_outputs:
            _infer_kernel(xs, *self._one_args, res, fired)
        else:
            for o in range(n_out):
                cons = np.ascontiguousarray(self._rule_cons[:, o:o + 1])
                r1 = np.empty((n, 1))
                f1 = np.empty((n, 1), dtype=np.bool_)
                _infer_kernel(xs, self._in_vert, self._in_nsets, self._in_lohi, self._rule_ante, cons,
                              self._out_tab[o:o + 1], self._out_idx[o:o + 1], self._grids[o],
                              self._pw[o], self._pt[o:o + 1], self._empty[o:o + 1], r1, f1)
                res[:, o] = r1[:, 0]
                fired[:, o] = f1[:, 0]
        return res, fired

    def infer(self, *values: float) -> tuple[float, ...]:
        """Crisp outputs for one input vector (one value per input, in order); cost as in the module doc.

        Out-of-universe values (also ±inf) are clipped; NaN raises :class:`InvalidParameterError`.
        """
        if len(values) != self._n_in:
            raise InvalidParameterError(f"expected {self._n_in} inputs {self._in_names}, got {len(values)}")
        try:
            x = np.array(values, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"inputs {self._in_names} must be numbers, got {values!r}") from None
        for i, v in enumerate(values):
            if v != v:
                raise InvalidParameterError(f"input {self._in_names[i]} is NaN")
        if self._split_outputs:
            return tuple(self._run(x.reshape(1, -1))[0][0].tolist())
        return tuple(_infer_one(x, *self._one_args).tolist())

    def _as_matrix(self, arrays: Sequence) -> np.ndarray:
        if len(arrays) != len(self._in_names):
            raise InvalidParameterError(
                f"expected {len(self._in_names)} inputs {self._in_names}, got {len(arrays)}"
            )
        try:
            cols = np.broadcast_arrays(*[np.asarray(a, dtype=np.float64) for a in arrays])
        except (TypeError, ValueError) as exc:
            raise InvalidParameterError(
                f"inputs {self._in_names} must be numeric arrays of one shape: {exc}"
            ) from None
        xs = np.ascontiguousarray(np.stack([c.ravel() for c in cols], axis=1))
        bad = np.isnan(xs)
        if bad.any():
            row, col = np.argwhere(bad)[0]
            raise InvalidParameterError(f"input {self._in_names[col]} is NaN (at index {row})")
        return xs

    def infer_many(self, *arrays) -> np.ndarray:
        """Crisp outputs for many inputs: one array per input (broadcast, flattened) -> (n, n_outputs).

        ``n`` times the cost of one call. Clipping and NaN handling as in :meth:`infer`.
        """
        res, _ = self._run(self._as_matrix(arrays))
        return res

    def fired(self, *arrays) -> np.ndarray:
        """(n, n_outputs) booleans: False where no rule fired and the output is its ``empty_value``."""
        _, fired = self._run(self._as_matrix(arrays))
        return fired

    def memberships(self, variable: str, x) -> dict[str, np.ndarray]:
        """Membership of ``x`` (clipped into the universe) in each set of ``variable`` (for plots)."""
        for v in self.inputs + self.outputs:
            if v.name == variable:
                xc = np.clip(np.asarray(x, dtype=np.float64), v.lo, v.hi)
                return {label: ms.membership(xc) for label, ms in v.sets}
        raise unknown_name("variable", variable, self._in_names + self.output_names)

    # -- reference -----------------------------------------------------------------------------

    def infer_reference(self, *arrays) -> np.ndarray:
        """The same result as :meth:`infer_many`, computed with plain numpy (slow; for tests).

        It builds, per input and output, the samples and the cut-crossing points in order (a
        crossing that rounds onto a sample is kept as a second point there), evaluates the aggregate
        there by interpolation (a set at its own crossing is its cut level) and takes the
        trapezoid-rule centroid.
        """
        xs = self._as_matrix(arrays)
        n = xs.shape[0]
        out = np.empty((n, len(self.outputs)))
        clipped = np.clip(xs, self._in_lohi[:, 0], self._in_lohi[:, 1])
        mus = [
            np.stack([ms.membership(clipped[:, i]) for _, ms in v.sets], axis=1)
            for i, v in enumerate(self.inputs)
        ]
        firing = np.ones((n, len(self.rules)))
        for r in range(len(self.rules)):
            for i in range(len(self.inputs)):
                s = self._rule_ante[r, i]
                if s >= 0:
                    firing[:, r] = np.minimum(firing[:, r], mus[i][:, s])
        for o, v in enumerate(self.outputs):
            grid = self._grids[o]
            tabs = [ms.membership(grid) for _, ms in v.sets]
            cuts = np.zeros((n, len(v.sets)))
            for r in range(len(self.rules)):
                t = self._rule_cons[r, o]
                if t >= 0:
                    cuts[:, t] = np.maximum(cuts[:, t], firing[:, r])
            samples = np.arange(grid.size, dtype=np.float64)
            for row in range(n):
                # crossing points: (x, segment + 0.5 to sort them after its first sample, set)
                cx, ckey, cset = [grid], [samples], [np.full(grid.size, -1)]
                for t, tab in enumerate(tabs):
                    w = cuts[row, t]
                    if w <= 0:
                        continue
                    above = tab >= w
                    idx = np.flatnonzero(above[1:] != above[:-1])
                    step = (grid[idx + 1] - grid[idx]) / (tab[idx + 1] - tab[idx])
                    # a corner that rounds onto (or past) a sample stays, in its segment
                    cx.append(np.clip(grid[idx] + (w - tab[idx]) * step, grid[idx], grid[idx + 1]))
                    ckey.append(idx + 0.5)
                    cset.append(np.full(idx.size, t))
                pts, key, owner = np.concatenate(cx), np.concatenate(ckey), np.concatenate(cset)
                order = np.lexsort((pts, key))
                pts, owner = pts[order], owner[order]
                agg = np.zeros_like(pts)
                for t, tab in enumerate(tabs):
                    if cuts[row, t] > 0:
                        y = np.minimum(cuts[row, t], np.interp(pts, grid, tab))
                        # at its own crossing a set is its cut level (interpolating there cancels)
                        y[owner == t] = cuts[row, t]
                        agg = np.maximum(agg, y)
                if agg.max() < _TINY_LEVEL:
                    agg = agg * _TINY_SCALE  # exact; keeps subnormal levels' digits (as the kernel)
                x1, x2, y1, y2 = pts[:-1], pts[1:], agg[:-1], agg[1:]
                area = 0.5 * (x2 - x1) * (y1 + y2)
                if area.sum() <= 0:
                    out[row, o] = v.empty_result
                    continue
                # Trapezoid of heights y1, y2 over [x1, x2]: centroid x1 + h·(y1 + 2 y2) / (3 (y1 + y2)).
                with np.errstate(invalid="ignore", divide="ignore"):
                    centroid = np.where(area > 0, x1 + (x2 - x1) * (y1 + 2 * y2) / (3 * (y1 + y2)), 0.0)
                out[row, o] = float((centroid * area).sum() / area.sum())
        return out

    def __repr__(self) -> str:
        return (f"MamdaniController(inputs={self._in_names}, outputs={self.output_names}, "
                f"rules={len(self.rules)}, resolution={self.resolution})")
