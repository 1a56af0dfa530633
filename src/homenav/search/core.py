"""The one best-first search core every global planner runs on: per-map workspace and the calls.

What it computes: a best-first (A*-family) search on an 8-connected occupancy grid, straight step
cost 1, diagonal sqrt 2, f = g + weight * h. Planners differ only in

* the successor generator: ``SUCC_NEIGHBOURS`` (the 8 neighbours) or ``SUCC_JPS`` (jump point
  search: straight and diagonal jumps with the forced-neighbour rules of the chosen diagonal rule);
* the heuristic: ``H_ZERO`` (Dijkstra), ``H_OCTILE``, ``H_EUCLIDEAN`` or ``H_ADAPTIVE``
  (h_oct * (1 + alpha * (1 - rho(n))), SPEC section 2), times ``weight``;
* whether a closed node whose g improves is reopened (``reopen``).

Diagonal rule. ``corner_cutting=False`` (default, the Moving AI / GPPC rule): a diagonal step
needs both orthogonal cells it passes to be free. ``corner_cutting=True``: a diagonal step may pass
one blocked orthogonal cell, never squeeze between two (python-pathfinding's
``if_at_most_one_obstacle``).

JPS rules (Harabor & Grastien 2011, "Online graph pruning for pathfinding on grid maps"; the
no-corner-cutting variant of Harabor & Grastien 2014, "Improving jump point search"). Without
corner cutting a straight jump stops at cell b (entered from a) when a side cell of a is blocked
and the same side of b is free (then the side and the forward-side diagonal are forced
successors); a diagonal step is legal only when both orthogonal cells are free, and a diagonal
jump stops where either of its two straight sub-jumps (vertical first) finds a jump point. With
corner cutting the classic 2011 rules apply (forced neighbours ahead of a blocked side cell). A
node's successor directions are its natural and forced ones, tried in a fixed order: from the
start the order of ``DIRS``; after a straight arrival forward, then per side (the perpendicular
(u_r, u_c) = (d_c, d_r) first) the side and the forward-side diagonal; after a diagonal arrival
vertical, horizontal, diagonal (then the corner-cutting forced diagonals). Its direction of
arrival is diagonal when the step from its parent is, else the step's dominant axis.

Two refinements, both off by default and on with ``prune=True`` (JPS "B+P", as warthog's
``jps2``; the default keeps classic JPS's jump points, which the coordination layer uses); the
second alone with ``goal_shortcut=True`` (the rules of warthog's online ``jps``):

* intermediate pruning (JPS "B+P"): a diagonal jump does not stop at a cell whose straight
  sub-jump finds a jump point; that jump point becomes a successor of the expanded node directly
  (reached by the diagonal run then the straight one) and the diagonal run goes on until it is
  blocked. The turning cell is not a search node, but it is listed among the result's
  ``jump_points``, so every segment between two of them is still straight or diagonal.
  ``prune=False`` stops at the diagonal cell (classic JPS).
* goal shortcut: when the goal lies in one of a node's successor directions and the
  diagonal-then-straight run to it is clear, the goal is the node's only successor (no path
  through the node is shorter than g + Octile distance, so the others cannot improve on it).

Tie-breaking (so the plain-Python reference reproduces expansions exactly): the open list pops the
least (f, -g, node id) - lowest f, then highest g, then lowest (row, col). A node's parent only
changes on a strict improvement of g; successors are generated in the fixed direction order. g is
kept as its two step counts (straight, diagonal) and its float is always ``straight + diagonal *
sqrt 2``; with the Octile heuristic at weight 1, f is the same expression of the counts of g plus
those of h. Equal costs are then equal floats (sqrt 2 is irrational, so equal cost means equal
counts): every node of an optimal route has the same f, and the tie on larger g leads the search
along one of them. (Summing g as floats made those f values differ in their last bits, and the
search expanded up to twice the nodes, e.g. on random512-10-0.)

Workspace (:class:`Workspace`, per map and per thread, cached on the GridMap: a query writes its
search tree into the workspace, so two threads sharing one -- a Dask worker's threads planning on
the same cached map -- would corrupt each other's searches; each thread gets its own): one byte
buffer (:mod:`homenav.search.kernels` gives the layout) with g (two int32 step counts), parent
(int32) and a generation stamp (uint16) per padded cell, the row and column bit sets of the free
cells and the four stop bit sets of the diagonal rule in use (block-based jumps, 64 cells per
word), about 14.9 bytes per cell at 512 x 512. The adaptive factor
1 + alpha (1 - rho) is computed for each generated node by counting the free bits of its window (no
per-cell table). The open list is a binary heap with lazy deletion in a second buffer (20 bytes per
entry) that doubles when a query fills it. A query bumps the generation instead of clearing the
arrays, so repeated queries cost no O(rows x cols) reset. A third buffer, the chain arena, takes
the chain of every found ``plan()`` query (its jump points; for the 8-neighbour planners every path
cell), appended by the kernel as it counts the path's steps; a full arena is replaced by a new one,
which the old one's results keep alive.

Results. ``plan()`` runs the kernel and returns a :class:`PlanResult` whose ``path`` and
``jump_points`` are built on first access from its chain in the arena, which no later query
touches: a result costs the same whether it is kept or dropped, and stays valid. If the previous
result is held by nobody but the workspace, the next query reuses the object for its own result
(nobody can see the difference; it saves ``plan()`` a third of its Python). The batch call
:func:`search_many` runs many queries in one compiled loop and returns arrays
(:class:`~homenav.search.result.PlanBatch`), at most :data:`MAX_BATCH` per call.

Compiled paths. The kernels are numba functions (:mod:`homenav.search.kernels`); by default they
run from a module built ahead of time from that source (:mod:`homenav.search.aot`: no numba in the
planning process), else through numba's JIT (``HOMENAV_JIT=1``). :func:`kernels` returns the one
in use.

Tracing. With ``trace`` the kernel also sets, in two preallocated padded masks, every node it
expands and every cell its successor generator touches (for JPS: each cell a jump scan passes,
including the blocked cell it stops at); untraced searches only test the flag.

Complexity: O(E log V) for the neighbour searches (E <= 8V); JPS expands only jump points and
scans 64 cells per word operation, up to O(V) cells per query.
"""

