"""People who walk like people: a social force model of the people in a home.

Every person ``i`` is a disc of radius ``r_i`` that accelerates toward a desired velocity and is
repelled by the other people, the walls and (if it is *reactive*) the robot (Helbing & Molnar 1995)::

    dv_i/dt = (v0_i e_i - v_i) / tau_i  +  sum_j f_ij  +  f_iW  [+ f_iR]  [+ f_i^group]

* **Desired velocity** ``v0_i e_i``: the preferred speed ``v0_i`` (drawn per person, 0.6-1.3 m/s by
  default) along ``e_i``, the direction from the person to their *carrot*, slowed on the last metres
  to at most (distance to the goal) / ``tau_i`` so that they stop at it. Routing uses homenav's own
  global layer: the NF1 cost-to-go to the person's current goal (:func:`homenav.search.cost_to_go`)
  on the map inflated by the person's radius, cached per (goal, radius); every cell steers at the
  farthest cell down the cost-to-go's steepest descent that the disc can still reach in a straight
  line, at most ``lookahead_m`` of path ahead (the goal point itself once it is in sight). So people
  go through doorways, never aim at a wall, and from any cell (a person pushed aside by the robot
  included) have a route. While a person pauses at a goal the desired velocity is zero.
* **People** ``f_ij``, one of :data:`INTERACTIONS` (``PeopleConfig.interaction``), ``r = x_i - x_j``:

  - ``"helbing-molnar-1995"``: the elliptical potential ``V(b) = V0 exp(-b/sigma)`` with
    ``2b = sqrt((|r| + |r - s_j e_j|)^2 - s_j^2)``, ``s_j = |v_j| dt``; ``f = -grad_r V``, weighted by
    1 inside the field of view (``e_i . (-f) >= |f| cos phi``) and ``c`` outside. Values of the paper:
    ``V0 = 2.1 m^2/s^2``, ``sigma = 0.3 m``, ``dt = 2 s``, ``phi = 100 deg``, ``c = 0.5``. Its 2 s
    step ellipse is long for a home: in CrowdNav's circle crossing (5 people, 4 m, 20 seeds) 48 of
    100 people are not across after 20 s, locked in pairs (with ``hm_step_s = 1`` all are;
    docs/people.md).
  - ``"johansson-2007"``: Johansson, Helbing & Shukla's elliptical specification with the
    *relative* displacement ``y = (v_j - v_i) dt``: ``2b = sqrt((|r| + |r - y|)^2 - |y|^2)``,
    ``f = A exp(-b/B) (|r| + |r - y|)/(2b) * (r/|r| + (r - y)/|r - y|)/2`` times the anisotropy
    ``w = lambda + (1 - lambda)(1 + cos phi)/2`` (``phi`` between i's direction of motion and j).
    Fitted values (Johansson et al. 2007, as tabulated by Helbing & Johansson 2009, Encyclopedia of
    Complexity and Systems Science): ``A = 0.04 m/s^2``, ``B = 3.22 m``, ``lambda = 0.06``; the
    look-ahead ``dt = 0.5 s`` is homenav's choice. The fitted force is weak (it was fitted on
    open-space video): raise ``js_strength_mps2`` for a home.
  - ``"moussaid-2009"`` (the default): Moussaid et al.'s velocity-dependent anisotropic law:
    ``D = lambda (v_i - v_j) + e_ij`` (e_ij the unit vector from i to j), ``t = D/|D|``, ``n`` the left
    normal of ``t``, ``theta`` the angle from ``t`` to ``e_ij``, ``B = gamma |D|``, ``d = |r|``:
    ``f = -A exp(-d/B) [exp(-(n' B theta)^2) t + sign(theta) exp(-(n B theta)^2) n]``. Values of the
    paper: ``A = 4.5 m/s^2``, ``gamma = 0.35``, ``n = 2``, ``n' = 3``, ``lambda = 2``.

  Each repulsion between people (and from the robot) is turned ``evade_bias_deg`` (5 deg)
  counter-clockwise, homenav's addition: it breaks the symmetry of an exact head-on meeting, which
  every law above leaves a stand-off, toward the right-hand side Moussaid et al. 2009 observed.
* **Walls** ``f_iW``: Helbing & Molnar's ``(U0/R) exp(-d/R)`` along ``(x_i - q)/d``, ``q`` the nearest
  point of the nearest occupied cell square (the map edge a wall) and ``d = |x_i - q|``, from
  :mod:`homenav.maps.distance`'s candidate index. The paper's ``U0 = 10 m^2/s^2``, ``R = 0.2 m``
  hold a walker about ``R ln(U0 / (R v0 / tau)) = 0.6 m`` off a wall it walks at, which closes a home's
  0.6-0.8 m doorways (people stall at the door's corners); homenav's defaults ``U0 = 2 m^2/s^2``,
  ``R = 0.1 m`` bring that to 0.23 m. Only the nearest square pushes, so in a passage a person on
  its middle line feels the push flip sides (a lateral jitter; the carrot keeps them near the
  middle anyway). A person standing at a goal feels no wall force (keeping off walls is a walker's
  behaviour; without this a person pausing by a counter drifts away from it).
* **The robot**: ``advance(dt, robot=(x, y, vx, vy, radius))``; a reactive person treats it as one
  more agent of the same law (its desired direction that of its velocity); an inattentive one
  ignores it (``PersonSpec.reactive``, or drawn with probability ``PeopleConfig.inattentive_share``).
* **Groups** (``PersonSpec.group``): the members take the first member's goals, and each is pulled
  toward the group's centre of mass by ``beta`` (3 m/s^2) once farther than ``(N - 1)/2`` m from it
  (the attraction term of Moussaid et al. 2010); followers wait near the goal while the leader
  pauses.

Integration: fixed internal steps of ``step_s`` (0.05 s) by semi-implicit Euler (velocity first,
then position with the new velocity), speeds capped at ``speed_cap`` (1.3) x the preferred speed,
one pass pushing overlapping people apart, and a hard wall rule: a new position is taken only if the
disc is clear of every wall; otherwise it is slid out along the nearest wall's normal (up to three
times, for a corner; the velocity into the wall removed), or, if that is not clear either, the
person stays where they were (clear by induction) and stops. ``advance(dt)`` runs the internal
steps whose end is at or before ``t_s + dt`` (so a 0.1 s control step is two of them). Events are
handled between internal steps: a person at the goal pauses for a time drawn from
``pause_range_s``; at the end of the pause they leave for the next goal; a person still walking
``patience_s`` after leaving gives up, as if arrived. Goals: the person's explicit sequence
(cycled, or the person leaves the world after the last one when ``repeat`` is False:
:attr:`People.active` False, as a ``one-pass`` mover), or, when none is given, drawn from the map's
*places* (:func:`home_places`: room centres, spots beside furniture and walls, doorways). All draws
come from the one ``numpy.random.Generator``: the same seed gives the same walk, bit for bit. It
draws the preferred speeds and who is inattentive, then one stream per person for that person's
goals and pauses, so what the others or the robot do never changes them (a drawn goal avoids the
person's previous goal, not their position): the legs of a run with the robot and of one of the
same seed without it (:attr:`People.legs`) go to the same goals, and
:func:`homenav.sim.social_metrics.time_lost_from_legs` compares their times.

Cost: O(k^2) per internal step for k people (compiled, :mod:`homenav.sim.people_kernels`); a route
costs one cost-to-go and one carrot field (0.3-0.6 ms on a 40 x 40 map) the first time a
(goal, radius) is used. ``benchmarks/bench_people.py`` measures ``advance(0.1)``.
"""

