"""homenav as a Gymnasium environment (optional extra: ``pip install 'homenav[gym]'``).

Importing this package registers ``homenav/HomeNav-v0``:

>>> import gymnasium
>>> import homenav.gym
>>> env = gymnasium.make("homenav/HomeNav-v0", map="home", obstacles=2, action="discrete")
>>> env.action_space
Discrete(231)

(``gymnasium.make("homenav.gym:homenav/HomeNav-v0")`` imports it on the way.)

The environment (:class:`HomeNavEnv`), its observation and actions
(:mod:`homenav.gym.observation`), the expert (:class:`ExpertPolicy`, homenav's navigator) and
:class:`PolicyController`, which runs a policy of the environment's observations inside
homenav's own episodes, so that the navigation benchmark (:mod:`homenav.experiments.evaluate`)
compares it with the expert on the same tasks::

    from homenav.experiments.evaluate import run_tasks, summarise
    from homenav.tasks.maps import expand_maps
    from homenav.tasks.task import build_tasks
    tasks = build_tasks(expand_maps(["layouts:20"]), 1, 0, ["paper"], ["fuzzy"], movers=2,
                        time_limit_s=None)
    expert = run_tasks(tasks)                                     # the paper's fuzzy DWA
    learned = run_tasks(tasks, controller=PolicyController(my_policy, name="ppo"))
    print(summarise(expert + learned))                            # one row per policy
"""

from __future__ import annotations

from homenav.extras import require

require("gymnasium", "gym", "homenav.gym")

import gymnasium  # noqa: E402

from homenav.gym.controller import PolicyController  # noqa: E402
from homenav.gym.env import ExpertPolicy, HomeNavEnv, RewardConfig, expert_action  # noqa: E402
from homenav.gym.observation import ActionMap, ObservationConfig, Observer  # noqa: E402

ENV_ID = "homenav/HomeNav-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="homenav.gym.env:HomeNavEnv")

__all__ = ["ENV_ID", "ActionMap", "ExpertPolicy", "HomeNavEnv", "ObservationConfig", "Observer",
           "PolicyController", "RewardConfig", "expert_action"]