from __future__ import annotations

import math
import sys
import time
import weakref
from threading import get_ident as _get_ident

import numpy as np

from homenav.search import layout as K
from homenav.search.compiled import kernels
from homenav.search.layout import DIRS  # noqa: F401  (re-exported: the reference uses it)
from homenav.search.result import KernelResult, PlanResult, set_c_slot, set_mat_slot, set_t_slot

SQRT2 = math.sqrt(2.0)

SUCC_NEIGHBOURS = 0
SUCC_JPS = 1

H_ZERO = 0
H_OCTILE = 1
H_EUCLIDEAN = 2
H_ADAPTIVE = 3

UNREACHABLE = "goal unreachable from start"

#: Most queries one :func:`search_many` call accepts (larger batches are refused, not truncated).
MAX_BATCH = 1_000_000

_getrefcount = sys.getrefcount
_getweakrefcount = weakref.getweakrefcount


def _refs_of_a_sole_result() -> int:
    """What ``sys.getrefcount`` reads for a workspace's last result that nobody else holds, in the
    code shape ``plan()`` uses (the workspace's attribute, a local, and on CPython up to 3.13 the
    call's argument; 3.14 can borrow the argument's reference, so the count is one lower there).
    Measured, not assumed: with a threshold one too high (a fixed 3 on 3.14) ``plan()`` would take a
    result its caller still holds for an unheld one, and reuse, so change, it."""

    class Holder:
        last: object = None

    holder = Holder()
    holder.last = object()
    last = holder.last
    return _getrefcount(last)


#: ``getrefcount`` of a last result held by its workspace alone (see above)
SOLE_REFS = _refs_of_a_sole_result()
_empty = np.empty
_INT64 = np.int64
_FOUND, _HEAP_FULL = K.FOUND, K.HEAP_FULL
def turning_points(path: np.ndarray) -> np.ndarray:
    """Start, every cell where the move direction changes, and goal, of an 8-neighbour path ``(k, 2)``."""
    return kernels().turning_points(np.ascontiguousarray(path, dtype=np.int64))


