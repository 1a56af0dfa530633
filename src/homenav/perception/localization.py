"""Scan-to-map localisation: a bounded pose error, as AMCL keeps one, from one scan at a time.

What it computes: given a :class:`~homenav.perception.lidar.Scan` and a prior pose (the odometry's
estimate), the pose that best lays the scan's returns on the static map's obstacle surfaces, and
its uncertainty. Three steps, on a *signed distance field* of the map:

0. **The field** (built once per map and cached): at nodes every ``h <= field_step_m`` metres,
   aligned with the cell faces (``h`` divides the resolution), the distance to the surface of the
   obstacles -- positive in free space, negative inside an occupied cell (and beyond the map edge),
   so a return pushed into a wall scores as badly as one short of it. Both parts come from
   :func:`homenav.maps.distance.static_clearance_many` (exact point-to-square distances): the free
   side on the map, the occupied side on the map's complement (padded so that its edge lies far
   outside). The field is read by bilinear interpolation, which is exact across a flat face since
   faces lie on node lines.
1. **Which returns count**: a return whose point at the prior lies farther than ``explained_m``
   from any mapped surface is a mover or an unmapped object and gets no weight (a likelihood-field
   model with its outliers removed; Thrun et al. section 6.4).
2. **Correlative search** (Olson 2009): every pose of a small grid around the prior
   (``+-search_xy_m`` in steps of ``search_step_xy_m``, ``+-search_theta_rad`` in steps of
   ``search_step_theta_rad``) is scored with up to ``search_points`` evenly spread returns,
   ``sum exp(-d^2 / (2 search_sigma_m^2))``; the best start (the prior wins ties) escapes the local
   minima a few centimetres of odometry drift can put the refinement in.
3. **Refinement**: Gauss-Newton on ``sum w_i d_i^2 / point_sigma_m^2 + (p - p0)' P (p - p0)`` with
   Tukey biweights ``w_i = (1 - (d_i / inlier_m)^2)^2`` (0 beyond ``inlier_m``), the analytic
   gradient of the interpolated field, and the prior ``p0`` (odometry) with information
   ``P = diag(prior_sigma_xy_m^-2, prior_sigma_xy_m^-2, prior_sigma_theta_rad^-2)``, which keeps a
   direction the scan cannot see (along a corridor) where odometry put it.

The uncertainty is the Laplace approximation of the match's likelihood at its peak: the inverse of
the Gauss-Newton information ``sum w_i J_i J_i' / s^2 + P`` with ``s^2`` the residuals' weighted
mean square (at least ``sigma_floor_m^2``); its diagonal gives ``std_x_m``, ``std_y_m`` and
``std_theta_rad``. With fewer than ``min_points`` weighted returns the scan is not used: the
estimate is the prior with the prior's uncertainty (``matched`` False).

:class:`Localizer` keeps the correction between the odometry frame and the map (as AMCL publishes
``map -> odom``): each scan corrects the odometry's pose, and between scans the corrected pose is
the odometry's moved by the last correction.

Complexity: the field O(nodes x candidates of the distance index), once per map; it holds 8 bytes
per node, ``(resolution / h)^2`` nodes per cell (4 on a 5 cm map, 64 on the home map's 20 cm).
Per scan O(n) for the gate, O(candidates x search_points) for the search, O(iterations x n) for the
refinement, ``n`` the returns. The compiled kernel :func:`_match_kernel` has the plain-Python
reference :func:`match_reference` beside it; the tests check they agree.

References: E. Olson, "Real-time correlative scan matching", ICRA 2009; S. Thrun, W. Burgard,
D. Fox, *Probabilistic Robotics*, MIT Press 2005, sections 6.4 (likelihood field) and 8.3 (MCL:
AMCL's map -> odom correction); S. Kohlbrecher et al., "A flexible and scalable SLAM system with full
3D motion estimation" (Hector mapping: Gauss-Newton on an interpolated map), SSRR 2011;
P. J. Huber, *Robust Statistics*, 1981 (M-estimators; Tukey's biweight).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numba
import numpy as np

from homenav.errors import InvalidParameterError, shorten
from homenav.maps.distance import static_clearance_many
from homenav.maps.grid import GridMap
from homenav.perception._common import as_pose, check_count, check_field
from homenav.perception.lidar import Scan

__all__ = ["DistanceField", "Localizer", "LocalizerConfig", "PoseEstimate", "distance_field",
           "match_reference", "match_scan"]


@dataclass(frozen=True)
class LocalizerConfig:
    """Parameters of the scan-to-map matcher (metres, radians).

    Attributes
    ----------
    explained_m : float
        Returns farther than this from a mapped surface at the prior get no weight, in [0.01, 1].
    search_xy_m, search_theta_rad : float
        Half-widths of the correlative search window, in [0, 2] m and [0, 0.5] rad; 0 skips that axis.
    search_step_xy_m, search_step_theta_rad : float
        The search grid's steps, in (0, 0.1] each.
    search_points : int
        Returns scored per candidate (evenly spread over the scan), in [1, 4096].
    search_sigma_m : float
        Width of the search's score per return, in (0, 0.5].
    inlier_m : float
        Tukey's constant of the refinement: residuals beyond it get no weight, in (0, 1].
    point_sigma_m : float
        Assumed noise of one return's distance to the surface in the refinement, in (0, 0.5].
    sigma_floor_m : float
        Least residual sigma the uncertainty assumes, in (0, 0.5].
    iterations : int
        Most Gauss-Newton iterations, in [1, 50] (it stops earlier once a step is below 1e-6).
    prior_sigma_xy_m, prior_sigma_theta_rad : float
        The prior's (odometry's) uncertainty, in (0, 10] each.
    min_points : int
        Fewest weighted returns for a match, in [3, 4096].
    field_step_m : float
        Largest spacing of the distance field's nodes, in (0, 0.1].

    Examples
    --------
    >>> LocalizerConfig().inlier_m
    0.08
    >>> LocalizerConfig(search_step_xy_m=0.0)
    Traceback (most recent call last):
    ...
    homenav.errors.InvalidParameterError: LocalizerConfig.search_step_xy_m must be in (0, 0.1], got 0.0
    """

    explained_m: float = 0.15
    search_xy_m: float = 0.02
    search_step_xy_m: float = 0.01
    search_theta_rad: float = math.radians(1.0)
    search_step_theta_rad: float = math.radians(0.5)
    search_points: int = 60
    search_sigma_m: float = 0.03
    inlier_m: float = 0.08
    point_sigma_m: float = 0.02
    sigma_floor_m: float = 0.005
    iterations: int = 8
    prior_sigma_xy_m: float = 0.1
    prior_sigma_theta_rad: float = 0.1
    min_points: int = 20
    field_step_m: float = 0.025

    def __post_init__(self) -> None:
        own = "LocalizerConfig"
        spec = {
            "explained_m": (0.01, 1.0, False),
            "search_xy_m": (0.0, 2.0, False),
            "search_step_xy_m": (0.0, 0.1, True),
            "search_theta_rad": (0.0, 0.5, False),
            "search_step_theta_rad": (0.0, 0.1, True),
            "search_sigma_m": (0.0, 0.5, True),
            "inlier_m": (0.0, 1.0, True),
            "point_sigma_m": (0.0, 0.5, True),
            "sigma_floor_m": (0.0, 0.5, True),
            "prior_sigma_xy_m": (0.0, 10.0, True),
            "prior_sigma_theta_rad": (0.0, 10.0, True),
            "field_step_m": (0.0, 0.1, True),
        }
        for name, (lo, hi, lo_open) in spec.items():
            value = check_field(own, name, getattr(self, name), lo, hi, lo_open=lo_open)
            object.__setattr__(self, name, value)
        for name, (lo_n, hi_n) in {"search_points": (1, 4096), "iterations": (1, 50),
                                   "min_points": (3, 4096)}.items():
            object.__setattr__(self, name, check_count(own, name, getattr(self, name), lo_n, hi_n))


@dataclass(frozen=True, eq=False)
class PoseEstimate:
    """A pose estimate with its uncertainty.

    Attributes
    ----------
    x_m, y_m, theta_rad : float
        The pose (theta wrapped to [-pi, pi)).
    cov : numpy.ndarray
        ``(3, 3)`` covariance of ``(x, y, theta)``. Read-only.
    n_points : int
        Returns that carried weight in the match (0 if not matched).
    matched : bool
        Whether the scan corrected the prior (else the estimate is the prior).
    """

    x_m: float
    y_m: float
    theta_rad: float
    cov: np.ndarray
    n_points: int
    matched: bool

    def __post_init__(self) -> None:
        c = np.array(self.cov, dtype=np.float64).reshape(3, 3)
        c.setflags(write=False)
        object.__setattr__(self, "cov", c)

    @property
    def pose(self) -> tuple[float, float, float]:
        """``(x_m, y_m, theta_rad)``."""
        return self.x_m, self.y_m, self.theta_rad

    @property
    def std_x_m(self) -> float:
        return math.sqrt(max(float(self.cov[0, 0]), 0.0))

    @property
    def std_y_m(self) -> float:
        return math.sqrt(max(float(self.cov[1, 1]), 0.0))

    @property
    def std_theta_rad(self) -> float:
        return math.sqrt(max(float(self.cov[2, 2]), 0.0))


# ------------------------------------------------------------------ the field
@dataclass(frozen=True, eq=False)
class DistanceField:
    """The signed distance to the map's obstacle surfaces at nodes ``(x0 + i h, y0 + j h)``.

    ``values[j, i]`` (float64, read-only; row ``j`` counts up from ``y0``): positive in free space,
    negative inside obstacles and beyond the map edge. Points outside the nodes' extent have no
    value (:meth:`at` gives NaN).
    """

    values: np.ndarray
    x0_m: float
    y0_m: float
    step_m: float

    def at(self, xy) -> np.ndarray:
        """The interpolated field at world points ``(n, 2)`` (NaN outside the nodes)."""
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        out = np.empty(len(p))
        for k, (x, y) in enumerate(p):
            d, _, _ = _field_reference(self.values, self.x0_m, self.y0_m, self.step_m, float(x), float(y))
            out[k] = d
        return out


_FIELDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def distance_field(grid: GridMap, step_m: float = 0.025, margin_m: float = 0.5) -> DistanceField:
    """The signed distance field of ``grid`` (module docstring, step 0), cached per grid and step.

    Parameters
    ----------
    grid : GridMap
    step_m : float
        Largest node spacing; the spacing used is ``resolution / ceil(resolution / step_m)``.
    margin_m : float
        How far beyond the map edge the nodes reach.

    Returns
    -------
    DistanceField

    Examples
    --------
    >>> occ = np.zeros((5, 5), dtype=bool); occ[:, 3:] = True        # walls from x = 0.3 m
    >>> f = distance_field(GridMap(occ, 0.1), 0.05)
    >>> f.at([(0.25, 0.25), (0.3, 0.1), (0.33, 0.25)]).round(9).tolist()
    [0.05, 0.0, -0.03]
    """
    if not isinstance(grid, GridMap):
        raise InvalidParameterError(f"grid must be a GridMap, got {shorten(grid)}")
    step = check_field("distance_field", "step_m", step_m, 0.0, 1.0, lo_open=True)
    margin = check_field("distance_field", "margin_m", margin_m, 0.0, 10.0)
    per_grid = _FIELDS.setdefault(grid, {})
    key = (step, margin)
    if key not in per_grid:
        per_grid[key] = _build_field(grid, step, margin)
    return per_grid[key]


def _build_field(grid: GridMap, step: float, margin: float) -> DistanceField:
    res = grid.resolution_m
    k = max(1, math.ceil(res / step - 1e-9))
    h = res / k
    m = max(1, math.ceil(margin / res - 1e-9))
    ox, oy = grid.origin_xy_m
    x0, y0 = ox - m * res, oy - m * res
    nx = (grid.cols + 2 * m) * k + 1
    ny = (grid.rows + 2 * m) * k + 1
    xs = x0 + np.arange(nx) * h
    outside = np.pad(~grid.occupied, m, constant_values=False)
    complement = GridMap(outside, res, (x0, y0))
    # the complement's own edge lies m cells out, where the field is never read near a surface
    values = np.empty((ny, nx))
    rows_per_chunk = max(1, (1 << 18) // nx)  # bounds the query arrays to about 4 MB
    for j0 in range(0, ny, rows_per_chunk):
        ys = y0 + np.arange(j0, min(ny, j0 + rows_per_chunk)) * h
        pts = np.stack(np.broadcast_arrays(xs[None, :], ys[:, None]), axis=-1).reshape(-1, 2)
        values[j0:j0 + len(ys)] = (static_clearance_many(grid, pts)
                                   - static_clearance_many(complement, pts)).reshape(len(ys), nx)
    values.setflags(write=False)
    return DistanceField(values, x0, y0, h)


@numba.njit(cache=True, inline="always")
def _field(values, x0, y0, h, x, y):  # pragma: no cover - compiled
    """Bilinear field value and gradient at (x, y); NaN outside the nodes."""
    u = (x - x0) / h
    v = (y - y0) / h
    ny, nx = values.shape
    if not (u >= 0.0 and v >= 0.0 and u < nx - 1 and v < ny - 1):
        return np.nan, 0.0, 0.0
    i = int(u)
    j = int(v)
    a = u - i
    b = v - j
    f00 = values[j, i]
    f10 = values[j, i + 1]
    f01 = values[j + 1, i]
    f11 = values[j + 1, i + 1]
    d = (1.0 - a) * (1.0 - b) * f00 + a * (1.0 - b) * f10 + (1.0 - a) * b * f01 + a * b * f11
    gx = ((1.0 - b) * (f10 - f00) + b * (f11 - f01)) / h
    gy = ((1.0 - a) * (f01 - f00) + a * (f11 - f10)) / h
    return d, gx, gy


def _field_reference(values, x0, y0, h, x, y):
    u, v = (x - x0) / h, (y - y0) / h
    ny, nx = values.shape
    if not (0.0 <= u < nx - 1 and 0.0 <= v < ny - 1):
        return math.nan, 0.0, 0.0
    i, j = int(u), int(v)
    a, b = u - i, v - j
    f00, f10, f01, f11 = values[j, i], values[j, i + 1], values[j + 1, i], values[j + 1, i + 1]
    d = (1.0 - a) * (1.0 - b) * f00 + a * (1.0 - b) * f10 + (1.0 - a) * b * f01 + a * b * f11
    gx = ((1.0 - b) * (f10 - f00) + b * (f11 - f01)) / h
    gy = ((1.0 - a) * (f01 - f00) + a * (f11 - f10)) / h
    return float(d), float(gx), float(gy)


# ------------------------------------------------------------------ matching
@numba.njit(cache=True)
def _solve3(a, b, out):  # pragma: no cover - compiled
    """``out = a^-1 b`` for a symmetric positive definite 3 x 3 ``a`` (Cholesky)."""
    l00 = math.sqrt(a[0, 0])
    l10 = a[1, 0] / l00
    l20 = a[2, 0] / l00
    l11 = math.sqrt(a[1, 1] - l10 * l10)
    l21 = (a[2, 1] - l20 * l10) / l11
    l22 = math.sqrt(a[2, 2] - l20 * l20 - l21 * l21)
    z0 = b[0] / l00
    z1 = (b[1] - l10 * z0) / l11
    z2 = (b[2] - l20 * z0 - l21 * z1) / l22
    out[2] = z2 / l22
    out[1] = (z1 - l21 * out[2]) / l11
    out[0] = (z0 - l10 * out[1] - l20 * out[2]) / l00


@numba.njit(cache=True)
def _match_kernel(values, x0, y0, h, px, py, prior, params, out_pose, out_info):  # pragma: no cover
    """The three steps of the module docstring. ``px, py``: returns in the sensor frame. ``params``:
    explained, search_xy, step_xy, search_th, step_th, search_points, search_sigma, inlier,
    point_sigma, iterations, prior_sigma_xy, prior_sigma_th. Writes the pose, and ``out_info`` =
    the 3 x 3 information (without the residual scale) then [weight sum, weighted square sum,
    weighted count]. Returns the number of returns kept by the gate."""
    explained = params[0]
    search_xy = params[1]
    step_xy = params[2]
    search_th = params[3]
    step_th = params[4]
    search_points = int(params[5])
    s2 = 2.0 * params[6] * params[6]
    inlier = params[7]
    psig2 = params[8] * params[8]
    iterations = int(params[9])
    pxy = 1.0 / (params[10] * params[10])
    pth = 1.0 / (params[11] * params[11])
    x, y, th = prior[0], prior[1], prior[2]
    n = px.shape[0]
    keep = np.empty(n, dtype=np.int64)
    c = math.cos(th)
    s = math.sin(th)
    m = 0
    for k in range(n):
        d, gx, gy = _field(values, x0, y0, h, x + c * px[k] - s * py[k], y + s * px[k] + c * py[k])
        if abs(d) <= explained:  # NaN (outside the field) fails too
            keep[m] = k
            m += 1
    # step 2: correlative search over a subsample of the kept returns
    stride = max(1, (m + search_points - 1) // search_points)
    n_xy = int(search_xy / step_xy + 1e-9)
    n_th = int(search_th / step_th + 1e-9)
    bx, by, bth = x, y, th
    if m > 0 and (n_xy > 0 or n_th > 0):
        best = -1.0
        for a in range(2 * n_th + 1):
            dth = (a - n_th) * step_th
            tc = math.cos(th + dth)
            ts = math.sin(th + dth)
            for ix in range(2 * n_xy + 1):
                cx = x + (ix - n_xy) * step_xy
                for iy in range(2 * n_xy + 1):
                    cy = y + (iy - n_xy) * step_xy
                    score = 0.0
                    for q in range(0, m, stride):
                        k = keep[q]
                        d, gx, gy = _field(values, x0, y0, h, cx + tc * px[k] - ts * py[k],
                                           cy + ts * px[k] + tc * py[k])
                        if d == d:
                            score += math.exp(-d * d / s2)
                    centre = a == n_th and ix == n_xy and iy == n_xy
                    if score > best or (centre and score >= best):
                        best = score
                        bx, by, bth = cx, cy, th + dth
    # step 3: Gauss-Newton with Tukey weights and the prior
    x, y, th = bx, by, bth
    hmat = np.zeros((3, 3))
    grad = np.zeros(3)
    delta = np.zeros(3)
    a_mat = np.empty((3, 3))
    rhs = np.empty(3)
    wsum = 0.0
    wsq = 0.0
    wcount = 0.0
    it = 0
    done = False
    while True:
        c = math.cos(th)
        s = math.sin(th)
        hmat[:, :] = 0.0
        grad[:] = 0.0
        wsum = 0.0
        wsq = 0.0
        wcount = 0.0
        for q in range(m):
            k = keep[q]
            rx = c * px[k] - s * py[k]
            ry = s * px[k] + c * py[k]
            d, gx, gy = _field(values, x0, y0, h, x + rx, y + ry)
            if not abs(d) < inlier:
                continue
            u = d / inlier
            w = (1.0 - u * u) * (1.0 - u * u)
            j2 = -gx * ry + gy * rx
            hmat[0, 0] += w * gx * gx
            hmat[0, 1] += w * gx * gy
            hmat[0, 2] += w * gx * j2
            hmat[1, 1] += w * gy * gy
            hmat[1, 2] += w * gy * j2
            hmat[2, 2] += w * j2 * j2
            grad[0] += w * gx * d
            grad[1] += w * gy * d
            grad[2] += w * j2 * d
            wsum += w
            wsq += w * d * d
            wcount += 1.0
        hmat[1, 0] = hmat[0, 1]
        hmat[2, 0] = hmat[0, 2]
        hmat[2, 1] = hmat[1, 2]
        if done or it == iterations:
            break
        for i in range(3):
            for j in range(3):
                a_mat[i, j] = hmat[i, j] / psig2
        a_mat[0, 0] += pxy
        a_mat[1, 1] += pxy
        a_mat[2, 2] += pth
        rhs[0] = -(grad[0] / psig2 + pxy * (x - prior[0]))
        rhs[1] = -(grad[1] / psig2 + pxy * (y - prior[1]))
        rhs[2] = -(grad[2] / psig2 + pth * ((th - prior[2] + math.pi) % (2.0 * math.pi) - math.pi))
        _solve3(a_mat, rhs, delta)
        x += delta[0]
        y += delta[1]
        th += delta[2]
        done = abs(delta[0]) < 1e-6 and abs(delta[1]) < 1e-6 and abs(delta[2]) < 1e-6
        it += 1
    out_pose[0] = x
    out_pose[1] = y
    out_pose[2] = th
    for i in range(3):
        for j in range(3):
            out_info[3 * i + j] = hmat[i, j]
    out_info[9] = wsum
    out_info[10] = wsq
    out_info[11] = wcount
    return m


def _params(cfg: LocalizerConfig) -> np.ndarray:
    return np.array([cfg.explained_m, cfg.search_xy_m, cfg.search_step_xy_m, cfg.search_theta_rad,
                     cfg.search_step_theta_rad, cfg.search_points, cfg.search_sigma_m, cfg.inlier_m,
                     cfg.point_sigma_m, cfg.iterations, cfg.prior_sigma_xy_m, cfg.prior_sigma_theta_rad])


def _match_python(values, x0, y0, h, px, py, prior, params, out_pose, out_info) -> int:
    """Plain-Python twin of :func:`_match_kernel` (same arguments and outputs)."""
    explained, search_xy, step_xy, search_th, step_th = (float(v) for v in params[:5])
    search_points = int(params[5])
    s2 = 2.0 * float(params[6]) ** 2
    inlier = float(params[7])
    psig2 = float(params[8]) ** 2
    iterations = int(params[9])
    pxy, pth = 1.0 / float(params[10]) ** 2, 1.0 / float(params[11]) ** 2
    x, y, th = (float(v) for v in prior)
    pts = [(float(a), float(b)) for a, b in zip(px, py, strict=True)]

    def field_at(qx: float, qy: float) -> tuple[float, float, float]:
        return _field_reference(values, x0, y0, h, qx, qy)

    c, s = math.cos(th), math.sin(th)
    keep = [k for k, (a, b) in enumerate(pts)
            if abs(field_at(x + c * a - s * b, y + s * a + c * b)[0]) <= explained]
    m = len(keep)
    stride = max(1, (m + search_points - 1) // search_points)
    n_xy, n_th = int(search_xy / step_xy + 1e-9), int(search_th / step_th + 1e-9)
    bx, by, bth = x, y, th
    if m > 0 and (n_xy > 0 or n_th > 0):
        best = -1.0
        for a_i in range(2 * n_th + 1):
            dth = (a_i - n_th) * step_th
            tc, ts = math.cos(th + dth), math.sin(th + dth)
            for ix in range(2 * n_xy + 1):
                cx = x + (ix - n_xy) * step_xy
                for iy in range(2 * n_xy + 1):
                    cy = y + (iy - n_xy) * step_xy
                    score = 0.0
                    for k in keep[::stride]:
                        a, b = pts[k]
                        d = field_at(cx + tc * a - ts * b, cy + ts * a + tc * b)[0]
                        if not math.isnan(d):
                            score += math.exp(-d * d / s2)
                    centre = a_i == n_th and ix == n_xy and iy == n_xy
                    if score > best or (centre and score >= best):
                        best, bx, by, bth = score, cx, cy, th + dth
    x, y, th = bx, by, bth
    it, done = 0, False
    while True:
        c, s = math.cos(th), math.sin(th)
        hm = [[0.0] * 3 for _ in range(3)]
        g = [0.0, 0.0, 0.0]
        wsum = wsq = wcount = 0.0
        for k in keep:
            a, b = pts[k]
            rx, ry = c * a - s * b, s * a + c * b
            d, gx, gy = field_at(x + rx, y + ry)
            if not abs(d) < inlier:
                continue
            w = (1.0 - (d / inlier) ** 2) ** 2
            jac = (gx, gy, -gx * ry + gy * rx)
            for i in range(3):
                for j in range(i, 3):
                    hm[i][j] += w * jac[i] * jac[j]
                g[i] += w * jac[i] * d
            wsum, wsq, wcount = wsum + w, wsq + w * d * d, wcount + 1.0
        for i in range(3):
            for j in range(i):
                hm[i][j] = hm[j][i]
        if done or it == iterations:
            break
        a_mat = np.array(hm) / psig2 + np.diag([pxy, pxy, pth])
        dth0 = (th - prior[2] + math.pi) % (2.0 * math.pi) - math.pi
        rhs = -(np.array(g) / psig2 + np.array([pxy * (x - prior[0]), pxy * (y - prior[1]), pth * dth0]))
        delta = np.linalg.solve(a_mat, rhs)
        x, y, th = x + float(delta[0]), y + float(delta[1]), th + float(delta[2])
        done = bool(np.all(np.abs(delta) < 1e-6))
        it += 1
    out_pose[:] = (x, y, th)
    out_info[:9] = np.array(hm).reshape(-1)
    out_info[9:] = (wsum, wsq, wcount)
    return m


def _match(grid: GridMap, scan: Scan, prior_pose, config: LocalizerConfig | None,
           compiled: bool) -> PoseEstimate:
    cfg = LocalizerConfig() if config is None else config
    if not isinstance(cfg, LocalizerConfig):
        raise InvalidParameterError(f"config must be a LocalizerConfig, got {shorten(config)}")
    if not isinstance(scan, Scan):
        raise InvalidParameterError(f"scan must be a Scan, got {shorten(scan)}")
    prior = np.array(as_pose(prior_pose, "prior_pose"))
    field = distance_field(grid, cfg.field_step_m)
    ok = scan.valid
    r = scan.ranges_m[ok]
    a = scan.angles_rad[ok]
    px, py = r * np.cos(a), r * np.sin(a)
    pose = np.empty(3)
    info = np.empty(12)
    fn = _match_kernel if compiled else _match_python
    fn(field.values, field.x0_m, field.y0_m, field.step_m, px, py, prior, _params(cfg), pose, info)
    sxy, sth = cfg.prior_sigma_xy_m, cfg.prior_sigma_theta_rad
    prior_cov = np.diag([sxy * sxy, sxy * sxy, sth * sth])
    n_used = int(info[11])
    if n_used < cfg.min_points:
        return PoseEstimate(float(prior[0]), float(prior[1]), _wrap(float(prior[2])), prior_cov, 0, False)
    s2 = max(info[10] / info[9], cfg.sigma_floor_m ** 2)
    cov = np.linalg.inv(info[:9].reshape(3, 3) / s2 + np.linalg.inv(prior_cov))
    return PoseEstimate(float(pose[0]), float(pose[1]), _wrap(float(pose[2])), cov, n_used, True)


def _wrap(a: float) -> float:
    return a if -math.pi <= a < math.pi else (a + math.pi) % (2.0 * math.pi) - math.pi


def match_scan(grid: GridMap, scan: Scan, prior_pose, config: LocalizerConfig | None = None) -> PoseEstimate:
    """The pose that lays ``scan`` on ``grid``'s surfaces best, near ``prior_pose`` (module docstring).

    Parameters
    ----------
    grid : GridMap
        The static map (its distance field is built on first use and cached).
    scan : Scan
        The readings.
    prior_pose : (x_m, y_m, theta_rad)
        Where the robot believes it is (the odometry's estimate).
    config : LocalizerConfig, optional

    Returns
    -------
    PoseEstimate
        The corrected pose and its covariance; the prior (``matched`` False) when fewer than
        ``min_points`` returns fit the map.

    Raises
    ------
    homenav.errors.InvalidParameterError
        A non-finite prior, or arguments of the wrong kind.

    Examples
    --------
    >>> from homenav.perception.lidar import Lidar
    >>> occ = np.zeros((30, 40), dtype=bool); occ[[0, -1], :] = occ[:, [0, -1]] = True
    >>> occ[10:14, 25] = True                                        # a pillar in the room
    >>> room = GridMap(occ, 0.1)
    >>> scan = Lidar("ideal", rng=0).scan(room, (1.5, 1.2, 0.3))
    >>> est = match_scan(room, scan, (1.53, 1.18, 0.32))            # 3 cm, 2 cm and 1 degree off
    >>> [round(v, 4) for v in est.pose], est.matched, est.std_x_m < 0.01
    ([1.5, 1.2, 0.3], True, True)
    """
    return _match(grid, scan, prior_pose, config, compiled=True)


def match_reference(grid: GridMap, scan: Scan, prior_pose,
                    config: LocalizerConfig | None = None) -> PoseEstimate:
    """Plain-Python reference of :func:`match_scan` (same arguments, same result to rounding)."""
    return _match(grid, scan, prior_pose, config, compiled=False)


class Localizer:
    """Scan-to-map correction of a drifting odometry, as AMCL's ``map -> odom`` transform.

    Parameters
    ----------
    grid : GridMap
        The static map.
    config : LocalizerConfig, optional

    The correction starts as the identity (the odometry started at the robot's known pose);
    :meth:`reset` sets it from a known map pose.

    Examples
    --------
    >>> from homenav.perception.lidar import Lidar
    >>> occ = np.zeros((30, 40), dtype=bool); occ[[0, -1], :] = occ[:, [0, -1]] = True
    >>> occ[10:14, 25] = True                                        # a pillar in the room
    >>> room = GridMap(occ, 0.1)
    >>> loc = Localizer(room)
    >>> scan = Lidar("ideal", rng=0).scan(room, (1.5, 1.2, 0.3))
    >>> est = loc.update((1.52, 1.2, 0.3), scan)                      # the odometry 2 cm off
    >>> [round(v, 4) for v in est.pose]
    [1.5, 1.2, 0.3]
    >>> [round(v, 4) for v in loc.pose((1.62, 1.2, 0.3))]    # odometry 10 cm on: the estimate too
    [1.6, 1.2, 0.3]
    """

    def __init__(self, grid: GridMap, config: LocalizerConfig | None = None):
        if not isinstance(grid, GridMap):
            raise InvalidParameterError(f"grid must be a GridMap, got {shorten(grid)}")
        self.grid = grid
        self.config = LocalizerConfig() if config is None else config
        self._t = (0.0, 0.0, 0.0)
        self.last: PoseEstimate | None = None

    @property
    def correction(self) -> tuple[float, float, float]:
        """The map pose of the odometry frame's origin, ``(x_m, y_m, theta_rad)``."""
        return self._t

    def reset(self, map_pose, odom_pose) -> None:
        """Set the correction so that ``odom_pose`` is at ``map_pose`` in the map."""
        mx, my, mt = as_pose(map_pose, "map_pose")
        ox, oy, ot = as_pose(odom_pose, "odom_pose")
        tt = mt - ot
        c, s = math.cos(tt), math.sin(tt)
        self._t = (mx - (c * ox - s * oy), my - (s * ox + c * oy), _wrap(tt))

    @staticmethod
    def _consistent(est: PoseEstimate, prior, scan: Scan, cfg: LocalizerConfig, std_xy_m: float,
                    std_theta_rad: float) -> bool:
        """A match within :data:`GATE_SIGMAS` of the prior (a jump beyond it is a scan laid on the
        wrong wall), which, from a widened search, explains :data:`RELOCALISE_SHARE` of the returns."""
        moved = math.hypot(est.x_m - prior[0], est.y_m - prior[1])
        turned = abs(_wrap(est.theta_rad - prior[2]))
        if moved > max(GATE_SIGMAS * std_xy_m, GATE_FLOOR_XY_M):
            return False
        if turned > max(GATE_SIGMAS * std_theta_rad, GATE_FLOOR_THETA_RAD):
            return False
        return not (cfg.search_xy_m > LocalizerConfig().search_xy_m
                    and est.n_points < RELOCALISE_SHARE * int(scan.valid.sum()))

    def pose(self, odom_pose) -> tuple[float, float, float]:
        """The map pose of an odometry pose under the current correction."""
        ox, oy, ot = as_pose(odom_pose, "odom_pose")
        tx, ty, tt = self._t
        c, s = math.cos(tt), math.sin(tt)
        return tx + c * ox - s * oy, ty + s * ox + c * oy, _wrap(tt + ot)

    def update(self, odom_pose, scan: Scan, uncertainty: tuple[float, float] | None = None) -> PoseEstimate:
        """Correct the odometry's pose with ``scan`` and keep the correction (when matched).

        ``uncertainty``: ``(std_xy_m, std_theta_rad)`` of the pose before the scan (it grows while
        no scan matches: open space beyond the sensor's range, a crowd). The search window, the
        gate of the returns that count and the prior then widen to three standard deviations
        (:func:`widened`), so that a scan seen again after a stretch of dead reckoning re-localises
        the robot; such a match must explain at least half the returns.
        """
        cfg = self.config if uncertainty is None else widened(self.config, *uncertainty)
        prior = self.pose(odom_pose)
        est = match_scan(self.grid, scan, prior, cfg)
        if est.matched and uncertainty is not None and not self._consistent(est, prior, scan, cfg,
                                                                            *uncertainty):
            est = PoseEstimate(*prior, est.cov, est.n_points, False)
        if est.matched:
            self.reset(est.pose, odom_pose)
        self.last = est
        return est


#: a match may move the prior by at most this many of its standard deviations ...
GATE_SIGMAS = 3.0
#: ... and never less than this far (m, rad): the search's own reach
GATE_FLOOR_XY_M = 0.05
GATE_FLOOR_THETA_RAD = math.radians(2.0)
#: a widened search (:func:`widened`) reaches at most this far (m, rad)
MAX_SEARCH_XY_M = 1.5
MAX_SEARCH_THETA_RAD = 0.35
#: candidates per side of a widened search
_WIDE_STEPS = 6
#: a match from a widened search must use this share of the scan's returns
RELOCALISE_SHARE = 0.5


def widened(cfg: LocalizerConfig, std_xy_m: float, std_theta_rad: float) -> LocalizerConfig:
    """``cfg`` for a prior of standard deviations ``std_xy_m`` and ``std_theta_rad``: the
    correlative search over three of them (at most :data:`MAX_SEARCH_XY_M`,
    :data:`MAX_SEARCH_THETA_RAD`; :data:`_WIDE_STEPS` candidates a side), the gate of explained
    returns as wide, the prior as loose; ``cfg`` itself when it already covers them.

    >>> w = widened(LocalizerConfig(), 0.1, 0.05)
    >>> round(w.search_xy_m, 3), round(w.search_step_xy_m, 3), round(w.explained_m, 3)
    (0.3, 0.05, 0.3)
    >>> widened(LocalizerConfig(), 0.001, 0.001) is not None
    True
    """
    import dataclasses

    xy = min(max(3.0 * std_xy_m, cfg.search_xy_m), MAX_SEARCH_XY_M)
    th = min(max(3.0 * std_theta_rad, cfg.search_theta_rad), MAX_SEARCH_THETA_RAD)
    if xy <= cfg.search_xy_m and th <= cfg.search_theta_rad:
        return cfg
    return dataclasses.replace(
        cfg, search_xy_m=xy, search_step_xy_m=min(max(cfg.search_step_xy_m, xy / _WIDE_STEPS), 0.1),
        search_theta_rad=th,
        search_step_theta_rad=min(max(cfg.search_step_theta_rad, th / _WIDE_STEPS), 0.1),
        explained_m=min(max(cfg.explained_m, xy), 1.0),
        prior_sigma_xy_m=max(cfg.prior_sigma_xy_m, std_xy_m),
        prior_sigma_theta_rad=max(cfg.prior_sigma_theta_rad, std_theta_rad))