from __future__ import annotations

import math
import weakref
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from homenav.errors import InvalidParameterError, ScenarioError, check_finite, check_range, unknown_name
from homenav.local.types import ObstacleSnapshot
from homenav.maps.distance import clearance_index, static_clearance_m, static_clearance_many
from homenav.maps.grid import GridMap
from homenav.search.cost_to_go import cost_to_go
from homenav.sim import people_kernels as K

#: the interaction laws between people (module docstring); the default is ``"moussaid-2009"``
INTERACTIONS = ("helbing-molnar-1995", "johansson-2007", "moussaid-2009")
#: kinds of place a drawn goal comes from (:func:`home_places`)
PLACE_KINDS = ("room", "surface", "doorway")
#: the longest pause, start delay or stay (s): an hour, the longest episode
MAX_PAUSE_S = 3600.0
_FOUR = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


def _pair(name: str, value) -> tuple[float, float]:
    try:
        if len(value) != 2:
            raise TypeError
        return check_finite(name, value[0]), check_finite(name, value[1])
    except (TypeError, IndexError):
        raise InvalidParameterError(f"{name} must be an (x, y) pair, got {value!r}") from None


def _interval(name: str, value, lo: float, hi: float) -> tuple[float, float]:
    try:
        if len(value) != 2:
            raise TypeError
        a, b = check_range(name, value[0], lo, hi), check_range(name, value[1], lo, hi)
    except (TypeError, IndexError):
        raise InvalidParameterError(f"{name} must be a (low, high) pair, got {value!r}") from None
    if a > b:
        raise InvalidParameterError(f"{name} must have low <= high, got {value!r}")
    return a, b


@dataclass(frozen=True)
class PersonSpec:
    """One person: where they start, where they go, how they walk.

    Attributes:
        start_xy_m: start (m); the disc must be clear of the walls.
        goals_xy_m: the goals in order; empty: drawn from the map's places (:func:`home_places`).
        speed_mps: preferred speed, in [0.1, 2.5] m/s; None: drawn uniformly from ``speed_range_mps``.
        speed_range_mps: the range a drawn preferred speed comes from (default 0.6-1.3 m/s, a home walker).
        radius_m: body radius, in [0.1, 0.5] m (default 0.25).
        relaxation_s: relaxation time ``tau``, in [0.05, 5] s (default 0.5 s, Helbing & Molnar 1995).
        pause_range_s: a pause at each goal is drawn uniformly from it (s, within [0, 3600]).
        initial_pause_s: time standing at the start before walking (s, [0, 3600]).
        reactive: True: sees and avoids the robot; False: ignores it; None: drawn (inattentive with
            probability ``PeopleConfig.inattentive_share``).
        group: people with the same group id walk together; the first one leads (their goals and
            pauses); the others must give no goals of their own.
        repeat: after the last explicit goal, start the sequence again (True) or leave the world.
    """

    start_xy_m: tuple[float, float]
    goals_xy_m: tuple[tuple[float, float], ...] = ()
    speed_mps: float | None = None
    speed_range_mps: tuple[float, float] = (0.6, 1.3)
    radius_m: float = 0.25
    relaxation_s: float = 0.5
    pause_range_s: tuple[float, float] = (1.0, 5.0)
    initial_pause_s: float = 0.0
    reactive: bool | None = None
    group: int | None = None
    repeat: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_xy_m", _pair("person start_xy_m", self.start_xy_m))
        try:
            goals = tuple(_pair(f"person goals_xy_m[{k}]", g) for k, g in enumerate(self.goals_xy_m))
        except TypeError:
            raise InvalidParameterError(
                f"person goals_xy_m must be a sequence of (x, y) pairs, got {self.goals_xy_m!r}") from None
        object.__setattr__(self, "goals_xy_m", goals)
        if self.speed_mps is not None:
            object.__setattr__(self, "speed_mps", check_range("person speed_mps", self.speed_mps, 0.1, 2.5))
        object.__setattr__(self, "speed_range_mps",
                           _interval("person speed_range_mps", self.speed_range_mps, 0.1, 2.5))
        object.__setattr__(self, "radius_m", check_range("person radius_m", self.radius_m, 0.1, 0.5))
        object.__setattr__(self, "relaxation_s",
                           check_range("person relaxation_s", self.relaxation_s, 0.05, 5.0))
        object.__setattr__(self, "pause_range_s",
                           _interval("person pause_range_s", self.pause_range_s, 0.0, MAX_PAUSE_S))
        object.__setattr__(self, "initial_pause_s",
                           check_range("person initial_pause_s", self.initial_pause_s, 0.0, MAX_PAUSE_S))
        if self.reactive is not None and not isinstance(self.reactive, (bool, np.bool_)):
            raise InvalidParameterError(f"person reactive must be True, False or None, got {self.reactive!r}")
        bad_group = isinstance(self.group, bool) or not isinstance(self.group, (int, np.integer))
        if self.group is not None and (bad_group or self.group < 0):
            raise InvalidParameterError(f"person group must be None or an integer >= 0, got {self.group!r}")
        if not isinstance(self.repeat, (bool, np.bool_)):
            raise InvalidParameterError(f"person repeat must be True or False, got {self.repeat!r}")


