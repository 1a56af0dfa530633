"""The ecosystem layer's costs: Gymnasium steps vs Episode.step, the ROS 2 bag, start-up.

    .venv/bin/python benchmarks/bench_ecosystem.py [--repeats R] [--startups N]

Prints markdown tables of medians on the default episode (the paper scenario on the home map,
seed 0): steps per second of ``Episode.step()`` (the navigator decides), of ``Episode.step(cmd)``
(external commands: no DWA), of ``HomeNavEnv.step`` driven by the expert and by replayed commands
(the observation's cost on top), the bag's write time and size, and the wall time of
``python -c "import homenav"`` and of a warm ``homenav plan --map home`` (subprocesses).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _episode_rates(repeats: int) -> list[tuple[str, float, int]]:
    from homenav.sim import Scenario, run_episode
    from homenav.sim.episode import Episode

    s = Scenario()
    ref = run_episode(s, 0)  # warm-up (compiles, caches)
    cmds = list(zip(ref.log.v_mps.tolist(), ref.log.omega_radps.tolist(), strict=True))
    rows = []

    def rate(fn) -> tuple[float, int]:
        out = []
        for _ in range(repeats):
            ep = Episode(s, 0)
            ep.reset()
            t0 = time.perf_counter()
            n = fn(ep)
            out.append(n / (time.perf_counter() - t0))
        return statistics.median(out), n

    def nav(ep):
        while not ep.done:
            ep.step()
        return ep.steps

    def ext(ep):
        for c in cmds:
            if ep.done:
                break
            ep.step(c)
        return ep.steps

    rows.append(("Episode.step() (navigator: DWA + fuzzy weights)", *rate(nav)))
    rows.append(("Episode.step((v, omega)) (external commands, no DWA)", *rate(ext)))
    try:
        import gymnasium

        import homenav.gym  # noqa: F401
    except ImportError:
        return rows
    env = gymnasium.make("homenav/HomeNav-v0").unwrapped

    def env_rate(policy) -> tuple[float, int]:
        out = []
        for _ in range(repeats):
            env.reset(seed=0, options={"scenario": s})
            t0 = time.perf_counter()
            n, done = 0, False
            while not done:
                _, _, term, trunc, _ = env.step(policy(n))
                n, done = n + 1, term or trunc
            out.append(n / (time.perf_counter() - t0))
        return statistics.median(out), n

    rows.append(("HomeNavEnv.step(expert action) (navigator + observation)",
                 *env_rate(lambda k: env.expert_action())))
    rows.append(("HomeNavEnv.step(replayed action) (observation, no DWA)",
                 *env_rate(lambda k: list(cmds[min(k, len(cmds) - 1)]))))
    ep = env.episode
    t0 = time.perf_counter()
    for _ in range(200):
        env.observer(ep)
    rows.append(("observation alone (scan of 36 beams, 4 movers)", 200 / (time.perf_counter() - t0), 200))
    return rows


def _bag(repeats: int) -> tuple[float, int, int] | None:
    try:
        from homenav.rosbag import write_episode_bag
        from homenav.sim import Scenario, run_episode

        res = run_episode(Scenario(), 0)
        d = Path(tempfile.mkdtemp())
        write_episode_bag(d / "warm", res)
        times = []
        for i in range(repeats):
            t0 = time.perf_counter()
            p = write_episode_bag(d / f"b{i}", res)
            times.append(time.perf_counter() - t0)
        size = sum(f.stat().st_size for f in p.iterdir())
        shutil.rmtree(d)
        return statistics.median(times), size, len(res.log)
    except ImportError:
        return None


def _startup(cmd: list[str], n: int) -> float:
    subprocess.run(cmd, capture_output=True, check=True)  # warm
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True)
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--startups", type=int, default=9)
    args = ap.parse_args()
    print("| loop | steps/s (median) | steps |\n|---|---|---|")
    for name, r, n in _episode_rates(args.repeats):
        print(f"| {name} | {r:,.0f} | {n} |")
    bag = _bag(args.repeats)
    if bag is not None:
        t, size, n = bag
        print(f"\nbag of the default episode ({n} steps): write {t * 1e3:.0f} ms (median of {args.repeats}), "
              f"{size / 1024:.0f} KiB (metadata.yaml + episode.mcap, zstd chunks)")
    py = sys.executable
    homenav_cli = str(Path(py).with_name("homenav"))
    print(f"\n| start-up (median of {args.startups}, warm) | s |\n|---|---|")
    print(f"| python -c pass | {_startup([py, '-c', 'pass'], args.startups):.3f} |")
    print(f"| python -c 'import homenav' | {_startup([py, '-c', 'import homenav'], args.startups):.3f} |")
    plan_s = _startup([homenav_cli, "plan", "--map", "home"], args.startups)
    print(f"| homenav plan --map home | {plan_s:.3f} |")


if __name__ == "__main__":
    main()
