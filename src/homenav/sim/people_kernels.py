"""Compiled kernels of the social force model of :mod:`homenav.sim.people`, with plain-Python references.

What is compiled (numba, ``cache=True``) and what each reference is:

* :func:`pair_accel` -- the acceleration one agent's presence causes another under one of three
  interaction laws (Helbing & Molnar 1995's elliptical potential with a field of view; Johansson,
  Helbing & Shukla 2007's elliptical specification with relative velocities and anisotropy;
  Moussaid et al. 2009's velocity-dependent anisotropic law). :func:`pair_accel_reference` is the
  same law vectorised over all pairs in numpy, written independently of the kernel.
* :func:`nearest_wall` -- the nearest point of the nearest occupied cell square (the map edge a wall)
  to a point, from the candidate lists of :class:`homenav.maps.distance.ClearanceIndex` (the lists
  ``static_clearance_kernel`` scans, so the distance is the distance module's, bit for bit).
  :func:`nearest_wall_reference` scans every occupied square of the padded grid.
* :func:`build_carrots` -- per goal, the point each cell of the map steers at: the farthest cell
  along the steepest descent of the cost-to-go field that is still in clear line of sight for a disc
  of the person's radius (at most ``lookahead_m`` of path ahead). :func:`build_carrots_reference`
  repeats it with plain loops and the brute-force segment clearance.
* :func:`advance_people` -- ``n_sub`` semi-implicit Euler substeps of the whole crowd (forces, speed
  cap, people kept apart, walls never entered), stopping early at an *event* (a person at their goal
  or at the end of a pause) for the caller to handle. :func:`advance_people_reference` is the same
  integration written over the reference pieces.

Complexity: one substep costs O(k^2) pair laws for k people plus O(k * candidates) wall work; a
carrot field costs O(cells * lookahead cells * segment box) once per (goal, radius).

References: D. Helbing and P. Molnar, "Social force model for pedestrian dynamics", Phys. Rev. E 51,
4282 (1995); A. Johansson, D. Helbing and P. K. Shukla, "Specification of the social force pedestrian
model by evolutionary adjustment to video tracking data", Advances in Complex Systems 10, 271 (2007);
M. Moussaid et al., "Experimental study of the behavioural mechanisms underlying self-organization in
human crowds", Proc. R. Soc. B 276, 2755 (2009); M. Moussaid et al., "The walking behaviour of
pedestrian social groups and its impact on crowd dynamics", PLoS ONE 5, e10047 (2010).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from homenav.maps.distance import segment_clearance_kernel

#: interaction law ids (the order of :data:`homenav.sim.people.INTERACTIONS`)
LAW_HM95, LAW_JS07, LAW_MO09 = 0, 1, 2

# Layout of the law parameter vector ``lp`` (filled by homenav.sim.people.PeopleConfig.law_vector).
P_LAW, P_HM_V0, P_HM_SIGMA, P_HM_DT, P_COS_PHI, P_FOV_C = 0, 1, 2, 3, 4, 5
P_JS_A, P_JS_B, P_JS_DT, P_JS_LAMBDA = 6, 7, 8, 9
P_MO_A, P_MO_GAMMA, P_MO_N, P_MO_NP, P_MO_LAMBDA = 10, 11, 12, 13, 14
P_WALL_U0, P_WALL_R, P_GROUP_BETA, P_GOAL_TOL, P_FOLLOW_STOP = 15, 16, 17, 18, 19
P_COS_BIAS, P_SIN_BIAS = 20, 21
N_PARAMS = 22

# Per-person fixed parameters ``fp``: preferred speed, relaxation time, radius, speed cap, reactive,
# group size (1 alone).
F_V0, F_TAU, F_RADIUS, F_VMAX, F_REACTIVE, F_GROUP_N = 0, 1, 2, 3, 4, 5
N_FIXED = 6

#: person modes
WALK, PAUSE, GONE = 0, 1, 2

_EPS = 1e-12
#: a position is accepted if its wall clearance is at least the radius minus this (m)
WALL_SLACK_M = 1e-9
#: how many times a position may be slid out of the walls in one substep
SLIDES = 3


# ---------------------------------------------------------------------------------------- pair laws
@numba.njit(cache=True)
def pair_accel(lp, xi, yi, vxi, vyi, exi, eyi, xj, yj, vxj, vyj, exj, eyj):
    """Acceleration (m/s^2) of agent i caused by agent j under the law ``lp[P_LAW]``.

    ``(e*)`` are the agents' desired directions (unit or zero). Returns ``(ax, ay)``.
    """
    law = int(lp[P_LAW])
    rx = xi - xj
    ry = yi - yj
    d = math.sqrt(rx * rx + ry * ry)
    if d < _EPS:
        return 0.0, 0.0
    if law == LAW_MO09:
        # Moussaid et al. 2009: interaction vector D = lambda (v_i - v_j) + e_ij (e_ij from i to j)
        ex = -rx / d
        ey = -ry / d
        dx = lp[P_MO_LAMBDA] * (vxi - vxj) + ex
        dy = lp[P_MO_LAMBDA] * (vyi - vyj) + ey
        dn = math.sqrt(dx * dx + dy * dy)
        if dn < _EPS:
            return 0.0, 0.0
        tx = dx / dn
        ty = dy / dn
        nx = -ty
        ny = tx
        theta = math.atan2(tx * ey - ty * ex, tx * ex + ty * ey)  # from t to e_ij
        b = lp[P_MO_GAMMA] * dn
        common = lp[P_MO_A] * math.exp(-d / b)
        fv = common * math.exp(-(lp[P_MO_NP] * b * theta) ** 2)
        sgn = 0.0
        if theta > 0.0:
            sgn = 1.0
        elif theta < 0.0:
            sgn = -1.0
        fa = common * sgn * math.exp(-(lp[P_MO_N] * b * theta) ** 2)
        return -fv * tx - fa * nx, -fv * ty - fa * ny
    if law == LAW_HM95:
        # Helbing & Molnar 1995: j's step s = |v_j| dt along its desired direction e_j
        s = math.sqrt(vxj * vxj + vyj * vyj) * lp[P_HM_DT]
        yx = s * exj
        yy = s * eyj
        strength = lp[P_HM_V0] / lp[P_HM_SIGMA]
        rng_m = lp[P_HM_SIGMA]
    else:
        # Johansson et al. 2007: the relative displacement y = (v_j - v_i) dt
        yx = (vxj - vxi) * lp[P_JS_DT]
        yy = (vyj - vyi) * lp[P_JS_DT]
        s = math.sqrt(yx * yx + yy * yy)
        strength = lp[P_JS_A]
        rng_m = lp[P_JS_B]
    r2x = rx - yx
    r2y = ry - yy
    d2 = math.sqrt(r2x * r2x + r2y * r2y)
    q = (d + d2) * (d + d2) - s * s
    if q <= _EPS or d2 < _EPS:
        return 0.0, 0.0
    b = 0.5 * math.sqrt(q)
    g = strength * math.exp(-b / rng_m) * (d + d2) / (4.0 * b)
    fx = g * (rx / d + r2x / d2)
    fy = g * (ry / d + r2y / d2)
    if law == LAW_HM95:
        # field of view: j is in sight if the direction to it, -f, is within phi of e_i
        fn = math.sqrt(fx * fx + fy * fy)
        if -(exi * fx + eyi * fy) < fn * lp[P_COS_PHI]:
            fx *= lp[P_FOV_C]
            fy *= lp[P_FOV_C]
        return fx, fy
    # anisotropy w = lambda + (1 - lambda)(1 + cos phi)/2, phi between i's direction of motion and j
    sp = math.sqrt(vxi * vxi + vyi * vyi)
    mx = exi
    my = eyi
    if sp > 1e-9:
        mx = vxi / sp
        my = vyi / sp
    cphi = -(mx * rx + my * ry) / d
    lam = lp[P_JS_LAMBDA]
    w = lam + (1.0 - lam) * 0.5 * (1.0 + cphi)
    return w * fx, w * fy


def pair_accel_reference(lp, pos, vel, e):
    """Reference of :func:`pair_accel` for every ordered pair at once (numpy, independent code).

    ``pos``, ``vel``, ``e``: ``(k, 2)``. Returns ``(k, k, 2)``: entry ``[i, j]`` the acceleration of i
    caused by j (zero on the diagonal).
    """
    pos = np.asarray(pos, dtype=float)
    vel = np.asarray(vel, dtype=float)
    e = np.asarray(e, dtype=float)
    k = len(pos)
    law = int(lp[P_LAW])
    r = pos[:, None, :] - pos[None, :, :]  # r[i, j] = p_i - p_j
    d = np.linalg.norm(r, axis=-1)
    off = ~np.eye(k, dtype=bool) & (d >= _EPS)
    out = np.zeros((k, k, 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        if law == LAW_MO09:
            eij = -r / d[..., None]
            big_d = lp[P_MO_LAMBDA] * (vel[:, None, :] - vel[None, :, :]) + eij
            dn = np.linalg.norm(big_d, axis=-1)
            t = big_d / dn[..., None]
            n = np.stack([-t[..., 1], t[..., 0]], axis=-1)
            theta = np.arctan2(t[..., 0] * eij[..., 1] - t[..., 1] * eij[..., 0], np.sum(t * eij, axis=-1))
            b = lp[P_MO_GAMMA] * dn
            common = lp[P_MO_A] * np.exp(-d / b)
            fv = common * np.exp(-((lp[P_MO_NP] * b * theta) ** 2))
            fa = common * np.sign(theta) * np.exp(-((lp[P_MO_N] * b * theta) ** 2))
            f = -fv[..., None] * t - fa[..., None] * n
            ok = off & (dn >= _EPS)
        else:
            if law == LAW_HM95:
                s = np.linalg.norm(vel, axis=1) * lp[P_HM_DT]
                y = np.broadcast_to((s[:, None] * e)[None, :, :], (k, k, 2))  # y[i, j] = s_j e_j
                s2 = np.broadcast_to(s[None, :], (k, k))
                strength, rng_m = lp[P_HM_V0] / lp[P_HM_SIGMA], lp[P_HM_SIGMA]
            else:
                y = (vel[None, :, :] - vel[:, None, :]) * lp[P_JS_DT]
                s2 = np.linalg.norm(y, axis=-1)
                strength, rng_m = lp[P_JS_A], lp[P_JS_B]
            r2 = r - y
            d2 = np.linalg.norm(r2, axis=-1)
            q = (d + d2) ** 2 - s2**2
            b = 0.5 * np.sqrt(q)
            g = strength * np.exp(-b / rng_m) * (d + d2) / (4.0 * b)
            f = g[..., None] * (r / d[..., None] + r2 / d2[..., None])
            ok = off & (q > _EPS) & (d2 >= _EPS)
            if law == LAW_HM95:
                fn = np.linalg.norm(f, axis=-1)
                seen = -np.einsum("ik,ijk->ij", e, f) >= fn * lp[P_COS_PHI]
                f = f * np.where(seen, 1.0, lp[P_FOV_C])[..., None]
            else:
                sp = np.linalg.norm(vel, axis=1)
                m = np.where((sp > 1e-9)[:, None], vel / np.where(sp > 1e-9, sp, 1.0)[:, None], e)
                cphi = -np.einsum("ik,ijk->ij", m, r) / d
                lam = lp[P_JS_LAMBDA]
                f = f * (lam + (1.0 - lam) * 0.5 * (1.0 + cphi))[..., None]
    out[ok] = f[ok]
    return out


# -------------------------------------------------------------------------------------------- walls
@numba.njit(cache=True)
def nearest_wall(x, y, occ, offsets, cand_centres, affine, resolution_m):
    """``(distance_m, qx, qy)``: the nearest point ``q`` of the occupied squares (map edge a wall).

    Inside an obstacle or outside the map: ``(0, x, y)``. ``affine`` and the lists are those of
    :class:`homenav.maps.distance.ClearanceIndex` (padded-grid coordinates ``row = a0 + a1 y``,
    ``col = a2 + a3 x``).
    """
    pr = affine[0] + affine[1] * y
    pc = affine[2] + affine[3] * x
    n_r, n_c = occ.shape
    if not (pr >= 0.0 and pc >= 0.0 and pr < n_r and pc < n_c):
        return 0.0, x, y
    i = int(pr)
    j = int(pc)
    if occ[i, j]:
        return 0.0, x, y
    cell = i * n_c + j
    best2 = np.inf
    qr = pr
    qc = pc
    for t in range(offsets[cell], offsets[cell + 1]):
        cr = cand_centres[t, 0]
        cc = cand_centres[t, 1]
        # the nearest point of a square is the point clamped into it
        nr = min(max(pr, cr - 0.5), cr + 0.5)
        nc = min(max(pc, cc - 0.5), cc + 0.5)
        dr = max(abs(pr - cr) - 0.5, 0.0)
        dc = max(abs(pc - cc) - 0.5, 0.0)
        d2 = dr * dr + dc * dc
        if d2 < best2:
            best2 = d2
            qr = nr
            qc = nc
    if best2 == np.inf:
        return np.inf, x, y
    qy = (qr - affine[0]) / affine[1]
    qx = (qc - affine[2]) / affine[3]
    return math.sqrt(best2) * resolution_m, qx, qy


def nearest_wall_reference(grid, x, y):
    """Reference of :func:`nearest_wall`: every occupied square of the map and of a ring around it."""
    occ = np.pad(grid.occupied, 1, constant_values=True)
    g = grid.world_to_grid_float(np.array([x, y], dtype=float))
    pr, pc = float(g[0]) + 1.0, float(g[1]) + 1.0
    if not (0.0 <= pr < occ.shape[0] and 0.0 <= pc < occ.shape[1]) or occ[int(pr), int(pc)]:
        return 0.0, float(x), float(y)
    rows, cols = np.nonzero(occ)
    nr = np.clip(pr, rows, rows + 1.0)
    nc = np.clip(pc, cols, cols + 1.0)
    d2 = (pr - nr) ** 2 + (pc - nc) ** 2
    k = int(np.argmin(d2))
    g0 = grid.world_to_grid_float(np.array([0.0, 0.0]))
    g1 = grid.world_to_grid_float(np.array([1.0, 1.0]))
    r0, rys, c0, cxs = g0[0] + 1.0, g1[0] - g0[0], g0[1] + 1.0, g1[1] - g0[1]
    return (math.sqrt(float(d2[k])) * grid.resolution_m, float((nc[k] - c0) / cxs), float((nr[k] - r0) / rys))


@numba.njit(cache=True)
def wall_accel(lp, x, y, occ, offsets, cand_centres, affine, resolution_m):
    """Helbing & Molnar's wall repulsion ``(U0/R) exp(-d/R)`` away from the nearest wall point.

    Returns ``(ax, ay, d)``; no force inside an obstacle (d = 0), where there is no direction.
    """
    d, qx, qy = nearest_wall(x, y, occ, offsets, cand_centres, affine, resolution_m)
    if not (d > _EPS) or d == np.inf:
        return 0.0, 0.0, d
    a = lp[P_WALL_U0] / lp[P_WALL_R] * math.exp(-d / lp[P_WALL_R])
    return a * (x - qx) / d, a * (y - qy) / d, d


# ------------------------------------------------------------------------------------------ routing
_DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
_DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)


@numba.njit(cache=True)
def _successors(blocked, dist):
    """The steepest-descent neighbour of each reachable cell (-1 at the goal and where unreachable)."""
    rows, cols = blocked.shape
    succ = np.full(rows * cols, -1, dtype=np.int64)
    sq2 = math.sqrt(2.0)
    for r in range(rows):
        for c in range(cols):
            d0 = dist[r, c]
            if blocked[r, c] or not d0 < np.inf or d0 == 0.0:
                continue
            best = np.inf
            arg = -1
            for k in range(8):
                rr = r + _DR[k]
                cc = c + _DC[k]
                if rr < 0 or cc < 0 or rr >= rows or cc >= cols or blocked[rr, cc]:
                    continue
                step = 1.0
                if k >= 4:
                    if blocked[r, cc] or blocked[rr, c]:
                        continue
                    step = sq2
                v = dist[rr, cc] + step
                if v < best:
                    best = v
                    arg = rr * cols + cc
            if best <= d0 + 1e-9:
                succ[r * cols + c] = arg
    return succ


@numba.njit(cache=True)
def build_carrots(raw_occ, blocked, dist_cells, res, ox, oy, radius, lookahead_cells, gx, gy):
    """The steering point of every cell for one goal (``(rows * cols, 2)``, NaN where none).

    ``blocked`` is the map inflated by the person's radius, ``dist_cells`` its cost-to-go to the goal
    cell in cells. A reachable cell steers at the farthest cell along its descent chain (at most
    ``lookahead_cells`` of chain) whose centre the disc can reach in a straight line
    (segment clearance on the raw map >= radius), or at the goal point ``(gx, gy)`` once the chain
    reaches the goal cell in sight. A cell free on the raw map but blocked for the disc (a person
    pressed near a wall) steers at the reachable cell within ``ceil(radius/res) + 1`` cells that
    minimises distance + cost-to-go.
    """
    rows, cols = blocked.shape
    succ = _successors(blocked, dist_cells)
    out = np.full((rows * cols, 2), np.nan)
    for r in range(rows):
        for c in range(cols):
            idx = r * cols + c
            if blocked[r, c] or not dist_cells[r, c] < np.inf:
                continue
            x0 = ox + (c + 0.5) * res
            y0 = oy + (rows - r - 0.5) * res
            if dist_cells[r, c] == 0.0:
                out[idx, 0] = gx
                out[idx, 1] = gy
                continue
            k = succ[idx]
            bx = ox + (k % cols + 0.5) * res
            by = oy + (rows - k // cols - 0.5) * res
            walked = dist_cells[r, c] - dist_cells[k // cols, k % cols]
            while True:
                kr = k // cols
                kc = k % cols
                if dist_cells[kr, kc] == 0.0:
                    clear = segment_clearance_kernel(raw_occ, res, ox, oy, x0, y0, gx, gy, radius)
                    if clear >= radius - WALL_SLACK_M:
                        bx = gx
                        by = gy
                    break
                nxt = succ[k]
                walked += dist_cells[kr, kc] - dist_cells[nxt // cols, nxt % cols]
                if walked > lookahead_cells:
                    break
                nx_ = ox + (nxt % cols + 0.5) * res
                ny_ = oy + (rows - nxt // cols - 0.5) * res
                clear = segment_clearance_kernel(raw_occ, res, ox, oy, x0, y0, nx_, ny_, radius)
                if clear < radius - WALL_SLACK_M:
                    break
                bx = nx_
                by = ny_
                k = nxt
            out[idx, 0] = bx
            out[idx, 1] = by
    reach = int(math.ceil(radius / res)) + 1
    for r in range(rows):
        for c in range(cols):
            if raw_occ[r, c] or not blocked[r, c]:
                continue
            best = np.inf
            arg = -1
            for rr in range(max(0, r - reach), min(rows, r + reach + 1)):
                for cc in range(max(0, c - reach), min(cols, c + reach + 1)):
                    if blocked[rr, cc] or not dist_cells[rr, cc] < np.inf:
                        continue
                    v = math.sqrt(float((rr - r) ** 2 + (cc - c) ** 2)) + dist_cells[rr, cc]
                    if v < best:
                        best = v
                        arg = rr * cols + cc
            if arg >= 0:
                ar = arg // cols
                ac = arg % cols
                if dist_cells[ar, ac] == 0.0:
                    out[r * cols + c, 0] = gx
                    out[r * cols + c, 1] = gy
                else:
                    out[r * cols + c, 0] = ox + (ac + 0.5) * res
                    out[r * cols + c, 1] = oy + (rows - ar - 0.5) * res
    return out


def build_carrots_reference(grid, blocked, dist_cells, radius, lookahead_cells, gx, gy):
    """Reference of :func:`build_carrots`: plain loops, brute-force segment clearance."""
    from homenav.maps.distance import segment_clearance_reference

    rows, cols = blocked.shape
    res = grid.resolution_m
    centre = grid.cell_to_world

    def succ_of(r, c):
        best, arg = math.inf, None
        for dr, dc in zip(_DR.tolist(), _DC.tolist(), strict=True):
            rr, cc = r + dr, c + dc
            if not (0 <= rr < rows and 0 <= cc < cols) or blocked[rr, cc]:
                continue
            step = 1.0
            if dr and dc:
                if blocked[r, cc] or blocked[rr, c]:
                    continue
                step = math.sqrt(2.0)
            v = dist_cells[rr, cc] + step
            if v < best:
                best, arg = v, (rr, cc)
        return arg if best <= dist_cells[r, c] + 1e-9 else None

    def visible(p, q):
        return segment_clearance_reference(grid, p, q, radius) >= radius - WALL_SLACK_M

    out = np.full((rows * cols, 2), np.nan)
    for r in range(rows):
        for c in range(cols):
            if blocked[r, c] or not np.isfinite(dist_cells[r, c]):
                continue
            p = centre((r, c))
            if dist_cells[r, c] == 0.0:
                out[r * cols + c] = (gx, gy)
                continue
            k = succ_of(r, c)
            best = centre(k)
            walked = dist_cells[r, c] - dist_cells[k]
            while True:
                if dist_cells[k] == 0.0:
                    if visible(p, (gx, gy)):
                        best = np.array([gx, gy])
                    break
                nxt = succ_of(*k)
                walked += dist_cells[k] - dist_cells[nxt]
                if walked > lookahead_cells or not visible(p, centre(nxt)):
                    break
                best, k = centre(nxt), nxt
            out[r * cols + c] = best
    reach = math.ceil(radius / res) + 1
    for r in range(rows):
        for c in range(cols):
            if grid.occupied[r, c] or not blocked[r, c]:
                continue
            cands = [(math.hypot(rr - r, cc - c) + dist_cells[rr, cc], rr, cc)
                     for rr in range(max(0, r - reach), min(rows, r + reach + 1))
                     for cc in range(max(0, c - reach), min(cols, c + reach + 1))
                     if not blocked[rr, cc] and np.isfinite(dist_cells[rr, cc])]
            if cands:
                _, rr, cc = min(cands)
                out[r * cols + c] = (gx, gy) if dist_cells[rr, cc] == 0.0 else centre((rr, cc))
    return out


@numba.njit(cache=True)
def desired_direction(x, y, carrots, rows, cols, affine):
    """Unit vector from (x, y) to its cell's steering point (zero where there is none)."""
    pr = affine[0] - 1.0 + affine[1] * y  # the ClearanceIndex affine is in padded cells
    pc = affine[2] - 1.0 + affine[3] * x
    if not (pr >= 0.0 and pc >= 0.0 and pr < rows and pc < cols):
        return 0.0, 0.0
    idx = int(pr) * cols + int(pc)
    dx = carrots[idx, 0] - x
    dy = carrots[idx, 1] - y
    n = math.sqrt(dx * dx + dy * dy)
    if not n > 1e-9:  # also NaN: no route from here
        return 0.0, 0.0
    return dx / n, dy / n


