"""The DWA hot path: roll out every (v, omega) sample and find its minimum clearance.

For each sample the robot moves on an exact arc (closed form from the start pose, so no integration
drift) and is checked at ``t = dt, 2 dt, ..., n_steps dt`` (t = 0 is the same for every sample and
is not a property of the command). At each check the clearance is

    min(static clearance of the robot centre - radius,
        min over moving discs of |centre - disc centre(t)| - radius - disc radius)

with the discs at ``p + v t`` (constant velocity) or ``p`` (frozen). The per-sample minimum is kept,
capped at ``cap_m``; the rollout's clearance search stops at the first check with clearance <= 0
(the sample collides; the value stored is that check's, <= 0), poses are still computed.

Cost: O(samples x steps x (static candidates + discs)); about 4,600 checks at the default
11 x 21 samples over 2 s. :func:`rollout_reference` is the plain-Python version the tests compare
against (iterated :func:`homenav.local.robot.arc_step` and brute-force clearance).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from homenav.local.clearance import static_clearance_kernel, static_clearance_reference
from homenav.local.robot import arc_step


@numba.njit(cache=True)
def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True)
def rollout_kernel(
    x0, y0, th0, v, w, dt, n_steps, robot_radius_m, cap_m,
    occ, offsets, cand_rows, cand_cols, cand_lb, affine, resolution_m,
    obs_pos, obs_vel, obs_r, predict, traj,
):
    """Fill ``min_clear (n,)`` and ``end (n, 3)``; if ``traj.shape[0] == n`` also ``traj (n, steps, 3)``."""
    n = v.shape[0]
    m = obs_r.shape[0]
    min_clear = np.empty(n)
    end = np.empty((n, 3))
    keep = traj.shape[0] == n
    static_cap = cap_m + robot_radius_m
    c0 = math.cos(th0)
    s0 = math.sin(th0)
    for k in range(n):
        vk = v[k]
        wk = w[k]
        best = cap_m
        hit = False
        x = x0
        y = y0
        th = th0
        for step in range(1, n_steps + 1):
            t = step * dt
            th_t = th0 + wk * t
            if abs(wk) < 1e-9:
                x = x0 + vk * t * c0
                y = y0 + vk * t * s0
            else:
                r = vk / wk
                x = x0 + r * (math.sin(th_t) - s0)
                y = y0 - r * (math.cos(th_t) - c0)
            th = _wrap(th_t)
            if keep:
                traj[k, step - 1, 0] = x
                traj[k, step - 1, 1] = y
                traj[k, step - 1, 2] = th
            if hit:
                continue
            c = static_clearance_kernel(
                x, y, occ, offsets, cand_rows, cand_cols, cand_lb, affine, resolution_m, static_cap
            ) - robot_radius_m
            for o in range(m):
                ox = obs_pos[o, 0]
                oy = obs_pos[o, 1]
                if predict:
                    ox += obs_vel[o, 0] * t
                    oy += obs_vel[o, 1] * t
                d = math.sqrt((x - ox) ** 2 + (y - oy) ** 2) - robot_radius_m - obs_r[o]
                if d < c:
                    c = d
            if c < best:
                best = c
            if best <= 0.0:
                hit = True
                if not keep:
                    # Poses after the collision are not needed without trajectories: jump to the end.
                    t = n_steps * dt
                    th_t = th0 + wk * t
                    if abs(wk) < 1e-9:
                        x = x0 + vk * t * c0
                        y = y0 + vk * t * s0
                    else:
                        r = vk / wk
                        x = x0 + r * (math.sin(th_t) - s0)
                        y = y0 - r * (math.cos(th_t) - c0)
                    th = _wrap(th_t)
                    break
        min_clear[k] = best
        end[k, 0] = x
        end[k, 1] = y
        end[k, 2] = th
    return min_clear, end


def rollout_reference(x0, y0, th0, v, w, dt, n_steps, robot_radius_m, cap_m, grid,
                      obs_pos, obs_vel, obs_r, predict):
    """Plain-Python :func:`rollout_kernel`: iterated exact arcs, brute-force clearance.

    Returns ``(min_clear (n,), end (n, 3), traj (n, n_steps, 3))``.
    """
    n = len(v)
    min_clear = np.empty(n)
    end = np.empty((n, 3))
    traj = np.empty((n, n_steps, 3))
    for k in range(n):
        x, y, th = float(x0), float(y0), float(th0)
        best = cap_m
        for step in range(1, n_steps + 1):
            x, y, th = arc_step(x, y, th, float(v[k]), float(w[k]), dt)
            traj[k, step - 1] = (x, y, th)
            if best <= 0.0:
                continue
            t = step * dt
            c = static_clearance_reference(grid, (x, y)) - robot_radius_m
            for o in range(len(obs_r)):
                ox, oy = obs_pos[o]
                if predict:
                    ox, oy = ox + obs_vel[o][0] * t, oy + obs_vel[o][1] * t
                c = min(c, math.hypot(x - ox, y - oy) - robot_radius_m - obs_r[o])
            best = min(best, c)
        min_clear[k] = best
        end[k] = (x, y, th)
    return min_clear, end, traj
