"""Dynamic Window Approach (Fox, Burgard & Thrun 1997), as settled in SPEC section 4.

A DWA is three kinds of small pieces, chosen by name and put together by a
:class:`~homenav.local.pipelines.DWAPipeline` -- the shape of Nav2's DWB local planner:

1. a **trajectory generator** (:mod:`homenav.local.generators`) samples the velocities the robot
   can reach and rolls every sample out on exact arcs, checked every ``rollout_dt_s`` against the
   static map and the predicted movers (one compiled call);
2. **critics** (:mod:`homenav.local.critics`) judge the rollouts: constraints veto some
   (``collision``, ``braking``, ...), the others give a term in [0, 1] per rollout. Each term is
   normalised over the admissible samples (``sum``: divided by its sum, as the classic MATLAB DWA
   example; ``minmax``: ``(t - min) / (max - min)``; a term that is all zero or constant normalises
   to 0) and weighed: the paper's ``heading``, ``clearance`` and ``velocity`` by the weight policy's
   (alpha, beta, gamma), the others by their fixed scale. The score of a sample is
   ``G = alpha head + beta dist + gamma vel + sum_k w_k term_k``;
3. a chain of **selectors** (:mod:`homenav.local.selection`) picks the command: the best
   admissible sample, stall recovery, the fallbacks when nothing is admissible.

:class:`DWAConfig` holds only what every DWA has: the sampling grid, the horizon, the check
period, the clearance cap (the sensing range), the normalisation. Each step::

    ctx = dwa.context(state, waypoint_xy_m, grid, obstacles)   # or StepContext(...)
    evaluation = dwa.evaluate(ctx)                             # rollouts, vetoes, terms
    command = dwa.choose(evaluation, policy.weights(policy_context(evaluation)))

The pipelines (``spec``, ``paper``, ``default``) and where each departs from SPEC's literal
reading, and why, are in :mod:`homenav.local.pipelines`, docs/dwa_study.md and docs/navigation.md.
Readings of points SPEC section 4 leaves open, in every pipeline:

* collisions and clearances are checked at ``t = dt, 2 dt, ..., horizon`` on the exact arc (SPEC:
  "rolled out ... step dt"), not between checks (at 0.8 m/s they are 8 cm apart);
* static obstacles are the occupied cells' squares, and the map edge is a wall
  (:mod:`homenav.maps.distance`); SPEC's braking speed ``sqrt(2 clearance a_max)`` uses the
  rollout's least clearance to both kinds of obstacle;
* the heading error is measured against the bearing from the judged position (not the start);
* ``stop`` brakes at the acceleration limit (``v = max(v_min, v_t - a_max dt)``), not an instant
  ``v = 0``, which from above ``a_max dt`` = 0.08 m/s would leave the dynamic window;
* the sampling grid is 11 x 21 (v x omega, both ends included; SPEC gives no number).

Cost per step: O(samples x horizon/dt x (static candidates + movers)) in one numba call, then
O(samples) numpy per critic. Reference: D. Fox, W. Burgard, S. Thrun, "The dynamic window
approach to collision avoidance", IEEE Robotics & Automation Magazine 4(1), 1997.
"""

from __future__ import annotations

import math

import numpy as np

from homenav.errors import InvalidParameterError
from homenav.local.config import DWAConfig
from homenav.local.context import MoverPrediction, StepContext
from homenav.local.critics.base import POLICY_WEIGHTS, Critic, Veto
from homenav.local.evaluation import DWAEvaluation, normalise
from homenav.local.generators import TrajectoryGenerator, make_generator
from homenav.local.pipelines import DWAPipeline, named_pipeline
from homenav.local.policies.base import PolicyContext, WeightPolicy, policy_context
from homenav.local.robot import RobotConfig, RobotState
from homenav.local.selection import Choice, Selector, Stop, make_selector
from homenav.local.trajectories import dynamic_window
from homenav.local.types import Command, ObstacleSnapshot, Weights
from homenav.maps.grid import GridMap