class Workspace:
    """Per-map search state, reused across queries (see the module docstring for the layout)."""

    _GEN_LIMIT = K.GEN_LIMIT

    def __init__(self, grid):
        rows, cols = grid.shape
        width = cols + 2
        n = (rows + 2) * width
        free = np.zeros((rows + 2, width), dtype=np.uint8)
        free[1:-1, 1:-1] = ~grid.occupied
        rw = (width + 63) // 64
        cw = (rows + 2 + 63) // 64
        cbase = 1 + (rows + 2) * rw + 1
        nwords = cbase + width * cw + 1
        scap = 16 + 8 * min(rows, cols)  # a pruned expansion: <= 2 per diagonal step, 4 diagonals
        off = 8 * K.HEADER
        layout = {}
        for name, nbytes in (("g", 8 * n), ("bits", 8 * nwords), ("succ_g", 8 * scap), ("parent", 4 * n),
                             ("succ", 4 * scap), ("stamp", 2 * n)):
            layout[name] = off
            off += (nbytes + 7) // 8 * 8
        nst = 2 * (rows + 2) * rw + 2 * width * cw
        layout["stops0"] = off
        off += 8 * nst
        self.mem = np.zeros(off, dtype=np.uint8)
        hdr = self.mem[: 8 * K.HEADER].view(np.int64)
        hdr[K.H_OST0], hdr[K.H_NST] = layout["stops0"], nst
        hdr[K.H_ROWS], hdr[K.H_COLS], hdr[K.H_WIDTH], hdr[K.H_N] = rows, cols, width, n
        hdr[K.H_RW], hdr[K.H_CW], hdr[K.H_NWORDS], hdr[K.H_SCAP] = rw, cw, nwords, scap
        hdr[K.H_OG], hdr[K.H_OP], hdr[K.H_OS] = layout["g"], layout["parent"], layout["stamp"]
        hdr[K.H_OR], hdr[K.H_OC] = layout["bits"], cbase
        hdr[K.H_OSN], hdr[K.H_OSG] = layout["succ"], layout["succ_g"]
        hdr[K.H_DIVM] = row_multiplier(width, n)
        self.rows, self.cols, self.width, self.n = rows, cols, width, n
        self._refresh_views()
        self.stamp[free.ravel() == 0] = K.BLOCKED
        f2 = free.astype(bool)
        self.bits[1: 1 + (rows + 2) * rw] = _pack(f2, rw, False)
        self.bits[cbase: cbase + width * cw] = _pack(np.ascontiguousarray(f2.T), cw, False)
        self._stop_view(0)[:] = build_stops(f2, rw, cw, False)
        self.heap = np.zeros(20 * min(n, 1024), dtype=np.uint8)  # (the setters record these in the header)
        self._arena_rows = max(4096, 4 * (rows + cols))  # 64 kB at least: replaced every ~200 queries
        self.arena = np.empty((self._arena_rows, 2), dtype=np.int64)
        #: the last query's result: the next query reuses the object if nobody else holds it
        self.last = None

    def _view(self, slot, dtype, count):
        off = int(self.hdr[slot])
        return self.mem[off: off + np.dtype(dtype).itemsize * count].view(dtype)

    def _refresh_views(self) -> None:
        self.hdr = hdr = self.mem[: 8 * K.HEADER].view(np.int64)
        n = self.n
        self.g = self._view(K.H_OG, np.int32, 2 * n)  # (straight, diagonal) step counts per cell
        self.parent = self._view(K.H_OP, np.int32, n)
        self.stamp = self._view(K.H_OS, np.uint16, n)
        self.bits = self._view(K.H_OR, np.uint64, int(hdr[K.H_NWORDS]))

    def _stop_view(self, cc: int) -> np.ndarray:
        return self._view(K.H_OST1 if cc else K.H_OST0, np.uint64, int(self.hdr[K.H_NST]))

    @property
    def gen(self) -> int:
        return int(self.hdr[K.H_GEN])

    @gen.setter
    def gen(self, value: int) -> None:
        self.hdr[K.H_GEN] = value

    @property
    def nbytes(self) -> int:
        """Bytes held: the map buffer, the heap and the chain arena."""
        return self.mem.nbytes + self.heap.nbytes + self.arena.nbytes

    def stops(self, corner_cutting: bool) -> np.ndarray:
        """The stop bit sets of a diagonal rule: per row E and W, per column S and N, a bit per cell
        set where a straight scan in that direction stops - a blocked cell or a jump point (a side
        cell blocked behind and free here; with corner cutting blocked here and free ahead). Half a
        byte per cell; the no-corner-cutting ones are built with the workspace, the others on first
        use (the buffer then grows by half a byte per cell)."""
        if corner_cutting and self.hdr[K.H_OST1] == 0:
            nst = int(self.hdr[K.H_NST])
            mem = np.zeros(self.mem.nbytes + 8 * nst, dtype=np.uint8)
            mem[: self.mem.nbytes] = self.mem
            self.mem = mem
            self._refresh_views()
            self.hdr[K.H_OST1] = self.mem.nbytes - 8 * nst
            free = (self.stamp != K.BLOCKED).reshape(self.rows + 2, self.width)
            self._stop_view(1)[:] = build_stops(free, int(self.hdr[K.H_RW]), int(self.hdr[K.H_CW]), True)
        return self._stop_view(int(bool(corner_cutting)))

    @property
    def heap(self) -> np.ndarray:
        """The open list's buffer (20 bytes per entry). Setting it records its address and capacity
        in the header, where the kernel finds it (so the buffer must be set through here)."""
        return self._heap

    @heap.setter
    def heap(self, buf: np.ndarray) -> None:
        if buf.dtype != np.uint8 or buf.ndim != 1 or not buf.flags.c_contiguous or buf.nbytes < 40:
            # (the kernel keeps its held entry in the last one of at least two, unchecked)
            raise ValueError("the heap buffer must be a contiguous 1-D uint8 array of at least 2 entries "
                             "(40 bytes)")
        self._heap = buf
        self.hdr[K.H_HEAP], self.hdr[K.H_HCAP] = buf.ctypes.data, buf.nbytes // 20

    @property
    def arena(self) -> np.ndarray:
        """The chain arena, ``(rows, 2)`` int64: each found ``plan()`` query appends its chain (its
        jump points; for the 8-neighbour planners every path cell) and its result reads its path
        from there, so results never depend on the search tree later queries overwrite. When full,
        a new arena replaces it; results keep the old one alive as long as they need it."""
        return self._arena

    @arena.setter
    def arena(self, buf: np.ndarray) -> None:
        if buf.dtype != np.int64 or buf.ndim != 2 or buf.shape[1] != 2 or not buf.flags.c_contiguous:
            raise ValueError("the chain arena must be a contiguous (n, 2) int64 array")
        self._arena = buf
        self.hdr[K.H_ARENA], self.hdr[K.H_ACAP], self.hdr[K.H_AUSED] = buf.ctypes.data, len(buf), 0
        self.last = None  # so a result plan() may reuse always has its chain in the current arena

    def chain_to_new_arena(self, out: tuple) -> tuple:
        """The last query was found but its chain did not fit the arena: start a new one and copy
        the chain from the search tree (still this query's). Returns ``out`` with the chain's row."""
        m = int(self.hdr[K.H_CHAIN])
        self.arena = np.empty((max(self._arena_rows, 2 * m), 2), dtype=np.int64)
        kernels().chain_kernel(self.mem, self._arena)
        self.hdr[K.H_AUSED] = m
        return out[:6] + (0,) + out[7:]

    def __reduce__(self):
        # the header holds the heap's address, valid only in this process: a copy would point at
        # freed memory (GridMap leaves its workspaces out of pickles and copies)
        raise TypeError("a search Workspace belongs to one process and thread; "
                        "it cannot be copied or pickled")

    def heap_views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The open list's entries as arrays: (f, g, node)."""
        cap = self.heap.nbytes // 20
        h = self.heap
        fg = h[: 16 * cap].view(np.float64)
        return fg[0::2], fg[1::2], h.view(np.int32)[4 * cap: 5 * cap]

    def grow_heap(self) -> None:
        self.heap = np.zeros(2 * self.heap.nbytes, dtype=np.uint8)

    def unpad(self, flat: np.ndarray) -> np.ndarray:
        """A padded flat uint8 mask as a bool ``(rows, cols)`` array."""
        return flat.reshape(self.rows + 2, self.width)[1:-1, 1:-1].astype(bool)