@dataclass(frozen=True)
class PeopleConfig:
    """Parameters of the model; every field's range is checked (module docstring for the sources).

    Attributes:
        interaction: the law between people, one of :data:`INTERACTIONS`.
        step_s: internal integration step, [0.005, 0.1] s.
        hm_strength_m2ps2, hm_range_m, hm_step_s: Helbing & Molnar's V0 [0, 50], sigma [0.05, 3],
            dt [0, 5].
        fov_half_angle_deg, fov_outside_weight: their field of view phi [0, 180] and weight c [0, 1].
        js_strength_mps2, js_range_m, js_step_s, js_anisotropy: Johansson et al.'s A [0, 50],
            B [0.05, 10], dt [0, 5], lambda [0, 1].
        mo_strength_mps2, mo_gamma, mo_n, mo_n_prime, mo_lambda: Moussaid et al.'s A [0, 50],
            gamma [0.05, 2], n [0, 10], n' [0, 10], lambda [0, 10].
        wall_strength_m2ps2, wall_range_m: the wall's U0 [0, 100] and R [0.02, 2].
        group_strength_mps2: the group attraction beta [0, 20].
        evade_bias_deg: every repulsion from a person or the robot is turned this much
            counter-clockwise, [0, 45] deg, so that two people meeting head on evade to the right.
        inattentive_share: probability that a person whose ``reactive`` is None ignores the robot [0, 1].
        goal_tolerance_m: a person is at the goal within this, [0.02, 1] m.
        follow_stop_m: a follower waits within this of the goal while the leader pauses, [0.1, 5] m.
        patience_s: a person who has not reached the goal this long after leaving for it (blocked in a
            doorway, say) gives up and acts as if there: pauses, then the next goal; [1, 3600] s.
        lookahead_m: the carrot's reach along the route, [0.2, 10] m.
        speed_cap: the speed limit as a multiple of the preferred speed, [1, 3].
        max_fill: the largest share of the free floor the people's discs may cover, [0.01, 0.9].
        place_weights: the chance of each kind of :data:`PLACE_KINDS` for a drawn goal (>= 0, not
            all 0; a kind the map lacks is skipped).
    """

    interaction: str = "moussaid-2009"
    step_s: float = 0.05
    hm_strength_m2ps2: float = 2.1
    hm_range_m: float = 0.3
    hm_step_s: float = 2.0
    fov_half_angle_deg: float = 100.0
    fov_outside_weight: float = 0.5
    js_strength_mps2: float = 0.04
    js_range_m: float = 3.22
    js_step_s: float = 0.5
    js_anisotropy: float = 0.06
    mo_strength_mps2: float = 4.5
    mo_gamma: float = 0.35
    mo_n: float = 2.0
    mo_n_prime: float = 3.0
    mo_lambda: float = 2.0
    wall_strength_m2ps2: float = 2.0
    wall_range_m: float = 0.1
    group_strength_mps2: float = 3.0
    evade_bias_deg: float = 5.0
    inattentive_share: float = 0.0
    goal_tolerance_m: float = 0.2
    follow_stop_m: float = 1.0
    patience_s: float = 60.0
    lookahead_m: float = 2.0
    speed_cap: float = 1.3
    max_fill: float = 0.25
    place_weights: tuple[float, float, float] = (0.5, 0.35, 0.15)

    _RANGES = {
        "step_s": (0.005, 0.1), "hm_strength_m2ps2": (0.0, 50.0), "hm_range_m": (0.05, 3.0),
        "hm_step_s": (0.0, 5.0), "fov_half_angle_deg": (0.0, 180.0), "fov_outside_weight": (0.0, 1.0),
        "js_strength_mps2": (0.0, 50.0), "js_range_m": (0.05, 10.0), "js_step_s": (0.0, 5.0),
        "js_anisotropy": (0.0, 1.0), "mo_strength_mps2": (0.0, 50.0), "mo_gamma": (0.05, 2.0),
        "mo_n": (0.0, 10.0), "mo_n_prime": (0.0, 10.0), "mo_lambda": (0.0, 10.0),
        "wall_strength_m2ps2": (0.0, 100.0), "wall_range_m": (0.02, 2.0),
        "group_strength_mps2": (0.0, 20.0), "evade_bias_deg": (0.0, 45.0),
        "inattentive_share": (0.0, 1.0), "goal_tolerance_m": (0.02, 1.0), "follow_stop_m": (0.1, 5.0),
        "patience_s": (1.0, MAX_PAUSE_S), "lookahead_m": (0.2, 10.0), "speed_cap": (1.0, 3.0),
        "max_fill": (0.01, 0.9),
    }

    def __post_init__(self) -> None:
        if self.interaction not in INTERACTIONS:
            raise unknown_name("interaction", self.interaction, INTERACTIONS)
        for name, (lo, hi) in self._RANGES.items():
            object.__setattr__(self, name, check_range(f"people {name}", getattr(self, name), lo, hi))
        try:
            w = tuple(check_range("people place_weights", v, 0.0, 1e6) for v in self.place_weights)
        except TypeError:
            raise InvalidParameterError(
                f"people place_weights must be 3 numbers, got {self.place_weights!r}") from None
        if len(w) != len(PLACE_KINDS) or sum(w) <= 0:
            raise InvalidParameterError(
                f"people place_weights must be {len(PLACE_KINDS)} numbers >= 0, not all 0, "
                f"got {self.place_weights!r}")
        object.__setattr__(self, "place_weights", w)

    def law_vector(self) -> np.ndarray:
        """The kernels' parameter vector (layout in :mod:`homenav.sim.people_kernels`)."""
        lp = np.zeros(K.N_PARAMS)
        lp[K.P_LAW] = INTERACTIONS.index(self.interaction)
        lp[K.P_HM_V0], lp[K.P_HM_SIGMA] = self.hm_strength_m2ps2, self.hm_range_m
        lp[K.P_HM_DT] = self.hm_step_s
        lp[K.P_COS_PHI] = math.cos(math.radians(self.fov_half_angle_deg))
        lp[K.P_FOV_C] = self.fov_outside_weight
        lp[K.P_JS_A], lp[K.P_JS_B] = self.js_strength_mps2, self.js_range_m
        lp[K.P_JS_DT], lp[K.P_JS_LAMBDA] = self.js_step_s, self.js_anisotropy
        lp[K.P_MO_A], lp[K.P_MO_GAMMA], lp[K.P_MO_N] = self.mo_strength_mps2, self.mo_gamma, self.mo_n
        lp[K.P_MO_NP], lp[K.P_MO_LAMBDA] = self.mo_n_prime, self.mo_lambda
        lp[K.P_WALL_U0], lp[K.P_WALL_R] = self.wall_strength_m2ps2, self.wall_range_m
        lp[K.P_GROUP_BETA] = self.group_strength_mps2
        lp[K.P_GOAL_TOL], lp[K.P_FOLLOW_STOP] = self.goal_tolerance_m, self.follow_stop_m
        lp[K.P_COS_BIAS] = math.cos(math.radians(self.evade_bias_deg))
        lp[K.P_SIN_BIAS] = math.sin(math.radians(self.evade_bias_deg))
        return lp


# --------------------------------------------------------------------------------------------- places
@dataclass(frozen=True)
class Places:
    """Where people go in a home: ``(m, 2)`` world points of each kind, free for the radius asked."""

    room_xy_m: np.ndarray
    surface_xy_m: np.ndarray
    doorway_xy_m: np.ndarray

    def of(self, kind: str) -> np.ndarray:
        """The points of one of :data:`PLACE_KINDS`."""
        return {"room": self.room_xy_m, "surface": self.surface_xy_m, "doorway": self.doorway_xy_m}[kind]


_PLACES_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _thin(cells: np.ndarray, score: np.ndarray, spacing_cells: float) -> np.ndarray:
    """Greedy non-maximum suppression: best score first, none within ``spacing_cells`` of a kept one."""
    kept: list[np.ndarray] = []
    for k in np.lexsort((cells[:, 1], cells[:, 0], -score)):
        c = cells[k]
        if all(math.hypot(*(c - q)) >= spacing_cells for q in kept):
            kept.append(c)
    return np.array(kept, dtype=np.int64).reshape(-1, 2)


