"""Social navigation metrics: how a robot's run treated the people around it.

Pure functions over an episode's arrays, sampled every ``dt`` seconds: the robot's positions
``robot_xy_m`` ``(n+1, 2)`` and velocities ``robot_vel_mps`` ``(n+1, 2)`` (world frame), the people's
positions ``people_xy_m`` ``(n+1, k, 2)`` and velocities ``people_vel_mps`` ``(n+1, k, 2)``, the radii
(robot: a float; people: ``(k,)``) and optionally ``active`` ``(n+1, k)`` (a person not in the world
at a sample is ignored there). Sample 0 is the start; sample ``t >= 1`` stands for the step ending at
it, so a quantity counted over samples 1..n and multiplied by ``dt`` is a duration.

*Separation* is surface to surface: ``|x_robot - x_person| - r_robot - r_person`` (negative when
the discs overlap). Each function's docstring gives its definition and source. All are O(n k).

References: C. Chen, Y. Liu, S. Kreiss and A. Alahi, "Crowd-robot interaction: crowd-aware robot
navigation with attention-based deep reinforcement learning", ICRA 2019 (CrowdNav: collision rate,
discomfort frequency within 0.2 m); E. T. Hall, *The Hidden Dimension*, Doubleday 1966 (the intimate
zone, 0-45 cm); J. Guzzi, A. Giusti, L. M. Gambardella, G. Theraulaz and G. A. Di Caro, "Human-friendly
robot navigation in dynamic environments", ICRA 2013 (path irregularity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from homenav.errors import InvalidParameterError, check_non_negative, check_positive
from homenav.maps.distance import CONTACT_TOLERANCE_M

#: CrowdNav's discomfort distance (m): closer than this the robot makes people uncomfortable
DANGER_M = 0.2
#: the outer edge of Hall's intimate zone (m, 18 inches)
INTIMATE_M = 0.45


def _track(a, name: str, shape_tail: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name} must be numeric, got {type(a).__name__}") from None
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail or arr.shape[0] < 1:
        raise InvalidParameterError(f"{name} must have shape (n+1, {', '.join(map(str, shape_tail))}), "
                                    f"got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidParameterError(f"{name} must be finite, got a NaN or infinite value")
    return arr


def _people(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, active):
    r = _track(robot_xy_m, "robot_xy_m", (2,))
    p = np.asarray(people_xy_m, dtype=np.float64)
    if p.ndim != 3 or p.shape[0] != r.shape[0] or p.shape[2] != 2:
        raise InvalidParameterError(f"people_xy_m must have shape ({r.shape[0]}, k, 2), got {p.shape}")
    if not np.isfinite(p).all():
        raise InvalidParameterError("people_xy_m must be finite, got a NaN or infinite value")
    rr = check_non_negative("robot_radius_m", robot_radius_m)
    radii = np.asarray(people_radii_m, dtype=np.float64).reshape(-1)
    if radii.shape != (p.shape[1],) or not np.isfinite(radii).all() or (radii < 0).any():
        raise InvalidParameterError(
            f"people_radii_m must be {p.shape[1]} finite radii >= 0, got {radii.shape}")
    if active is None:
        act = np.ones(p.shape[:2], dtype=bool)
    else:
        act = np.asarray(active, dtype=bool)
        if act.shape != p.shape[:2]:
            raise InvalidParameterError(f"active must have shape {p.shape[:2]}, got {act.shape}")
    return r, p, rr, radii, act


def separations_m(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, active=None) -> np.ndarray:
    """Surface-to-surface distance of the robot to each person at each sample, ``(n+1, k)``.

    ``inf`` where a person is not active. Negative where the discs overlap.

    Parameters
    ----------
    robot_xy_m : array (n+1, 2)
        The robot's positions (m).
    people_xy_m : array (n+1, k, 2)
        The people's positions (m).
    robot_radius_m : float
        The robot's radius (m, >= 0).
    people_radii_m : array (k,)
        The people's radii (m, >= 0).
    active : array (n+1, k) of bool, optional
        Whether each person is in the world at each sample (default: always).

    Returns
    -------
    numpy.ndarray
        ``(n+1, k)`` separations (m).

    Raises
    ------
    homenav.errors.InvalidParameterError
        Shapes that do not match, a NaN or infinite value, a negative radius or ``dt_s <= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> separations_m([[0, 0], [1, 0]], [[[2, 0]], [[2, 0]]], 0.2, [0.3]).tolist()
    [[1.5], [0.5]]
    """
    r, p, rr, radii, act = _people(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, active)
    d = np.hypot(p[..., 0] - r[:, None, 0], p[..., 1] - r[:, None, 1]) - rr - radii[None, :]
    return np.where(act, d, np.inf)


def min_separation_m(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, active=None) -> float:
    """The smallest surface-to-surface distance between the robot and any person over the run
    (``inf`` with nobody there); negative if they overlapped.

    Parameters
    ----------
    robot_xy_m : array (n+1, 2)
        The robot's positions (m).
    people_xy_m : array (n+1, k, 2)
        The people's positions (m).
    robot_radius_m : float
        The robot's radius (m, >= 0).
    people_radii_m : array (k,)
        The people's radii (m, >= 0).
    active : array (n+1, k) of bool, optional
        Whether each person is in the world at each sample (default: always).

    Returns
    -------
    float
        The smallest separation (m).

    Raises
    ------
    homenav.errors.InvalidParameterError
        Shapes that do not match, a NaN or infinite value, a negative radius or ``dt_s <= 0``.

    Examples
    --------
    >>> min_separation_m([[0, 0], [1, 0]], [[[2, 0]], [[2, 0]]], 0.2, [0.3])
    0.5
    """
    d = separations_m(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, active)
    return float(d.min()) if d.size else math.inf


@dataclass(frozen=True)
class Collision:
    """One contact: from sample ``sample`` (time ``time_s``) person ``person`` overlaps the robot.

    ``robot_closing_mps`` is the robot's velocity component toward the person at that sample,
    ``person_closing_mps`` the person's toward the robot; ``robot_at_fault`` their comparison."""

    sample: int
    time_s: float
    person: int
    robot_closing_mps: float
    person_closing_mps: float
    robot_at_fault: bool


