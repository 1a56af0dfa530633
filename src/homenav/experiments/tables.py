"""From raw records to the tables, comparisons and verdicts the report prints.

Everything here is recomputable from ``results.csv`` alone: a table cell is the mean (sd, 95 % CI)
of one metric over the rows of the CSV with that ``table, scope, map, label``; a comparison pairs
two labels' rows by ``seed`` (and ``map``, for the pooled scope). Planner times (``time_ms``) come
from the table's timing jobs (:func:`homenav.experiments.jobs.timing_job`: every planner of the
table timed interleaved on the same query in one process) and are written into the planner rows.

Comparisons: the effect is relative to our baseline mean (``100 · mean(b - a) / mean(a)``); its 95 %
CI is the paired-t CI of the mean difference (Newcombe's interval for 0/1 metrics) on the same
scale; the difference test is the paired t-test (McNemar exact for 0/1 metrics); the equivalence
test is TOST with :func:`homenav.experiments.stats.equivalence_margin_pct`. Holm's adjustment runs
over every test of the report at once (each comparison's difference test and its equivalence
test), then :func:`homenav.experiments.stats.verdict` decides.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from homenav.experiments import paper
from homenav.experiments.configs import Row, map_label
from homenav.experiments.runner import Job
from homenav.experiments.stats import (
    ALPHA,
    Equivalence,
    McNemar,
    PairedTest,
    Summary,
    agreement,
    constant_difference,
    describe,
    equivalence_margin_pct,
    holm,
    mcnemar_exact,
    newcombe_paired_ci,
    paired_ttest,
    relative_pct,
    tost_paired,
    tost_paired_binary,
    verdict,
)

METRICS = {
    "T4": ("time_ms", "expanded", "length_m", "cost_cells", "optimal", "suboptimality"),
    "T5": ("time_ms", "expanded", "length_m", "cost_cells", "optimal", "suboptimality"),
    "T9": ("cost_cells", "length_m", "expanded", "generated", "touched", "time_ms", "efficiency", "optimal"),
    "T6": ("waypoint_switches", "navigation_time_s", "success", "navigation_time_s_all"),
    "T7": ("navigation_time_s", "success", "clearance_mean_m", "navigation_time_s_all"),
    "T10": (
        "waypoint_switches",
        "success",
        "clearance_mean_m",
        "clearance_min_m",
        "tracking_error_m",
        "path_length_m",
        "navigation_time_s",
        "navigation_time_s_all",
    ),
    "T11": (
        "success",
        "clearance_mean_m",
        "clearance_min_m",
        "tracking_error_m",
        "path_length_m",
        "navigation_time_s",
        "waypoint_switches",
        "navigation_time_s_all",
    ),
}
BINARY = ("success", "optimal", "found")
TITLES = {
    "T4": "Table 4: heuristic weight alpha (adaptive JPS, window 5)",
    "T5": "Table 5: density window (adaptive JPS, alpha 0.25)",
    "T6": "Table 6: base look-ahead distance D_b (look-ahead strategy, fixed-weight DWA)",
    "T7": "Table 7: membership-function perturbations (fuzzy DWA, look-ahead D_b 1.2 m)",
    "T9": "Table 9: global planners",
    "T10": "Table 10: waypoint strategies (fixed-weight DWA)",
    "T11": "Table 11: DWA weight policies (look-ahead strategy)",
}


TIMING_KEYS = ("time_ms", "time_ms_a", "time_ms_b")


def timing_index(records: dict[str, dict]) -> dict[tuple, dict]:
    """``(table, scope, map id, seed) -> {"time_ms_a": {label: ms}, "time_ms_b": ..., "time_ms": ...}``
    from the timing jobs in ``records`` (pass 0 gives ``_a``, pass 1 ``_b``; ``time_ms`` is the
    smaller of the two, or the one present)."""
    passes: dict[tuple, dict[int, dict]] = {}
    for rec in records.values():
        if rec.get("kind") == "timing":
            cfg = rec["config"]
            key = (cfg["table"], cfg["scope"], cfg["map"], int(rec["seed"]))
            passes.setdefault(key, {})[int(cfg.get("pass", 0))] = rec["result"]["time_ms"]
    out = {}
    for key, by_pass in passes.items():
        labels = set().union(*(set(v) for v in by_pass.values()))
        entry = {"time_ms": {lab: min(v[lab] for v in by_pass.values() if lab in v) for lab in labels}}
        if 0 in by_pass and 1 in by_pass:
            entry["time_ms_a"], entry["time_ms_b"] = by_pass[0], by_pass[1]
        out[key] = entry
    return out


def row_result(row: Row, seed: int, records: dict[str, dict], timing: dict[tuple, dict]) -> dict | None:
    """The record of ``row`` at ``seed``, with its planner's times from the table's timing jobs."""
    rec = records.get(Job.make(row.kind, row.config, seed).key)
    if rec is None:
        return None
    res = dict(rec["result"])
    if row.kind == "plan":
        tim = timing.get((row.table, row.scope, row.map, seed))
        for k in TIMING_KEYS:
            if tim is not None and row.label in tim.get(k, {}):
                res[k] = tim[k][row.label]
    return res


def samples(rows: list[Row], records: dict[str, dict]) -> dict[tuple, list[dict]]:
    """``(table, scope, map, label) -> [result dict per seed, in seed order]`` (seed added as a key)."""
    timing = timing_index(records)
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        lst = []
        for s in r.seeds:
            res = row_result(r, s, records, timing)
            if res is not None:
                lst.append(_derived({**res, "seed": s}))
        out[(r.table, r.scope, r.map, r.label)] = lst
    return out


#: episode metrics that only mean something for an episode that reached the goal: they are averaged
#: and compared over successful episodes only (the all-episode value stays in ``<name>_all``)
SUCCESS_ONLY = ("navigation_time_s", "path_length_m")


def _derived(res: dict) -> dict:
    if "success" in res and "navigation_time_s" in res:
        for k in SUCCESS_ONLY:
            res[f"{k}_all"] = res.get(k)
            if not res["success"]:
                res[k] = None
    return res


def values(lst: list[dict], metric: str) -> np.ndarray:
    v = [x.get(metric) for x in lst]
    return np.array([float(x) for x in v if x is not None and not (isinstance(x, float) and math.isnan(x))])


@dataclass
class Section:
    table: str
    scope: str
    map: str
    labels: list[str]
    metrics: tuple[str, ...]
    cells: dict[tuple[str, str], Summary] = field(default_factory=dict)

    @property
    def title(self) -> str:
        return TITLES[self.table]


def sections(rows: list[Row], samp: dict[tuple, list[dict]], extra_pooled: bool = True) -> list[Section]:
    """One section per (table, scope, map); plus a pooled-over-maps section for multi-map tables."""
    order: dict[tuple, list[str]] = {}
    for r in rows:
        order.setdefault((r.table, r.scope, r.map), [])
        if r.label not in order[(r.table, r.scope, r.map)]:
            order[(r.table, r.scope, r.map)].append(r.label)
    out = []
    maps_by_table: dict[tuple, list[str]] = {}
    for (t, sc, m), labels in order.items():
        sec = Section(t, sc, map_label(m), labels, METRICS[t])
        for lab in labels:
            lst = samp[(t, sc, m, lab)]
            for met in sec.metrics:
                sec.cells[(lab, met)] = _describe(values(lst, met), met)
        if t == "T7":
            _add_perturbed_pool(sec, [samp[(t, sc, m, lab)] for lab in labels if lab != "nominal"])
        out.append(sec)
        maps_by_table.setdefault((t, sc), []).append(m)
    if extra_pooled:
        for (t, sc), ms in maps_by_table.items():
            if len(ms) < 2:
                continue
            labels = order[(t, sc, ms[0])]
            sec = Section(t, sc, "pooled", labels, METRICS[t])
            for lab in labels:
                pooled = [x for m in ms for x in samp[(t, sc, m, lab)]]
                for met in sec.metrics:
                    sec.cells[(lab, met)] = _describe(values(pooled, met), met)
            out.append(sec)
    return out


PERTURBED_POOL = "perturbed (10 sets)"


def _describe(x: np.ndarray, metric: str) -> Summary:
    """:func:`describe`, with the CI of a 0/1 metric clipped to [0, 1]."""
    s = describe(x)
    if metric in BINARY and s.n >= 2:
        return dataclasses.replace(s, ci_low=max(0.0, s.ci_low), ci_high=min(1.0, s.ci_high))
    return s


def _add_perturbed_pool(sec: Section, lists: list[list[dict]]) -> None:
    pooled = [x for lst in lists for x in lst]
    sec.labels.append(PERTURBED_POOL)
    for met in sec.metrics:
        sec.cells[(PERTURBED_POOL, met)] = _describe(values(pooled, met), met)


@dataclass
class Comparison:
    """One claim in one scope and map: our effect, its tests, and (after Holm) the verdict.

    Effects are in per cent of our baseline mean: ``change_pct`` and its 95 % CI ``ci_pct``;
    ``margin_pct`` is the equivalence margin. ``p_adj`` / ``p_equiv_adj`` are Holm-adjusted over the
    report (set by :func:`comparisons`). ``halves_pct``: for a timing comparison, the change computed
    from each of the two timing passes alone (their difference is the noise).
    """

    claim: paper.Claim
    scope: str
    map: str
    n: int
    base_mean: float
    treat_mean: float
    change_pct: float
    test: PairedTest | McNemar | None
    dz: float
    verdict: str
    note: str = ""
    ci_pct: tuple[float, float] = (math.nan, math.nan)
    margin_pct: float = math.nan
    equiv: Equivalence | None = None
    p_adj: float = math.nan
    p_equiv_adj: float = math.nan
    agrees: str = "–"
    halves_pct: tuple[float, float] | None = None

    @property
    def p(self) -> float:
        return math.nan if self.test is None else self.test.p


def _paired(a_list: list[dict], b_list: list[dict], metric: str) -> tuple[np.ndarray, np.ndarray]:
    """Values of ``metric`` on the seeds both lists have (paired by seed and map)."""
    a = {(x.get("_map", ""), x["seed"]): x.get(metric) for x in a_list}
    b = {(x.get("_map", ""), x["seed"]): x.get(metric) for x in b_list}
    both = [(va, vb) for k, va in a.items() if va is not None and (vb := b.get(k)) is not None]
    return np.array([float(va) for va, _ in both]), np.array([float(vb) for _, vb in both])


def paired_effect(xa: np.ndarray, xb: np.ndarray, binary: bool, margin_pct: float):
    """Our effect of ``b`` against ``a``: ``(change %, CI %, difference test, equivalence test, d_z)``.

    The equivalence margin is ``margin_pct`` of the baseline mean (of the baseline rate for 0/1
    metrics); with a zero baseline there is no relative margin and the equivalence is untested.
    """
    ma = float(xa.mean())
    pt = paired_ttest(xa, xb)
    margin = abs(ma) * margin_pct / 100.0
    if binary:
        test: PairedTest | McNemar = mcnemar_exact(xa, xb)
        lo, hi = newcombe_paired_ci(xa, xb)
        eq = tost_paired_binary(xa, xb, margin) if margin > 0 else None
    else:
        test = pt
        lo, hi = pt.ci_low, pt.ci_high
        if len(xa) < 2:
            lo = hi = math.nan
        eq = tost_paired(xa, xb, margin) if margin > 0 else None
    diff = float(xb.mean() - ma)
    ci = (relative_pct(lo, ma), relative_pct(hi, ma))
    return relative_pct(diff, ma), ci, test, eq, pt.dz


def compare(
    claim: paper.Claim, a_list: list[dict], b_list: list[dict], scope: str, map_name: str
) -> Comparison:
    """Our effect for ``claim`` on paired seeds (verdict ``pending`` until :func:`comparisons`)."""
    xa, xb = _paired(a_list, b_list, claim.metric)
    n = len(xa)
    if n == 0:
        why = "no seed where both reached the goal" if claim.metric in SUCCESS_ONLY else "no paired data"
        return Comparison(claim, scope, map_name, 0, math.nan, math.nan, math.nan, None, math.nan,
                          "untested", why)
    ma, mb = float(xa.mean()), float(xb.mean())
    margin = equivalence_margin_pct(claim.direction, claim.paper_change_pct)
    binary = claim.metric in BINARY
    change, ci, test, eq, dz = paired_effect(xa, xb, binary, margin)
    notes = [test.note] if test.note else []
    if eq is None:
        notes.append("baseline mean 0: no relative equivalence margin")
    if claim.metric in SUCCESS_ONLY:
        notes.append("seeds where both reached the goal")
    halves: tuple[float, float] | None = None
    if claim.metric == "time_ms":
        ha = [_paired(a_list, b_list, k) for k in ("time_ms_a", "time_ms_b")]
        if all(len(x) == n and len(x) > 0 for x, _ in ha):
            (xa1, xb1), (xa2, xb2) = ha  # the two halves' pairs
            halves = (relative_pct(float(xb1.mean() - xa1.mean()), float(xa1.mean())),
                      relative_pct(float(xb2.mean() - xa2.mean()), float(xa2.mean())))
    return Comparison(claim, scope, map_name, n, ma, mb, change, test, dz, "pending", "; ".join(notes),
                      ci, margin, eq, halves_pct=halves)


#: the Holm family of the verdicts of record (the global tables' scopes and the ``paper`` scope)
PRIMARY_FAMILY = "primary"


def family(scope: str) -> str:
    """The Holm family of a comparison in ``scope``: :data:`PRIMARY_FAMILY` for the verdicts of record
    (:data:`homenav.experiments.configs.PRIMARY_SCOPES`), else the scope itself (the ``default``
    configuration, each reading, the SPEC-literal DWA and each sweep condition are families of their
    own, so that adding a reading never weakens the verdicts of record)."""
    from homenav.experiments.configs import PRIMARY_SCOPES

    return PRIMARY_FAMILY if scope in PRIMARY_SCOPES else scope


def apply_holm(comps: list[Comparison], alpha: float = ALPHA) -> None:
    """Holm over every difference test and every equivalence test of each family of ``comps``
    (:func:`family`); then the verdicts."""
    fams: dict[str, list[Comparison]] = {}
    for c in comps:
        fams.setdefault(family(c.scope), []).append(c)
    for members in fams.values():
        raw = [c.p for c in members] + [math.nan if c.equiv is None else c.equiv.p for c in members]
        adj = holm(raw)
        m = len(members)
        for i, c in enumerate(members):
            if c.verdict == "untested" and c.test is None:
                continue
            c.p_adj, c.p_equiv_adj = float(adj[i]), float(adj[m + i])
            c.verdict = verdict(c.claim.direction, c.claim.paper_change_pct, c.change_pct, c.ci_pct,
                                c.p_adj, c.p_equiv_adj, alpha)
            c.agrees = agreement(c.claim.direction, c.verdict)


def holm_family_size(comps: list[Comparison], fam: str | None = PRIMARY_FAMILY) -> int:
    """How many tests Holm's adjustment ran over in family ``fam`` (None: all families together)."""
    sel = [c for c in comps if fam is None or family(c.scope) == fam]
    return sum(1 for c in sel if not math.isnan(c.p)) + sum(
        1 for c in sel if c.equiv is not None and not math.isnan(c.equiv.p))


