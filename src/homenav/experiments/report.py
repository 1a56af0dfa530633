"""The reproduction report: ``results.csv``, ``report.md`` and a self-contained ``report.html``.

For every table our numbers (mean ± sd, 95 % CI, n) sit beside the paper's (from
:mod:`homenav.experiments.paper`, always labelled as the paper's, and only where the paper's
experiment is the one in the section: its home map, its fixed query or its episodes); then every
claim of the paper with our change and its CI, the paired tests, the equivalence test, Holm's
adjustment and the verdict by the rule printed in the report (:func:`homenav.experiments.stats.verdict`);
how the planner times were measured and how much they move between the two halves of the timing
rounds; Table 7's statement judged by tests; the figures, with the rule that picked each
episode; how our setup differs; and how to recompute every number from the CSV. Verdicts come
from the statistics alone; nothing is adjusted toward the paper.
"""

from __future__ import annotations

import base64
import csv
import html
import json
import math
import os
import re
from pathlib import Path

from homenav.experiments import paper
from homenav.experiments.configs import SPEC_DWA_SCOPE, Row, is_sweep_scope, map_label
from homenav.experiments.runner import canonical
from homenav.experiments.stats import (
    ALPHA,
    EQUIVALENCE_MARGIN_PCT,
    EQUIVALENCE_PAPER_FRACTION,
    McNemar,
    Summary,
)
from homenav.experiments.tables import (
    PERTURBED_POOL,
    ROBUST_SUCCESS_PP,
    ROBUST_TIME_PCT,
    Comparison,
    comparisons,
    family,
    holm_family_size,
    robustness,
    row_result,
    samples,
    sections,
    timing_index,
)
from homenav.experiments.text import fmt, unwrap
from homenav.fileio import atomic_open, atomic_write_text

ID_COLUMNS = ("table", "scope", "map", "label", "kind", "seed", "config")
#: the paper's own map: its numbers are shown beside ours only in sections on this map
PAPER_MAP = "home"


def write_csv(path: Path, rows: list[Row], records: dict[str, dict]) -> int:
    """One line per (table, scope, map, label, seed): the configuration, the seed and every result
    (a planner row's ``time_ms`` from its table's timing job)."""
    cols: list[str] = []
    lines = []
    timing = timing_index(records)
    for r in rows:
        for s in r.seeds:
            result = row_result(r, s, records, timing)
            if result is None:
                continue
            # a result key equal to an id column (an episode's own "seed") gets a prefix, not a clash
            res = {(f"result_{k}" if k in ID_COLUMNS else k): v for k, v in result.items()}
            for k in res:
                if k not in cols:
                    cols.append(k)
            lines.append(
                (
                    {
                        "table": r.table,
                        "scope": r.scope,
                        "map": map_label(r.map),
                        "label": r.label,
                        "kind": r.kind,
                        "seed": s,
                        "config": canonical(r.config),
                    },
                    res,
                )
            )
    with atomic_open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([*ID_COLUMNS, *cols])
        for ids, res in lines:
            w.writerow([ids[c] for c in ID_COLUMNS] + [_csv_value(res.get(c)) for c in cols])
    return len(lines)


def _csv_value(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, float):
        return repr(v)
    return v


def _cell(s: Summary, full_n: int | None = None) -> str:
    """``mean ± sd``; ``(n = k)`` added where the cell has fewer values than the table's rows (a
    success-only metric), so a mean of 3 arrivals is not read as one of 50 episodes."""
    if s.n == 0:
        return "–"
    few = f" (n = {s.n})" if full_n is not None and s.n < full_n else ""
    if s.n == 1 or math.isnan(s.sd):
        return fmt(s.mean) + few
    return f"{fmt(s.mean)} ± {fmt(s.sd)}{few}"


def _p(p: float) -> str:
    if p is None or math.isnan(p):
        return "–"
    return "< 1e-4" if p < 1e-4 else f"{p:.4f}"


def _peq(p: float) -> str:
    """``= 0.0123`` / ``< 1e-4`` / ``= –``: a p-value after a name."""
    text = _p(p)
    return text if text.startswith("<") else f"= {text}"


def is_nav_scope(scope: str) -> bool:
    """Whether ``scope`` holds navigation episodes of the main tables (a configuration, a reading,
    the SPEC-literal DWA), not a search scope or a sweep condition."""
    return scope not in ("fixed", "pairs") and not is_sweep_scope(scope)


def paper_applies(sec) -> bool:
    """Whether the paper's numbers describe the experiment of section ``sec``: the paper's map, and
    its fixed query (Tables 4, 5, 9) or its episodes (Tables 6, 7, 10, 11, in every configuration
    and reading: the paper's numbers stand beside each, labelled as the paper's)."""
    return sec.map == PAPER_MAP and (sec.scope == "fixed" or is_nav_scope(sec.scope))


def _paper_row(sec, label: str) -> dict:
    if not paper_applies(sec):
        return {}
    if sec.table == "T9" and label == "astar (octile)":
        return {}
    if sec.table == "T7" and label not in ("nominal", PERTURBED_POOL):
        return {}
    return paper.TABLES[sec.table].get(label, {})


