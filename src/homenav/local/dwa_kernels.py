"""The DWA hot path: roll out every (v, omega) sample and find its minimum clearance.

For each sample the robot moves on an exact arc (closed form from the start pose, so no integration
drift) and is checked at ``t = dt, 2 dt, ..., n_steps dt`` (t = 0 is the same for every sample and
is not a property of the command). The heading's (cos, sin) advances by one rotation per check
instead of two trig calls (drift ~1e-15 over a horizon). At each check the clearance is

    min(static clearance of the robot centre - radius,
        min over moving discs of |centre - disc centre(t)| - radius - disc radius)

with the discs at ``p + v t`` (constant velocity), ``p`` (frozen), or anywhere on the predicted
segment of their line at that instant (``obs_seg``, :mod:`homenav.local.prediction`). Per sample the
kernel keeps three minima, each capped at ``cap_m``: over static squares, over moving discs, and of
both (the clearance); and ``t_hit``, the time of the first check with clearance <= 0 (``inf`` if
none). Without trajectories the rollout
stops at that first colliding check (the minima stored are those up to it); with them it runs to
the end and stores the true minima. End poses are always the exact pose at the horizon.

Cost: O(samples x steps x (static candidates + discs)); about 4,600 checks at the default
11 x 21 samples over 2 s. :func:`rollout_reference` is the plain-Python version the tests compare
against (iterated :func:`homenav.local.robot.arc_step` and brute-force clearance).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from homenav.local.robot import arc_step
from homenav.maps.distance import static_clearance_reference


@numba.njit(cache=True)
def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True)
def rollout_kernel(
    x0, y0, th0, v, w, dt, n_steps, robot_radius_m, cap_m,
    occ, offsets, cand_centres, affine, resolution_m,
    obs_pos, obs_vel, obs_r, predict, traj, wx, wy, arrive_r, obs_seg, v_prof, w_prof, marks, mark_half,
):
    """Return ``(min_clear, min_static, min_dynamic, t_hit)`` (each ``(n,)``), ``end (n, 3)`` and
    ``head (n, 3)``; if ``traj.shape[0] == n`` also fill ``traj (n, steps, 3)``. ``head`` is the pose
    the heading term is measured at: the last check before the rollout first comes within
    ``arrive_r`` of ``(wx, wy)``, else the end pose. ``marks`` ``(k, 2)``: world centres of extra
    occupied squares of half side ``mark_half`` (cells the sensors saw that the map lacks)."""
    n = v.shape[0]
    m = obs_r.shape[0]
    use_seg = obs_seg.shape[0] == m and m > 0
    # ramp: each sample's velocity changes every step (profiles (n, n_steps)); integrated arc by arc
    ramp = v_prof.shape[0] == n
    min_clear = np.empty(n)
    min_static = np.empty(n)
    min_dynamic = np.empty(n)
    t_hit = np.full(n, np.inf)
    end = np.empty((n, 3))
    head = np.empty((n, 3))
    arrive_r2 = arrive_r * arrive_r
    keep = traj.shape[0] == n
    cap_cells = (cap_m + robot_radius_m) / resolution_m
    cap_cells2 = cap_cells * cap_cells
    n_r, n_c = occ.shape
    c0 = math.cos(th0)
    s0 = math.sin(th0)
    for k in range(n):
        vk = v[k]
        wk = w[k]
        straight = abs(wk) < 1e-9
        r = 0.0 if straight else vk / wk
        # (cos, sin) of the heading advanced by rotating with (cos w dt, sin w dt): no trig per check.
        cw = math.cos(wk * dt)
        sw = math.sin(wk * dt)
        ct = c0
        st = s0
        best = cap_m
        best_s = cap_m
        best_d = cap_m
        arrived = False
        px = x0
        py = y0
        pth = th0
        rx = x0
        ry = y0
        rth = th0
        for step in range(1, n_steps + 1):
            t = step * dt
            if ramp:
                vs = v_prof[k, step - 1]
                ws = w_prof[k, step - 1]
                if abs(ws) < 1e-9:
                    rx += vs * dt * math.cos(rth)
                    ry += vs * dt * math.sin(rth)
                else:
                    th1 = rth + ws * dt
                    rr = vs / ws
                    rx += rr * (math.sin(th1) - math.sin(rth))
                    ry -= rr * (math.cos(th1) - math.cos(rth))
                    rth = th1
                x = rx
                y = ry
            else:
                ct, st = ct * cw - st * sw, st * cw + ct * sw
                if straight:
                    x = x0 + vk * t * c0
                    y = y0 + vk * t * s0
                else:
                    x = x0 + r * (st - s0)
                    y = y0 - r * (ct - c0)
            if not arrived:
                if (x - wx) ** 2 + (y - wy) ** 2 <= arrive_r2:
                    arrived = True
                    head[k, 0] = px
                    head[k, 1] = py
                    head[k, 2] = pth
                else:
                    px = x
                    py = y
                    pth = rth if ramp else th0 + wk * t
            if keep:
                traj[k, step - 1, 0] = x
                traj[k, step - 1, 1] = y
                traj[k, step - 1, 2] = _wrap(rth if ramp else th0 + wk * t)
            # static_clearance_kernel, written out: as a call (even inlined) numba runs it ~2x slower.
            pr = affine[0] + affine[1] * y
            pc = affine[2] + affine[3] * x
            best2 = 0.0
            if pr >= 0.0 and pc >= 0.0 and pr < n_r and pc < n_c:
                i = int(pr)
                j = int(pc)
                if not occ[i, j]:
                    cell = i * n_c + j
                    best2 = cap_cells2
                    for q in range(offsets[cell], offsets[cell + 1]):
                        dr = max(abs(pr - cand_centres[q, 0]) - 0.5, 0.0)
                        dc = max(abs(pc - cand_centres[q, 1]) - 0.5, 0.0)
                        best2 = min(best2, dr * dr + dc * dc)
            cs = math.sqrt(best2) * resolution_m - robot_radius_m
            # the squares of cells seen occupied that the map does not have (a MarkedGrid's marks)
            for q in range(marks.shape[0]):
                mx = max(abs(x - marks[q, 0]) - mark_half, 0.0)
                my = max(abs(y - marks[q, 1]) - mark_half, 0.0)
                dm = math.sqrt(mx * mx + my * my) - robot_radius_m
                if dm < cs:
                    cs = dm
            if cs < best_s:
                best_s = cs
            c = cs
            cd = cap_m
            for o in range(m):
                if use_seg:
                    # the disc anywhere on the predicted segment of its line at this instant
                    ax = obs_seg[o, step - 1, 0]
                    ay = obs_seg[o, step - 1, 1]
                    sx = obs_seg[o, step - 1, 2] - ax
                    sy = obs_seg[o, step - 1, 3] - ay
                    ll = sx * sx + sy * sy
                    s_ = 0.0 if ll == 0.0 else max(0.0, min(1.0, ((x - ax) * sx + (y - ay) * sy) / ll))
                    d = math.sqrt((x - ax - s_ * sx) ** 2 + (y - ay - s_ * sy) ** 2) \
                        - robot_radius_m - obs_r[o]
                    if d < c:
                        c = d
                    if d < cd:
                        cd = d
                    continue
                ox = obs_pos[o, 0]
                oy = obs_pos[o, 1]
                ux = 0.0
                uy = 0.0
                if predict:
                    ux = obs_vel[o, 0] * t
                    uy = obs_vel[o, 1] * t
                d = math.sqrt((x - ox - ux) ** 2 + (y - oy - uy) ** 2) - robot_radius_m - obs_r[o]
                if d < c:
                    c = d
                if d < cd:
                    cd = d
            if cd < best_d:
                best_d = cd
            if c < best:
                best = c
            if c <= 0.0 and t_hit[k] == np.inf:
                t_hit[k] = t
                if not keep and not ramp:
                    break  # collides: inadmissible; the end pose is computed exactly below
        min_clear[k] = best
        min_static[k] = best_s
        min_dynamic[k] = best_d
        t = n_steps * dt
        th_t = th0 + wk * t
        if ramp:
            end[k, 0] = rx
            end[k, 1] = ry
            end[k, 2] = _wrap(rth)
        elif straight:
            end[k, 0] = x0 + vk * t * c0
            end[k, 1] = y0 + vk * t * s0
        else:
            end[k, 0] = x0 + r * (math.sin(th_t) - s0)
            end[k, 1] = y0 - r * (math.cos(th_t) - c0)
        if not ramp:
            end[k, 2] = _wrap(th_t)
        if not arrived:
            head[k, 0] = end[k, 0]
            head[k, 1] = end[k, 1]
            head[k, 2] = end[k, 2]
        else:
            head[k, 2] = _wrap(head[k, 2])
    return min_clear, min_static, min_dynamic, t_hit, end, head


def rollout_reference(x0, y0, th0, v, w, dt, n_steps, robot_radius_m, cap_m, grid,
                      obs_pos, obs_vel, obs_r, predict, wx=0.0, wy=0.0, arrive_r=0.0, obs_seg=None,
                      v_prof=None, w_prof=None):
    """Plain-Python :func:`rollout_kernel`: iterated exact arcs, brute-force clearance.

    Returns ``(min_clear, min_static, min_dynamic, t_hit, end (n, 3), head (n, 3),
    traj (n, n_steps, 3))``; the minima are over the whole rollout (the kernel's may stop at the
    first colliding check).
    """
    n = len(v)
    min_clear = np.empty(n)
    min_static = np.empty(n)
    min_dynamic = np.empty(n)
    t_hit = np.full(n, math.inf)
    end = np.empty((n, 3))
    head = np.empty((n, 3))
    traj = np.empty((n, n_steps, 3))
    for k in range(n):
        x, y, th = float(x0), float(y0), float(th0)
        best = best_s = best_d = cap_m
        head_pose = None
        for step in range(1, n_steps + 1):
            prev = (x, y, th)
            if v_prof is not None:
                x, y, th = arc_step(x, y, th, float(v_prof[k, step - 1]), float(w_prof[k, step - 1]), dt)
            else:
                x, y, th = arc_step(x, y, th, float(v[k]), float(w[k]), dt)
            if head_pose is None and math.hypot(x - wx, y - wy) <= arrive_r:
                head_pose = prev
            traj[k, step - 1] = (x, y, th)
            t = step * dt
            cs = static_clearance_reference(grid, (x, y)) - robot_radius_m
            c, cd = cs, cap_m
            to = t if predict else 0.0
            for o in range(len(obs_r)):
                if obs_seg is not None and len(obs_seg) == len(obs_r):
                    a = np.asarray(obs_seg[o, step - 1, :2], dtype=float)
                    b = np.asarray(obs_seg[o, step - 1, 2:], dtype=float)
                    s_ = np.linspace(0.0, 1.0, 2001)
                    gap = np.hypot(x - a[0] - s_ * (b[0] - a[0]), y - a[1] - s_ * (b[1] - a[1]))
                    d = float(np.min(gap)) - robot_radius_m - obs_r[o]
                    c, cd = min(c, d), min(cd, d)
                    continue
                p = np.asarray(obs_pos[o], dtype=float)
                u = np.asarray(obs_vel[o], dtype=float) * to
                d = math.hypot(x - p[0] - u[0], y - p[1] - u[1]) - robot_radius_m - obs_r[o]
                c = min(c, d)
                cd = min(cd, d)
            best, best_s, best_d = min(best, c), min(best_s, cs), min(best_d, cd)
            if c <= 0.0 and t_hit[k] == math.inf:
                t_hit[k] = t
        min_clear[k], min_static[k], min_dynamic[k] = best, best_s, best_d
        end[k] = (x, y, th)
        head[k] = (x, y, th) if head_pose is None else head_pose
    return min_clear, min_static, min_dynamic, t_hit, end, head, traj