@dataclass(frozen=True)
class Collisions:
    """The contacts of a run, split by fault, with their rates per minute of the run."""

    events: tuple[Collision, ...]
    robot_at_fault: int
    other: int
    robot_at_fault_per_min: float
    other_per_min: float

    @property
    def any(self) -> bool:
        """Whether the run had a collision (CrowdNav's collision rate is the share of such runs)."""
        return bool(self.events)


def collisions(robot_xy_m, robot_vel_mps, people_xy_m, people_vel_mps, robot_radius_m, people_radii_m,
               dt_s: float, active=None) -> Collisions:
    """The robot's contacts with people, each classified as the robot's fault or not.

    A *contact* is a maximal run of samples where a person's separation is below
    ``-CONTACT_TOLERANCE_M`` (the discs overlap; homenav's contact tolerance), counted once at its
    first sample ``t``. With ``u`` the unit vector from the robot to the person at ``t``, the robot's
    closing speed is ``c_r = v_robot(t) . u`` and the person's ``c_p = v_person(t) . (-u)``. The
    contact is **robot-at-fault** if ``c_r > 0`` and ``c_r > c_p``: the robot was moving into the
    person faster than the person into it -- it drove into a standing or slower person. Otherwise
    (the person walked into a robot that was still, slower, or backing away) it is *other*. Rates are
    per minute of the run (``n dt``). Collision rate over runs, as CrowdNav reports it (Chen et al.
    2019), is the share of runs with :attr:`Collisions.any`.

    Parameters
    ----------
    robot_xy_m : array (n+1, 2)
        The robot's positions (m).
    people_xy_m : array (n+1, k, 2)
        The people's positions (m).
    robot_radius_m : float
        The robot's radius (m, >= 0).
    people_radii_m : array (k,)
        The people's radii (m, >= 0).
    robot_vel_mps : array (n+1, 2)
        The robot's velocities (m/s, world frame), sample by sample.
    people_vel_mps : array (n+1, k, 2)
        The people's velocities (m/s).
    dt_s : float
        The sampling period (s).
    active : array (n+1, k) of bool, optional
        Whether each person is in the world at each sample (default: always).

    Returns
    -------
    Collisions
        The contacts, their split by fault and their rates per minute.

    Raises
    ------
    homenav.errors.InvalidParameterError
        Shapes that do not match, a NaN or infinite value, a negative radius or ``dt_s <= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> robot = [[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]]           # driving at 1 m/s into a person
    >>> people = [[[0.6, 0.0]], [[0.6, 0.0]], [[0.6, 0.0]]]    # who stands still
    >>> c = collisions(robot, [[1, 0]] * 3, people, np.zeros((3, 1, 2)), 0.2, [0.25], 0.1)
    >>> c.robot_at_fault, c.other, c.events[0].sample
    (1, 0, 2)
    """
    r, p, rr, radii, act = _people(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, active)
    rv = _track(robot_vel_mps, "robot_vel_mps", (2,))
    pv = np.asarray(people_vel_mps, dtype=np.float64)
    if rv.shape != r.shape or pv.shape != p.shape or not np.isfinite(pv).all():
        raise InvalidParameterError(f"velocities must match the positions' shapes {r.shape} and {p.shape}")
    dt = check_positive("dt_s", dt_s)
    sep = separations_m(r, p, rr, radii, act)
    touching = sep < -CONTACT_TOLERANCE_M
    onset = touching.copy()
    onset[1:] &= ~touching[:-1]
    events = []
    for t, j in zip(*np.nonzero(onset), strict=True):
        u = p[t, j] - r[t]
        n = float(np.hypot(*u))
        u = u / n if n > 0 else np.zeros(2)
        cr = float(rv[t] @ u)
        cp = float(pv[t, j] @ -u)
        events.append(Collision(int(t), float(t * dt), int(j), cr, cp, bool(cr > 0 and cr > cp)))
    events.sort(key=lambda e: (e.sample, e.person))
    fault = sum(e.robot_at_fault for e in events)
    minutes = max(len(r) - 1, 1) * dt / 60.0
    other = len(events) - fault
    return Collisions(tuple(events), fault, other, fault / minutes, other / minutes)


