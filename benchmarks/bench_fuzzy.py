"""Fuzzy inference speed: homenav's Mamdani engine vs scikit-fuzzy, same controller, same run.

    .venv/bin/python benchmarks/bench_fuzzy.py [--batch 10000] [--repeats 7]

Both evaluate the paper's controller (SPEC §5) with 1,001 output samples. Reported: median
wall time per single call (``FuzzyController.infer`` vs ``ControlSystemSimulation.compute`` on a
fresh input each call), per input in a batch (``infer_many`` vs scikit-fuzzy's array inputs, run
on a smaller batch and scaled per input, since it costs milliseconds each), homenav's numpy
reference for scale, and the numba JIT warm-up (first call in a fresh process, with a cold and a
warm on-disk cache). Ratios are scikit-fuzzy time / homenav time.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

from homenav.local.fuzzy import paper_controller

WARMUP_SNIPPET = (
    "import time; t = time.perf_counter(); "
    "from homenav.local.fuzzy import paper_controller; c = paper_controller(); t1 = time.perf_counter(); "
    "c.infer(0.3, 1.0); t2 = time.perf_counter(); print(t1 - t, t2 - t1)"
)


def _first_call_s(cache_dir: str | None) -> tuple[float, float]:
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", WARMUP_SNIPPET], env=env, check=True, capture_output=True,
                         text=True).stdout.split()
    return float(out[0]), float(out[1])


def _median_per_item(fn, items, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn(items)
        times.append((time.perf_counter() - t) / len(items))
    return statistics.median(times)


def _skfuzzy_sim(controller):
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    ants, cons = {}, {}
    for v in controller.engine.inputs:
        verts = np.array([x for _, ms in v.sets for x in ms.vertices])
        uni = np.unique(np.concatenate([np.linspace(v.lo, v.hi, 101), verts]))
        ants[v.name] = ctrl.Antecedent(uni, v.name)
        for label, ms in v.sets:
            ants[v.name][label] = fuzz.trimf(uni, list(ms.vertices))
    for v in controller.engine.outputs:
        uni = np.linspace(v.lo, v.hi, controller.resolution)
        cons[v.name] = ctrl.Consequent(uni, v.name)
        for label, ms in v.sets:
            cons[v.name][label] = fuzz.trimf(uni, list(ms.vertices))
    rules = []
    for r in controller.engine.rules:
        (v1, s1), (v2, s2) = r.antecedents
        rules.append(ctrl.Rule(ants[v1][s1] & ants[v2][s2], [cons[v][s] for v, s in r.consequents]))
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=10_000)
    ap.add_argument("--skfuzzy-batch", type=int, default=200, help="batch size for scikit-fuzzy's array mode")
    ap.add_argument("--single", type=int, default=2000, help="single calls per homenav repeat")
    ap.add_argument("--skfuzzy-single", type=int, default=100, help="single calls per scikit-fuzzy repeat")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", DeprecationWarning)  # scikit-fuzzy 0.5 on recent numpy

    with tempfile.TemporaryDirectory() as cold:
        imp_cold, jit_cold = _first_call_s(cold)
    imp_warm, jit_warm = _first_call_s(None)

    c = paper_controller()
    c.infer(0.3, 1.0)
    rng = np.random.default_rng(0)
    pts = rng.uniform([0.0, 0.0], [np.pi, 3.0], size=(max(args.batch, args.single), 2))
    sim = _skfuzzy_sim(c)

    def ours_single(items):
        for e, d in items:
            c.infer(e, d)

    def sk_single(items):
        for e, d in items:
            sim.input["e"] = e
            sim.input["d"] = d
            sim.compute()

    single_pts = [tuple(p) for p in pts[: args.single].tolist()]
    t_ours_1 = _median_per_item(ours_single, single_pts, args.repeats)
    # scikit-fuzzy caches results by input: every repeat gets inputs it has not seen
    sk_repeats = max(3, args.repeats // 2)
    fresh = iter(rng.uniform([0.0, 0.0], [np.pi, 3.0], size=(sk_repeats, args.skfuzzy_single, 2)).tolist())
    t_sk_1 = _median_per_item(lambda _: sk_single(next(fresh)), [None] * args.skfuzzy_single, sk_repeats)

    batch = pts[: args.batch]
    t_ours_b = _median_per_item(lambda x: c.infer_many(x[:, 0], x[:, 1]), batch, args.repeats)
    t_ref_b = _median_per_item(lambda x: c.engine.infer_reference(x[:, 0], x[:, 1]), batch[:500], 3)

    def sk_batch(x):
        s = _skfuzzy_sim(c)
        s.input["e"] = x[:, 0]
        s.input["d"] = x[:, 1]
        s.compute()

    t_sk_b = _median_per_item(sk_batch, batch[: args.skfuzzy_batch], 3)

    # sanity: the same numbers
    s = _skfuzzy_sim(c)
    s.input["e"] = batch[:50, 0]
    s.input["d"] = batch[:50, 1]
    s.compute()
    sk = np.stack([s.output[k] for k in ("alpha", "beta", "gamma")], axis=1)
    err = float(np.abs(sk - c.infer_many(batch[:50, 0], batch[:50, 1])).max())

    us = 1e6
    rows = [
        ("single call", "homenav infer (numba)", t_ours_1, 1.0),
        ("single call", "scikit-fuzzy ControlSystemSimulation", t_sk_1, t_sk_1 / t_ours_1),
        (f"batch of {args.batch}", "homenav infer_many (numba)", t_ours_b, 1.0),
        (f"batch of {args.batch}", "homenav infer_reference (numpy)", t_ref_b, t_ref_b / t_ours_b),
        (f"batch of {args.skfuzzy_batch}", "scikit-fuzzy array inputs", t_sk_b, t_sk_b / t_ours_b),
    ]
    print(f"paper controller, {c.resolution} output samples; medians of {args.repeats} repeats")
    print(f"{'case':<18} {'implementation':<38} {'per input [us]':>15} {'x slower than homenav':>22}")
    for case, impl, t, ratio in rows:
        print(f"{case:<18} {impl:<38} {t * us:15.2f} {ratio:22.1f}")
    print(f"batch throughput: {1 / t_ours_b:,.0f} inputs/s; max |homenav - scikit-fuzzy| = {err:.1e}")
    print(f"JIT warm-up (fresh process): import+build {imp_cold:.2f} s, first call {jit_cold:.2f} s "
          f"with a cold numba cache; {imp_warm:.2f} s + {jit_warm * 1e3:.1f} ms with the on-disk cache")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
