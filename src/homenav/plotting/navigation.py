"""Figures of navigation episodes (the paper's Figures 6-10) and the episode animation.

* :func:`trajectory_figure` -- map, global path, jump points, the waypoints actually tracked,
  robot path(s) and obstacle paths (Figures 6 and 8); several episodes overlay for comparisons;
* :func:`velocity_figure` -- commanded v(t) and omega(t) (Figures 7 and 10);
* :func:`weights_figure` -- alpha, beta, gamma over time (Figure 9);
* :func:`save_animation` -- a GIF (Pillow) or MP4 (ffmpeg) of the episode.

Each ``*_figure`` builds a new Matplotlib figure (object API, no pyplot state) and returns it.
Map drawing is :func:`homenav.plotting.style.draw_grid`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from homenav.fileio import atomic_save
from homenav.plotting.style import COLORS, draw_cells, draw_grid, layout_map_figure, point_label
from homenav.plotting.view import view_limits_of

_RUN_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")


def _labels(results, labels):
    if labels is None:
        labels = [f"{r.scenario.strategy} / {r.scenario.policy}" for r in results]
    return list(labels)


def _end_label(result) -> str:
    return f"{result.metrics.outcome}, {result.metrics.navigation_time_s:.1f} s"


def draw_episode(ax, result, color: str = _RUN_COLORS[0], label: str | None = None,
                 show_plan: bool = True, show_obstacles: bool = True, show_end: bool = True) -> None:
    """Draw one episode on ``ax`` (the map must already be drawn).

    ``show_plan``: the global path and its jump (or turning) points; ``show_obstacles``: the
    obstacles' lanes; ``show_end``: the robot and every obstacle where they were when the episode
    ended -- at the collision for a collision, at the arrival for an arrival -- edged in
    ``color`` so that several runs' end moments can be told apart (obstacles do not wait for the
    robot, so each run ends with them elsewhere).
    """
    if show_plan and len(result.path_xy_m):
        p = result.path_xy_m
        ax.plot(p[:, 0], p[:, 1], "--", color=COLORS["path"], lw=1.5, zorder=3, label="global path")
        j = result.jump_points_xy_m
        ax.scatter(j[:, 0], j[:, 1], s=26, c=COLORS["jump_points"], zorder=4,
                   label=point_label(result.scenario.planner), edgecolors="white", linewidths=0.5)
    if show_obstacles:
        _draw_world_changes(ax, result)
        for k, spec in enumerate(result.scenario.obstacles):
            ax.plot([spec.start_xy_m[0], spec.end_xy_m[0]], [spec.start_xy_m[1], spec.end_xy_m[1]],
                    color="#777777", lw=5, alpha=0.25, zorder=2, solid_capstyle="round",
                    label="obstacle paths" if k == 0 else None)
    # the waypoints as logged: a replan replaces the navigator's list, so indices alone are ambiguous
    log = result.log
    w = (np.unique(np.stack([log.waypoint_x_m, log.waypoint_y_m], axis=1), axis=0) if len(log)
         else np.zeros((0, 2)))
    if len(w):
        ax.scatter(w[:, 0], w[:, 1], s=70, facecolors="none", edgecolors=color, linewidths=1.5, zorder=5,
                   label="waypoints tracked")
    t = result.trajectory_xy_m
    ax.plot(t[:, 0], t[:, 1], color=color, lw=2, zorder=6,
            label=f"robot: {label} ({_end_label(result)})" if label else f"robot ({_end_label(result)})")
    if getattr(result, "perception", None) is not None:
        e = result.perception.est_xy_m
        ax.plot(e[:, 0], e[:, 1], ":", color="black", lw=1.0, zorder=6, label="pose estimate")
    if not show_end:
        return
    obstacles = np.asarray(result.obstacle_xy_m)
    for k, xy in enumerate(obstacles[-1] if obstacles.size else np.zeros((0, 2))):
        ax.add_patch(Circle((float(xy[0]), float(xy[1])), result.obstacle_radii_m[k], facecolor="#777777",
                            alpha=0.55, zorder=4, edgecolor=color, linewidth=1.6, linestyle="--"))
    ax.add_patch(Circle((float(t[-1, 0]), float(t[-1, 1])), result.scenario.robot.radius_m, color=color,
                        alpha=0.75, zorder=6))
    ax.annotate(f"{result.metrics.navigation_time_s:.1f} s", t[-1], xytext=(6, -10),
                textcoords="offset points", fontsize=7, color=color, zorder=8, clip_on=True,
                annotation_clip=True)


def _draw_world_changes(ax, result) -> None:
    """The world's cells the map lacks (unmapped objects, closed doors), in their own colour."""
    s = result.scenario
    if not (getattr(s, "unmapped", ()) or getattr(s, "closed_doors", ())):
        return
    grid = s.load_grid()
    extra = s.world_grid().occupied & ~grid.occupied
    draw_cells(ax, grid, extra, COLORS["unmapped"], alpha=0.9, zorder=2)
    ax.plot([], [], "s", color=COLORS["unmapped"], label="not on the map (box, closed door)")


