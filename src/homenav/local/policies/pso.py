"""PSO weight policy (SPEC section 6): particle swarm optimisation over the weight simplex.

Online (:class:`PSOPolicy`, the registry's ``pso``): every control step a swarm searches the
simplex ``{(alpha, beta, gamma) >= 0, sum 1}``. A particle's weights pick the sample that maximises
the DWA score ``G`` in this step's evaluation; the particle's fitness is an objective that does
*not* involve ``G``::

    fitness = progress_weight   * (|start - wp| - |end - wp|) / (v_max * horizon)
            + clearance_weight  * min(rollout clearance, sensing range) / sensing range
            - smoothness_weight * |omega - omega_last| / (2 omega_max)

(each term scaled to about [-1, 1]; defaults 1.0, 0.5, 0.2). Standard global-best PSO (Kennedy &
Eberhart 1995, inertia form of Shi & Eberhart 1998): ``u <- w u + c1 r1 (pbest - x) + c2 r2 (gbest - x)``,
``x <- proj_simplex(x + u)`` (Euclidean projection, Duchi et al. 2008), defaults swarm 20,
iterations 10, ``w = 0.7``, ``c1 = c2 = 1.5``, speed clipped to ``max_speed``. The swarm is seeded
once (``seed``): the same seed and the same sequence of steps give the same weights. With
``warm_start`` the previous step's best is one of the initial particles. If no sample is admissible
the weights do not matter (the DWA falls back); the previous best (or the fixed default) is returned.

Cost per step: O(iterations x swarm x admissible samples), iterations x swarm at most
:data:`homenav.limits.MAX_PSO_EVALUATIONS` (10,000): a numba kernel (about 0.1 ms at the
defaults), with the numpy loop beside it as the reference (``use_numba=False``; the tests check
that both give the same weights from the same seed).

Offline (:func:`tune_fixed_weights_pso`, or by name: ``make_policy("pso", mode="offline",
episode_fn=..., train_seeds=..., eval_seeds=...)``): the same swarm over fixed weights, each
particle's fitness the mean of a caller's ``episode_fn(weights, seed)`` over training seeds, which
must be disjoint from the evaluation seeds (``exclude_seeds`` / ``eval_seeds``, required: an
overlap, or no evaluation seeds at all, is refused). The offline policy tunes once, when built,
and then returns those fixed weights every step.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numba
import numpy as np

from homenav.errors import InvalidParameterError, check_finite, unknown_name
from homenav.limits import MAX_PSO_EVALUATIONS, check_int, check_value
from homenav.local.policies.base import PolicyContext
from homenav.local.policies.fixed import default_weights
from homenav.local.types import Weights


def project_to_simplex(x: np.ndarray) -> np.ndarray:
    """Euclidean projection of each row of ``x`` (p, k) onto the probability simplex."""
    x = np.asarray(x, dtype=np.float64)
    k = x.shape[1]
    u = -np.sort(-x, axis=1)
    css = np.cumsum(u, axis=1) - 1.0
    ind = np.arange(1, k + 1)
    cond = u - css / ind > 0
    rho = k - 1 - np.argmax(cond[:, ::-1], axis=1)
    theta = css[np.arange(len(x)), rho] / (rho + 1.0)
    return np.maximum(x - theta[:, None], 0.0)




class _Swarm:
    """Global-best PSO on the 3-simplex, maximising a fitness of ``(p, 3)`` particle rows.

    All random numbers of a run are drawn up front from the caller's generator (initial particles
    from a flat Dirichlet, initial velocities, then ``r1, r2`` per iteration), so the numpy loop
    (:meth:`run`, any fitness) and the numba kernel (:meth:`run_on_samples`, the online fitness)
    consume the generator identically and give identical swarms.
    """

    def __init__(self, size, iterations, inertia, c1, c2, max_speed):
        # ranges: homenav.limits; the evaluations of a run are bounded too
        self.size = check_int("policy.swarm_size", size, "PSO swarm_size")
        self.iterations = check_int("policy.iterations", iterations, "PSO iterations")
        if self.size * self.iterations > MAX_PSO_EVALUATIONS:
            raise InvalidParameterError(
                f"PSO swarm_size x iterations = {self.size} x {self.iterations} = "
                f"{self.size * self.iterations} particle evaluations per run, more than the limit of "
                f"{MAX_PSO_EVALUATIONS}")
        self.inertia = check_value("policy.inertia", inertia, "PSO inertia")
        self.c1 = check_value("policy.c1", c1, "PSO c1")
        self.c2 = check_value("policy.c2", c2, "PSO c2")
        self.max_speed = check_value("policy.max_speed", max_speed, "PSO max_speed")

    def _draw(self, rng: np.random.Generator, seed_particle: np.ndarray | None):
        x0 = rng.dirichlet(np.ones(3), size=self.size)
        if seed_particle is not None:
            x0[0] = seed_particle
        u0 = rng.uniform(-0.5 * self.max_speed, 0.5 * self.max_speed, size=x0.shape)
        r = rng.random((self.iterations, 2, self.size, 3))
        return x0, u0, r

    def run(self, fitness: Callable[[np.ndarray], np.ndarray], rng: np.random.Generator,
            seed_particle: np.ndarray | None = None, callback=None) -> tuple[np.ndarray, float]:
        x, u, r = self._draw(rng, seed_particle)
        f = np.asarray(fitness(x), dtype=np.float64)
        pbest, pbest_f = x.copy(), f.copy()
        g = int(np.argmax(pbest_f))
        for it in range(self.iterations):
            u = self.inertia * u + self.c1 * r[it, 0] * (pbest - x) + self.c2 * r[it, 1] * (pbest[g] - x)
            np.clip(u, -self.max_speed, self.max_speed, out=u)
            x = project_to_simplex(x + u)
            f = np.asarray(fitness(x), dtype=np.float64)
            better = f > pbest_f
            pbest[better] = x[better]
            pbest_f[better] = f[better]
            g = int(np.argmax(pbest_f))
            if callback is not None:
                callback(it, pbest[g].copy(), float(pbest_f[g]))
        return pbest[g].copy(), float(pbest_f[g])

    def run_on_samples(self, terms: np.ndarray, f_samples: np.ndarray, rng: np.random.Generator,
                       seed_particle: np.ndarray | None = None, use_numba: bool = True):
        """PSO where a particle's fitness is ``f_samples[argmax_k terms[k] . x]`` (the online case)."""
        terms = np.ascontiguousarray(terms, dtype=np.float64)
        f_samples = np.ascontiguousarray(f_samples, dtype=np.float64)
        if not use_numba:
            return self.run(lambda x: _sample_fitness(x, terms, f_samples), rng, seed_particle)
        x0, u0, r = self._draw(rng, seed_particle)
        best, best_f = _pso_samples_kernel(x0, u0, r, terms, f_samples, self.inertia, self.c1, self.c2,
                                           self.max_speed)
        return best, float(best_f)


