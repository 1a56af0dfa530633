"""DWA step time on the built-in home map with two moving obstacles, per weight policy.

Run: ``.venv/bin/python benchmarks/bench_dwa.py [--steps N] [--reference-steps N] [--pipeline NAME]``

States come from a closed-loop drive (fixed weights, waypoint = the map's goal) among two obstacles
moving back and forth across the room; every policy is then timed on the same states. Reported:
JIT warm-up (first call: compile or cache load), median wall time of one full step (evaluate +
policy + choose) per policy, the policy's own overhead, and the numba kernel against the
plain-Python reference; times are thread CPU time. The DWA is the ``paper`` pipeline
(:mod:`homenav.local.pipelines`) unless ``--pipeline`` names another. The target (issue 3) is a
median step of at most 1 ms, i.e. at least 100x faster than the 0.1 s control period.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from homenav.local.dwa import DWA, DWAConfig, policy_context
from homenav.local.policies import make_policy
from homenav.local.robot import RobotState, step
from homenav.local.types import ObstacleSnapshot
from homenav.maps import load_builtin


def _obstacles(t: float) -> ObstacleSnapshot:
    # Two discs shuttling between fixed ends (0.7 and 0.9 m/s), across the robot's way.
    ends = [((1.0, 3.0), (6.0, 3.0), 0.7), ((3.5, 1.0), (3.5, 6.5), 0.9)]
    pos, vel = [], []
    for a, b, speed in ends:
        a, b = np.array(a), np.array(b)
        length = np.linalg.norm(b - a)
        s = (speed * t) % (2 * length)
        d = (b - a) / length
        if s <= length:
            pos.append(a + d * s)
            vel.append(d * speed)
        else:
            pos.append(b - d * (s - length))
            vel.append(-d * speed)
    return ObstacleSnapshot(np.array(pos), np.array(vel), np.array([0.2, 0.2]))


def _states(dwa: DWA, home, n: int) -> list[tuple[RobotState, ObstacleSnapshot]]:
    pol = make_policy("fixed")
    st = RobotState(*home.start_xy_m, 0.8)
    out = []
    for k in range(n):
        obs = _obstacles(k * 0.1)
        out.append((st, obs))
        cmd, _, _ = dwa.step_with_policy(dwa.context(st, home.goal_xy_m, home.grid, obs), pol)
        st = step(st, cmd.v_mps, cmd.omega_radps, dwa.robot.dt_s)
        if np.hypot(st.x_m - home.goal_xy_m[0], st.y_m - home.goal_xy_m[1]) < 0.2:
            st = RobotState(*home.start_xy_m, 0.8)
    return out


def _time(fn, items, repeat=1) -> float:
    ts = []
    for it in items:
        for _ in range(repeat):
            t0 = time.thread_time_ns()
            fn(it)
            ts.append((time.thread_time_ns() - t0) * 1e-9)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--reference-steps", type=int, default=3)
    ap.add_argument("--pipeline", default="paper", help="the DWA pipeline: spec, paper or default")
    args = ap.parse_args()

    home = load_builtin("home")
    cfg = DWAConfig()
    dwa = DWA(cfg, pipeline=args.pipeline)
    print(f"DWA: {cfg.v_samples} x {cfg.omega_samples} = {cfg.n_samples} samples, horizon {cfg.horizon_s} s "
          f"at dt {dwa.dt_s} s ({dwa.n_steps} checks per rollout), map {home.grid.shape}, "
          f"2 moving obstacles, pipeline {args.pipeline}")

    def ev(so, reference=False):
        return dwa.evaluate(dwa.context(so[0], home.goal_xy_m, home.grid, so[1]), reference=reference)


    t0 = time.perf_counter()
    so0 = (RobotState(*home.start_xy_m, 0.8), _obstacles(0.0))
    ev(so0)
    warm_dwa = time.perf_counter() - t0
    ev0 = ev(so0)
    warm = {}
    policies = {name: make_policy(name) for name in ("fixed", "fuzzy", "pso")}
    for name, pol in policies.items():
        t0 = time.perf_counter()
        pol.weights(policy_context(ev0))
        warm[name] = time.perf_counter() - t0
    print(f"JIT warm-up (first call; compile, or load from numba's cache): DWA {warm_dwa * 1e3:.1f} ms, "
          + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in warm.items()))

    states = _states(dwa, home, args.steps)
    evals = [ev(so) for so in states]
    ctxs = [policy_context(e) for e in evals]
    print(f"states: {len(states)} from a closed-loop drive; admissible samples per step: median "
          f"{int(np.median([e.admissible.sum() for e in evals]))}, fallback steps "
          f"{sum(not e.admissible.any() for e in evals)}")

    t_eval = _time(ev, states)
    rows = [("evaluate only (numba)", t_eval, None)]
    for name, pol in policies.items():
        if hasattr(pol, "reset"):
            pol.reset()
        t_pol = _time(lambda c, p=pol: p.weights(c), ctxs)

        def full(so, p=pol):
            e = ev(so)
            dwa.choose(e, p.weights(policy_context(e)))

        rows.append((f"step with {name} policy", _time(full, states), t_pol))

    ref_states = states[:: max(1, len(states) // max(1, args.reference_steps))][: args.reference_steps]
    t_ref = _time(lambda so: ev(so, True), ref_states)
    t_num_same = _time(ev, ref_states, repeat=20)

    print()
    print(f"{'what':34s} {'median ms':>10s} {'policy ms':>10s} {'x vs 0.1 s period':>18s}")
    for what, t, tp in rows:
        print(f"{what:34s} {t * 1e3:10.3f} {'' if tp is None else f'{tp * 1e3:.3f}':>10s} {0.1 / t:18.0f}")
    print(f"{'evaluate, Python reference':34s} {t_ref * 1e3:10.1f} {'':>10s} {0.1 / t_ref:18.2f}")
    print(f"numba / reference on the same {len(ref_states)} states: {t_num_same * 1e3:.3f} ms vs "
          f"{t_ref * 1e3:.1f} ms, {t_ref / t_num_same:.0f}x faster")
    worst = max(t for _, t, _ in rows)
    verdict = "met" if worst <= 1e-3 else "NOT met"
    print(f"target: median step <= 1 ms -> {verdict} (slowest {worst * 1e3:.3f} ms)")


if __name__ == "__main__":
    main()