def row_multiplier(width: int, n: int) -> int:
    """ceil(2^40 / width) if ``(x * m) >> 40 == x // width`` for every id ``0 <= x < n`` and ``x * m``
    fits 64 bits, else 0. Exact because ``m * width - 2^40 < width`` and ``n * width <= 2^40``."""
    m = (2**40 + width - 1) // width
    return m if n * width <= 2**40 and n * m < 2**64 else 0


def _pack(lines: np.ndarray, words: int, fill: bool) -> np.ndarray:
    """Bool lines ``(n, p)`` as ``n * words`` uint64 words, bit ``i`` of a line = position ``i``
    (little-endian bit order), positions past ``p`` set to ``fill``."""
    n_lines, n_pos = lines.shape
    full = np.full((n_lines, 64 * words), fill, dtype=bool)
    full[:, :n_pos] = lines
    return np.packbits(full, axis=1, bitorder="little").view("<u8").astype(np.uint64).ravel()


def build_stops(free: np.ndarray, rw: int, cw: int, corner_cutting: bool) -> np.ndarray:
    """The four stop bit sets (rows E, rows W, columns S, columns N) of the padded free mask."""

    def lines(fl: np.ndarray, words: int) -> list[np.ndarray]:
        n_lines, n_pos = fl.shape
        z = np.zeros((n_lines + 2, n_pos + 2), dtype=bool)  # beyond the map: blocked
        z[1:-1, 1:-1] = fl
        f, up, dn = z[1:-1, 1:-1], z[:-2, 1:-1], z[2:, 1:-1]
        if corner_cutting:  # blocked here, free ahead
            plus = ~f | (~up & z[:-2, 2:]) | (~dn & z[2:, 2:])
            minus = ~f | (~up & z[:-2, :-2]) | (~dn & z[2:, :-2])
        else:  # blocked behind, free here
            plus = ~f | (~z[:-2, :-2] & up) | (~z[2:, :-2] & dn)
            minus = ~f | (~z[:-2, 2:] & up) | (~z[2:, 2:] & dn)
        return [_pack(plus, words, True), _pack(minus, words, True)]  # past the line's end: stop

    return np.concatenate(lines(free, rw) + lines(np.ascontiguousarray(free.T), cw))


