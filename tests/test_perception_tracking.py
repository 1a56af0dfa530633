"""The mover tracker (homenav.perception.tracking) against scripted ground truth, its kernels
against their references, and the CLEAR-MOT metrics on hand-made cases.

Scans come from :func:`homenav.maps.raycast.range_scan` (exact ray casts) with seeded Gaussian
range noise and 10 % of the beams dropped; the points handed to the tracker are those of the
remaining beams that hit something, in beam order.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_discrete_lyapunov

from homenav.errors import InvalidParameterError
from homenav.local.types import ObstacleSnapshot
from homenav.maps import GridMap, load_builtin
from homenav.maps.distance import static_clearance_many
from homenav.maps.raycast import beam_angles, range_scan
from homenav.perception import tracking_kernels as K
from homenav.perception.tracking import (
    CONFIG_RANGES,
    Tracker,
    TrackerConfig,
    TruthStep,
    detect,
    tracking_quality,
)

ANGLES = beam_angles(360)
DT = 0.1
MAX_RANGE = 8.0


def _room(walls=()) -> GridMap:
    """An 8 m x 6 m room (0.1 m cells) with a wall ring and extra wall boxes (x0, y0, x1, y1) m."""
    occ = np.zeros((60, 80), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    for x0, y0, x1, y1 in walls:
        r0, r1 = 60 - int(round(y1 / 0.1)), 60 - int(round(y0 / 0.1))
        occ[r0:r1, int(round(x0 / 0.1)):int(round(x1 / 0.1))] = True
    return GridMap(occ, 0.1)


ROOM = _room()


def _scan(grid, pose, movers, radii, rng, sd, dropout=0.1):
    """The returns of one noisy scan (points in beam order) and each mover's count of beams on it."""
    movers = np.asarray(movers, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    ranges = range_scan(grid, pose, ANGLES, MAX_RANGE, movers, radii)
    seen = np.zeros(len(movers), dtype=int)
    for j in range(len(movers)):
        alone = range_scan(grid, pose, ANGLES, MAX_RANGE, movers[j:j + 1], radii[j:j + 1])
        static = range_scan(grid, pose, ANGLES, MAX_RANGE)
        seen[j] = int(np.sum((alone < static) & (np.abs(alone - ranges) < 1e-9)))
    noisy = ranges + rng.normal(0.0, sd, len(ranges))
    keep = (ranges < MAX_RANGE) & (rng.random(len(ranges)) >= dropout)
    a = ANGLES[keep] + pose[2]
    pts = np.stack([pose[0] + noisy[keep] * np.cos(a), pose[1] + noisy[keep] * np.sin(a)], axis=1)
    return pts, seen


def _episode(paths, radii, seed, sd, steps, grid=ROOM, map_grid=None, pose=(1.0, 3.0, 0.0),
             config=None, explain=None):
    """Run a tracker over ``steps`` scans; ``paths(t) -> (positions (m, 2), velocities (m, 2))``.
    Returns (truth steps, tracks per step)."""
    rng = np.random.default_rng(seed)
    tracker = Tracker(config)
    truth, out = [], []
    for k in range(steps):
        t = k * DT
        pos, vel = paths(t)
        pts, seen = _scan(grid, pose, pos, radii, rng, sd)
        explained = None if explain is None else explain(t, pts)
        out.append(tracker.update(pts, pose[:2], t, grid if map_grid is None else map_grid, explained))
        truth.append(TruthStep(t, pos, vel, np.arange(len(pos)), seen >= 3))
    return truth, out


def _crossing(seed: int, n: int):
    """``n`` discs crossing the robot's view (its heading +x) at 0.5-1.3 m/s, 1.5-4 m ahead, at
    -30..30 degrees to the perpendicular, each in a lane of its own; radii 0.15-0.3 m."""
    rng = np.random.default_rng(10_000 + seed)
    depth = np.sort(rng.uniform(1.5, 4.0, n))
    if n == 2 and depth[1] - depth[0] < 1.0:
        depth[1] = depth[0] + 1.0
    speed = rng.uniform(0.5, 1.3, n)
    tilt = rng.uniform(-math.pi / 6, math.pi / 6, n)
    sign = rng.choice([-1.0, 1.0], n)
    radii = rng.uniform(0.15, 0.3, n)
    vel = np.stack([speed * np.sin(tilt), sign * speed * np.cos(tilt)], axis=1)
    # each crosses the heading line at a time of its own, so that they do not always meet
    t_cross = rng.uniform(1.5, 2.5, n)
    at = np.stack([1.0 + depth, np.full(n, 3.0)], axis=1)

    def paths(t):
        return at + vel * (t - t_cross)[:, None], vel

    return paths, radii


def _chi2_ppf_2(p: float) -> float:
    return -2.0 * math.log1p(-p)


# ------------------------------------------------------------------ configuration
def test_default_config_is_valid_and_every_range_is_checked():
    cfg = TrackerConfig()
    assert cfg.gate == pytest.approx(_chi2_ppf_2(cfg.gate_probability))
    for name, (lo, hi) in CONFIG_RANGES.items():
        for bad in (lo - 1e-3 * max(abs(lo), 1.0), hi + 1e-3 * max(abs(hi), 1.0), math.nan):
            with pytest.raises(InvalidParameterError, match=name):
                TrackerConfig(**{name: bad})
    with pytest.raises(InvalidParameterError, match="min_points"):
        TrackerConfig(min_points=True)
    with pytest.raises(InvalidParameterError, match="confirm_hits"):
        TrackerConfig(confirm_hits=2.0)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="max_radius_m"):
        TrackerConfig(min_radius_m=0.5, max_radius_m=0.3, default_radius_m=0.4)
    with pytest.raises(InvalidParameterError, match="default_radius_m"):
        TrackerConfig(default_radius_m=0.5)
    with pytest.raises(InvalidParameterError, match="confirm_window"):
        TrackerConfig(confirm_hits=4, confirm_window=3)
    with pytest.raises(InvalidParameterError, match="maneuver_psd"):
        TrackerConfig(accel_psd_m2ps3=2.0, maneuver_psd_m2ps3=1.0)
    with pytest.raises(InvalidParameterError, match="breakpoint_incidence_rad"):
        TrackerConfig(angular_resolution_rad=0.1, breakpoint_incidence_rad=0.12)
    with pytest.raises(InvalidParameterError, match="TrackerConfig"):
        Tracker({"max_coast_s": 1.0})  # type: ignore[arg-type]