@dataclass(frozen=True)
class Danger:
    """Time the robot spent within a distance of someone: seconds and the share of the run."""

    time_s: float
    fraction: float


def time_in_danger(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, dt_s: float,
                   threshold_m: float = DANGER_M, active=None) -> Danger:
    """Time with some person's separation below ``threshold_m`` (default 0.2 m, overlaps included).

    Counted over samples 1..n (each the end of one step of ``dt_s``): ``time_s = dt * count``,
    ``fraction = count / n`` -- CrowdNav's *discomfort frequency* (Chen et al. 2019) with its 0.2 m.

    Parameters
    ----------
    robot_xy_m : array (n+1, 2)
        The robot's positions (m).
    people_xy_m : array (n+1, k, 2)
        The people's positions (m).
    robot_radius_m : float
        The robot's radius (m, >= 0).
    people_radii_m : array (k,)
        The people's radii (m, >= 0).
    dt_s : float
        The sampling period (s).
    threshold_m : float
        The danger distance (m).
    active : array (n+1, k) of bool, optional
        Whether each person is in the world at each sample (default: always).

    Returns
    -------
    Danger
        Time (s) and share of the run.

    Raises
    ------
    homenav.errors.InvalidParameterError
        Shapes that do not match, a NaN or infinite value, a negative radius or ``dt_s <= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> d = time_in_danger(np.zeros((3, 2)), [[[1, 0]], [[1, 0]], [[0.6, 0]]], 0.2, [0.25], 0.1)
    >>> round(d.time_s, 9), d.fraction
    (0.1, 0.5)
    """
    dt = check_positive("dt_s", dt_s)
    thr = check_non_negative("threshold_m", threshold_m)
    sep = separations_m(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, active)
    n = sep.shape[0] - 1
    if n == 0:
        return Danger(0.0, 0.0)
    near = (sep[1:] < thr).any(axis=1) if sep.shape[1] else np.zeros(n, dtype=bool)
    count = int(near.sum())
    return Danger(count * dt, count / n)


