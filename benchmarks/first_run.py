"""A newcomer's first run: the README's first command on a fresh clone, timed.

Per run: ``git clone`` of this repository (at ``--ref``) into a new folder, then the README's first
command, ``python3 -m venv .venv && .venv/bin/pip install -q -e . && .venv/bin/homenav navigate
--out homenav-out --force``, with every cache homenav and numba use empty and private to the run
(``HOMENAV_KERNEL_DIR``, ``HOMENAV_TUNING_DIR``, ``NUMBA_CACHE_DIR``: new folders; numba's default
cache beside the sources is new with the clone). It prints the wall time of the venv and install
and of the ``navigate`` command (from its start to its exit, after it printed the episode's metrics),
per run and their medians, with the load average before each run (the machine is shared: the
other work running shows there). Several ``--ref`` take turns, run by run, so that they share the
machine's conditions.

Run from the repository root with any Python 3.10+::

    python3 benchmarks/first_run.py                             # 3 runs of this checkout's HEAD
    python3 benchmarks/first_run.py --ref f5d8058 --ref HEAD    # before and after, in turns
    python3 benchmarks/first_run.py --runs 1 --keep             # keep the clones (printed)
    python3 benchmarks/first_run.py --env HOMENAV_BUILD_KERNELS=0  # the kernels built on first use
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _timed(cmd: str, cwd: Path, env: dict) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, shell=True, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"first_run: `{cmd}` failed ({proc.returncode}) in {cwd}:\n{proc.stdout[-2000:]}"
                 f"\n{proc.stderr[-3000:]}")
    return wall


def one_run(ref: str, root: Path, extra: dict[str, str]) -> tuple[float, float, str]:
    """(install s, navigate s, outcome line) of one fresh clone at ``ref`` under ``root``."""
    clone = root / "clone"
    subprocess.run(["git", "clone", "-q", str(REPO), str(clone)], check=True)
    subprocess.run(["git", "-C", str(clone), "checkout", "-q", ref], check=True)
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("HOMENAV_", "NUMBA_", "VIRTUAL_ENV", "PYTHON"))}
    env.update(HOMENAV_KERNEL_DIR=str(root / "kernels"), HOMENAV_TUNING_DIR=str(root / "tuning"),
               NUMBA_CACHE_DIR=str(root / "numba"))
    if "HOMENAV_DATA" in os.environ:
        env["HOMENAV_DATA"] = os.environ["HOMENAV_DATA"]
    env.update(extra)
    install = _timed("python3 -m venv .venv && .venv/bin/pip install -q -e .", clone, env)
    t0 = time.perf_counter()
    proc = subprocess.run([str(clone / ".venv/bin/homenav"), "navigate", "--out", "homenav-out", "--force"],
                          cwd=clone, env=env, capture_output=True, text=True, check=False)
    navigate = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"first_run: navigate failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    outcome = next((ln for ln in proc.stdout.splitlines() if ln.startswith("outcome")), "?")
    return install, navigate, " ".join(outcome.split())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3, help="fresh runs (default 3)")
    ap.add_argument("--ref", action="append", help="a commit to clone and run (repeatable; default HEAD)")
    ap.add_argument("--keep", action="store_true", help="keep the clones (default: removed)")
    ap.add_argument("--env", action="append", default=[], metavar="NAME=VALUE",
                    help="an environment variable for the install and the run (repeatable)")
    args = ap.parse_args(argv)
    extra = dict(kv.split("=", 1) for kv in args.env)
    refs = [subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", r], capture_output=True,
                           text=True, check=True).stdout.strip() for r in (args.ref or ["HEAD"])]
    rows: dict[str, list[tuple[float, float]]] = {ref: [] for ref in refs}
    print(f"first run of {', '.join(refs)}: {args.runs} fresh clones each"
          + (f", with {' '.join(args.env)}" if args.env else "") + "\n")
    print("| run | commit | load avg (1 min) | venv + install s | navigate s | both s | outcome |")
    print("|---|---|---|---|---|---|---|")
    for i in range(args.runs):
        for ref in refs:
            root = Path(tempfile.mkdtemp(prefix=f"homenav-first-run-{ref}-"))
            load = os.getloadavg()[0]
            try:
                install, navigate, outcome = one_run(ref, root, extra)
            finally:
                if not args.keep:
                    shutil.rmtree(root, ignore_errors=True)
            rows[ref].append((install, navigate))
            print(f"| {i + 1} | {ref} | {load:.2f} | {install:.1f} | {navigate:.1f} "
                  f"| {install + navigate:.1f} | {outcome} |" + (f" {root}" if args.keep else ""), flush=True)
    for ref, got in rows.items():
        cols = ([r[0] for r in got], [r[1] for r in got], [r[0] + r[1] for r in got])
        med = [statistics.median(c) for c in cols]
        print(f"| median | {ref} | | {med[0]:.1f} | {med[1]:.1f} | {med[2]:.1f} | |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