def workspace(grid) -> Workspace:
    """The grid's search workspace for the calling thread, built on first use and cached in
    ``grid._cache``.

    The key is the thread's identity alone, a bare int (the cache's other keys are strings and
    tuples; :class:`~homenav.maps.grid.GridMap` leaves int keys out of its pickles and copies): a
    (name, identity) tuple key cost ``plan()`` ~150 ns more to build and hash than the rest of its
    lookup."""
    key = _get_ident()
    ws = grid._cache.get(key)
    if ws is None:
        ws = Workspace(grid)
        grid._cache[key] = ws
    return ws


_warm = False


def warmup() -> None:
    """Compile (or load from the on-disk cache) every kernel once, outside any timing."""
    global _warm
    if _warm:
        return
    _warm = True
    from homenav.maps.grid import GridMap

    occ = np.zeros((4, 4), dtype=bool)
    occ[1, 1] = True
    grid = GridMap(occ, 1.0)
    for succ in (SUCC_NEIGHBOURS, SUCC_JPS):
        for prune in (False, True):
            res = search(grid, (0, 0), (3, 3), name="warmup", succ=succ, hmode=H_ADAPTIVE, window=3,
                         prune=prune)
            assert len(res.path) > 0
        search_many(grid, np.array([[0, 0]]), np.array([[3, 3]]), name="warmup", succ=succ, hmode=H_OCTILE)
    kernels().chain_kernel(workspace(grid).mem, np.empty((2 * grid.occupied.size, 2), dtype=np.int64))


class Call:
    """A planner's search, bound once: the kernel arguments that do not change between queries.

    ``call(grid, start, goal)`` is :func:`search` with these settings, on the fast path.
    """

    __slots__ = ("name", "succ", "hmode", "weight", "alpha", "window", "outside", "cc", "reopen", "prune",
                 "shortcut", "cfg", "cfg_trace", "run")

    def __init__(self, name, succ, hmode, weight=1.0, alpha=0.0, window=5, density_outside="occupied",
                 corner_cutting=False, reopen=False, prune=False, goal_shortcut=False):
        self.name, self.succ, self.hmode, self.weight = name, int(succ), int(hmode), float(weight)
        self.alpha, self.window, self.outside = float(alpha), int(window), density_outside
        self.cc, self.reopen, self.prune = bool(corner_cutting), bool(reopen), bool(prune)
        self.shortcut = bool(goal_shortcut)
        self.cfg = config(self.succ, self.hmode, self.cc, self.reopen, self.prune, False, self.weight,
                          self.alpha, self.window, self.outside, shortcut=self.shortcut)
        self.cfg_trace = config(self.succ, self.hmode, self.cc, self.reopen, self.prune, True, self.weight,
                                self.alpha, self.window, self.outside, shortcut=self.shortcut)
        self.run = _fast_path(self)

    def __call__(self, grid, start, goal, trace=False):
        return self.run(grid, start, goal, trace)

    def many(self, grid, starts, goals):
        return search_many(grid, starts, goals, name=self.name, succ=self.succ, hmode=self.hmode,
                           weight=self.weight, alpha=self.alpha, window=self.window,
                           density_outside=self.outside, corner_cutting=self.cc, reopen=self.reopen,
                           prune=self.prune, goal_shortcut=self.shortcut)


