"""Mamdani fuzzy inference (:mod:`.engine`) and the paper's weight controller (:mod:`.paper`)."""

from homenav.local.fuzzy.engine import MamdaniController, Rule, Trapezoid, Triangle, Variable, rule
from homenav.local.fuzzy.paper import (
    FuzzyController,
    normalise,
    normalise_many,
    paper_controller,
    perturbed_controller,
)

__all__ = [
    "MamdaniController",
    "Rule",
    "Trapezoid",
    "Triangle",
    "Variable",
    "rule",
    "FuzzyController",
    "normalise",
    "normalise_many",
    "paper_controller",
    "perturbed_controller",
]
