"""The paper's published numbers (Li et al., Sensors 2026, 26, 3300; SPEC §8), as data.

Everything here is **the paper's**, never ours: the report prints these only in columns labelled
"paper", beside the numbers this project measures. Nothing in homenav reads them as an input or
tunes anything toward them. Times in Tables 4, 5 and 9 are MATLAB R2021a milliseconds; compare
ratios, not absolute values.

Each table is ``{row label: {metric: value}}``; row labels are the configuration labels used by
:mod:`homenav.experiments.configs`, metric names are the column names of our results.
"""

from __future__ import annotations

from dataclasses import dataclass

SOURCE = "Li et al., Sensors 2026, 26, 3300 (SPEC §8)"

#: Table 4, alpha sweep of the adaptive JPS on the home map's fixed query.
TABLE4 = {
    "alpha=0.10": {"time_ms": 31.8, "expanded": 42, "length_m": 11.12},
    "alpha=0.20": {"time_ms": 27.5, "expanded": 35, "length_m": 11.12},
    "alpha=0.25": {"time_ms": 24.0, "expanded": 30, "length_m": 11.12},
    "alpha=0.30": {"time_ms": 22.6, "expanded": 27, "length_m": 11.57},
    "alpha=0.40": {"time_ms": 21.5, "expanded": 25, "length_m": 11.73},
}

#: Table 5, density window of the adaptive JPS.
TABLE5 = {
    "window=3": {"time_ms": 31.8, "expanded": 35, "length_m": 11.34},
    "window=5": {"time_ms": 24.0, "expanded": 30, "length_m": 11.12},
    "window=7": {"time_ms": 28.5, "expanded": 53, "length_m": 11.12},
}

#: Table 6, base look-ahead distance D_b (look-ahead strategy). The paper varies one parameter at a
#: time with the others at their defaults and does not name the weight policy; its D_b = 1.2 m row
#: (7 switches, 16.74 s) is its fixed-weight DWA row of Tables 10 and 11, so the sweep is read as,
#: and run with, the fixed-weight DWA.
TABLE6 = {
    "D_b=0.5": {"waypoint_switches": 16, "navigation_time_s": 19.97},
    "D_b=0.8": {"waypoint_switches": 13, "navigation_time_s": 18.64},
    "D_b=1.0": {"waypoint_switches": 11, "navigation_time_s": 18.83},
    "D_b=1.2": {"waypoint_switches": 7, "navigation_time_s": 16.74},
    "D_b=1.5": {"waypoint_switches": 7, "navigation_time_s": 17.84},
    "D_b=2.0": {"waypoint_switches": 6, "navigation_time_s": 18.59},
}

#: Table 7, membership-function robustness (the perturbed row is the mean over 10 perturbed sets).
TABLE7 = {
    "nominal": {"navigation_time_s": 15.24, "success": 0.92},
    "perturbed (10 sets)": {"navigation_time_s": 15.58, "success": 0.91},
}

#: Table 9, global planners on the home map's fixed query (50 repeats).
TABLE9 = {
    "dijkstra": {"cost_cells": 55.60, "length_m": 11.12, "expanded": 446, "time_ms": 804, "efficiency": 0.79},
    "astar-euclidean": {
        "cost_cells": 55.60, "length_m": 11.12, "expanded": 279, "time_ms": 233, "efficiency": 0.79,
    },
    "jps": {"cost_cells": 55.60, "length_m": 11.12, "expanded": 94, "time_ms": 51, "efficiency": 0.79},
    "adaptive-jps": {
        "cost_cells": 55.60, "length_m": 11.12, "expanded": 30, "time_ms": 24, "efficiency": 0.79,
    },
}

#: Table 10, waypoint strategies (both with the fixed-weight DWA).
TABLE10 = {
    "all-jump-points": {
        "waypoint_switches": 18, "success": 0.70, "clearance_mean_m": 0.51, "tracking_error_m": 0.23,
        "path_length_m": 10.94, "navigation_time_s": 20.04,
    },
    "look-ahead": {
        "waypoint_switches": 7, "success": 0.84, "clearance_mean_m": 0.57, "tracking_error_m": 0.27,
        "path_length_m": 10.42, "navigation_time_s": 16.74,
    },
}

#: Table 11, DWA weight policies (all with the look-ahead strategy).
TABLE11 = {
    "fixed": {
        "success": 0.84, "clearance_mean_m": 0.57, "tracking_error_m": 0.27, "path_length_m": 10.42,
        "navigation_time_s": 16.74,
    },
    "fuzzy": {
        "success": 0.92, "clearance_mean_m": 0.60, "tracking_error_m": 0.27, "path_length_m": 10.70,
        "navigation_time_s": 15.24,
    },
    "pso": {
        "success": 0.90, "clearance_mean_m": 0.59, "tracking_error_m": 0.28, "path_length_m": 10.95,
        "navigation_time_s": 15.51,
    },
}

TABLES = {
    "T4": TABLE4, "T5": TABLE5, "T6": TABLE6, "T7": TABLE7, "T9": TABLE9, "T10": TABLE10, "T11": TABLE11,
}


@dataclass(frozen=True)
class Claim:
    """One of the paper's comparisons: ``metric`` of ``treatment`` against ``baseline`` in ``table``.

    ``paper_change_pct`` is the relative change the paper reports; ``direction`` is the sign the
    paper claims (-1: treatment lower, +1: treatment higher, 0: no difference); ``paper_p`` the
    p-value it states (None if it gives none).
    """

    cid: str
    table: str
    metric: str
    baseline: str
    treatment: str
    paper_change_pct: float
    direction: int
    paper_p: float | None
    headline: bool = False
    text: str = ""