def intrusions_per_min(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, dt_s: float,
                       threshold_m: float = INTIMATE_M, active=None) -> float:
    """Personal-space intrusions per minute: entries of the robot into a person's intimate zone.

    An intrusion is one (person, sample) where the separation drops below ``threshold_m`` (default
    0.45 m, the outer edge of Hall's intimate zone, 1966) having been at or above it at the previous
    sample (or at sample 0 if already below). Divided by the run's length ``n dt`` in minutes.

    Parameters
    ----------
    robot_xy_m : array (n+1, 2)
        The robot's positions (m).
    people_xy_m : array (n+1, k, 2)
        The people's positions (m).
    robot_radius_m : float
        The robot's radius (m, >= 0).
    people_radii_m : array (k,)
        The people's radii (m, >= 0).
    dt_s : float
        The sampling period (s).
    threshold_m : float
        The personal-space distance (m).
    active : array (n+1, k) of bool, optional
        Whether each person is in the world at each sample (default: always).

    Returns
    -------
    float
        Intrusions per minute.

    Raises
    ------
    homenav.errors.InvalidParameterError
        Shapes that do not match, a NaN or infinite value, a negative radius or ``dt_s <= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> xy = [[[2.0, 0]], [[0.6, 0]], [[2.0, 0]], [[0.6, 0]], [[2.0, 0]]]   # in and out twice
    >>> round(intrusions_per_min(np.zeros((5, 2)), xy, 0.2, [0.25], 0.5 * 60 / 4), 9)
    4.0
    """
    dt = check_positive("dt_s", dt_s)
    thr = check_non_negative("threshold_m", threshold_m)
    sep = separations_m(robot_xy_m, people_xy_m, robot_radius_m, people_radii_m, active)
    inside = sep < thr
    entries = inside.copy()
    entries[1:] &= ~inside[:-1]
    minutes = max(sep.shape[0] - 1, 1) * dt / 60.0
    return float(entries.sum()) / minutes


@dataclass(frozen=True)
class TimeLost:
    """Per leg (or person) the time lost to the robot, and totals over the legs both runs finished."""

    per_leg_s: np.ndarray
    total_s: float
    mean_s: float
    unfinished: int


def time_lost(times_with_robot_s, times_without_robot_s) -> TimeLost:
    """The time people lose because of the robot: their path times with it minus without it.

    Both arrays hold the same legs (a person's walk from one goal to the next, or a whole walk) in
    the same order, from two runs of the same seed, one with the robot and one without (the people
    draw the same speeds, goals and pauses, so a difference is the robot's doing until their paths
    part). NaN marks a leg not finished in a run: such legs are left out of the totals and counted
    in ``unfinished`` (finished without the robot but not with it). A negative entry is time gained.

    Parameters
    ----------
    times_with_robot_s, times_without_robot_s : array (m,)
        Each leg's path time (s) in the run with the robot and in the run without it; NaN unfinished.

    Returns
    -------
    TimeLost
        Per leg and totals.

    Raises
    ------
    homenav.errors.InvalidParameterError
        Arrays of different lengths, a negative or infinite time.

    Examples
    --------
    >>> t = time_lost([5.0, 7.5, np.nan], [5.0, 6.0, 4.0])
    >>> t.per_leg_s.tolist()[:2], t.total_s, t.unfinished
    ([0.0, 1.5], 1.5, 1)
    """
    a = np.asarray(times_with_robot_s, dtype=np.float64).reshape(-1)
    b = np.asarray(times_without_robot_s, dtype=np.float64).reshape(-1)
    if a.shape != b.shape:
        raise InvalidParameterError(f"the two runs must list the same legs, got {a.shape} and {b.shape}")
    if np.isinf(a).any() or np.isinf(b).any() or (a[~np.isnan(a)] < 0).any() or (b[~np.isnan(b)] < 0).any():
        raise InvalidParameterError("path times must be finite and >= 0 (NaN for an unfinished leg)")
    d = a - b
    both = ~np.isnan(d)
    unfinished = int((np.isnan(a) & ~np.isnan(b)).sum())
    total = float(d[both].sum())
    return TimeLost(d, total, total / int(both.sum()) if both.any() else 0.0, unfinished)


