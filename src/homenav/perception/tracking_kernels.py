"""The tracker's hot loops: scan segmentation into disc detections, and the Kalman filter's steps.

:func:`detect_kernel` turns one scan's returns into disc detections in one pass over the returns
(O(k) for k returns, plus O(returns of the cluster) per cluster for the fit; :func:`refit_kernel`
fits a detection again with a given radius, O(k) per detection);
:func:`predict_kernel`, :func:`gate_kernel` and :func:`update_kernel` are the constant-velocity
Kalman filter's prediction, the Mahalanobis gate and the measurement update for all tracks at
once (O(n), O(n k), O(assigned pairs)). The algorithms are described in
:mod:`homenav.perception.tracking`, which is the module to call; this one holds the compiled
kernels and, beside each, the plain-Python reference the tests compare it with
(:func:`detect_reference`, :func:`fit_circle_reference` for :func:`refit_kernel`,
:func:`predict_reference`, :func:`gate_reference`, :func:`update_reference`). The references are
written independently (lists, numpy matrices), not as copies of the kernels.

Segmentation (Borges & Aldon, "Line extraction in 2D range images for mobile robotics", J.
Intelligent and Robotic Systems 40, 2004, the adaptive breakpoint detector): two returns adjacent
in scan order belong to one segment if both are mover candidates and their distance is at most
``rho sin(dphi) / sin(lambda - dphi) + 3 sigma_r`` (``rho`` the nearer range, ``dphi`` their
bearing difference, ``lambda`` the shallowest incidence a surface may be seen at and still count
as continuous, ``sigma_r`` the range noise). A full-circle scan is cyclic: the last and the first
return are adjacent too (a partial field of view has a gap of at least ``lambda`` there, which
breaks it). The walk starts at a candidate its predecessor does not join, so no segment is cut
by the start of the list. Consecutive segments are one object (*bridged*) if every return between
their facing ends is nearer than both by ``3 sqrt(2) sigma_r`` and the ends lie within a mover's
diameter; this is checked across the walk's start too.

An edge of a cluster is *occluded* if the next return beyond it (within ``lambda``) is nearer by
``3 sqrt(2) sigma_r``, *clear* if the adjacent beam's return is farther by as much, else
unknown (a dropped beam, nothing in range, or a surface at the same range). A cluster becomes a
disc detection: its radius from the angular width, ``r = D sin(beta)``, ``beta`` half the span
plus half a beam spacing, ``D`` the centre's distance (three fixed-point rounds on ``D`` and
``r``, where ``D`` is the mean of ``a + sqrt(r^2 - s^2)`` over the returns at depth ``a`` and
offset ``s`` along and across the centre's bearing: exact for a point of the visible arc); then
the fixed-radius least-squares circle (:func:`_fit_circle`, Gauss-Newton) from that start. With an
occluded edge the radius is the default (or the visible width if larger) and the start bearing
that radius's half-angle from the clear edge.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# columns of a detection row written by detect_kernel
D_X, D_Y, D_R, D_RELIABLE, D_N, D_RXX, D_RXY, D_RYY, D_VAR_R = range(9)
N_FEATURES = 9

_GN_ITERATIONS = 6  # Gauss-Newton rounds of the fixed-radius circle fit (from a centimetre off: 1e-9 m)

# an edge of a segment, judged by the neighbouring beam outside it
EDGE_CLEAR, EDGE_OCCLUDED, EDGE_UNKNOWN = 0, 1, 2

#: the mean of r / sqrt(r^2 - s^2) over offsets s uniform on the silhouette (-r, r): how much a
#: radius error moves the fitted depth D (d D / d r)
DEPTH_PER_RADIUS = math.pi / 2.0


@numba.njit(cache=True)
def _wrap(a):  # pragma: no cover - compiled
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True)
def _joined(px, py, rho, phi, cand, i, j, incidence, noise3):  # pragma: no cover - compiled
    if not (cand[i] and cand[j]):
        return False
    dphi = abs(_wrap(phi[j] - phi[i]))
    if dphi >= incidence:
        return False
    d_max = min(rho[i], rho[j]) * math.sin(dphi) / math.sin(incidence - dphi) + noise3
    return math.hypot(px[j] - px[i], py[j] - py[i]) <= d_max


@numba.njit(cache=True)
def _edge(rho, phi, n, inner, outer, angular_res, incidence, margin):  # pragma: no cover - compiled
    gap = abs(_wrap(phi[inner] - phi[outer]))
    if rho[outer] < rho[inner] - margin and gap < incidence:
        return EDGE_OCCLUDED  # the next return is nearer (beyond a dropped beam or two, maybe)
    if gap > 1.5 * angular_res:
        return EDGE_UNKNOWN  # no adjacent return: a dropout or nothing within range
    if rho[outer] > rho[inner] + margin:
        return EDGE_CLEAR
    return EDGE_UNKNOWN


@numba.njit(cache=True)
def _bridged(px, py, rho, n, start, a, b, reach, margin):  # pragma: no cover - compiled
    """Whether walk positions ``a`` < ``b`` (the facing ends of two segments) have returns
    between them, all nearer than both by ``margin``, and lie within ``reach`` of each other."""
    if b - a < 2:
        return False
    i = (start + a) % n
    j = (start + b) % n
    if math.hypot(px[j] - px[i], py[j] - py[i]) > reach:
        return False
    limit = min(rho[i], rho[j]) - margin
    for w in range(a + 1, b):
        if rho[(start + w) % n] >= limit:
            return False
    return True


@numba.njit(cache=True)
def _fit_circle(px, py, idx, length, cx, cy, r, var_r, range_sd, min_sd, out):  # pragma: no cover - compiled
    """Gauss-Newton fit of the centre of a circle of fixed radius ``r`` to the points
    ``(px, py)[idx[:length]]`` from ``(cx, cy)``; ``out[:5]`` = centre and covariance (xx, xy, yy)."""
    for it in range(_GN_ITERATIONS + 1):
        a00 = a01 = a11 = b0 = b1 = h0 = h1 = sse = 0.0
        for m in range(length):
            i = idx[m]
            dx = px[i] - cx
            dy = py[i] - cy
            d = math.hypot(dx, dy)
            if d < 1e-12:
                continue
            ux = dx / d
            uy = dy / d
            e = d - r
            a00 += ux * ux
            a01 += ux * uy
            a11 += uy * uy
            b0 += ux * e
            b1 += uy * e
            h0 += ux
            h1 += uy
            sse += e * e
        det = a00 * a11 - a01 * a01
        if det <= 1e-9 * length * length or it == _GN_ITERATIONS:
            break
        sx = (a11 * b0 - a01 * b1) / det
        sy = (a00 * b1 - a01 * b0) / det
        step = math.hypot(sx, sy)
        if step > 0.5 * r:  # a far step means a poorly conditioned arc: keep to its neighbourhood
            sx *= 0.5 * r / step
            sy *= 0.5 * r / step
        cx += sx
        cy += sy
        if step < 1e-9:
            break
    sigma2 = range_sd * range_sd
    if length > 2:
        sigma2 = max(sigma2, sse / (length - 2))
    if det > 1e-9 * length * length:
        i00 = a11 / det
        i01 = -a01 / det
        i11 = a00 / det
        g0 = i00 * h0 + i01 * h1  # the centre moves by -g per metre of radius
        g1 = i01 * h0 + i11 * h1
        c00 = sigma2 * i00 + var_r * g0 * g0
        c01 = sigma2 * i01 + var_r * g0 * g1
        c11 = sigma2 * i11 + var_r * g1 * g1
    else:
        c00 = c11 = r * r + var_r
        c01 = 0.0
    out[0] = cx
    out[1] = cy
    out[2] = c00 + min_sd * min_sd
    out[3] = c01
    out[4] = c11 + min_sd * min_sd


@numba.njit(cache=True)
def detect_kernel(points, ox, oy, cand, angular_res, range_sd, incidence, min_points, min_radius,
                  max_radius, default_radius, radius_sd, min_sd, out, labels):  # pragma: no cover - compiled
    """Disc detections of one scan; returns their count.

    ``points`` (k, 2) world returns in scan order, ``cand`` (k,) bool mover candidates, ``out``
    (k, N_FEATURES) receives one row per detection (columns ``D_*``), ``labels`` (k,) int the
    detection index of each return (-1: none).
    """
    n = points.shape[0]
    px = points[:, 0] - ox
    py = points[:, 1] - oy
    rho = np.empty(n)
    phi = np.empty(n)
    for i in range(n):
        rho[i] = math.hypot(px[i], py[i])
        phi[i] = math.atan2(py[i], px[i])
        labels[i] = -1
    noise3 = 3.0 * range_sd
    margin = 3.0 * math.sqrt(2.0) * range_sd
    # the walk starts at a candidate that no predecessor joins (cyclic), so no segment is cut in two
    start = -1
    any_cand = False
    for i in range(n):
        if cand[i]:
            any_cand = True
            if n == 1 or not _joined(px, py, rho, phi, cand, (i - 1) % n, i, incidence, noise3):
                start = i
                break
    if not any_cand:
        return 0
    ring = start < 0  # every return a candidate, each joined to the next: one closed segment
    if ring:
        start = 0
    seg_first = np.empty(n, dtype=np.int64)  # walk positions
    seg_len = np.zeros(n, dtype=np.int64)
    n_seg = 0
    for t in range(n):
        i = (start + t) % n
        if not cand[i]:
            continue
        if t > 0 and n_seg > 0 and _joined(px, py, rho, phi, cand, (i - 1) % n, i, incidence, noise3):
            seg_len[n_seg - 1] += 1
        else:
            seg_first[n_seg] = t
            seg_len[n_seg] = 1
            n_seg += 1
    # segments cut by something nearer between them (a table leg in front of a person) are one
    # object if their facing ends are within a mover's diameter
    grp_first = np.empty(n_seg, dtype=np.int64)
    grp_last = np.empty(n_seg, dtype=np.int64)
    n_grp = 0
    for g in range(n_seg):
        if n_grp > 0 and _bridged(px, py, rho, n, start, seg_first[g - 1] + seg_len[g - 1] - 1, seg_first[g],
                                  2.0 * max_radius, margin):
            grp_last[n_grp - 1] = g
        else:
            grp_first[n_grp] = g
            grp_last[n_grp] = g
            n_grp += 1
    # ... also across the walk's start (the last group's end and the first group's beginning)
    wrap_merge = n_grp > 1 and _bridged(px, py, rho, n, start, seg_first[n_seg - 1] + seg_len[n_seg - 1] - 1,
                                        seg_first[0] + n, 2.0 * max_radius, margin)
    idx = np.empty(n, dtype=np.int64)
    fit = np.empty(5)
    n_det = 0
    for gr in range(1 if wrap_merge else 0, n_grp):
        length = 0
        for g in range(grp_first[gr], grp_last[gr] + 1):
            for m in range(seg_len[g]):
                idx[length] = (start + seg_first[g] + m) % n
                length += 1
        if wrap_merge and gr == n_grp - 1:
            for g in range(grp_first[0], grp_last[0] + 1):
                for m in range(seg_len[g]):
                    idx[length] = (start + seg_first[g] + m) % n
                    length += 1
        if length < min_points or ring:
            continue
        first = idx[0]
        last = idx[length - 1]
        span = 0.0
        mean_rho = rho[first]
        for m in range(1, length):
            span += _wrap(phi[idx[m]] - phi[idx[m - 1]])
            mean_rho += rho[idx[m]]
        mean_rho /= length
        sgn = 1.0 if span >= 0.0 else -1.0
        half_w = 0.5 * (abs(span) + angular_res)  # half the angular width of the silhouette
        if half_w >= 0.5 * math.pi:
            continue  # all around the sensor: not a disc in front of it
        e_first = EDGE_UNKNOWN
        e_last = EDGE_UNKNOWN
        if length < n:
            e_first = _edge(rho, phi, n, first, (first - 1) % n, angular_res, incidence, margin)
            e_last = _edge(rho, phi, n, last, (last + 1) % n, angular_res, incidence, margin)
        occ_first = e_first == EDGE_OCCLUDED
        occ_last = e_last == EDGE_OCCLUDED
        occluded = occ_first or occ_last
        # the near-side fit: fixed point on (D, r); the width gives r when both edges are seen
        r = mean_rho * math.sin(half_w)
        depth = mean_rho + DEPTH_PER_RADIUS * 0.5 * r
        phi_c = phi[first] + 0.5 * span
        r_width = r
        for _ in range(3):
            r_width = depth * math.sin(half_w)
            if occluded:
                r = max(default_radius, r_width)
                beta = math.asin(min(r / depth, 1.0))
                if occ_first and not occ_last:
                    phi_c = phi[last] + sgn * (0.5 * angular_res - beta)
                elif occ_last and not occ_first:
                    phi_c = phi[first] - sgn * (0.5 * angular_res - beta)
            else:
                r = min(max(r_width, min_radius), max_radius)
            acc = 0.0
            for m in range(length):
                da = phi[idx[m]] - phi_c
                s = rho[idx[m]] * math.sin(da)
                acc += rho[idx[m]] * math.cos(da) + math.sqrt(max(r * r - s * s, 0.0))
            depth = acc / length
        if r_width > max_radius:
            continue  # wider than any mover (a lower bound if occluded): not a disc
        if occluded:
            var_r = radius_sd * radius_sd
        else:
            sd_r = depth * math.cos(half_w) * angular_res / math.sqrt(24.0)
            var_r = sd_r * sd_r
        _fit_circle(px, py, idx, length, depth * math.cos(phi_c), depth * math.sin(phi_c), r, var_r, range_sd,
                    min_sd, fit)
        row = out[n_det]
        row[D_X] = ox + fit[0]
        row[D_Y] = oy + fit[1]
        row[D_R] = r
        row[D_RELIABLE] = 1.0 if (e_first == EDGE_CLEAR and e_last == EDGE_CLEAR
                                  and min_radius <= r_width <= max_radius) else 0.0
        row[D_N] = length
        row[D_RXX] = fit[2]
        row[D_RXY] = fit[3]
        row[D_RYY] = fit[4]
        row[D_VAR_R] = var_r
        for m in range(length):
            labels[idx[m]] = n_det
        n_det += 1
    return n_det


@numba.njit(cache=True)
def refit_kernel(points, labels, dets, centres, radii, var_r, range_sd, min_sd, out):  # pragma: no cover
    """Refit detection ``dets[m]`` (its returns: ``labels == dets[m]``) with radius ``radii[m]`` from
    ``centres[m]``; ``out[m]`` = centre and covariance (xx, xy, yy)."""
    n = points.shape[0]
    idx = np.empty(n, dtype=np.int64)
    fit = np.empty(5)
    for m in range(dets.shape[0]):
        length = 0
        for i in range(n):
            if labels[i] == dets[m]:
                idx[length] = i
                length += 1
        _fit_circle(points[:, 0], points[:, 1], idx, length, centres[m, 0], centres[m, 1], radii[m], var_r[m],
                    range_sd, min_sd, fit)
        for j in range(5):
            out[m, j] = fit[j]


def fit_circle_reference(points, centre, r, var_r, range_sd, min_sd):
    """Plain numpy :func:`_fit_circle`: ``(centre (2,), covariance (2, 2))`` of the fixed-radius
    least-squares circle through ``points`` (n, 2), from ``centre``."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    c = np.array(centre, dtype=float)

    def normal_equations(c):
        d = p - c
        dist = np.hypot(d[:, 0], d[:, 1])
        u = d[dist >= 1e-12] / dist[dist >= 1e-12, None]
        e = dist[dist >= 1e-12] - r
        return u.T @ u, u.T @ e, u.sum(axis=0), float(e @ e)

    for it in range(_GN_ITERATIONS + 1):
        A, b, h, sse = normal_equations(c)
        ok = np.linalg.det(A) > 1e-9 * len(p) ** 2
        if not ok or it == _GN_ITERATIONS:
            break
        step = np.linalg.solve(A, b)
        norm = float(np.hypot(*step))
        c = c + (step if norm <= 0.5 * r else step * (0.5 * r / norm))
        if norm < 1e-9:
            break
    sigma2 = max(range_sd ** 2, sse / (len(p) - 2)) if len(p) > 2 else range_sd ** 2
    if ok:
        Ainv = np.linalg.inv(A)
        g = Ainv @ h
        cov = sigma2 * Ainv + var_r * np.outer(g, g)
    else:
        cov = np.eye(2) * (r * r + var_r)
    return c, cov + np.eye(2) * min_sd ** 2


