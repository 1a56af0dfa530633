"""Readings, baselines and sweeps of issue 9 at the library level: name parsing (valid names in
canonical order, unknown ones refused with the valid list), the navigation scopes per reading, the
sweep's conditions and rows, its bad input (each refused with the limit), and its figures and
report section from given comparisons.

Runtime: a few seconds (no episode, no search is run).
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from homenav.errors import InvalidParameterError
from homenav.experiments import configs, paper, sweeps
from homenav.experiments.reproduce import reproduce
from homenav.experiments.tables import Comparison

# ------------------------------------------------------------------ readings and baselines


def test_readings_parse_to_canonical_order_all_and_none():
    assert configs.parse_readings(None) == configs.READING_NAMES
    assert configs.parse_readings(" all ") == configs.READING_NAMES
    assert configs.parse_readings("none") == ()
    # order of the text does not matter, duplicates collapse
    assert configs.parse_readings("fuzzy-ahead, on-arrival,fuzzy-ahead") == ("on-arrival", "fuzzy-ahead")
    assert configs.READING_NAMES == ("on-arrival", "one-pass", "fuzzy-movers", "fuzzy-ahead")


@pytest.mark.parametrize("text, bad", [("sideways", "sideways"), ("one-pass,per-step", "per-step"),
                                       ("shuttle", "shuttle"), ("any", "any")])
def test_unknown_reading_lists_the_valid_ones(text, bad):
    # SPEC's own readings (per-step, shuttle, any) are not options: they always run as the primary scope
    with pytest.raises(InvalidParameterError) as e:
        configs.parse_readings(text)
    msg = str(e.value)
    assert f"unknown reading '{bad}'" in msg
    assert "valid reading names: on-arrival, one-pass, fuzzy-movers, fuzzy-ahead" in msg


def test_baselines_always_include_the_papers_classic_weights():
    assert configs.parse_baselines(None) == ("classic", "tuned", "fuzzy-mean")
    assert configs.parse_baselines("fuzzy-mean") == ("classic", "fuzzy-mean")
    assert configs.parse_baselines("tuned,classic") == ("classic", "tuned")
    with pytest.raises(InvalidParameterError, match=r"unknown baseline 'oracle'.*classic, tuned, fuzzy-mean"):
        configs.parse_baselines("tuned,oracle")


def test_episode_scopes_follow_the_readings_asked_for():
    names = [s.name for s in configs.episode_scopes(())]
    assert names == ["paper", "default"]
    scopes = {s.name: s for s in configs.episode_scopes(("one-pass", "fuzzy-movers"))}
    assert list(scopes) == ["paper", "default", "paper/one-pass", "paper/fuzzy-movers"]
    assert scopes["paper/one-pass"].config == "paper" and scopes["paper/one-pass"].tables == ("T10", "T11")
    assert scopes["paper/fuzzy-movers"].tables == ("T11",)
    # the strong baselines join the paper configuration's scopes only
    assert [s.name for s in scopes.values() if s.strong] == ["paper", "paper/one-pass", "paper/fuzzy-movers"]
    rows = configs.build_rows(("T6", "T10", "T11"), 1, readings=("on-arrival",))
    assert {r.scope for r in rows if r.table == "T6"} == {"paper", "default", "paper/on-arrival"}
    assert {r.scope for r in rows if r.table == "T11"} == {"paper", "default", configs.SPEC_DWA_SCOPE}
    arrival = [r for r in rows if r.scope == "paper/on-arrival"]
    assert arrival and all(r.config["strategy_params"]["switch_rule"] == "on-arrival"
                           for r in arrival if r.config["strategy"] == "look-ahead")


def test_bad_reading_or_baseline_is_refused_before_the_folder_is_made(tmp_path):
    for kw in ({"readings": "on-arrival,diagonal"}, {"baselines": "best"}):
        with pytest.raises(InvalidParameterError, match="valid"):
            reproduce(tmp_path / "o", reps=1, only="T11", workers=1, progress=False, **kw)
    assert not (tmp_path / "o").exists()


# ------------------------------------------------------------------ sweeps: conditions


def test_sweep_levels_are_evenly_spaced_and_name_their_maps():
    s = configs.parse_sweep("clutter=0:0.1:3,size=20:40:2", layouts=2, reps=3)
    assert s.layouts == 2 and s.reps == 3 and s.axes == ("clutter", "size")
    assert [lv.scope for lv in s.levels] == ["sweep:clutter=0", "sweep:clutter=0.05", "sweep:clutter=0.1",
                                             "sweep:size=20", "sweep:size=40"]
    c05 = s.levels[1]
    assert c05.level == pytest.approx(0.05)
    assert c05.maps == ("layout:500:40x40:c0.05", "layout:501:40x40:c0.05")
    # the same layout seeds at every level: the walls are the same, only the furniture changes
    assert {m.split(":")[1] for lv in s.levels for m in lv.maps} == {"500", "501"}
    assert s.levels[3].maps == ("layout:500:20x20", "layout:501:20x20")
    # defaults of each axis; a repeated condition is one scope
    d = configs.parse_sweep("clutter,size,size=20", 1, 1)
    clutter = [lv.level for lv in d.levels if lv.axis == "clutter"]
    assert clutter == pytest.approx([0, 0.025, 0.05, 0.075, 0.1])
    assert [lv.level for lv in d.levels if lv.axis == "size"] == [20, 40, 60, 80]
    assert configs.parse_sweep(None) is None and configs.parse_sweep("  ") is None


@pytest.mark.parametrize("text, msg", [
    ("clutter=0.1:0.05:3", "empty --sweep clutter range"),
    ("clutter=0:0.1:0", "empty --sweep clutter range"),
    ("size=80:20:3", "empty --sweep size range"),
    ("size=40:40:3", "empty --sweep size range"),
    ("clutter=0:1:3", "clutter level must lie in [0, 1)"),
    ("clutter=-0.01", "clutter level must lie in [0, 1)"),
    ("clutter=nan", "must be finite"),
    ("size=20:inf:3", "must be finite"),
    ("size=11", "below the layout generator's minimum of 12"),
    ("size=3000", "3000 x 3000 = 9000000 cells exceeds the limit of 4000000 cells"),
    ("clutter=0:0.1:20000", "number of levels 20000 exceeds the limit of 10000"),
    ("real=-1", "--sweep real count must be >= 0"),
    ("real=20000", "--sweep real count 20000 exceeds the limit of 10000"),
    ("density=0:1:2", "valid sweep axes: clutter, size, real"),
    ("size=20:40", "bad --sweep size range"),
    (",", "--sweep names no condition"),
])
def test_bad_sweep_is_refused_with_the_limit(text, msg):
    with pytest.raises(InvalidParameterError) as e:
        configs.parse_sweep(text, 1, 1)
    assert msg in str(e.value)


def test_sweep_counts_are_bounded():
    for kw, msg in (({"layouts": 0}, "--sweep-layouts must be a positive integer"),
                    ({"reps": True}, "--sweep-reps must be a positive integer"),
                    ({"reps": 10_001}, "--sweep-reps 10001 exceeds the limit of 10000"),
                    ({"layouts": 10_001}, "--sweep-layouts 10001 exceeds the limit")):
        with pytest.raises(InvalidParameterError, match=msg):
            configs.parse_sweep("size=20", **{"layouts": 1, "reps": 1, **kw})


def test_size_at_the_generator_minimum_is_accepted(monkeypatch):
    from homenav.tasks.layouts import MIN_LAYOUT_CELLS

    s = configs.parse_sweep(f"size={MIN_LAYOUT_CELLS}", 1, 1)
    assert s.levels[0].level == MIN_LAYOUT_CELLS
    # the cell limit is the environment's: raised, a bigger side passes
    monkeypatch.setenv("HOMENAV_MAX_CELLS", str(3000 * 3000))
    assert configs.parse_sweep("size=3000", 1, 1).levels[0].maps == ("layout:500:3000x3000",)


def test_sweep_rows_are_the_claims_rows_in_the_paper_configuration():
    from homenav.experiments.baselines import Baselines, TuningSpec
    from homenav.local.types import Weights

    s = configs.parse_sweep("clutter=0.05,size=20", layouts=2, reps=3)
    rows = configs.sweep_rows(s)
    for lv in s.levels:
        mine = [r for r in rows if r.scope == lv.scope]
        assert {r.map for r in mine} == set(lv.maps)
        for m in lv.maps:
            got = {(r.table, r.label) for r in mine if r.map == m}
            assert got == {("T9", "jps"), ("T9", "adaptive-jps"), ("T10", "all-jump-points"),
                           ("T10", "look-ahead"), ("T11", "fixed"), ("T11", "fuzzy")}
    assert all(r.seeds == (0, 1, 2) for r in rows)
    eps = [r for r in rows if r.kind == "episode"]
    # SPEC's readings, configuration paper, explicit in every job
    assert all(r.config["config"] == "paper" and "motion" not in r.config for r in eps)
    assert all("switch_rule" not in r.config["strategy_params"] for r in eps)
    assert all(configs.is_sweep_scope(r.scope) for r in rows)
    b = Baselines("paper", TuningSpec(), Weights(0.2, 0.5, 0.3), {"any": Weights(0.3, 0.6, 0.1)})
    labels = {r.label for r in configs.sweep_rows(s, b) if r.table == "T11"}
    assert labels == {"fixed", "fuzzy", "fixed (tuned)"}


def test_sweep_layouts_are_disjoint_from_the_tuning_and_evaluation_layouts():
    from homenav.experiments.baselines import TRAIN_LAYOUT_SEEDS, TuningSpec

    s = configs.parse_sweep("clutter=0:0.1:2,size=20:40:2", layouts=4, reps=2)
    maps = tuple(m for lv in s.levels for m in lv.maps)
    seeds = {int(m.split(":")[1]) for m in maps}
    assert not seeds & set(TRAIN_LAYOUT_SEEDS)
    assert not seeds & set(range(100))  # --maps layouts:N uses seeds 0 .. N-1
    TuningSpec().check_disjoint(maps, tuple(range(s.reps)))  # does not raise


# ------------------------------------------------------------------ sweeps: figures and report


def _comp(cid, scope, map_, change, verdict, n=4):
    claim = next(c for c in paper.CLAIMS if c.cid == cid)
    return Comparison(claim, scope, map_, n, 10.0, 10.0 * (1 + change / 100), change, None, 0.0, verdict,
                      ci_pct=(change - 5.0, change + 5.0))


def test_condition_effects_take_the_pooled_comparison_of_a_many_map_level():
    s = configs.parse_sweep("clutter=0:0.1:2", layouts=2, reps=2)
    lv0, lv1 = s.levels
    comps = [_comp("C1", lv0.scope, "pooled", -10.0, "same direction, smaller"),
             # one map of a two-map level: not the level's effect
             _comp("C1", lv0.scope, configs.map_label(lv0.maps[0]), -99.0, "opposite"),
             _comp("C1", lv1.scope, "pooled", -40.0, "reproduces"),
             _comp("C1", "paper", "pooled", -70.0, "reproduces")]  # not a sweep scope
    eff = sweeps.condition_effects(s, comps)
    assert list(eff) == ["C1"]  # claims without any comparison are left out
    assert [(lv.scope, c.change_pct) for lv, c in eff["C1"]] == [(lv0.scope, -10.0), (lv1.scope, -40.0)]


def test_sweep_figures_and_section_show_each_condition(tmp_path):
    s = configs.parse_sweep("clutter=0:0.1:2,size=20", layouts=2, reps=2)
    comps = [_comp("C1", lv.scope, "pooled", -10.0 * (k + 1), "same direction, smaller")
             for k, lv in enumerate(s.levels)]
    comps.append(_comp("C12", s.levels[0].scope, "pooled", 5.0, "no effect"))
    comps[1] = dataclasses.replace(comps[1], verdict="reproduces")
    figs = sweeps.make_sweep_figures(tmp_path, s, comps)
    assert set(figs) == {"sweep_C1", "sweep_C12"}
    for p in figs.values():
        assert p.is_file() and p.stat().st_size > 1000 and p.parent == tmp_path / "figures"
    md = "\n".join(sweeps.sweep_md(s, comps, {k: p.relative_to(tmp_path) for k, p in figs.items()}))
    assert "## When does each claim hold: sweeps" in md
    c1 = next(c for c in paper.CLAIMS if c.cid == "C1")
    assert f"paper {c1.paper_change_pct:+.1f} %" in md
    assert "-10.00 [-15.00, -5.00] · same direction, smaller" in md
    assert "-20.00 [-25.00, -15.00] · reproduces" in md
    # a level without a C12 comparison shows a dash; the clutter reached is measured on the maps
    clutter_rows = [x for x in md.splitlines() if x.startswith("| 0.1 |")]
    assert len(clutter_rows) == 1 and clutter_rows[0].rstrip().endswith("| – |")
    reached = float(clutter_rows[0].split("|")[3])
    assert 9.0 <= reached <= 11.0
    assert "![sweep_C1](figures/sweep_C1.png)" in md


def test_achieved_clutter_is_nan_for_other_maps():
    assert math.isnan(sweeps.achieved_clutter("home"))
    assert sweeps.achieved_clutter("layout:500:40x40:c0") == pytest.approx(0.0, abs=1e-9)