def _table_md(sec) -> list[str]:
    out = []
    metric_cols = list(sec.metrics)
    with_paper = {m for m in metric_cols if any(m in _paper_row(sec, lab) for lab in sec.labels)}
    head = ["configuration"]
    for m in metric_cols:
        head.append(f"{m} (ours)")
        if m in with_paper:
            head.append(f"{m} (paper)")
    out.append("| " + " | ".join(head) + " |")
    out.append("|" + "---|" * len(head))
    # the pooled perturbed row of Table 7 holds every set's episodes: not the table's n
    own = [lab for lab in sec.labels if lab != PERTURBED_POOL]
    full_n = max((sec.cells[(lab, m)].n for lab in own for m in metric_cols), default=0)
    for lab in sec.labels:
        row = [lab]
        pr = _paper_row(sec, lab)
        row_n = max(sec.cells[(lab, m)].n for m in metric_cols)
        for m in metric_cols:
            own_n = row_n if row_n < full_n or lab == PERTURBED_POOL else full_n
            row.append(_cell(sec.cells[(lab, m)], own_n))
            if m in with_paper:
                row.append(fmt(float(pr[m])) if m in pr else "")
        out.append("| " + " | ".join(row) + " |")
    cis = []
    for lab in sec.labels:
        parts = []
        for m in metric_cols:
            s = sec.cells[(lab, m)]
            if s.n >= 2 and not math.isnan(s.ci_low):
                parts.append(f"{m} [{fmt(s.ci_low)}, {fmt(s.ci_high)}]")
        if parts:
            cis.append(f"{lab}: " + "; ".join(parts))
    out.append("")
    ns = sorted({sec.cells[(lab, m)].n for lab in own for m in metric_cols})
    few = " (cells with fewer say so: success-only metrics average the arrivals)" if len(ns) > 1 else ""
    pool = ""
    if PERTURBED_POOL in sec.labels:
        pn = max(sec.cells[(PERTURBED_POOL, m)].n for m in metric_cols)
        pool = f"; the row *{PERTURBED_POOL}* pools every set's episodes ({pn})"
    unit = {"fixed": "timing repeats of the one query", "pairs": "query pairs"}.get(sec.scope, "episodes")
    out.append(f"n per cell: {full_n} {unit}{pool}{few}. 95 % confidence intervals (t-based):")
    if with_paper:
        out.insert(0, "")
        out.insert(0, "Columns *(paper)*: the paper's numbers for its own home map (SPEC §8), not ours.")
    elif sec.map == PAPER_MAP and sec.scope == "pairs":
        out.insert(0, "")
        out.insert(0, "The paper has no random-pair experiment; its numbers stand beside the fixed-query "
                   "section.")
    out.append("")
    out += [f"- {c}" for c in cis]
    return out


def outcome_counts(lst: list[dict]) -> dict[str, int]:
    """How episodes ended: reached, hit a moving obstacle, hit a wall, timed out, no path."""
    out = {"reached": 0, "hit a moving obstacle": 0, "hit a wall": 0, "timed out": 0, "no path": 0}
    for x in lst:
        o = x.get("outcome")
        if o == "reached":
            out["reached"] += 1
        elif o == "collision":
            moving = "moving obstacle" in str(x.get("reason", ""))
            out["hit a moving obstacle" if moving else "hit a wall"] += 1
        elif o == "timeout":
            out["timed out"] += 1
        elif o is not None:
            out["no path"] += 1
    return out


def _outcomes_md(sec, samp: dict[tuple, list[dict]]) -> list[str]:
    if sec.scope == "fixed" or sec.scope == "pairs":
        return []
    parts = []
    for lab in sec.labels:
        lst = [x for (t, sc, m, la), v in samp.items()
               if t == sec.table and sc == sec.scope and la == lab and sec.map in ("pooled", map_label(m))
               for x in v]
        if not lst:
            continue
        c = outcome_counts(lst)
        parts.append(f"{lab}: " + ", ".join(f"{v} {k}" for k, v in c.items() if v))
    if not parts:
        return []
    return ["", "Episode outcomes: " + "; ".join(parts) + "."]


def scope_text(scope: str, where: str = "the map's") -> str:
    """What a scope is, in words: the configuration and the reading its numbers come from."""
    from homenav.experiments.configs import READINGS

    for r in READINGS:
        if scope == r.scope:
            return (f"configuration **paper**, reading **{r.name}** ({r.axis}: {r.text}; SPEC's reading "
                    f"is {r.spec}), episodes paired by seed")
    if is_sweep_scope(scope):
        return f"sweep condition **{scope[len('sweep:'):]}**, configuration paper, SPEC's readings"
    return {
        "fixed": f"{where} fixed start/goal; seeds are timing repeats of one query",
        "pairs": "seeded random start/goal pairs, paired across configurations by pair",
        "paper": "configuration **paper** (the paper's method, SPEC's readings; the verdicts of record), "
        "episodes paired by seed",
        "default": "configuration **default** (everything that makes the robot arrive, SPEC's readings; "
        "beside the verdicts, not judged), episodes paired by seed",
        SPEC_DWA_SCOPE: "configuration paper with the **SPEC-literal DWA** (the `spec` pipeline), episodes "
        "on the same seeds",
    }.get(scope, scope)