# ------------------------------------------------------------------ kernels vs references
def _random_scene(seed: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 4))
    movers = np.stack([rng.uniform(1.5, 7.0, n), rng.uniform(0.8, 5.2, n)], axis=1)
    radii = rng.uniform(0.1, 0.45, n)
    walls = [(x, y, x + 0.4, y + 0.3) for x, y in zip(rng.uniform(1.5, 7, 2), rng.uniform(0.5, 5, 2),
                                                     strict=True)]
    grid = _room(walls)
    pose = (float(rng.uniform(0.5, 1.2)), float(rng.uniform(1.0, 5.0)), float(rng.uniform(-3, 3)))
    pts, _ = _scan(grid, pose, movers, radii, rng, float(rng.uniform(0.0, 0.03)), float(rng.uniform(0, 0.3)))
    return ROOM, pose, pts, rng


@pytest.mark.parametrize("seed", range(40))
def test_detect_kernel_matches_its_reference(seed):
    grid, pose, pts, rng = _random_scene(seed)
    cfg = TrackerConfig(min_points=int(rng.integers(1, 5)))
    cand = static_clearance_many(grid, pts) > cfg.static_tolerance_m
    cand &= rng.random(len(cand)) > 0.05  # some returns explained by something else
    out = np.empty((len(pts), K.N_FEATURES))
    labels = np.empty(len(pts), dtype=np.int64)
    args = (cfg.angular_resolution_rad, cfg.range_sd_m, cfg.breakpoint_incidence_rad, cfg.min_points,
            cfg.min_radius_m, cfg.max_radius_m, cfg.default_radius_m, cfg.radius_sd_m,
            cfg.min_measurement_sd_m)
    m = K.detect_kernel(pts, pose[0], pose[1], cand, *args, out, labels)
    rows, ref_labels = K.detect_reference(pts, pose[:2], cand, *args)
    assert m == len(rows)
    np.testing.assert_allclose(out[:m], rows, rtol=1e-7, atol=1e-10)
    assert labels.tolist() == ref_labels


def test_detect_kernel_joins_a_segment_across_the_scan_start():
    # a disc straight ahead: the beams at +-1 degree lie on both ends of the beam list
    pose = (1.0, 3.0, 0.0)
    pts, _ = _scan(ROOM, pose, [(3.0, 3.0)], [0.2], np.random.default_rng(0), 0.0, 0.0)
    det = detect(pts, pose[:2], ROOM)
    assert len(det) == 1
    on = det.labels >= 0
    assert on[0] and on[-1] and det.n_points[0] == on.sum()
    # the same scan started elsewhere gives the same disc
    rolled = detect(np.roll(pts, 100, axis=0), pose[:2], ROOM)
    np.testing.assert_allclose(rolled.centres_xy_m, det.centres_xy_m, atol=1e-12)


def _spd(rng, n):
    a = rng.normal(size=(n, 4, 4))
    return a @ np.transpose(a, (0, 2, 1)) * 0.01 + np.eye(4) * 1e-4


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 5), st.integers(1, 4), st.floats(0.01, 0.5),
       st.floats(0.01, 50))
def test_filter_kernels_match_their_references(seed, n, k, dt, q):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 4))
    P = _spd(rng, n)
    xr, Pr = K.predict_reference(x, P, dt, q)
    K.predict_kernel(x, P, dt, q)
    np.testing.assert_allclose(x, xr, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(P, Pr, rtol=1e-12, atol=1e-12)
    z = rng.normal(size=(k, 2))
    R = _spd(rng, k)[:, :2, :2]
    d2, logdet = np.empty((n, k)), np.empty((n, k))
    K.gate_kernel(x, P, z, R, d2, logdet)
    d2r, ldr = K.gate_reference(x, P, z, R)
    np.testing.assert_allclose(d2, d2r, rtol=1e-9)
    np.testing.assert_allclose(logdet, ldr, rtol=1e-9, atol=1e-12)
    rows = rng.permutation(n)[:min(n, k)]
    xr, Pr = K.update_reference(x, P, rows, z[:len(rows)], R[:len(rows)])
    K.update_kernel(x, P, rows.astype(np.int64), z[:len(rows)], R[:len(rows)])
    np.testing.assert_allclose(x, xr, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(P, Pr, rtol=1e-9, atol=1e-14)
    assert (np.linalg.eigvalsh(P) > 0).all()


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.1, 0.4), st.floats(0.3, 3.0), st.floats(0.0, 0.05))
def test_fixed_radius_fit_is_exact_on_an_arc_and_matches_its_reference(seed, r, arc, noise):
    rng = np.random.default_rng(seed)
    c = rng.uniform(-2, 2, 2)
    a0 = rng.uniform(-math.pi, math.pi)
    ang = a0 + np.linspace(0, arc, int(rng.integers(3, 40)))
    pts = c + r * np.stack([np.cos(ang), np.sin(ang)], axis=1) + rng.normal(0, noise, (len(ang), 2))
    start = c + rng.normal(0, 0.03, 2)
    labels = np.zeros(len(pts), dtype=np.int64)
    out = np.empty((1, 5))
    K.refit_kernel(pts, labels, np.zeros(1, dtype=np.int64), start[None], np.array([r]), np.array([1e-4]),
                   0.01, 0.001, out)
    ref_c, ref_cov = K.fit_circle_reference(pts, start, r, 1e-4, 0.01, 0.001)
    np.testing.assert_allclose(out[0, :2], ref_c, atol=1e-9)
    np.testing.assert_allclose(out[0, 2:], [ref_cov[0, 0], ref_cov[0, 1], ref_cov[1, 1]], rtol=1e-6,
                               atol=1e-12)
    if noise == 0.0 and arc >= 1.0:
        np.testing.assert_allclose(out[0, :2], c, atol=1e-7)