def _fast_path(call: Call):
    """``call``'s query as a plain function over closure cells: what a bound planner's ``plan`` is.

    Why a closure: calling an instance's ``__call__`` costs about 120 ns more than calling a function,
    and the cells read faster than attributes and module globals; on a few-µs query that is a tenth.
    """
    name, succ, cc = call.name, call.succ, call.cc
    v_plain = kernel_variant(cc, False)
    # the kernel takes the settings by address (``call`` keeps both arrays alive)
    cfg_plain, cfg_trace = call.cfg.ctypes.data, call.cfg_trace.ctypes.data
    get_ident, getrefcount, sole = _get_ident, _getrefcount, SOLE_REFS
    weakrefs = _getweakrefcount
    set_t, set_c, result_type, entry = set_t_slot, set_c_slot, KernelResult, _entry
    found, heap_full, not_found = _FOUND, _HEAP_FULL, K.NOT_FOUND

    def run(grid, start, goal, trace=False):
        try:
            ws = grid._cache[get_ident()]
        except KeyError:
            warmup()
            ws = workspace(grid)
        last = ws.last
        spare = None
        if last is not None and getrefcount(last) <= sole and not weakrefs(last):
            c = last._c
            t = last._t
            if c[0] is name and c[3] == succ and len(t) == 1:
                spare = t  # held by the workspace alone, its path never built: it takes this query's values
        try:
            sr, sc = start
            gr, gc = goal
        except (TypeError, ValueError):
            sr = sc = gr = gc = None
        if not (type(sr) is int and type(sc) is int and type(gr) is int and type(gc) is int):
            sr, sc = grid.check_free(start, "start")
            gr, gc = grid.check_free(goal, "goal")
        if trace:
            tr = np.zeros(2 * ws.n, dtype=np.uint8)  # alive until the masks are returned
            cfg, tr_addr, v = cfg_trace, tr.ctypes.data, 0
        else:
            cfg, tr_addr, v = cfg_plain, 0, v_plain
        if cc and ws.hdr[K.H_OST1] == 0:
            ws.stops(True)
        kernel = entry[v] or _entry_point(v)
        out = kernel(ws.mem, cfg, tr_addr, sr, sc, gr, gc)
        st = out[0]
        while st == heap_full:
            ws.grow_heap()
            out = kernel(ws.mem, cfg, tr_addr, sr, sc, gr, gc)
            st = out[0]
        if st == found:
            if out[6] < 0:  # the arena is full
                out = ws.chain_to_new_arena(out)
                spare = None
            if spare is None:
                res = result_type()
                set_c(res, (name, grid.resolution_m, ws._arena, succ))
                set_t(res, [out])
                ws.last = res
            else:
                spare[0] = out
                res = last
        elif st == not_found:
            ws.last = None
            empty = np.zeros((0, 2), dtype=np.int64)
            res = PlanResult(name, False, empty, empty.copy(), math.inf, math.inf, out[1], out[2],
                             out[3], out[7] * 1e-9, UNREACHABLE)
        else:
            grid.check_free((sr, sc), "start")
            grid.check_free((gr, gc), "goal")
            raise AssertionError(f"search kernel status {st}")  # pragma: no cover
        if trace:
            return res, ws.unpad(tr[: ws.n]), ws.unpad(tr[ws.n:])
        return res

    # the kernel reads the settings through their addresses: the function keeps the arrays alive
    # (a planner made, asked for ``.plan`` and dropped leaves only this function)
    run.settings = (call.cfg, call.cfg_trace)  # type: ignore[attr-defined]
    return run


def _materialise(res) -> None:
    """Build a kernel result's (jump points, path) from its chain in the arena (rows from ``_t[6]``):
    for JPS the chain is the jump points, expanded cell by cell into the path; for the 8-neighbour
    planners it is the path, whose turning points are the jump points. Both are views into, or
    built from, the arena the result holds, never the workspace's search tree."""
    t = res._t[0]
    ctx = res._c
    arena = ctx[2]
    at = t[6]
    k = t[4] + t[5] + 1  # path cells: diagonal + straight steps + the start
    if ctx[3] == SUCC_JPS:
        jumps = arena[at: at + t[8]]
        path = _empty((k, 2), _INT64)
        kernels().expand_chain(jumps, path)
    else:
        path = arena[at: at + k]
        jumps = kernels().turning_points(path)
    set_mat_slot(res, (jumps, path))
    res._t.append(None)  # a second item: this result has its path and may not be reused


#: the compiled kernels' entry points, filled on first use: the generic one (every setting read at
#: run time; tracing and corner cutting use it) and the one compiled for neither
KERNEL_NAMES = ("search_kernel", "search_plain")
_entry: list = [None, None]


def kernel_variant(corner_cutting: bool, trace: bool) -> int:
    """Which compiled kernel runs a query with these settings (both give the same result).

    Parameters
    ----------
    corner_cutting : bool
        The planner's diagonal rule allows cutting a blocked corner.
    trace : bool
        The query records its expanded and touched cells.

    Returns
    -------
    int
        An index into :data:`KERNEL_NAMES`: 0, the generic kernel, for either setting; 1,
        ``search_plain``, compiled with both off.

    Examples
    --------
    >>> [KERNEL_NAMES[kernel_variant(cc, tr)] for cc, tr in ((False, False), (True, False), (False, True))]
    ['search_plain', 'search_kernel', 'search_kernel']
    """
    return 0 if trace or corner_cutting else 1