def section_heading(sec) -> str:
    """The heading of a table section: the table, the map, the configuration/reading and the seeds."""
    where = "each map's" if sec.map == "pooled" else f"the {sec.map} map's"
    return f"### {sec.title} — map {sec.map}, {scope_text(sec.scope, where)}"


def _ci_text(c: Comparison) -> str:
    lo, hi = c.ci_pct
    return f"{fmt(c.change_pct)} % [{fmt(lo)}, {fmt(hi)}]"


def _cmp_row(c: Comparison) -> str:
    cl = c.claim
    if isinstance(c.test, McNemar):
        test = (f"McNemar exact p {_peq(c.test.p)}, Holm {_peq(c.p_adj)} "
                f"(discordant {c.test.n10}↓/{c.test.n01}↑)")
    elif c.test is not None:
        test = f"paired t = {fmt(c.test.t)}, p {_peq(c.test.p)}, Holm {_peq(c.p_adj)}"
    else:
        test = "–"
    eq = "–" if c.equiv is None else f"p {_peq(c.equiv.p)}, Holm {_peq(c.p_equiv_adj)}"
    pp = "" if cl.paper_p is None else f", p = {cl.paper_p:g}"
    note = f" ({c.note})" if c.note else ""
    means = f"{fmt(c.base_mean)} → {fmt(c.treat_mean)}"
    return (
        f"| {cl.cid} | {cl.text} | {c.scope} / {c.map} | {cl.metric} | {means}"
        f" | {_ci_text(c)} | {cl.paper_change_pct:+.2f} %{pp} | ±{fmt(c.margin_pct)} % | {test} | {eq}"
        f" | {fmt(c.dz)} | {c.n} | **{c.verdict}**{note} | {c.agrees} |"
    )


def verdict_rule_md(n_tests: int) -> list[str]:
    """The verdict rule, as the report prints it (the numbers come from homenav.experiments.stats)."""
    frac = f"{EQUIVALENCE_PAPER_FRACTION:g}"
    return unwrap(f"""
Verdict rule (α = {ALPHA:g}, applied in this order). Our effect is the change of the treatment
  against the baseline in per cent of our baseline mean, paired by seed; its 95 % CI is the paired-t
  CI of the mean difference (Newcombe's paired score interval for success and other 0/1 metrics) on
  the same scale. The difference test is the paper's paired t-test (scipy.stats.ttest_rel; McNemar's
  exact test for 0/1 metrics); the equivalence test is TOST (two one-sided paired t-tests; for 0/1
  metrics the Newcombe interval) with margin ±{EQUIVALENCE_MARGIN_PCT:g} % of our baseline mean, or
  ±{frac} × the paper's change where that is smaller, so that *no effect* always excludes the
  paper's effect (±{EQUIVALENCE_MARGIN_PCT:g} % for the paper's "no difference" claims). Holm's
  step-down adjustment runs over each family of tests at once (each comparison's difference test
  and its equivalence test): the verdicts of record (the search scopes and configuration paper with
  SPEC's readings: {n_tests} tests) are one family; configuration default, each other reading, the
  SPEC-literal DWA and each sweep condition are families of their own, so that reporting more
  readings never weakens the verdicts of record. The verdict uses the adjusted p-values.

1. **no effect**: equivalence shown (a difference may also be significant; it is then inside the
  margin).
2. If the difference is significant: **opposite** if our effect has the other sign than the paper's;
  **reproduces** if the paper's change lies inside our 95 % CI; **same direction, smaller** if our
  whole CI lies between 0 and the paper's change; **same direction, larger** if it lies beyond it.
  For a claim that there is no difference, a significant difference is **differs**.
3. Otherwise **inconclusive**: neither a difference nor equivalence is shown (too few or too noisy
  pairs). A non-significant difference never counts as "no difference".

*agrees*: **yes** (reproduces, or no effect for a no-difference claim), **direction only** (same
  direction, smaller or larger), **no** (no effect for a claimed change, opposite, differs), – (inconclusive).
  On the fixed query the search is deterministic: node counts are identical in every repeat, the CI
  is a point and the tests decide exactly.
""")


def timing_md(comps: list[Comparison]) -> list[str]:
    """How planner times were measured, and the noise: each timing comparison's change from each
    of the two timing passes alone."""
    tc = [(c, c.halves_pct) for c in comps if c.halves_pct is not None]
    L = ["## Timing: how the planner times were measured, and their noise", ""]
    L += unwrap("""
Every planner of a table (4, 5, 9) is timed in one job per query (per seed), in one process:
  after two warm-up calls each, the planners run in interleaved rounds, in the table's order on
  even rounds and in reverse on odd ones (ABC CBA ABC ...), so a drift of the machine's speed falls
  alike on all of them. A call's time is the thread CPU time of the search proper
  (`PlanResult.cpu_time_s`, which excludes the time the thread is descheduled); a planner's time in
  a job is its minimum over the rounds, since noise only adds time. Every timing job runs twice, in
  two passes scheduled apart (the first before the episodes, the second after them, possibly in
  another worker process); `time_ms` is the smaller of the two. The table below gives each timing
  comparison's change computed from each pass alone and their difference: the noise of our timing
  between two repeated measurements. Node counts are recorded by the separate planner jobs (they do
  not depend on timing).
""")
    if not tc:
        return L
    diffs = [abs(h[0] - h[1]) for _, h in tc]
    L += ["", "| id | scope / map | change, both passes | pass 1 | pass 2 | difference (points) |",
          "|---|---|---|---|---|---|"]
    for (c, (a, b)), d in zip(tc, diffs, strict=True):
        L.append(f"| {c.claim.cid} | {c.scope} / {c.map} | {fmt(c.change_pct)} % | {fmt(a)} % | {fmt(b)} % "
                 f"| {fmt(d)} |")
    L += ["", f"Largest pass-to-pass difference: {fmt(max(diffs))} percentage points (median "
          f"{fmt(sorted(diffs)[len(diffs) // 2])}). A timing verdict whose CI ends closer than that to "
          "an equivalence margin, to zero or to the paper's change could go the other way on a rerun."]
    return L


