"""homenav's social forces against pysocialforce's on identical scenes (an independent oracle).

What is comparable, and how (docs/people.md has the differences):

* Moussaid et al. 2009 -- pysocialforce's ``SocialForce`` (its Simulator's people force): the same
  formula; compared pair by pair, exactly, except where pysocialforce's angle theta is not wrapped
  into [-pi, pi] (a difference of two atan2 values), shown separately.
* Helbing & Molnar 1995 -- pysocialforce's ``PedPedPotential`` (the potential V(b) with the same b)
  differentiated here by central differences (its own ``grad_r_ab`` raises in 1.1.2: it passes a
  (directions, distances) tuple as the directions), and its ``FieldOfView`` weight.
* Walls -- ``PedSpacePotential`` (Helbing & Molnar's U0 exp(-d/R) from the closest boundary point),
  given our nearest wall point, and given the wall face sampled every millimetre; and the
  Simulator's ``ObstacleForce`` (factor exp(-(d - r)/sigma)), the same law under another
  parametrisation (U0/R = factor exp(r/sigma), R = sigma), given the nearest point.
* The driving term -- ``GoalAttractiveForce`` ((v0 e - v)/tau); the group attraction --
  ``GroupCoherenceForce`` (Moussaid et al. 2010's q_A beta U_i with threshold (N - 1)/2).
"""

from __future__ import annotations

import logging
import math
import os

import numpy as np
import pytest

from homenav.maps import GridMap
from homenav.maps.distance import clearance_index
from homenav.sim import people_kernels as K
from homenav.sim.people import PeopleConfig


@pytest.fixture(scope="module")
def psf(tmp_path_factory):
    """pysocialforce, imported in a scratch folder (it opens ``file.log`` in the working folder)
    with the root logger it turns to DEBUG put back as it was."""
    root = logging.getLogger()
    level, handlers = root.level, list(root.handlers)
    cwd = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("psf"))
    try:
        mod = pytest.importorskip("pysocialforce")
    finally:
        os.chdir(cwd)
        for h in list(root.handlers):
            if h not in handlers:
                root.removeHandler(h)
                h.close()
        root.setLevel(level)
    return mod


class _Peds:
    """The part of pysocialforce's PedState its forces read."""

    def __init__(self, pos, vel, e=None, v0=None, tau=None, groups=None):
        self._pos, self._vel = np.asarray(pos, float), np.asarray(vel, float)
        self._e = e
        self.initial_speeds = v0
        self._tau = tau
        self.groups = groups or []
        self.agent_radius = 0.0

    def pos(self):
        return self._pos

    def vel(self):
        return self._vel

    def size(self):
        return len(self._pos)

    def desired_directions(self):
        return self._e

    def tau(self):
        return self._tau[:, None]

    def has_group(self):
        return bool(self.groups)


def _force(psf, cls, peds, factor=1.0, **config):
    from pysocialforce.utils import Config

    f = cls()
    f.peds = peds
    f.config = Config(config)
    f.factor = factor
    return f


def _random_pairs(seed, n):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        pos = rng.uniform(0, 3, (2, 2))
        if math.hypot(*(pos[0] - pos[1])) < 0.2:
            continue
        yield pos, rng.uniform(-1.3, 1.3, (2, 2)), rng


