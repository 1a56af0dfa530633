"""The compiled best-first search every global planner runs on (numba; no Python objects inside).

What it computes: a best-first (A*-family) search on an 8-connected occupancy grid, straight step
cost 1, diagonal sqrt 2, f = g + weight * h, from a start to a goal cell. Planners differ only in
the successor generator (``jps`` 0: the 8 neighbours; 1: jump point search) and the heuristic
(``hmode``: 0 zero, 1 Octile, 2 Euclidean, 3 adaptive = Octile times a per-cell factor
1 + alpha (1 - rho)). See :mod:`homenav.search.core` for the rules; this module is only the
machine part, kept free of Python-level imports so that it loads fast.

Memory layout (one ``uint8`` buffer per map, ``mem``; built by :class:`homenav.search.core.Workspace`).
An int64 header (``H_*`` slots of :mod:`homenav.search.layout`: sizes, byte offsets, the
generation counter and the outputs of the last query), then per padded cell ``g`` (int32 pair:
straight and diagonal steps),
``parent`` (int32) and ``stamp`` (uint16: 0 never seen, ``2 gen`` open, ``2 gen + 1`` closed in
query ``gen``, ``BLOCKED`` an obstacle or the one-cell border); two bit sets (1 = free) of the
padded grid, rows (bit ``c`` of row ``r``) and columns (bit ``r`` of column ``c``), with zero guard
words; the successor buffer of one expansion; and per diagonal rule four stop bit sets (rows E,
rows W, columns S, columns N). 14 bytes per cell plus 6 bits. The heap is a second buffer (entries
f, g: float64; node: int32) whose address and capacity the header holds (``H_HEAP``, ``H_HCAP``),
grown by the caller when the kernel reports it full. A query bumps
the generation instead of clearing the arrays (a full reset every 32 766 queries, when the uint16
stamp would wrap).

Block-based jumps. A straight scan reads 64 cells per word operation from the stop bit set of its
direction, whose bits are the cells where such a scan stops: blocked cells and forced cells (a
side cell blocked behind and free here; with corner cutting, blocked here and free ahead),
precomputed once per map from the row and its two neighbours; the first stop is a count of
trailing (or leading) zeros, and the free bit there tells a jump point from a wall. Vertical scans
use the column sets, so they read consecutive words too (the block-based symmetry breaking of
Harabor & Grastien 2014, as in warthog's online JPS; here with the stop bits precomputed).

One source, two kernels. The search is written once (:func:`_search`) and compiled twice:
:func:`search_kernel` reads every setting from the planner's settings array, and
:func:`search_plain` has two of them fixed when compiled (no corner cutting, no tracing), so the
compiler drops their branches and has the registers they held (as C++ templates do in
warthog). Measured on the shared Moving AI maps, one JPS batch: 4-15 % less time than the
generic kernel, with the same outputs. Tracing and corner cutting run the generic one. (Fixing
the successor rule and the heuristic as well gained little more, for twice the compile time.)

Only scalar helpers are inlined: a numba helper that takes arrays makes the loop take and drop
array references (NRT incref / decref calls), which cost more than the search itself, so every
array access of the hot loop is written out inside :func:`_search` (one exception: the
adaptive factor, one call per generated node). For the same reason the buffer has one view per
element type, indexed with offsets, and the search kernel's views are ``numba.carray`` over the
buffer's address (:func:`_ptr`), which hold no reference. Their indices are passed through
:func:`_ix` (as unsigned), which spares every access numba's negative-index wraparound.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types
from numba.cpython.unsafe.numbers import leading_zeros, trailing_zeros
from numba.extending import intrinsic

from homenav.search.layout import (  # noqa: F401  (the constants are part of this module's interface)
    BLOCKED,
    C_ALPHA,
    C_CC,
    C_CLOCK,
    C_HMODE,
    C_IGNORE,
    C_JPS,
    C_KEEP,
    C_PRUNE,
    C_REOPEN,
    C_SHORTCUT,
    C_TRACE,
    C_WEIGHT,
    C_WINDOW,
    CHAIN_FULL,
    DIRS,
    FOUND,
    GEN_LIMIT,
    GOAL_BLOCKED,
    GOAL_OUTSIDE,
    H_ACAP,
    H_ARENA,
    H_AUSED,
    H_BNS,
    H_CHAIN,
    H_COLS,
    H_CW,
    H_DIVM,
    H_EXP,
    H_GEN,
    H_GENR,
    H_GOAL,
    H_HCAP,
    H_HEAP,
    H_HPEAK,
    H_N,
    H_NDIAG,
    H_NST,
    H_NSTR,
    H_NWORDS,
    H_OC,
    H_OG,
    H_OP,
    H_OR,
    H_OS,
    H_OSG,
    H_OSN,
    H_OST0,
    H_OST1,
    H_ROWS,
    H_RW,
    H_SCAP,
    H_STATUS,
    H_TOUCH,
    H_TS,
    H_WIDTH,
    HEADER,
    HEAP_FULL,
    N_CFG,
    NOT_FOUND,
    SQRT2,
    START_BLOCKED,
    START_OUTSIDE,
)

# DIRS as packed bit fields, read with a shift and a mask: a tuple indexed by a variable compiles
# to a jump table, whose indirect jump (on the direction of every jump of JPS) mispredicts often.
# _DR2 / _DC2: 2 bits per direction k, the step + 1; _DIX: 4 bits per (dr + 1) * 3 + (dc + 1), the
# index in DIRS of that step (the unused (0, 0) slot holds 0)
_DR2 = sum((dr + 1) << (2 * k) for k, (dr, _) in enumerate(DIRS))
_DC2 = sum((dc + 1) << (2 * k) for k, (_, dc) in enumerate(DIRS))
_DIX = sum(k << (4 * ((dr + 1) * 3 + dc + 1)) for k, (dr, dc) in enumerate(DIRS))
ALL_DIRS = 255
ONES = np.uint64(0xFFFFFFFFFFFFFFFF)


@intrinsic
def _ptr(typingctx, address, dtype):
    """``address`` (an integer) as a pointer to ``dtype``: ``numba.carray`` over it makes a typed
    view of a buffer without an array object (``ndarray.view`` takes a reference on the buffer and
    checks its layout: about 50 ns per view and call, on a query of a few µs). The caller keeps the
    buffer alive for the view's lifetime (its argument does)."""
    ptr_t = types.CPointer(dtype.dtype)
    sig = ptr_t(address, dtype)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(ptr_t))

    return sig, codegen