def _run(free: np.ndarray, r: int, c: int, dr: int, dc: int, cap: int) -> int:
    n = 0
    rows, cols = free.shape
    while n < cap:
        rr, cc = r + (n + 1) * dr, c + (n + 1) * dc
        if not (0 <= rr < rows and 0 <= cc < cols) or not free[rr, cc]:
            break
        n += 1
    return n


def home_places(grid: GridMap, radius_m: float = 0.25) -> Places:
    """The places a person of ``radius_m`` walks to on ``grid``: rooms, surfaces and doorways.

    Rules (cell centres free on the map inflated by ``radius_m``; clearance from
    :mod:`homenav.maps.distance`):

    * **room**: a local maximum of the clearance within 1 m, at least ``radius_m + 0.3`` m from any
      wall, thinned to one per 1.5 m (the open middle of a room);
    * **surface**: clearance within one cell above ``radius_m + 0.05`` m (standing at a counter,
      table, shelf or wall), thinned to one per 1.5 m;
    * **doorway**: the middle of a passage at most 1.2 m wide (free runs across it differ by at most
      one cell) that opens to more than twice its width 0.4 m to either side along it (so a corridor
      is not a doorway), thinned to one per 1 m.

    Heuristics, O(cells); cached per (grid, radius).

    Parameters
    ----------
    grid : GridMap
        The map.
    radius_m : float
        The person's radius (m), in [0.1, 0.5].

    Returns
    -------
    Places
        The points of each kind (possibly empty).

    Examples
    --------
    >>> from homenav.maps import load_builtin
    >>> p = home_places(load_builtin("home").grid)
    >>> len(p.room_xy_m) > 3 and len(p.surface_xy_m) > 3 and len(p.doorway_xy_m) > 1
    True
    """
    radius_m = check_range("radius_m", radius_m, 0.1, 0.5)
    per_grid = _PLACES_CACHE.setdefault(grid, {})
    if radius_m in per_grid:
        return per_grid[radius_m]
    res = grid.resolution_m
    free = ~grid.inflated(radius_m).occupied
    cells = np.argwhere(free)
    clear = np.zeros(grid.shape)
    if len(cells):
        clear[free] = static_clearance_many(grid, grid.cell_to_world(cells))
    w = max(1, round(1.0 / res))
    peak = (clear == ndimage.maximum_filter(clear, size=2 * w + 1, mode="constant")) & free
    peak &= clear >= radius_m + 0.3
    pc = np.argwhere(peak)
    rooms = _thin(pc, clear[peak], 1.5 / res)
    surf = free & (clear >= radius_m + 0.05) & (clear < radius_m + 0.05 + res)
    sc = np.argwhere(surf)
    surfaces = _thin(sc, -clear[surf], 1.5 / res)
    doors = _doorway_cells(grid, cells)
    if len(doors):
        doorways = _thin(doors, clear[doors[:, 0], doors[:, 1]], 1.0 / res)
    else:
        doorways = np.zeros((0, 2), dtype=np.int64)

    def xy(c: np.ndarray) -> np.ndarray:
        out = grid.cell_to_world(c).reshape(-1, 2)
        out.setflags(write=False)
        return out

    places = Places(xy(rooms), xy(surfaces), xy(doorways))
    per_grid[radius_m] = places
    return places


def _doorway_cells(grid: GridMap, cells: np.ndarray) -> np.ndarray:
    """``(k, 2)`` the candidate cells that sit in the middle of a passage at most 1.2 m wide which
    opens to more than twice its width 0.4 m to either side along it (:func:`home_places`)."""
    res = grid.resolution_m
    raw_free = ~grid.occupied
    width_cap = max(1, round(1.2 / res))
    side = max(1, round(0.4 / res))
    doors = []
    for r, c in cells:
        for (ar, ac), (br, bc) in (((1, 0), (0, 1)), ((0, 1), (1, 0))):  # across, along
            a = _run(raw_free, r, c, -ar, -ac, width_cap + 1)
            b = _run(raw_free, r, c, ar, ac, width_cap + 1)
            width = a + b + 1
            if width > width_cap or abs(a - b) > 1:
                continue
            wide = []
            for sgn in (-1, 1):
                rr, cc = r + sgn * side * br, c + sgn * side * bc
                if not (0 <= rr < grid.rows and 0 <= cc < grid.cols) or not raw_free[rr, cc]:
                    wide.append(False)
                    continue
                cap = 2 * width + 1
                w2 = _run(raw_free, rr, cc, -ar, -ac, cap) + _run(raw_free, rr, cc, ar, ac, cap) + 1
                wide.append(w2 > 2 * width)
            if all(wide):
                doors.append((r, c))
    return np.array(doors, dtype=np.int64).reshape(-1, 2)


# --------------------------------------------------------------------------------------------- routes
_ROUTE_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_ROUTES_PER_GRID = 256


def route_carrots(grid: GridMap, goal_xy_m, radius_m: float, lookahead_m: float = 2.0) -> np.ndarray:
    """The steering point of every cell toward ``goal_xy_m`` for a disc of ``radius_m`` (cached).

    Parameters
    ----------
    grid : GridMap
        The map (raw occupancy).
    goal_xy_m : (float, float)
        The goal (m); its cell must be free on the map inflated by ``radius_m``.
    radius_m : float
        The person's radius (m).
    lookahead_m : float
        How far along the route the steering point may be (m).

    Returns
    -------
    numpy.ndarray
        ``(rows * cols, 2)`` read-only, row ``r * cols + c`` the point cell ``(r, c)`` steers at (NaN
        where the goal cannot be reached).

    Raises
    ------
    homenav.errors.QueryError
        The goal's cell is outside the map or blocked for the disc.

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.maps import GridMap
    >>> g = GridMap(np.zeros((5, 5), dtype=bool), 0.2)
    >>> route_carrots(g, (0.7, 0.5), 0.1)[2 * 5 + 2].round(2).tolist()   # the goal is in sight
    [0.7, 0.5]
    """
    gx, gy = _pair("goal_xy_m", goal_xy_m)
    key = (float(radius_m), float(lookahead_m), gx, gy)
    per_grid = _ROUTE_CACHE.setdefault(grid, OrderedDict())
    hit = per_grid.get(key)
    if hit is not None:
        per_grid.move_to_end(key)
        return hit
    inflated = grid.inflated(radius_m)
    cell = grid.world_to_cell((gx, gy))
    dist = cost_to_go(inflated, (int(cell[0]), int(cell[1]))) / grid.resolution_m
    ox, oy = grid.origin_xy_m
    out = K.build_carrots(grid.occupied, inflated.occupied, dist, float(grid.resolution_m), float(ox),
                          float(oy), float(radius_m), float(lookahead_m / grid.resolution_m), gx, gy)
    out.setflags(write=False)
    per_grid[key] = out
    if len(per_grid) > _ROUTES_PER_GRID:
        per_grid.popitem(last=False)
    return out


