"""Every figure homenav draws keeps its text on the canvas; what it shows is what happened.

Each figure is rendered with Agg and every drawn artist's window extent (clipped where the artist
clips) is checked against the figure's box; the check itself is shown to catch a label pushed off
the canvas. Navigation figures use real episodes (a PSO run on the home map that collides at
6.8 s, a fuzzy one that arrives), so the obstacle drawn at a collision is the obstacle hit.
Runtime: ~15 s (the episodes dominate).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from homenav.local.fuzzy import paper_controller, perturbed_controller
from homenav.maps import GridMap, load_builtin
from homenav.plotting import fuzzy as fz
from homenav.plotting import navigation as nav
from homenav.plotting.planning import plan_figure
from homenav.plotting.style import JUMP_POINTS, TURNING_POINTS
from homenav.search import make_planner
from homenav.sim import Scenario, run_episode

TOL_PX = 1.0


def artists_off_canvas(fig: Figure) -> list[str]:
    """Names of the drawn artists whose extent leaves ``fig`` (empty list: all inside)."""
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    W, H = fig.bbox.width, fig.bbox.height
    bad = []

    def check(name, bb):
        if bb is None or (bb.width == 0 and bb.height == 0):
            return
        if bb.x0 < -TOL_PX or bb.y0 < -TOL_PX or bb.x1 > W + TOL_PX or bb.y1 > H + TOL_PX:
            bad.append(f"{name}: {np.round(bb.extents).tolist()} outside {W:.0f} x {H:.0f}")

    def texts_of(ax):
        out = [ax.title, ax._left_title, ax._right_title]
        if ax.axison:
            axes = [ax.xaxis, ax.yaxis] + ([ax.zaxis] if hasattr(ax, "zaxis") else [])
            for axis in axes:
                out.append(axis.label)
                drawn = axis._update_ticks()  # the ticks inside the view limits, which are drawn
                out += [t.label1 for t in drawn] + [t.label2 for t in drawn]
        leg = ax.get_legend()
        return out + ([leg] if leg else []) + list(ax.texts)

    for i, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        for t in texts_of(ax):
            if not t.get_visible() or (hasattr(t, "get_text") and not t.get_text()):
                continue
            check(f"axes {i} {type(t).__name__} {getattr(t, 'get_text', lambda: '')()!r}",
                  t.get_tightbbox(renderer) if t.get_clip_on() else t.get_window_extent(renderer))
        check(f"axes {i} (all drawn children)", ax.get_tightbbox(renderer))
    for leg in fig.legends:
        check("figure legend", leg.get_window_extent(renderer))
    for t in fig.texts:
        check(f"figure text {t.get_text()!r}", t.get_window_extent(renderer))
    if fig._suptitle is not None:
        check(f"suptitle {fig._suptitle.get_text()!r}", fig._suptitle.get_window_extent(renderer))
    return bad


# ----------------------------------------------------------------------------- the checker works
def test_the_checker_catches_a_label_off_the_canvas():
    fig = Figure(figsize=(3, 2))
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.96))  # no room for tick labels
    ax.set_xlabel("x [m]")
    assert any("x [m]" in b for b in artists_off_canvas(fig))
    fig2 = Figure(figsize=(3, 2), layout="constrained")
    ax2 = fig2.add_subplot()
    ax2.set_xlabel("x [m]")
    assert artists_off_canvas(fig2) == []
    fig3 = Figure(figsize=(2, 2), layout="constrained")
    ax3 = fig3.add_subplot()
    hs = [ax3.plot([0, 1], label=f"entry {i}")[0] for i in range(6)]
    fig3.legend(handles=hs, loc="outside lower center", ncols=6)
    assert any("legend" in b for b in artists_off_canvas(fig3))


# ----------------------------------------------------------------------------- episodes
@pytest.fixture(scope="module")
def episodes():
    """The paper's configuration (the figures of its method): fixed (seed 0: a long run), fuzzy
    (arrives), pso (collides with obstacle 0 at 6.8 s; 6.9 s where numpy's AVX-512 math rounds
    differently, README "Conventions")."""
    base = Scenario(config="paper")
    out = {}
    for policy, limit in (("fixed", 12.0), ("fuzzy", 60.0), ("pso", 60.0)):
        out[policy] = run_episode(dataclasses.replace(base, policy=policy, policy_params={},
                                                      time_limit_s=limit), seed=0)
    assert out["pso"].metrics.outcome == "collision" and out["fuzzy"].metrics.outcome == "reached"
    return out


@pytest.fixture(scope="module")
def home():
    return Scenario().load_grid()


def test_trajectory_figures_fit(episodes, home):
    runs = [episodes[p] for p in ("fixed", "fuzzy", "pso")]
    for fig in (nav.trajectory_figure(home, runs[:1]),
                nav.trajectory_figure(home, runs, ["fixed-weight DWA", "fuzzy DWA", "PSO-DWA"])):
        assert artists_off_canvas(fig) == []
        ax = fig.axes[0]
        fig.canvas.draw()
        # no empty band: the map and its labels (or the legend, where wider) span the width, and
        # title, map, labels and legend stack up the height
        r = fig.canvas.get_renderer()
        W, H = fig.bbox.width, fig.bbox.height
        tight, leg = ax.get_tightbbox(r), fig.legends[0].get_window_extent(r)
        assert max(tight.width, leg.width) >= 0.95 * W
        assert tight.height + leg.height >= 0.93 * H
        assert ax.get_position(original=False).bounds == pytest.approx(ax.get_position(original=True).bounds)


def _end_discs(ax, color):
    from matplotlib.colors import to_rgba

    return [p for p in ax.patches if isinstance(p, Circle)
            and np.allclose(p.get_edgecolor()[:3], to_rgba(color)[:3])]


def test_obstacles_are_drawn_when_each_run_ended(episodes, home):
    runs = [episodes[p] for p in ("fixed", "fuzzy", "pso")]
    fig = nav.trajectory_figure(home, runs, ["fixed", "fuzzy", "pso"])
    ax = fig.axes[0]
    for i, r in enumerate(runs):
        color = nav._RUN_COLORS[i]
        discs = _end_discs(ax, color)
        robot = [d for d in discs if d.get_radius() == pytest.approx(r.scenario.robot.radius_m)
                 and np.allclose(d.center, r.trajectory_xy_m[-1])]
        obstacles = [d for d in discs if d not in robot]
        assert len(robot) == 1
        assert sorted(tuple(np.round(d.center, 9)) for d in obstacles) == sorted(
            tuple(np.round(xy, 9)) for xy in r.obstacle_xy_m[-1])
        times = [t.get_text() for t in ax.texts if t.get_color() == color]
        assert times == [f"{r.metrics.navigation_time_s:.1f} s"]
    # the PSO run hit obstacle 0: drawn where it was at that moment, touching the robot
    pso = runs[2]
    assert "moving obstacle 0" in pso.metrics.reason
    gap = np.hypot(*(pso.obstacle_xy_m[-1, 0] - pso.trajectory_xy_m[-1]))
    assert gap <= pso.scenario.robot.radius_m + pso.obstacle_radii_m[0] + 1e-9
    # ... and not where the first run's end left it (the figure's old fault)
    assert np.hypot(*(runs[0].obstacle_xy_m[-1, 0] - pso.trajectory_xy_m[-1])) > 0.5
    labels = {t.get_text() for t in fig.legends[0].get_texts()}
    assert f"robot: pso (collision, {pso.metrics.navigation_time_s:.1f} s)" in labels
    assert 6.0 < pso.metrics.navigation_time_s < 7.5


def test_time_series_figures_fit(episodes):
    runs = [episodes[p] for p in ("fixed", "fuzzy", "pso")]
    for fig in (nav.velocity_figure(runs[:1]), nav.velocity_figure(runs), nav.weights_figure(runs[1:2]),
                nav.weights_figure(runs)):
        assert artists_off_canvas(fig) == []


def test_animation_background_fits(episodes, home):
    for size in (320, 480):
        fig, ax = nav.animation_background(home, episodes["fuzzy"], size)
        assert artists_off_canvas(fig) == []
        assert ax.get_xlabel() == "x [m]"


# ----------------------------------------------------------------------------- planning
@pytest.fixture(scope="module")
def home_query():
    info = load_builtin("home")
    g = info.grid
    return g, tuple(g.world_to_cell(info.start_xy_m)), tuple(g.world_to_cell(info.goal_xy_m))


@pytest.mark.parametrize("planners", [("adaptive-jps",), ("dijkstra",), ("jps", "dijkstra"),
                                      ("dijkstra", "astar-euclidean", "jps", "adaptive-jps")])
def test_plan_figures_fit_and_name_points_as_the_table(home_query, planners):
    g, s, t = home_query
    results, masks = [], {}
    for name in planners:
        r, e, tch = make_planner(name).plan_traced(g, s, t)
        results.append(r)
        masks[name] = (e, tch)
    fig = plan_figure(g, results, s, t, masks=masks)
    assert artists_off_canvas(fig) == []
    (legend,) = fig.legends
    texts = {x.get_text() for x in legend.get_texts()}
    want = {JUMP_POINTS if "jps" in p else TURNING_POINTS for p in planners}
    assert {"touched", "expanded", "path", "start", "goal"} | want == texts


def test_plan_figure_fits_wide_and_tall_maps():
    for shape in ((8, 60), (60, 8)):
        occ = np.zeros(shape, dtype=bool)
        g = GridMap(occ, 0.1, name="a map with a rather long name for its panel")
        s, t = (0, 0), (shape[0] - 1, shape[1] - 1)
        res = [make_planner(p).plan(g, s, t) for p in ("dijkstra", "weighted-astar", "adaptive-jps")]
        assert artists_off_canvas(plan_figure(g, res, s, t)) == []


# ----------------------------------------------------------------------------- fuzzy
@pytest.mark.parametrize("controller", [paper_controller(), perturbed_controller(1, resolution=101)],
                         ids=["paper", "perturbed"])
def test_fuzzy_figures_fit(controller):
    assert artists_off_canvas(fz.memberships_figure(controller)) == []
    assert artists_off_canvas(fz.surfaces_figure(controller, n=11)) == []
    for name in controller.engine.output_names:
        assert artists_off_canvas(fz.surfaces_figure(controller, n=11, outputs=(name,))) == []


def test_surfaces_share_one_viewpoint():
    fig = fz.surfaces_figure(paper_controller(), n=11)
    assert [(ax.elev, ax.azim) for ax in fig.axes] == [fz.SURFACE_VIEW] * 3
    assert [ax.get_zlabel() for ax in fig.axes] == [fz.LABELS[k] for k in ("alpha", "beta", "gamma")]
    with pytest.raises(Exception, match="unknown fuzzy output 'delta'"):
        fz.surfaces_figure(paper_controller(), n=5, outputs=("delta",))
