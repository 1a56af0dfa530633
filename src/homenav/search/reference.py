"""Plain-Python A* and JPS with exactly the kernel's semantics (slow; kept for tests).

What it computes: the same search as :func:`homenav.search.core.search` - same successor order,
same tie-breaking (pop least (f, -g, row, col)), the same float expressions of g and f (from step
counts, :func:`g_value`, :func:`f_value`), parent changed only on strict improvement, same
reopen rule, same diagonal rule, same jump rules (successor directions in the same order; with
``prune`` the goal shortcut and intermediate pruning, with ``goal_shortcut`` the shortcut alone)
and the same ``touched`` count - so a test can demand
equal cost, path, jump points, expansions and generations from the numba kernel. Both use a binary
heap with lazy deletion (here ``heapq``) on the same total order; this one scans jumps cell by
cell where the kernel reads 64 cells per word from bit sets.
Complexity: as the kernel, with Python's constant factor (~100x slower).
References: Hart, Nilsson, Raphael 1968 (A*); Harabor & Grastien 2011 / 2014 (JPS).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from homenav.search import heuristics as H
from homenav.search.core import DIRS

SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class RefResult:
    found: bool
    path: list[tuple[int, int]]
    jump_points: list[tuple[int, int]]
    cost_cells: float
    expanded: int
    generated: int
    touched: int
    #: the cells expanded and the cells touched (each once; out-of-map cells a scan ran into included)
    expanded_cells: frozenset = frozenset()
    touched_cells: frozenset = frozenset()


def _sign(x: int) -> int:
    return (x > 0) - (x < 0)


def reference_search(occupied, start, goal, *, jps: bool = False, heuristic: str = "octile",
                     weight: float = 1.0, alpha: float = 0.0, density=None, corner_cutting: bool = False,
                     reopen: bool = False, prune: bool = False, goal_shortcut: bool = False) -> RefResult:
    """Best-first search on bool grid ``occupied`` from ``start`` to ``goal`` ((row, col)).

    ``heuristic`` is ``zero``, ``octile``, ``euclidean`` or ``adaptive`` (needs ``density``, the
    rows x cols rho array, and ``alpha``). ``prune`` (JPS only): intermediate pruning of diagonal
    jump points and the goal shortcut, as the kernel's; ``goal_shortcut``: the shortcut alone.
    """
    occ = np.asarray(occupied, dtype=bool)
    rows, cols = occ.shape
    cc = corner_cutting
    gr, gc = goal
    goal = (int(gr), int(gc))
    start = (int(start[0]), int(start[1]))

    def free(r: int, c: int) -> bool:
        return 0 <= r < rows and 0 <= c < cols and not occ[r, c]

    def h(node) -> float:
        dr, dc = node[0] - gr, node[1] - gc
        if heuristic == "zero":
            return H.zero(dr, dc)
        if heuristic == "octile":
            return H.octile(dr, dc)
        if heuristic == "euclidean":
            return H.euclidean(dr, dc)
        if heuristic == "adaptive":
            return H.adaptive(dr, dc, float(density[node]), alpha)
        raise ValueError(heuristic)

    def diagonal_ok(r, c, dr, dc) -> bool:
        o1, o2 = free(r + dr, c), free(r, c + dc)
        return (o1 or o2) if cc else (o1 and o2)

    touched = 0
    touched_cells: set = set()

    def jump_straight(r, c, dr, dc):
        nonlocal touched
        ur, uc = dc, dr
        while True:
            br, bc = r + dr, c + dc
            touched += 1
            touched_cells.add((br, bc))
            if not free(br, bc):
                return None
            if (br, bc) == goal:
                return br, bc
            for sr, sc in ((ur, uc), (-ur, -uc)):
                if cc:
                    if not free(br + sr, bc + sc) and free(br + sr + dr, bc + sc + dc):
                        return br, bc
                elif not free(r + sr, c + sc) and free(br + sr, bc + sc):
                    return br, bc
            r, c = br, bc

    def jump_diagonal(r, c, dr, dc, gn):
        """The successors (cell, g) found along the diagonal ray from (r, c)."""
        nonlocal touched
        out = []
        i = 0
        while True:
            br, bc = r + dr, c + dc
            i += 1
            touched += 1
            touched_cells.add((br, bc))
            if not free(br, bc) or not diagonal_ok(r, c, dr, dc):
                return out
            if (br, bc) == goal:
                return out + [((br, bc), (gn[0], gn[1] + i))]
            if cc and (
                (not free(br, bc - dc) and free(br + dr, bc - dc))
                or (not free(br - dr, bc) and free(br - dr, bc + dc))
            ):
                return out + [((br, bc), (gn[0], gn[1] + i))]
            for sdr, sdc in ((dr, 0), (0, dc)):
                m = jump_straight(br, bc, sdr, sdc)
                if m is None:
                    continue
                if not prune:
                    return out + [((br, bc), (gn[0], gn[1] + i))]
                k = abs(m[0] - br) + abs(m[1] - bc)
                out.append((m, (gn[0] + k, gn[1] + i)))
            r, c = br, bc

    def jps_dirs(n, p):
        """n's successor directions (natural and forced), in the order they are tried."""
        if p is None:
            return list(DIRS)
        r, c = n
        adr, adc = r - p[0], c - p[1]
        if abs(adr) == abs(adc):
            dr, dc = _sign(adr), _sign(adc)
        elif abs(adr) > abs(adc):
            dr, dc = _sign(adr), 0
        else:
            dr, dc = 0, _sign(adc)
        if dr and dc:
            out = [(dr, 0), (0, dc), (dr, dc)]
            if cc:
                if not free(r, c - dc) and free(r + dr, c - dc):
                    out.append((dr, -dc))
                if not free(r - dr, c) and free(r - dr, c + dc):
                    out.append((-dr, dc))
            return out
        out = [(dr, dc)]
        ur, uc = dc, dr
        for sr, sc in ((ur, uc), (-ur, -uc)):
            if cc:
                if not free(r + sr, c + sc) and free(r + sr + dr, c + sc + dc):
                    out.append((dr + sr, dc + sc))
            elif not free(r - dr + sr, c - dc + sc) and free(r + sr, c + sc):
                out += [(sr, sc), (dr + sr, dc + sc)]
        return out

    def shortcut_to_goal(n, gn):
        """(goal, g) if the goal is reachable from n by a clear diagonal-then-straight run."""
        nonlocal touched
        r, c = n
        tdr, tdc = _sign(gr - r), _sign(gc - c)
        nd = min(abs(gr - r), abs(gc - c))
        rest = max(abs(gr - r), abs(gc - c)) - nd
        for _ in range(nd):
            br, bc = r + tdr, c + tdc
            touched += 1
            touched_cells.add((br, bc))
            if not free(br, bc) or not diagonal_ok(r, c, tdr, tdc):
                return None
            r, c = br, bc
        sdr, sdc = (tdr, 0) if abs(gr - n[0]) > abs(gc - n[1]) else (0, tdc)
        for _ in range(rest):
            r, c = r + sdr, c + sdc
            touched += 1
            touched_cells.add((r, c))
            if not free(r, c):
                return None
        return goal, (gn[0] + rest, gn[1] + nd)

    # g as (straight steps, diagonal steps): its float is always the same expression of the two
    # counts, so equal-cost routes tie exactly (see :func:`f_value`)
    g = {start: (0, 0)}
    parent: dict = {start: None}
    closed: set = set()
    exact = heuristic == "octile" and weight == 1.0

    def f_of(m, ng) -> float:
        if exact:
            return f_value(ng[0], ng[1], m[0] - gr, m[1] - gc)
        return g_value(*ng) + weight * h(m)

    heap = [(f_of(start, (0, 0)), -0.0, start[0], start[1])]
    expanded, generated = 0, 1
    expanded_cells: set = set()
    found = False

    def relax(m, n, ng) -> None:
        # an improvement of an open node is a decrease-key in the kernel, not a new generation
        nonlocal generated
        gv = g_value(*ng)
        if m in g:
            if not gv < g_value(*g[m]):
                return
            if m in closed:
                if not reopen:
                    return
                closed.discard(m)
                generated += 1
        else:
            generated += 1
        g[m] = ng
        parent[m] = n
        heapq.heappush(heap, (f_of(m, ng), -gv, m[0], m[1]))

    while heap:
        _, neg_g, r, c = heapq.heappop(heap)
        n = (r, c)
        if n in closed or -neg_g != g_value(*g[n]):
            continue
        if n == goal:
            found = True
            break
        closed.add(n)
        expanded += 1
        expanded_cells.add(n)
        gn = g[n]
        if not jps:
            for dr, dc in DIRS:
                m = (r + dr, c + dc)
                touched += 1
                touched_cells.add(m)
                if not free(*m):
                    continue
                if dr and dc:
                    if not diagonal_ok(r, c, dr, dc):
                        continue
                    ng = (gn[0], gn[1] + 1)
                else:
                    ng = (gn[0] + 1, gn[1])
                relax(m, n, ng)
            continue
        dirs = jps_dirs(n, parent[n])
        if (prune or goal_shortcut) and (_sign(gr - r), _sign(gc - c)) in dirs:
            hit = shortcut_to_goal(n, gn)
            if hit is not None:
                relax(hit[0], n, hit[1])
                continue
        succs = []
        for dr, dc in dirs:
            if dr == 0 or dc == 0:
                m = jump_straight(r, c, dr, dc)
                if m is not None:
                    succs.append((m, (gn[0] + abs(m[0] - r) + abs(m[1] - c), gn[1])))
            else:
                succs.extend(jump_diagonal(r, c, dr, dc, gn))
        for m, ng in succs:
            relax(m, n, ng)
    if not found:
        return RefResult(False, [], [], math.inf, expanded, generated, touched, frozenset(expanded_cells),
                         frozenset(touched_cells))
    chain = [goal]
    while parent[chain[-1]] is not None:
        chain.append(parent[chain[-1]])
    chain.reverse()
    path = [chain[0]]
    ndiag = nstraight = 0
    for a, b in zip(chain, chain[1:], strict=False):
        dr, dc = b[0] - a[0], b[1] - a[1]
        sr, sc = _sign(dr), _sign(dc)
        nd = min(abs(dr), abs(dc))
        ns = max(abs(dr), abs(dc)) - nd
        rr, cc_ = a
        for _ in range(nd):
            rr, cc_ = rr + sr, cc_ + sc
            path.append((rr, cc_))
        tr, tc = (sr, 0) if abs(dr) > abs(dc) else (0, sc)
        for _ in range(ns):
            rr, cc_ = rr + tr, cc_ + tc
            path.append((rr, cc_))
        ndiag += nd
        nstraight += ns
    jumps = with_turning_cells(chain) if jps else turning_points(path)
    return RefResult(True, path, jumps, ndiag * SQRT2 + nstraight, expanded, generated, touched,
                     frozenset(expanded_cells), frozenset(touched_cells))


