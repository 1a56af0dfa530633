"""Figures of failed benchmark episodes: where and when the robot failed, and what was there then.

:func:`failure_figure` draws the episode as :func:`homenav.plotting.navigation.trajectory_figure`
does, then marks the failure point (where the robot stalled, oscillated or collided) and draws the
moving obstacles at the moment of the failure -- not at the episode's end, which for a collision
is the same instant but for a stall can be a minute later.
"""

from __future__ import annotations

import math
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.patches import Circle

from homenav.plotting.navigation import legend_handles, save_figure, trajectory_figure
from homenav.plotting.style import layout_map_figure


def failure_figure(result, diagnosis: dict) -> Figure:
    """The trajectory figure of ``result`` with the failure of ``diagnosis`` marked.

    ``diagnosis`` holds ``cause``, ``cause_t_s``, ``cause_x_m``, ``cause_y_m`` and ``detail`` (a row
    of :func:`homenav.experiments.evaluate.run_task`).
    """
    cause = diagnosis["cause"]
    # two lines: the cause, then its detail (a long detail on one line ran under the legend)
    detail = str(diagnosis.get("detail", ""))
    detail = detail if len(detail) <= 90 else detail[:89] + "…"
    fig = trajectory_figure(result.scenario.load_grid(), [result],
                            title=f"{result.scenario.name}: {cause}" + (f"\n{detail}" if detail else ""))
    ax = fig.axes[0]
    t = float(diagnosis.get("cause_t_s", math.nan))
    x, y = float(diagnosis.get("cause_x_m", math.nan)), float(diagnosis.get("cause_y_m", math.nan))
    n = len(result.obstacle_xy_m)
    if n and math.isfinite(t):
        k = int(min(max(round(t / result.scenario.robot.dt_s), 0), n - 1))
        for j, r in enumerate(result.obstacle_radii_m):
            ax.add_patch(Circle(result.obstacle_xy_m[k, j], r, facecolor="none", edgecolor="black",
                                linewidth=1.5, linestyle=":", zorder=8))
        kt = min(k, len(result.trajectory_xy_m) - 1)
        ax.add_patch(Circle(result.trajectory_xy_m[kt], result.scenario.robot.radius_m, facecolor="none",
                            edgecolor="#d62728", linewidth=1.5, zorder=8))
    if math.isfinite(x) and math.isfinite(y):
        ax.scatter([x], [y], marker="X", s=160, c="#d62728", edgecolors="white", linewidths=1.0, zorder=9,
                   label=f"{cause} at t = {t:.1f} s")
        for leg in list(fig.legends) + ([ax.legend_] if ax.legend_ else []):
            leg.remove()
        # laid out again with the marker's entry: the map, its title and the legend under it
        layout_map_figure(fig, ax, legend_handles(ax, 1), map_width_in=6.5)
    return fig


def save_failure_figure(result, diagnosis: dict, path) -> Path:
    """Draw :func:`failure_figure` and save it to ``path`` (PNG, atomically)."""
    return save_figure(failure_figure(result, diagnosis), path)


def failure_figure_path(folder: Path, task) -> Path:
    """``folder/<map>-pair<k>-<config>-<policy>.png`` for a benchmark task."""
    name = f"{task.entry.label}-pair{task.pair_index}-{task.config}-{task.policy}"
    if task.movers > 0:
        name += f"-movers{task.movers}"
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name)
    return Path(folder) / f"{safe}.png"


__all__ = ["failure_figure", "failure_figure_path", "save_failure_figure"]