def _label_mean(lst: list[dict], metric: str) -> float:
    x = values(lst, metric)
    return float(x.mean()) if len(x) else math.nan


def strongest(claim: paper.Claim, candidates: dict[str, list[dict]]) -> str | None:
    """The fixed-weight baseline among ``candidates`` (label -> episodes) that is best on the claim's
    metric in the direction the paper claims the treatment improves it (highest success or
    clearance, lowest time): the hardest one for the treatment to beat. Ties go to the earlier
    label (the paper's classic weights first). None without candidates or for a no-difference claim.
    """
    if claim.direction == 0 or not candidates:
        return None
    scored = [(lab, _label_mean(lst, claim.metric)) for lab, lst in candidates.items()]
    scored = [(lab, m) for lab, m in scored if not math.isnan(m)]
    if not scored:
        return None
    sign = 1.0 if claim.direction < 0 else -1.0  # baseline best = lowest value if the claim lowers it
    order = {lab: i for i, lab in enumerate(candidates)}
    return min(scored, key=lambda t: (sign * t[1], order[t[0]]))[0]


#: claims judged again against the strongest fixed-weight baseline (and shown as headlines)
STRONG_CLAIMS = ("C12", "C13", "C14", "C19", "C20")
STRONG_HEADLINES = ("C12", "C14", "C19", "C20")


