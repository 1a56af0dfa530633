"""The paper's fuzzy weight controller (Li et al. 2026, §2.4, Figure 3, Table 2; SPEC §5).

Inputs: ``e`` = heading deviation to the waypoint on [0, π] rad; ``d`` = distance to the nearest
obstacle on [0, 3] m. Outputs: the DWA weights ``alpha`` (heading), ``beta`` (clearance) and
``gamma`` (velocity), each on [0, 1]. All sets are triangles (a, b, c)::

    e:  S (0, 0, π/3)     M (π/6, π/2, 5π/6)   L (2π/3, π, π)
    d:  N (0, 0, 1.8)     M (0.8, 1.5, 2.2)    F (1.8, 3, 3)
    α, β, γ:  S (0, 0, 0.4)   M (0.2, 0.5, 0.8)   L (0.6, 1, 1)

Rules (e, d) -> (α, β, γ), Table 2::

    (S,N)->(M,L,S)  (S,M)->(M,M,M)  (S,F)->(S,S,L)
    (M,N)->(M,L,S)  (M,M)->(M,M,M)  (M,F)->(M,S,L)
    (L,N)->(L,L,S)  (L,M)->(L,M,M)  (L,F)->(L,S,L)

Mamdani min/min/max with centroid defuzzification (:mod:`homenav.local.fuzzy.engine`); the raw
centroids are normalised to sum 1 before the DWA uses them (:func:`normalise`). Inputs outside
the universes are clipped (a heading error above π is treated as π, a distance above 3 m, or
infinite, as 3 m); NaN is refused.

Complexity: one call is 9 rules plus, per output, O(log resolution) searches and a pass over the
samples where two sets overlap (about 40 % of them); see the engine.

Robustness (Table 7): :func:`perturbed_controller` moves every vertex by a uniform ±10 %; see
its docstring for exactly what that means here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import cast

import numpy as np

from homenav.errors import InvalidParameterError, check_finite, unknown_name
from homenav.local.fuzzy.engine import DEFAULT_RESOLUTION, MamdaniController, Rule, Triangle, Variable
from homenav.local.types import Weights

__all__ = [
    "HEADING_SETS",
    "DISTANCE_SETS",
    "WEIGHT_SETS",
    "RULE_TABLE",
    "HEADING_RANGE_RAD",
    "DISTANCE_RANGE_M",
    "FuzzyController",
    "paper_controller",
    "perturbed_controller",
    "normalise",
    "normalise_many",
]

PI = math.pi
#: universe of the heading deviation e (rad)
HEADING_RANGE_RAD = (0.0, PI)
#: universe of the obstacle distance d (m)
DISTANCE_RANGE_M = (0.0, 3.0)
#: the universe of each weight
WEIGHT_RANGE = (0.0, 1.0)

HEADING_SETS = {"S": (0.0, 0.0, PI / 3), "M": (PI / 6, PI / 2, 5 * PI / 6), "L": (2 * PI / 3, PI, PI)}
DISTANCE_SETS = {"N": (0.0, 0.0, 1.8), "M": (0.8, 1.5, 2.2), "F": (1.8, 3.0, 3.0)}
WEIGHT_SETS = {"S": (0.0, 0.0, 0.4), "M": (0.2, 0.5, 0.8), "L": (0.6, 1.0, 1.0)}

#: Table 2: (e set, d set) -> (alpha set, beta set, gamma set)
RULE_TABLE = {
    ("S", "N"): ("M", "L", "S"),
    ("S", "M"): ("M", "M", "M"),
    ("S", "F"): ("S", "S", "L"),
    ("M", "N"): ("M", "L", "S"),
    ("M", "M"): ("M", "M", "M"),
    ("M", "F"): ("M", "S", "L"),
    ("L", "N"): ("L", "L", "S"),
    ("L", "M"): ("L", "M", "M"),
    ("L", "F"): ("L", "S", "L"),
}

INPUT_NAMES = ("e", "d")
OUTPUT_NAMES = ("alpha", "beta", "gamma")


def _variable(name: str, rng: tuple[float, float], sets: dict[str, tuple[float, float, float]]) -> Variable:
    return Variable(name, rng[0], rng[1], tuple((k, Triangle(*v)) for k, v in sets.items()))


def _rules() -> tuple[Rule, ...]:
    return tuple(
        Rule((("e", e), ("d", d)), tuple(zip(OUTPUT_NAMES, outs, strict=True)))
        for (e, d), outs in RULE_TABLE.items()
    )


def paper_variables() -> tuple[Variable, ...]:
    """The five variables ``e, d, alpha, beta, gamma`` with the paper's sets."""
    return (
        _variable("e", HEADING_RANGE_RAD, HEADING_SETS),
        _variable("d", DISTANCE_RANGE_M, DISTANCE_SETS),
        *(_variable(n, WEIGHT_RANGE, WEIGHT_SETS) for n in OUTPUT_NAMES),
    )


def normalise(alpha: float, beta: float, gamma: float) -> Weights:
    """Raw centroids -> :class:`~homenav.local.types.Weights` summing to 1 (proportional)."""
    return Weights.normalised(alpha, beta, gamma)


def normalise_many(raw: np.ndarray) -> np.ndarray:
    """(n, 3) raw centroids -> (n, 3) rows summing to 1. Raw centroids are > 0, so this is safe."""
    raw = np.asarray(raw, dtype=np.float64)
    s = raw.sum(axis=1, keepdims=True)
    if raw.ndim != 2 or raw.shape[1] != 3 or np.any(~(s > 0)) or np.any(raw < 0):
        raise InvalidParameterError(
            "normalise_many needs an (n, 3) array of non-negative rows with positive sums"
        )
    return raw / s