def time_lost_from_legs(legs_with_robot, legs_without_robot) -> TimeLost:
    """:func:`time_lost` over the legs of two runs of one seed (``People.legs``): each leg of the run
    without the robot, matched by (person, leg index) with the same leg of the run with it (NaN
    where that run did not finish it, or gave it up).

    Parameters
    ----------
    legs_with_robot, legs_without_robot : sequence of homenav.sim.people.Leg
        Anything with ``person``, ``index`` and ``time_s`` (NaN if given up).

    Returns
    -------
    TimeLost
        As :func:`time_lost`, legs ordered by (person, index).

    Examples
    --------
    >>> from homenav.sim.people import Leg
    >>> alone = [Leg(0, 0, (1.0, 1.0), 0.0, 4.0, True), Leg(0, 1, (2.0, 1.0), 5.0, 8.0, True)]
    >>> shared = [Leg(0, 0, (1.0, 1.0), 0.0, 6.5, True)]
    >>> t = time_lost_from_legs(shared, alone)
    >>> t.total_s, t.unfinished
    (2.5, 1)
    """
    with_robot = {(leg.person, leg.index): leg.time_s for leg in legs_with_robot}
    keys = sorted((leg.person, leg.index) for leg in legs_without_robot)
    alone = {(leg.person, leg.index): leg.time_s for leg in legs_without_robot}
    return time_lost([with_robot.get(k, math.nan) for k in keys], [alone[k] for k in keys])