# ------------------------------------------------------------------ one scan
@pytest.mark.parametrize("depth", [0.8, 1.5, 2.5, 4.0])
@pytest.mark.parametrize("r", [0.15, 0.25])
def test_the_centre_is_corrected_from_the_near_side(depth, r):
    # noise-free: the fit is off only by the beam quantisation of the width, |dr| <= depth dtheta / 2,
    # which moves the centre along the ray by at most pi/2 |dr|; the mean of the returns lies
    # about pi r / 4 short of the centre
    pose = (1.0, 3.0, 0.0)
    for bearing in np.radians([0.0, 17.3, -23.0, 31.0]):
        c = np.array(pose[:2]) + depth * np.array([math.cos(bearing), math.sin(bearing)])
        pts, _ = _scan(ROOM, pose, [c], [r], np.random.default_rng(1), 0.0, 0.0)
        det = detect(pts, pose[:2], ROOM)
        assert len(det) == 1
        bound = math.pi / 2 * depth * math.radians(1.0) / 2 + 1e-3
        assert np.hypot(*(det.centres_xy_m[0] - c)) <= bound
        assert abs(det.radii_m[0] - r) <= depth * math.radians(1.0) / 2 + 1e-3
        assert det.radius_reliable[0]
        mean = pts[det.labels == 0].mean(axis=0)
        assert np.hypot(*(mean - c)) > 0.6 * r  # what the correction corrects
        assert static_clearance_many(ROOM, pts[det.labels == 0]).min() > 0.1


def test_a_partly_hidden_disc_is_centred_from_its_clear_edge():
    # a near disc hides the right part of a far one: the far one's visible arc is a sliver, its
    # radius is the default and its centre sits that radius's half-angle from the clear edge
    pose = (1.0, 3.0, 0.0)
    far, near = np.array([4.0, 3.0]), np.array([2.5, 2.75])
    pts, seen = _scan(ROOM, pose, [far, near], [0.2, 0.2], np.random.default_rng(2), 0.0, 0.0)
    det = detect(pts, pose[:2], ROOM)
    assert len(det) == 2 and seen.min() >= 3
    j = int(np.argmax(np.hypot(*(det.centres_xy_m - pose[:2]).T)))
    assert not det.radius_reliable[j] and det.radii_m[j] == pytest.approx(0.2)
    assert np.hypot(*(det.centres_xy_m[j] - far)) < 0.03
    # without the correction the middle of the sliver would be the centre's bearing
    mid = pts[det.labels == j].mean(axis=0)
    assert np.hypot(*(mid - far)) > 0.1


def test_returns_the_map_or_the_caller_explains_are_not_movers():
    pose = (1.0, 3.0, 0.0)
    pts, _ = _scan(ROOM, pose, [(3.0, 3.0)], [0.2], np.random.default_rng(3), 0.02)
    det = detect(pts, pose[:2], ROOM)
    assert len(det) == 1
    assert (static_clearance_many(ROOM, pts[det.mover_mask]) > 0.1).all()
    assert (static_clearance_many(ROOM, pts[~det.mover_mask]) <= 0.1).all()
    assert len(detect(pts, pose[:2], ROOM, explained=det.labels == 0)) == 0
    # a segment wider than any mover (an unmapped wall) is not a disc
    wall = _room([(3.0, 1.0, 3.2, 5.0)])
    pts, _ = _scan(wall, pose, [], [], np.random.default_rng(3), 0.02)
    assert len(detect(pts, pose[:2], ROOM)) == 0


def test_bad_input_raises_a_homenav_error():
    tr = Tracker()
    pts, _ = _scan(ROOM, (1.0, 3.0, 0.0), [(3.0, 3.0)], [0.2], np.random.default_rng(0), 0.01)
    bad = pts.copy()
    bad[5, 1] = np.nan
    with pytest.raises(InvalidParameterError, match="row 5"):
        tr.update(bad, (1.0, 3.0), 0.0, ROOM)
    for shape in [(10, 3), (20,), (2, 2, 2)]:
        with pytest.raises(InvalidParameterError, match="shape"):
            tr.update(np.zeros(shape), (1.0, 3.0), 0.0, ROOM)
    with pytest.raises(InvalidParameterError, match="numeric"):
        tr.update([["a", "b"]], (1.0, 3.0), 0.0, ROOM)
    with pytest.raises(InvalidParameterError, match="origin_xy_m"):
        tr.update(pts, (1.0, np.inf), 0.0, ROOM)
    with pytest.raises(InvalidParameterError, match="origin_xy_m"):
        tr.update(pts, (1.0, 3.0, 0.0), 0.0, ROOM)
    with pytest.raises(InvalidParameterError, match="explained"):
        tr.update(pts, (1.0, 3.0), 0.0, ROOM, explained=np.zeros(len(pts) - 1, dtype=bool))
    with pytest.raises(InvalidParameterError, match="explained"):
        tr.update(pts, (1.0, 3.0), 0.0, ROOM, explained=np.zeros(len(pts)))
    with pytest.raises(InvalidParameterError, match="GridMap"):
        tr.update(pts, (1.0, 3.0), 0.0, ROOM.occupied)
    with pytest.raises(InvalidParameterError, match="t_s"):
        tr.update(pts, (1.0, 3.0), math.nan, ROOM)
    tr.update(pts, (1.0, 3.0), 1.0, ROOM)
    for t in (1.0, 0.5):
        with pytest.raises(InvalidParameterError, match="must increase"):
            tr.update(pts, (1.0, 3.0), t, ROOM)
    assert len(tr.update(np.zeros((0, 2)), (1.0, 3.0), 1.1, ROOM)) == 1  # an empty scan is a scan


