"""What every global planner returns, and the interface every planner implements."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

_setattr = object.__setattr__


def _core_not_loaded(result: PlanResult) -> None:
    raise RuntimeError("homenav.search.core is not loaded")


@dataclass(frozen=True, eq=False)
class PlanResult:
    """One grid query's answer.

    Attributes:
        planner: the registry name of the planner that produced it.
        found: False if the goal is unreachable from the start (then path is empty, cost inf).
        path: ``(k, 2)`` int array of every cell ``(row, col)`` from start to goal, each step an
            8-neighbour move.
        jump_points: ``(m, 2)`` int array, start .. goal: JPS's jump points (with the turning cell
            of every diagonal-then-straight jump, so each segment is straight or diagonal); for
            non-JPS planners the turning points of ``path`` (cells where the move direction changes).
        cost_cells: path cost in cells (straight 1, diagonal sqrt 2).
        length_m: ``cost_cells * resolution_m``.
        expanded: nodes popped from the open list and expanded.
        generated: nodes pushed onto the open list (including re-pushes on improvement).
        touched: cells visited by the successor generator (for JPS: every cell a jump scanned);
            the honest work measure across planners.
        time_s: thread CPU time of the search proper, measured by the kernel
            (CLOCK_THREAD_CPUTIME_ID, so time the thread spends descheduled on a shared machine is
            not counted; not the per-map preprocessing, not the Python call).
        reason: empty if found, else why not (e.g. "goal unreachable from start").

    A found result made by the search kernel is a read-only subclass whose ``path`` and
    ``jump_points`` are built on first access from the chain the kernel kept for it (see
    :mod:`homenav.search.core`); the values are the same. Either array may be a view into that
    chain's buffer: copy it before changing it in place if other code reads the result too.

    >>> import numpy as np
    >>> r = PlanResult("jps", True, np.array([[0, 0], [1, 1]]), np.array([[0, 0], [1, 1]]), 2 ** 0.5,
    ...                0.2 * 2 ** 0.5, 1, 2, 3, 1e-6)
    >>> round(r.efficiency(), 3)
    1.0
    """

    planner: str
    found: bool
    path: np.ndarray
    jump_points: np.ndarray
    cost_cells: float
    length_m: float
    expanded: int
    generated: int
    touched: int
    time_s: float
    reason: str = ""

    @property
    def cpu_time_s(self) -> float:
        """The search's thread CPU time (``time_s``); what timing comparisons use."""
        return self.time_s

    def __reduce__(self):
        return (PlanResult, (self.planner, self.found, self.path, self.jump_points, self.cost_cells,
                             self.length_m, self.expanded, self.generated, self.touched, self.time_s,
                             self.reason))

    #: builds a lazy result's path and jump points; replaced by homenav.search.core when it loads
    _materialise: ClassVar[Callable[[PlanResult], None]] = staticmethod(_core_not_loaded)

    def efficiency(self, grid=None) -> float:
        """Straight-line start-goal distance / path length (paper Table 9); nan if not found."""
        if not self.found or len(self.path) == 0:
            return float("nan")
        d = float(np.hypot(*(self.path[-1] - self.path[0]).astype(float)))
        return d / self.cost_cells if self.cost_cells > 0 else 1.0


_SQRT2 = 2.0 ** 0.5


class KernelResult(PlanResult):
    """A found result straight from the search kernel: its fields are read from the kernel's own
    tuple ``out = (status, expanded, generated, touched, diagonal steps, straight steps, chain row,
    search nanoseconds, jump points)``, held in a list ``_t = [out]`` (a second item once the path
    is built: such a result is never reused), and the query's
    context ``_c = (planner, resolution_m, chain arena, successor mode)``; its path / jump points
    are built on first access from its chain, which the kernel appended to the workspace's arena
    (so later queries, which overwrite the search tree, cannot change it).

    Why so: ``plan()`` on a small map costs a few µs, and this object is a large share of its
    Python part. Two slots and a plain ``object.__init__`` (callable with no arguments) cost about
    200 ns less than one concatenated tuple and ``object.__new__``; and when the previous result
    is held by its workspace alone (nobody can see it any more), ``plan()`` reuses it, storing the
    new tuple into the list (about 10 ns, where setting a slot of a frozen class costs 100)."""

    __slots__ = ("_t", "_c", "_mat")
    _t: list[tuple]
    _c: tuple
    _mat: tuple[np.ndarray, np.ndarray]
    __init__ = object.__init__  # type: ignore[assignment]

    planner = property(lambda self: self._c[0])
    found = property(lambda self: True)
    cost_cells = property(lambda self: self._t[0][4] * _SQRT2 + self._t[0][5])
    length_m = property(lambda self: (self._t[0][4] * _SQRT2 + self._t[0][5]) * self._c[1])
    expanded = property(lambda self: self._t[0][1])
    generated = property(lambda self: self._t[0][2])
    touched = property(lambda self: self._t[0][3])
    time_s = property(lambda self: self._t[0][7] * 1e-9)
    reason = property(lambda self: "")

    @property
    def path(self):
        return self._materialised()[1]

    @property
    def jump_points(self):
        return self._materialised()[0]

    def _materialised(self):
        try:
            return self._mat
        except AttributeError:
            self._materialise(self)
            return self._mat


