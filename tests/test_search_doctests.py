"""The examples in the search package's docstrings run (doctest)."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["homenav.search", "homenav.search.core", "homenav.search.result", "homenav.search.jps",
           "homenav.search.adaptive_jps", "homenav.search.astar", "homenav.search.dijkstra",
           "homenav.search.weighted_astar", "homenav.search.reference"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
