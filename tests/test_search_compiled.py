"""The two compiled paths of the search kernels: numba's JIT and the ahead-of-time built module.

Both run the same source (:mod:`homenav.search.kernels`); these tests demand the same outputs from
both on random queries, and that a planning process on the AOT path imports neither numba nor
llvmlite. The build takes tens of seconds the first time (then it is cached per source and numba).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from homenav.maps.grid import GridMap
from homenav.search import aot, core
from homenav.search import kernels as jit
from search_helpers import queries

SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def built():
    mod = aot.ensure()
    if mod is None:
        pytest.fail("the ahead-of-time kernel module could not be built (needs numba.pycc and a C compiler)")
    return mod


def _run(mod, ws, cfg, s, t, kernel="search_kernel"):
    ws.heap = np.zeros(20 * ws.n + 20, dtype=np.uint8)  # never full: one run per query
    out = getattr(mod, kernel)(ws.mem, cfg.ctypes.data, 0, s[0], s[1], t[0], t[1])
    if out[0] != 1:
        return out[:6] + out[8:], None
    # the chain the kernel appended to the arena (jump points, or every path cell)
    m = out[8] if cfg[0] else out[4] + out[5] + 1
    chain = ws.arena[out[6]: out[6] + m].copy()
    return out[:6] + out[8:], chain


@SETTINGS
@given(queries(25), st.sampled_from([(1, 1), (1, 3), (0, 1), (0, 0), (0, 2)]), st.booleans(), st.booleans(),
       st.floats(0.0, 0.4142), st.sampled_from([3, 5, 7]), st.booleans(), st.booleans())
def test_aot_and_jit_kernels_agree(built, q, mode, cc, prune, alpha, window, ignore, shortcut):
    occ, s, t = q
    grid = GridMap(occ, 1.0)
    ws = core.Workspace(grid)
    ws.stops(cc)
    cfg = core.config(mode[0], mode[1], cc, True, prune, False, 1.0, alpha, window,
                      "ignore" if ignore else "occupied", shortcut=shortcut)
    a_out, a_cells = _run(built, ws, cfg, s, t)
    b_out, b_cells = _run(jit, ws, cfg, s, t)
    assert a_out == b_out  # (status, counts, steps); the clock reading differs, of course
    assert (a_cells is None) == (b_cells is None)
    if a_cells is not None:
        assert np.array_equal(a_cells, b_cells)


@SETTINGS
@given(queries(25), st.sampled_from([(1, 1), (1, 3), (0, 1), (0, 0), (0, 2)]), st.booleans(), st.booleans(),
       st.booleans(), st.sampled_from([1.0, 1.5]), st.booleans())
def test_the_plain_kernel_equals_the_generic_one(built, q, mode, prune, shortcut, reopen, weight, on_jit):
    """``search_plain`` (compiled with corner cutting and tracing off) is the generic kernel's
    search: the same status, counts, steps and chain, on both compiled paths."""
    occ, s, t = q
    mod = jit if on_jit else built
    ws = core.Workspace(GridMap(occ, 1.0))
    ws.stops(False)
    cfg = core.config(mode[0], mode[1], False, reopen, prune, False, weight, 0.2, 5, "occupied",
                      shortcut=shortcut)
    a_out, a_cells = _run(mod, ws, cfg, s, t, "search_kernel")
    b_out, b_cells = _run(mod, ws, cfg, s, t, "search_plain")
    assert a_out == b_out
    assert (a_cells is None) == (b_cells is None)
    if a_cells is not None:
        assert np.array_equal(a_cells, b_cells)


def test_plans_run_the_plain_kernel_unless_they_trace_or_cut_corners():
    from homenav.search import make_planner

    grid = GridMap(np.zeros((12, 12), dtype=bool), 1.0)
    calls = []

    def spy(i):
        inner = core._entry[i] or core._entry_point(i)

        def run(*args):
            calls.append(core.KERNEL_NAMES[i])
            return inner(*args)
        return run

    saved = list(core._entry)
    try:
        core._entry[:] = [spy(0), spy(1)]
        make_planner("jps").plan(grid, (0, 0), (11, 7))
        make_planner("astar").plan(grid, (0, 0), (11, 7))
        make_planner("jps").plan(grid, (0, 0), (11, 7), trace=True)
        make_planner("jps", corner_cutting=True).plan(grid, (0, 0), (11, 7))
    finally:
        core._entry[:] = saved
    assert calls == ["search_plain", "search_plain", "search_kernel", "search_kernel"]


def test_a_planning_process_on_the_aot_path_loads_no_numba(built, tmp_path):
    code = (
        "import sys, json\n"
        "import numpy as np\n"
        "from homenav.maps.grid import GridMap\n"
        "from homenav.search import make_planner, core\n"
        "g = GridMap(np.zeros((50, 50), dtype=bool), 1.0)\n"
        "r = make_planner('adaptive-jps').plan(g, (0, 0), (49, 30))\n"
        "print(json.dumps([r.cost_cells, core.kernels().__name__,"
        " [m for m in ('numba', 'llvmlite') if m in sys.modules]]))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "HOMENAV_JIT"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    cost, module, loaded = json.loads(out.stdout.strip().splitlines()[-1])
    assert module == aot.MODULE and loaded == []
    assert cost == pytest.approx(30 * 2 ** 0.5 + 19)


def test_jit_on_request(tmp_path):
    code = "from homenav.search import core; print(core.kernels().__name__)"
    env = dict(os.environ, HOMENAV_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == "homenav.search.kernels"


def test_an_unusable_cache_folder_falls_back_to_jit(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code = "from homenav.search import core; print(core.kernels().__name__)"
    env = {k: v for k, v in os.environ.items() if k != "HOMENAV_JIT"}
    env["HOMENAV_KERNEL_DIR"] = str(blocker / "sub")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == "homenav.search.kernels"


@pytest.mark.parametrize("which", ["aot", "jit"])
def test_expand_chain_writes_every_cell_and_never_past_the_end(built, which):
    mod = built if which == "aot" else jit
    chain = np.array([[0, 0], [0, 3], [2, 5], [2, 5], [1, 5]], dtype=np.int64)  # E, SE, (repeat), N
    path = np.full((7, 2), -9, dtype=np.int64)
    assert mod.expand_chain(chain, path) == 7
    assert path.tolist() == [[0, 0], [0, 1], [0, 2], [0, 3], [1, 4], [2, 5], [1, 5]]
    guarded = np.full((6, 2), -9, dtype=np.int64)
    assert mod.expand_chain(chain, guarded[:5]) == -1  # 5 rows for 7 cells: refused
    assert (guarded[5] == -9).all()  # and nothing written past them