def detect_reference(points, origin, cand, angular_res, range_sd, incidence, min_points, min_radius,
                     max_radius, default_radius, radius_sd, min_sd):
    """Plain-Python :func:`detect_kernel`: returns ``(rows, labels)`` as an ``(m, N_FEATURES)``
    array and a list; segments are found by rotating the return list to a break instead of a
    cyclic walk."""
    ox, oy = float(origin[0]), float(origin[1])
    pts = [(float(x) - ox, float(y) - oy) for x, y in np.asarray(points, dtype=float)]
    cand = [bool(c) for c in cand]
    n = len(pts)
    rho = [math.hypot(x, y) for x, y in pts]
    phi = [math.atan2(y, x) for x, y in pts]
    labels = [-1] * n

    def wrap(a):
        return (a + math.pi) % (2.0 * math.pi) - math.pi

    def joined(i, j):
        if not (cand[i] and cand[j]):
            return False
        dphi = abs(wrap(phi[j] - phi[i]))
        if dphi >= incidence:
            return False
        limit = min(rho[i], rho[j]) * math.sin(dphi) / math.sin(incidence - dphi) + 3.0 * range_sd
        return math.dist(pts[i], pts[j]) <= limit

    if not any(cand):
        return np.zeros((0, N_FEATURES)), labels
    breaks = [i for i in range(n) if cand[i] and (n == 1 or not joined((i - 1) % n, i))]
    if not breaks:
        return np.zeros((0, N_FEATURES)), labels  # one closed ring around the sensor
    order = [(breaks[0] + t) % n for t in range(n)]
    segments: list[list[int]] = []
    for pos, i in enumerate(order):
        if not cand[i]:
            continue
        if segments and pos > 0 and segments[-1][-1] == order[pos - 1] and joined(order[pos - 1], i):
            segments[-1].append(i)
        else:
            segments.append([i])
    margin = 3.0 * math.sqrt(2.0) * range_sd
    # two segments with only nearer returns between their facing ends, within a diameter: one object
    def bridged(i, j, wrap_around=False):
        a, b = order.index(i), order.index(j) + (n if wrap_around else 0)
        between = [rho[order[w % n]] for w in range(a + 1, b)]
        return bool(between) and max(between) < min(rho[i], rho[j]) - margin and \
            math.dist(pts[i], pts[j]) <= 2.0 * max_radius

    groups: list[list[int]] = []
    for seg in segments:
        if groups and bridged(groups[-1][-1], seg[0]):
            groups[-1] = groups[-1] + seg
        else:
            groups.append(list(seg))
    if len(groups) > 1 and bridged(groups[-1][-1], groups[0][0], wrap_around=True):
        groups = groups[1:-1] + [groups[-1] + groups[0]]

    def edge(inner, outer):
        gap = abs(wrap(phi[inner] - phi[outer]))
        if rho[outer] < rho[inner] - margin and gap < incidence:
            return EDGE_OCCLUDED
        if gap > 1.5 * angular_res:
            return EDGE_UNKNOWN
        if rho[outer] > rho[inner] + margin:
            return EDGE_CLEAR
        return EDGE_UNKNOWN

    rows = []
    for seg in groups:
        if len(seg) < min_points:
            continue
        span = sum(wrap(phi[b] - phi[a]) for a, b in zip(seg[:-1], seg[1:], strict=True))
        sgn = 1.0 if span >= 0 else -1.0
        half_w = (abs(span) + angular_res) / 2.0
        if half_w >= math.pi / 2:
            continue
        first, last = seg[0], seg[-1]
        e_first = e_last = EDGE_UNKNOWN
        if len(seg) < n:
            e_first, e_last = edge(first, (first - 1) % n), edge(last, (last + 1) % n)
        occ_first, occ_last = e_first == EDGE_OCCLUDED, e_last == EDGE_OCCLUDED
        occluded = occ_first or occ_last
        mean_rho = sum(rho[i] for i in seg) / len(seg)
        r = mean_rho * math.sin(half_w)
        depth = mean_rho + DEPTH_PER_RADIUS * r / 2.0
        phi_c = phi[first] + span / 2.0
        r_width = r
        for _ in range(3):
            r_width = depth * math.sin(half_w)
            if occluded:
                r = max(default_radius, r_width)
                beta = math.asin(min(r / depth, 1.0))
                if occ_first and not occ_last:
                    phi_c = phi[last] + sgn * (angular_res / 2.0 - beta)
                elif occ_last and not occ_first:
                    phi_c = phi[first] - sgn * (angular_res / 2.0 - beta)
            else:
                r = min(max(r_width, min_radius), max_radius)
            depth = sum(rho[i] * math.cos(phi[i] - phi_c)
                        + math.sqrt(max(r * r - (rho[i] * math.sin(phi[i] - phi_c)) ** 2, 0.0)) for i in seg
                        ) / len(seg)
        if r_width > max_radius:
            continue
        var_r = radius_sd ** 2 if occluded else \
            (depth * math.cos(half_w) * angular_res / math.sqrt(24.0)) ** 2
        start = (depth * math.cos(phi_c), depth * math.sin(phi_c))
        c, cov = fit_circle_reference([pts[i] for i in seg], start, r, var_r, range_sd, min_sd)
        reliable = e_first == EDGE_CLEAR and e_last == EDGE_CLEAR and min_radius <= r_width <= max_radius
        for i in seg:
            labels[i] = len(rows)
        rows.append([ox + c[0], oy + c[1], r, float(reliable), len(seg), cov[0, 0], cov[0, 1], cov[1, 1],
                     var_r])
    return np.array(rows, dtype=float).reshape(-1, N_FEATURES), labels


