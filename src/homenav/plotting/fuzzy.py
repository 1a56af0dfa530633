"""Figures of the fuzzy weight controller: membership functions (paper Fig. 3) and control
surfaces (paper Fig. 4).

Built on a bare ``matplotlib.figure.Figure`` (no pyplot, no GUI backend) and written atomically.
Each function returns the paths it wrote, so the reproduction report can embed them.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from homenav.errors import InvalidParameterError
from homenav.fileio import atomic_save
from homenav.local.fuzzy.engine import Variable
from homenav.local.fuzzy.paper import FuzzyController

#: axis labels of the paper controller's variables
LABELS = {
    "e": "heading deviation e [rad]",
    "d": "obstacle distance d [m]",
    "alpha": "heading weight α",
    "beta": "clearance weight β",
    "gamma": "velocity weight γ",
}
SURFACE_FILES = {"alpha": "fuzzy_surface_alpha.png", "beta": "fuzzy_surface_beta.png",
                 "gamma": "fuzzy_surface_gamma.png"}


def _draw_variable(ax, var: Variable, title: str) -> None:
    x = np.linspace(var.lo, var.hi, 601)
    for label, ms in var.sets:
        ax.plot(x, ms.membership(x), label=label, linewidth=1.8)
    ax.set_xlim(var.lo, var.hi)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel(title)
    ax.set_ylabel("membership")
    ax.grid(alpha=0.3)
    ax.legend(loc="center right", fontsize=8)
    if var.name == "e":
        ticks = [0, math.pi / 6, math.pi / 3, math.pi / 2, 2 * math.pi / 3, 5 * math.pi / 6, math.pi]
        ax.set_xticks(ticks, ["0", "π/6", "π/3", "π/2", "2π/3", "5π/6", "π"])


def plot_memberships(controller: FuzzyController, path: str | os.PathLike) -> Path:
    """Draw every variable's membership functions into one PNG at ``path``; returns the path.

    Outputs with identical sets (as in the paper) share one panel.
    """
    path = Path(path)
    engine = controller.engine
    panels: list[tuple[Variable, str]] = [(v, LABELS.get(v.name, v.name)) for v in engine.inputs]
    groups: list[tuple[Variable, list[str]]] = []
    for v in engine.outputs:
        for first, names in groups:
            if first.sets == v.sets:
                names.append(v.name)
                break
        else:
            groups.append((v, [v.name]))
    for first, names in groups:
        title = LABELS.get(names[0], names[0]) if len(names) == 1 else ", ".join(
            LABELS.get(n, n).split()[-1] for n in names) + " (output weights)"
        panels.append((first, title))
    fig = Figure(figsize=(4.2 * len(panels), 3.4), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (var, title) in zip(axes, panels, strict=True):
        _draw_variable(ax, var, title)
    fig.suptitle(f"Membership functions ({controller.name})")
    atomic_save(path, lambda tmp: fig.savefig(tmp, dpi=120))
    return path


def surface_grid(controller: FuzzyController, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(E, D, raw)``: an ``n × n`` grid over both input universes and the (n, n, 3) raw outputs."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise InvalidParameterError(f"surface grid size must be an integer >= 2, got {n!r}")
    e_var, d_var = controller.engine.inputs
    e = np.linspace(e_var.lo, e_var.hi, n)
    d = np.linspace(d_var.lo, d_var.hi, n)
    E, D = np.meshgrid(e, d, indexing="ij")
    raw = controller.infer_many(E, D).reshape(n, n, -1)
    return E, D, raw


#: the two viewpoints a surface is drawn from: MATLAB's default 3-D view (az -37.5, el 30, which
#: ``gensurf`` and so presumably the paper's Figure 4 use) and the one opposite it
VIEW_AZIMUTHS = (-130.0, 50.0)


def view_azimuth(E: np.ndarray, D: np.ndarray, z: np.ndarray) -> float:
    """The azimuth of :data:`VIEW_AZIMUTHS` from which ``z`` rises away from the viewer.

    Why: seen from its high side a surface hides its low part behind a wall (beta, high where
    obstacles are near, was unreadable from MATLAB's default view). The surface's mean slope on
    axes scaled to the unit square decides; matplotlib's azimuth points from the plot towards the
    camera.
    """
    ze = float(np.mean(z[-1, :]) - np.mean(z[0, :]))  # rise along e (axis 0 of the grid)
    zd = float(np.mean(z[:, -1]) - np.mean(z[:, 0]))  # rise along d
    def towards_camera(az: float) -> float:
        a = math.radians(az)
        return math.cos(a) * ze + math.sin(a) * zd
    return min(VIEW_AZIMUTHS, key=towards_camera)


def plot_surfaces(controller: FuzzyController, path_or_dir: str | os.PathLike, n: int = 61) -> list[Path]:
    """Draw the control surfaces alpha(e, d), beta(e, d), gamma(e, d) (raw centroids).

    If ``path_or_dir`` ends in ``.png`` all three go into that one figure; otherwise it is a
    directory and each surface gets its own file (:data:`SURFACE_FILES`). Returns the paths.
    """
    target = Path(path_or_dir)
    E, D, raw = surface_grid(controller, n)
    names = controller.engine.output_names

    def draw(ax, k: int) -> None:
        ax.plot_surface(E, D, raw[:, :, k], cmap="viridis", linewidth=0, antialiased=True)
        ax.set_xlabel(LABELS["e"], fontsize=8)
        ax.set_ylabel(LABELS["d"], fontsize=8)
        ax.set_zlabel(LABELS.get(names[k], names[k]), fontsize=8)
        ax.set_zlim(0, 1)
        ax.view_init(elev=28, azim=view_azimuth(E, D, raw[:, :, k]))

    if target.suffix.lower() == ".png":
        fig = Figure(figsize=(15, 4.8), layout="constrained")
        for k in range(len(names)):
            draw(fig.add_subplot(1, len(names), k + 1, projection="3d"), k)
        fig.suptitle(f"Control surfaces ({controller.name})")
        atomic_save(target, lambda tmp: fig.savefig(tmp, dpi=120))
        return [target]
    written = []
    for k, name in enumerate(names):
        fig = Figure(figsize=(6, 4.8), layout="constrained")
        draw(fig.add_subplot(1, 1, 1, projection="3d"), k)
        fig.suptitle(f"{name}(e, d) ({controller.name})")
        path = target / SURFACE_FILES.get(name, f"fuzzy_surface_{name}.png")
        atomic_save(path, lambda tmp, fig=fig: fig.savefig(tmp, dpi=120))
        written.append(path)
    return written