# --------------------------------------------------------------------------------------------- people
@dataclass(frozen=True)
class Leg:
    """One walk of a person (a group's leader) to a goal: leg ``index`` of person ``person``, left
    at ``depart_s`` and ended at ``end_s``, ``reached`` False if given up (``patience_s``)."""

    person: int
    index: int
    goal_xy_m: tuple[float, float]
    depart_s: float
    end_s: float
    reached: bool

    @property
    def time_s(self) -> float:
        """The leg's path time (s); NaN if given up."""
        return self.end_s - self.depart_s if self.reached else math.nan


@dataclass
class _Person:
    spec: PersonSpec
    leader: int
    goal_index: int = -1
    goals_left: bool = True
    followers: list[int] = field(default_factory=list)


class People:
    """The people of one episode: the interface of :class:`homenav.sim.obstacles.MovingObstacles`
    (``positions_xy_m``, ``velocities_xy_mps``, ``radii_m``, ``active``, ``advance``, ``snapshot``,
    ``t_s``) plus ``goals_xy_m``, and ``legs`` (each finished walk to a goal, :class:`Leg`); the model is
    the module docstring's.

    Parameters
    ----------
    specs : sequence of PersonSpec
        The people.
    grid : GridMap
        The map they walk on.
    config : PeopleConfig, optional
        Model parameters (default :class:`PeopleConfig()`).
    rng : numpy.random.Generator or int, optional
        Every draw (speeds, who is inattentive, goals, pauses); an int seeds one.

    Raises
    ------
    homenav.errors.ScenarioError
        A start or goal in a wall, closer than the person's radius to one, or not reachable from the
        start; two starts overlapping; more people than the free floor holds (``max_fill``); a
        follower with goals of its own; no place to draw a goal from.

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.maps import load_builtin
    >>> grid = load_builtin("home").grid
    >>> people = People([PersonSpec((1.0, 1.0), goals_xy_m=((4.0, 1.0),), speed_mps=1.0)], grid, rng=1)
    >>> for _ in range(60):
    ...     people.advance(0.1)
    >>> bool(np.hypot(*(people.positions_xy_m[0] - (4.0, 1.0))) < 0.3), round(people.t_s, 6)
    (True, 6.0)
    """

    def __init__(self, specs: Sequence[PersonSpec], grid: GridMap, config: PeopleConfig | None = None,
                 rng: np.random.Generator | int | None = None):
        if not isinstance(grid, GridMap):
            raise InvalidParameterError(f"People needs a GridMap, got {type(grid).__name__}")
        self.specs = tuple(specs)
        for k, s in enumerate(self.specs):
            if not isinstance(s, PersonSpec):
                raise InvalidParameterError(f"person {k} must be a PersonSpec, got {type(s).__name__}")
        self.grid = grid
        self.config = PeopleConfig() if config is None else config
        if not isinstance(self.config, PeopleConfig):
            raise InvalidParameterError(f"config must be a PeopleConfig, got {type(self.config).__name__}")
        self._rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        n = len(self.specs)
        self._lp = self.config.law_vector()
        self._index = clearance_index(grid)
        self.radii_m = np.array([s.radius_m for s in self.specs], dtype=float)
        self._persons = self._groups()
        self._place_cache: dict[int, list[np.ndarray]] = {}
        self._validate()
        speeds = np.empty(n)
        reactive = np.empty(n, dtype=bool)
        for i, s in enumerate(self.specs):
            lo, hi = s.speed_range_mps
            speeds[i] = s.speed_mps if s.speed_mps is not None else lo + (hi - lo) * self._rng.random()
            if s.reactive is None:
                reactive[i] = not (self._rng.random() < self.config.inattentive_share)
            else:
                reactive[i] = bool(s.reactive)
        self.preferred_speeds_mps = speeds
        self.reactive = reactive
        # each person's goals and pauses come from a stream of their own, so that what the others
        # (or the robot) do never changes them: runs of one seed with and without the robot compare
        self._streams = [np.random.default_rng(int(v)) for v in self._rng.integers(0, 2**62, size=n)]
        self.legs: list[Leg] = []
        self._leg_start = np.zeros(n)
        self._leg_count = np.zeros(n, dtype=np.int64)
        self._st = np.zeros((n, 4))
        self._st[:, :2] = np.array([s.start_xy_m for s in self.specs], dtype=float).reshape(n, 2)
        self._fp = np.zeros((n, K.N_FIXED))
        self._fp[:, K.F_V0] = speeds
        self._fp[:, K.F_TAU] = [s.relaxation_s for s in self.specs]
        self._fp[:, K.F_RADIUS] = self.radii_m
        self._fp[:, K.F_VMAX] = self.config.speed_cap * speeds
        self._fp[:, K.F_REACTIVE] = reactive
        self._leader = np.array([p.leader for p in self._persons], dtype=np.int64)
        self._fp[:, K.F_GROUP_N] = [len(self._persons[p.leader].followers) + 1 for p in self._persons]
        self._goal = self._st[:, :2].copy()
        self._mode = np.full(n, K.WALK, dtype=np.int64)
        self._timer = np.zeros(n)
        rows, cols = grid.shape
        self._carrots = np.full((n, rows * cols, 2), np.nan)
        self._robot = np.zeros(6)
        self.t_s = 0.0
        self._steps = 0  # internal steps done: the model's own time is steps * step_s
        for i, p in enumerate(self._persons):
            if p.leader != i:
                continue
            if p.spec.initial_pause_s > 0:
                self._mode[i] = K.PAUSE
                self._timer[i] = p.spec.initial_pause_s
            else:
                self._next_goal(i)

    # ------------------------------------------------------------------ set-up
    def _groups(self) -> list[_Person]:
        first: dict[int, int] = {}
        persons = []
        for i, s in enumerate(self.specs):
            leader = i if s.group is None else first.setdefault(s.group, i)
            persons.append(_Person(s, leader))
            if leader != i:
                persons[leader].followers.append(i)
                if s.goals_xy_m:
                    raise ScenarioError(f"person {i} follows person {leader} (group {s.group}) and must "
                                        f"give no goals of its own, got {len(s.goals_xy_m)}")
        return persons

    def _component_of(self, labels: np.ndarray, xy, radius: float) -> int:
        """The label of the reachable region a person at ``xy`` routes through (0: none)."""
        cell = self.grid.world_to_cell(xy)
        r, c = int(cell[0]), int(cell[1])
        reach = math.ceil(radius / self.grid.resolution_m) + 1
        best, lab = math.inf, 0
        for rr in range(max(0, r - reach), min(self.grid.rows, r + reach + 1)):
            for cc in range(max(0, c - reach), min(self.grid.cols, c + reach + 1)):
                if labels[rr, cc] and math.hypot(rr - r, cc - c) < best:
                    best, lab = math.hypot(rr - r, cc - c), int(labels[rr, cc])
        return lab

    def _validate(self) -> None:
        grid = self.grid
        free_area = float((~grid.occupied).sum()) * grid.resolution_m**2
        body = float(np.sum(np.pi * self.radii_m**2))
        if body > self.config.max_fill * free_area:
            raise ScenarioError(
                f"{len(self.specs)} people cover {body:.2f} m^2, more than max_fill "
                f"{self.config.max_fill:g} of the {free_area:.2f} m^2 of free floor of the map{_label(grid)}")
        labels_by_r: dict[float, np.ndarray] = {}
        for i, s in enumerate(self.specs):
            r = s.radius_m
            if r not in labels_by_r:
                labels_by_r[r] = ndimage.label(~grid.inflated(r).occupied, structure=_FOUR)[0]
            labels = labels_by_r[r]
            where = f"person {i} start {s.start_xy_m}"
            if static_clearance_m(grid, s.start_xy_m) < r - K.WALL_SLACK_M:
                raise ScenarioError(
                    f"{where} is in a wall or closer than its radius {r:g} m to one{_label(grid)}")
            home = self._component_of(labels, s.start_xy_m, r)
            if home == 0:
                raise ScenarioError(f"{where} is too close to walls to walk anywhere{_label(grid)}")
            for k, g in enumerate(s.goals_xy_m):
                what = f"person {i} goal {k} {g}"
                if static_clearance_m(grid, g) < r - K.WALL_SLACK_M:
                    raise ScenarioError(
                        f"{what} is in a wall or closer than the radius {r:g} m to one{_label(grid)}")
                cell = grid.world_to_cell(g)
                if labels[int(cell[0]), int(cell[1])] == 0:
                    raise ScenarioError(f"{what} has no room for a person of radius {r:g} m (its cell is "
                                        f"within {r:g} m of a wall){_label(grid)}")
                if labels[int(cell[0]), int(cell[1])] != home:
                    raise ScenarioError(f"{what} cannot be reached from the start{_label(grid)}")
            if not s.goals_xy_m and self._persons[i].leader == i and not self._drawable(i, labels, home):
                raise ScenarioError(
                    f"person {i} gives no goals and the map{_label(grid)} has no place it can reach")
            for j in range(i):
                o = self.specs[j]
                dist = math.hypot(s.start_xy_m[0] - o.start_xy_m[0], s.start_xy_m[1] - o.start_xy_m[1])
                if dist < r + o.radius_m:
                    raise ScenarioError(
                        f"person {i} start {s.start_xy_m} overlaps person {j} start {o.start_xy_m}")

    def _reachable_places(self, i: int, labels: np.ndarray | None = None, home: int | None = None):
        s = self.specs[i]
        cache = self._place_cache
        if i in cache:
            return cache[i]
        if labels is None:
            labels = ndimage.label(~self.grid.inflated(s.radius_m).occupied, structure=_FOUR)[0]
        if home is None:
            home = self._component_of(labels, s.start_xy_m, s.radius_m)
        places = home_places(self.grid, s.radius_m)
        out = []
        for kind in PLACE_KINDS:
            pts = places.of(kind)
            if len(pts):
                cells = self.grid.world_to_cell(pts)
                pts = pts[labels[cells[:, 0], cells[:, 1]] == home]
            out.append(pts)
        cache[i] = out
        return out

    def _drawable(self, i: int, labels: np.ndarray, home: int) -> bool:
        return any(len(p) for p in self._reachable_places(i, labels, home))

    # ------------------------------------------------------------------ events
    def _draw_goal(self, i: int) -> tuple[float, float]:
        kinds = self._reachable_places(i)
        here = self._goal[i]  # the last goal (the start at first): not where the person now is
        w = np.array([wt if len(p) else 0.0 for wt, p in zip(self.config.place_weights, kinds, strict=True)])
        if w.sum() <= 0:  # every kind the map has was given weight 0: use them all
            w = np.array([1.0 if len(p) else 0.0 for p in kinds])
        stream = self._streams[i]
        kind = int(stream.choice(len(kinds), p=w / w.sum()))
        pts = kinds[kind]
        far = np.hypot(pts[:, 0] - here[0], pts[:, 1] - here[1]) > 1.0
        pool = pts[far] if far.any() else pts
        g = pool[int(stream.integers(len(pool)))]
        return float(g[0]), float(g[1])

    def _next_goal(self, i: int) -> None:
        """Person i (a leader) leaves for their next goal, or leaves the world if none is left."""
        p = self._persons[i]
        s = p.spec
        if s.goals_xy_m:
            nxt = p.goal_index + 1
            if nxt >= len(s.goals_xy_m):
                if not s.repeat:
                    for j in [i, *p.followers]:
                        self._mode[j] = K.GONE
                        self._st[j, 2:] = 0.0
                    return
                nxt = 0
            p.goal_index = nxt
            goal = s.goals_xy_m[nxt]
        else:
            goal = self._draw_goal(i)
        for j in [i, *p.followers]:
            self._goal[j] = goal
            self._carrots[j] = route_carrots(self.grid, goal, self.specs[j].radius_m, self.config.lookahead_m)
            self._mode[j] = K.WALK
        self._timer[i] = self.config.patience_s
        self._leg_start[i] = self._steps * self.config.step_s

    def _handle(self, i: int) -> None:
        if self._mode[i] == K.WALK:  # at the goal, or given up on it
            now = self._steps * self.config.step_s
            reached = math.hypot(*(self._goal[i] - self._st[i, :2])) <= self.config.goal_tolerance_m
            goal = (float(self._goal[i, 0]), float(self._goal[i, 1]))
            self.legs.append(Leg(i, int(self._leg_count[i]), goal, float(self._leg_start[i]), now, reached))
            self._leg_count[i] += 1
            lo, hi = self.specs[i].pause_range_s
            self._mode[i] = K.PAUSE
            self._timer[i] = lo + (hi - lo) * self._streams[i].random()
        else:  # the pause is over
            self._next_goal(i)

    # ------------------------------------------------------------------ interface
    @property
    def positions_xy_m(self) -> np.ndarray:
        """``(k, 2)`` positions now (m)."""
        return self._st[:, :2].copy()

    @property
    def velocities_xy_mps(self) -> np.ndarray:
        """``(k, 2)`` velocities now (m/s)."""
        return self._st[:, 2:].copy()

    @property
    def goals_xy_m(self) -> np.ndarray:
        """``(k, 2)`` each person's current goal (the start while waiting there to begin)."""
        return self._goal.copy()

    @property
    def active(self) -> np.ndarray:
        """Per person, whether they are in the world (False once they have left it)."""
        return self._mode != K.GONE

    @property
    def paused(self) -> np.ndarray:
        """Per person, whether they are standing at a goal (or at the start, waiting)."""
        return self._mode == K.PAUSE

    def advance(self, dt: float, robot=None) -> None:
        """Move everyone ``dt`` seconds; ``robot = (x, y, vx, vy, radius)`` is seen by reactive people.

        The interaction laws are centre to centre, so the robot's radius is checked but does not enter
        them (as a person's does not).

        Parameters
        ----------
        dt : float
            Seconds, in [0, 3600].
        robot : (x, y, vx, vy, radius), optional
            The robot now (m, m/s); None: no robot.

        Raises
        ------
        homenav.errors.InvalidParameterError
            ``dt`` negative or not finite, ``robot`` not five finite numbers.
        """
        dt = check_range("dt", dt, 0.0, MAX_PAUSE_S)
        if robot is None:
            self._robot[5] = 0.0
        else:
            try:
                vals = [check_finite("robot", v) for v in robot]
            except TypeError:
                raise InvalidParameterError(f"robot must be (x, y, vx, vy, radius), got {robot!r}") from None
            if len(vals) != 5 or vals[4] < 0:
                raise InvalidParameterError(f"robot must be (x, y, vx, vy, radius >= 0), got {robot!r}")
            self._robot[:5] = vals
            self._robot[5] = 1.0
        h = self.config.step_s
        self.t_s += dt
        todo = int(math.floor(self.t_s / h + 1e-9)) - self._steps
        rows, cols = self.grid.shape
        ix = self._index
        while todo > 0:
            done, ev = K.advance_people(todo, h, self._st, self._fp, self._goal, self._mode, self._leader,
                                        self._timer, self._carrots, rows, cols, self._robot, self._lp,
                                        ix.padded_occ, ix.offsets, ix.cand_centres, ix.affine,
                                        ix.resolution_m)
            self._steps += done
            todo -= done
            if ev >= 0:
                self._handle(ev)

    def snapshot(self) -> ObstacleSnapshot:
        """Everyone as discs (the world leaves out those no longer :attr:`active`)."""
        return ObstacleSnapshot(self.positions_xy_m, self.velocities_xy_mps, self.radii_m.copy(),
                                np.arange(len(self.specs)))