# -------------------------------------------------------------------------------------- integration
@numba.njit(cache=True)
def _desires(st, fp, goal, mode, leader, carrots, rows, cols, affine, lp, e_out, s_out):
    """Each person's desired direction and speed now."""
    k = st.shape[0]
    for i in range(k):
        e_out[i, 0] = 0.0
        e_out[i, 1] = 0.0
        s_out[i] = 0.0
        if mode[i] != WALK:
            continue
        ld = leader[i]
        if ld != i and mode[ld] == PAUSE:
            # the group's leader waits at the goal: followers come close, then wait too
            gdx = goal[i, 0] - st[i, 0]
            gdy = goal[i, 1] - st[i, 1]
            if math.sqrt(gdx * gdx + gdy * gdy) <= lp[P_FOLLOW_STOP]:
                continue
        ex, ey = desired_direction(st[i, 0], st[i, 1], carrots[i], rows, cols, affine)
        e_out[i, 0] = ex
        e_out[i, 1] = ey
        # slow down on the last metres so as to stop at the goal (speed at most distance / tau)
        gdx = goal[i, 0] - st[i, 0]
        gdy = goal[i, 1] - st[i, 1]
        s_out[i] = min(fp[i, F_V0], math.sqrt(gdx * gdx + gdy * gdy) / fp[i, F_TAU])