# ------------------------------------------------------------------------ Moussaid et al. 2009
def test_moussaid_2009_equals_pysocialforce_social_force(psf):
    from pysocialforce.utils import stateutils

    cfg = PeopleConfig(interaction="moussaid-2009", mo_strength_mps2=5.1)  # pysocialforce's factor
    lp = cfg.law_vector()
    compared = unwrapped = 0
    for pos, vel, _ in _random_pairs(1, 400):
        f = _force(psf, psf.forces.SocialForce, _Peds(pos, vel), factor=5.1, lambda_importance=2.0,
                   gamma=0.35, n=2, n_prime=3)
        theirs = f.get_force()
        # their theta: the difference of the two atan2 angles, not wrapped
        d = pos[0] - pos[1]
        iv = 2.0 * (vel[1] - vel[0]) + d / np.linalg.norm(d)
        raw = float(stateutils.vector_angles(iv[None])[0] - stateutils.vector_angles(d[None])[0])
        ours = np.array(K.pair_accel(lp, *pos[0], *vel[0], 0.0, 0.0, *pos[1], *vel[1], 0.0, 0.0))
        if abs(raw) > math.pi:
            unwrapped += 1
            continue
        np.testing.assert_allclose(ours, theirs[0], rtol=1e-9, atol=1e-12)
        compared += 1
    assert compared > 300 and unwrapped > 0


def test_pysocialforce_does_not_wrap_the_angle(psf):
    # i walks at a person standing 1 m ahead, a little to its left, while drifting right: their two
    # atan2 angles fall on either side of +-pi, their theta is off by 2 pi, and both Gaussian factors
    # vanish: no repulsion at all, where the wrapped angle (theta = -0.07 rad) repels
    pos = np.array([[0.0, 0.0], [1.0, 0.05]])
    vel = np.array([[1.0, -0.05], [0.0, 0.0]])
    f = _force(psf, psf.forces.SocialForce, _Peds(pos, vel), factor=4.5, lambda_importance=2.0, gamma=0.35,
               n=2, n_prime=3)
    theirs = f.get_force()[0]
    ours = np.array(K.pair_accel(PeopleConfig(interaction="moussaid-2009").law_vector(), *pos[0], *vel[0],
                                 0.0, 0.0, *pos[1], *vel[1], 0.0, 0.0))
    assert np.linalg.norm(theirs) < 1e-6
    assert ours[0] < -1.0  # held back from the person ahead


# ---------------------------------------------------------------------- Helbing & Molnar 1995
def _hm_potential_gradient(psf, pos, vel, e, dt, v0, sigma, h=1e-6):
    pot = psf.PedPedPotential(dt, v0=v0, sigma=sigma)
    r = pos[:, None, :] - pos[None, :, :]
    speeds = np.linalg.norm(vel, axis=1)
    grad = np.zeros(2)
    for k in range(2):
        rp, rm = r.copy(), r.copy()
        rp[0, 1, k] += h
        rm[0, 1, k] -= h
        grad[k] = (pot.value_r_ab(rp, speeds, e)[0, 1] - pot.value_r_ab(rm, speeds, e)[0, 1]) / (2 * h)
    return -grad, pot.value_r_ab(r, speeds, e)[0, 1]


def test_helbing_molnar_1995_is_minus_the_gradient_of_pysocialforces_potential(psf):
    cfg = PeopleConfig(interaction="helbing-molnar-1995", fov_outside_weight=1.0)  # field of view apart
    lp = cfg.law_vector()
    n = 0
    for pos, vel, rng in _random_pairs(2, 300):
        a = rng.uniform(-np.pi, np.pi, 2)
        e = np.stack([np.cos(a), np.sin(a)], axis=1)
        theirs, value = _hm_potential_gradient(psf, pos, vel, e, 2.0, 2.1, 0.3)
        if not np.isfinite(theirs).all() or value < 1e-8:
            continue  # the ellipse is degenerate there (i on j's step segment) or the force nil
        ours = np.array(K.pair_accel(lp, *pos[0], *vel[0], *e[0], *pos[1], *vel[1], *e[1]))
        np.testing.assert_allclose(ours, theirs, rtol=1e-5, atol=1e-9)
        n += 1
    assert n > 250