def _strong_candidates(claim: paper.Claim, labs_t10: dict, labs_t11: dict) -> dict[str, list[dict]]:
    from homenav.experiments.configs import BASELINE_LABELS, FUSION_LABELS

    if claim.table == "FULL":
        names = ["all-jump-points", *FUSION_LABELS.values()]
        return {lab: labs_t10[lab] for lab in names if lab in labs_t10}
    return {lab: labs_t11[lab] for lab in BASELINE_LABELS.values() if lab in labs_t11}


def _strong_claim(claim: paper.Claim, label: str) -> paper.Claim:
    import dataclasses as dc

    return dc.replace(claim, cid=claim.cid + "s", baseline=label, headline=claim.cid in STRONG_HEADLINES,
                      text=f"{claim.text} -- against the strongest fixed-weight baseline: {label}")


def comparisons(rows: list[Row], samp: dict[tuple, list[dict]]) -> list[Comparison]:
    """Every paper claim in every (scope, map) where both rows ran, plus pooled over maps; verdicts
    after Holm over all of them."""
    by: dict[tuple, dict[str, list[dict]]] = {}
    for (t, sc, m, lab), lst in samp.items():
        tagged = [{**x, "_map": m} for x in lst]
        by.setdefault((t, sc, m), {})[lab] = tagged
    out = []
    for claim in paper.CLAIMS:
        if claim.cid in STRONG_CLAIMS:
            out += _strong_comparisons(claim, by)
        if claim.table == "FULL":
            groups = []
            for (t, sc, m), labs in by.items():
                if (
                    t == "T10"
                    and "all-jump-points" in labs
                    and ("T11", sc, m) in by
                    and "fuzzy" in by[("T11", sc, m)]
                ):
                    groups.append((sc, m, labs["all-jump-points"], by[("T11", sc, m)]["fuzzy"]))
        else:
            groups = [
                (sc, m, labs[claim.baseline], labs[claim.treatment])
                for (t, sc, m), labs in by.items()
                if t == claim.table and claim.baseline in labs and claim.treatment in labs
            ]
        scopes: dict[str, list] = {}
        for sc, m, a, b in groups:
            out.append(compare(claim, a, b, sc, map_label(m)))
            scopes.setdefault(sc, []).append((a, b))
        for sc, pairs in scopes.items():
            if len(pairs) > 1:
                a = [x for p in pairs for x in p[0]]
                b = [x for p in pairs for x in p[1]]
                out.append(compare(claim, a, b, sc, "pooled"))
    apply_holm(out)
    return out