def _sample_fitness(x: np.ndarray, terms: np.ndarray, f_samples: np.ndarray) -> np.ndarray:
    # Written as explicit products (not a matmul) so the kernel's rounding is the same.
    g = x[:, 0:1] * terms[None, :, 0] + x[:, 1:2] * terms[None, :, 1] + x[:, 2:3] * terms[None, :, 2]
    return f_samples[np.argmax(g, axis=1)]


@numba.njit(cache=True)
def _project3(a, b, c):
    u0, u1, u2 = a, b, c
    if u0 < u1:
        u0, u1 = u1, u0
    if u1 < u2:
        u1, u2 = u2, u1
    if u0 < u1:
        u0, u1 = u1, u0
    s0 = u0 - 1.0
    s1 = s0 + u1
    s2 = s1 + u2
    if u2 - s2 / 3.0 > 0:
        theta = s2 / 3.0
    elif u1 - s1 / 2.0 > 0:
        theta = s1 / 2.0
    else:
        theta = s0 / 1.0
    return max(a - theta, 0.0), max(b - theta, 0.0), max(c - theta, 0.0)


@numba.njit(cache=True)
def _fitness_kernel(x, terms, f_samples, out):
    n = terms.shape[0]
    for p in range(x.shape[0]):
        best = -np.inf
        k_best = 0
        for k in range(n):
            g = x[p, 0] * terms[k, 0] + x[p, 1] * terms[k, 1] + x[p, 2] * terms[k, 2]
            if g > best:
                best = g
                k_best = k
        out[p] = f_samples[k_best]