def robustness_md(rb, scope: str = "paper") -> list[str]:
    judged = "the verdict of record" if scope == "paper" else "beside the verdict of record, not judged"
    L = ["", f"### Table 7 robustness statement — configuration {scope} ({judged})", ""]
    L += unwrap(f"""
The paper: under every perturbed set the navigation time deviates from the nominal controller's
  by no more than {ROBUST_TIME_PCT:g} % and the success rate by no more than {ROBUST_SUCCESS_PP:g}
  percentage points. Judged here by tests on every set, paired by seed with the nominal controller:
  a set is *within* if TOST shows its time within ±{ROBUST_TIME_PCT:g} % of the nominal mean and its
  success within ±{ROBUST_SUCCESS_PP:g} points (Newcombe interval); *outside* if a test shows a
  deviation beyond a tolerance (Holm over the sets' tests); *undecided* otherwise. The statement
  **holds** if every set is within (a claim about every set is an intersection-union test: each
  TOST at α = {ALPHA:g}, no adjustment needed), **does not hold** if some set is outside, and is
  **inconclusive** otherwise. Point estimates alone decide nothing.
""")
    L += ["", f"Verdict: **{rb.verdict}** (largest deviations by point estimate: time "
          f"{fmt(rb.max_time_dev_pct)} %, success {fmt(rb.max_success_dev_pp)} points). {rb.note}", "",
          "| set | time change % [95 % CI] (n) | time TOST p | success change, points [95 % CI] (n) "
          "| success TOST p | outside p (Holm): time / success | status |",
          "|---|---|---|---|---|---|---|"]
    for c in rb.sets:
        L.append(
            f"| {c.label} | {fmt(c.time_pct)} [{fmt(c.time_ci_pct[0])}, {fmt(c.time_ci_pct[1])}] "
            f"({c.n_time}) "
            f"| {_p(c.time_equiv_p)} | {fmt(c.success_pp)} [{fmt(c.success_ci_pp[0])}, "
            f"{fmt(c.success_ci_pp[1])}] ({c.n_success}) | {_p(c.success_equiv_p)} "
            f"| {_p(c.time_outside_p)} / {_p(c.success_outside_p)} | {c.status} |"
        )
    return L


def _config_of(scope: str) -> str:
    """The navigation configuration a scope's numbers come from ("search" for the global tables)."""
    if scope in ("fixed", "pairs"):
        return "– (search)"
    if scope.startswith("default"):
        return "default"
    return "paper"


def _headline_rows(heads: list[Comparison]) -> list[str]:
    L = ["| claim | configuration | scope / map | ours: change [95 % CI] (baseline → treatment) "
         "| paper (its home map) | verdict | agrees |", "|---|---|---|---|---|---|---|"]
    for c in heads:
        ours = f"{_ci_text(c)} ({fmt(c.base_mean)} → {fmt(c.treat_mean)})" if c.n else f"– ({c.note})"
        L.append(
            f"| {c.claim.text} ({c.claim.metric}) | {_config_of(c.scope)} | {c.scope} / {c.map} | {ours} "
            f"| {c.claim.paper_change_pct:+.2f} % | **{c.verdict}** | {c.agrees} |"
        )
    return L


