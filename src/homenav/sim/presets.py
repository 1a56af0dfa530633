"""The named navigation configurations: ``paper`` and ``default``.

* ``paper`` -- the paper's method as SPEC settles it, with only the departures it needs to run at
  all (the five DWA readings of :mod:`homenav.local.dwa`, each documented there).
* ``default`` -- everything that makes the robot arrive (documented in docs/navigation.md).

A configuration fills the navigation-stack fields of a :class:`~homenav.sim.scenario.Scenario`
that the scenario left at their defaults; a field the scenario sets explicitly wins.
"""

from __future__ import annotations

import dataclasses

from homenav.errors import unknown_name

#: scenario field overrides of each configuration
PRESETS: dict[str, dict] = {
    "paper": {},
    "default": {},
}
CONFIG_NAMES = tuple(PRESETS)


def apply_config(scenario, name: str):
    """``scenario`` with configuration ``name`` applied (see the module docstring)."""
    if name not in PRESETS:
        raise unknown_name("configuration", name, CONFIG_NAMES)
    return dataclasses.replace(scenario, **PRESETS[name])