def _strong_comparisons(claim: paper.Claim, by: dict) -> list[Comparison]:
    """``claim`` against the strongest fixed-weight baseline of each (scope, map) that has more than
    the classic one, and pooled over the maps of a scope (the strongest by the pooled means)."""
    out = []
    per_scope: dict[str, list[tuple[dict, list[dict]]]] = {}
    for (t, sc, m), labs in by.items():
        if t != "T11" or "fuzzy" not in labs:
            continue
        t10 = by.get(("T10", sc, m), {})
        cands = _strong_candidates(claim, t10, labs)
        if len(cands) < 2:
            continue
        lab = strongest(claim, cands)
        if lab is None:
            continue
        out.append(compare(_strong_claim(claim, lab), cands[lab], labs["fuzzy"], sc, map_label(m)))
        per_scope.setdefault(sc, []).append((cands, labs["fuzzy"]))
    for sc, items in per_scope.items():
        if len(items) < 2:
            continue
        common = [lab for lab in items[0][0] if all(lab in c for c, _ in items)]
        pooled = {lab: [x for c, _ in items for x in c[lab]] for lab in common}
        lab = strongest(claim, pooled)
        if lab is not None:
            treat = [x for _, f in items for x in f]
            out.append(compare(_strong_claim(claim, lab), pooled[lab], treat, sc, "pooled"))
    return out