def build_markdown(
    rows: list[Row],
    records: dict[str, dict],
    options: dict,
    figures: dict[str, Path],
    timing: dict | None = None,
    captions: dict[str, str] | None = None,
    baselines=None,
    sweep=None,
    sweep_figures: dict[str, Path] | None = None,
) -> str:
    """The report's markdown (module docstring); ``baselines`` / ``sweep`` add their sections."""
    from homenav.experiments import readings_report, sweeps
    from homenav.experiments.tables import PRIMARY_FAMILY, family

    samp = samples(rows, records)
    main_rows = [r for r in rows if not is_sweep_scope(r.scope)]
    secs = sections(main_rows, samp)
    all_comps = comparisons(rows, samp)
    comps = [c for c in all_comps if not is_sweep_scope(c.scope)]
    L: list[str] = []
    L.append("# homenav reproduction of Li et al. (Sensors 2026, 26, 3300)")
    L.append("")
    L.append(
        "Our numbers are measured by homenav; the paper's (SPEC §8) stand beside them in columns "
        "marked *(paper)*, only in sections that repeat the paper's experiment on its map (the home "
        "map; ours, since the paper's is not published). Nothing was tuned toward the paper. The "
        "paper's times are MATLAB milliseconds; ours are compiled (numba) milliseconds of thread CPU "
        "time: compare ratios, not absolute times."
    )
    L.append("")
    L += unwrap("""
Every navigation number says which **configuration** it comes from: **paper** (the paper's method
  with only the DWA departures it needs to run at all; the verdicts of record are judged on it) or
  **default** (everything that makes the robot arrive; shown beside, not judged), and which
  **reading** of the paper's open points (SPEC's unless the scope says `paper/<reading>`). See
  *Configurations*, *Readings* and *Strong baselines* below.
""")
    L.append("")
    L.append(f"Options: `{canonical(options)}`.")
    if timing:
        L.append(
            f"Run: {timing.get('jobs_run', 0)} jobs run now, {timing.get('jobs_skipped', 0)} taken from "
            f"earlier results; wall time {timing.get('wall_s', 0):.1f} s."
        )
    L.append("")
    heads = [c for c in comps if c.claim.headline and family(c.scope) == PRIMARY_FAMILY]
    if heads:
        L.append("## Headline claims, computed from our results")
        L.append("")
        L.append("Verdicts of record: configuration paper, SPEC's readings, by the rule under *Every "
                 "comparison the paper makes* (Holm-adjusted over the verdicts of record). A claim marked "
                 "*against the strongest fixed-weight baseline* is judged against whichever of the classic, "
                 "tuned and fuzzy-mean fixed weights does best on its metric here (*Strong baselines*).")
        L.append("")
        L += _headline_rows(heads)
        L.append("")
        beside = [c for c in comps if c.claim.headline and family(c.scope) != PRIMARY_FAMILY
                  and c.map == heads[0].map]
        if beside:
            L.append("The same headline claims under the other configuration and readings (each scope its "
                     "own Holm family; for comparison, not the verdicts of record):")
            L.append("")
            L += _headline_rows(beside)
            L.append("")
    L += readings_report.configurations_md()
    L.append("## Tables")
    for sec in secs:
        L.append("")
        L.append(section_heading(sec))
        L.append("")
        L += _table_md(sec)
        L += _outcomes_md(sec, samp)
    for scope in ("paper", "default"):
        rb = robustness(samp, scope=scope)
        if rb:
            L += robustness_md(rb, scope)
    L += readings_report.readings_md(comps, samp, main_rows)
    L += readings_report.baselines_md(baselines, comps)
    if comps:
        L.append("")
        L.append("## Every comparison the paper makes")
        L.append("")
        L += verdict_rule_md(holm_family_size(comps))
        fams: dict[str, list[Comparison]] = {}
        for c in comps:
            fams.setdefault(family(c.scope), []).append(c)
        for fam, members in fams.items():
            L.append("")
            title = ("Verdicts of record (search scopes and configuration paper, SPEC's readings)"
                     if fam == PRIMARY_FAMILY else f"Scope {fam}: {scope_text(fam)}")
            L.append(f"### {title} — Holm over {holm_family_size(members, None)} tests")
            L.append("")
            L.append(
                "| id | claim | scope / map | metric | ours (baseline → treatment) | ours change [95 % CI]"
                " | paper change (its home map) | equivalence margin | difference test"
                " | equivalence test (TOST) | d_z | n | verdict | agrees |"
            )
            L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
            L += [_cmp_row(c) for c in members]
    if any(c.claim.metric == "time_ms" for c in comps) or any(s.table in ("T4", "T5", "T9") for s in secs):
        L.append("")
        L += timing_md(comps)
    if sweep is not None:
        L += sweeps.sweep_md(sweep, [c for c in all_comps if is_sweep_scope(c.scope)], sweep_figures or {})
    if figures:
        L.append("")
        L.append("## Figures")
        for name, p in figures.items():
            L.append("")
            L.append(f"### {name}: {FIGURE_TITLES.get(name, '')}")
            L.append("")
            L.append(f"![{name}]({p.as_posix()})")
            if captions and captions.get(name):
                L.append("")
                L.append(captions[name])
    L.append("")
    L += DIFFERENCES
    L += dwa_section()
    L += MORE_DIFFERENCES
    L.append("")
    L += RECOMPUTE
    return "\n".join(L) + "\n"


FIGURE_TITLES = {
    "F3": "membership functions of the fuzzy controller",
    "F4": "fuzzy controller output surfaces",
    "F5": "global planners' searches on the home map",
    "F6": "trajectories, all jump points vs look-ahead",
    "F7": "linear and angular velocity, all jump points vs look-ahead",
    "F8": "trajectories of the three DWA variants",
    "F9": "fuzzy DWA weights over an episode",
    "F10": "linear and angular velocity of the three DWA variants",
}

