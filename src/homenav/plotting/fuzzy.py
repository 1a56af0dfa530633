"""Figures of the fuzzy weight controller: membership functions (paper Fig. 3) and control
surfaces (paper Fig. 4).

Built on a bare ``matplotlib.figure.Figure`` (no pyplot, no GUI backend) and written atomically.
Each function returns the paths it wrote, so the reproduction report can embed them.
"""

from __future__ import annotations

import functools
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


def memberships_figure(controller: FuzzyController) -> Figure:
    """Every variable's membership functions, one panel each (paper Figure 3).

    Outputs with identical sets (as in the paper) share one panel.

    Parameters
    ----------
    controller : FuzzyController
        The controller to draw (e.g. :func:`homenav.local.fuzzy.paper_controller`).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from homenav.local.fuzzy import paper_controller
    >>> len(memberships_figure(paper_controller()).axes)  # e, d, and the three shared outputs
    3
    """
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
    return fig


def plot_memberships(controller: FuzzyController, path: str | os.PathLike) -> Path:
    """Write :func:`memberships_figure` to the PNG ``path`` atomically; returns the path."""
    path = Path(path)
    fig = memberships_figure(controller)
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


#: ``(elevation, azimuth)`` in degrees of every surface panel. One viewpoint for all three, so that
#: the panels compare at a glance (the axes lie the same way in each). Why this one: beta falls and
#: gamma rises with d, so a camera on the d axis sees one of them from its high side, a wall hiding
#: the rest; this camera looks across both axes from the corner of large e and small d, from where
#: the low and the high part of all three surfaces show.
SURFACE_VIEW = (30.0, -40.0)


def surfaces_figure(controller: FuzzyController, n: int = 61, outputs: tuple[str, ...] | None = None
                    ) -> Figure:
    """The control surfaces alpha(e, d), beta(e, d), gamma(e, d) (raw centroids; paper Figure 4).

    All panels share :data:`SURFACE_VIEW`; each axes is zoomed out a little so that its z label
    stays inside the canvas (3-D axes are not laid out by constrained layout).

    Parameters
    ----------
    controller : FuzzyController
        The controller to draw.
    n : int
        Grid points per input axis (>= 2).
    outputs : tuple of str, optional
        The outputs to draw, one panel each (default: all of them).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InvalidParameterError
        If ``n`` is not an integer >= 2 or an output name is unknown.

    Examples
    --------
    >>> from homenav.local.fuzzy import paper_controller
    >>> fig = surfaces_figure(paper_controller(), n=5)
    >>> {(ax.elev, ax.azim) for ax in fig.axes} == {SURFACE_VIEW}
    True
    """
    E, D, raw = surface_grid(controller, n)
    names = list(controller.engine.output_names)
    outputs = tuple(names) if outputs is None else tuple(outputs)
    for name in outputs:
        if name not in names:
            raise InvalidParameterError(f"unknown fuzzy output '{name}'; valid: {', '.join(names)}")
    fig = Figure(figsize=(5.0 * len(outputs), 4.2), layout="constrained")
    for i, name in enumerate(outputs):
        k = names.index(name)
        ax = fig.add_subplot(1, len(outputs), i + 1, projection="3d")
        ax.plot_surface(E, D, raw[:, :, k], cmap="viridis", linewidth=0, antialiased=True)
        ax.set_xlabel(LABELS["e"], fontsize=8)
        ax.set_ylabel(LABELS["d"], fontsize=8)
        ax.set_zlabel(LABELS.get(name, name), fontsize=8)
        ax.set_zlim(0, 1)
        ax.view_init(elev=SURFACE_VIEW[0], azim=SURFACE_VIEW[1])
        ax.set_box_aspect(None, zoom=0.9)
        if len(outputs) > 1:
            ax.set_title(f"{name}(e, d)", fontsize=9)
    title = "Control surfaces" if len(outputs) > 1 else f"{outputs[0]}(e, d)"
    fig.suptitle(f"{title} ({controller.name})")
    return fig


def plot_surfaces(controller: FuzzyController, path_or_dir: str | os.PathLike, n: int = 61) -> list[Path]:
    """Write :func:`surfaces_figure`: one figure of all three surfaces, or one file each.

    If ``path_or_dir`` ends in ``.png`` and is not an existing folder, all three go into that
    one file; otherwise it is a folder and each surface gets its own file
    (:data:`SURFACE_FILES`). Returns the paths written.
    """
    target = Path(path_or_dir)
    if target.suffix.lower() == ".png" and not target.is_dir():
        fig = surfaces_figure(controller, n)
        atomic_save(target, lambda tmp: fig.savefig(tmp, dpi=120))
        return [target]
    written = []
    for name in controller.engine.output_names:
        fig = surfaces_figure(controller, n, outputs=(name,))
        path = target / SURFACE_FILES.get(name, f"fuzzy_surface_{name}.png")
        atomic_save(path, functools.partial(fig.savefig, dpi=120))
        written.append(path)
    return written
