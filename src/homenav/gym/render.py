"""The environment's ``rgb_array`` frames, drawn with numpy alone (no Matplotlib)."""

from __future__ import annotations

import numpy as np

from homenav.maps.grid import GridMap

FREE = (255, 255, 255)
WALL = (60, 60, 60)
PATH = (66, 135, 245)
WAYPOINT = (245, 150, 30)
GOAL = (40, 170, 70)
ROBOT = (220, 40, 40)
MOVER = (140, 60, 200)


class Renderer:
    """Frames of one map: ``frame(episode)`` is an ``(H, W, 3)`` uint8 image, the long side about
    ``size_px`` pixels (at least one pixel per cell), north up."""

    def __init__(self, grid: GridMap, path_xy_m: np.ndarray, size_px: int = 480):
        self.grid = grid
        scale = max(1.0, size_px / max(grid.rows, grid.cols))
        self.h, self.w = int(round(grid.rows * scale)), int(round(grid.cols * scale))
        rows = np.minimum((np.arange(self.h) / scale).astype(int), grid.rows - 1)
        cols = np.minimum((np.arange(self.w) / scale).astype(int), grid.cols - 1)
        occ = grid.occupied[np.ix_(rows, cols)]
        base = np.empty((self.h, self.w, 3), dtype=np.uint8)
        base[:] = FREE
        base[occ] = WALL
        left, right, bottom, top = grid.extent_m()
        self.m_per_px = (right - left) / self.w
        self.px_x = left + (np.arange(self.w) + 0.5) * self.m_per_px
        self.px_y = top - (np.arange(self.h) + 0.5) * ((top - bottom) / self.h)
        self.left, self.top = left, top
        for p in np.asarray(path_xy_m, dtype=float).reshape(-1, 2):
            self._disc(base, p, 0.25 * grid.resolution_m, PATH)
        self.base = base

    def _disc(self, img: np.ndarray, xy, radius_m: float, color) -> None:
        r = max(radius_m, 1.5 * self.m_per_px)
        c0 = int(np.searchsorted(self.px_x, xy[0] - r))
        c1 = int(np.searchsorted(self.px_x, xy[0] + r))
        r0 = int(np.searchsorted(-self.px_y, -(xy[1] + r)))
        r1 = int(np.searchsorted(-self.px_y, -(xy[1] - r)))
        if c1 <= c0 or r1 <= r0:
            return
        dx = self.px_x[c0:c1][None, :] - xy[0]
        dy = self.px_y[r0:r1][:, None] - xy[1]
        img[r0:r1, c0:c1][dx * dx + dy * dy <= r * r] = color

    def frame(self, episode) -> np.ndarray:
        img = self.base.copy()
        st = episode.state
        self._disc(img, episode.goal_xy, 0.12, GOAL)
        self._disc(img, episode.waypoint_xy_m, 0.08, WAYPOINT)
        obs = episode.obstacles
        for p, r in zip(obs.positions_xy_m, obs.radii_m, strict=True):
            self._disc(img, p, float(r), MOVER)
        rr = episode.robot.radius_m
        self._disc(img, st.xy, rr, ROBOT)
        c, s = np.cos(st.theta_rad), np.sin(st.theta_rad)
        for f in np.linspace(0.0, 1.6 * rr, 8):  # the heading
            self._disc(img, (st.x_m + f * c, st.y_m + f * s), 0.0, (0, 0, 0))
        return img