DIFFERENCES = unwrap("""
## How our setup differs from the paper's

- **Map.** The paper's 40 × 40 home map is not published. We use homenav's own 40 × 40, 0.2 m home
  map (living room, kitchen, bedrooms, corridor, doorways, furniture; docs/home_map.md) and its fixed
  query (0.5, 0.5) → (7.5, 7.1) m. Absolute costs, lengths and node counts therefore differ; compare
  the direction and size of changes.
- **Moving obstacles.** The paper gives no obstacle paths. Ours: two discs (radius 0.2 m) shuttling
  across the global path, speed redrawn uniformly in [0.5, 1.0] m/s every second from the episode
  seed (SPEC §7); on the home map one crosses the living room, one the top-right room. On other maps
  the two segments cross the path the episode plans (adaptive JPS on the inflated grid) near 1/3 and
  2/3 of its length, perpendicular to it as far as the free space allows (at most 1.6 m each way),
  ends at least the obstacle radius + 2 cm from the walls, every segment at least 0.45 m (obstacle
  + robot radius + 0.1 m) from the robot's start and goal and 0.7 m from the other segment. Crossings
  where at most 1 m of the path lies within 0.35 m of the segment (one crossing the robot can time)
  are preferred; only where none exists may a segment sweep a stretch of the path.
- **Planning grid.** Navigation episodes (Tables 6, 7, 10, 11 and Figures 6-10) plan the global path
  on the map inflated by the robot radius (0.15 m; `Scenario.plan_inflation_m`), so the path keeps
  the robot's body off the walls, as any robot navigation stack does. The global-search tables
  (4, 5, 9) and Figure 5 search the raw grid, as the paper's Table 9 does (the cost the paper reports
  implies a path along the walls).
- **Other maps.** Generated layouts (`homenav.tasks.layouts.generate_home`) are regenerated from
  their seed: 3-4-cell (0.6-0.8 m) doorways and corridors, free space connected on the raw and on
  the inflated grid. ROS maps are coarsened to 0.2 m (a coarse cell is blocked if any fine cell is;
  unknown space is blocked) and HouseExpo renders rasterised at 0.2 m; only the largest free region
  is used. Their fixed (navigated) query is a seeded pair of cells far apart, free on the inflated
  grid and in its largest region, with 0.3 m clearance; the random search pairs are free raw cells.
- **Adaptive JPS.** Closed nodes whose cost improves are reopened (`reopen=True`, the default), so
  the cost bound (1 + α)·C* is proved; docs/adaptive_jps.md measures reopening on and off on the
  Moving AI benchmarks. The paper does not say.
- **Readings SPEC settles.** No corner cutting; the density window counts the map edge as
  occupied; look-ahead D_p clamped to [D_min, D_b]; fixed-weight DWA ratio 0.05 : 0.2 : 0.1 (the
  classic MATLAB example); PSO-DWA is an online swarm per control step with its own objective
  (SPEC §6), never tuned on evaluation seeds; robot radius 0.15 m; goal tolerance 0.2 m; time limit
  60 s. Table 6 sweeps D_b with the fixed-weight DWA (its 1.2 m row is the paper's Table 10
  look-ahead row, 7 switches and 16.74 s); Table 7's nominal row is the fuzzy DWA (15.24 s, 0.92,
  the paper's Table 11 fuzzy row).
""")

#: what each DWA departure from SPEC section 4 means (homenav.local.pipelines has the why)
DWA_PIECE_READINGS = {
    "generator": "heading judged at arrival for a rollout that reaches the waypoint (SPEC: at the "
    "rollout's end)",
    "clearance": "clearance term saturates at a safety margin (SPEC: at the sensing range)",
    "velocity": "velocity term saturates at the speed from which the waypoint can still be turned "
    "onto (SPEC: v / v_max)",
    "selectors": "a standing robot whose best sample keeps it standing takes the best forward sample, or "
    "turns in place; with no admissible sample: the sample whose first predicted collision comes latest "
    "(SPEC: stop and turn toward the waypoint)",
}


def dwa_departures() -> list[tuple[str, object, object, str]]:
    """``(piece, ours, SPEC-literal, reading)`` for every piece where the ``paper`` DWA pipeline and the
    ``spec`` one differ, read from the code now (so a new departure shows up by itself)."""
    from homenav.local.pipelines import PIPELINES

    ours, lit = PIPELINES["paper"].as_data(), PIPELINES["spec"].as_data()
    out = []
    if ours["generator"] != lit["generator"]:
        out.append(("generator", ours["generator"], lit["generator"], DWA_PIECE_READINGS["generator"]))
    mine = {c["name"]: c for c in ours["critics"]}
    theirs = {c["name"]: c for c in lit["critics"]}
    for name in dict.fromkeys([*mine, *theirs]):
        if mine.get(name) != theirs.get(name):
            out.append((f"critic {name}", mine.get(name), theirs.get(name),
                        DWA_PIECE_READINGS.get(name, "see homenav.local.pipelines")))
    if ours["selectors"] != lit["selectors"]:
        out.append(("selectors", ours["selectors"], lit["selectors"], DWA_PIECE_READINGS["selectors"]))
    return out