class DWA:
    """The DWA local planner for one robot: a generator, critics and selectors (module docstring).

    Parameters
    ----------
    config : DWAConfig, optional
    robot : RobotConfig, optional
    pipeline : DWAPipeline or str
        The pieces, or the name of a built-in pipeline (default ``"paper"``: the paper's DWA).

    Examples
    --------
    >>> from homenav.maps import GridMap
    >>> grid = GridMap(np.zeros((20, 20), dtype=bool), 0.1)
    >>> dwa = DWA(DWAConfig(v_samples=3, omega_samples=3), pipeline="spec")
    >>> ev = dwa.evaluate(dwa.context(RobotState(0.5, 1.0, 0.0), (1.5, 1.0), grid))
    >>> round(dwa.choose(ev, Weights(0.2, 0.2, 0.6)).v_mps, 12)   # from rest: 0.1 s of acceleration
    0.08
    """

    def __init__(self, config: DWAConfig | None = None, robot: RobotConfig | None = None,
                 pipeline: DWAPipeline | str = "paper"):
        self.config = DWAConfig() if config is None else config
        self.robot = RobotConfig() if robot is None else robot
        if not isinstance(self.config, DWAConfig):
            raise InvalidParameterError(f"config must be a DWAConfig, got {type(self.config).__name__}")
        if not isinstance(self.robot, RobotConfig):
            raise InvalidParameterError(f"robot must be a RobotConfig, got {type(self.robot).__name__}")
        self.pipeline = named_pipeline(pipeline) if isinstance(pipeline, str) else pipeline
        if not isinstance(self.pipeline, DWAPipeline):
            raise InvalidParameterError(f"pipeline must be a DWAPipeline or a name, got {pipeline!r}")
        p = self.pipeline
        self.generator: TrajectoryGenerator = make_generator(p.generator.name, self.robot, self.config,
                                                             **p.generator.kwargs)
        self.dt_s = self.generator.dt_s
        self.n_steps = self.generator.n_steps
        self.critics: list[tuple[Critic, float | str | None]] = [(c.build(), c.scale) for c in p.critics]
        self.selectors: list[Selector] = [make_selector(s.name, **s.kwargs) for s in p.selectors]
        self._stop = Stop()

    def prediction_times(self) -> np.ndarray:
        """The instants a mover predictor is asked for: the rollouts' checks, then as far past the
        horizon as any critic looks (``beyond_horizon_s``)."""
        after = max((getattr(c, "beyond_horizon_s", 0.0) for c, _ in self.critics), default=0.0)
        n_after = int(math.ceil(after / self.dt_s - 1e-9))
        return self.dt_s * np.arange(1, self.n_steps + n_after + 1)

    def window(self, state: RobotState) -> tuple[float, float, float, float]:
        """``(v_lo, v_hi, omega_lo, omega_hi)`` reachable within one control period from ``state``."""
        return dynamic_window(self.robot, state)

    def samples(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """The sampled velocities as flat ``(v, omega)`` arrays, v-major (v outer, omega inner)."""
        return self.generator.samples(state)

    def context(self, state: RobotState, waypoint_xy_m, grid: GridMap,
                obstacles: ObstacleSnapshot | None = None, **fields) -> StepContext:
        """The :class:`StepContext` of a step for this DWA's robot (``fields``: its other fields)."""
        return StepContext(state, waypoint_xy_m, grid, self.robot,
                           ObstacleSnapshot() if obstacles is None else obstacles, **fields)

    def evaluate(self, ctx: StepContext, *, reference: bool = False) -> DWAEvaluation:
        """Roll out every sample of the step and let every critic judge it (``reference``: roll out
        with the plain-Python kernel)."""
        if not isinstance(ctx, StepContext):
            raise InvalidParameterError(f"evaluate() takes a StepContext, got {type(ctx).__name__}")
        if ctx.robot is not self.robot and ctx.robot != self.robot:
            raise InvalidParameterError("the step's robot is not the robot this DWA was built for")
        ro = self.generator.roll(ctx, reference=reference)
        n = len(ro)
        admissible = np.ones(n, dtype=bool)
        clearance = ro.min_clearance_m
        raw: dict[str, tuple[np.ndarray, float | str | None]] = {}
        vetoes: dict[str, np.ndarray] = {}
        for critic, scale in self.critics:
            critic.prepare(ctx)
            out = critic.score(ro)
            if isinstance(out, Veto):
                vetoes[critic.name] = out.admissible
                admissible &= out.admissible
                if out.clearance_m is not None:
                    clearance = np.minimum(clearance, out.clearance_m)
            else:
                raw[critic.name] = (out, scale)
        return self._weighed(ctx, ro, admissible, clearance, raw, vetoes)

    def _weighed(self, ctx, ro, admissible, clearance, raw, vetoes) -> DWAEvaluation:
        """The evaluation with every term normalised over the admissible samples and put in its place:
        the policy's three columns or the fixed-scale offset (summed in critic order)."""
        mode = self.config.normalisation
        n = len(ro)
        terms: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        policy = np.zeros((3, n))
        offset = None
        for name, (term, scale) in raw.items():
            norm = normalise(term, admissible, mode)
            terms[name] = (term, norm)
            if isinstance(scale, str):
                policy[POLICY_WEIGHTS.index(scale)] = norm
            else:
                offset = (np.zeros(n) if offset is None else offset) + scale * norm
        # the one-period window (the constant-velocity generator's rollouts were sampled in it)
        window = ro.window if self.generator.name == "constant" else dynamic_window(self.robot, ctx.state)
        return DWAEvaluation(ctx, ro, window, admissible, clearance, terms, policy, offset, vetoes)

    def choose(self, evaluation: DWAEvaluation, weights: Weights) -> Command:
        """The command of the step under ``weights``: the selectors' choice (module docstring)."""
        if not isinstance(weights, Weights):
            raise InvalidParameterError(f"weights must be a Weights, got {type(weights).__name__}")
        g = scores(evaluation, weights)
        choice: Choice | None = None
        for sel in self.selectors:
            choice = sel.select(evaluation, g, choice)
        if choice is None:
            choice = self._stop.select(evaluation, g, None)
            assert choice is not None  # stop always chooses
        return choice.command

    def step(self, state: RobotState, waypoint_xy_m, grid: GridMap, obstacles: ObstacleSnapshot | None,
             weights: Weights) -> Command:
        """``choose(evaluate(context(...)), weights)``: one step with fixed weights."""
        return self.choose(self.evaluate(self.context(state, waypoint_xy_m, grid, obstacles)), weights)

    def step_with_policy(self, ctx: StepContext, policy: WeightPolicy,
                         density: float | None = None) -> tuple[Command, Weights, DWAEvaluation]:
        """One control step with a weight policy: evaluate, ask the policy, choose."""
        ev = self.evaluate(ctx)
        wts = policy.weights(policy_context(ev, density))
        return self.choose(ev, wts), wts, ev


def scores(evaluation: DWAEvaluation, weights: Weights) -> np.ndarray:
    """``G`` of every sample; ``-inf`` where inadmissible."""
    t = evaluation.policy_terms
    g = weights.alpha * t[0] + weights.beta * t[1] + weights.gamma * t[2]
    if evaluation.offset is not None:
        g = g + evaluation.offset
    return np.where(evaluation.admissible, g, -np.inf)


def score_matrix(evaluation: DWAEvaluation, weight_rows: np.ndarray) -> np.ndarray:
    """``G`` for many weight vectors at once: ``(p, 3) -> (p, n)``; ``-inf`` where inadmissible."""
    g = np.asarray(weight_rows, dtype=np.float64) @ evaluation.terms_norm.T
    if evaluation.offset is not None:
        g = g + evaluation.offset[None, :]
    return np.where(evaluation.admissible[None, :], g, -np.inf)


def best_index(evaluation: DWAEvaluation, weights: Weights) -> int:
    """Index of the best admissible sample, or -1 if none is admissible."""
    if not isinstance(weights, Weights):
        raise InvalidParameterError(f"weights must be a Weights, got {type(weights).__name__}")
    if not evaluation.any_admissible:
        return -1
    return int(np.argmax(scores(evaluation, weights)))


__all__ = ["DWA", "DWAConfig", "DWAEvaluation", "MoverPrediction", "PolicyContext", "StepContext",
           "best_index", "normalise", "policy_context", "score_matrix", "scores"]