@numba.njit(cache=True)
def _accelerations(st, fp, mode, leader, e, s, robot, lp, occ, offsets, cand, affine, res, acc):
    k = st.shape[0]
    for i in range(k):
        acc[i, 0] = 0.0
        acc[i, 1] = 0.0
        if mode[i] == GONE:
            continue
        xi = st[i, 0]
        yi = st[i, 1]
        ax = (s[i] * e[i, 0] - st[i, 2]) / fp[i, F_TAU]
        ay = (s[i] * e[i, 1] - st[i, 3]) / fp[i, F_TAU]
        for j in range(k):
            if j == i or mode[j] == GONE:
                continue
            fx, fy = pair_accel(lp, xi, yi, st[i, 2], st[i, 3], e[i, 0], e[i, 1],
                                st[j, 0], st[j, 1], st[j, 2], st[j, 3], e[j, 0], e[j, 1])
            # turned a little counter-clockwise: a person meeting someone head on evades to the right
            ax += lp[P_COS_BIAS] * fx - lp[P_SIN_BIAS] * fy
            ay += lp[P_SIN_BIAS] * fx + lp[P_COS_BIAS] * fy
        if robot[5] > 0.0 and fp[i, F_REACTIVE] > 0.0:
            sp = math.sqrt(robot[2] * robot[2] + robot[3] * robot[3])
            rex = 0.0
            rey = 0.0
            if sp > 1e-9:
                rex = robot[2] / sp
                rey = robot[3] / sp
            fx, fy = pair_accel(lp, xi, yi, st[i, 2], st[i, 3], e[i, 0], e[i, 1],
                                robot[0], robot[1], robot[2], robot[3], rex, rey)
            ax += lp[P_COS_BIAS] * fx - lp[P_SIN_BIAS] * fy
            ay += lp[P_SIN_BIAS] * fx + lp[P_COS_BIAS] * fy
        if mode[i] == WALK:
            # keeping off walls is a walker's behaviour: a person standing at a goal stays put
            wx, wy, _ = wall_accel(lp, xi, yi, occ, offsets, cand, affine, res)
            ax += wx
            ay += wy
        if fp[i, F_GROUP_N] > 1.0:
            # Moussaid et al. 2010: pulled toward the group's centre of mass beyond (N - 1)/2 m
            cx = 0.0
            cy = 0.0
            m = 0
            for j in range(k):
                if leader[j] == leader[i] and mode[j] != GONE:
                    cx += st[j, 0]
                    cy += st[j, 1]
                    m += 1
            if m > 1:
                ux = cx / m - xi
                uy = cy / m - yi
                un = math.sqrt(ux * ux + uy * uy)
                if un > 0.5 * (m - 1) and un > _EPS:
                    ax += lp[P_GROUP_BETA] * ux / un
                    ay += lp[P_GROUP_BETA] * uy / un
        acc[i, 0] = ax
        acc[i, 1] = ay


