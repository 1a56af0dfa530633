"""``homenav fuzzy``: evaluate, tabulate or draw the paper's fuzzy weight controller.

    homenav fuzzy --heading RAD --distance M [--json]   one input: raw and normalised weights
    homenav fuzzy --surface N [--json]                   an N x N grid over both universes
    homenav fuzzy --plot DIR                             Figures 3 and 4 as PNGs in DIR

``--perturbed SEED`` uses a Table 7 perturbed controller instead; ``--resolution`` sets the
output sampling. Inputs outside [0, π] rad and [0, 3] m are clipped (``inf`` counts as the
universe's top); NaN is an error. The JSON record of one input gives the values as given
(``heading``, ``distance``; ``null`` for ±inf, so the line stays strict JSON), the values the
controller used (``heading_used``, ``distance_used``) and ``clipped`` (true if they differ).

Bounds, so that no flag can make the command allocate without end: ``--surface`` N in
[2, 1001] (a million inferences), ``--resolution`` in [2, 100001], ``--perturbed`` SEED >= 0.
``--plot DIR`` follows the output-folder rules of ``navigate``: DIR is checked and locked before
drawing, refused if it holds files unless ``--force`` (which replaces the figures of a previous
run and leaves other files alone), and the figures appear together at the end.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from homenav.errors import InvalidParameterError
from homenav.fileio import OutputFolder
from homenav.limits import check_optional, check_value
from homenav.local.fuzzy.engine import DEFAULT_RESOLUTION
from homenav.local.fuzzy.paper import OUTPUT_NAMES, FuzzyController, paper_controller, perturbed_controller

MEMBERSHIP_FILE = "fuzzy_memberships.png"
#: Largest --surface N (N x N inferences) and --resolution.
MAX_SURFACE = 1001
MAX_RESOLUTION = 100_001


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "fuzzy",
        help="evaluate or plot the fuzzy DWA weight controller",
        description="Evaluate, tabulate or plot the paper's fuzzy controller (SPEC §5). Inputs outside "
        "the universes (e in [0, pi] rad, d in [0, 3] m) are clipped.",
    )
    p.add_argument("--heading", type=float, metavar="RAD", help="heading deviation e to the waypoint (rad)")
    p.add_argument("--distance", type=float, metavar="M", help="distance d to the nearest obstacle (m)")
    p.add_argument("--surface", type=int, metavar="N",
                   help=f"evaluate an N x N grid spanning both universes (2 <= N <= {MAX_SURFACE})")
    p.add_argument("--plot", type=Path, metavar="DIR", help="write the membership and surface figures to DIR")
    p.add_argument("--force", action="store_true",
                   help="with --plot: use a non-empty DIR, replacing a previous run's figures")
    p.add_argument("--json", action="store_true", help="print JSON (one object per line for --surface)")
    p.add_argument("--resolution", type=int, default=DEFAULT_RESOLUTION, metavar="N",
                   help=f"samples of each output universe (default {DEFAULT_RESOLUTION}, at most "
                   f"{MAX_RESOLUTION})")
    p.add_argument("--perturbed", type=int, metavar="SEED",
                   help="use the controller with every vertex perturbed by ±10%% (Table 7) from SEED (>= 0)")
    return p


def _controller(args) -> FuzzyController:
    if args.perturbed is not None:
        return perturbed_controller(args.perturbed, resolution=args.resolution)
    return paper_controller(args.resolution)


def _record(raw) -> dict:
    s = sum(raw)
    return {
        "raw": dict(zip(OUTPUT_NAMES, raw, strict=True)),
        "normalised": {k: v / s for k, v in zip(OUTPUT_NAMES, raw, strict=True)},
    }


def run(args) -> int:
    modes = [args.heading is not None or args.distance is not None, args.surface is not None,
             args.plot is not None]
    if sum(modes) != 1:
        raise InvalidParameterError("give exactly one of --heading/--distance, --surface N or --plot DIR")
    for flag in ("surface", "resolution", "perturbed"):  # ranges: homenav.limits
        check_optional(f"fuzzy --{flag}", getattr(args, flag), f"--{flag}")
    if args.force and args.plot is None:
        raise InvalidParameterError("--force only applies to --plot DIR")
    if args.heading is not None or args.distance is not None:
        for flag, value in (("--heading", args.heading), ("--distance", args.distance)):
            if value is None:
                raise InvalidParameterError(f"{flag} is required with --heading/--distance")
            check_value(f"fuzzy {flag}", value, flag)
    c = _controller(args)
    out = sys.stdout

    if args.plot is not None:
        from homenav.plotting.fuzzy import SURFACE_FILES, plot_memberships, plot_surfaces

        owned = (MEMBERSHIP_FILE, *SURFACE_FILES.values(), "fuzzy_surface_*.png")
        with OutputFolder(args.plot, force=args.force, owned=owned, what="--plot folder") as folder:
            args._interrupt_hint = f"nothing was written to {args.plot}/"
            with folder.reporting():
                plot_memberships(c, folder.stage(MEMBERSHIP_FILE))
                plot_surfaces(c, folder.stage(MEMBERSHIP_FILE).parent)
            paths = folder.commit()
        for p in sorted(paths, key=lambda q: (q.name != MEMBERSHIP_FILE, q.name)):
            print(p, file=out)
        return 0

    if args.surface is not None:
        from homenav.plotting.fuzzy import surface_grid

        E, D, raw_grid = surface_grid(c, args.surface)
        if not args.json:
            print(f"{'heading':>10} {'distance':>10} " + " ".join(f"{k:>10}" for k in OUTPUT_NAMES)
                  + " " + " ".join(f"{'n_' + k:>10}" for k in OUTPUT_NAMES), file=out)
        for i in range(E.shape[0]):
            for j in range(E.shape[1]):
                r = raw_grid[i, j].tolist()
                if args.json:
                    rec = {"heading": float(E[i, j]), "distance": float(D[i, j]), **_record(r)}
                    print(json.dumps(rec, allow_nan=False), file=out)
                else:
                    s = sum(r)
                    print(f"{E[i, j]:10.6f} {D[i, j]:10.6f} " + " ".join(f"{v:10.6f}" for v in r) + " "
                          + " ".join(f"{v / s:10.6f}" for v in r), file=out)
        return 0

    raw = c.infer(args.heading, args.distance)
    rec = _record(raw)
    e_var, d_var = c.engine.inputs
    e_used = min(max(args.heading, e_var.lo), e_var.hi)
    d_used = min(max(args.distance, d_var.lo), d_var.hi)
    clipped = (e_used, d_used) != (args.heading, args.distance)
    if args.json:
        given = {k: (v if math.isfinite(v) else None)
                 for k, v in (("heading", args.heading), ("distance", args.distance))}
        used = {"heading_used": e_used, "distance_used": d_used, "clipped": clipped}
        print(json.dumps({**given, **used, **rec}, allow_nan=False), file=out)
    else:
        print(f"controller {c.name}: heading {args.heading:g} rad, distance {args.distance:g} m", file=out)
        if clipped:
            print(f"clipped into the universes: heading {e_used:g} rad, distance {d_used:g} m", file=out)
        print(f"{'':>12}" + "".join(f"{k:>10}" for k in OUTPUT_NAMES), file=out)
        for key in ("raw", "normalised"):
            print(f"{key:>12}" + "".join(f"{rec[key][k]:10.6f}" for k in OUTPUT_NAMES), file=out)
    return 0