# ------------------------------------------------------------------ over time
def _steady_state_error_sd(R: np.ndarray, q: float) -> tuple[float, float]:
    """Per-axis standard deviation of the position and velocity errors of the steady-state CV
    Kalman filter (gain from its own model) on a constant-velocity target measured with white
    noise of variance R per axis: the filter's error obeys e' = (I - K H) F e + K v, so its
    covariance solves a discrete Lyapunov equation."""
    F = np.array([[1.0, DT], [0.0, 1.0]])
    Q = q * np.array([[DT ** 3 / 3, DT ** 2 / 2], [DT ** 2 / 2, DT]])
    H = np.array([[1.0, 0.0]])
    P = np.eye(2)
    for _ in range(2000):
        P = F @ P @ F.T + Q
        gain = P @ H.T / (H @ P @ H.T + R)
        P = (np.eye(2) - gain @ H) @ P
    A = (np.eye(2) - gain @ H) @ F
    E = solve_discrete_lyapunov(A, R * gain @ gain.T)
    return float(np.sqrt(E[0, 0])), float(np.sqrt(E[1, 1]))


@pytest.mark.parametrize("n_movers", [1, 2])
def test_crossing_discs_are_tracked_to_centimetres_and_a_tenth_of_a_metre_per_second(n_movers):
    """Seeded episodes of discs crossing 1.5-4 m ahead at 0.5-1.3 m/s, range noise 1-3 cm, 10 %
    dropouts: after the first second, the median errors are below 3 cm and 0.1 m/s.

    What to expect: the fixed-radius fit pins a disc's centre across the beam to a few mm (its
    near-edge returns), so the error is mostly along the beam, sigma_r / sqrt(n) for n returns on
    the disc: at most 1.5 cm here (3 cm noise, n >= 4 for r >= 0.15 m at 4 m). The steady-state
    filter then has per-axis error sd (s_p, s_v) (:func:`_steady_state_error_sd`), and a 1-D
    error's median is 0.674 s: about 0.8 cm and 0.065 m/s, below the bounds by a margin for what
    the white-noise model leaves out (the error of the radius, correlated over scans). Each bound is
    checked on the mean of the per-episode medians plus three standard errors, so a tracker whose
    expected median meets it fails by chance about once in a thousand runs."""
    cfg = TrackerConfig(range_sd_m=0.03)
    s_p, s_v = _steady_state_error_sd(0.015 ** 2, cfg.accel_psd_m2ps3)
    pos_bound, vel_bound = 0.03, 0.1
    assert 0.674 * s_p < pos_bound / 2 and 0.674 * s_v < 0.75 * vel_bound
    pos, vel, switches, misses = [], [], 0, 0
    for seed in range(16):
        paths, radii = _crossing(seed, n_movers)
        sd = 0.01 + 0.02 * (seed % 5) / 4
        truth, tracks = _episode(paths, radii, seed, sd, 40, config=cfg)
        q = tracking_quality(truth[10:], tracks[10:])
        pos.append(q.position_error_median_m)
        vel.append(q.velocity_error_median_mps)
        switches += q.id_switches
        misses += q.misses
    for values, bound in ((pos, pos_bound), (vel, vel_bound)):
        v = np.array(values)
        assert np.isfinite(v).all()
        assert v.mean() + 3 * v.std(ddof=1) / math.sqrt(len(v)) < bound, (v.mean(), bound)
    assert switches == 0
    assert misses <= 16 * n_movers  # a mover entering the view or leaving an occlusion takes 3 scans


def test_the_covariance_covers_the_error():
    """Consistency: with the range noise the config assumes, the true position should fall inside
    the 99 % ellipse of the track's position covariance at least about 99 % of the time (the
    filter's q exceeds a constant-velocity target's zero, so it is conservative, not exact). We
    require 95 %: an overconfident covariance (a tenth of this one, say) covers far less."""
    cfg = TrackerConfig(range_sd_m=0.02)
    inside = total = 0
    for seed in range(10):
        paths, radii = _crossing(seed, 1)
        truth, tracks = _episode(paths, radii, seed, 0.02, 40, config=cfg)
        for st_, tr in zip(truth[10:], tracks[10:], strict=True):
            if not tr.confirmed.any() or not st_.visible[0]:
                continue
            j = int(np.flatnonzero(tr.confirmed)[0])
            e = tr.positions_xy_m[j] - st_.positions_xy_m[0]
            d2 = float(e @ np.linalg.solve(tr.position_cov_m2[j], e))
            inside += d2 <= _chi2_ppf_2(0.99)
            total += 1
    assert total > 250
    assert inside / total >= 0.95


