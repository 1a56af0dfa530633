"""Adaptive-Octile JPS against JPS on every Moving AI scenario, with and without reopening.

Run:  .venv/bin/python benchmarks/adaptive_jps_table.py [--alpha 0.25] [--window 5] \
          [--out docs/adaptive_jps.md]

For every line of every ``.scen`` under ``$HOMENAV_DATA/movingai`` it runs JPS (optimal; its cost
is checked against the file's optimal length) and the adaptive JPS with ``reopen=True`` and
``reopen=False``, and prints / writes a table per map: queries, share of adaptive results exactly
optimal (cost within 1e-9 of JPS's), worst cost ratio, median and total expansions, expansions
saved against JPS, and the number of (1 + alpha) bound violations.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from homenav.fileio import atomic_write_text
from homenav.maps import read_map, read_scen, scen_map_path
from homenav.maps.shared_data import shared_data_dir
from homenav.search import make_planner, warmup


def run(alpha: float, window: int) -> tuple[list[dict], dict]:
    warmup()
    jps = make_planner("jps")
    variants = {
        "reopen": make_planner("adaptive-jps", alpha=alpha, window=window, reopen=True),
        "no-reopen": make_planner("adaptive-jps", alpha=alpha, window=window, reopen=False),
    }
    rows = []
    totals = {"queries": 0, "jps_mismatch": 0, **{f"{v}_violations": 0 for v in variants}}
    for scen in sorted((shared_data_dir() / "movingai").glob("*/*.scen")):
        queries = read_scen(scen)
        grid = read_map(scen_map_path(scen, queries))
        exp_jps, res = [], {v: {"exp": [], "ratio": [], "time": []} for v in variants}
        t_jps = []
        for q in queries:
            r = jps.plan(grid, q.start_cell, q.goal_cell)
            totals["jps_mismatch"] += not q.matches(r.cost_cells)
            exp_jps.append(r.expanded)
            t_jps.append(r.time_s)
            opt = r.cost_cells
            for v, p in variants.items():
                a = p.plan(grid, q.start_cell, q.goal_cell)
                ratio = a.cost_cells / opt if opt > 0 else 1.0
                res[v]["exp"].append(a.expanded)
                res[v]["ratio"].append(ratio)
                res[v]["time"].append(a.time_s)
                if a.cost_cells > (1 + alpha) * opt + 1e-9:
                    totals[f"{v}_violations"] += 1
        totals["queries"] += len(queries)
        for v in variants:
            ratio = np.array(res[v]["ratio"])
            e = np.array(res[v]["exp"])
            rows.append({
                "map": grid.name, "variant": v, "queries": len(queries),
                "optimal_share": float(np.mean(ratio <= 1 + 1e-9)), "worst_ratio": float(ratio.max()),
                "median_exp_jps": float(np.median(exp_jps)), "median_exp": float(np.median(e)),
                "total_exp_jps": int(np.sum(exp_jps)), "total_exp": int(e.sum()),
                "saved": 1 - e.sum() / max(1, np.sum(exp_jps)),
                "median_time_jps_us": 1e6 * float(np.median(t_jps)),
                "median_time_us": 1e6 * float(np.median(res[v]["time"])),
                "violations": int(np.sum(ratio > 1 + alpha + 1e-9)),
            })
        print(f"{grid.name}: {len(queries)} queries done", file=sys.stderr, flush=True)
    return rows, totals


def table(rows: list[dict], variant: str) -> str:
    head = ("| map | queries | exactly optimal | worst ratio | median exp. JPS | median exp. adaptive "
            "| total exp. JPS | total exp. adaptive | saved | median time JPS / adaptive (µs) "
            "| bound violations |")
    out = [head, "|" + "---|" * 11]
    for r in rows:
        if r["variant"] != variant:
            continue
        out.append(
            f"| {r['map']} | {r['queries']} | {100 * r['optimal_share']:.1f} % | {r['worst_ratio']:.4f} "
            f"| {r['median_exp_jps']:.0f} | {r['median_exp']:.0f} | {r['total_exp_jps']} | {r['total_exp']} "
            f"| {100 * r['saved']:.1f} % | {r['median_time_jps_us']:.0f} / {r['median_time_us']:.0f} "
            f"| {r['violations']} |"
        )
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--alpha", type=float, default=0.25)
    ap.add_argument("--window", type=int, default=5)
    ap.add_argument("--out", type=Path, default=None, help="write the markdown document here")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows, totals = run(args.alpha, args.window)
    elapsed = time.perf_counter() - t0
    parts = []
    for v, title in (("reopen", "Reopening closed nodes (reopen=True, the default)"),
                     ("no-reopen", "Without reopening (reopen=False)")):
        parts.append(f"### {title}\n\n{table(rows, v)}\n")
    body = "\n".join(parts)
    summary = (
        f"alpha = {args.alpha}, window = {args.window}, density_outside = occupied; "
        f"{totals['queries']} queries; JPS cost differs from the file's optimal length on "
        f"{totals['jps_mismatch']}; (1 + alpha) bound violations: reopen {totals['reopen_violations']}, "
        f"no-reopen {totals['no-reopen_violations']}; run time {elapsed:.0f} s."
    )
    print(summary)
    print(body)
    if args.out is not None:
        doc = _DOC.format(summary=summary, body=body, conclusion=_conclusion(totals, args.alpha))
        atomic_write_text(args.out, doc)
    return 0


def _conclusion(totals: dict, alpha: float) -> str:
    n, rv, nv = totals["queries"], totals["reopen_violations"], totals["no-reopen_violations"]
    text = (
        f"With reopening the bound cost <= (1 + alpha) * C* is a theorem (h <= (1 + alpha) * h_oct <= "
        f"(1 + alpha) * h*); measured: {rv} violations in {n} queries. "
    )
    if nv:
        text += (
            f"Without reopening the bound was violated on {nv} of {n} queries, so it does not hold "
            "without reopening; the default is `reopen=True`."
        )
    else:
        text += (
            f"Without reopening it held on all {n} queries here, but the heuristic is not consistent "
            "and no proof covers that case, so the default stays `reopen=True` (proved); "
            "`reopen=False` is an option whose bound is only observed, not guaranteed."
        )
    return text


_DOC = """# Adaptive-Octile JPS on the Moving AI benchmarks

Generated by `.venv/bin/python benchmarks/adaptive_jps_table.py --out docs/adaptive_jps.md`
(maps from `$HOMENAV_DATA/movingai`, see the data's SOURCES.md). The adaptive heuristic is
h(n) = h_oct(n) * (1 + alpha * (1 - rho(n))) (SPEC section 2); "exactly optimal" means cost within
1e-9 of JPS's (JPS's cost itself equals every file's optimal length); "ratio" is adaptive cost /
optimal cost; "saved" is 1 - total adaptive expansions / total JPS expansions; times are the
kernel's `time_s` on a shared, loaded machine (indicative only).

{summary}

{body}
## Conclusion about the bound

{conclusion}
How it is tested: `tests/test_search_scen.py` checks cost <= (1 + alpha) * optimal for the default
(`reopen=True`) on every line of every scenario file, and for `reopen=False` on every line except a
seeded 1 500-line sample of the maze file (all lines with `HOMENAV_FULL_PROOF=1`);
`tests/test_search_properties.py` checks the reopening bound on random grids for any alpha in
[0, sqrt 2 - 1] and windows 3, 5, 7.
"""

if __name__ == "__main__":
    raise SystemExit(main())