def config(succ, hmode, cc, reopen, prune, trace, weight, alpha, window, outside, clock=True,
           shortcut=False, keep=True) -> np.ndarray:
    """The kernel's settings array (float64, ``layout.C_*`` slots; integers and flags as exact floats).

    ``clock=False``: the search does not time itself (``time_s`` 0); the batch kernel times the batch.
    The goal shortcut is on with ``shortcut`` or ``prune``. ``keep=False``: a found query's chain is
    not appended to the workspace's arena (a batch writes its own buffer).
    """
    cfg = np.zeros(K.N_CFG, dtype=np.float64)
    cfg[:] = (int(succ), int(hmode), bool(cc), bool(reopen), bool(prune), bool(trace), float(weight),
              float(alpha), int(window), outside == "ignore", bool(clock), bool(prune) or bool(shortcut),
              bool(keep))
    return cfg


def _entry_point(variant: int):
    """The entry point of compiled search kernel ``KERNEL_NAMES[variant]`` (numba's wrapper for the
    one signature compiled, without the dispatcher's type resolution); the dispatcher if there is
    not exactly one."""
    warmup()
    fn = getattr(kernels(), KERNEL_NAMES[variant])
    # a numba dispatcher (JIT) or a built module's function; warmup's batch compiled both
    sigs = list(getattr(fn, "overloads", {}).values())
    _entry[variant] = sigs[0].entry_point if len(sigs) == 1 else fn
    return _entry[variant]


PlanResult._materialise = staticmethod(_materialise)


def search(grid, start, goal, *, name: str, succ: int, hmode: int, weight: float = 1.0, alpha: float = 0.0,
           window: int = 5, density_outside: str = "occupied", corner_cutting: bool = False,
           reopen: bool = False, prune: bool = False, goal_shortcut: bool = False, trace: bool = False):
    """Run the shared kernel on ``grid`` from ``start`` to ``goal`` (``(row, col)`` cells).

    Parameters are assumed validated by the planner objects. Raises QueryError for a start or goal
    outside the map or blocked; an unreachable goal gives ``found=False`` with ``reason`` set.
    Returns a PlanResult; with ``trace=True``, ``(PlanResult, expanded_mask, touched_mask)`` with
    bool masks of ``grid.shape`` (the same search: equal result, counts and path).
    """
    call = Call(name, succ, hmode, weight, alpha, window, density_outside, corner_cutting, reopen, prune,
                goal_shortcut)
    return call(grid, start, goal, trace)


def _as_cells(grid, cells, what: str) -> np.ndarray:
    from homenav.errors import QueryError

    try:
        arr = np.asarray(cells)
    except Exception:  # noqa: BLE001 - ragged or odd input: say what was expected
        arr = None
    if arr is None or arr.dtype == object or arr.ndim != 2 or arr.shape[1] != 2:
        shape = getattr(arr, "shape", "?")
        raise QueryError(f"{what} must be an (n, 2) array of (row, col) integers, got shape {shape}")
    if arr.dtype.kind == "b" or (arr.dtype.kind not in "iu" and not (
            arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)))):
        raise QueryError(f"{what} must hold integers (row, col), got dtype {arr.dtype}")
    out = np.ascontiguousarray(arr, dtype=np.int64)
    rows, cols = grid.shape
    bad = np.flatnonzero((out[:, 0] < 0) | (out[:, 0] >= rows) | (out[:, 1] < 0) | (out[:, 1] >= cols))
    if len(bad):
        i = int(bad[0])
        raise QueryError(f"{what}[{i}] (row {out[i, 0]}, col {out[i, 1]}) is outside the {rows} x {cols} map"
                         f"{grid._label()}")
    blocked = np.flatnonzero(grid.occupied[out[:, 0], out[:, 1]])
    if len(blocked):
        i = int(blocked[0])
        raise QueryError(f"{what}[{i}] (row {out[i, 0]}, col {out[i, 1]}) is in an obstacle{grid._label()}")
    return out