# the slots' descriptors, from the class dict (mypy types "KernelResult._t" as the slot's value); the
# search core sets a result's fields through them (a frozen class's setattr costs about 100 ns more)
set_t_slot = KernelResult.__dict__["_t"].__set__
set_c_slot = KernelResult.__dict__["_c"].__set__
set_mat_slot = KernelResult.__dict__["_mat"].__set__



@dataclass(frozen=True, eq=False)
class PlanBatch:
    """The answers to many queries on one map (``Planner.plan_many``), as arrays.

    Attributes:
        planner: the registry name of the planner.
        found: ``(n,)`` bool.
        cost_cells, length_m: ``(n,)`` float (inf where not found).
        expanded, generated, touched: ``(n,)`` int64, as in :class:`PlanResult`.
        offsets: ``(n + 1,)`` int64; the jump points of query i are
            ``jump_points[offsets[i]:offsets[i + 1]]`` (empty where not found).
        jump_points: ``(offsets[-1], 2)`` int64 cells, as :attr:`PlanResult.jump_points` for JPS
            (for the 8-neighbour planners: the search tree's chain, i.e. every path cell).
        time_s: thread CPU time of the whole batch inside the kernel (its clock read once at the
            start and once at the end of each compiled loop, not around every query).
    """

    planner: str
    found: np.ndarray
    cost_cells: np.ndarray
    length_m: np.ndarray
    expanded: np.ndarray
    generated: np.ndarray
    touched: np.ndarray
    offsets: np.ndarray
    jump_points: np.ndarray
    time_s: float

    def __len__(self) -> int:
        return len(self.found)

    def jumps(self, i: int) -> np.ndarray:
        """Query ``i``'s jump points ``(m, 2)``."""
        return self.jump_points[self.offsets[i]: self.offsets[i + 1]]

    def path(self, i: int) -> np.ndarray:
        """Query ``i``'s cells ``(k, 2)``, start to goal (empty if not found)."""
        from homenav.search.compiled import kernels

        jp = np.ascontiguousarray(self.jumps(i), dtype=np.int64)
        if len(jp) == 0:
            return np.zeros((0, 2), dtype=np.int64)
        # each segment is straight or diagonal: its cells are its longer side
        cells = 1 + int(np.abs(np.diff(jp, axis=0)).max(axis=1).sum())
        path = np.empty((cells, 2), dtype=np.int64)
        kernels().expand_chain(jp, path)
        return path

    @classmethod
    def _empty(cls, planner: str, resolution_m: float) -> PlanBatch:
        z = np.zeros(0, dtype=np.int64)
        return cls(planner, np.zeros(0, dtype=bool), np.zeros(0), np.zeros(0), z, z.copy(), z.copy(),
                   np.zeros(1, dtype=np.int64), np.zeros((0, 2), dtype=np.int64), 0.0)


class Planner(Protocol):
    """A global planner: a plain object chosen by name from the registry, with one search
    (``plan``), the same search with its expanded / touched masks (``plan_traced``) and a batch of
    searches in one compiled loop (``plan_many``)."""

    @property
    def name(self) -> str:
        """The registry name (read-only: the planners are frozen dataclasses)."""
        ...

    def plan(self, grid, start: tuple[int, int], goal: tuple[int, int]) -> PlanResult:
        """Search ``grid`` from cell ``start`` to cell ``goal`` (both ``(row, col)``).

        Raises :class:`homenav.errors.QueryError` if start or goal is outside the map or blocked.
        An unreachable goal is not an error: the result has ``found=False``.
        """
        ...

    def plan_traced(self, grid, start: tuple[int, int],
                    goal: tuple[int, int]) -> tuple[PlanResult, np.ndarray, np.ndarray]:
        """The same search as :meth:`plan`, plus bool masks (``grid.shape``) of the expanded and the
        touched cells."""
        ...

    def plan_many(self, grid, starts, goals) -> PlanBatch:
        """Every ``(starts[i], goals[i])`` (``(n, 2)`` cells, ``n <= MAX_BATCH``) in one compiled loop."""
        ...