@numba.njit(cache=True)
def _event(st, goal, mode, leader, timer, lp):
    """The first group leader (or person alone) whose state must change now, or -1: at the goal
    or out of patience for it (``timer`` counts down the walk too), or at the end of a pause."""
    for i in range(st.shape[0]):
        if leader[i] != i:
            continue
        if mode[i] == PAUSE and timer[i] <= 0.0:
            return i
        if mode[i] == WALK:
            dx = goal[i, 0] - st[i, 0]
            dy = goal[i, 1] - st[i, 1]
            if math.sqrt(dx * dx + dy * dy) <= lp[P_GOAL_TOL] or timer[i] <= 0.0:
                return i
    return -1


@numba.njit(cache=True)
def advance_people(n_sub, h, st, fp, goal, mode, leader, timer, carrots, rows, cols, robot, lp,
                   occ, offsets, cand, affine, res):
    """Integrate up to ``n_sub`` substeps of ``h`` seconds in place; ``(substeps done, event)``.

    ``st`` is ``(k, 4)``: x, y, vx, vy. Before each substep the kernel looks for an event
    (:func:`_event`) and returns it (person index, else -1) without integrating, so the caller can
    draw a pause or a new goal and call again with the remaining substeps.
    """
    k = st.shape[0]
    e = np.zeros((k, 2))
    s = np.zeros(k)
    acc = np.zeros((k, 2))
    newp = np.zeros((k, 2))
    for step in range(n_sub):
        ev = _event(st, goal, mode, leader, timer, lp)
        if ev >= 0:
            return step, ev
        _desires(st, fp, goal, mode, leader, carrots, rows, cols, affine, lp, e, s)
        _accelerations(st, fp, mode, leader, e, s, robot, lp, occ, offsets, cand, affine, res, acc)
        for i in range(k):
            if mode[i] == GONE:
                newp[i, 0] = st[i, 0]
                newp[i, 1] = st[i, 1]
                continue
            vx = st[i, 2] + h * acc[i, 0]
            vy = st[i, 3] + h * acc[i, 1]
            sp = math.sqrt(vx * vx + vy * vy)
            if sp > fp[i, F_VMAX]:
                vx *= fp[i, F_VMAX] / sp
                vy *= fp[i, F_VMAX] / sp
            st[i, 2] = vx
            st[i, 3] = vy
            newp[i, 0] = st[i, 0] + h * vx
            newp[i, 1] = st[i, 1] + h * vy
            timer[i] -= h
        _separate(newp, fp, mode)
        for i in range(k):
            if mode[i] == GONE:
                continue
            _keep_off_walls(i, st, newp, fp, occ, offsets, cand, affine, res)
    return n_sub, -1