def search_many(grid, starts, goals, *, name: str, succ: int, hmode: int, weight: float = 1.0,
                alpha: float = 0.0, window: int = 5, density_outside: str = "occupied",
                corner_cutting: bool = False, reopen: bool = False, prune: bool = False,
                goal_shortcut: bool = False):
    """Run the kernel on every ``(starts[i], goals[i])`` in one compiled loop; a :class:`PlanBatch`.

    Raises QueryError when the lengths differ, a point is outside the map or blocked (naming the
    index), and InvalidParameterError for more than :data:`MAX_BATCH` queries.
    """
    from homenav.errors import InvalidParameterError, QueryError
    from homenav.search.result import PlanBatch

    n_s = len(starts) if hasattr(starts, "__len__") else None
    n_g = len(goals) if hasattr(goals, "__len__") else None
    if n_s is None or n_g is None:
        raise QueryError("starts and goals must be sequences of (row, col) cells")
    if n_s != n_g:
        raise QueryError(f"starts and goals differ in length: {n_s} starts, {n_g} goals")
    if n_s > MAX_BATCH:
        raise InvalidParameterError(f"a batch holds at most {MAX_BATCH} queries, got {n_s} (split it)")
    if n_s == 0:
        return PlanBatch._empty(name, grid.resolution_m)
    s = _as_cells(grid, starts, "starts")
    g = _as_cells(grid, goals, "goals")
    warmup()
    ws = workspace(grid)
    ws.stops(corner_cutting)
    cfg = config(succ, hmode, corner_cutting, reopen, prune, False, weight, alpha, window, density_outside,
                 clock=False, shortcut=goal_shortcut, keep=False)
    nq = len(s)
    out_i = np.zeros((nq, 6), dtype=np.int64)
    out_f = np.zeros(nq, dtype=np.float64)
    chain = np.empty((max(64, 8 * nq), 2), dtype=np.int64)
    done = used = 0
    elapsed = 0.0
    mod = kernels()
    while done < nq:
        k = mod.batch_kernel(ws.mem, cfg, s[done:], g[done:], out_i[done:], out_f[done:], chain[used:])
        elapsed += int(ws.hdr[K.H_BNS]) * 1e-9
        out_i[done: done + k, 4] += used  # the kernel's offsets are relative to chain[used:]
        if k:
            used = int(out_i[done + k - 1, 4] + out_i[done + k - 1, 5])
        done += k
        if done < nq:
            status = out_i[done, 0]
            if status == K.HEAP_FULL:
                ws.grow_heap()  # the search stopped short: it runs again
            elif status == K.CHAIN_FULL:
                # query ``done`` was found but its jump points did not fit: grow the buffer and copy
                # them from its search tree, still in the workspace (not searched again)
                t0 = time.thread_time()
                m = int(ws.hdr[K.H_CHAIN])
                bigger = np.empty((max(2 * len(chain), 2 * (used + m)), 2), dtype=np.int64)
                bigger[:used] = chain[:used]
                chain = bigger
                mod.chain_kernel(ws.mem, chain[used: used + m])
                out_i[done, 0], out_i[done, 4], out_i[done, 5] = K.FOUND, used, m
                used += m
                done += 1
                elapsed += time.thread_time() - t0
            else:  # pragma: no cover - starts and goals were checked above
                raise AssertionError(f"batch kernel status {status} at query {done}")
    found = out_i[:, 0] == K.FOUND
    offsets = np.zeros(nq + 1, dtype=np.int64)
    np.cumsum(out_i[:, 5], out=offsets[1:])
    return PlanBatch(name, found, out_f, out_f * grid.resolution_m, out_i[:, 1].copy(), out_i[:, 2].copy(),
                     out_i[:, 3].copy(), offsets, chain[:used].copy(), elapsed)


# -------------------------------------------------------------------- validation
ALPHA_MAX = SQRT2 - 1.0


def check_alpha(alpha) -> float:
    """alpha in [0, sqrt 2 - 1] (SPEC section 2), else InvalidParameterError."""
    from homenav.limits import check_value

    return check_value("planner.alpha", alpha, "alpha")


def check_weight(weight) -> float:
    """weight in [1, 100] (homenav.limits), else InvalidParameterError."""
    from homenav.limits import check_value

    return check_value("planner.weight", weight, "weight")


def check_flag(name: str, value) -> bool:
    from homenav.errors import InvalidParameterError

    if not isinstance(value, (bool, np.bool_)):
        raise InvalidParameterError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_outside(value) -> str:
    from homenav.errors import InvalidParameterError

    if value not in ("occupied", "ignore"):
        raise InvalidParameterError(f"density_outside must be 'occupied' or 'ignore', got {value!r}")
    return value


class BoundPlanner:
    """The base of the planner dataclasses: declares the kernel call that :func:`bind` gives every
    instance in its ``__post_init__`` (an annotation only: nothing is set here), built from the
    planner's ``_search_args()``."""

    _call: Call

    def _search_args(self) -> dict:
        raise NotImplementedError  # pragma: no cover - every planner defines it


def bind(planner: BoundPlanner) -> None:
    """Give a (validated, frozen) planner its bound kernel call: ``planner._call`` and, as an instance
    attribute shadowing the method, ``planner.plan`` (one Python call per query instead of two)."""
    call = Call(**planner._search_args())
    object.__setattr__(planner, "_call", call)
    object.__setattr__(planner, "plan", call.run)