@numba.njit(cache=True)
def _pso_samples_kernel(x0, u0, r, terms, f_samples, inertia, c1, c2, max_speed):
    """:meth:`_Swarm.run` with :func:`_sample_fitness`, in one compiled loop."""
    size = x0.shape[0]
    x = x0.copy()
    u = u0.copy()
    f = np.empty(size)
    _fitness_kernel(x, terms, f_samples, f)
    pbest = x.copy()
    pbest_f = f.copy()
    g = int(np.argmax(pbest_f))
    for it in range(r.shape[0]):
        for p in range(size):
            for d in range(3):
                v = (inertia * u[p, d] + c1 * r[it, 0, p, d] * (pbest[p, d] - x[p, d])
                     + c2 * r[it, 1, p, d] * (pbest[g, d] - x[p, d]))
                u[p, d] = min(max(v, -max_speed), max_speed)
            x[p, 0], x[p, 1], x[p, 2] = _project3(x[p, 0] + u[p, 0], x[p, 1] + u[p, 1], x[p, 2] + u[p, 2])
        _fitness_kernel(x, terms, f_samples, f)
        for p in range(size):
            if f[p] > pbest_f[p]:
                pbest_f[p] = f[p]
                for d in range(3):
                    pbest[p, d] = x[p, d]
        g = int(np.argmax(pbest_f))
    return pbest[g].copy(), pbest_f[g]


def _weights_from(row: np.ndarray) -> Weights:
    row = np.maximum(np.asarray(row, dtype=np.float64), 0.0)
    return Weights.normalised(*row.tolist())


PSO_MODES = ("online", "offline")


class PSOPolicy:
    """PSO weights (see the module docstring): ``mode="online"`` (default) runs a swarm every control
    step; ``mode="offline"`` tunes fixed weights once, when built, with :func:`tune_fixed_weights_pso`
    on ``episode_fn`` over ``train_seeds``, refusing any overlap with ``eval_seeds`` (required)."""

    name = "pso"

    def __init__(
        self,
        seed: int = 0,
        mode: str = "online",
        episode_fn: Callable[[Weights, int], float] | None = None,
        train_seeds: Iterable[int] = (),
        eval_seeds: Iterable[int] = (),
        swarm_size: int = 20,
        iterations: int = 10,
        inertia: float = 0.7,
        c1: float = 1.5,
        c2: float = 1.5,
        max_speed: float = 0.5,
        progress_weight: float = 1.0,
        clearance_weight: float = 0.5,
        smoothness_weight: float = 0.2,
        warm_start: bool = True,
        use_numba: bool = True,
    ):
        self.seed = check_int("policy.seed", seed, "PSO seed")
        self.swarm = _Swarm(swarm_size, iterations, inertia, c1, c2, max_speed)
        self.progress_weight = check_value("policy.progress_weight", progress_weight, "PSO progress_weight")
        self.clearance_weight = check_value("policy.clearance_weight", clearance_weight,
                                            "PSO clearance_weight")
        self.smoothness_weight = check_value("policy.smoothness_weight", smoothness_weight,
                                             "PSO smoothness_weight")
        self.warm_start = bool(warm_start)
        self.use_numba = bool(use_numba)
        self._rng = np.random.default_rng(self.seed)
        self._last: np.ndarray | None = None
        if mode not in PSO_MODES:
            raise unknown_name("PSO mode", mode, PSO_MODES)
        self.mode = mode
        self.tuned: Weights | None = None
        train_seeds, eval_seeds = list(train_seeds), list(eval_seeds)
        if mode == "online":
            if episode_fn is not None or train_seeds or eval_seeds:
                raise InvalidParameterError(
                    "PSO episode_fn / train_seeds / eval_seeds are for mode='offline' only")
        else:
            if episode_fn is None:
                raise InvalidParameterError("offline PSO needs episode_fn(weights, seed) -> fitness")
            self.tuned = tune_fixed_weights_pso(
                episode_fn, train_seeds, eval_seeds, seed=self.seed, swarm_size=self.swarm.size,
                iterations=self.swarm.iterations, inertia=self.swarm.inertia, c1=self.swarm.c1,
                c2=self.swarm.c2, max_speed=self.swarm.max_speed)

    def reset(self) -> None:
        """Back to the seeded start (a new episode)."""
        self._rng = np.random.default_rng(self.seed)
        self._last = None

    def objective(self, evaluation, last_omega_radps: float, v_max_mps: float, omega_max_radps: float,
                  sensing_range_m: float) -> np.ndarray:
        """Per-sample fitness (n,) of this step's samples; independent of the DWA score."""
        ev = evaluation
        wx, wy = ev.waypoint_xy_m
        st = ev.state
        d0 = np.hypot(wx - st.x_m, wy - st.y_m)
        d1 = np.hypot(wx - ev.end_poses[:, 0], wy - ev.end_poses[:, 1])
        progress = (d0 - d1) / (v_max_mps * ev.horizon_s)
        clear = np.clip(ev.min_clearance_m, 0.0, sensing_range_m) / sensing_range_m
        smooth = np.abs(ev.omega_radps - last_omega_radps) / (2.0 * omega_max_radps)
        return (self.progress_weight * progress + self.clearance_weight * clear
                - self.smoothness_weight * smooth)

    def weights(self, ctx: PolicyContext) -> Weights:
        if self.tuned is not None:
            return self.tuned
        ev = ctx.evaluation
        if ev is None or not hasattr(ev, "terms_norm"):
            raise InvalidParameterError("PSO policy needs ctx.evaluation (a DWAEvaluation)")
        if not ev.admissible.any():
            return _weights_from(self._last) if self._last is not None else default_weights()
        rb = ev.context.robot
        f_samples = self.objective(ev, ctx.last_command.omega_radps, rb.v_max_mps, rb.omega_max_radps,
                                   ev.rollouts.cap_m)
        mask = ev.admissible
        seed_particle = self._last if (self.warm_start and self._last is not None) else None
        best, _ = self.swarm.run_on_samples(ev.terms_norm[mask], f_samples[mask], self._rng, seed_particle,
                                            self.use_numba)
        self._last = best
        return _weights_from(best)

    def __repr__(self) -> str:
        s = self.swarm
        if self.tuned is not None:
            w = self.tuned
            return f"PSOPolicy(offline, seed={self.seed}: {w.alpha:.4f}, {w.beta:.4f}, {w.gamma:.4f})"
        return f"PSOPolicy(seed={self.seed}, swarm={s.size}, iterations={s.iterations})"