def test_helbing_molnar_field_of_view_is_pysocialforces(psf):
    lp_w = PeopleConfig(interaction="helbing-molnar-1995").law_vector()
    lp_1 = PeopleConfig(interaction="helbing-molnar-1995", fov_outside_weight=1.0).law_vector()
    fov = psf.fieldofview.FieldOfView(phi=100.0, out_of_view_factor=0.5)
    seen = {0.5: 0, 1.0: 0}
    for pos, vel, rng in _random_pairs(3, 300):
        a = rng.uniform(-np.pi, np.pi, 2)
        e = np.stack([np.cos(a), np.sin(a)], axis=1)
        f1 = np.array(K.pair_accel(lp_1, *pos[0], *vel[0], *e[0], *pos[1], *vel[1], *e[1]))
        fw = np.array(K.pair_accel(lp_w, *pos[0], *vel[0], *e[0], *pos[1], *vel[1], *e[1]))
        norm = np.linalg.norm(f1)
        if norm < 1e-12 or abs(-(e[0] @ f1) - norm * math.cos(math.radians(100))) < 1e-9 * norm:
            continue
        forces = np.zeros((2, 2, 2))
        forces[0, 1] = -f1  # their weight is w(e, -f)
        w = fov(e, forces)[0, 1]
        np.testing.assert_allclose(fw, w * f1, rtol=1e-12)
        seen[float(w)] += 1
    assert seen[0.5] > 50 and seen[1.0] > 50


# ----------------------------------------------------------------------------------- walls
def _wall_grid():
    occ = np.zeros((30, 30), dtype=bool)
    occ[15, :] = True  # a wall across the map: its top face is the line y = 3.0
    return GridMap(occ, 0.2)


def _wall(lp, grid, x, y):
    ix = clearance_index(grid)
    return K.wall_accel(lp, x, y, ix.padded_occ, ix.offsets, ix.cand_centres, ix.affine, ix.resolution_m)


def _space_force(psf, points, x, y, u0, r, h=1e-6):
    pot = psf.PedSpacePotential([np.asarray(points, float)], u0=u0, r=r)
    state = np.array([[x, y, 0.0, 0.0, 0.0, 0.0, 0.5]])
    rab = pot.r_aB(state)
    grad = np.zeros(2)
    for k in range(2):
        rp, rm = rab.copy(), rab.copy()
        rp[..., k] += h
        rm[..., k] -= h
        grad[k] = (pot.value_r_aB(rp)[0, 0] - pot.value_r_aB(rm)[0, 0]) / (2 * h)
    return -grad


@pytest.mark.parametrize("u0, r", [(10.0, 0.2), (2.0, 0.1)])
def test_wall_force_is_pysocialforces_space_potential(psf, u0, r):
    grid = _wall_grid()
    lp = PeopleConfig(wall_strength_m2ps2=u0, wall_range_m=r).law_vector()
    ix = clearance_index(grid)
    face = np.stack([np.linspace(0.0, 6.0, 6001), np.full(6001, 3.0)], axis=1)  # every millimetre
    rng = np.random.default_rng(4)
    for x, y in rng.uniform((1.5, 3.05), (4.5, 3.8), (40, 2)):
        ax, ay, d = _wall(lp, grid, x, y)
        _, qx, qy = K.nearest_wall(x, y, ix.padded_occ, ix.offsets, ix.cand_centres, ix.affine,
                                   ix.resolution_m)
        assert (qx, qy) == pytest.approx((x, 3.0), abs=1e-12) and d == pytest.approx(y - 3.0, abs=1e-12)
        # the same law given the same point: equal
        exact = _space_force(psf, [[qx, qy]], x, y, u0, r)
        np.testing.assert_allclose((ax, ay), exact, rtol=1e-6, atol=1e-12)
        # and our nearest point is their closest sample of the face sampled every 1 mm: the sample
        # is within 0.5 mm of it along the face, which turns the force by at most 0.5 mm / d
        gap = np.linalg.norm(np.array((ax, ay)) - _space_force(psf, face, x, y, u0, r))
        assert gap <= math.hypot(ax, ay) * (0.5e-3 / d) * 1.01 + 1e-9