def test_a_disc_behind_a_wall_keeps_its_id():
    # A 0.3 m wall 1 m ahead hides a disc crossing 2.5 m ahead for about 0.65 m / v (1.3 s at
    # 0.5 m/s): less than max_coast_s = 2 s, so its track coasts through and takes it up again.
    grid = _room([(2.0, 3.4, 2.1, 3.7)])
    hidden_s = []
    for seed in range(20):
        speed = 0.5 + 0.8 * seed / 19

        def paths(t, speed=speed):
            return np.array([[3.5, 2.0 + speed * t]]), np.array([[0.0, speed]])

        steps = int((3.6 / speed) / DT)
        truth, tracks = _episode(paths, [0.2], seed, 0.02, steps, grid=grid)
        vis = np.array([s.visible[0] for s in truth])
        gone = np.flatnonzero(~vis)
        assert len(gone) and gone[-1] < steps - 6  # it was hidden, and seen again for half a second
        hidden_s.append((gone[-1] - gone[0] + 1) * DT)
        ids_before = tracks[gone[0] - 1].snapshot().ids.tolist()
        ids_after = tracks[-1].snapshot().ids.tolist()
        assert ids_before == ids_after == [0]
        q = tracking_quality(truth[5:], tracks[5:])
        assert q.id_switches == 0 and q.false_positives == 0
        # while hidden it coasts, and its covariance grows
        during = [tracks[k] for k in gone]
        assert all(t.unseen_s[0] > 0 for t in during[1:])
        traces = [np.trace(t.position_cov_m2[0]) for t in during[1:]]
        assert all(b > a for a, b in zip(traces, traces[1:], strict=False))
    assert max(hidden_s) < TrackerConfig().max_coast_s


@pytest.mark.parametrize("speed", [0.5, 0.9, 1.3])
def test_a_disc_turning_back_at_once_keeps_its_id(speed):
    """The simulator's movers reverse within one step (a 2 v change of velocity): the first gate,
    sized for q, misses the detection; the maneuver gate takes it, and the velocity is right
    again (within 0.3 m/s) three scans after the turn."""
    late = []
    for seed in range(10):
        def paths(t):
            y = 2.0 + speed * min(t, 1.5) - speed * max(t - 1.5, 0.0)
            return np.array([[3.5, y]]), np.array([[0.0, speed if t < 1.5 else -speed]])

        truth, tracks = _episode(paths, [0.2], seed, 0.02, 30)
        q = tracking_quality(truth[5:], tracks[5:])
        assert (q.id_switches, q.misses, q.false_positives) == (0, 0, 0)
        assert tracks[-1].ids.tolist() == [0]
        late.append(np.hypot(*(tracks[18].velocities_xy_mps[0] - truth[18].velocities_xy_mps[0])))
    assert np.median(late) < 0.3
    if speed >= 0.9:  # without the second gate the track coasts on the old way and a new one starts
        truth, tracks = _episode(paths, [0.2], 0, 0.02, 30, config=TrackerConfig(maneuver_psd_m2ps3=0.0))
        assert tracking_quality(truth[5:], tracks[5:]).false_positives > 0


def test_a_disc_split_by_a_pole_in_front_is_one_detection_and_one_track():
    # a mapped pole 2 m ahead cuts the returns of a disc 2.7 m ahead in two segments, the beam
    # list's start between them; only nearer returns lie between their facing ends, within a
    # diameter: one object, its width from the two clear outer edges
    grid = _room([(3.0, 3.0, 3.1, 3.1)])
    pose = (1.0, 3.0, 0.0)
    for heading in (0.0, 0.5):  # the scan starting inside the gap, and elsewhere
        p = (*pose[:2], heading)
        pts = _scan(grid, p, [(3.7, 3.05)], [0.3], np.random.default_rng(0), 0.0, 0.0)[0]
        det = detect(pts, pose[:2], grid)
        assert len(det) == 1 and det.radius_reliable[0]
        # within the width's beam quantisation (test_the_centre_is_corrected_from_the_near_side)
        assert np.hypot(*(det.centres_xy_m[0] - (3.7, 3.05))) < math.pi / 2 * 2.7 * math.radians(1) / 2 + 1e-3
        assert det.radii_m[0] == pytest.approx(0.3, abs=2.7 * math.radians(1) / 2 + 1e-3)
        on = static_clearance_many(grid, pts) > 0.1
        assert det.n_points[0] == on.sum()

    def paths(t):
        return np.array([[3.7, 3.05 + 0.03 * math.sin(t)]]), np.array([[0.0, 0.03 * math.cos(t)]])

    for seed in range(5):
        truth, tracks = _episode(paths, [0.3], seed, 0.01, 30, grid=grid)
        assert max(int(t.confirmed.sum()) for t in tracks) == 1
        assert tracking_quality(truth[5:], tracks[5:]).false_positives == 0


def test_a_burst_of_dropped_beams_across_a_disc_makes_no_second_track():
    # dark clothing can swallow a run of beams: a disc 1 m ahead loses its middle 11 beams for a
    # second, so it reads as two half-arcs (nothing between them: not bridged), two detections;
    # the one not assigned lies inside the tracked body and starts no track
    pose = (1.0, 3.0, 0.0)
    rng = np.random.default_rng(9)
    tr = Tracker()
    whole = []
    for k in range(30):
        pts, _ = _scan(ROOM, pose, [(2.0, 3.0)], [0.3], rng, 0.01, 0.0)
        if k >= 10:
            bearing = np.degrees(np.arctan2(pts[:, 1] - 3.0, pts[:, 0] - 1.0))
            pts = pts[np.abs(bearing) > 5.5]
        out = tr.update(pts, pose[:2], k * DT, ROOM)
        whole.append(len(out.detections))
    assert whole[5] == 1 and min(whole[10:]) == 2
    assert len(out) == 1 and out.ids.tolist() == [0]


