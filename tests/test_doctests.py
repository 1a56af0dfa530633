"""Every example in every homenav module's docstrings runs (doctest), optional extras included
where installed."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import homenav

#: modules that need an optional extra: the package it needs
OPTIONAL = {"homenav.gym": "gymnasium", "homenav.rosbag": "rosbags"}
MODULES = sorted(m.name for m in pkgutil.walk_packages(homenav.__path__, "homenav.")
                 if not m.name.endswith("__main__"))


def test_every_module_is_found():
    # a sanity check on the walk: the layers and their algorithm modules are all there
    assert {"homenav.search.cost_to_go", "homenav.maps.distance", "homenav.experiments.evaluate",
            "homenav.local.critics.path_distance", "homenav.sim.navigator"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    for prefix, extra in OPTIONAL.items():
        if name == prefix or name.startswith(prefix + "."):
            pytest.importorskip(extra, reason=f"{name} needs {extra} (an optional extra)")
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
