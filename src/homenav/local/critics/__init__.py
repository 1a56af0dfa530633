"""DWA critics, one module each, chosen by name (:data:`CRITICS`; the interface: :mod:`.base`).

Constraints (they veto rollouts): ``collision``, ``braking``, ``terminal-brake``, ``mover-lanes``.
The paper's terms, weighed by the weight policy: ``heading`` (alpha), ``clearance`` (beta),
``velocity`` (gamma). Terms with a fixed scale: ``progress``, ``path-distance``, ``costmap``,
``movers``, ``oscillation``, ``keep-right``. Which of them a DWA uses, with which scale and
parameters, is data: :mod:`homenav.local.pipelines`.
"""

from __future__ import annotations

from homenav.local.critics.base import CRITICS, POLICY_WEIGHTS, Critic, Veto, make_critic, register_critic

__all__ = ["CRITICS", "POLICY_WEIGHTS", "Critic", "Veto", "make_critic", "register_critic"]