def _label(grid: GridMap) -> str:
    return f" '{grid.name}'" if grid.name else ""


# --------------------------------------------------------------------------------------------- scenes
def circle_crossing(n: int = 5, radius_m: float = 4.0, rng: np.random.Generator | int | None = None,
                    centre_xy_m=(0.0, 0.0), person_radius_m: float = 0.3, speed_mps: float = 1.0,
                    discomfort_m: float = 0.2) -> tuple[PersonSpec, ...]:
    """CrowdNav's circle crossing (Chen et al. 2019): people on a circle walking to its far side.

    Each start is at a uniform angle on the circle of ``radius_m`` around ``centre_xy_m``, moved by a
    uniform perturbation of +-0.5 ``speed_mps`` m in x and in y; the goal is the start mirrored
    through the centre. A draw whose start or goal comes within ``2 person_radius_m + discomfort_m``
    of an earlier person's is drawn again. CrowdNav's people stop at the goal; here they walk back
    (goals ``(far side, start)``, cycled), which keeps the crossing going for a long episode.

    Parameters
    ----------
    n : int
        People, in [1, 100].
    radius_m : float
        The circle's radius (m).
    rng : numpy.random.Generator or int, optional
        The draws.
    centre_xy_m : (float, float)
        The circle's centre (m).
    person_radius_m, speed_mps : float
        Every person's radius (m) and preferred speed (m/s); CrowdNav's 0.3 m and 1 m/s.
    discomfort_m : float
        The extra gap kept between starts and between goals (m).

    Returns
    -------
    tuple of PersonSpec
        The people, for :class:`People`.

    Raises
    ------
    homenav.errors.InvalidParameterError
        A value out of its range (the message names it).

    Examples
    --------
    >>> specs = circle_crossing(4, rng=0)
    >>> len(specs), [round(abs(s.goals_xy_m[0][0] + s.start_xy_m[0]), 9) for s in specs]
    (4, [0.0, 0.0, 0.0, 0.0])
    """
    n = int(check_range("n", n, 1, 100))
    radius_m = check_range("radius_m", radius_m, 0.5, 50.0)
    cx, cy = _pair("centre_xy_m", centre_xy_m)
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    gap = 2 * person_radius_m + discomfort_m
    starts: list[tuple[float, float]] = []
    goals: list[tuple[float, float]] = []
    for _ in range(n):
        for _attempt in range(1000):
            a = gen.random() * 2 * math.pi
            px = radius_m * math.cos(a) + (gen.random() - 0.5) * speed_mps
            py = radius_m * math.sin(a) + (gen.random() - 0.5) * speed_mps
            if all(math.hypot(px - sx, py - sy) >= gap and math.hypot(-px - gx, -py - gy) >= gap
                   for (sx, sy), (gx, gy) in zip(starts, goals, strict=True)):
                break
        else:
            raise InvalidParameterError(f"circle_crossing: no room for {n} people on a {radius_m:g} m circle")
        starts.append((px, py))
        goals.append((-px, -py))
    return tuple(PersonSpec((cx + s[0], cy + s[1]),
                            goals_xy_m=((cx + g[0], cy + g[1]), (cx + s[0], cy + s[1])),
                            speed_mps=speed_mps, radius_m=person_radius_m, pause_range_s=(0.0, 0.0))
                 for s, g in zip(starts, goals, strict=True))