@numba.njit(cache=True)
def _separate(newp, fp, mode):
    """One Jacobi pass pushing overlapping people apart, half the overlap each."""
    k = newp.shape[0]
    dx = np.zeros((k, 2))
    for i in range(k):
        if mode[i] == GONE:
            continue
        for j in range(i + 1, k):
            if mode[j] == GONE:
                continue
            rx = newp[i, 0] - newp[j, 0]
            ry = newp[i, 1] - newp[j, 1]
            d = math.sqrt(rx * rx + ry * ry)
            over = fp[i, F_RADIUS] + fp[j, F_RADIUS] - d
            if over > 0.0 and d > _EPS:
                px = 0.5 * over * rx / d
                py = 0.5 * over * ry / d
                dx[i, 0] += px
                dx[i, 1] += py
                dx[j, 0] -= px
                dx[j, 1] -= py
    for i in range(k):
        newp[i, 0] += dx[i, 0]
        newp[i, 1] += dx[i, 1]


@numba.njit(cache=True)
def _keep_off_walls(i, st, newp, fp, occ, offsets, cand, affine, res):
    """Accept person i's new position if its disc is clear of the walls; else slide it out along
    the nearest wall's normal (up to three times, for a corner), removing the velocity into the
    wall; else stay (the old position is clear by induction) and stop."""
    r = fp[i, F_RADIUS]
    x = newp[i, 0]
    y = newp[i, 1]
    vx = st[i, 2]
    vy = st[i, 3]
    for _ in range(SLIDES + 1):
        d, qx, qy = nearest_wall(x, y, occ, offsets, cand, affine, res)
        if d >= r - WALL_SLACK_M:
            st[i, 0] = x
            st[i, 1] = y
            st[i, 2] = vx
            st[i, 3] = vy
            return
        if not d > _EPS:
            break
        nx = (x - qx) / d
        ny = (y - qy) / d
        x = qx + nx * r
        y = qy + ny * r
        vn = vx * nx + vy * ny
        if vn < 0.0:
            vx -= vn * nx
            vy -= vn * ny
    st[i, 2] = 0.0
    st[i, 3] = 0.0