def test_wall_force_is_pysocialforces_obstacle_force_reparametrised(psf):
    grid = _wall_grid()
    sigma, factor, radius = 0.2, 10.0, 0.35  # their defaults
    u0 = sigma * factor * math.exp(radius / sigma)
    lp = PeopleConfig(wall_strength_m2ps2=u0, wall_range_m=sigma).law_vector()
    rng = np.random.default_rng(5)
    for x, y in rng.uniform((1.5, 3.05), (4.5, 4.5), (30, 2)):
        ax, ay, _ = _wall(lp, grid, x, y)
        peds = _Peds([[x, y]], [[0.0, 0.0]])
        peds.agent_radius = radius

        class Scene:
            def __init__(self, points):
                self.points = points

            def get_obstacles(self):
                return [self.points]

        f = _force(psf, psf.forces.ObstacleForce, peds, factor=factor, sigma=sigma, threshold=3.0)
        f.scene = Scene(np.array([[x, 3.0]]))
        np.testing.assert_allclose((ax, ay), f.get_force()[0], rtol=1e-12, atol=1e-14)


# ------------------------------------------------------------------- driving term and groups
def _accelerations(pos, vel, e, s, fp, leader, lp):
    grid = GridMap(np.zeros((200, 200), dtype=bool), 0.2)  # 40 m x 40 m: walls far away
    ix = clearance_index(grid)
    k = len(pos)
    st = np.concatenate([pos, vel], axis=1)
    acc = np.zeros((k, 2))
    mode = np.full(k, K.WALK, dtype=np.int64)
    K._accelerations(st, fp, mode, leader, e, s, np.zeros(6), lp, ix.padded_occ, ix.offsets,
                     ix.cand_centres, ix.affine, ix.resolution_m, acc)
    return acc


def test_driving_term_is_pysocialforces_goal_attraction(psf):
    rng = np.random.default_rng(6)
    k = 6
    pos = rng.uniform(18, 22, (k, 2))
    vel = rng.uniform(-1, 1, (k, 2))
    a = rng.uniform(-np.pi, np.pi, k)
    e = np.stack([np.cos(a), np.sin(a)], axis=1)
    v0 = rng.uniform(0.6, 1.3, k)
    tau = rng.uniform(0.3, 1.0, k)
    fp = np.zeros((k, K.N_FIXED))
    fp[:, K.F_V0], fp[:, K.F_TAU], fp[:, K.F_GROUP_N] = v0, tau, 1
    lp = PeopleConfig(mo_strength_mps2=0.0, wall_strength_m2ps2=0.0).law_vector()
    ours = _accelerations(pos, vel, e, v0, fp, np.arange(k), lp)
    theirs = _force(psf, psf.forces.GoalAttractiveForce, _Peds(pos, vel, e, v0, tau)).get_force()
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-14)


def test_group_attraction_is_pysocialforces_group_coherence(psf):
    rng = np.random.default_rng(7)
    groups = [[0, 1, 2], [3, 4]]
    leader = np.array([0, 0, 0, 3, 3])
    fp = np.zeros((5, K.N_FIXED))
    fp[:, K.F_TAU] = 0.5
    fp[:, K.F_GROUP_N] = [3, 3, 3, 2, 2]
    lp = PeopleConfig(mo_strength_mps2=0.0, wall_strength_m2ps2=0.0, group_strength_mps2=3.0).law_vector()
    hits = 0
    for _ in range(50):
        pos = rng.uniform(18, 21, (5, 2))
        ours = _accelerations(pos, np.zeros((5, 2)), np.zeros((5, 2)), np.zeros(5), fp, leader, lp)
        theirs = _force(psf, psf.forces.GroupCoherenceForce, _Peds(pos, np.zeros((5, 2)), groups=groups),
                        factor=3.0).get_force()
        np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-14)
        hits += int(np.abs(theirs).sum() > 0)
    assert hits > 25
