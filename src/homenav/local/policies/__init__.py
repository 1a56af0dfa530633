"""Weight policies: plain objects with ``weights(ctx: PolicyContext) -> Weights``, chosen by name.

``fixed`` (SPEC section 4), ``fuzzy`` (section 5), ``pso`` (section 6: online PSO each step by default;
``mode="offline"`` tunes fixed weights once on training seeds disjoint from the required ``eval_seeds``).
``make_policy(name, **params)`` builds one; an unknown name raises listing the valid ones.
"""

from __future__ import annotations

from homenav.local.policies.base import WeightPolicy
from homenav.local.policies.fixed import FixedPolicy, default_weights
from homenav.registry import Registry

#: the weight policies by name (fuzzy and pso are imported on first use)
POLICIES: Registry[WeightPolicy] = Registry("weight policy")
POLICIES.register("fixed", FixedPolicy)
POLICIES.register("fuzzy", "homenav.local.policies.fuzzy:FuzzyPolicy")
POLICIES.register("pso", "homenav.local.policies.pso:PSOPolicy")
POLICY_NAMES = POLICIES.names


def make_policy(name: str, **params) -> WeightPolicy:
    """The weight policy called ``name`` (one of :data:`POLICY_NAMES`) built with ``params``.

    Raises
    ------
    homenav.errors.InvalidParameterError
        An unknown name or parameter (the message lists the valid ones).

    Examples
    --------
    >>> make_policy("fixed").name
    'fixed'
    """
    return POLICIES.make(name, **params)


__all__ = ["POLICIES", "POLICY_NAMES", "FixedPolicy", "default_weights", "make_policy"]
