"""Plain-Python cost-to-go estimates on the 8-connected grid (used by :mod:`homenav.search.reference`).

They evaluate exactly the same floating-point expressions as the numba kernel in
:mod:`homenav.search.core`, so the reference reproduces its f values bit for bit.

* ``octile``: max(dr, dc) + (sqrt 2 - 1) * min(dr, dc), the exact obstacle-free distance
  (admissible and consistent);
* ``euclidean``: sqrt(dr^2 + dc^2) (admissible and consistent, weaker than Octile);
* ``adaptive``: octile * (1 + alpha * (1 - rho)), the paper's heuristic (SPEC section 2), at most
  (1 + alpha) * octile, not consistent in general.
"""

from __future__ import annotations

import math

SQRT2 = math.sqrt(2.0)


def zero(dr: int, dc: int) -> float:
    return 0.0


def octile(dr: int, dc: int) -> float:
    dr, dc = abs(dr), abs(dc)
    return max(dr, dc) + (SQRT2 - 1.0) * min(dr, dc)


def euclidean(dr: int, dc: int) -> float:
    return math.sqrt(dr * dr + dc * dc)


def adaptive(dr: int, dc: int, rho: float, alpha: float) -> float:
    return octile(dr, dc) * (1.0 + alpha * (1.0 - rho))