# ------------------------------------------------------------------ Kalman filter
@numba.njit(cache=True)
def predict_kernel(x, P, dt, q):  # pragma: no cover - compiled
    """Constant-velocity prediction of every track by ``dt`` in place: ``x = F x``,
    ``P = F P F' + Q`` with the white-acceleration ``Q`` of spectral density ``q``."""
    q11 = q * dt * dt * dt / 3.0
    q12 = q * dt * dt / 2.0
    q22 = q * dt
    for t in range(x.shape[0]):
        x[t, 0] += dt * x[t, 2]
        x[t, 1] += dt * x[t, 3]
        p = P[t]
        # rows then columns of F = [[I, dt I], [0, I]]
        for j in range(4):
            p[0, j] += dt * p[2, j]
            p[1, j] += dt * p[3, j]
        for i in range(4):
            p[i, 0] += dt * p[i, 2]
            p[i, 1] += dt * p[i, 3]
        p[0, 0] += q11
        p[1, 1] += q11
        p[0, 2] += q12
        p[2, 0] += q12
        p[1, 3] += q12
        p[3, 1] += q12
        p[2, 2] += q22
        p[3, 3] += q22


@numba.njit(cache=True)
def gate_kernel(x, P, z, R, d2, logdet):  # pragma: no cover - compiled
    """Squared Mahalanobis distance ``d2[t, m]`` of measurement ``z[m]`` from track ``t``'s
    predicted position, and ``log det`` of the innovation covariance ``S = P_pos + R[m]``."""
    for t in range(x.shape[0]):
        for m in range(z.shape[0]):
            s00 = P[t, 0, 0] + R[m, 0, 0]
            s01 = P[t, 0, 1] + R[m, 0, 1]
            s11 = P[t, 1, 1] + R[m, 1, 1]
            det = s00 * s11 - s01 * s01
            if det <= 0.0:
                d2[t, m] = np.inf
                logdet[t, m] = 0.0
                continue
            ex = z[m, 0] - x[t, 0]
            ey = z[m, 1] - x[t, 1]
            d2[t, m] = (s11 * ex * ex - 2.0 * s01 * ex * ey + s00 * ey * ey) / det
            logdet[t, m] = math.log(det)