@dataclass(frozen=True, eq=False)
class FuzzyController:
    """The paper's two-input, three-output controller (or a perturbed copy of it).

    Attributes:
        name: ``"paper"`` or a description of the perturbation.
        engine: the underlying :class:`~homenav.local.fuzzy.engine.MamdaniController`
            (inputs ``e``, ``d``; outputs ``alpha``, ``beta``, ``gamma``).
    """

    name: str
    engine: MamdaniController

    @property
    def resolution(self) -> int:
        return self.engine.resolution

    def infer(self, heading_rad: float, distance_m: float) -> tuple[float, float, float]:
        """Raw centroids (alpha, beta, gamma), each in [0, 1]; not normalised.

        ``heading_rad`` is the heading deviation e (clipped to [0, π]), ``distance_m`` the distance
        to the nearest obstacle d (clipped to [0, 3]); NaN raises InvalidParameterError.
        """
        # the engine has the outputs alpha, beta, gamma (the paper's controller or a perturbed copy)
        return cast("tuple[float, float, float]", self.engine.infer(heading_rad, distance_m))

    def infer_many(self, heading_rad, distance_m) -> np.ndarray:
        """Raw centroids for arrays of inputs (broadcast, flattened) -> (n, 3)."""
        return self.engine.infer_many(heading_rad, distance_m)

    def weights(self, heading_rad: float, distance_m: float) -> Weights:
        """The normalised weights for one input: :func:`normalise` of :meth:`infer`."""
        return normalise(*self.infer(heading_rad, distance_m))

    def weights_many(self, heading_rad, distance_m) -> np.ndarray:
        """Normalised weights for arrays of inputs -> (n, 3), rows summing to 1."""
        return normalise_many(self.infer_many(heading_rad, distance_m))

    def variable(self, name: str) -> Variable:
        """One of ``e, d, alpha, beta, gamma``."""
        for v in self.engine.inputs + self.engine.outputs:
            if v.name == name:
                return v
        raise unknown_name("variable", name, INPUT_NAMES + OUTPUT_NAMES)


def _check_resolution(resolution) -> int:
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or resolution < 2:
        raise InvalidParameterError(f"resolution must be an integer >= 2, got {resolution!r}")
    return int(resolution)


@lru_cache(maxsize=8)
def _paper_controller(resolution: int) -> FuzzyController:
    e, d, *outs = paper_variables()
    return FuzzyController("paper", MamdaniController((e, d), outs, _rules(), resolution=resolution))


def paper_controller(resolution: int = DEFAULT_RESOLUTION) -> FuzzyController:
    """The paper's controller (SPEC §5) with each output sampled at ``resolution`` points.

    Controllers are immutable, so the same object is returned for the same resolution.
    """
    return _paper_controller(_check_resolution(resolution))


def _perturb_variable(var: Variable, rng: np.random.Generator, fraction: float) -> Variable:
    new_sets = []
    for label, ms in var.sets:
        verts = np.asarray(ms.vertices, dtype=np.float64)
        u = rng.uniform(-fraction, fraction, size=verts.size)
        on_edge = (verts == var.lo) | (verts == var.hi)
        moved = var.lo + (verts - var.lo) * (1.0 + u)
        moved = np.where(on_edge, verts, np.clip(moved, var.lo, var.hi))
        new_sets.append((label, ms.with_vertices(np.sort(moved))))
    return Variable(var.name, var.lo, var.hi, tuple(new_sets), var.empty_value)


def perturbed_controller(seed: int, fraction: float = 0.10,
                         resolution: int = DEFAULT_RESOLUTION) -> FuzzyController:
    """The paper's controller with every membership vertex perturbed (Table 7's robustness test).

    Each vertex ``v`` of every set of every variable (inputs and outputs, each output
    independently) becomes ``lo + (v - lo)·(1 + u)``, ``u ~ U(-fraction, fraction)``: a uniform
    ±``fraction`` change *relative to the vertex's value* (all universes here start at 0, so it is
    simply ``v·(1 + u)``). Then it is clipped into the universe and each set's vertices are sorted
    so that ``a <= b <= c``.

    Vertices lying on a universe boundary stay there (at 0 they cannot move under a relative
    change anyway; at the top — π, 3 m, 1 — the same rule is kept for symmetry). They are the
    shoulders of S/N and L/F: moving one inward would leave the universe's edge with no set at all,
    so at e = 0 or d = 3 m no rule would fire, which is not a perturbation of the paper's
    controller but a different, broken one.

    The random numbers are drawn in a fixed order (variables e, d, alpha, beta, gamma; their sets in
    order; three per set, boundary vertices included), so the same ``seed`` and ``fraction`` always
    give the same controller.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InvalidParameterError(f"seed must be an integer, got {seed!r}")
    fraction = check_finite("fraction", fraction) + 0.0  # -0.0 as 0.0: uniform(0, -0.0) is refused
    if not 0.0 <= fraction < 1.0:
        raise InvalidParameterError(f"fraction must be in [0, 1), got {fraction!r}")
    resolution = _check_resolution(resolution)
    rng = np.random.default_rng(seed)
    e, d, *outs = (_perturb_variable(v, rng, fraction) for v in paper_variables())
    engine = MamdaniController((e, d), outs, _rules(), resolution=resolution)
    return FuzzyController(f"perturbed(seed={seed}, fraction={fraction:g})", engine)
