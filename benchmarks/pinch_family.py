"""A training family of narrow passages for the navigation study (docs/navigation.md, third round).

Each map is a bordered room of 4-7 m x 3-5 m at 0.05 or 0.1 m cells, split by a wall hanging from
the ceiling that leaves a gap of 0.35-0.5 m (at least the robot's 0.3 m diameter plus 5 cm) above
the floor wall; a third of them add a second wall rising from the floor (an S-bend), a third a box
in front of the first gap. The pairs drawn on it cross the first wall, so every route runs through
the gap and round the wall's end. The maps are written as ROS map_server YAML + PGM.

Seeds below 2000 are not used by the study (an early draw, 1000-1059, had gaps rounded down to
exactly the robot's diameter, which a body cannot pass without touching both sides).

Usage::

    .venv/bin/python benchmarks/pinch_family.py OUT_FOLDER FIRST_SEED LAST_SEED_EXCLUSIVE
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from PIL import Image


def make_map(seed: int, out: Path) -> tuple[Path, dict]:
    """Write map ``pinch-SEED`` into ``out``; returns its YAML path and its parameters."""
    rng = np.random.default_rng(seed)
    res = float(rng.choice([0.05, 0.1]))
    w_m, h_m = rng.uniform(4, 7), rng.uniform(3, 5)
    rows, cols = int(round(h_m / res)), int(round(w_m / res))
    occ = np.zeros((rows, cols), bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    # rounded up: a gap exactly as wide as the robot leaves no clearance on either side
    gap = max(1, int(np.ceil(rng.uniform(0.35, 0.5) / res - 1e-9)))
    th = max(1, int(round(rng.uniform(0.05, 0.25) / res)))
    c0 = int(cols * rng.uniform(0.35, 0.55))
    occ[: rows - 1 - gap, c0:c0 + th] = True
    kind = int(rng.integers(0, 3))
    if kind >= 1:
        c1 = min(cols - 2 - th, c0 + th + max(gap + 2, int(rng.uniform(0.5, 1.2) / res)))
        gap2 = max(1, int(np.ceil(rng.uniform(0.35, 0.6) / res - 1e-9)))
        occ[1 + gap2:, c1:c1 + th] = True
    if kind == 2:
        br = rows - 1 - gap - int(rng.uniform(0.3, 0.8) / res)
        bc = c0 - int(rng.uniform(0.4, 0.9) / res)
        s = int(rng.uniform(0.2, 0.5) / res)
        occ[max(1, br - s):br, max(1, bc - s):bc] = True
    name = f"pinch-{seed}"
    Image.fromarray(np.where(occ, 0, 254).astype(np.uint8)).save(out / f"{name}.pgm")
    (out / f"{name}.yaml").write_text(
        f"image: {name}.pgm\nresolution: {res}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    meta = {"seed": seed, "res": res, "gap_m": gap * res, "wall_m": th * res, "kind": kind,
            "wall_x_m": c0 * res}
    return out / f"{name}.yaml", meta


def make_family(out: Path, first: int, last: int) -> dict[str, dict]:
    """Maps ``first .. last - 1`` into ``out`` (created); returns {yaml path: parameters}."""
    out.mkdir(parents=True, exist_ok=True)
    family = {}
    for s in range(first, last):
        p, m = make_map(s, out)
        family[str(p)] = m
    (out / "family.json").write_text(json.dumps(family, indent=1))
    return family


def crossing_pairs(pairs, meta: dict, n: int):
    """The first ``n`` of ``pairs`` whose start and goal lie on opposite sides of the first wall."""
    lo, hi = meta["wall_x_m"] - 0.3, meta["wall_x_m"] + meta["wall_m"] + 0.3
    keep = [p for p in pairs if (p.start_xy_m[0] < lo and p.goal_xy_m[0] > hi)
            or (p.goal_xy_m[0] < lo and p.start_xy_m[0] > hi)]
    return keep[:n]


if __name__ == "__main__":
    make_family(Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]))
