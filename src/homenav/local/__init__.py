"""Local layer: the robot, the Dynamic Window Approach (generator, critics, selectors), its weight policies.

The main names, loaded on first use (importing this package loads none of the compiled kernels)::

    from homenav.local import DWA, DWAConfig, RobotConfig, RobotState, make_policy, policy_context
    dwa = DWA(DWAConfig(), RobotConfig(), pipeline="paper")
    ev = dwa.evaluate(dwa.context(RobotState(0.5, 0.5, 0.0), (2.0, 0.5), grid))
    command = dwa.choose(ev, make_policy("fuzzy").weights(policy_context(ev)))

>>> from homenav.local import POLICY_NAMES, Weights
>>> POLICY_NAMES, Weights.normalised(1, 1, 2).gamma
(('fixed', 'fuzzy', 'pso'), 0.5)
"""

from __future__ import annotations

import importlib

TYPE_CHECKING = False
if TYPE_CHECKING:  # pragma: no cover
    from typing import Any

_LAZY = {
    "DWA": "homenav.local.dwa",
    "DWAConfig": "homenav.local.config",
    "DWAEvaluation": "homenav.local.evaluation",
    "DWAPipeline": "homenav.local.pipelines",
    "PIPELINES": "homenav.local.pipelines",
    "StepContext": "homenav.local.context",
    "policy_context": "homenav.local.policies.base",
    "RobotConfig": "homenav.local.robot",
    "RobotState": "homenav.local.robot",
    "Command": "homenav.local.types",
    "ObstacleSnapshot": "homenav.local.types",
    "PolicyContext": "homenav.local.policies.base",
    "Weights": "homenav.local.types",
    "POLICIES": "homenav.local.policies",
    "POLICY_NAMES": "homenav.local.policies",
    "make_policy": "homenav.local.policies",
    "CRITICS": "homenav.local.critics",
    "make_critic": "homenav.local.critics",
    "register_critic": "homenav.local.critics",
    "paper_controller": "homenav.local.fuzzy",
}
__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'homenav.local' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