def _mean(x: np.ndarray) -> float:
    return float(x.mean()) if len(x) else math.nan


#: the paper's robustness tolerances for Table 7 (its text: "no more than 3 %" of the nominal
#: navigation time, "no more than three percentage points" of success)
ROBUST_TIME_PCT = 3.0
ROBUST_SUCCESS_PP = 3.0


@dataclass
class SetCheck:
    """One perturbed set against the nominal controller, paired by seed.

    ``time_*``: navigation time on seeds where both arrived, in per cent of the nominal mean;
    ``success_*``: success difference in percentage points. ``*_equiv_p``: TOST within the paper's
    tolerance; ``*_outside_p``: the test that the deviation exceeds it (two-sided, Holm-adjusted over
    the sets by :func:`robustness`). ``status``: ``within``, ``outside`` or ``undecided``.
    """

    label: str
    n_time: int
    time_pct: float
    time_ci_pct: tuple[float, float]
    time_equiv_p: float
    time_outside_p: float
    n_success: int
    success_pp: float
    success_ci_pp: tuple[float, float]
    success_equiv_p: float
    success_outside_p: float
    status: str = ""


@dataclass
class Robustness:
    """Table 7's robustness statement judged by tests on every perturbed set.

    ``verdict``: **holds** if every set is shown within both tolerances (each TOST at α; a claim
    about *every* set is an intersection-union test, which needs no multiplicity adjustment);
    **does not hold** if some set is shown outside a tolerance (Holm over the sets' tests);
    **inconclusive** otherwise.
    """

    sets: list[SetCheck]
    verdict: str
    n_nominal: int
    note: str = ""
    time_margin_pct: float = ROBUST_TIME_PCT
    success_margin_pp: float = ROBUST_SUCCESS_PP

    @property
    def max_time_dev_pct(self) -> float:
        finite = [abs(c.time_pct) for c in self.sets if not math.isnan(c.time_pct)]
        return max(finite) if finite else math.nan

    @property
    def max_success_dev_pp(self) -> float:
        finite = [abs(c.success_pp) for c in self.sets if not math.isnan(c.success_pp)]
        return max(finite) if finite else math.nan