def test_association_prefers_the_likelier_track_to_the_wider_one():
    # one detection, 2 sd from a well-tracked disc and 1.2 sd from a long-coasting track: the
    # squared Mahalanobis distance alone would give it to the coasting track; the likelihood
    # (d^2 + ln det S) gives it to the tracked one
    from homenav.perception.tracking import Detections, _gnn

    x = np.array([[3.0, 3.0, 0.0, 0.0], [3.0, 3.6, 0.0, 0.0]])
    P = np.stack([np.diag([0.015 ** 2, 0.015 ** 2, 0.01, 0.01]), np.diag([0.25, 0.25, 1.0, 1.0])])
    z = np.array([[3.0, 3.0 + 2 * 0.015 * math.sqrt(2)]])
    R = np.zeros((1, 2, 2))
    empty = np.zeros(0, dtype=bool)
    det = Detections(z, np.array([0.2]), np.array([True]), np.array([5]), R, np.array([0.0]), empty,
                     np.zeros(0, dtype=np.int64))
    d2 = [(z[0] - x[t, :2]) @ np.linalg.solve(P[t, :2, :2], z[0] - x[t, :2]) for t in range(2)]
    assert d2[1] < d2[0] < TrackerConfig().gate
    rows, cols = _gnn(x, P, det, TrackerConfig().gate)
    assert rows.tolist() == [0] and cols.tolist() == [0]


def test_a_track_unseen_longer_than_the_coast_time_is_deleted():
    # the disc stays where it is but its returns are explained by something else (a local grid):
    # not in plain view, so the track coasts, and goes when unseen for more than max_coast_s
    cfg = TrackerConfig(max_coast_s=0.5)
    rng = np.random.default_rng(4)
    tr = Tracker(cfg)
    for k in range(20):
        pts, _ = _scan(ROOM, (1.0, 3.0, 0.0), [(3.0, 3.0)], [0.2], rng, 0.01)
        explained = static_clearance_many(ROOM, pts) > 0.1 if k >= 10 else None
        out = tr.update(pts, (1.0, 3.0), k * DT, ROOM, explained=explained)
        if k == 9:
            assert out.confirmed.sum() == 1
        if k >= 10:
            unseen = (k - 9) * DT
            assert len(out) == (1 if unseen <= cfg.max_coast_s + 1e-9 else 0), k


@pytest.mark.parametrize("absent", [1, 3, 5])
def test_a_track_whose_disc_is_in_plain_view_and_gone_is_deleted_sooner(absent):
    # the disc vanishes where the robot sees through: the beams pass its predicted place, so the
    # track goes after max_absent_scans scans although max_coast_s is long
    cfg = TrackerConfig(max_coast_s=5.0, max_absent_scans=absent)
    rng = np.random.default_rng(4)
    tr = Tracker(cfg)
    for k in range(20):
        movers = [(3.0, 3.0)] if k < 10 else []
        pts, _ = _scan(ROOM, (1.0, 3.0, 0.0), movers, [0.2], rng, 0.01)
        out = tr.update(pts, (1.0, 3.0), k * DT, ROOM)
        if k >= 9:
            assert len(out) == (1 if k - 9 < absent else 0), k


def test_m_of_n_confirmation_and_consecutive_ids():
    cfg = TrackerConfig(confirm_hits=3, confirm_window=5)
    rng = np.random.default_rng(5)
    disc, _ = _scan(ROOM, (1.0, 3.0, 0.0), [(3.0, 3.0)], [0.2], rng, 0.0, 0.0)
    empty, _ = _scan(ROOM, (1.0, 3.0, 0.0), [], [], rng, 0.0, 0.0)

    def run(pattern):
        tr = Tracker(cfg)
        return [tr.update(disc if hit else empty, (1.0, 3.0), k * DT, ROOM) for k, hit in enumerate(pattern)]

    out = run([1, 1, 1])
    assert [o.confirmed.sum() for o in out] == [0, 0, 1] and out[-1].ids.tolist() == [0]
    out = run([1, 0, 1, 0, 1])  # 3 hits within the first 5 scans
    assert out[-1].confirmed.sum() == 1
    out = run([1, 0, 0, 1, 1])  # 2 misses: still 3 of 5 possible, and made
    assert len(out[2]) == 1 and out[-1].ids.tolist() == [0]
    out = run([1, 0, 0, 0, 1, 1, 1])  # 3 misses: cannot make 3 of 5, deleted at once; a new one starts
    assert len(out[3]) == 0 and out[4].ids.tolist() == [-1] and out[-1].ids.tolist() == [0]
    # ids count the confirmed tracks of one tracker: two movers, then a new one after both are gone
    tr = Tracker(replace(cfg, max_coast_s=0.2))
    two, _ = _scan(ROOM, (1.0, 3.0, 0.0), [(3.0, 2.0), (3.0, 4.0)], [0.2, 0.2], rng, 0.0, 0.0)
    seq = [two] * 3 + [empty] * 4 + [disc] * 3
    outs = [tr.update(s, (1.0, 3.0), k * DT, ROOM) for k, s in enumerate(seq)]
    assert sorted(outs[2].ids.tolist()) == [0, 1]
    assert outs[-1].ids.tolist() == [2]


def test_a_stationary_unmapped_box_is_a_standing_track_and_goes_when_explained():
    """A 0.4 m box the map does not have: it is tracked (a standing disc), with a velocity of
    about zero: after 3 s the speed is below 3 standard deviations of the track's own velocity
    covariance and below 0.1 m/s. Once a local grid explains its returns it coasts out after
    max_coast_s."""
    truth_grid = _room([(3.4, 2.8, 3.8, 3.2)])
    cfg = TrackerConfig()
    rng = np.random.default_rng(6)
    tr = Tracker(cfg)
    speeds = []
    for k in range(60):
        pts, _ = _scan(truth_grid, (1.0, 3.0, 0.0), [], [], rng, 0.02)
        out = tr.update(pts, (1.0, 3.0), k * DT, ROOM)
        if k >= 30:
            assert out.confirmed.sum() == 1
            v = out.velocities_xy_mps[0]
            assert np.hypot(*v) <= 3 * math.sqrt(np.linalg.eigvalsh(out.velocity_cov_m2ps2[0]).max())
            speeds.append(np.hypot(*v))
            assert np.hypot(*(out.positions_xy_m[0] - (3.6, 3.0))) < 0.3
    assert np.median(speeds) < 0.1
    explained_from = 60
    for k in range(60, 100):
        pts, _ = _scan(truth_grid, (1.0, 3.0, 0.0), [], [], rng, 0.02)
        explained = static_clearance_many(truth_grid, pts) < 0.1
        out = tr.update(pts, (1.0, 3.0), k * DT, ROOM, explained=explained)
        gone = (k - explained_from + 1) * DT > cfg.max_coast_s + 1e-9
        assert len(out) == (0 if gone else 1), k