def dwa_section() -> list[str]:
    deps = dwa_departures()
    L = [
        "- **DWA: our defaults depart from SPEC §4 read literally.** With the literal reading the robot "
        "rarely reached the goal even without moving obstacles (it stalled in front of waypoints at "
        "corners, orbited close waypoints, overshot corridor turns). The departures were chosen by "
        "functional criteria (success, then time, on training queries of the home map and generated "
        "layouts, without and with moving obstacles; reported on disjoint test seeds), never by the "
        "paper's tables: see "
        "docs/dwa_study.md for the study and the `homenav.local.pipelines` module docstring for each "
        "reason. The fuzzy sets and rules, the fixed weights and the robot limits are unchanged. "
        "Pieces where the `paper` DWA pipeline (ours) differs from the `spec` one (SPEC literal), read "
        "from the code of this run:",
        "",
        "| DWA piece | ours (paper) | SPEC literal | reading |",
        "|---|---|---|---|",
    ]
    L += [f"| `{n}` | `{a!r}` | `{b!r}` | {r} |" for n, a, b, r in deps]
    if not deps:
        L.append("| (none) | | | the pipelines are equal |")
    L += [
        "",
        "Table 11's *SPEC-literal DWA* section runs the three policies with the `spec` pipeline on the "
        "same seeds, so the effect of these departures is visible beside our default rows.",
        "",
    ]
    return L


MORE_DIFFERENCES = unwrap("""
- **Times.** The paper's are MATLAB R2021a milliseconds; ours are numba-compiled milliseconds of
  thread CPU time of the search alone, the minimum over interleaved rounds in which the planners
  of a table are timed together (see *Timing*), on a shared 2-core machine with other jobs running
  in parallel. Compare ratios (e.g. adaptive JPS / JPS), not absolute values.
- **Repetitions.** On the fixed query the global search is deterministic: the paper's 50
  repetitions can only vary the time. We therefore also run every global table on seeded random
  start/goal pairs, paired across planners, where node counts vary and tests are meaningful.
- **Failed episodes.** Navigation time and path length are averaged and compared over episodes
  that reached the goal (comparisons pair the seeds where both configurations succeeded; the
  all-episode time is shown as `navigation_time_s_all`): a collision after 5 s is not a fast
  arrival. Clearance and tracking error are averaged over all episodes. The paper does not say.
  In the tables, confidence intervals of 0/1 metrics (success, optimal) are t-based as for every
  metric, clipped to [0, 1]; the comparisons use Newcombe's paired score interval for them.
""")

RECOMPUTE = unwrap("""
## Recomputing every number

`results.csv` holds one line per planner query or episode: `table, scope, map, label, kind, seed,
  config` then every measured column. A table cell is the mean / sd / t-based 95 % CI of one column
  over the lines with that `table, scope, map, label`; a comparison pairs two labels' lines by
  `seed` (and `map` for pooled). `results.jsonl` holds the same records keyed by job (a
  configuration shared by several tables is one job there, and appears under each table in the
  CSV). `navigation_time_s` and `path_length_m` are taken over lines with `success` = 1 only. A
  planner line's `time_ms` comes from its table's two timing jobs for that seed (kind `timing` in
  `results.jsonl`): the smaller of `time_ms_a` (pass 1) and `time_ms_b` (pass 2). A comparison's effect is
  `mean(b - a) / mean(a)` over the paired lines. For example:

```python
import csv, collections, scipy.stats as st
rows = list(csv.DictReader(open('results.csv')))
g = collections.defaultdict(dict)
for r in rows:
    if r['table'] == 'T9' and r['scope'] == 'pairs' and r['map'] == 'home':
        g[r['label']][int(r['seed'])] = float(r['expanded'])
a, b = g['jps'], g['adaptive-jps']; seeds = sorted(set(a) & set(b))
print(sum(b[s] for s in seeds) / sum(a[s] for s in seeds) - 1,
      st.ttest_rel([b[s] for s in seeds], [a[s] for s in seeds]))
```
""")


def figure_links(figures: dict[str, Path], out: Path) -> dict[str, Path]:
    """Figure paths relative to the report folder ``out``, whatever ``out`` and the working folder
    are (report.md links and report.html embeds resolve against the report's own folder).

    Examples
    --------
    >>> figure_links({"F5": Path("runs/r1/figures/F5.png")}, Path("runs/r1"))["F5"].as_posix()
    'figures/F5.png'
    """
    base = Path(os.path.abspath(out))
    rel = {}
    for k, p in figures.items():
        ap = Path(os.path.abspath(p))
        try:
            rel[k] = ap.relative_to(base)
        except ValueError:
            rel[k] = Path(os.path.relpath(ap, base))
    return rel


def write_report(
    out: Path,
    rows: list[Row],
    records: dict[str, dict],
    options: dict,
    figures: dict[str, Path],
    timing: dict | None = None,
    captions: dict[str, str] | None = None,
    baselines=None,
    sweep=None,
    sweep_figures: dict[str, Path] | None = None,
) -> dict[str, Path]:
    """Write results.csv, report.md, report.html and summary.json into ``out``; return their paths.

    Figure links in report.md are relative to ``out``; report.html embeds the images.
    ``baselines`` (:class:`homenav.experiments.baselines.Baselines`) and ``sweep``
    (:class:`homenav.experiments.configs.Sweep`, with ``sweep_figures``) add their sections.
    """
    out = Path(out)
    csv_path = out / "results.csv"
    write_csv(csv_path, rows, records)
    md = build_markdown(rows, records, options, figure_links(figures, out), timing, captions, baselines,
                        sweep, figure_links(sweep_figures or {}, out))
    atomic_write_text(out / "report.md", md)
    atomic_write_text(out / "report.html", markdown_to_html(md, out))
    atomic_write_text(
        out / "summary.json", json.dumps(summary_json(rows, records), indent=1, sort_keys=True)
    )
    return {"csv": csv_path, "md": out / "report.md", "html": out / "report.html",
            "summary": out / "summary.json"}