def _free_route_point(grid: GridMap, pts: np.ndarray, radius_m: float, from_end: bool) -> tuple[float, float]:
    blocked = grid.inflated(radius_m).occupied
    order = range(len(pts) - 1, -1, -1) if from_end else range(len(pts))
    for k in order:
        c = grid.world_to_cell(pts[k])
        if grid.in_bounds(c) and not blocked[int(c[0]), int(c[1])]:
            centre = grid.cell_to_world(c)
            return float(centre[0]), float(centre[1])
    raise ScenarioError(f"no point of the route has room for a person of radius {radius_m:g} m{_label(grid)}")


def hallway_head_on(grid: GridMap, route_xy_m, radius_m: float = 0.25, speed_mps: float = 1.0,
                    reactive: bool | None = True) -> tuple[PersonSpec, ...]:
    """A person walking the robot's route the other way: from its end to its start, then leaving.

    The person starts at the cell centre of the route point nearest its end whose cell has room for
    them (the map inflated by ``radius_m``) and walks to the one nearest its start; ``repeat`` False.

    Parameters
    ----------
    grid : GridMap
        The map.
    route_xy_m : array (m, 2)
        The robot's route (m), from its start to its goal.
    radius_m, speed_mps : float
        The person's radius (m) and preferred speed (m/s).
    reactive : bool or None
        Whether the person avoids the robot (None: drawn).

    Returns
    -------
    tuple of PersonSpec
        The people, for :class:`People`.

    Raises
    ------
    homenav.errors.InvalidParameterError
        A value out of its range.
    homenav.errors.ScenarioError
        No point of the route has room for the person.

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.maps import GridMap
    >>> g = GridMap(np.zeros((5, 20), dtype=bool), 0.2)
    >>> (s,) = hallway_head_on(g, [(0.5, 0.5), (3.5, 0.5)])
    >>> s.start_xy_m, s.goals_xy_m
    ((3.5, 0.5), ((0.5, 0.5),))
    """
    pts = np.asarray(route_xy_m, dtype=float).reshape(-1, 2)
    if len(pts) < 2 or not np.isfinite(pts).all():
        raise InvalidParameterError("route_xy_m must be at least two finite (x, y) points")
    start = _free_route_point(grid, pts, radius_m, from_end=True)
    goal = _free_route_point(grid, pts, radius_m, from_end=False)
    return (PersonSpec(start, goals_xy_m=(goal,), speed_mps=speed_mps, radius_m=radius_m, reactive=reactive,
                       repeat=False, pause_range_s=(0.0, 0.0)),)


