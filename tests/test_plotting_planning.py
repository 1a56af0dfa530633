"""Map drawing and planning figures: orientation against GridMap, what is drawn, atomic writes.

Uses hand-built PlanResults (no planner). Runtime about a second.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

from homenav.maps.grid import GridMap
from homenav.plotting import cells_mask, draw_cells, draw_grid
from homenav.plotting.planning import plan_figure, plot_plan, save_plan_figure
from homenav.plotting.style import COLORS
from homenav.search.result import PlanResult


def make_result(planner="jps", found=True):
    path = np.array([[1, 1], [1, 2], [2, 3], [3, 3]]) if found else np.zeros((0, 2), dtype=np.int64)
    jps = path[[0, 1, 2, 3]] if found else path
    cost = 2 + np.sqrt(2) if found else np.inf
    return PlanResult(planner, found, path, jps, cost, cost * 0.5, 5, 9, 12, 1e-4,
                      "" if found else "goal unreachable from start")


@pytest.fixture
def grid():
    occ = np.zeros((5, 7), dtype=bool)
    occ[0, 0] = True  # top-left as drawn
    occ[4, 6] = True  # bottom-right
    return GridMap(occ, resolution_m=0.5, origin_xy_m=(-1.0, 2.0), name="t")


def render(fig, ax):
    """Render ``fig`` once; return ``pixel(xy)``: RGBA (0..1) at world point ``xy`` of ``ax``."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    buf = np.asarray(canvas.buffer_rgba())

    def pixel(xy):
        px, py = ax.transData.transform(xy)
        return buf[buf.shape[0] - 1 - int(round(py)), int(round(px))] / 255.0

    return pixel


def test_draw_grid_puts_each_cell_at_its_world_centre(grid):
    fig = Figure(figsize=(4, 3), dpi=100)
    ax = fig.add_subplot()
    draw_grid(ax, grid)
    assert ax.get_xlim() == pytest.approx(grid.extent_m()[:2])
    assert ax.get_ylim() == pytest.approx(grid.extent_m()[2:])
    occ_rgba = np.array(to_rgba(COLORS["occupied"]))
    free_rgba = np.array(to_rgba(COLORS["free"]))
    pixel = render(fig, ax)
    for r in range(grid.rows):
        for c in range(grid.cols):
            got = pixel(grid.cell_to_world((r, c)))
            want = occ_rgba if grid.occupied[r, c] else free_rgba
            assert got == pytest.approx(want, abs=0.02), (r, c)


def test_draw_cells_shades_only_the_mask(grid):
    fig = Figure(figsize=(4, 3), dpi=100)
    ax = fig.add_subplot()
    draw_grid(ax, grid)
    mask = cells_mask(grid, [[2, 3], [1, 5]])
    assert mask.sum() == 2 and mask[2, 3] and mask[1, 5]
    draw_cells(ax, grid, mask, "#ff0000")
    pixel = render(fig, ax)
    assert pixel(grid.cell_to_world((2, 3))) == pytest.approx([1, 0, 0, 1], abs=0.02)
    assert pixel(grid.cell_to_world((2, 4))) == pytest.approx([1, 1, 1, 1], abs=0.02)
    with pytest.raises(ValueError, match="does not match"):
        draw_cells(ax, grid, np.zeros((2, 2), dtype=bool), "red")


def test_plot_plan_draws_path_jump_points_and_masks(grid):
    fig = Figure()
    ax = fig.add_subplot()
    res = make_result()
    touched = cells_mask(grid, [[1, 1], [1, 2], [1, 3], [2, 3]])
    expanded = cells_mask(grid, [[1, 1]])
    handles = plot_plan(ax, grid, res, (1, 1), (3, 3), expanded=expanded, touched=touched)
    assert [h.get_label() for h in handles] == ["touched", "expanded", "path", "jump points", "start", "goal"]
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == "path"]
    assert np.column_stack(line.get_data()) == pytest.approx(grid.cell_to_world(res.path))
    offsets = {c.get_label(): c.get_offsets() for c in ax.collections}
    assert np.asarray(offsets["jump points"]) == pytest.approx(grid.cell_to_world(res.jump_points))
    assert np.asarray(offsets["start"]) == pytest.approx(grid.cell_to_world([(1, 1)]))
    assert np.asarray(offsets["goal"]) == pytest.approx(grid.cell_to_world([(3, 3)]))
    assert len(ax.get_images()) == 3  # map, touched, expanded
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"touched", "expanded", "path", "jump points", "start", "goal"} <= set(labels)
    assert "cost 3.41" in ax.get_title()
    fig2 = Figure()
    ax2 = fig2.add_subplot()
    plot_plan(ax2, grid, make_result("astar"), (1, 1), (3, 3), legend=False)
    assert ax2.get_legend() is None
    assert {c.get_label() for c in ax2.collections} == {"turning points", "start", "goal"}


def test_unfound_result_draws_no_path(grid):
    fig = Figure()
    ax = fig.add_subplot()
    plot_plan(ax, grid, make_result(found=False), (1, 1), (3, 3))
    assert not [ln for ln in ax.get_lines() if ln.get_label() == "path"]
    assert "no path" in ax.get_title()


def test_plan_figure_one_panel_per_planner(grid):
    results = [make_result(n) for n in ("dijkstra", "astar", "jps", "adaptive-jps")]
    fig = plan_figure(grid, results, (1, 1), (3, 3))
    visible = [ax for ax in fig.axes if ax.axison]
    assert [ax.get_title().split(":")[0] for ax in visible] == ["dijkstra", "astar", "jps", "adaptive-jps"]
    assert len(fig.axes) == 4  # 2 x 2, the paper's Fig. 5 (a)-(d)
    rows = sorted({round(ax.get_position().y0, 3) for ax in visible})
    cols = sorted({round(ax.get_position().x0, 3) for ax in visible})
    assert len(rows) == 2 and len(cols) == 2
    (legend,) = fig.legends  # one legend for all panels
    texts = {t.get_text() for t in legend.get_texts()}
    assert texts == {"path", "jump points", "turning points", "start", "goal"}
    with pytest.raises(ValueError):
        plan_figure(grid, [], (1, 1), (3, 3))


@pytest.mark.parametrize(("n", "max_cols", "shape"), [(1, 3, (1, 1)), (2, 3, (1, 2)), (3, 3, (1, 3)),
                                                      (4, 3, (2, 2)), (5, 3, (2, 3)), (6, 3, (2, 3)),
                                                      (7, 3, (3, 3)), (4, 4, (1, 4)), (3, 1, (3, 1))])
def test_plan_figure_layout_is_balanced(grid, n, max_cols, shape):
    results = [make_result(f"p{i}") for i in range(n)]
    fig = plan_figure(grid, results, (1, 1), (3, 3), max_cols=max_cols)
    assert len(fig.axes) == shape[0] * shape[1]
    assert sum(ax.axison for ax in fig.axes) == n
    gs = fig.axes[0].get_subplotspec().get_gridspec()
    assert (gs.nrows, gs.ncols) == shape


def test_save_plan_figure_is_atomic(grid, tmp_path, monkeypatch):
    out = tmp_path / "sub" / "plan.png"
    save_plan_figure(out, grid, [make_result()], (1, 1), (3, 3))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    before = out.read_bytes()

    def boom(self, *a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(Figure, "savefig", boom)
    with pytest.raises(RuntimeError):
        save_plan_figure(out, grid, [make_result("astar")], (1, 1), (3, 3))
    assert out.read_bytes() == before  # the old file survives a failed write
    assert sorted(p.name for p in out.parent.iterdir()) == ["plan.png"]