@pytest.mark.parametrize("seed", range(4))
def test_walls_and_furniture_produce_no_tracks(seed):
    # the home map from free poses, 3 cm noise: every return is the map's, so no track is confirmed
    home = load_builtin("home").grid
    rng = np.random.default_rng(seed)
    free = np.argwhere(~home.inflated(0.3).occupied)
    tr = Tracker()
    detections = 0
    for k in range(60):
        if k % 15 == 0:
            x, y = home.cell_to_world(free[rng.integers(len(free))])
            theta = rng.uniform(-math.pi, math.pi)
        pose = (x, y, theta + 0.02 * k)
        pts, _ = _scan(home, pose, [], [], rng, 0.03)
        out = tr.update(pts, pose[:2], k * DT, home)
        detections += len(out.detections)
        assert not out.confirmed.any()
    assert detections <= 3


def test_two_discs_passing_each_other_keep_their_ids():
    """Two discs (r 0.2 m) in lanes 0.4-1.0 m apart in depth pass each other right in front of the
    robot, in opposite directions at 0.5-1.3 m/s: the near one hides the far one for a few scans.
    Both ids survive in most seeded runs: 100 of 100 seeds (docs/tracking.md); 90 % of 40 is
    required."""
    kept = 0
    runs = 40
    for seed in range(runs):
        rng = np.random.default_rng(20_000 + seed)
        near = rng.uniform(1.5, 2.5)
        far = near + rng.uniform(0.4, 1.0)
        v = rng.uniform(0.5, 1.3, 2)
        meet = 2.0

        def paths(t, near=near, far=far, v=v, meet=meet):
            pos = np.array([[1.0 + near, 3.0 + v[0] * (t - meet)], [1.0 + far, 3.0 - v[1] * (t - meet)]])
            return pos, np.array([[0.0, v[0]], [0.0, -v[1]]])

        truth, tracks = _episode(paths, [0.2, 0.2], seed, 0.02, 40)
        q = tracking_quality(truth[5:], tracks[5:])
        kept += q.id_switches == 0 and len(tracks[-1].snapshot()) == 2
    assert kept / runs >= 0.9, kept


def test_same_seed_same_output():
    paths, radii = _crossing(3, 2)
    a = _episode(paths, radii, 7, 0.02, 30)[1]
    b = _episode(paths, radii, 7, 0.02, 30)[1]
    for x, y in zip(a, b, strict=True):
        assert x.ids.tolist() == y.ids.tolist()
        np.testing.assert_array_equal(x.positions_xy_m, y.positions_xy_m)
        np.testing.assert_array_equal(x.state_cov, y.state_cov)
    c = _episode(paths, radii, 8, 0.02, 30)[1]
    assert not np.array_equal(a[-1].positions_xy_m, c[-1].positions_xy_m)


def test_tracks_are_read_only_and_the_snapshot_holds_the_confirmed_ones():
    paths, radii = _crossing(1, 1)
    tracks = _episode(paths, radii, 1, 0.02, 20)[1]
    out = tracks[-1]
    snap = out.snapshot()
    assert isinstance(snap, ObstacleSnapshot)
    c = out.confirmed
    assert snap.ids.tolist() == out.ids[c].tolist() and (snap.ids >= 0).all()
    np.testing.assert_array_equal(snap.radii_m, out.radii_m[c])
    assert out.state_cov.shape == (len(out), 4, 4)
    np.testing.assert_array_equal(out.position_cov_m2, out.state_cov[:, :2, :2])
    np.testing.assert_array_equal(out.velocity_cov_m2ps2, out.state_cov[:, 2:, 2:])
    for cov in out.state_cov:
        np.testing.assert_allclose(cov, cov.T, atol=1e-15)
        assert (np.linalg.eigvalsh(cov) > 0).all()
    with pytest.raises(ValueError):
        out.positions_xy_m[0, 0] = 1.0
    with pytest.raises(ValueError):
        out.detections.centres_xy_m[0, 0] = 1.0
    # tentative tracks are in Tracks (id -1) but not in the snapshot
    early = tracks[1]
    assert len(early) == 1 and early.ids.tolist() == [-1] and len(early.snapshot()) == 0


# ------------------------------------------------------------------ metrics
def _truth(xs, visible=None, t0=0.0):
    """One mover (id 0) per step at (x, 0) moving 1 m/s along x."""
    return [TruthStep(t0 + DT * k, [(x, 0.0)], [(1.0, 0.0)], [0], None if visible is None else [visible[k]])
            for k, x in enumerate(xs)]


def _est(rows):
    """Per step a list of (id, x, y, vx) tracks."""
    out = []
    for r in rows:
        a = np.array(r, dtype=float).reshape(-1, 4)
        out.append(ObstacleSnapshot(a[:, 1:3], np.stack([a[:, 3], np.zeros(len(a))], axis=1),
                                    np.full(len(a), 0.2), a[:, 0].astype(np.int64)))
    return out


