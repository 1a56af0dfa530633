"""The two compiled paths of the search kernels: numba's JIT and the ahead-of-time built module.

Both run the same source (:mod:`homenav.search.kernels`); these tests demand the same outputs from
both on random queries (single queries and batches), and that a planning process on the AOT path
imports neither numba nor llvmlite. The module is built by ``pip install`` (or on first use: about
20 s, then it is cached per source, numba, numpy and Python); one slow test builds it again as
pip's build environment does, with neither scipy nor yaml importable, on one interpreter.
"""

from __future__ import annotations

import importlib.util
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


def _batch(mod, occ, starts, goals, cc, mode, prune, shortcut, alpha):
    ws = core.Workspace(GridMap(occ, 1.0))
    ws.stops(cc)
    ws.heap = np.zeros(20 * ws.n + 20, dtype=np.uint8)  # never full
    cfg = core.config(mode[0], mode[1], cc, True, prune, False, 1.0, alpha, 5, "occupied", clock=False,
                      shortcut=shortcut, keep=False)
    nq = len(starts)
    out_i = np.zeros((nq, 6), dtype=np.int64)
    out_f = np.zeros(nq, dtype=np.float64)
    chain = np.empty((nq * (ws.n + 2), 2), dtype=np.int64)  # never full
    k = mod.batch_kernel(ws.mem, cfg, starts, goals, out_i, out_f, chain)
    used = int(out_i[:k, 5].sum())
    return k, out_i, out_f, chain[:used].copy()


@SETTINGS
@given(queries(25), st.integers(1, 8), st.integers(0, 2**32 - 1),
       st.sampled_from([(1, 1), (1, 3), (0, 1), (0, 2)]), st.booleans(), st.booleans(), st.booleans(),
       st.floats(0.0, 0.4142))
def test_aot_and_jit_batches_agree(built, q, nq, seed, mode, cc, prune, shortcut, alpha):
    """``batch_kernel`` calls the plain or the generic search (corner cutting picks the generic one);
    in the built module those calls go to the exported searches' compiled code (see
    homenav.search.aot): every output of a batch is the JIT's."""
    occ = q[0]
    free = np.argwhere(~occ)
    rng = np.random.default_rng(seed)
    starts = np.ascontiguousarray(free[rng.integers(0, len(free), nq)], dtype=np.int64)
    goals = np.ascontiguousarray(free[rng.integers(0, len(free), nq)], dtype=np.int64)
    a = _batch(built, occ, starts, goals, cc, mode, prune, shortcut, alpha)
    b = _batch(jit, occ, starts, goals, cc, mode, prune, shortcut, alpha)
    assert a[0] == b[0] == nq
    for x, y in zip(a[1:], b[1:], strict=True):
        assert np.array_equal(x, y)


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


@pytest.mark.slow
def test_a_build_where_only_numba_is_installed_on_one_interpreter(tmp_path):
    """What pip's build environment does (the script run with neither scipy, yaml, matplotlib,
    Pillow nor tqdm importable), with ``--jobs 1`` (every compilation in the one interpreter, as
    on one CPU or when the helper fails): the module answers as the JIT kernels, and the build
    leaves nothing but the module."""
    block = tmp_path / "block"
    for name in ("scipy", "yaml", "matplotlib", "PIL", "tqdm"):
        (block / name).mkdir(parents=True)
        (block / name / "__init__.py").write_text(f"raise ImportError('{name} is blocked here')\n")
    env = {k: v for k, v in os.environ.items() if k not in ("HOMENAV_JIT", "NUMBA_CACHE_DIR")}
    env["PYTHONPATH"] = str(block)
    kernels_dir = tmp_path / "kernels"
    kernels_dir.mkdir()
    target = kernels_dir / "module"
    proc = subprocess.run([sys.executable, aot.__file__, "--jobs", "1", str(target)], env=env,
                          capture_output=True, text=True, timeout=900, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(os.listdir(kernels_dir)) == ["module"]  # no build folder, no numba cache left
    (so,) = os.listdir(target)
    assert so.startswith(aot.MODULE)
    spec = importlib.util.spec_from_file_location(aot.MODULE, target / so)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rng = np.random.default_rng(7)
    for cc, mode in ((False, (1, 3)), (True, (1, 1)), (False, (0, 1))):
        occ = rng.random((20, 24)) < 0.25
        free = np.argwhere(~occ)
        ws = core.Workspace(GridMap(occ, 1.0))
        ws.stops(cc)
        cfg = core.config(mode[0], mode[1], cc, True, False, False, 1.0, 0.25, 5, "occupied")
        for _ in range(20):
            s, t = (tuple(int(v) for v in free[i]) for i in rng.integers(0, len(free), 2))
            for kernel in ("search_kernel", "search_plain") if not cc else ("search_kernel",):
                assert _same(_run(mod, ws, cfg, s, t, kernel), _run(jit, ws, cfg, s, t, kernel))
        starts = np.ascontiguousarray(free[rng.integers(0, len(free), 30)], dtype=np.int64)
        goals = np.ascontiguousarray(free[rng.integers(0, len(free), 30)], dtype=np.int64)
        a = _batch(mod, occ, starts, goals, cc, mode, False, False, 0.25)
        b = _batch(jit, occ, starts, goals, cc, mode, False, False, 0.25)
        assert a[0] == b[0] == 30 and all(np.array_equal(x, y) for x, y in zip(a[1:], b[1:], strict=True))


def _same(a, b) -> bool:
    return a[0] == b[0] and (a[1] is None) == (b[1] is None) and (a[1] is None or np.array_equal(a[1], b[1]))