def _outside_p_t(xa: np.ndarray, xb: np.ndarray, margin: float) -> float:
    """Two-sided p of "the mean difference lies beyond ±margin" (paired t, one-sided per side x 2)."""
    from scipy import stats as st

    if len(xa) < 2 or margin <= 0:
        return math.nan
    d = xb - xa
    if constant_difference(d, xa, xb):
        return 0.0 if abs(float(d.mean())) > margin else 1.0
    hi = float(st.ttest_rel(xb - margin, xa, alternative="greater").pvalue)
    lo = float(st.ttest_rel(xb + margin, xa, alternative="less").pvalue)
    return min(1.0, 2.0 * min(hi, lo))


def _outside_p_binary(xa: np.ndarray, xb: np.ndarray, margin: float) -> float:
    """Two-sided p of "the success difference lies beyond ±margin" by the Newcombe interval."""
    from homenav.experiments.stats import ci_and_p, newcombe_interval_at, pair_counts

    if len(xa) < 2:
        return math.nan
    counts = pair_counts(xa.astype(bool), xb.astype(bool))

    def at(conf):
        return newcombe_interval_at(counts, conf)

    hi = ci_and_p(at, lambda ci: ci[0] > margin)
    lo = ci_and_p(at, lambda ci: ci[1] < -margin)
    return min(1.0, 2.0 * min(hi, lo))