#: The paper's comparisons, with the p-values it prints (§4.1-4.3).
CLAIMS = (
    Claim("C1", "T9", "expanded", "jps", "adaptive-jps", -68.09, -1, 0.001, True,
          "adaptive JPS expands fewer nodes than JPS"),
    Claim("C2", "T9", "time_ms", "jps", "adaptive-jps", -52.94, -1, 0.001, True,
          "adaptive JPS searches faster than JPS"),
    Claim("C3", "T9", "expanded", "dijkstra", "adaptive-jps", -93.27, -1, None, False,
          "adaptive JPS expands fewer nodes than Dijkstra"),
    Claim("C4", "T9", "expanded", "astar-euclidean", "adaptive-jps", -89.24, -1, None, False,
          "adaptive JPS expands fewer nodes than (Euclidean) A*"),
    Claim("C5", "T9", "cost_cells", "jps", "adaptive-jps", 0.0, 0, None, False,
          "adaptive JPS paths cost the same as optimal (JPS) paths"),
    Claim("C6", "T10", "waypoint_switches", "all-jump-points", "look-ahead", -61.11, -1, 0.001, False,
          "look-ahead strategy switches waypoints less often"),
    Claim("C7", "T10", "success", "all-jump-points", "look-ahead", 20.00, 1, 0.01, False,
          "look-ahead strategy succeeds more often"),
    Claim("C8", "T10", "clearance_mean_m", "all-jump-points", "look-ahead", 11.76, 1, 0.05, False,
          "look-ahead strategy keeps more clearance"),
    Claim("C9", "T10", "path_length_m", "all-jump-points", "look-ahead", -4.75, -1, 0.05, False,
          "look-ahead strategy drives a shorter path"),
    Claim("C10", "T10", "navigation_time_s", "all-jump-points", "look-ahead", -16.47, -1, 0.01, False,
          "look-ahead strategy arrives sooner"),
    Claim("C11", "T10", "tracking_error_m", "all-jump-points", "look-ahead", 17.39, 0, 0.12, False,
          "tracking error not significantly different (paper: +17.39 %, p = 0.12)"),
    Claim("C12", "T11", "success", "fixed", "fuzzy", 9.52, 1, 0.01, False,
          "fuzzy DWA succeeds more often than fixed-weight DWA"),
    Claim("C13", "T11", "clearance_mean_m", "fixed", "fuzzy", 5.26, 1, 0.05, False,
          "fuzzy DWA keeps more clearance than fixed-weight DWA"),
    Claim("C14", "T11", "navigation_time_s", "fixed", "fuzzy", -8.96, -1, 0.01, False,
          "fuzzy DWA arrives sooner than fixed-weight DWA"),
    Claim("C15", "T11", "path_length_m", "fixed", "fuzzy", 2.69, 0, 0.11, False,
          "path length not significantly different (paper: p = 0.11)"),
    Claim("C16", "T11", "tracking_error_m", "fixed", "fuzzy", 0.0, 0, 1.0, False,
          "tracking error unchanged (paper: p = 1.000)"),
    Claim("C17", "T11", "success", "pso", "fuzzy", 2.22, 1, None, False,
          "fuzzy DWA succeeds more often than PSO-DWA"),
    Claim("C18", "T11", "navigation_time_s", "pso", "fuzzy", -1.74, -1, None, False,
          "fuzzy DWA arrives sooner than PSO-DWA"),
    Claim("C19", "FULL", "success", "baseline", "full", 31.43, 1, None, True,
          "full method (look-ahead + fuzzy) succeeds more often than the baseline fusion "
          "(all jump points + fixed DWA)"),
    Claim("C20", "FULL", "navigation_time_s", "baseline", "full", -23.95, -1, None, True,
          "full method arrives sooner than the baseline fusion"),
    # §3.2's reading of Tables 4 and 5 (no p-values given)
    Claim("C21", "T4", "expanded", "alpha=0.10", "alpha=0.40", -40.48, -1, None, False,
          "a larger alpha (0.40 vs 0.10) expands fewer nodes"),
    Claim("C22", "T4", "time_ms", "alpha=0.10", "alpha=0.40", -32.39, -1, None, False,
          "a larger alpha (0.40 vs 0.10) searches faster"),
    Claim("C23", "T5", "time_ms", "window=5", "window=7", 18.75, 1, None, False,
          "the 7 x 7 density window searches slower than 5 x 5"),
    Claim("C24", "T5", "expanded", "window=5", "window=7", 76.67, 1, None, False,
          "the 7 x 7 density window expands more nodes than 5 x 5"),
)

#: the claims whose metric is a measured time (judged on the interleaved thread-CPU timing jobs)
TIMING_CLAIMS = tuple(c.cid for c in CLAIMS if c.metric == "time_ms")

#: The paper's values behind the full-method headline (Table 10 traditional vs Table 11 fuzzy).
FULL = {
    "baseline": {"success": 0.70, "navigation_time_s": 20.04},
    "full": {"success": 0.92, "navigation_time_s": 15.24},
}


def paper_value(table: str, row: str, metric: str) -> float | None:
    """The paper's number for ``(table, row, metric)``, or None if the paper gives none."""
    src = FULL if table == "FULL" else TABLES.get(table, {})
    return src.get(row, {}).get(metric)


def pct_change(baseline: float, treatment: float) -> float:
    """Relative change ``(treatment - baseline) / baseline`` in percent; nan if baseline is 0."""
    if baseline == 0:
        return float("nan")
    return 100.0 * (treatment - baseline) / baseline