def g_value(straight: int, diagonal: int) -> float:
    """The float of a cost of ``straight`` unit and ``diagonal`` sqrt 2 steps, as the kernel computes it."""
    return float(straight) + float(diagonal) * SQRT2


def f_value(straight: int, diagonal: int, dr: int, dc: int) -> float:
    """g + Octile h of offset (dr, dc) to the goal, summed as counts first: every node on an optimal
    route has the same counts (sqrt 2 is irrational), hence the bit-identical f that lets the tie
    break on g act."""
    dr, dc = abs(dr), abs(dc)
    return g_value(straight + max(dr, dc) - min(dr, dc), diagonal + min(dr, dc))


def turning_points(path: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Start, the cells where the move direction changes, and goal."""
    if len(path) <= 2:
        return list(path)
    out = [path[0]]
    for a, b, c in zip(path, path[1:], path[2:], strict=False):
        if (b[0] - a[0], b[1] - a[1]) != (c[0] - b[0], c[1] - b[1]):
            out.append(b)
    out.append(path[-1])
    return out


def with_turning_cells(chain: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The chain with the turning cell of every diagonal-then-straight segment inserted."""
    out = list(chain[:1])
    for a, b in zip(chain, chain[1:], strict=False):
        dr, dc = b[0] - a[0], b[1] - a[1]
        nd = min(abs(dr), abs(dc))
        if nd and abs(dr) != abs(dc):
            out.append((a[0] + nd * _sign(dr), a[1] + nd * _sign(dc)))
        out.append(b)
    return out