@numba.njit(cache=True)
def update_kernel(x, P, rows, z, R):  # pragma: no cover - compiled
    """Kalman update of track ``rows[m]`` with position measurement ``z[m]`` (covariance ``R[m]``),
    in place, Joseph form ``P = (I - K H) P (I - K H)' + K R K'`` (stays symmetric positive)."""
    A = np.empty((4, 4))
    B = np.empty((4, 4))
    K = np.empty((4, 2))
    for m in range(rows.shape[0]):
        t = rows[m]
        p = P[t]
        s00 = p[0, 0] + R[m, 0, 0]
        s01 = p[0, 1] + R[m, 0, 1]
        s11 = p[1, 1] + R[m, 1, 1]
        det = s00 * s11 - s01 * s01
        i00 = s11 / det
        i01 = -s01 / det
        i11 = s00 / det
        for i in range(4):
            K[i, 0] = p[i, 0] * i00 + p[i, 1] * i01
            K[i, 1] = p[i, 0] * i01 + p[i, 1] * i11
        ex = z[m, 0] - x[t, 0]
        ey = z[m, 1] - x[t, 1]
        for i in range(4):
            x[t, i] += K[i, 0] * ex + K[i, 1] * ey
        # A = I - K H
        for i in range(4):
            for j in range(4):
                A[i, j] = (1.0 if i == j else 0.0) - (K[i, j] if j < 2 else 0.0)
        for i in range(4):
            for j in range(4):
                acc = 0.0
                for k in range(4):
                    acc += A[i, k] * p[k, j]
                B[i, j] = acc
        for i in range(4):
            for j in range(i, 4):
                acc = 0.0
                for k in range(4):
                    acc += B[i, k] * A[j, k]
                acc += (K[i, 0] * (R[m, 0, 0] * K[j, 0] + R[m, 0, 1] * K[j, 1])
                        + K[i, 1] * (R[m, 0, 1] * K[j, 0] + R[m, 1, 1] * K[j, 1]))
                p[i, j] = acc
                p[j, i] = acc