def legend_handles(ax, n_runs: int) -> list:
    """The axes' labelled artists, each label once, plus a key to the end-moment discs."""
    from matplotlib.lines import Line2D

    handles, names = ax.get_legend_handles_labels()
    seen: dict = {}
    for h, n in zip(handles, names, strict=True):
        if n == "waypoints tracked" and n_runs > 1:
            h = Line2D([], [], ls="none", marker="o", mfc="none", mec="black", ms=7, label=n)
        seen.setdefault(n, h)
    seen["end"] = Line2D([], [], ls="none", marker="o", ms=11, mfc="#777777", mec="black", alpha=0.6,
                         mew=1.2, label="obstacles (grey) and robot at the run's end")
    return list(seen.values())


def view_limits(grid, results: Sequence, pad_m: float = 0.5) -> tuple[float, float, float, float]:
    """``(left, right, bottom, top)`` in metres: the map's free cells and everything the episodes
    visited (:func:`homenav.plotting.view.view_limits_of`)."""
    pts = []
    for r in results:
        pts += [r.trajectory_xy_m, np.array([r.scenario.start_xy_m, r.scenario.goal_xy_m], dtype=float),
                r.path_xy_m]
        for o in r.scenario.obstacles:
            pts.append(np.array([o.start_xy_m, o.end_xy_m], dtype=float))
    return view_limits_of(grid, pts, pad_m)


def trajectory_figure(grid, results: Sequence, labels: Sequence[str] | None = None,
                      title: str | None = None) -> Figure:
    """Map, global path, jump points, tracked waypoints, robot and obstacle paths (paper Figs 6/8).

    ``grid`` is drawn as given: pass the raw map, not the inflated grid the path was planned on.
    Each run's robot and the obstacles are drawn where they were when that run ended (its
    collision or arrival), edged in the run's colour and marked with the time. The legend sits
    under the map, in as many columns as fit, and the figure is cut to the map's aspect so that
    no band of the canvas is left empty.
    """
    labels = _labels(results, labels)
    left, right, bottom, top = view_limits(grid, results)
    fig = Figure()
    ax = fig.add_subplot()
    draw_grid(ax, grid)
    ax.set_xlim(left, right)
    ax.set_ylim(bottom, top)
    for i, (r, lab) in enumerate(zip(results, labels, strict=True)):
        draw_episode(ax, r, _RUN_COLORS[i % len(_RUN_COLORS)], lab if len(results) > 1 else None,
                     show_plan=i == 0, show_obstacles=i == 0)
    r0 = results[0]
    (sx, sy), (gx, gy) = r0.scenario.start_xy_m, r0.scenario.goal_xy_m  # a result's scenario is resolved
    ax.scatter(sx, sy, marker="^", s=110, c=COLORS["start"], zorder=7, label="start")
    ax.scatter(gx, gy, marker="*", s=170, c=COLORS["goal"], zorder=7, label="goal",
               edgecolors="black", linewidths=0.5)
    ax.set_title(title or f"{r0.scenario.name}: trajectory")
    layout_map_figure(fig, ax, legend_handles(ax, len(results)), map_width_in=6.5)
    return fig