@numba.njit(cache=True, inline="always")
def _dir_index(dr, dc):
    """Index in DIRS of a unit step (dr, dc), both in {-1, 0, 1}, not both 0."""
    return (_DIX >> (4 * ((dr + 1) * 3 + dc + 1))) & 15


@numba.njit(cache=True, inline="always")
def _dir_step(k):
    """The unit step (dr, dc) of direction k of DIRS."""
    return ((_DR2 >> (2 * k)) & 3) - 1, ((_DC2 >> (2 * k)) & 3) - 1


@numba.njit(cache=True, inline="always")
def _key_less(fa, ga, na, fb, gb, nb):
    """The open list's order: least f, then greatest g, then least node id (= (row, col))."""
    if fa != fb:
        return fa < fb
    if ga != gb:
        return ga > gb
    return na < nb


@numba.njit(cache=True, inline="always")
def _key_less_nb(fa, ga, na, fb, gb, nb):
    """:func:`_key_less` as one expression of the three compares (no branches)."""
    return (fa < fb) | ((fa == fb) & ((ga > gb) | ((ga == gb) & (na < nb))))


@numba.njit(cache=True, inline="always")
def _h(dr, dc, hmode):
    """The base heuristic for a (row, col) offset: 0, Octile or Euclidean (the adaptive one is Octile)."""
    if hmode == 0:
        return 0.0
    if dr < 0:
        dr = -dr
    if dc < 0:
        dc = -dc
    if hmode == 2:
        return math.sqrt(dr * dr + dc * dc)
    if dr > dc:
        return dr + (SQRT2 - 1.0) * dc
    return dc + (SQRT2 - 1.0) * dr


@numba.njit(cache=True, inline="always")
def _g(straight, diagonal):
    """The float of a cost of ``straight`` unit and ``diagonal`` sqrt 2 steps: always this one
    expression of the two counts, so equal costs are equal floats (sqrt 2 is irrational: equal cost
    means equal counts)."""
    return np.float64(straight) + np.float64(diagonal) * SQRT2


@numba.njit(cache=True, inline="always")
def _f_exact(straight, diagonal, dr, dc):
    """g + Octile h for a (row, col) offset to the goal, summed as step counts first."""
    if dr < 0:
        dr = -dr
    if dc < 0:
        dc = -dc
    if dr > dc:
        return _g(straight + dr - dc, diagonal + dc)
    return _g(straight + dc - dr, diagonal + dr)


@numba.njit(cache=True, inline="always")
def _row(x, divm, width):
    """x // width for a padded id x >= 0: (x * divm) >> 40 when the workspace found that exact
    (divm = ceil(2^40 / width), no overflow for its ids), else a division."""
    if divm != 0:
        return np.int64((np.uint64(x) * np.uint64(divm)) >> np.uint64(40))
    return x // width


@numba.njit(cache=True, inline="always")
def _ix(x):
    """An array index known to be >= 0, as unsigned: numba then leaves out its negative-index
    wraparound (a shift, an and and a register for the array's length at every access, which in
    the search loop also pushed other values out of registers)."""
    return np.uint64(x)


@numba.njit(cache=True, inline="always")
def _sign(x):
    if x > 0:
        return 1
    if x < 0:
        return -1
    return 0


#: Linux's CLOCK_THREAD_CPUTIME_ID: the search is timed on its thread's CPU time, which time taken
#: by other processes on a shared core does not inflate
CLOCK_THREAD_CPUTIME_ID = 3
#: libc's clock_gettime(clock id, struct timespec *): the kernel times its own search
_clock_gettime = types.ExternalFunction("clock_gettime", types.int32(types.int32, types.intp))

M1 = np.uint64(0x5555555555555555)
M2 = np.uint64(0x3333333333333333)
M4 = np.uint64(0x0F0F0F0F0F0F0F0F)
H01 = np.uint64(0x0101010101010101)


@numba.njit(cache=True, inline="always")
def _popcount(x):
    x = x - ((x >> np.uint64(1)) & M1)
    x = (x & M2) + ((x >> np.uint64(2)) & M2)
    x = (x + (x >> np.uint64(4))) & M4
    return np.int64((x * H01) >> np.uint64(56))


@numba.njit(cache=True)
def _density_factor(bits, ob, rw, rows, cols, r, c, k, ignore, alpha):
    """1 + alpha (1 - rho) at padded cell (r, c), rho the occupied share of the (2k+1)^2 window:
    cells beyond the map count as occupied, or (``ignore``) are left out of both counts. The free
    cells are counted from the row bit set; the float operations are those of
    :meth:`homenav.maps.grid.GridMap.density` and the reference, so the factor is bit-identical."""
    r0 = max(r - k, 1)
    r1 = min(r + k, rows)
    c0 = max(c - k, 1)
    c1 = min(c + k, cols)
    free = 0
    for rr in range(r0, r1 + 1):
        base = ob + 1 + rr * rw
        for wi in range(c0 >> 6, (c1 >> 6) + 1):
            w = bits[_ix(base + wi)]
            lo = max(c0 - 64 * wi, 0)
            hi = min(c1 - 64 * wi, 63)
            w = w >> np.uint64(lo)
            if hi - lo < 63:
                w = w & ((np.uint64(1) << np.uint64(hi - lo + 1)) - np.uint64(1))
            free += _popcount(w)
    if ignore:
        inmap = (r1 - r0 + 1) * (c1 - c0 + 1)
        rho = np.float64(inmap - free) / np.float64(inmap)
    else:
        w2 = (2 * k + 1) * (2 * k + 1)
        rho = np.float64(w2 - free) / np.float64(w2)
    return 1.0 + alpha * (1.0 - rho)


