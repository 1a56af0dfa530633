"""Weight policies: plain objects with ``weights(ctx: PolicyContext) -> Weights``, chosen by name.

``fixed`` (SPEC section 4), ``fuzzy`` (section 5), ``pso`` (section 6: online PSO each step by default;
``mode="offline"`` tunes fixed weights once on training seeds disjoint from the required ``eval_seeds``).
``make_policy(name, **params)`` builds one; an unknown name raises listing the valid ones.
"""

from __future__ import annotations

import inspect

from homenav.errors import InvalidParameterError, unknown_name
from homenav.local.policies.fixed import FixedPolicy, default_weights

POLICY_NAMES = ("fixed", "fuzzy", "pso")


def _factory(name: str):
    if name == "fixed":
        return FixedPolicy
    if name == "fuzzy":
        from homenav.local.policies.fuzzy import FuzzyPolicy

        return FuzzyPolicy
    from homenav.local.policies.pso import PSOPolicy

    return PSOPolicy


def make_policy(name: str, **params):
    """The weight policy called ``name`` (one of :data:`POLICY_NAMES`) built with ``params``."""
    if name not in POLICY_NAMES:
        raise unknown_name("weight policy", name, POLICY_NAMES)
    cls = _factory(name)
    sig = inspect.signature(cls.__init__)
    bad = [k for k in params if k not in sig.parameters or k == "self"]
    if bad:
        valid = [p for p in sig.parameters if p != "self"]
        raise InvalidParameterError(
            f"weight policy '{name}' has no parameter {', '.join(map(repr, bad))}; valid: {', '.join(valid)}"
        )
    return cls(**params)


__all__ = ["POLICY_NAMES", "FixedPolicy", "default_weights", "make_policy"]