def path_irregularity_rad_per_m(robot_xy_m, goal_xy_m, heading_rad=None) -> float:
    """Guzzi et al. 2013's path irregularity: unnecessary turning per metre of path (rad/m).

    ``heading`` is the given ``heading_rad`` ``(n+1,)`` (which counts turning in place) or else the
    direction of each displacement longer than 1 mm. The turning is ``T = sum |wrap(h[t+1] - h[t])|``;
    the necessary part is the turn from the first heading to the straight line to the goal,
    ``T0 = |wrap(atan2(goal - x0) - h[0])|``; irregularity ``= max(T - T0, 0) / L``, ``L`` the path
    length (0 for a path shorter than 1 mm).

    Parameters
    ----------
    robot_xy_m : array (n+1, 2)
        The robot's positions (m).
    goal_xy_m : (float, float)
        The goal (m).
    heading_rad : array (n+1,), optional
        The robot's headings (rad); default: from the motion.

    Returns
    -------
    float
        Unnecessary turning per metre (rad/m).

    Raises
    ------
    homenav.errors.InvalidParameterError
        A wrong shape or a NaN.

    Examples
    --------
    >>> path_irregularity_rad_per_m([[0, 0], [1, 0], [2, 0]], (2, 0))        # straight: none
    0.0
    >>> round(path_irregularity_rad_per_m([[0, 0], [1, 0], [1, 1], [2, 1]], (2, 1)), 6)   # 2 x 90 deg
    0.892648
    """
    xy = _track(robot_xy_m, "robot_xy_m", (2,))
    gx, gy = (float(v) for v in goal_xy_m)
    seg = np.diff(xy, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    length = float(lengths.sum())
    if length < 1e-3:
        return 0.0
    if heading_rad is None:
        keep = lengths > 1e-3
        h = np.arctan2(seg[keep, 1], seg[keep, 0])
    else:
        h = np.asarray(heading_rad, dtype=np.float64).reshape(-1)
        if h.shape != (len(xy),) or not np.isfinite(h).all():
            raise InvalidParameterError(f"heading_rad must be {len(xy)} finite angles, got {h.shape}")
    if len(h) == 0:
        return 0.0
    wrap = (np.diff(h) + np.pi) % (2 * np.pi) - np.pi
    turning = float(np.abs(wrap).sum())
    need = abs((math.atan2(gy - xy[0, 1], gx - xy[0, 0]) - h[0] + math.pi) % (2 * math.pi) - math.pi)
    return float(max(turning - need, 0.0) / length)


@dataclass(frozen=True)
class Jerk:
    """The robot's jerk magnitude |d^3x/dt^3| over the run: mean, root mean square and maximum (m/s^3)."""

    mean_mps3: float
    rms_mps3: float
    max_mps3: float


def jerk(robot_vel_mps, dt_s: float) -> Jerk:
    """The robot's jerk from its velocity samples by second differences: ``j_t = (v[t+2] - 2 v[t+1]
    + v[t]) / dt^2`` for t = 0..n-2 (zeros for fewer than three samples). A smoothness measure.

    Parameters
    ----------
    robot_vel_mps : array (n+1, 2)
        The robot's velocities (m/s, world frame).
    dt_s : float
        The sampling period (s).

    Returns
    -------
    Jerk
        Mean, RMS and maximum of the jerk's magnitude (m/s^3).

    Raises
    ------
    homenav.errors.InvalidParameterError
        A wrong shape, a NaN or ``dt_s <= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(6) * 0.1
    >>> v = np.stack([0.5 * 3.0 * t**2, 0 * t], axis=1)   # constant jerk 3 m/s^3 along x
    >>> round(jerk(v, 0.1).mean_mps3, 9)
    3.0
    """
    v = _track(robot_vel_mps, "robot_vel_mps", (2,))
    dt = check_positive("dt_s", dt_s)
    if len(v) < 3:
        return Jerk(0.0, 0.0, 0.0)
    j = (v[2:] - 2 * v[1:-1] + v[:-2]) / (dt * dt)
    m = np.hypot(j[:, 0], j[:, 1])
    return Jerk(float(m.mean()), float(np.sqrt((m * m).mean())), float(m.max()))


@dataclass(frozen=True)
class SocialMetrics:
    """Every metric of this module for one run (see each function)."""

    min_separation_m: float
    collisions: Collisions
    danger: Danger
    intrusions_per_min: float
    path_irregularity_rad_per_m: float
    jerk: Jerk


def social_metrics(robot_xy_m, robot_vel_mps, people_xy_m, people_vel_mps, robot_radius_m, people_radii_m,
                   dt_s: float, goal_xy_m, active=None, heading_rad=None) -> SocialMetrics:
    """All of this module's per-run metrics at once (the time lost needs a second run: :func:`time_lost`).

    Parameters
    ----------
    robot_xy_m, robot_vel_mps, people_xy_m, people_vel_mps, robot_radius_m, people_radii_m, dt_s, active
        As :func:`collisions`.
    goal_xy_m : (float, float)
        The robot's goal (m), for the path irregularity.
    heading_rad : array (n+1,), optional
        The robot's headings, for the path irregularity.

    Returns
    -------
    SocialMetrics
        Every metric of the run.

    Raises
    ------
    homenav.errors.InvalidParameterError
        As the functions it calls.

    Examples
    --------
    >>> import numpy as np
    >>> m = social_metrics(np.c_[np.arange(3) * 0.1, np.zeros(3)], [[1, 0]] * 3, np.full((3, 1, 2), 5.0),
    ...                    np.zeros((3, 1, 2)), 0.2, [0.25], 0.1, (1.0, 0.0))
    >>> m.collisions.any, m.danger.time_s, m.path_irregularity_rad_per_m
    (False, 0.0, 0.0)
    """
    args = (robot_xy_m, people_xy_m, robot_radius_m, people_radii_m)
    return SocialMetrics(
        min_separation_m(*args, active=active),
        collisions(robot_xy_m, robot_vel_mps, people_xy_m, people_vel_mps, robot_radius_m, people_radii_m,
                   dt_s, active),
        time_in_danger(*args, dt_s, active=active),
        intrusions_per_min(*args, dt_s, active=active),
        path_irregularity_rad_per_m(robot_xy_m, goal_xy_m, heading_rad),
        jerk(robot_vel_mps, dt_s),
    )