def velocity_figure(results: Sequence, labels: Sequence[str] | None = None) -> Figure:
    """Commanded linear and angular velocity over time (paper Figures 7 and 10)."""
    labels = _labels(results, labels)
    fig = Figure(figsize=(8, 5), constrained_layout=True)
    ax_v, ax_w = fig.subplots(2, 1, sharex=True)
    for i, (r, lab) in enumerate(zip(results, labels, strict=True)):
        c = _RUN_COLORS[i % len(_RUN_COLORS)]
        ax_v.plot(r.log.t_s, r.log.v_mps, color=c, label=lab)
        ax_w.plot(r.log.t_s, np.degrees(r.log.omega_radps), color=c, label=lab)
    ax_v.set_ylabel("v [m/s]")
    ax_w.set_ylabel("ω [°/s]")
    ax_w.set_xlabel("t [s]")
    ax_v.set_title("linear and angular velocity")
    ax_v.legend(fontsize=8)
    for a in (ax_v, ax_w):
        a.grid(alpha=0.3)
    return fig


def weights_figure(results: Sequence, labels: Sequence[str] | None = None) -> Figure:
    """The DWA weights alpha (heading), beta (clearance), gamma (velocity) over time (paper Figure 9)."""
    labels = _labels(results, labels)
    fig = Figure(figsize=(8, 2.6 * len(results) + 0.6), constrained_layout=True)
    axes = np.atleast_1d(fig.subplots(len(results), 1, sharex=True, squeeze=False)[:, 0])
    for ax, r, lab in zip(axes, results, labels, strict=True):
        ax.plot(r.log.t_s, r.log.alpha, label="α heading")
        ax.plot(r.log.t_s, r.log.beta, label="β clearance")
        ax.plot(r.log.t_s, r.log.gamma, label="γ velocity")
        ax.set_ylim(0, 1)
        ax.set_ylabel("weight")
        ax.set_title(lab, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    return fig


def save_figure(fig: Figure, path, dpi: int = 120) -> Path:
    """Write ``fig`` atomically (format from the suffix)."""
    path = Path(path)
    atomic_save(path, lambda tmp: fig.savefig(tmp, dpi=dpi))
    return path


def animation_background(grid, result, size_px: int = 480):
    """The animation's static frame: ``(figure, axes)`` with the map, the global path, its points
    and the obstacle lanes, on a square canvas of ``size_px`` pixels (constrained layout, so the
    axis labels stay on it)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=(size_px / 100, size_px / 100), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_grid(ax, grid)
    left, right, bottom, top = view_limits(grid, [result])
    ax.set_xlim(left, right)
    ax.set_ylim(bottom, top)
    if len(result.path_xy_m):
        ax.plot(result.path_xy_m[:, 0], result.path_xy_m[:, 1], "--", color=COLORS["path"], lw=1.2)
        jp = result.jump_points_xy_m
        ax.scatter(jp[:, 0], jp[:, 1], s=12, c=COLORS["jump_points"])
    for spec in result.scenario.obstacles:
        ax.plot([spec.start_xy_m[0], spec.end_xy_m[0]], [spec.start_xy_m[1], spec.end_xy_m[1]],
                color="#777777", lw=4, alpha=0.25)
    ax.set_title(f"{result.scenario.name}: {result.scenario.strategy} / {result.scenario.policy}", fontsize=9)
    return fig, ax


def save_animation(grid, result, path, fps: int = 10, max_frames: int = 200, size_px: int = 480) -> Path:
    """Animate ``result`` (robot, its trail, obstacles, the tracked waypoint) into ``path``.

    The static background (map, global path, jump points) is rendered once with Matplotlib; frames
    are drawn on copies of it with Pillow, which is two orders of magnitude faster than re-rendering
    a figure per frame. ``.gif`` is written by Pillow; ``.mp4`` pipes the frames to ``ffmpeg`` (an
    :class:`~homenav.errors.InvalidParameterError` if it is not installed). Long episodes are
    subsampled to at most ``max_frames`` frames. Written atomically.
    """
    from PIL import Image, ImageDraw

    path = Path(path)
    fig, ax = animation_background(grid, result, size_px)
    canvas = fig.canvas
    canvas.draw()
    bg = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    height = bg.size[1]
    tr = ax.transData

    def px(xy):
        d = tr.transform(np.asarray(xy, dtype=float).reshape(-1, 2))
        return np.column_stack([d[:, 0], height - d[:, 1]])

    # Metres -> pixels scale along x (equal aspect).
    scale = float(px([[1.0, 0.0]])[0, 0] - px([[0.0, 0.0]])[0, 0])
    traj = px(result.trajectory_xy_m)
    obs = result.obstacle_xy_m
    obs_px = px(obs.reshape(-1, 2)).reshape(obs.shape) if obs.size else obs
    wps = px(np.column_stack([result.log.waypoint_x_m, result.log.waypoint_y_m])) if len(result.log) else None
    n = len(traj)
    frames_idx = np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))
    dt = result.scenario.robot.dt_s
    r_robot = result.scenario.robot.radius_m * scale
    frames = []
    for i in frames_idx:
        im = bg.copy()
        d = ImageDraw.Draw(im)
        if i > 0:
            d.line([tuple(p) for p in traj[: i + 1]], fill=_RUN_COLORS[0], width=2)
        for k in range(obs.shape[1]):
            cx, cy = obs_px[i, k]
            rk = result.obstacle_radii_m[k] * scale
            d.ellipse([cx - rk, cy - rk, cx + rk, cy + rk], fill="#555555")
        if wps is not None:
            wx, wy = wps[min(i, len(wps) - 1)]
            d.ellipse([wx - 6, wy - 6, wx + 6, wy + 6], outline=_RUN_COLORS[1], width=2)
        cx, cy = traj[i]
        d.ellipse([cx - r_robot, cy - r_robot, cx + r_robot, cy + r_robot], fill=_RUN_COLORS[0])
        d.text((8, 6), f"t = {i * dt:5.1f} s", fill="black")
        frames.append(im)
    if len(frames) and frames_idx[-1] == n - 1:
        frames += [frames[-1]] * max(1, fps)  # hold the last frame for a second
    duration_ms = max(20, int(round(1000 / fps)))
    if path.suffix.lower() == ".mp4":
        atomic_save(path, lambda tmp: _write_mp4(tmp, frames, fps))
    else:
        # One shared palette (from the first frame plus the drawing colours) avoids a quantisation per frame.
        pal = frames[-1].quantize(colors=64, method=Image.Quantize.MEDIANCUT)
        pframes = [f.quantize(palette=pal, dither=Image.Dither.NONE) for f in frames]
        atomic_save(path, lambda tmp: pframes[0].save(tmp, format="GIF", save_all=True,
                                                     append_images=pframes[1:], duration=duration_ms, loop=0))
    return path


def _write_mp4(tmp: str, frames, fps: int) -> None:
    import shutil
    import subprocess

    from homenav.errors import InvalidParameterError

    exe = shutil.which("ffmpeg")
    if exe is None:
        raise InvalidParameterError("writing an MP4 needs ffmpeg on the PATH; use a .gif instead")
    w, h = frames[0].size
    w2, h2 = w - w % 2, h - h % 2
    cmd = [exe, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w2}x{h2}",
           "-r", str(fps), "-i", "-", "-pix_fmt", "yuv420p", "-f", "mp4", tmp]
    data = b"".join(f.crop((0, 0, w2, h2)).tobytes() for f in frames)
    subprocess.run(cmd, input=data, check=True)


def ffmpeg_available() -> bool:
    import shutil

    return shutil.which("ffmpeg") is not None