def test_metrics_perfect_tracking():
    truth = _truth([0.1 * k for k in range(10)])
    q = tracking_quality(truth, _est([[(5, 0.1 * k, 0.0, 1.0)] for k in range(10)]))
    assert q.duration_s == pytest.approx(1.0)
    assert (q.misses, q.false_positives, q.id_switches, q.matches, q.visible) == (0, 0, 0, 10, 10)
    assert q.position_error_median_m == pytest.approx(0.0, abs=1e-12) and q.mota == 1.0
    assert q.missed_per_min == q.false_per_min == 0.0


def test_metrics_errors_misses_and_false_tracks():
    xs = [0.0] * 10
    rows: list[list] = [[(1, 0.1 * (k + 1), 0.0, 1.0 + 0.1 * (k + 1))] for k in range(4)]  # errors .1-.4
    rows += [[], [], [(1, 0.0, 0.0, 1.0)], [(1, 0.0, 0.0, 1.0), (2, 3.0, 0.0, 0.0)],
             [(1, 0.0, 0.0, 1.0)], [(2, 3.0, 0.0, 0.0), (1, 0.6, 0.0, 1.0)]]
    q = tracking_quality(_truth(xs), _est(rows))
    # errors over the 7 matches: .1 .2 .3 .4 0 0 0
    assert q.matches == 7
    assert q.position_error_median_m == pytest.approx(0.1)
    assert q.position_error_p95_m == pytest.approx(np.percentile([0.1, 0.2, 0.3, 0.4, 0, 0, 0], 95))
    assert q.velocity_error_median_mps == pytest.approx(0.1)
    # misses: steps 4, 5 (no track) and 9 (the track 0.6 m away): 2 runs in 1 s
    assert q.misses == 3 and q.missed_per_min == pytest.approx(2 * 60.0)
    # false: track 2 at steps 7 and 9 (two runs), track 1 at step 9 (its own run): 3 runs
    assert q.false_positives == 3 and q.false_per_min == pytest.approx(3 * 60.0)
    assert q.id_switches == 0
    assert q.mota == pytest.approx(1 - (3 + 3 + 0) / 10)
    assert q.motp_m == pytest.approx(1.0 / 7)


def test_metrics_id_switches_and_persistence():
    xs = [0.0] * 6
    # track 1, then 2 (a switch), then 1 again (another)
    q = tracking_quality(_truth(xs), _est([[(1, 0, 0, 1)]] * 2 + [[(2, 0, 0, 1)]] * 2 + [[(1, 0, 0, 1)]] * 2))
    assert q.id_switches == 2 and q.misses == 0 and q.false_positives == 0
    # a correspondence persists while within match_m although another track is nearer: no switch,
    # and the nearer newcomer is a false track
    q = tracking_quality(_truth(xs), _est([[(1, 0.3, 0, 1)]] * 3 + [[(1, 0.3, 0, 1), (2, 0.01, 0, 1)]] * 3))
    assert q.id_switches == 0 and q.false_positives == 3
    # without persistence the nearer one would win: a fresh match picks the least distance
    q = tracking_quality(_truth(xs), _est([[(1, 0.3, 0, 1), (2, 0.01, 0, 1)]] * 6))
    assert q.position_error_median_m == pytest.approx(0.01) and q.false_positives == 6


def test_metrics_invisible_movers():
    xs = [0.0] * 6
    vis = [True, True, False, False, True, True]
    # a track coasting on the hidden mover is neither missed nor false, and its errors do not count
    q = tracking_quality(_truth(xs, vis), _est([[(1, 0.0, 0, 1)]] * 2 + [[(1, 0.2, 0, 1)]] * 2
                                               + [[(1, 0.0, 0, 1)]] * 2))
    assert (q.misses, q.false_positives, q.id_switches, q.visible, q.matches) == (0, 0, 0, 4, 4)
    assert q.position_error_p95_m == 0.0
    # the hidden mover without a track is not missed; it comes back under another id: a switch
    q = tracking_quality(_truth(xs, vis), _est([[(1, 0, 0, 1)]] * 2 + [[]] * 2 + [[(2, 0, 0, 1)]] * 2))
    assert (q.misses, q.id_switches) == (0, 1)


def test_metrics_take_tracks_and_check_their_input():
    paths, radii = _crossing(0, 1)
    truth, tracks = _episode(paths, radii, 0, 0.02, 15)
    q = tracking_quality(truth, tracks)
    q2 = tracking_quality(truth, [t.snapshot() for t in tracks])
    assert q == q2
    with pytest.raises(InvalidParameterError, match="truth step"):
        tracking_quality(truth[1:], tracks[:-1])
    with pytest.raises(InvalidParameterError, match="15 truth steps but 14"):
        tracking_quality(truth, tracks[1:])
    with pytest.raises(InvalidParameterError, match="at least two"):
        tracking_quality(truth[:1], tracks[:1])
    with pytest.raises(InvalidParameterError, match="increase"):
        tracking_quality(truth[::-1], [t.snapshot() for t in tracks[::-1]])
    for bad in (0.0, -1.0, math.nan, 11.0):
        with pytest.raises(InvalidParameterError, match="match_m"):
            tracking_quality(truth, tracks, match_m=bad)
    with pytest.raises(InvalidParameterError, match="TruthStep"):
        tracking_quality([None] * 15, tracks)
    with pytest.raises(InvalidParameterError, match="Tracks or an ObstacleSnapshot"):
        tracking_quality(truth, [None] * 15)
    with pytest.raises(InvalidParameterError, match="distinct"):
        TruthStep(0.0, [(0, 0), (1, 1)], [(0, 0), (0, 0)], [3, 3])
    with pytest.raises(InvalidParameterError, match="finite"):
        TruthStep(0.0, [(0, math.nan)], [(0, 0)], [3])
    with pytest.raises(InvalidParameterError, match="visible"):
        TruthStep(0.0, [(0, 0)], [(0, 0)], [3], [1])
