"""Report pieces on synthetic samples: outcome counts, success-only cells say their n, Table 7's
statement judged by tests on the perturbed sets, n per cell, headings and paper columns per map,
wide tables scroll, figure links relative to the report, the representative-seed rule.

Runtime: about a second.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from homenav.experiments import configs, paper
from homenav.experiments.figures import representative_seed, source_rows
from homenav.experiments.report import (
    _cell,
    _table_md,
    figure_links,
    markdown_to_html,
    outcome_counts,
    paper_applies,
    robustness_md,
    section_heading,
)
from homenav.experiments.stats import describe
from homenav.experiments.tables import PERTURBED_POOL, robustness, sections


def _ep(outcome: str, t: float | None, reason: str = "", seed: int = 0) -> dict:
    return {"outcome": outcome, "reason": reason, "success": outcome == "reached", "navigation_time_s": t,
            "navigation_time_s_all": t if t is not None else 60.0, "seed": seed}


def test_outcome_counts_tell_obstacle_from_wall_hits():
    eps = [_ep("reached", 20.0), _ep("collision", None, "robot hit moving obstacle 1 at (1, 2) m"),
           _ep("collision", None, "robot hit a wall at (3, 4) m"), _ep("timeout", None), _ep("no-path", None)]
    assert outcome_counts(eps) == {"reached": 1, "hit a moving obstacle": 1, "hit a wall": 1, "timed out": 1,
                                   "no path": 1}


def test_cells_with_fewer_values_than_the_table_say_their_n():
    assert _cell(describe([1.0, 2.0, 3.0]), 50).endswith("(n = 3)")
    assert "(n = " not in _cell(describe([1.0, 2.0, 3.0]), 3)
    assert _cell(describe([]), 50) == "–"


def _episodes(times, fail=()) -> list[dict]:
    return [_ep("timeout", None, seed=s) if s in fail else _ep("reached", float(t), seed=s)
            for s, t in enumerate(times)]


def _t7(nominal: list[dict], sets: dict[str, list[dict]]) -> dict:
    out = {("T7", "paper", "home", "nominal"): nominal}
    out.update({("T7", "paper", "home", k): v for k, v in sets.items()})
    return out


def test_table7_holds_only_when_every_set_is_shown_within_the_tolerances():
    rng = np.random.default_rng(0)
    t = rng.uniform(14, 17, 400)
    nominal = _episodes(t)
    # every set within 0.2 % of nominal per seed, same successes: TOST within 3 % and 3 points
    close = {f"perturbed set {k}": _episodes(t * (1 + 0.002 * rng.standard_normal(400))) for k in (1, 2)}
    rb = robustness(_t7(nominal, close))
    assert rb.verdict == "holds" and {c.status for c in rb.sets} == {"within"}
    # one set 20 % slower on every seed: shown outside the 3 % tolerance
    slow = dict(close, **{"perturbed set 3": _episodes(t * 1.2 + rng.normal(0, 0.05, 400))})
    rb = robustness(_t7(nominal, slow))
    assert rb.verdict == "does not hold"
    assert [c.status for c in rb.sets if c.label == "perturbed set 3"] == ["outside"]


def test_table7_point_estimates_alone_decide_nothing():
    rng = np.random.default_rng(1)
    t = rng.uniform(14, 17, 20)
    nominal = _episodes(t)
    # a 10 % mean deviation on 20 very noisy pairs: beyond 3 % by point estimate, but not shown
    noisy = _episodes(t * 1.1 + rng.normal(0, 4, 20))
    rb = robustness(_t7(nominal, {"perturbed set 1": noisy}))
    assert rb.max_time_dev_pct > 3 and rb.verdict == "inconclusive"
    assert rb.sets[0].status == "undecided"
    # 20 episodes with identical successes still cannot show success within 3 points
    assert rb.sets[0].success_equiv_p > 0.05
    text = "\n".join(robustness_md(rb))
    assert "intersection-union" in text and "**inconclusive**" in text and "perturbed set 1" in text
    # times are paired over seeds where both arrived
    few = robustness(_t7(nominal, {"perturbed set 1": _episodes(t, fail=set(range(18)))}))
    assert few.sets[0].n_time == 2 and few.sets[0].n_success == 20


def _t7_section(reps: int = 3):
    rows = configs.build_rows(("T7",), reps, scopes=("paper",))
    samp = {(r.table, r.scope, r.map, r.label): _episodes([15.0 + 0.1 * s for s in range(reps)])
            for r in rows}
    (sec,) = sections(rows, samp)
    return sec


def test_table7_n_per_cell_is_the_episodes_per_set():
    sec = _t7_section(3)
    assert PERTURBED_POOL in sec.labels
    text = "\n".join(_table_md(sec))
    assert "n per cell: 3 episodes" in text and f"*{PERTURBED_POOL}* pools every set's episodes (30)" in text
    # rows of a full set are not flagged as having fewer values than the pooled row
    nominal_line = next(x for x in text.splitlines() if x.startswith("| nominal"))
    assert "(n = " not in nominal_line


def _section(table: str, scope: str, map_id: str):
    rows = [r for r in configs.build_rows((table,), 2, ("home", map_id)) if r.scope == scope]
    keys = {(r.table, r.scope, r.map, r.label) for r in rows}
    samp = {k: [{"seed": s, "expanded": 10.0 + s, "time_ms": 0.01, "cost_cells": 5.0, "length_m": 1.0,
                 "generated": 20.0, "touched": 30.0, "efficiency": 0.9, "optimal": True,
                 "waypoint_switches": 9.0, "success": True, "clearance_mean_m": 0.2,
                 "clearance_min_m": 0.05, "tracking_error_m": 0.3, "path_length_m": 11.0,
                 "navigation_time_s": 30.0, "navigation_time_s_all": 30.0} for s in range(2)] for k in keys}
    return {s.map: s for s in sections(rows, samp, extra_pooled=True)}


def test_headings_and_paper_columns_are_right_for_every_map():
    secs = _section("T9", "fixed", "layout:0:40x40")
    home, layout, pooled = secs["home"], secs["layout-0"], secs["pooled"]
    assert "the home map's fixed start/goal" in section_heading(home)
    assert "home map" not in section_heading(layout) and "the layout-0 map's fixed start/goal" in (
        section_heading(layout))
    assert "each map's fixed start/goal" in section_heading(pooled)
    assert paper_applies(home) and not paper_applies(layout) and not paper_applies(pooled)
    assert "(paper)" in "\n".join(_table_md(home))
    for sec in (layout, pooled):
        text = "\n".join(_table_md(sec))
        assert "(paper)" not in text and str(paper.TABLE9["jps"]["expanded"]) not in text
    # random pairs on the home map are not the paper's experiment either
    pairs = _section("T9", "pairs", "layout:0:40x40")["home"]
    text = "\n".join(_table_md(pairs))
    assert "(paper)" not in text and "no random-pair experiment" in text
    ep = _section("T11", "paper", "layout:0:40x40")
    assert "(paper)" in "\n".join(_table_md(ep["home"]))
    assert "(paper)" not in "\n".join(_table_md(ep["layout-0"]))


def test_wide_tables_scroll_inside_the_page():
    md = "| " + " | ".join(f"column {i}" for i in range(20)) + " |\n|" + "---|" * 20 + "\n| " + " | ".join(
        "1.23 ± 0.45 (n = 3)" for _ in range(20)) + " |\n"
    html = markdown_to_html(md, Path("."))
    assert '<div class="tw"><table>' in html and "</table></div>" in html
    assert ".tw{overflow-x:auto" in html and "overflow-wrap:anywhere" in html


def test_figure_links_are_relative_to_the_report_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = Path("runs/r1")
    rel = figure_links({"F5": out / "figures" / "F5.png", "F6": (tmp_path / out / "figures" / "F6.png")}, out)
    assert rel == {"F5": Path("figures/F5.png"), "F6": Path("figures/F6.png")}


def test_representative_seed_is_the_median_time_among_seeds_where_all_arrive():
    def runs(times, fails=()):
        return [{"seed": s, "success": s not in fails, "navigation_time_s": None if s in fails else t,
                 "navigation_time_s_all": t} for s, t in enumerate(times)]

    a = runs([30, 20, 25, 40, 10], fails={4})
    b = runs([32, 22, 21, 38, 5], fails={3})
    # seeds where both arrive: 0 (mean 31), 1 (21), 2 (23): the median is seed 2
    seed, why = representative_seed({"a": a, "b": b})
    assert seed == 2 and "3 of 5 seeds where both reached the goal" in why and "median" in why
    # even count: the lower median; a tie goes to the smaller seed
    c = runs([10, 20, 20, 30])
    assert representative_seed({"a": c, "b": c})[0] == 1
    # nobody arrives: the median all-episode time, stated as such
    none = runs([5, 50, 20], fails={0, 1, 2})
    seed, why = representative_seed({"a": none, "b": none, "c": none})
    assert seed == 2 and "no seed of 3 did all reach the goal" in why
    assert representative_seed({"a": []})[0] is None


def test_figures_are_chosen_from_their_tables_rows():
    rows = source_rows(("F6", "F9"), 4)
    assert {(r.table, r.label) for r in rows} == {("T10", "all-jump-points"), ("T10", "look-ahead"),
                                                  ("T11", "fixed"), ("T11", "fuzzy"), ("T11", "pso")}
    assert all(r.scope == "paper" and r.map == "home" and r.seeds == (0, 1, 2, 3) for r in rows)
    assert source_rows(("F3", "T9"), 4) == []


def test_table6_is_labelled_and_run_as_the_fixed_weight_dwa():
    # the paper's D_b = 1.2 m row is its fixed-weight DWA row of Tables 10 and 11
    assert paper.TABLE6["D_b=1.2"]["navigation_time_s"] == paper.TABLE11["fixed"]["navigation_time_s"]
    assert paper.TABLE6["D_b=1.2"]["waypoint_switches"] == paper.TABLE10["look-ahead"]["waypoint_switches"]
    rows = configs.build_rows(("T6",), 1)
    assert rows and all(r.config["policy"] == "fixed" for r in rows)
    src = Path(paper.__file__).read_text()
    block = src[src.index("#: Table 6"):src.index("TABLE6 =")]
    assert "fixed-weight DWA" in block and "fuzzy DWA" not in block
