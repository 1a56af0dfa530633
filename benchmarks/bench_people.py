"""People's cost per control step: ``People.advance(0.1)`` with 1, 5 and 10 people, beside the reference.

    .venv/bin/python benchmarks/bench_people.py [--rounds 15] [--batch 50] [--reference-batch 2]

Maps: the built-in ``home`` map and a generated 40 x 40 layout (``generate_home(1, 40, 40, 0.2)``).
Each person starts on a free cell and walks to goals drawn from the map's places, the robot
present (a disc driving across the map, seen by the reactive people), the default configuration
(Moussaid et al. 2009, 0.05 s internal steps: two per advance). The routes to every place are
computed before timing (a route is a one-off cost per goal: reported separately), so the medians are
the steady state an episode sees. Timing: thread CPU time (``time.thread_time_ns``) of a batch of
advances, per advance, the configurations interleaved round by round in one process; medians over
the rounds. The plain-Python reference (``people_kernels.advance_people_reference``) runs the same
walks. The target: 10 people add at most 10 % to a control step of about 0.3 ms, i.e. about 30 us.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from homenav.maps import load_builtin
from homenav.sim import people_kernels as K
from homenav.sim.people import PLACE_KINDS, People, PeopleConfig, PersonSpec, home_places, route_carrots
from homenav.tasks.layouts import generate_home

RADIUS_M = 0.25


class ReferencePeople(People):
    """The same walk, each internal step by the plain-Python reference."""

    def advance(self, dt, robot=None):
        self._robot[:5] = robot if robot is not None else 0.0
        self._robot[5] = 0.0 if robot is None else 1.0
        h = self.config.step_s
        self.t_s += dt
        todo = int(math.floor(self.t_s / h + 1e-9)) - self._steps
        while todo > 0:
            done, ev = K.advance_people_reference(todo, h, self._st, self._fp, self._goal, self._mode,
                                                  self._leader, self._timer, self._carrots, self.grid,
                                                  self._robot, self._lp)
            self._steps += done
            todo -= done
            if ev >= 0:
                self._handle(ev)


def _specs(grid, k, seed):
    free = np.argwhere(~grid.inflated(RADIUS_M).occupied)
    rng = np.random.default_rng(seed)
    starts = []
    for c in rng.permutation(len(free)):
        xy = grid.cell_to_world(free[c])
        if all(math.hypot(*(xy - s)) > 0.8 for s in starts):
            starts.append(xy)
        if len(starts) == k:
            break
    return [PersonSpec((float(s[0]), float(s[1])), radius_m=RADIUS_M) for s in starts]


class Run:
    """One configuration's walk, advanced batch by batch."""

    def __init__(self, grid, k, cls, seed=0):
        self.people = cls(_specs(grid, k, seed), grid, PeopleConfig(), rng=seed)
        left, right, bottom, top = grid.extent_m()
        self.span = (left + 0.5, right - 0.5, 0.5 * (bottom + top))
        self.t = 0

    def batch(self, n):
        x0, x1, y = self.span
        for _ in range(n):
            x = x0 + (x1 - x0) * (0.5 + 0.5 * math.sin(0.02 * self.t))
            self.people.advance(0.1, robot=(x, y, 0.4, 0.0, 0.15))
            self.t += 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--batch", type=int, default=50, help="compiled advances timed together")
    ap.add_argument("--reference-batch", type=int, default=2, help="reference advances timed together")
    args = ap.parse_args(argv)
    maps = {"home": load_builtin("home").grid, "layout 40x40": generate_home(1, 40, 40, 0.2)}
    route_ms = {}
    for name, grid in maps.items():
        places = home_places(grid, RADIUS_M)
        pts = np.concatenate([places.of(kind) for kind in PLACE_KINDS])
        t = time.thread_time_ns()
        for p in pts:
            route_carrots(grid, p, RADIUS_M)
        route_ms[name] = (time.thread_time_ns() - t) / 1e6 / len(pts)
    runs = {}
    for name, grid in maps.items():
        for k in (1, 5, 10):
            for impl, cls in (("compiled", People), ("reference", ReferencePeople)):
                runs[(name, k, impl)] = Run(grid, k, cls)
    for run in runs.values():  # compile, and leave the start behind
        run.batch(5)
    times: dict = {key: [] for key in runs}
    for _ in range(args.rounds):
        for key, run in runs.items():
            n = args.batch if key[2] == "compiled" else args.reference_batch
            t = time.thread_time_ns()
            run.batch(n)
            times[key].append((time.thread_time_ns() - t) / 1e3 / n)
    print(f"People.advance(0.1): median thread CPU time per call (us), {args.rounds} interleaved rounds")
    print(f"{'map':<14}{'people':>7}{'compiled':>11}{'reference':>12}{'ratio':>8}{'of 0.3 ms':>11}")
    for name in maps:
        for k in (1, 5, 10):
            c = statistics.median(times[(name, k, "compiled")])
            r = statistics.median(times[(name, k, "reference")])
            print(f"{name:<14}{k:>7}{c:>11.1f}{r:>12.0f}{r / c:>8.0f}{100 * c / 300:>10.1f}%")
    for name, ms in route_ms.items():
        print(f"route (cost-to-go + carrots) on {name}: {ms:.2f} ms per goal, once per (goal, radius)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
