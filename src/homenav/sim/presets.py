"""The named navigation configurations: ``paper`` and ``default``.

* ``paper`` -- the paper's method as SPEC settles it: adaptive JPS, look-ahead waypoints, the DWA
  with the paper's three critics weighed by the policy, and only the departures it needs to run at
  all (the five DWA readings of the ``paper`` pipeline, :mod:`homenav.local.pipelines`). The
  reproduction of the paper's tables runs this.
* ``default`` -- everything that makes the robot arrive: the paper's method plus the ``default``
  DWA pipeline (path, costmap, movers and oscillation critics, ramped rollouts judged up to the
  goal, rollouts that can still stop clear of walls and of the movers' lanes after their horizon,
  a clearance term capped at the route's own room), the rotation shim, the recovery behaviours,
  mover lanes learned from their tracks and routes kept off the inscribed cells, chosen by the
  navigation benchmark (docs/navigation.md).

A configuration fills the DWA and navigator parameters that a scenario's ``dwa_params`` /
``navigator_params`` leave unset (the scenario's own values win).
"""

from __future__ import annotations

import dataclasses
import math

from homenav.errors import unknown_name

#: per configuration: ``dwa`` (the DWA pipeline, :mod:`homenav.local.pipelines`, and DWAConfig
#: fields), ``navigator`` (NavigatorConfig fields) and ``strategy`` (per waypoint-strategy name, its
#: parameters)
PRESETS: dict[str, dict] = {
    "paper": {"dwa": {"pipeline": "paper"}, "navigator": {}},
    # candidate "K" of benchmarks/nav_study.py (docs/navigation.md): "F", chosen on the training
    # set, plus rollouts judged up to the goal (faster on training, no loss), routes planned off
    # the inscribed cells where a route allows (Nav2's rule; neutral on training) -- together "H",
    # the second round's -- and the third round's rollouts that must leave a stop clear of walls
    # and the clearance term capped at what the route keeps (narrow passages; no loss on training)
    "default": {
        "dwa": {"pipeline": "default"},
        "navigator": {
            "guide": True,
            "rotate_threshold_rad": math.radians(60.0),
            "recovery": True,
            "refine_tube_m": 1.0,
            "prediction": "lane",
            "plan_margins_m": (0.01,),
        },
        "strategy": {"look-ahead": {"los_margin_m": 0.1}},
    },
}
CONFIG_NAMES = tuple(PRESETS)


def apply_config(scenario, name: str):
    """``scenario`` set to run configuration ``name``."""
    if name not in PRESETS:
        raise unknown_name("configuration", name, CONFIG_NAMES)
    return dataclasses.replace(scenario, config=name)
