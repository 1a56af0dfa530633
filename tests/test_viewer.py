"""The episode viewer's page, read back in Python: what it embeds is what ran, its size, and bad input.

The embedded JSON is decoded here independently of the page's script (zlib + base64 + dtype) and
compared with the episode's own arrays; the browser tests (test_viewer_browser.py) check what the
script draws. Runtime: ~15 s (episodes and DWA re-evaluation dominate).
"""

from __future__ import annotations

import base64
import dataclasses
import json
import re
import zlib

import numpy as np
import pytest

from homenav.errors import InvalidParameterError
from homenav.maps import GridMap
from homenav.plotting.viewer import (
    SAMPLE_UNIT_M,
    StepSamples,
    ViewerRun,
    downsample_factor,
    run_from_episode,
    write_viewer,
)
from homenav.sim import Scenario, run_episode
from viewer_helpers import dwa_samples

TWO_MB = 2 * 1024 * 1024


def page_data(path) -> dict:
    html = path.read_text(encoding="utf-8")
    m = re.search(r'<script type="application/json" id="homenav-data">(.*?)</script>', html, re.S)
    assert m, "no embedded data"
    return json.loads(m.group(1))


def arr(a) -> np.ndarray | None:
    if a is None:
        return None
    dt = {"f4": "<f4", "i4": "<i4", "i2": "<i2", "i1": "i1", "u1": "u1"}[a["d"]]
    return np.frombuffer(zlib.decompress(base64.b64decode(a["z"])), dtype=dt).reshape(a["s"])


def rollouts(samples: dict, robot_xy: np.ndarray, step: int) -> np.ndarray:
    """Step ``step``'s rollouts (n, points, 2) rebuilt from the page's encoding."""
    counts = arr(samples["counts"])
    delta = arr(samples["delta"])  # (coordinate, point, sample)
    lo = int(counts[:step].sum())
    d = delta[:, :, lo:lo + counts[step]].transpose(2, 1, 0).astype(float)
    return robot_xy[step] + np.cumsum(d, axis=1) * samples["unit_m"]


@pytest.fixture(scope="module")
def home():
    sc = Scenario()
    return sc, sc.load_grid()


@pytest.fixture(scope="module")
def short_run(home):
    sc, grid = home
    r = run_episode(dataclasses.replace(sc, policy="fixed", policy_params={}, time_limit_s=6.0), seed=0)
    return r, dwa_samples(r)