def standing_person(xy_m, leave_after_s: float, exit_xy_m=None, radius_m: float = 0.25,
                    reactive: bool | None = True) -> tuple[PersonSpec, ...]:
    """A person standing at ``xy_m`` for ``leave_after_s`` seconds, then walking away: to
    ``exit_xy_m`` and out of the world, or (None) on to goals drawn from the map's places.

    Parameters
    ----------
    xy_m : (float, float)
        Where the person stands (m).
    leave_after_s : float
        How long (s, [0, 3600]).
    exit_xy_m : (float, float), optional
        Where they go then, and leave the world; None: on to goals drawn from the map's places.
    radius_m : float
        Their radius (m).
    reactive : bool or None
        Whether they avoid the robot (None: drawn).

    Returns
    -------
    tuple of PersonSpec
        The people, for :class:`People`.

    Raises
    ------
    homenav.errors.InvalidParameterError
        A value out of its range (the message names it).

    Examples
    --------
    >>> (s,) = standing_person((1.0, 2.0), 5.0, exit_xy_m=(3.0, 2.0))
    >>> s.initial_pause_s, s.goals_xy_m, s.repeat
    (5.0, ((3.0, 2.0),), False)
    """
    goals = () if exit_xy_m is None else (_pair("exit_xy_m", exit_xy_m),)
    return (PersonSpec(_pair("xy_m", xy_m), goals_xy_m=goals, initial_pause_s=leave_after_s,
                       radius_m=radius_m, reactive=reactive, repeat=exit_xy_m is None,
                       pause_range_s=(0.0, 0.0)),)


def walking_pair(start_xy_m, goals_xy_m=(), group: int = 0, spacing_m: float = 0.7,
                 radius_m: float = 0.25, speed_mps: float | None = None) -> tuple[PersonSpec, ...]:
    """Two people walking together (one group): the leader at ``start_xy_m`` with the goals, the
    follower ``spacing_m`` to the leader's left (facing the first goal, or +x without goals).

    Parameters
    ----------
    start_xy_m : (float, float)
        The leader's start (m).
    goals_xy_m : sequence of (float, float)
        The pair's goals; empty: drawn.
    group : int
        Their group id.
    spacing_m : float
        The follower's offset (m), at least both radii.
    radius_m : float
        Both radii (m).
    speed_mps : float or None
        Both preferred speeds (None: drawn each).

    Returns
    -------
    tuple of PersonSpec
        The people, for :class:`People`.

    Raises
    ------
    homenav.errors.InvalidParameterError
        A value out of its range (the message names it).

    Examples
    --------
    >>> a, b = walking_pair((1.0, 1.0), ((4.0, 1.0),))
    >>> b.start_xy_m, a.group == b.group, b.goals_xy_m
    ((1.0, 1.7), True, ())
    """
    sx, sy = _pair("start_xy_m", start_xy_m)
    goals = tuple(_pair("goals_xy_m", g) for g in goals_xy_m)
    spacing_m = check_range("spacing_m", spacing_m, 2 * radius_m, 3.0)
    hx, hy = (goals[0][0] - sx, goals[0][1] - sy) if goals else (1.0, 0.0)
    n = math.hypot(hx, hy) or 1.0
    fx, fy = sx - hy / n * spacing_m, sy + hx / n * spacing_m
    return (PersonSpec((sx, sy), goals_xy_m=goals, radius_m=radius_m, speed_mps=speed_mps, group=group),
            PersonSpec((round(fx, 12), round(fy, 12)), radius_m=radius_m, speed_mps=speed_mps, group=group))


def kitchen(grid: GridMap, counters, k: int = 2, radius_m: float = 0.25,
            pause_range_s: tuple[float, float] = (2.0, 8.0)) -> tuple[PersonSpec, ...]:
    """``k`` people working at the ``counters`` (standing spots, m): person j starts at counter
    ``j mod m`` and visits the others in turn, pausing ``pause_range_s`` at each, for ever. Each
    spot is moved to the centre of the nearest cell within 0.5 m that has room for the person.

    Parameters
    ----------
    grid : GridMap
        The map.
    counters : array (m, 2)
        Standing spots at the counters (m), at least two.
    k : int
        People, in [1, m].
    radius_m : float
        Their radius (m).
    pause_range_s : (float, float)
        The pause at each spot (s).

    Returns
    -------
    tuple of PersonSpec
        The people, for :class:`People`.

    Raises
    ------
    homenav.errors.InvalidParameterError
        A value out of its range.
    homenav.errors.ScenarioError
        A spot with no room for a person within 0.5 m.

    Examples
    --------
    >>> import numpy as np
    >>> from homenav.maps import GridMap
    >>> g = GridMap(np.zeros((10, 10), dtype=bool), 0.2)
    >>> [s.goals_xy_m for s in kitchen(g, [(0.5, 0.5), (1.5, 1.5)], k=2)]
    [((1.5, 1.5), (0.5, 0.5)), ((0.5, 0.5), (1.5, 1.5))]
    """
    pts = np.asarray(counters, dtype=float).reshape(-1, 2)
    if len(pts) < 2 or not np.isfinite(pts).all():
        raise InvalidParameterError("kitchen needs at least two finite counter spots (x, y)")
    k = int(check_range("k", k, 1, len(pts)))
    blocked = grid.inflated(radius_m).occupied
    free = np.argwhere(~blocked)
    if not len(free):
        raise ScenarioError(f"the map{_label(grid)} has no room for a person of radius {radius_m:g} m")
    centres = grid.cell_to_world(free)
    spots = []
    for p in pts:
        d = np.hypot(centres[:, 0] - p[0], centres[:, 1] - p[1])
        j = int(np.argmin(d))
        if d[j] > 0.5:
            raise ScenarioError(f"counter spot ({p[0]:g}, {p[1]:g}) has no room for a person within 0.5 m"
                                f"{_label(grid)}")
        spots.append((round(float(centres[j, 0]), 12), round(float(centres[j, 1]), 12)))
    m = len(spots)
    return tuple(PersonSpec(spots[j % m], goals_xy_m=tuple(spots[(j + t) % m] for t in range(1, m + 1)),
                            radius_m=radius_m, pause_range_s=pause_range_s) for j in range(k))