def advance_people_reference(n_sub, h, st, fp, goal, mode, leader, timer, carrots, grid, robot, lp):
    """Reference of :func:`advance_people` in plain Python over the reference pieces (in place)."""
    for step in range(n_sub):
        due = _due_reference(st, goal, mode, leader, timer, lp)
        if due >= 0:
            return step, due
        e, s = _desired_reference(st, fp, goal, mode, leader, carrots, grid, lp)
        idx = np.flatnonzero(mode != GONE)
        acc = _accel_reference(st, fp, mode, leader, e, s, idx, grid, robot, lp)
        newp = st[:, :2].copy()
        for i in idx:
            v = st[i, 2:] + h * acc[i]
            sp = float(np.hypot(*v))
            if sp > fp[i, F_VMAX]:
                v = v * (fp[i, F_VMAX] / sp)
            st[i, 2:] = v
            newp[i] = st[i, :2] + h * v
            timer[i] -= h
        newp += _separation_reference(newp, fp, idx)
        _slide_reference(st, fp, newp, idx, grid)
    return n_sub, -1


def _due_reference(st, goal, mode, leader, timer, lp) -> int:
    """The first leader whose pause or walk ends now (-1: none)."""
    for i in range(st.shape[0]):
        if leader[i] != i:
            continue
        at_goal = math.hypot(*(goal[i] - st[i, :2])) <= lp[P_GOAL_TOL]
        if (mode[i] == PAUSE and timer[i] <= 0.0) or (mode[i] == WALK and (at_goal or timer[i] <= 0.0)):
            return i
    return -1