def _F(dt: float) -> np.ndarray:
    F = np.eye(4)
    F[0, 2] = F[1, 3] = dt
    return F


def process_noise(dt: float, q: float) -> np.ndarray:
    """The 4 x 4 discretised white-acceleration process noise ``Q`` (Bar-Shalom et al. 2001, 6.2.2).

    >>> process_noise(1.0, 3.0)[[0, 0, 2], [0, 2, 2]].tolist()   # q dt^3/3, q dt^2/2, q dt
    [1.0, 1.5, 3.0]
    """
    blk = q * np.array([[dt ** 3 / 3.0, dt ** 2 / 2.0], [dt ** 2 / 2.0, dt]])
    return np.kron(blk, np.eye(2))


def predict_reference(x, P, dt, q):
    """Plain numpy :func:`predict_kernel` (returns new arrays)."""
    F = _F(dt)
    Q = process_noise(dt, q)
    return (np.array([F @ xi for xi in x]).reshape(-1, 4),
            np.array([F @ Pi @ F.T + Q for Pi in P]).reshape(-1, 4, 4))


def gate_reference(x, P, z, R):
    """Plain numpy :func:`gate_kernel`: ``(d2, logdet)`` arrays ``(n, m)``."""
    H = np.eye(2, 4)
    d2 = np.empty((len(x), len(z)))
    logdet = np.empty((len(x), len(z)))
    for t in range(len(x)):
        for m in range(len(z)):
            S = H @ P[t] @ H.T + R[m]
            y = z[m] - H @ x[t]
            d2[t, m] = float(y @ np.linalg.solve(S, y))
            logdet[t, m] = float(np.log(np.linalg.det(S)))
    return d2, logdet


def update_reference(x, P, rows, z, R):
    """Plain numpy :func:`update_kernel` (returns new arrays)."""
    x, P = np.array(x, dtype=float), np.array(P, dtype=float)
    H = np.eye(2, 4)
    for m, t in enumerate(rows):
        S = H @ P[t] @ H.T + R[m]
        K = P[t] @ H.T @ np.linalg.inv(S)
        x[t] = x[t] + K @ (z[m] - H @ x[t])
        A = np.eye(4) - K @ H
        P[t] = A @ P[t] @ A.T + K @ R[m] @ K.T
    return x, P
