"""The search kernel's memory layout and codes: plain constants, no numba (so the compiled kernels
can be loaded without it; see :mod:`homenav.search.kernels` and :mod:`homenav.search.aot`)."""

from __future__ import annotations

import math

SQRT2 = math.sqrt(2.0)
BLOCKED = 65535
GEN_LIMIT = 32766  # 2 * gen + 1 stays below BLOCKED

# header slots (int64)
H_ROWS, H_COLS, H_WIDTH, H_N, H_RW, H_CW = 0, 1, 2, 3, 4, 5
H_OG, H_OP, H_OS, H_OR, H_OC, H_OSN, H_OSG, H_SCAP, H_NWORDS = 6, 7, 8, 9, 10, 11, 12, 13, 14
H_GEN = 15
# outputs of the last query
H_STATUS, H_EXP, H_GENR, H_TOUCH, H_NDIAG, H_NSTR, H_CHAIN, H_HPEAK, H_GOAL = range(16, 25)
# the stop bit sets (byte offsets of the no-corner-cutting and corner-cutting ones, 0 if not built;
# words per rule)
H_OST0, H_OST1, H_NST = 25, 26, 27
# the kernel's clock (a struct timespec: seconds, nanoseconds) and a batch's total search time (ns)
H_TS, H_BNS = 28, 30
# ceil(2^40 / width) when (id * it) >> 40 == id // width for every padded id (else 0)
H_DIVM = 31
# the open list's buffer (a second array, grown by the caller): its address and capacity in entries;
# kept here, not passed per query: with the settings and trace masks also passed as addresses, the
# compiled call converts one array argument instead of four (0.11-0.15 us less per call, measured)
H_HEAP, H_HCAP = 32, 33
# the chain arena (int64 rows of (row, col), a third array): its address, rows, and rows used. With
# ``C_KEEP`` the search appends each found query's chain (its jump points, or every path cell for
# the 8-neighbour planners) there, so a result never depends on the search tree the next query
# overwrites
H_ARENA, H_ACAP, H_AUSED = 34, 35, 36
# the configuration array of a planner (float64): successor mode, heuristic, corner cutting, reopen,
# prune, trace, the weight, and for the adaptive heuristic alpha, the density window and whether
# cells beyond the map are left out (``density_outside="ignore"``), and whether the search reads
# its own clock (a batch reads it once around all its queries instead: each read of the thread's
# CPU clock is a system call, about 0.8 us here, which would double a short query's cost)
C_JPS, C_HMODE, C_CC, C_REOPEN, C_PRUNE, C_TRACE, C_WEIGHT, C_ALPHA, C_WINDOW, C_IGNORE, C_CLOCK = range(11)
# and the goal shortcut (on with ``goal_shortcut`` or ``prune``), and whether a found query's chain
# is appended to the arena (``plan()``; a batch writes its own buffer)
C_SHORTCUT, C_KEEP = 11, 12
HEADER = 37
#: settings per planner (float64 slots ``C_*``)
N_CFG = 13

#: kernel status codes
FOUND, NOT_FOUND, HEAP_FULL = 1, 0, -1
#: batch status of a found query whose jump points did not fit the chain buffer
CHAIN_FULL = -2
START_OUTSIDE, START_BLOCKED, GOAL_OUTSIDE, GOAL_BLOCKED = -10, -11, -12, -13

#: The fixed successor order (row step, col step): N, E, S, W, NE, SE, SW, NW.
DIRS = ((-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1))
