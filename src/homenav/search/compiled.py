"""The search's compiled kernels, loaded once: the ahead-of-time built module or numba's JIT.

:func:`kernels` returns the module :mod:`homenav.search.core` and :mod:`homenav.search.result` run
their searches and path expansions with (its own module, so neither imports the other for it).
"""

from __future__ import annotations

_kern: list = [None]


def kernels():
    """The compiled kernels: the ahead-of-time built module (:mod:`homenav.search.aot`, built on
    first use), or numba's JIT (:mod:`homenav.search.kernels`) with ``HOMENAV_JIT=1`` or when the
    module cannot be built or loaded."""
    mod = _kern[0]
    if mod is None:
        import os

        if os.environ.get("HOMENAV_JIT", "") != "1":
            from homenav.search import aot

            mod = aot.ensure()
        if mod is None:
            from homenav.search import kernels as mod
        _kern[0] = mod
    return mod