def _num(x):
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else x


def summary_json(rows, records) -> dict:
    """Every comparison (effect, CI, tests, Holm, verdict) and Table 7's statement, as plain data."""
    samp = samples(rows, records)
    comps = comparisons(rows, samp)
    out: dict = {"comparisons": [], "holm_family_size": holm_family_size(comps)}
    for c in comps:
        out["comparisons"].append(
            {
                "id": c.claim.cid,
                "scope": c.scope,
                "map": c.map,
                "metric": c.claim.metric,
                "n": c.n,
                "baseline_mean": _num(c.base_mean),
                "treatment_mean": _num(c.treat_mean),
                "change_pct": _num(c.change_pct),
                "ci_pct": [_num(c.ci_pct[0]), _num(c.ci_pct[1])],
                "margin_pct": _num(c.margin_pct),
                "p": None if c.test is None else _num(c.test.p),
                "p_holm": _num(c.p_adj),
                "p_equivalence": None if c.equiv is None else _num(c.equiv.p),
                "p_equivalence_holm": _num(c.p_equiv_adj),
                "verdict": c.verdict,
                "agrees": c.agrees,
                "paper_change_pct": c.claim.paper_change_pct,
                "timing_halves_pct": None if c.halves_pct is None else list(c.halves_pct),
                "family": family(c.scope),
                "baseline": c.claim.baseline,
                "configuration": _config_of(c.scope),
            }
        )
    for scope in ("paper", "default"):
        rb = robustness(samp, scope=scope)
        if rb is not None:
            key = "table7" if scope == "paper" else f"table7_{scope}"
            out[key] = {"verdict": rb.verdict, "sets": {c.label: c.status for c in rb.sets}}
    return out


# ---------------------------------------------------------------- html
def markdown_to_html(md: str, base: Path) -> str:
    """A small converter for the report's own markdown (headings, tables, lists, code, images).

    Images are embedded as base64 PNG, so the HTML is one self-contained file.
    """
    out = [
        '<!doctype html><html><head><meta charset="utf-8"><title>homenav reproduction</title><style>',
        "body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;"
        "line-height:1.4}",
        # wide tables scroll inside their own box instead of running off the page; cells wrap
        ".tw{overflow-x:auto;max-width:100%;margin:.5em 0}"
        "table{border-collapse:collapse;font-size:.85em}td,th{border:1px solid #bbb;"
        "padding:2px 6px;text-align:left;vertical-align:top;overflow-wrap:anywhere;min-width:3.5em}"
        "th{background:#eee}img{max-width:100%}pre{background:#f4f4f4;"
        "padding:.6em;overflow:auto}code{background:#f4f4f4}",
        "</style></head><body>",
    ]
    lines = md.splitlines()
    i = 0
    in_list = False
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            j = i + 1
            block = []
            while j < len(lines) and not lines[j].startswith("```"):
                block.append(lines[j])
                j += 1
            out.append("<pre><code>" + html.escape("\n".join(block)) + "</code></pre>")
            i = j + 1
            continue
        if line.startswith("|"):
            rows = []
            while i < len(lines) and lines[i].startswith("|"):
                rows.append(lines[i])
                i += 1
            out.append('<div class="tw"><table>')
            for k, r in enumerate(rows):
                if k == 1 and set(r.replace("|", "").strip()) <= {"-"}:
                    continue
                cells = [c.strip() for c in r.strip().strip("|").split("|")]
                tag = "th" if k == 0 else "td"
                out.append("<tr>" + "".join(f"<{tag}>{_inline(c, base)}</{tag}>" for c in cells) + "</tr>")
            out.append("</table></div>")
            continue
        if line.startswith("- "):
            if not in_list:
                out.append("<ul>")
                in_list = True
            out.append(f"<li>{_inline(line[2:], base)}</li>")
            i += 1
            continue
        if in_list:
            out.append("</ul>")
            in_list = False
        m = re.match(r"^(#+) (.*)$", line)
        if m:
            n = len(m.group(1))
            out.append(f"<h{n}>{_inline(m.group(2), base)}</h{n}>")
        elif line.strip():
            out.append(f"<p>{_inline(line, base)}</p>")
        i += 1
    if in_list:
        out.append("</ul>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def _inline(text: str, base: Path) -> str:
    img = re.fullmatch(r"!\[(.*?)\]\((.*?)\)", text.strip())
    if img:
        p = base / img.group(2)
        if p.is_file():
            data = base64.b64encode(p.read_bytes()).decode()
            return f'<img alt="{html.escape(img.group(1))}" src="data:image/png;base64,{data}">'
        return html.escape(f"[missing figure {img.group(2)}]")
    s = html.escape(text)
    s = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", s)
    s = re.sub(r"`(.+?)`", r"<code>\1</code>", s)
    s = re.sub(r"\*(.+?)\*", r"<i>\1</i>", s)
    return s