def _desired_reference(st, fp, goal, mode, leader, carrots, grid, lp):
    """Each walker's desired direction (toward its cell's carrot) and speed (slowing near the goal)."""
    k = st.shape[0]
    cols = grid.shape[1]
    e = np.zeros((k, 2))
    s = np.zeros(k)
    for i in range(k):
        if mode[i] != WALK:
            continue
        if leader[i] != i and mode[leader[i]] == PAUSE and math.hypot(*(goal[i] - st[i, :2])) <= lp[
                P_FOLLOW_STOP]:
            continue
        cell = grid.world_to_cell(st[i, :2])
        if grid.in_bounds(cell):
            dvec = carrots[i, int(cell[0]) * cols + int(cell[1])] - st[i, :2]
            n = float(np.hypot(*dvec))
            if n > 1e-9:
                e[i] = dvec / n
                s[i] = min(fp[i, F_V0], math.hypot(*(goal[i] - st[i, :2])) / fp[i, F_TAU])
    return e, s


def _accel_reference(st, fp, mode, leader, e, s, idx, grid, robot, lp):
    """The social force on every person in the world: driving, other people, the robot, walls, group."""
    k = st.shape[0]
    rot = np.array([[lp[P_COS_BIAS], -lp[P_SIN_BIAS]], [lp[P_SIN_BIAS], lp[P_COS_BIAS]]])
    pair = pair_accel_reference(lp, st[idx, :2], st[idx, 2:], e[idx]).sum(axis=1) @ rot.T
    acc = np.zeros((k, 2))
    acc[idx] = (s[idx, None] * e[idx] - st[idx, 2:]) / fp[idx, F_TAU, None] + pair
    rsp = math.hypot(robot[2], robot[3])
    re = np.array([robot[2], robot[3]]) / rsp if rsp > 1e-9 else np.zeros(2)
    for i in idx:
        if robot[5] > 0 and fp[i, F_REACTIVE] > 0:
            two = pair_accel_reference(lp, np.array([st[i, :2], robot[:2]]),
                                       np.array([st[i, 2:], robot[2:4]]), np.array([e[i], re]))
            acc[i] += rot @ two[0, 1]
        d, qx, qy = nearest_wall_reference(grid, st[i, 0], st[i, 1])
        if mode[i] == WALK and d > _EPS and np.isfinite(d):
            a = lp[P_WALL_U0] / lp[P_WALL_R] * math.exp(-d / lp[P_WALL_R])
            acc[i] += a * (st[i, :2] - (qx, qy)) / d
        if fp[i, F_GROUP_N] > 1:
            members = [j for j in idx if leader[j] == leader[i]]
            if len(members) > 1:
                u = st[members, :2].mean(axis=0) - st[i, :2]
                un = float(np.hypot(*u))
                if un > 0.5 * (len(members) - 1):
                    acc[i] += lp[P_GROUP_BETA] * u / un
    return acc