@numba.njit(cache=True, inline="always")
def _search(mem, cfg_addr, trace_addr, sr, sc, gr, gc, fixed_cc, fixed_trace):
    """The search of :func:`search_kernel`, with corner cutting and tracing either read from
    ``cfg`` (-1) or fixed when compiled (0 / 1): inlined into each kernel below with constants, the
    compiler drops the branches of the other value (module docstring, "One source, two kernels")."""
    # one view of the buffer per element type, indexed with offsets (carrays: no reference taken)
    base = mem.ctypes.data
    nb = mem.shape[0]
    cfg = numba.carray(_ptr(cfg_addr, np.float64), N_CFG)
    jps = np.int64(cfg[C_JPS])
    cc = (cfg[C_CC] != 0.0) if fixed_cc < 0 else fixed_cc == 1
    tracing = (cfg[C_TRACE] != 0.0) if fixed_trace < 0 else fixed_trace == 1
    hdr = numba.carray(_ptr(base, np.int64), nb // 8)
    i32 = numba.carray(_ptr(base, np.int32), nb // 4)
    u16 = numba.carray(_ptr(base, np.uint16), nb // 2)
    u64 = numba.carray(_ptr(base, np.uint64), nb // 8)
    hmode = np.int64(cfg[C_HMODE])
    reopen = cfg[C_REOPEN] != 0.0
    prune = cfg[C_PRUNE] != 0.0
    shortcut = cfg[C_SHORTCUT] != 0.0
    weight = cfg[C_WEIGHT]
    alpha = cfg[C_ALPHA]
    hk = np.int64(cfg[C_WINDOW]) // 2
    ignore = cfg[C_IGNORE] != 0.0
    rows = hdr[H_ROWS]
    cols = hdr[H_COLS]
    if sr < 0 or sr >= rows or sc < 0 or sc >= cols:
        return START_OUTSIDE, 0, 0, 0, 0, 0, 0, 0, 0
    if gr < 0 or gr >= rows or gc < 0 or gc >= cols:
        return GOAL_OUTSIDE, 0, 0, 0, 0, 0, 0, 0, 0
    width = hdr[H_WIDTH]
    n_cells = hdr[H_N]
    divm = hdr[H_DIVM]  # row of a padded id by a multiplication (0: divide)
    og = hdr[H_OG] // 4  # g as (straight, diagonal) step counts (int32 pairs)
    op = hdr[H_OP] // 4  # parent (int32)
    os_ = hdr[H_OS] // 2  # stamp (uint16)
    ob = hdr[H_OR] // 8  # free bits (uint64)
    osn = hdr[H_OSN] // 4  # successor buffer: nodes (int32)
    osg = hdr[H_OSG] // 4  # the successors' (straight, diagonal) steps from n (int32 pairs)
    ost = (hdr[H_OST1] if cc else hdr[H_OST0]) // 8  # stop bits (uint64)
    rw = hdr[H_RW]
    cw = hdr[H_CW]
    cbase = hdr[H_OC]  # word offset of column 0 in the free bits
    srow = (rows + 2) * rw  # words of one row stop set
    scol = width * cw  # words of one column stop set
    # the heap: entry i is (f, g) at hfv[2 i], hfv[2 i + 1] and its node at hiv[hn0 + i]
    hcap = hdr[H_HCAP]
    hfv = numba.carray(_ptr(hdr[H_HEAP], np.float64), 2 * hcap)
    hiv = numba.carray(_ptr(hdr[H_HEAP], np.int32), 5 * hcap)
    trace = numba.carray(_ptr(trace_addr, np.uint8), 2 * n_cells)
    hn0 = 4 * hcap
    start = (sr + 1) * width + sc + 1
    goal = (gr + 1) * width + gc + 1
    if u16[_ix(os_ + start)] == BLOCKED:
        return START_BLOCKED, 0, 0, 0, 0, 0, 0, 0, 0
    if u16[_ix(os_ + goal)] == BLOCKED:
        return GOAL_BLOCKED, 0, 0, 0, 0, 0, 0, 0, 0
    # the search's own clock (the thread's CPU time), read into two header slots; off in a batch
    clock = cfg[C_CLOCK] != 0.0
    tsp = mem.ctypes.data + 8 * H_TS
    t_start = 0
    if clock:
        _clock_gettime(CLOCK_THREAD_CPUTIME_ID, tsp)
        t_start = hdr[H_TS] * 1_000_000_000 + hdr[H_TS + 1]
    exp_off = 0
    touch_off = n_cells
    # ---- a new generation (a full reset when the uint16 stamps would wrap)
    gen = hdr[H_GEN] + 1
    if gen > GEN_LIMIT:
        for i in range(n_cells):
            if u16[_ix(os_ + i)] != BLOCKED:
                u16[_ix(os_ + i)] = 0
        gen = 1
    hdr[H_GEN] = gen
    open_s = 2 * gen
    closed_s = open_s + 1
    pgr = gr + 1  # padded goal row / col
    pgc = gc + 1
    expanded = 0
    generated = 1
    touched = 0
    i32[_ix(og + 2 * start)] = 0
    i32[_ix(og + 2 * start + 1)] = 0
    # with the Octile heuristic at weight 1, f is summed as step counts before it becomes a float,
    # so every node of an optimal route has the same f bit for bit (the tie on g can then act)
    exact = hmode == 1 and weight == 1.0
    i32[_ix(op + start)] = -1
    u16[_ix(os_ + start)] = open_s
    h0 = _h(sr - gr, sc - gc, hmode)
    if hmode == 3:
        h0 = h0 * _density_factor(u64, ob, rw, rows, cols, sr + 1, sc + 1, hk, ignore, alpha)
    if exact:
        hfv[_ix(2 * 0)] = _f_exact(0, 0, sr - gr, sc - gc)
    else:
        hfv[_ix(2 * 0)] = weight * h0
    hfv[_ix(2 * 0 + 1)] = 0.0
    hiv[_ix(hn0 + 0)] = start
    size = 1
    peak = 1
    status = np.int64(NOT_FOUND)
    # ``held``: the open list's least entry, when the last expansion generated it - a successor
    # that beats the heap's root waits here instead of being pushed and popped straight back
    # (on a route that keeps f, the next node to expand is mostly the last one's successor). The
    # slot always holds an entry less than all in the heap, so the nodes come out in the same order.
    # Not for Dijkstra (h = 0): a successor's f = g then exceeds its parent's, and seldom the root's
    hold = hmode != 0
    held = False
    hs = hcap - 1  # the held entry's place: the heap's last entry, kept out of its use
    while size > 0 or held:
        if held:
            n = hiv[_ix(hn0 + hs)]
            gpop = hfv[_ix(2 * hs + 1)]
            held = False
        else:
            n = hiv[_ix(hn0 + 0)]
            gpop = hfv[_ix(2 * 0 + 1)]
            # ---- pop the root: sift the last entry down from the top
            size -= 1
            fv = hfv[_ix(2 * (size))]
            gv = hfv[_ix(2 * (size) + 1)]
            nv = hiv[_ix(hn0 + size)]
            i = 0
            while True:
                c = 2 * i + 1
                if c >= size:
                    break
                if c + 1 < size:
                    # the lesser child without a branch (which child wins is unpredictable)
                    c += np.int64(_key_less_nb(hfv[_ix(2 * c + 2)], hfv[_ix(2 * c + 3)],
                                               hiv[_ix(hn0 + c + 1)],
                                               hfv[_ix(2 * c)], hfv[_ix(2 * c + 1)], hiv[_ix(hn0 + c)]))
                if _key_less(hfv[_ix(2 * c)], hfv[_ix(2 * c + 1)], hiv[_ix(hn0 + c)], fv, gv, nv):
                    hfv[_ix(2 * i)] = hfv[_ix(2 * c)]
                    hfv[_ix(2 * i + 1)] = hfv[_ix(2 * c + 1)]
                    hiv[_ix(hn0 + i)] = hiv[_ix(hn0 + c)]
                    i = c
                else:
                    break
            if size > 0:
                hfv[_ix(2 * i)] = fv
                hfv[_ix(2 * i + 1)] = gv
                hiv[_ix(hn0 + i)] = nv
        # lazy deletion: an entry is stale once its node is closed or has a smaller g
        gs = i32[_ix(og + 2 * n)]
        gd = i32[_ix(og + 2 * n + 1)]
        if u16[_ix(os_ + n)] != open_s or gpop != _g(gs, gd):
            continue
        if n == goal:
            status = np.int64(FOUND)
            break
        u16[_ix(os_ + n)] = closed_s
        expanded += 1
        if tracing:
            trace[_ix(exp_off + n)] = 1
        nr = _row(n, divm, width)
        nc = n - nr * width
        ns = 0  # successors of n, generated first, then relaxed in order
        if jps == 0:
            for k in range(8):
                dr, dc = _dir_step(k)
                m = n + dr * width + dc
                touched += 1
                if tracing:
                    trace[_ix(touch_off + m)] = 1
                if u16[_ix(os_ + m)] == BLOCKED:
                    continue
                if dr != 0 and dc != 0:
                    o1 = u16[_ix(os_ + n + dr * width)] != BLOCKED
                    o2 = u16[_ix(os_ + n + dc)] != BLOCKED
                    if cc:
                        if not o1 and not o2:
                            continue
                    elif not (o1 and o2):
                        continue
                    i32[_ix(osg + 2 * ns)] = 0
                    i32[_ix(osg + 2 * ns + 1)] = 1
                else:
                    i32[_ix(osg + 2 * ns)] = 1
                    i32[_ix(osg + 2 * ns + 1)] = 0
                i32[_ix(osn + ns)] = m
                ns += 1
        else:
            # ---- JPS: the successor directions of n (natural + forced), as a mask over DIRS
            # (the order they are tried in, 4 bits per direction in ``seq``, and as a mask)
            p = i32[_ix(op + n)]
            if p == -1:
                mask = np.int64(ALL_DIRS)
                seq = 0x76543210
                cnt = 8
            else:
                pr = _row(p, divm, width)
                adr = nr - pr
                adc = nc - (p - pr * width)
                ar = adr if adr > 0 else -adr
                ac = adc if adc > 0 else -adc
                # the direction of arrival: diagonal if |dr| == |dc|, else the dominant axis (a
                # pruned successor is reached by a diagonal then a straight run)
                if ar == ac:
                    pdr = _sign(adr)
                    pdc = _sign(adc)
                elif ar > ac:
                    pdr = _sign(adr)
                    pdc = 0
                else:
                    pdr = 0
                    pdc = _sign(adc)
                if pdr != 0 and pdc != 0:
                    # vertical, horizontal, diagonal [, the corner-cutting forced diagonals]
                    seq = _dir_index(pdr, 0) | (_dir_index(0, pdc) << 4) | (_dir_index(pdr, pdc) << 8)
                    cnt = 3
                    if cc:
                        if (u16[_ix(os_ + n - pdc)] == BLOCKED
                                and u16[_ix(os_ + n - pdc + pdr * width)] != BLOCKED):
                            seq |= _dir_index(pdr, -pdc) << (4 * cnt)
                            cnt += 1
                        if (u16[_ix(os_ + n - pdr * width)] == BLOCKED
                                and u16[_ix(os_ + n - pdr * width + pdc)] != BLOCKED):
                            seq |= _dir_index(-pdr, pdc) << (4 * cnt)
                            cnt += 1
                else:
                    # forward, then per side (perpendicular u) when forced: [side,] forward-side
                    seq = _dir_index(pdr, pdc)
                    cnt = 1
                    d = pdr * width + pdc
                    for side in range(2):
                        ur = pdc if side == 0 else -pdc
                        uc = pdr if side == 0 else -pdr
                        u = ur * width + uc
                        if cc:
                            if u16[_ix(os_ + n + u)] == BLOCKED and u16[_ix(os_ + n + u + d)] != BLOCKED:
                                seq |= _dir_index(pdr + ur, pdc + uc) << (4 * cnt)
                                cnt += 1
                        elif u16[_ix(os_ + n - d + u)] == BLOCKED and u16[_ix(os_ + n + u)] != BLOCKED:
                            seq |= (_dir_index(ur, uc) | (_dir_index(pdr + ur, pdc + uc) << 4)) << (4 * cnt)
                            cnt += 2
                mask = 0
                for k in range(cnt):
                    mask |= 1 << ((seq >> (4 * k)) & 15)
            # ---- goal shortcut: when the goal's direction is a successor direction and the goal
            # is reachable by a clear diagonal-then-straight run, it is the only successor (no
            # path through n can be shorter than g(n) + Octile)
            tdr = _sign(pgr - nr)
            tdc = _sign(pgc - nc)
            if shortcut and mask & (1 << _dir_index(tdr, tdc)):
                dgr = pgr - nr if pgr > nr else nr - pgr
                dgc = pgc - nc if pgc > nc else nc - pgc
                nd = min(dgr, dgc)
                a = n
                ok = True
                for _ in range(nd):
                    b = a + tdr * width + tdc
                    touched += 1
                    if tracing:
                        trace[_ix(touch_off + b)] = 1
                    if u16[_ix(os_ + b)] == BLOCKED:
                        ok = False
                        break
                    o1 = u16[_ix(os_ + a + tdr * width)] != BLOCKED
                    o2 = u16[_ix(os_ + a + tdc)] != BLOCKED
                    if cc:
                        if not o1 and not o2:
                            ok = False
                            break
                    elif not (o1 and o2):
                        ok = False
                        break
                    a = b
                rest = max(dgr, dgc) - nd
                if ok and rest > 0:
                    # a clear straight run of ``rest`` cells from a (first blocked cell beyond it?)
                    if dgr > dgc:
                        sdr = tdr
                        sdc = 0
                    else:
                        sdr = 0
                        sdc = tdc
                    ar_ = _row(a, divm, width)
                    ac_ = a - ar_ * width
                    if sdr == 0:
                        lb = 1 + ar_ * rw
                        p0 = ac_
                        dirn = sdc
                    else:
                        lb = cbase + ac_ * cw
                        p0 = ar_
                        dirn = sdr
                    q0 = p0 + dirn
                    wq = q0 >> 6
                    first = True
                    while True:
                        stop = ~u64[_ix(ob + lb + wq)]
                        if dirn > 0:
                            if first:
                                stop &= ONES << np.uint64(q0 & 63)
                            if stop != 0:
                                pos = wq * 64 + np.int64(trailing_zeros(stop))
                                kk = pos - p0
                                break
                            wq += 1
                        else:
                            if first:
                                stop &= ONES >> np.uint64(63 - (q0 & 63))
                            if stop != 0:
                                pos = wq * 64 + 63 - np.int64(leading_zeros(stop))
                                kk = p0 - pos
                                break
                            wq -= 1
                        first = False
                    seen = rest if rest < kk else kk
                    touched += seen
                    if tracing:
                        step = sdr * width + sdc
                        for t in range(1, seen + 1):
                            trace[_ix(touch_off + a + t * step)] = 1
                    ok = kk > rest
                if ok:
                    i32[_ix(osn + 0)] = goal
                    i32[_ix(osg + 0)] = rest
                    i32[_ix(osg + 1)] = nd
                    ns = 1
                    cnt = 0
            for kd in range(cnt):
                k = (seq >> (4 * kd)) & 15
                dr, dc = _dir_step(k)
                diagonal = dr != 0 and dc != 0
                a = n
                b = n
                br = nr
                bc = nc
                i = 0  # diagonal steps taken
                while True:
                    if diagonal:
                        # one diagonal step a -> b; stop when it is illegal (free bits of the rows)
                        b = a + dr * width + dc
                        i += 1
                        touched += 1
                        if tracing:
                            trace[_ix(touch_off + b)] = 1
                        nbr = br + dr
                        nbc = bc + dc
                        rowb = u64[_ix(ob + 1 + nbr * rw + (nbc >> 6))] >> np.uint64(nbc & 63)
                        if (rowb & np.uint64(1)) == 0:
                            break
                        o1 = ((u64[_ix(ob + 1 + nbr * rw + (bc >> 6))] >> np.uint64(bc & 63))
                              & np.uint64(1)) != 0
                        o2 = ((u64[_ix(ob + 1 + br * rw + (nbc >> 6))] >> np.uint64(nbc & 63))
                              & np.uint64(1)) != 0
                        br = nbr
                        bc = nbc
                        if cc:
                            if not o1 and not o2:
                                break
                        elif not (o1 and o2):
                            break
                        if b == goal:
                            i32[_ix(osn + ns)] = b
                            i32[_ix(osg + 2 * ns)] = 0
                            i32[_ix(osg + 2 * ns + 1)] = i
                            ns += 1
                            break
                        if cc and ((u16[_ix(os_ + b - dc)] == BLOCKED
                                    and u16[_ix(os_ + b - dc + dr * width)] != BLOCKED)
                                   or (u16[_ix(os_ + b - dr * width)] == BLOCKED
                                       and u16[_ix(os_ + b - dr * width + dc)] != BLOCKED)):
                            i32[_ix(osn + ns)] = b
                            i32[_ix(osg + 2 * ns)] = 0
                            i32[_ix(osg + 2 * ns + 1)] = i
                            ns += 1
                            break
                    stop_walk = False
                    for sub in range(2 if diagonal else 1):
                        # ---- one block-based straight scan from b along (sdr, sdc)
                        if not diagonal:
                            sdr = dr
                            sdc = dc
                        elif sub == 0:
                            sdr = dr
                            sdc = 0
                        else:
                            sdr = 0
                            sdc = dc
                        if sdr == 0:
                            # stop set of the row, E (set 0) or W (set 1); free bits for the stop cell
                            lb = (0 if sdc > 0 else srow) + br * rw
                            fb = 1 + br * rw
                            p0 = bc
                            dirn = sdc
                            gon = br == pgr
                            gpos = pgc
                        else:
                            lb = (2 * srow if sdr > 0 else 2 * srow + scol) + bc * cw
                            fb = cbase + bc * cw
                            p0 = br
                            dirn = sdr
                            gon = bc == pgc
                            gpos = pgr
                        q0 = p0 + dirn
                        wq = q0 >> 6
                        if dirn > 0:
                            w = u64[_ix(ost + lb + wq)] & (ONES << np.uint64(q0 & 63))
                            while w == 0:
                                wq += 1
                                w = u64[_ix(ost + lb + wq)]
                            tz = np.int64(trailing_zeros(w))
                            kk = wq * 64 + tz - p0
                        else:
                            w = u64[_ix(ost + lb + wq)] & (ONES >> np.uint64(63 - (q0 & 63)))
                            while w == 0:
                                wq -= 1
                                w = u64[_ix(ost + lb + wq)]
                            tz = 63 - np.int64(leading_zeros(w))
                            kk = p0 - (wq * 64 + tz)
                        blocked = ((u64[_ix(ob + fb + wq)] >> np.uint64(tz)) & np.uint64(1)) == 0
                        hit = not blocked
                        if gon:
                            j = (gpos - p0) * dirn
                            if 0 < j <= kk:
                                kk = j
                                hit = True
                        touched += kk
                        step = sdr * width + sdc
                        if tracing:
                            for t in range(1, kk + 1):
                                trace[_ix(touch_off + b + t * step)] = 1
                        if not hit:
                            continue
                        if not diagonal:
                            i32[_ix(osn + ns)] = b + kk * step
                            i32[_ix(osg + 2 * ns)] = kk
                            i32[_ix(osg + 2 * ns + 1)] = 0
                            ns += 1
                        elif prune:
                            # intermediate pruning: the straight jump point is n's successor,
                            # reached by i diagonal steps then kk straight ones
                            i32[_ix(osn + ns)] = b + kk * step
                            i32[_ix(osg + 2 * ns)] = kk
                            i32[_ix(osg + 2 * ns + 1)] = i
                            ns += 1
                        else:
                            i32[_ix(osn + ns)] = b
                            i32[_ix(osg + 2 * ns)] = 0
                            i32[_ix(osg + 2 * ns + 1)] = i
                            ns += 1
                            stop_walk = True
                            break
                    if not diagonal or stop_walk:
                        break
                    a = b
        # ---- relax the successors: a node's g (and parent) changes only on a strict improvement
        for k in range(ns):
            m = i32[_ix(osn + k)]
            ms = gs + i32[_ix(osg + 2 * k)]
            md = gd + i32[_ix(osg + 2 * k + 1)]
            ng = _g(ms, md)
            s = u16[_ix(os_ + m)]
            if s == open_s:
                if not ng < _g(i32[_ix(og + 2 * m)], i32[_ix(og + 2 * m + 1)]):
                    continue
            elif s == closed_s:
                if not reopen or not ng < _g(i32[_ix(og + 2 * m)], i32[_ix(og + 2 * m + 1)]):
                    continue
                u16[_ix(os_ + m)] = open_s
                generated += 1
            else:
                u16[_ix(os_ + m)] = open_s
                generated += 1
            i32[_ix(og + 2 * m)] = ms
            i32[_ix(og + 2 * m + 1)] = md
            i32[_ix(op + m)] = n
            mr = _row(m, divm, width)
            if exact:
                fv = _f_exact(ms, md, mr - pgr, m - mr * width - pgc)
            else:
                hv = _h(mr - pgr, m - mr * width - pgc, hmode)
                if hmode == 3:
                    hv = hv * _density_factor(u64, ob, rw, rows, cols, mr, m - mr * width, hk, ignore, alpha)
                fv = ng + weight * hv
            if hold:
                if not held and (size == 0 or _key_less(fv, ng, m, hfv[_ix(0)], hfv[_ix(1)], hiv[_ix(hn0)])):
                    held = True
                    hfv[_ix(2 * hs)] = fv
                    hfv[_ix(2 * hs + 1)] = ng
                    hiv[_ix(hn0 + hs)] = m
                    continue
                if held and _key_less(fv, ng, m, hfv[_ix(2 * hs)], hfv[_ix(2 * hs + 1)], hiv[_ix(hn0 + hs)]):
                    # m is the new least entry: the held one goes into the heap
                    fh = hfv[_ix(2 * hs)]
                    gh = hfv[_ix(2 * hs + 1)]
                    nh = hiv[_ix(hn0 + hs)]
                    hfv[_ix(2 * hs)] = fv
                    hfv[_ix(2 * hs + 1)] = ng
                    hiv[_ix(hn0 + hs)] = m
                    fv = fh
                    ng = gh
                    m = nh
            if size == hs:
                hdr[H_STATUS] = HEAP_FULL
                return HEAP_FULL, 0, 0, 0, 0, 0, 0, 0, 0
            i = size
            size += 1
            if size > peak:
                peak = size
            while i > 0:
                q = (i - 1) >> 1
                if _key_less(fv, ng, m, hfv[_ix(2 * q)], hfv[_ix(2 * q + 1)], hiv[_ix(hn0 + q)]):
                    hfv[_ix(2 * i)] = hfv[_ix(2 * q)]
                    hfv[_ix(2 * i + 1)] = hfv[_ix(2 * q + 1)]
                    hiv[_ix(hn0 + i)] = hiv[_ix(hn0 + q)]
                    i = q
                else:
                    break
            hfv[_ix(2 * i)] = fv
            hfv[_ix(2 * i + 1)] = ng
            hiv[_ix(hn0 + i)] = m
    hdr[H_EXP] = expanded
    hdr[H_GENR] = generated
    hdr[H_TOUCH] = touched
    hdr[H_HPEAK] = peak
    hdr[H_GOAL] = goal
    hdr[H_STATUS] = status
    nd_tot = 0
    ns_tot = 0
    njumps = 0
    chain_at = -1
    if status == FOUND:
        # the path's step counts and the chain length (a diagonal-then-straight segment adds its
        # turning cell to the jump points)
        # and, for the 8-neighbour planners (every node a path cell), the turning points
        m = 0
        turns = 0
        last = 0
        v = goal
        while True:
            m += 1
            p = i32[_ix(op + v)]
            if p == -1:
                break
            vr = _row(v, divm, width)
            prr = _row(p, divm, width)
            ar = vr - prr if vr > prr else prr - vr
            vc = v - vr * width
            pc = p - prr * width
            ac = vc - pc if vc > pc else pc - vc
            mn = min(ar, ac)
            mx = max(ar, ac)
            nd_tot += mn
            ns_tot += mx - mn
            if mn > 0 and mx > mn:
                m += 1
            if v - p != last and last != 0:
                turns += 1
            last = v - p
            v = p
        hdr[H_NDIAG] = nd_tot
        hdr[H_NSTR] = ns_tot
        hdr[H_CHAIN] = m
        njumps = m if jps else min(m, 2) + turns
        if cfg[C_KEEP] != 0.0:
            chain_at = hdr[H_AUSED]
            if chain_at + m <= hdr[H_ACAP]:
                arena = numba.carray(_ptr(hdr[H_ARENA], np.int64), (hdr[H_ACAP], 2))
                parent = numba.carray(_ptr(base + 4 * op, np.int32), n_cells)
                _write_chain(hdr, parent, width, arena, chain_at, m)
                hdr[H_AUSED] = chain_at + m
            else:
                chain_at = -1  # the arena is full: the caller starts a new one and copies the chain
    elapsed = 0
    if clock:
        _clock_gettime(CLOCK_THREAD_CPUTIME_ID, tsp)
        elapsed = hdr[H_TS] * 1_000_000_000 + hdr[H_TS + 1] - t_start
    return status, expanded, generated, touched, nd_tot, ns_tot, chain_at, elapsed, njumps


@numba.njit(cache=True)
def search_kernel(mem, cfg_addr, trace_addr, sr, sc, gr, gc):
    """One query from (sr, sc) to (gr, gc) (unpadded cells).

    Returns ``(status, expanded, generated, touched, diagonal steps, straight steps, chain row,
    nanoseconds of the search, number of jump points)`` (status ``FOUND``; ``NOT_FOUND``;
    ``HEAP_FULL``: grow the heap and run again; negative: start or goal outside the map or
    blocked), also in the header. With ``C_KEEP`` a found query's chain (``H_CHAIN`` rows: the
    jump points, or for the 8-neighbour planners every path cell) is appended to the arena, at
    the returned row; -1 if it did not fit (or without ``C_KEEP``).

    ``mem``: the map's buffer (module docstring, with the stop bit sets of the diagonal rule in
    use, :func:`homenav.search.core.build_stops`; its header gives the open list's buffer, 20
    bytes per entry, at least 2: the last entry is the held slot, see below; the workspace's has
    at least 9); ``cfg_addr``: the address of the planner's settings (``N_CFG`` float64, ``C_*``
    slots); ``trace_addr``: when tracing, the address of 2 x cells uint8 (expanded, touched
    masks), else unused. Addresses, not arrays: the three array arguments this spares cost the
    call 0.11-0.15 us to convert (measured); the caller keeps those buffers alive during the
    call. Writes the counts, the path's diagonal / straight steps and chain length into the
    header. Start and goal are checked here (status < 0 names which is outside or blocked), so
    the caller need not.
    """
    return _search(mem, cfg_addr, trace_addr, sr, sc, gr, gc, -1, -1)


@numba.njit(cache=True)
def search_plain(mem, cfg_addr, trace_addr, sr, sc, gr, gc):
    """:func:`search_kernel` compiled for no corner cutting and no tracing (what planners mostly run)."""
    return _search(mem, cfg_addr, trace_addr, sr, sc, gr, gc, 0, 0)


@numba.njit(cache=True)
def turning_points(path):
    """Start, every cell where the move direction changes, and goal, of an 8-neighbour path."""
    k = path.shape[0]
    if k <= 2:
        return path.copy()
    keep = np.zeros(k, dtype=np.bool_)
    keep[0] = True
    keep[k - 1] = True
    for i in range(1, k - 1):
        if (path[i, 0] - path[i - 1, 0] != path[i + 1, 0] - path[i, 0]) or (
            path[i, 1] - path[i - 1, 1] != path[i + 1, 1] - path[i, 1]
        ):
            keep[i] = True
    return path[keep]


@numba.njit(cache=True)
def batch_kernel(mem, cfg, starts, goals, out_i, out_f, chain_buf):
    """Run ``len(starts)`` queries in a row; per query ``out_i[q] = (status, expanded, generated,
    touched, chain offset, chain length)`` and ``out_f[q] = cost``, the jump points appended to
    ``chain_buf`` (rows of (row, col)). Stops early (returning the index) at the first query that
    needs a larger heap or chain buffer, or whose start / goal is bad; else returns len(starts).
    """
    hdr = mem[: HEADER * 8].view(np.int64)
    width = hdr[H_WIDTH]
    n_cells = hdr[H_N]
    parent = mem[hdr[H_OP]: hdr[H_OP] + 4 * n_cells].view(np.int32)
    nq = starts.shape[0]
    used = 0
    cap = chain_buf.shape[0]
    # one clock read before and one after the loop (``cfg``'s C_CLOCK is off: the queries do not
    # time themselves); the header's clock slots are reused, so the start is kept here
    tsp = mem.ctypes.data + 8 * H_TS
    _clock_gettime(CLOCK_THREAD_CPUTIME_ID, tsp)
    t0 = hdr[H_TS] * 1_000_000_000 + hdr[H_TS + 1]
    # the kernel compiled for these settings, by the rule of core.kernel_variant (a batch does
    # not trace)
    plain = cfg[C_CC] == 0.0 and cfg[C_TRACE] == 0.0
    ca = cfg.ctypes.data
    for q in range(nq):
        if plain:
            st = search_plain(mem, ca, 0, starts[q, 0], starts[q, 1], goals[q, 0], goals[q, 1])[0]
        else:
            st = search_kernel(mem, ca, 0, starts[q, 0], starts[q, 1], goals[q, 0], goals[q, 1])[0]
        out_i[q, 0] = st
        if st < 0:
            _batch_clock(mem, hdr, t0)
            return q
        out_i[q, 1] = hdr[H_EXP]
        out_i[q, 2] = hdr[H_GENR]
        out_i[q, 3] = hdr[H_TOUCH]
        out_i[q, 4] = used
        if st == FOUND:
            m = hdr[H_CHAIN]
            out_f[q] = hdr[H_NDIAG] * SQRT2 + hdr[H_NSTR]
            if used + m > cap:
                # chain buffer full: the search tree of query q is still in the workspace, so the
                # caller grows the buffer and writes q's chain with chain_kernel (no search again)
                out_i[q, 0] = CHAIN_FULL
                _batch_clock(mem, hdr, t0)
                return q
            _write_chain(hdr, parent, width, chain_buf, used, m)
            out_i[q, 5] = m
            used += m
        else:
            out_f[q] = np.inf
            out_i[q, 5] = 0
    _batch_clock(mem, hdr, t0)
    return nq


@numba.njit(cache=True)
def _write_chain(hdr, parent, width, chain_buf, used, m):
    """Write the last query's ``m`` jump points (its search chain with the turning cell of every
    diagonal-then-straight segment) into ``chain_buf[used:used + m]``, backwards from the goal.
    Each node's row is found once, by ``_row``'s multiplication, as in the search."""
    divm = hdr[H_DIVM]
    v = hdr[H_GOAL]
    r = _row(v, divm, width)
    c = v - r * width
    i = used + m - 1
    while True:
        chain_buf[i, 0] = r - 1
        chain_buf[i, 1] = c - 1
        i -= 1
        p = parent[v]
        if p == -1:
            break
        pr = _row(p, divm, width)
        pc = p - pr * width
        ar = r - pr if r > pr else pr - r
        ac = c - pc if c > pc else pc - c
        if min(ar, ac) > 0 and ar != ac:
            nd = min(ar, ac)
            chain_buf[i, 0] = pr - 1 + nd * _sign(r - pr)
            chain_buf[i, 1] = pc - 1 + nd * _sign(c - pc)
            i -= 1
        v = p
        r = pr
        c = pc


@numba.njit(cache=True)
def chain_kernel(mem, chain_buf):
    """Write the jump points of the workspace's last found query into ``chain_buf`` (at least
    ``H_CHAIN`` rows); returns how many. What a batch does when its chain buffer was full."""
    hdr = mem[: HEADER * 8].view(np.int64)
    n_cells = hdr[H_N]
    parent = mem[hdr[H_OP]: hdr[H_OP] + 4 * n_cells].view(np.int32)
    m = hdr[H_CHAIN]
    _write_chain(hdr, parent, hdr[H_WIDTH], chain_buf, 0, m)
    return m


@numba.njit(cache=True)
def expand_chain(chain, path):
    """Every cell of the route through the cells of ``chain`` ``(m, 2)``, each segment straight or
    diagonal (jump points with their turning cells), into ``path`` ``(k, 2)``; returns the cells
    written, or -1 (nothing past ``path``'s end) if the segments need more than ``k``."""
    k = path.shape[0]
    if chain.shape[0] == 0 or k == 0:
        return 0
    r = chain[0, 0]
    c = chain[0, 1]
    path[0, 0] = r
    path[0, 1] = c
    i = 0
    for j in range(1, chain.shape[0]):
        dr = _sign(chain[j, 0] - r)
        dc = _sign(chain[j, 1] - c)
        n = max(abs(chain[j, 0] - r), abs(chain[j, 1] - c))
        if i + n >= k:
            return -1
        for _ in range(n):
            r += dr
            c += dc
            i += 1
            path[i, 0] = r
            path[i, 1] = c
    return i + 1


@numba.njit(cache=True)
def _batch_clock(mem, hdr, t0):
    """Store the thread CPU nanoseconds since ``t0`` in the header's batch slot."""
    _clock_gettime(CLOCK_THREAD_CPUTIME_ID, mem.ctypes.data + 8 * H_TS)
    hdr[H_BNS] = hdr[H_TS] * 1_000_000_000 + hdr[H_TS + 1] - t0
