"""The behaviour battery: a fixed set of episodes whose every outcome, step count and final pose
must not change when the code is restructured (issue 22: "behaviour does not change").

The battery, both configurations (``paper``, ``default``) and both weight policies (``fuzzy``,
``fixed``) on each of:

* ``static``  -- the static benchmark pairs, seed 0: every shared ROS map x 5 pairs and every
  shared HouseExpo plan x 3 pairs, no movers (needs the shared data, ``HOMENAV_DATA``);
* ``paper``   -- the paper scenario, seeds 0-49;
* ``layouts`` -- generated layouts 0-49 with two crossing movers, seed 0;

plus ``reproduce`` -- a reproduction's ``results.csv`` with ``--reps 3`` (its deterministic
columns: everything but measured times).

Each episode is digested as ``outcome steps sha`` where ``sha`` hashes the final pose's exact
floats (``float.hex``): a restructure that changes a single bit of any trajectory changes it.

Run ``python tests/battery.py record`` to write ``tests/data/battery_digest.txt`` and ``python
tests/battery.py check`` to compare (both take ``--parts``, ``--every K`` for every K-th episode
and ``--workers N``). Floating-point results of numpy's vectorised transcendental functions differ
by CPU family (its AVX-512 paths round differently), so the digest is recorded twice: as this
machine runs it (``native``) and with numpy's AVX-512 dispatch turned off (``portable``, what a
machine without AVX-512 computes); :func:`check` picks the one the running numpy matches.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DIGEST = HERE / "data" / "battery_digest.txt"
PARTS = ("static", "paper", "layouts", "reproduce")
CONFIGS = ("paper", "default")
POLICIES = ("fuzzy", "fixed")
#: numpy dispatch groups whose versions of sin/cos/exp round differently from the AVX2 ones
AVX512_GROUPS = ("X86_V4", "AVX512_ICL", "AVX512_SKX")


def cpu_flavour() -> str:
    """``native`` where numpy dispatches AVX-512 code, ``portable`` otherwise (x86 without it, or
    with it turned off by ``NPY_DISABLE_CPU_FEATURES``), ``other`` off x86."""
    import platform

    if platform.machine() not in ("x86_64", "AMD64"):
        return "other"
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as feats
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as feats
    return "native" if any(feats.get(g) for g in AVX512_GROUPS) else "portable"


def machine_signature(flavour: str) -> str:
    """What the digest's bits depend on besides the code: the CPU model and family, the numpy,
    numba and Python versions, and the numpy dispatch flavour."""
    import platform
    import sys as _sys

    import numba
    import numpy as np

    info: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            info.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    model = (f"{info.get('model name', '')} family {info.get('cpu family', '?')} "
             f"model {info.get('model', '?')}")
    py = ".".join(map(str, _sys.version_info[:2]))
    return (f"{platform.machine()}; {model or platform.processor()}; numpy {np.__version__}; "
            f"numba {numba.__version__}; python {py}; {flavour}")


def portable_env() -> dict:
    """The environment that makes this machine compute as one without AVX-512 does."""
    env = dict(os.environ)
    if cpu_flavour() == "native":
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(AVX512_GROUPS)
    return env


def _tasks(part: str) -> list:
    """The battery's tasks of ``part`` in a fixed order."""
    from homenav.tasks.maps import expand_maps
    from homenav.tasks.task import build_tasks

    configs, policies = list(CONFIGS), list(POLICIES)
    if part == "static":
        out = []
        for spec, n in (("ros", 5), ("houseexpo", 3)):
            out += build_tasks(expand_maps([spec]), n, 0, configs, policies, 0, None)
        return out
    if part == "paper":
        return build_tasks(expand_maps(["paper"]), 50, 0, configs, policies, 0, None)
    if part == "layouts":
        return build_tasks(expand_maps(["layouts:50"]), 1, 0, configs, policies, 2, None)
    raise ValueError(part)


def _key(t) -> str:
    return f"{t.entry.group}/{t.entry.label}/{t.pair_index}/{t.seed}/{t.config}/{t.policy}/{t.movers}"


#: an outcome as one letter in the digest
_OUTCOME = {"reached": "r", "collision": "c", "timeout": "t", "no-path": "n", "refused": "x"}


def _digest_task(t) -> tuple[str, str]:
    """``(key, "<outcome letter><steps> <sha6 of the final pose's exact floats>")``."""
    from homenav.experiments.evaluate import run_task

    row = run_task(t, keep_result=True)
    res = row.get("result")
    if res is None:
        return _key(t), f"{_OUTCOME.get(row['outcome'], '?')}0 -"
    st = res.final_state
    pose = " ".join(float(v).hex() for v in (st.x_m, st.y_m, st.theta_rad, st.v_mps, st.omega_radps))
    sha = hashlib.sha256(pose.encode()).hexdigest()[:6]
    return _key(t), f"{_OUTCOME.get(res.metrics.outcome, '?')}{res.metrics.steps} {sha}"


def run_part(part: str, every: int = 1, workers: int = 2) -> list[tuple[str, str]]:
    """``[(episode key, digest)]`` of every ``every``-th task of ``part``, in task order."""
    if part == "reproduce":
        return _reproduce()
    tasks = _tasks(part)[::every]
    if workers <= 1:
        return [_digest_task(t) for t in tasks]
    import concurrent.futures as cf
    import multiprocessing as mp

    with cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("fork")) as pool:
        return list(pool.map(_digest_task, tasks, chunksize=4))