def _separation_reference(newp, fp, idx):
    """The shifts that push overlapping bodies apart, half each."""
    shift = np.zeros_like(newp)
    for a_ in idx:
        for b_ in idx:
            if b_ <= a_:
                continue
            rv = newp[a_] - newp[b_]
            d = float(np.hypot(*rv))
            over = fp[a_, F_RADIUS] + fp[b_, F_RADIUS] - d
            if over > 0 and d > _EPS:
                shift[a_] += 0.5 * over * rv / d
                shift[b_] -= 0.5 * over * rv / d
    return shift


def _slide_reference(st, fp, newp, idx, grid) -> None:
    """Move every person to its new position, slid along any wall it would enter (or stopped)."""
    for i in idx:
        r = fp[i, F_RADIUS]
        p = newp[i].copy()
        v = st[i, 2:].copy()
        for _ in range(SLIDES + 1):
            d, qx, qy = nearest_wall_reference(grid, *p)
            if d >= r - WALL_SLACK_M:
                st[i, :2] = p
                st[i, 2:] = v
                break
            if not d > _EPS:
                st[i, 2:] = 0.0
                break
            n = (p - (qx, qy)) / d
            p = np.array([qx, qy]) + n * r
            vn = float(v @ n)
            if vn < 0:
                v = v - vn * n
        else:
            st[i, 2:] = 0.0