def test_page_embeds_the_episode(tmp_path, home, short_run):
    sc, grid = home
    r, samples = short_run
    out = write_viewer(tmp_path / "v.html", [run_from_episode(r, "fixed", samples=samples)], grid,
                       grid.inflated(sc.inflation_m))
    html = out.read_text()
    assert html.startswith("<!DOCTYPE html>") and "http://" not in html and "https://" not in html
    d = page_data(out)
    (run,) = d["runs"]
    n = len(r.log)
    assert run["n_steps"] == n and run["outcome"] == r.metrics.outcome and run["label"] == "fixed"
    np.testing.assert_allclose(arr(run["xy"]), r.trajectory_xy_m, rtol=0, atol=1e-5)
    np.testing.assert_allclose(arr(run["theta"])[:n], r.log.theta_rad, atol=1e-6)
    for key, col in (("v", "v_mps"), ("omega", "omega_radps"), ("alpha", "alpha"), ("beta", "beta"),
                     ("gamma", "gamma")):
        np.testing.assert_allclose(arr(run[key]), getattr(r.log, col), atol=1e-6)
    assert np.array_equal(arr(run["waypoint_index"]), r.log.waypoint_index)
    np.testing.assert_allclose(arr(run["obstacles"]), r.obstacle_xy_m, atol=1e-5)
    np.testing.assert_allclose(arr(run["path"]), r.path_xy_m, atol=1e-5)
    assert run["point_kind"] == "jump points"
    # the map: one bit per cell, row-major from the top row, as GridMap
    m = d["map"]
    occ = np.unpackbits(arr(m["occupied"]))[: m["rows"] * m["cols"]].reshape(m["rows"], m["cols"])
    assert m["factor"] == 1 and np.array_equal(occ.astype(bool), grid.occupied)
    infl = np.unpackbits(arr(m["inflated"]))[: occ.size].reshape(occ.shape).astype(bool)
    assert np.array_equal(infl, grid.inflated(sc.inflation_m).occupied & ~grid.occupied)
    # the samples: every rollout to half a unit, the chosen index and the admissible flags kept
    s = run["samples"]
    assert s["stride"] == 1 and s["total"] == sum(len(x.rollouts_xy_m) for x in samples)
    chosen = arr(s["chosen"])
    adm = arr(s["admissible"]).astype(bool)
    counts = arr(s["counts"])
    for k in (0, n // 2, n - 1):
        got = rollouts(s, r.trajectory_xy_m, k)
        assert got.shape == samples[k].rollouts_xy_m.shape
        assert np.abs(got - samples[k].rollouts_xy_m).max() <= SAMPLE_UNIT_M / 2 + 1e-9
        assert chosen[k] == samples[k].chosen_index
        lo = counts[:k].sum()
        assert np.array_equal(adm[lo:lo + counts[k]], samples[k].admissible)


def test_samples_may_be_dwa_evaluations_with_their_chosen_index(tmp_path, home):
    """The form the episode loop can hand over directly: (DWAEvaluation kept with trajectories, k)."""
    from homenav.local.dwa import DWA, DWAConfig, best_index
    from homenav.local.robot import RobotState
    from homenav.local.types import Weights

    sc, grid = home
    r = run_episode(dataclasses.replace(sc, policy="fixed", policy_params={}, time_limit_s=0.5), seed=0)
    dwa = DWA(DWAConfig(keep_trajectories=True), sc.robot)
    pairs = []
    for k in range(len(r.log)):
        st = RobotState(float(r.log.x_m[k]), float(r.log.y_m[k]), float(r.log.theta_rad[k]))
        ev = dwa.evaluate(dwa.context(st, (float(r.log.waypoint_x_m[k]), float(r.log.waypoint_y_m[k])), grid))
        pairs.append((ev, best_index(ev, Weights.normalised(0.05, 0.2, 0.1))))
    run = run_from_episode(r, samples=pairs)
    assert run.samples[2].rollouts_xy_m.shape == (dwa.config.n_samples, dwa.n_steps, 2)
    assert np.array_equal(run.samples[2].admissible, pairs[2][0].admissible)
    s = page_data(write_viewer(tmp_path / "v.html", [run], grid))["runs"][0]["samples"]
    assert list(arr(s["chosen"])) == [k for _, k in pairs]
    plain = DWA(DWAConfig(), sc.robot)
    no_traj = plain.evaluate(plain.context(RobotState(0.5, 0.5, 0.0), (1.0, 1.0), grid))
    assert no_traj.trajectories is None
    with pytest.raises(InvalidParameterError, match="kept no trajectories"):
        run_from_episode(r, samples=[(no_traj, 0)] * len(r.log))


def test_a_60_s_episode_with_samples_stays_under_2_mb(tmp_path, home):
    sc, grid = home
    for seed in range(10):  # the first seed whose fixed-weight run lasts (about) the whole minute
        # (the paper's configuration: its fixed-weight robot crawls, the default one arrives sooner)
        r = run_episode(dataclasses.replace(sc, policy="fixed", policy_params={}, time_limit_s=60.0,
                                            config="paper"),
                        seed=seed)
        if r.metrics.navigation_time_s >= 55:
            break
    else:
        pytest.fail("no seed in 0..9 gave a 55-60 s episode to size the page with")
    samples = dwa_samples(r)
    assert sum(len(s.rollouts_xy_m) for s in samples) > 500 * 200
    out = write_viewer(tmp_path / "v.html", [run_from_episode(r, samples=samples)], grid,
                       grid.inflated(sc.inflation_m))
    size = out.stat().st_size
    assert size < TWO_MB, f"{size:,} bytes"
    d = page_data(out)
    assert d["runs"][0]["samples"]["stride"] == 1  # nothing thinned to get there
    assert not d["notes"]


def test_samples_beyond_the_budget_are_thinned_with_a_note(tmp_path, home, short_run):
    sc, grid = home
    r, samples = short_run
    out = write_viewer(tmp_path / "v.html", [run_from_episode(r, samples=samples)], grid,
                       max_sample_bytes=20_000)
    d = page_data(out)
    s = d["runs"][0]["samples"]
    assert s["stride"] > 1 and len(s["delta"]["z"]) <= 20_000
    assert any("thinned to every" in n for n in d["notes"])
    # the chosen rollout survives thinning, at its new index
    counts, chosen = arr(s["counts"]), arr(s["chosen"])
    for k in range(0, len(samples), 7):
        if samples[k].chosen_index < 0:
            continue
        got = rollouts(s, r.trajectory_xy_m, k)[chosen[k]]
        assert np.abs(got - samples[k].rollouts_xy_m[samples[k].chosen_index]).max() <= SAMPLE_UNIT_M
        assert counts[k] < len(samples[k].rollouts_xy_m)


def test_compare_runs_are_layers_with_their_colours(tmp_path, home):
    sc, grid = home
    runs = [run_episode(dataclasses.replace(sc, policy=p, policy_params={}, time_limit_s=2.0), seed=1)
            for p in ("fixed", "fuzzy", "pso")]
    labelled = [run_from_episode(r, f"policy={r.scenario.policy}") for r in runs]
    out = write_viewer(tmp_path / "v.html", labelled, grid)
    d = page_data(out)
    assert [x["label"] for x in d["runs"]] == ["policy=fixed", "policy=fuzzy", "policy=pso"]
    assert len({x["color"] for x in d["runs"]}) == 3
    assert d["map"]["inflated"] is None and all(x["samples"] is None for x in d["runs"])


def test_an_episode_with_no_steps_still_gets_a_page_that_says_why(tmp_path, home):
    sc, grid = home
    occ = grid.occupied.copy()
    gr, gc = grid.world_to_cell(sc.goal_xy_m)
    occ[gr - 2:gr + 3, gc - 2:gc + 3] = True
    occ[gr - 1:gr + 2, gc - 1:gc + 2] = False  # the goal walled in
    walled = grid.with_occupied(occ, name="walled")
    from homenav.maps.movingai import write_map

    path = tmp_path / "walled.map"
    write_map(path, walled)
    s2 = dataclasses.replace(sc, map=str(path), map_resolution_m=grid.resolution_m, obstacles=())
    r = run_episode(s2)
    assert r.metrics.outcome == "no-path" and len(r.log) == 0
    out = write_viewer(tmp_path / "v.html", [r], s2.load_grid())
    d = page_data(out)
    assert d["runs"][0]["n_steps"] == 0
    assert any("no steps to replay (no-path)" in n and r.metrics.reason in n for n in d["notes"])
    # a run refused before it started (no episode object at all) is plain data too
    refused = dataclasses.replace(run_from_episode(r), label="refused", outcome="start-refused",
                                  reason="start (0.1, 0.1) m lies in a wall")
    d = page_data(write_viewer(tmp_path / "w.html", [refused], grid))
    assert any("start (0.1, 0.1) m lies in a wall" in n for n in d["notes"])


def test_a_map_too_large_is_downsampled_with_a_note(tmp_path):
    rng = np.random.default_rng(0)
    occ = rng.random((3000, 2500)) < 0.2
    occ[:, 0] = True
    big = GridMap(occ, 0.05, (-10.0, -20.0), name="big")
    start, goal = (1.0, -19.0), (100.0, 100.0)
    n = 3
    run = ViewerRun("r", "timeout", "time limit", 0.1, 0.15, start, goal,
                    np.tile(start, (n + 1, 1)), np.zeros(n + 1), np.zeros(n), np.zeros(n),
                    np.full(n, 1 / 3), np.full(n, 1 / 3), np.full(n, 1 / 3), np.zeros(n, dtype=int),
                    np.array([goal]), np.array([start, goal]), np.array([start, goal]),
                    np.zeros((n + 1, 0, 2)), np.zeros(0))
    out = write_viewer(tmp_path / "v.html", [run], big)
    assert out.stat().st_size < TWO_MB
    d = page_data(out)
    m = d["map"]
    f = m["factor"]
    assert f == downsample_factor(3000, 2500, 1 << 20) and f > 1 and m["rows"] * m["cols"] <= 1 << 20
    assert any("too large to embed" in x and f"blocks of {f} x {f}" in x for x in d["notes"])
    blocks = np.unpackbits(arr(m["occupied"]))[: m["rows"] * m["cols"]].reshape(m["rows"], m["cols"])
    # a block is dark exactly when one of its cells is occupied (walls never vanish)
    r_, c_ = np.nonzero(occ)
    assert blocks[r_ // f, c_ // f].all()
    free_blocks = ~blocks.astype(bool)
    padded = np.zeros((m["rows"] * f, m["cols"] * f), dtype=bool)
    padded[:3000, :2500] = occ
    assert not padded.reshape(m["rows"], f, m["cols"], f).any(axis=(1, 3))[free_blocks].any()
    assert m["full_rows"] == 3000 and m["left_m"] == -10.0 and m["top_m"] == pytest.approx(-20.0 + 150.0)


@pytest.mark.parametrize(("rows", "cols", "cap", "want"), [(40, 40, 1 << 20, 1), (1024, 1024, 1 << 20, 1),
                                                          (1025, 1024, 1 << 20, 2), (10, 10, 1, 10),
                                                          (7, 3, 4, 3)])
def test_downsample_factor_is_the_smallest_that_fits(rows, cols, cap, want):
    f = downsample_factor(rows, cols, cap)
    assert f == want
    assert -(-rows // f) * -(-cols // f) <= cap
    assert f == 1 or -(-rows // (f - 1)) * -(-cols // (f - 1)) > cap


def test_bad_input_is_refused_with_the_reason(tmp_path, home, short_run):
    sc, grid = home
    r, samples = short_run
    with pytest.raises(InvalidParameterError, match="at least one run"):
        write_viewer(tmp_path / "v.html", [], grid)
    with pytest.raises(InvalidParameterError, match="one entry per step"):
        run_from_episode(r, samples=samples[:-1])
    bad = list(samples)
    bad[3] = StepSamples(np.zeros((5, 4)), 0)
    with pytest.raises(InvalidParameterError, match="step 3: rollouts must be a finite"):
        run_from_episode(r, samples=bad)
    bad[3] = (samples[3].rollouts_xy_m, len(samples[3].rollouts_xy_m))
    with pytest.raises(InvalidParameterError, match="step 3: chosen index"):
        run_from_episode(r, samples=bad)
    with pytest.raises(InvalidParameterError, match="inflated map shape"):
        write_viewer(tmp_path / "v.html", [r], grid, GridMap(np.zeros((3, 3), dtype=bool)))
    broken = dataclasses.replace(run_from_episode(r), v_mps=np.zeros(2))
    with pytest.raises(InvalidParameterError, match="v_mps has 2 entries"):
        write_viewer(tmp_path / "v.html", [broken], grid)
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_a_label_cannot_break_out_of_the_page(tmp_path, home, short_run):
    sc, grid = home
    r, _ = short_run
    out = write_viewer(tmp_path / "v.html", [run_from_episode(r, "</script><b>x")], grid, title="a <b> & c")
    html = out.read_text()
    assert "</script><b>" not in html and "<title>a &lt;b&gt; &amp; c</title>" in html
    assert page_data(out)["runs"][0]["label"] == "</script><b>x"


def test_navigate_writes_the_viewer_beside_the_other_outputs(tmp_path, capsys):
    from homenav.cli import main

    out = tmp_path / "o"
    code = main(["navigate", "--compare", "policy=fixed,fuzzy", "--time-limit", "2", "--no-animation",
                 "--out", str(out)])
    assert code == 0
    capsys.readouterr()
    d = page_data(out / "viewer.html")
    assert [x["label"] for x in d["runs"]] == ["policy=fixed", "policy=fuzzy"]
    assert d["map"]["inflated"] is not None
    rows = (out / "steps_policy-fuzzy.csv").read_text().splitlines()
    assert len(rows) - 1 == d["runs"][1]["n_steps"]
