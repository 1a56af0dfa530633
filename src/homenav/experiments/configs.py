"""What the reproduction runs: every table's configurations, as rows of jobs.

A :class:`Row` is one line of one table in one scope: its label (``alpha=0.25``, ``jps``,
``look-ahead``), the job kind (``plan`` or ``episode``), the job configuration, and the seeds.
Rows compared with each other share their seeds, so every comparison is paired by seed (planner
queries: by query index or timing repeat; episodes: by the episode seed, which fixes the moving
obstacles' speeds).

Scopes of the global tables (T4, T5, T9): ``fixed`` (the map's fixed start/goal; seeds are timing
repeats of one query) and ``pairs`` (``reps`` seeded random start/goal pairs; seed = pair index).
With several maps (``--maps``), T9-T11 run on each map; the report adds a pooled scope.

Scopes of the navigation tables (T6, T7, T10, T11), one set of rows each (:func:`episode_scopes`):

* ``paper`` -- the named navigation configuration ``paper`` (:mod:`homenav.sim.presets`: the
  paper's method with only the DWA departures it needs to run) with SPEC's readings. **The
  verdicts of record are judged here.**
* ``default`` -- the configuration ``default`` (everything that makes the robot arrive), same
  readings, beside it.
* ``paper/<reading>`` -- ``paper`` with one other reading of the paper's text (:data:`READINGS`:
  look-ahead switching on arrival for T6 and T10; movers crossing once for T10 and T11; the fuzzy
  distance input as the nearest mover or the nearest obstacle ahead for T11); docs/readings.md.
* ``spec-dwa`` -- Table 11's three policies with the ``spec`` DWA pipeline (SPEC section 4 read
  literally), configuration ``paper``, on the main map.

Every episode job names its configuration (``config`` in the job), so nothing falls back to the
Scenario's default configuration silently. Table 10 and 11 in the ``paper`` scopes also hold the
strong fixed-weight baselines (:mod:`homenav.experiments.baselines`: ``fixed (tuned)``, the best
constant weights found on training maps and seeds, and ``fixed (fuzzy mean)``, the fuzzy
controller's mean weights there) when they are given to :func:`build_rows`; Table 10's are the
baseline fusion (all jump points) with those weights, for the headline comparison.

Sweeps (``--sweep``, :func:`parse_sweep`): scopes ``sweep:<axis>=<level>`` over generated layouts
by clutter level or size, and one per real map, each with the rows the sweep's claims need
(:data:`SWEEP_ROWS`), on the sweep's own seeds and maps.

Settings the paper fixes (SPEC §8, Table 8): alpha 0.25, window 5, D_b 1.2 m. Table 6 sweeps D_b
with the fixed-weight DWA, since its D_b = 1.2 m row (7 switches, 16.74 s) is the paper's Table 10
look-ahead / Table 11 fixed-weight row; Table 7's nominal row (15.24 s, 0.92) is the Table 11 fuzzy
row. Identical configurations in several tables are one job each (the runner keys jobs by content).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TypedDict

from homenav.errors import InvalidParameterError

TABLE_NAMES = ("T4", "T5", "T6", "T7", "T9", "T10", "T11")
FIGURE_NAMES = tuple(f"F{i}" for i in range(3, 11))
ALL_NAMES = TABLE_NAMES + FIGURE_NAMES
GLOBAL_TABLES = ("T4", "T5", "T9")
SIM_TABLES = ("T6", "T7", "T10", "T11")
MULTIMAP_TABLES = ("T9", "T10", "T11")

ALPHAS = (0.10, 0.20, 0.25, 0.30, 0.40)
WINDOWS = (3, 5, 7)
BASE_DISTANCES = (0.5, 0.8, 1.0, 1.2, 1.5, 2.0)
N_PERTURBED = 10
PERTURB_FRACTION = 0.10
#: perturbation seeds of Table 7's membership sets (disjoint from nothing in particular: they seed
#: the vertex perturbations, not episodes)
PERTURB_SEEDS = tuple(range(1, N_PERTURBED + 1))
ALPHA, WINDOW, BASE_DISTANCE = 0.25, 5, 1.2
#: seed of the random start/goal pairs of each map
PAIRS_SEED = 20260
#: Table 9's planners: (row label, planner name, planner parameters)
PLANNERS_T9: tuple[tuple[str, str, dict[str, object]], ...] = (
    ("dijkstra", "dijkstra", {}),
    ("astar-euclidean", "astar-euclidean", {}),
    ("astar (octile)", "astar", {}),
    ("jps", "jps", {}),
    ("adaptive-jps", "adaptive-jps", {"alpha": ALPHA, "window": WINDOW}),
    ("weighted-astar (adaptive, w=1.5)", "weighted-astar", {"weight": 1.5, "heuristic": "adaptive"}),
)


#: DWA presets an episode job can name instead of the defaults: "spec" = the ``spec`` DWA pipeline
DWA_PRESETS = ("spec",)
#: Table 11's extra scope: the three policies with SPEC section 4's literal DWA, on the main map only
SPEC_DWA_SCOPE = "spec-dwa"
#: the navigation configurations the episode tables run, the one the verdicts are judged on first
NAV_CONFIGS = ("paper", "default")
PRIMARY_CONFIG = "paper"
#: the scopes whose comparisons are the verdicts of record (one Holm family)
PRIMARY_SCOPES = ("fixed", "pairs", PRIMARY_CONFIG)


@dataclass(frozen=True)
class Reading:
    """One reading of the paper's text other than SPEC's, run as its own scope ``paper/<name>``.

    ``axis`` is the open point it settles, ``spec`` SPEC's reading of it; ``tables`` where it
    changes something; ``strategy_params`` / ``motion`` / ``fuzzy_params`` what the jobs set.
    """

    name: str
    axis: str
    spec: str
    text: str
    tables: tuple[str, ...]
    strategy_params: tuple[tuple[str, object], ...] = ()
    motion: str | None = None
    fuzzy_params: tuple[tuple[str, object], ...] = ()

    @property
    def scope(self) -> str:
        return f"{PRIMARY_CONFIG}/{self.name}"


#: the other readings, each reported (docs/readings.md); SPEC's are the primary scopes'
READINGS = (
    Reading("on-arrival", "look-ahead switching", "per-step",
            "look-ahead keeps its waypoint until within the reach tolerance, then jumps to the farthest "
            "visible jump point within D_p", ("T6", "T10"), strategy_params=(("switch_rule", "on-arrival"),)),
    Reading("one-pass", "moving obstacles", "shuttle",
            "each mover crosses from its start to its end once, then leaves the world",
            ("T10", "T11"), motion="one-pass"),
    Reading("fuzzy-movers", "fuzzy distance input", "any",
            "the fuzzy controller's distance input is the nearest moving obstacle only", ("T11",),
            fuzzy_params=(("distance_input", "movers"),)),
    Reading("fuzzy-ahead", "fuzzy distance input", "any",
            "the fuzzy controller's distance input is the nearest obstacle ahead (walls and movers within "
            "+-45 deg of the heading, capped at 3 m)", ("T11",), fuzzy_params=(("distance_input", "ahead"),)),
)
READING_NAMES = tuple(r.name for r in READINGS)
#: the reading SPEC settles on each axis (the primary scopes run these)
SPEC_READINGS = {"look-ahead switching": "per-step", "moving obstacles": "shuttle",
                 "fuzzy distance input": "any"}

#: the fixed-weight baselines: the paper's (the classic MATLAB ratio) and the strong ones
BASELINE_NAMES = ("classic", "tuned", "fuzzy-mean")
BASELINE_LABELS = {"classic": "fixed", "tuned": "fixed (tuned)", "fuzzy-mean": "fixed (fuzzy mean)"}
#: Table 10's baseline fusion (all jump points) with each strong baseline's weights
FUSION_LABELS = {"tuned": "all-jump-points + fixed (tuned)",
                 "fuzzy-mean": "all-jump-points + fixed (fuzzy mean)"}


def parse_readings(text: str | None) -> tuple[str, ...]:
    """``--readings`` text -> reading names: ``all`` (default), ``none`` or a comma list of
    :data:`READING_NAMES`; an unknown name lists the valid ones."""
    if text is None or text.strip().lower() in ("", "all"):
        return READING_NAMES
    if text.strip().lower() == "none":
        return ()
    names = [t.strip() for t in text.split(",") if t.strip()]
    for n in names:
        if n not in READING_NAMES:
            raise InvalidParameterError(
                f"unknown reading '{n}' in --readings; valid reading names: {', '.join(READING_NAMES)} "
                "(or all, none)")
    return tuple(r for r in READING_NAMES if r in names)


def parse_baselines(text: str | None) -> tuple[str, ...]:
    """``--baselines`` text -> baseline names (``classic`` always included, the paper's); an unknown
    name lists the valid ones."""
    if text is None or text.strip().lower() in ("", "all"):
        return BASELINE_NAMES
    names = [t.strip() for t in text.split(",") if t.strip()]
    for n in names:
        if n not in BASELINE_NAMES:
            raise InvalidParameterError(
                f"unknown baseline '{n}' in --baselines; valid baseline names: {', '.join(BASELINE_NAMES)} "
                "(or all)")
    return tuple(b for b in BASELINE_NAMES if b in names or b == "classic")


@dataclass(frozen=True)
class EpisodeScope:
    """A set of navigation rows: ``name`` (the row scope), the configuration, the reading (None: SPEC's)."""

    name: str
    config: str
    reading: Reading | None
    tables: tuple[str, ...]

    @property
    def strong(self) -> bool:
        """Whether this scope holds the strong baselines (the paper configuration's scopes)."""
        return self.config == PRIMARY_CONFIG


def episode_scopes(readings: tuple[str, ...] = READING_NAMES) -> list[EpisodeScope]:
    """The navigation scopes, in report order: ``paper``, ``default``, then each reading's."""
    out = [EpisodeScope(c, c, None, SIM_TABLES) for c in NAV_CONFIGS]
    for r in READINGS:
        if r.name in readings:
            out.append(EpisodeScope(r.scope, PRIMARY_CONFIG, r, r.tables))
    return out


@dataclass(frozen=True)
class Row:
    table: str
    scope: str
    map: str
    label: str
    kind: str
    config: dict
    seeds: tuple[int, ...]


def parse_only(text: str | None) -> tuple[str, ...]:
    """``"T4,T9,F3..F5"`` -> the names, in canonical order; all of them if ``text`` is empty."""
    if text is None or not text.strip():
        return ALL_NAMES
    names: set[str] = set()
    for part in text.split(","):
        p = part.strip().upper()
        if not p:
            continue
        if ".." in p:
            a, b = p.split("..", 1)
            if a not in ALL_NAMES or b not in ALL_NAMES or a[0] != b[0]:
                raise InvalidParameterError(
                    f"bad range '{part.strip()}' in --only; use e.g. F3..F10 or T4..T7"
                )
            i, j = ALL_NAMES.index(a), ALL_NAMES.index(b)
            if j < i:
                raise InvalidParameterError(f"empty range '{part.strip()}' in --only")
            names.update(ALL_NAMES[i : j + 1])
            continue
        if p not in ALL_NAMES:
            raise InvalidParameterError(
                f"unknown table or figure '{part.strip()}' in --only; valid names: {', '.join(ALL_NAMES)} "
                "(ranges like F3..F10 allowed)"
            )
        names.add(p)
    if not names:
        raise InvalidParameterError("--only names nothing to run")
    return tuple(n for n in ALL_NAMES if n in names)


def check_reps(reps) -> int:
    if isinstance(reps, bool) or not isinstance(reps, int) or reps < 1:
        raise InvalidParameterError(f"reps must be a positive integer, got {reps!r}")
    from homenav.limits import max_reps, over_limit

    if reps > max_reps():  # the job list grows with reps: bound it before it is built
        raise over_limit("reps", reps, max_reps(), "HOMENAV_MAX_REPS")
    return reps


def plan_config(map_id: str, query: str, n_pairs: int, planner: str, params: dict) -> dict:
    return {
        "map": map_id,
        "query": query,
        "n_pairs": n_pairs if query == "pairs" else 0,
        "planner": planner,
        "params": dict(params),
    }


def episode_config(
    map_id: str,
    strategy: str,
    base_distance_m: float | None,
    policy: str,
    perturb_seed: int | None = None,
    dwa: str | None = None,
    config: str = PRIMARY_CONFIG,
    strategy_params: dict | None = None,
    motion: str | None = None,
    policy_params: dict | None = None,
) -> dict:
    """An episode job: map, waypoint strategy, weight policy and the named navigation configuration
    ``config`` (``paper`` or ``default``, always written into the job); everything else is the
    Scenario default (planning inflation = robot radius). ``dwa="spec"``: the ``spec`` DWA pipeline.
    ``strategy_params`` (look-ahead only) / ``motion`` / ``policy_params``: a reading's or a
    baseline's settings (left out of the job when empty, so SPEC's readings keep their keys)."""
    from homenav.sim.presets import CONFIG_NAMES

    if config not in CONFIG_NAMES:
        raise InvalidParameterError(f"unknown configuration '{config}'; valid configuration names: "
                                    f"{', '.join(sorted(CONFIG_NAMES))}")
    sp = {"base_distance_m": base_distance_m, **(strategy_params or {})} if strategy == "look-ahead" else {}
    cfg = {"map": map_id, "strategy": strategy, "strategy_params": sp, "policy": policy, "config": config}
    if perturb_seed is not None:
        cfg["perturb"] = {"seed": perturb_seed, "fraction": PERTURB_FRACTION}
    if dwa is not None:
        if dwa not in DWA_PRESETS:
            raise InvalidParameterError(f"unknown DWA preset '{dwa}'; valid: {', '.join(DWA_PRESETS)}")
        cfg["dwa"] = dwa
    if motion is not None and motion != "shuttle":
        cfg["motion"] = motion
    if policy_params:
        cfg["policy_params"] = dict(policy_params)
    return cfg


def weight_params(weights) -> dict:
    """A fixed policy's parameters for ``weights`` (a Weights or a triple), rounded to 1e-6 so the
    job key is short and stable; the triple still sums to 1 (within the policy's 1e-6)."""
    a, b, g = (float(v) for v in (weights.as_tuple() if hasattr(weights, "as_tuple") else weights))
    a, b = round(a, 6), round(b, 6)
    return {"alpha": a, "beta": b, "gamma": round(max(0.0, 1.0 - a - b), 6)}


def build_rows(only: tuple[str, ...], reps: int, maps: tuple[str, ...] = ("home",),
               readings: tuple[str, ...] = READING_NAMES, baselines=None,
               scopes: tuple[str, ...] | None = None) -> list[Row]:
    """Every row of every selected table. ``maps[0]`` is the paper's map for T4-T7.

    Parameters
    ----------
    only, reps, maps
        Tables, repetitions (seeds ``0 .. reps - 1``), maps.
    readings : tuple of str
        The other readings to run (:data:`READING_NAMES`), each its own ``paper/<reading>`` scope.
    baselines : homenav.experiments.baselines.Baselines, optional
        The strong fixed-weight baselines' weights; their rows join Tables 10 and 11 of the
        ``paper`` scopes (None: the paper's classic weights only).
    scopes : tuple of str, optional
        Only the navigation scopes named (default: all of :func:`episode_scopes`).
    """
    reps = check_reps(reps)
    seeds = tuple(range(reps))
    rows: list[Row] = []
    main = maps[0]
    nav_scopes = [sc for sc in episode_scopes(readings) if scopes is None or sc.name in scopes]
    for table in only:
        if table not in TABLE_NAMES:
            continue
        table_maps = maps if table in MULTIMAP_TABLES else (main,)
        for sc in ([None] if table in GLOBAL_TABLES else nav_scopes):
            if sc is not None and table not in sc.tables:
                continue
            for m in table_maps:
                if sc is None:
                    for scope in ("fixed", "pairs"):
                        for label, planner, params in _global_rows(table):
                            cfg = plan_config(m, scope, reps, planner, params)
                            rows.append(Row(table, scope, m, label, "plan", cfg, seeds))
                    continue
                for label, cfg in _sim_rows(table, m, sc, baselines):
                    rows.append(Row(table, sc.name, m, label, "episode", cfg, seeds))
        if table == "T11" and (scopes is None or SPEC_DWA_SCOPE in scopes):
            # what SPEC section 4 read literally gives (our defaults depart from it: docs/dwa_study.md)
            for p in ("fixed", "fuzzy", "pso"):
                cfg = episode_config(main, "look-ahead", BASE_DISTANCE, p, dwa="spec")
                rows.append(Row(table, SPEC_DWA_SCOPE, main, p, "episode", cfg, seeds))
    return rows


def _global_rows(table: str):
    if table == "T4":
        return [(f"alpha={a:.2f}", "adaptive-jps", {"alpha": a, "window": WINDOW}) for a in ALPHAS]
    if table == "T5":
        return [(f"window={w}", "adaptive-jps", {"alpha": ALPHA, "window": w}) for w in WINDOWS]
    return list(PLANNERS_T9)


def _sim_rows(table: str, m: str, sc: EpisodeScope | None = None, baselines=None):
    """``(label, job config)`` of a navigation table's rows in scope ``sc`` (default: ``paper``)."""
    if sc is None:
        sc = EpisodeScope(PRIMARY_CONFIG, PRIMARY_CONFIG, None, SIM_TABLES)
    rd = sc.reading
    la_params = dict(rd.strategy_params) if rd is not None else {}
    motion = rd.motion if rd is not None else None
    fuzzy = dict(rd.fuzzy_params) if rd is not None else {}

    def ep(strategy, d_b, policy, perturb=None, policy_params=None):
        pp = dict(policy_params or {})
        if policy == "fuzzy":
            pp.update(fuzzy)
        return episode_config(m, strategy, d_b, policy, perturb_seed=perturb, config=sc.config,
                              strategy_params=la_params, motion=motion, policy_params=pp)

    strong = []
    if baselines is not None and sc.strong:
        fuzzy_input = fuzzy.get("distance_input", "any")
        for name, w in (("tuned", baselines.tuned), ("fuzzy-mean", baselines.fuzzy_mean.get(fuzzy_input))):
            if w is not None:
                strong.append((name, weight_params(w)))
    if table == "T6":
        return [(f"D_b={d:.1f}", ep("look-ahead", d, "fixed")) for d in BASE_DISTANCES]
    if table == "T7":
        out = [("nominal", ep("look-ahead", BASE_DISTANCE, "fuzzy"))]
        out += [(f"perturbed set {k}", ep("look-ahead", BASE_DISTANCE, "fuzzy", perturb=k))
                for k in PERTURB_SEEDS]
        return out
    if table == "T10":
        out = [
            ("all-jump-points", ep("all-jump-points", None, "fixed")),
            ("look-ahead", ep("look-ahead", BASE_DISTANCE, "fixed")),
        ]
        out += [(FUSION_LABELS[name], ep("all-jump-points", None, "fixed", policy_params=w))
                for name, w in strong]
        return out
    out = [(p, ep("look-ahead", BASE_DISTANCE, p)) for p in ("fixed", "fuzzy", "pso")]
    out += [(BASELINE_LABELS[name], ep("look-ahead", BASE_DISTANCE, "fixed", policy_params=w))
            for name, w in strong]
    return out


def parse_maps(spec: str | None, data_dir=None) -> tuple[str, ...]:
    """``--maps`` text -> the reproduction's map ids (the first is the main map).

    Items, comma-separated, in the map grammar of every command (:mod:`homenav.tasks.maps`):
    ``home``, ``layouts:N`` / ``layouts:N:RxC`` (generated homes, seeds 0..N-1), ``ros`` (every
    shared ROS map), ``ros-homes`` (turtlebot3_world, aws_small_house), ``houseexpo:N`` (the first N
    HouseExpo renders), ``shared``, a map file -- and ``all`` (``home,layouts:10,ros-homes,
    houseexpo:5``). ``home`` is always included first (the paper's map). The ids: ``home``,
    ``layout:SEED:RxC[:cLEVEL]`` and ``file:PATH``.
    """
    from homenav.limits import max_reps, over_limit
    from homenav.tasks.maps import expand_maps, parse_layout_spec

    if spec is None or not spec.strip():
        return ("home",)
    words: list[str] = []
    for it in (s.strip() for s in spec.split(",") if s.strip()):
        words += ["home", "layouts:10", "ros-homes", "houseexpo:5"] if it.lower() == "all" else [it]
    out: list[str] = ["home"]
    for word in words:
        entries = expand_maps([word], data_dir)
        if len(entries) > max_reps():
            raise over_limit(f"--maps {word}: number of maps", len(entries), max_reps(), "HOMENAV_MAX_REPS")
        for e in entries:
            if e.group == "layouts":
                out.append(layout_id(*parse_layout_spec(e.spec)))
            elif e.spec == "home":
                continue
            elif e.group in ("paper",) or not Path(e.spec).is_file():
                raise InvalidParameterError(f"--maps {word}: the reproduction runs on home, generated "
                                            "layouts and map files")
            else:
                out.append(f"file:{Path(e.spec).resolve()}")
    seen: dict[str, None] = {}
    for m in out:
        seen.setdefault(m, None)
    return tuple(seen)


def layout_id(seed: int, rows: int = 40, cols: int = 40, clutter: float | None = None) -> str:
    """The reproduction's map id of a generated layout: ``layout:SEED:RxC`` or, with a clutter level,
    ``layout:SEED:RxC:cLEVEL`` (its size always written: it is part of the results' keys)."""
    base = f"layout:{int(seed)}:{int(rows)}x{int(cols)}"
    return base if clutter is None else f"{base}:c{float(clutter):g}"


def map_label(map_id: str) -> str:
    """A short name for reports: ``home``, ``layout-3``, ``turtlebot3_world``, a HouseExpo id prefix."""
    from pathlib import Path

    if map_id.startswith("layout:"):
        parts = map_id.split(":")
        label = "layout-" + parts[1]
        if len(parts) > 2 and parts[2] != "40x40":
            label += "-" + parts[2]
        if len(parts) > 3:
            label += "-" + parts[3]
        return label
    if map_id.startswith("file:"):
        p = Path(map_id[5:])
        name = p.parent.name if p.name == "map.yaml" else p.stem
        return name[:12] if p.suffix == ".png" else name
    return map_id


# ---------------------------------------------------------------- sweeps
class SweepDefaults(TypedDict):
    """Each sweep axis's default: clutter and size ``(lo, hi, n levels)``, real maps a count."""

    clutter: tuple[float, float, int]
    size: tuple[int, int, int]
    real: int


SWEEP_AXES = ("clutter", "size", "real")
#: defaults of each axis: clutter LO:HI:N (fractions of the map's cells), size LO:HI:N (cells a
#: side), real N (HouseExpo renders beside every ROS map)
SWEEP_DEFAULTS: SweepDefaults = {"clutter": (0.0, 0.10, 5), "size": (20, 80, 4), "real": 10}
#: generated layouts of a sweep level use seeds SWEEP_LAYOUT_SEED0 + 0 .. K - 1 (disjoint from the
#: evaluation layouts 0 .. N-1 of --maps and from the tuning layouts)
SWEEP_LAYOUT_SEED0 = 500
#: the claims a sweep measures (their rows: SWEEP_ROWS)
SWEEP_CLAIMS = ("C1", "C2", "C5", "C6", "C7", "C10", "C12", "C12s", "C14", "C19", "C20")
SWEEP_PREFIX = "sweep:"


@dataclass(frozen=True)
class SweepLevel:
    """One condition of a sweep: its scope name, axis, level (clutter fraction, side in cells, or a
    real map's label) and its maps."""

    scope: str
    axis: str
    level: float | int | str
    maps: tuple[str, ...]


@dataclass(frozen=True)
class Sweep:
    """The conditions of ``--sweep`` and the work per condition (``layouts`` generated maps per
    level, ``reps`` episodes and search pairs per map)."""

    levels: tuple[SweepLevel, ...]
    layouts: int
    reps: int

    @property
    def axes(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(lv.axis for lv in self.levels))


def _sweep_range(axis: str, spec: str, integer: bool) -> list:
    parts = spec.split(":")
    try:
        if len(parts) == 1:
            lo = hi = float(parts[0])
            n = 1
        elif len(parts) == 3:
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        else:
            raise ValueError
    except ValueError:
        raise InvalidParameterError(
            f"bad --sweep {axis} range '{spec}'; use {axis}=LO:HI:N (N levels from LO to HI) or {axis}=LEVEL"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise InvalidParameterError(f"bad --sweep {axis} range '{spec}': LO and HI must be finite numbers")
    if n < 1 or hi < lo or (n > 1 and hi == lo):
        raise InvalidParameterError(
            f"empty --sweep {axis} range '{spec}': need LO < HI and N >= 1 levels (or one LEVEL)")
    from homenav.limits import max_reps, over_limit

    if n > max_reps():  # every level is a scope of jobs: bound the count before the jobs are built
        raise over_limit(f"--sweep {axis}: number of levels", n, max_reps(), "HOMENAV_MAX_REPS")
    vals = [lo] if n == 1 else [lo + (hi - lo) * k / (n - 1) for k in range(n)]
    if integer:
        vals = list(dict.fromkeys(int(round(v)) for v in vals))
    return vals


def parse_sweep(text: str | None, layouts: int = 4, reps: int = 10, data_dir=None) -> Sweep | None:
    """``--sweep`` text -> the sweep's conditions (None: no sweep).

    Items, comma-separated: ``clutter[=LO:HI:N]`` (generated 40 x 40 layouts whose furniture covers
    each clutter level, a fraction of the cells in [0, 1); default 0:0.1:5), ``size[=LO:HI:N]``
    (generated square layouts of each side, at least the generator's minimum; default 20:80:4),
    ``real[=N]`` (every ROS map of the shared data and the first N HouseExpo renders, sorted by id;
    default 10). ``layouts`` generated maps per level, ``reps`` episodes / search pairs per map.

    Raises
    ------
    InvalidParameterError
        An unknown axis (the valid ones are listed), an empty range, a clutter level outside [0, 1),
        a side below :data:`homenav.tasks.layouts.MIN_LAYOUT_CELLS`, a count below 1, or no
        real maps found.
    """
    from pathlib import Path

    from homenav.maps.shared_data import shared_data_dir
    from homenav.tasks.layouts import MIN_LAYOUT_CELLS, check_clutter

    if text is None or not text.strip():
        return None
    from homenav.limits import max_cells, max_reps, over_limit

    for name, v in (("--sweep-layouts", layouts), ("--sweep-reps", reps)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InvalidParameterError(f"{name} must be a positive integer, got {v!r}")
        if v > max_reps():
            raise over_limit(name, v, max_reps(), "HOMENAV_MAX_REPS")
    levels: list[SweepLevel] = []
    seeds = [SWEEP_LAYOUT_SEED0 + k for k in range(layouts)]
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        axis, _, arg = item.partition("=")
        axis = axis.strip().lower()
        if axis not in SWEEP_AXES:
            raise InvalidParameterError(
                f"unknown --sweep axis '{axis}'; valid sweep axes: {', '.join(SWEEP_AXES)} "
                "(e.g. clutter=0:0.1:5,size=20:80:4,real=10)")
        if axis == "clutter":
            lo, hi, n = SWEEP_DEFAULTS["clutter"]
            for c in _sweep_range(axis, arg or f"{lo}:{hi}:{n}", integer=False):
                check_clutter(c)
                levels.append(SweepLevel(f"{SWEEP_PREFIX}clutter={c:g}", axis, float(c),
                                         tuple(layout_id(s, 40, 40, clutter=c) for s in seeds)))
        elif axis == "size":
            lo, hi, n = SWEEP_DEFAULTS["size"]
            for side in _sweep_range(axis, arg or f"{lo}:{hi}:{n}", integer=True):
                if side < MIN_LAYOUT_CELLS:
                    raise InvalidParameterError(
                        f"--sweep size {side} is below the layout generator's minimum of {MIN_LAYOUT_CELLS} "
                        "cells a side")
                if side * side > max_cells():
                    raise over_limit(f"--sweep size {side}: layout size",
                                     f"{side} x {side} = {side * side} cells", f"{max_cells()} cells",
                                     "HOMENAV_MAX_CELLS")
                levels.append(SweepLevel(f"{SWEEP_PREFIX}size={side}", axis, int(side),
                                         tuple(layout_id(s, side, side) for s in seeds)))
        else:
            try:
                n = int(arg) if arg else SWEEP_DEFAULTS["real"]
            except ValueError:
                raise InvalidParameterError(f"bad --sweep real count '{arg}'; use real or real=N") from None
            if n < 0:
                raise InvalidParameterError(f"--sweep real count must be >= 0, got {n}")
            if n > max_reps():
                raise over_limit("--sweep real count", n, max_reps(), "HOMENAV_MAX_REPS")
            data = Path(data_dir) if data_dir is not None else shared_data_dir()
            ros = sorted((data / "ros").glob("*/map.yaml"))
            pngs = sorted((data / "houseexpo" / "png").glob("*.png"))[:n]
            if not ros and not pngs:
                raise InvalidParameterError(
                    f"--sweep real: no ROS maps or HouseExpo renders under {data} (set HOMENAV_DATA)")
            for p in [*ros, *pngs]:
                mid = f"file:{p.resolve()}"
                lab = map_label(mid)
                levels.append(SweepLevel(f"{SWEEP_PREFIX}real={lab}", axis, lab, (mid,)))
    if not levels:
        raise InvalidParameterError("--sweep names no condition")
    seen: dict[str, SweepLevel] = {}
    for lv in levels:
        seen.setdefault(lv.scope, lv)
    return Sweep(tuple(seen.values()), layouts, reps)


def sweep_rows(sweep: Sweep, baselines=None) -> list[Row]:
    """The rows of every sweep condition: Table 9's JPS and adaptive JPS on ``reps`` random pairs
    per map; Table 10's two strategies and Table 11's classic-fixed and fuzzy policies (plus the
    tuned baseline when given) on ``reps`` episodes per map; configuration ``paper``, SPEC's readings."""
    seeds = tuple(range(sweep.reps))
    rows: list[Row] = []
    planners = [(lab, name, params) for lab, name, params in PLANNERS_T9 if lab in ("jps", "adaptive-jps")]
    sc = EpisodeScope(PRIMARY_CONFIG, PRIMARY_CONFIG, None, SIM_TABLES)
    for lv in sweep.levels:
        for m in lv.maps:
            for lab, name, params in planners:
                cfg = plan_config(m, "pairs", sweep.reps, name, params)
                rows.append(Row("T9", lv.scope, m, lab, "plan", cfg, seeds))
            for table in ("T10", "T11"):
                for lab, cfg in _sim_rows(table, m, sc, baselines):
                    if table == "T11" and lab not in ("fixed", "fuzzy", BASELINE_LABELS["tuned"]):
                        continue
                    if table == "T10" and lab not in ("all-jump-points", "look-ahead"):
                        continue
                    rows.append(Row(table, lv.scope, m, lab, "episode", cfg, seeds))
    return rows


def is_sweep_scope(scope: str) -> bool:
    return scope.startswith(SWEEP_PREFIX)