def robustness(samp: dict[tuple, list[dict]], map_id: str = "home", alpha: float = ALPHA,
               scope: str = "paper") -> Robustness | None:
    """Table 7's statement on the perturbed sets of ``map_id`` in ``scope`` (a navigation
    configuration's scope; None if the table did not run there)."""
    nominal = samp.get(("T7", scope, map_id, "nominal"))
    if not nominal:
        return None
    nom = [{**x, "_map": map_id} for x in nominal]
    checks = []
    for (t, sc, m, lab), lst in samp.items():
        if t != "T7" or sc != scope or m != map_id or lab == "nominal" or not lst:
            continue
        other = [{**x, "_map": map_id} for x in lst]
        ta, tb = _paired(nom, other, "navigation_time_s")
        sa, sb = _paired(nom, other, "success")
        if len(ta):
            base = float(ta.mean())
            tm = ROBUST_TIME_PCT / 100.0 * base
            pt = paired_ttest(ta, tb)
            t_pct = relative_pct(float(tb.mean() - base), base)
            t_ci = (relative_pct(pt.ci_low, base), relative_pct(pt.ci_high, base))
            t_eq = tost_paired(ta, tb, tm).p if tm > 0 else math.nan
            t_out = _outside_p_t(ta, tb, tm)
        else:
            t_pct, t_ci, t_eq, t_out = math.nan, (math.nan, math.nan), math.nan, math.nan
        sm = ROBUST_SUCCESS_PP / 100.0
        if len(sa):
            s_pp = 100.0 * float(sb.mean() - sa.mean())
            lo, hi = newcombe_paired_ci(sa, sb)
            s_ci = (100.0 * lo, 100.0 * hi)
            s_eq = tost_paired_binary(sa, sb, sm).p
            s_out = _outside_p_binary(sa, sb, sm)
        else:
            s_pp, s_ci, s_eq, s_out = math.nan, (math.nan, math.nan), math.nan, math.nan
        checks.append(SetCheck(lab, len(ta), t_pct, t_ci, t_eq, t_out, len(sa), s_pp, s_ci, s_eq, s_out))
    if not checks:
        return None
    outs = holm([c.time_outside_p for c in checks] + [c.success_outside_p for c in checks])
    k = len(checks)
    for i, c in enumerate(checks):
        within = c.time_equiv_p < alpha and c.success_equiv_p < alpha
        outside = outs[i] < alpha or outs[k + i] < alpha
        c.time_outside_p, c.success_outside_p = float(outs[i]), float(outs[k + i])
        c.status = "outside" if outside else ("within" if within else "undecided")
    if all(c.status == "within" for c in checks):
        v = "holds"
    elif any(c.status == "outside" for c in checks):
        v = "does not hold"
    else:
        v = "inconclusive"
    one = 100.0 / len(nominal)
    note = (f"With {len(nominal)} episodes per set one episode is {fmt_pp(one)} success points; times are "
            "paired over the seeds where both the nominal and the perturbed controller arrived.")
    return Robustness(checks, v, len(nominal), note)


def fmt_pp(x: float) -> str:
    return f"{x:.3g}"
