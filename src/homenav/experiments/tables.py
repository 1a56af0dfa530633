"""From raw records to the tables, comparisons and verdicts the report prints.

Everything here is recomputable from ``results.csv`` alone: a table cell is the mean (sd, 95 % CI)
of one metric over the rows of the CSV with that ``table, scope, map, label``; a comparison pairs
two labels' rows by ``seed`` (and ``map``, for the pooled scope).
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
    McNemar,
    PairedTest,
    Summary,
    describe,
    mcnemar_exact,
    paired_ttest,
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


def samples(rows: list[Row], records: dict[str, dict]) -> dict[tuple, list[dict]]:
    """``(table, scope, map, label) -> [result dict per seed, in seed order]`` (seed added as a key)."""
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        lst = []
        for s in r.seeds:
            rec = records.get(Job.make(r.kind, r.config, s).key)
            if rec is not None:
                lst.append(_derived({**rec["result"], "seed": s}))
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


def _paired(a_list: list[dict], b_list: list[dict], metric: str) -> tuple[np.ndarray, np.ndarray]:
    """Values of ``metric`` on the seeds both lists have (paired by seed and map)."""
    a = {(x.get("_map", ""), x["seed"]): x.get(metric) for x in a_list}
    b = {(x.get("_map", ""), x["seed"]): x.get(metric) for x in b_list}
    keys = [k for k in a if k in b and a[k] is not None and b[k] is not None]
    return np.array([float(a[k]) for k in keys]), np.array([float(b[k]) for k in keys])


def compare(
    claim: paper.Claim, a_list: list[dict], b_list: list[dict], scope: str, map_name: str
) -> Comparison:
    xa, xb = _paired(a_list, b_list, claim.metric)
    n = len(xa)
    if n == 0:
        why = "no seed where both reached the goal" if claim.metric in SUCCESS_ONLY else "no paired data"
        return Comparison(
            claim,
            scope,
            map_name,
            0,
            math.nan,
            math.nan,
            math.nan,
            None,
            math.nan,
            "untested",
            why,
        )
    ma, mb = float(xa.mean()), float(xb.mean())
    change = paper.pct_change(ma, mb)
    pt = paired_ttest(xa, xb)
    if claim.metric in BINARY:
        test: PairedTest | McNemar = mcnemar_exact(xa, xb)
        note = test.note
    else:
        test = pt
        note = pt.note
    v = verdict(claim.direction, test, mb - ma)
    if claim.metric in SUCCESS_ONLY:
        note = "; ".join(x for x in (note, "seeds where both reached the goal") if x)
    return Comparison(claim, scope, map_name, n, ma, mb, change, test, pt.dz, v, note)


def comparisons(rows: list[Row], samp: dict[tuple, list[dict]]) -> list[Comparison]:
    """Every paper claim in every (scope, map) where both rows ran, plus pooled over maps."""
    by: dict[tuple, dict[str, list[dict]]] = {}
    for (t, sc, m, lab), lst in samp.items():
        tagged = [{**x, "_map": m} for x in lst]
        by.setdefault((t, sc, m), {})[lab] = tagged
    out = []
    for claim in paper.CLAIMS:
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
    return out


def _mean(x: np.ndarray) -> float:
    return float(x.mean()) if len(x) else math.nan


#: fewest arrivals per set for Table 7's time deviation to be judged (a mean of 2 arrivals is noise)
MIN_ARRIVALS = 10


@dataclass
class Robustness:
    """Table 7's robustness statement: every perturbed set within 3 % time and 3 points success.

    Time deviations (over successful episodes) are judged only where the nominal set and every
    perturbed set have at least :data:`MIN_ARRIVALS` arrivals; otherwise the verdict rests on
    success alone and ``note`` says so.
    """

    max_time_dev_pct: float
    max_success_dev_pp: float
    per_set: list[tuple[str, float, float]]
    verdict: str
    note: str = ""


def robustness(samp: dict[tuple, list[dict]], map_id: str = "home") -> Robustness | None:
    nominal = samp.get(("T7", "episodes", map_id, "nominal"))
    if not nominal:
        return None
    t0 = _mean(values(nominal, "navigation_time_s"))
    s0 = _mean(values(nominal, "success"))
    per = []
    arrivals = [len(values(nominal, "navigation_time_s"))]
    for (t, _sc, m, lab), lst in samp.items():
        if t == "T7" and m == map_id and lab != "nominal" and lst:
            dt = paper.pct_change(t0, _mean(values(lst, "navigation_time_s")))
            ds = 100.0 * (_mean(values(lst, "success")) - s0)
            per.append((lab, float(dt), float(ds)))
            arrivals.append(len(values(lst, "navigation_time_s")))
    if not per:
        return None
    ms = max(abs(x[2]) for x in per)
    ok_s = ms <= 3.0
    one = 100.0 / len(nominal)
    note = f"With {len(nominal)} episodes per set one episode is {fmt_pp(one)} success points."
    if min(arrivals) < MIN_ARRIVALS or math.isnan(t0):
        finite = [abs(x[1]) for x in per if not math.isnan(x[1])]
        mt = max(finite) if finite else math.nan
        note = (f"Times not judged: the fewest arrivals in a set is {min(arrivals)} (< {MIN_ARRIVALS}); "
                f"the verdict rests on success alone. " + note)
        return Robustness(mt, ms, per, "holds (success only)" if ok_s else "does not hold (success)", note)
    mt = max(abs(x[1]) for x in per)
    ok_t = mt <= 3.0
    v = "holds" if ok_t and ok_s else ("partly" if ok_t or ok_s else "does not hold")
    return Robustness(mt, ms, per, v, note)


def fmt_pp(x: float) -> str:
    return f"{x:.3g}"