#: results.csv columns that measure time (they vary run to run; the reproduction's own list)
_TIMED = ("time_ms", "time_ms_a", "time_ms_b", "wall_s", "plan_time_s")


def _reproduce() -> list[tuple[str, str]]:
    """Digest of a ``homenav reproduce --reps 3`` run's ``results.csv`` (deterministic columns)."""
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "repro"
        cmd = [sys.executable, "-m", "homenav.cli", "reproduce", "--reps", "3", "--out", str(out),
               "--no-progress", "--no-figures", "--workers", "2", "--timing-rounds", "2"]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        return digest_results_csv((out / "results.csv").read_text())


def digest_results_csv(text: str) -> list[tuple[str, str]]:
    """``[(row i, sha)]`` of each row of a ``results.csv`` without its measured times, then the
    columns' own digest."""
    rows = list(csv.DictReader(io.StringIO(text)))
    keep = [c for c in (rows[0].keys() if rows else []) if c not in _TIMED]
    out = []
    for i, r in enumerate(rows):
        line = "|".join(f"{c}={r[c]}" for c in keep)
        out.append((f"row {i}", hashlib.sha256(line.encode()).hexdigest()[:6]))
    out.append(("columns", hashlib.sha256(",".join(keep).encode()).hexdigest()[:6]))
    return out


def read_digest(path: Path = DIGEST) -> dict[str, dict]:
    """``{flavour: {"machine": signature, part: [digest, ...]}}`` from the digest file (one line per
    episode, in the battery's task order; the keys are rebuilt from the task list)."""
    out: dict[str, dict] = {}
    if not path.is_file():
        return out
    section: list | None = None
    for line in path.read_text().splitlines():
        if line.startswith("# machine "):
            flavour, sig = line[len("# machine "):].split(" ", 1)
            out.setdefault(flavour, {})["machine"] = sig
        elif line.startswith("["):
            flavour, part = line.strip("[]").split()
            section = out.setdefault(flavour, {}).setdefault(part, [])
        elif line and not line.startswith("#") and section is not None:
            section.append(line)
    return out


def write_digest(data: dict[str, dict], path: Path = DIGEST) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = ["# homenav behaviour battery (tests/battery.py): per flavour and part, one line per episode "
             "in task order:", "# <outcome letter><steps> <sha of the final pose>; reproduce: a sha per "
             "results.csv row"]
    lines += [f"# machine {flavour} {data[flavour]['machine']}" for flavour in sorted(data)
              if "machine" in data[flavour]]
    for flavour in sorted(data):
        for part in PARTS:
            if part in data[flavour]:
                lines.append(f"[{flavour} {part}]")
                lines += list(data[flavour][part])
    path.write_text("\n".join(lines) + "\n")


def compare(part: str, got: list[tuple[str, str]], want: list[str]) -> list[str]:
    """The episodes of ``got`` whose digest differs from ``want`` (same order), as messages."""
    if len(got) != len(want):
        return [f"{part}: {len(got)} episodes now, {len(want)} recorded"]
    return [f"{part} {k}: recorded {w}, now {v}" for (k, v), w in zip(got, want, strict=True) if v != w]


def _main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("action", choices=("record", "check", "run"))
    ap.add_argument("--parts", default=",".join(PARTS))
    ap.add_argument("--every", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--flavour", choices=("native", "portable", "both"), default="both")
    args = ap.parse_args()
    parts = [p for p in args.parts.split(",") if p]
    if args.action == "run":  # one flavour, this process's: print "key<TAB>value" lines
        print(f"machine\t{machine_signature(cpu_flavour())}", flush=True)
        for part in parts:
            for k, v in run_part(part, args.every, args.workers):
                print(f"{k}\t{v}", flush=True)
        return 0
    flavours = ("native", "portable") if args.flavour == "both" else (args.flavour,)
    if cpu_flavour() != "native":
        flavours = tuple(f for f in flavours if f == cpu_flavour())
    data = read_digest()
    bad = 0
    for flavour in flavours:
        env = portable_env() if flavour == "portable" else dict(os.environ)
        for part in parts:
            t0 = time.perf_counter()
            cmd = [sys.executable, __file__, "run", "--parts", part, "--every", str(args.every),
                   "--workers", str(args.workers)]
            out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
            got = [tuple(line.split("\t", 1)) for line in out.splitlines() if line]
            machine = got.pop(0)[1]
            dt = time.perf_counter() - t0
            mine = data.setdefault(flavour, {})
            if args.action == "record":
                mine["machine"] = machine
                mine[part] = [v for _, v in got]
                print(f"{flavour} {part}: {len(got)} recorded in {dt:.0f} s", flush=True)
                continue
            if machine != mine.get("machine"):
                print(f"{flavour}: recorded on {mine.get('machine')}, this is {machine}: bits may differ "
                      "for that reason alone")
            want = mine.get(part, [])[:: args.every] if part != "reproduce" else mine.get(part, [])
            diff = compare(part, got, want)
            bad += len(diff)
            print(f"{flavour} {part}: {len(got)} checked in {dt:.0f} s, {len(diff)} differ", flush=True)
            for msg in diff[:20]:
                print("   " + msg)
    if args.action == "record":
        write_digest(data)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.path.insert(0, str(HERE.parent / "src"))
    sys.exit(_main())