def tune_fixed_weights_pso(
    episode_fn: Callable[[Weights, int], float],
    train_seeds: Iterable[int],
    exclude_seeds: Iterable[int],
    *,
    seed: int = 0,
    swarm_size: int = 10,
    iterations: int = 10,
    inertia: float = 0.7,
    c1: float = 1.5,
    c2: float = 1.5,
    max_speed: float = 0.5,
    callback: Callable[[int, Weights, float], None] | None = None,
) -> Weights:
    """Fixed weights maximising the mean of ``episode_fn(weights, seed)`` over ``train_seeds`` by PSO.

    ``episode_fn`` runs one training episode and returns its fitness (higher is better; e.g.
    success minus a time penalty — the simulation layer decides). ``exclude_seeds`` are the seeds
    used for evaluation (required, non-empty); any overlap with ``train_seeds`` is refused (tuning on
    test episodes would bias the comparison).
    Cost: ``swarm_size x (iterations + 1) x len(train_seeds)`` episodes.
    """
    train = [int(s) for s in train_seeds]
    if not train:
        raise InvalidParameterError("tune_fixed_weights_pso needs at least one training seed")
    excluded = {int(s) for s in exclude_seeds}
    if not excluded:
        raise InvalidParameterError(
            "tune_fixed_weights_pso needs the evaluation seeds (exclude_seeds) to keep training off them")
    overlap = sorted(set(train) & excluded)
    if overlap:
        raise InvalidParameterError(
            f"training seeds overlap the evaluation seeds {overlap[:10]}"
            f"{' ...' if len(overlap) > 10 else ''}; "
            "offline PSO must tune on seeds disjoint from the evaluation seeds"
        )
    if not callable(episode_fn):
        raise InvalidParameterError("episode_fn must be callable as episode_fn(weights, seed) -> float")
    swarm = _Swarm(swarm_size, iterations, inertia, c1, c2, max_speed)

    def fitness(x: np.ndarray) -> np.ndarray:
        out = np.empty(len(x))
        for i, row in enumerate(x):
            w = _weights_from(row)
            vals = [check_finite("episode_fn result", episode_fn(w, s)) for s in train]
            out[i] = float(np.mean(vals))
        return out

    cb = None
    if callback is not None:
        def cb(it, row, f):
            callback(it, _weights_from(row), f)

    best, _ = swarm.run(fitness, np.random.default_rng(seed), None, cb)
    return _weights_from(best)
