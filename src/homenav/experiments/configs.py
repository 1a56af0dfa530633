"""What the reproduction runs: every table's configurations, as rows of jobs.

A :class:`Row` is one line of one table in one scope: its label (``alpha=0.25``, ``jps``,
``look-ahead``), the job kind (``plan`` or ``episode``), the job configuration, and the seeds.
Rows compared with each other share their seeds, so every comparison is paired by seed (planner
queries: by query index or timing repeat; episodes: by the episode seed, which fixes the moving
obstacles' speeds).

Scopes of the global tables (T4, T5, T9): ``fixed`` (the map's fixed start/goal; seeds are timing
repeats of one query) and ``pairs`` (``reps`` seeded random start/goal pairs; seed = pair index).
With several maps (``--maps``), T9-T11 run on each map; the report adds a pooled scope.

Table 11 has an extra scope ``spec-dwa`` on the main map: the same three policies with
``DWAConfig.spec()`` (SPEC section 4 read literally) instead of the study's defaults, so readers see
what the literal reading gives. Every other episode uses the Scenario defaults (global path planned
on the map inflated by the robot radius; ``DWAConfig()``), so a change of those defaults is picked up
by the next run.

Settings the paper fixes (SPEC §8, Table 8): alpha 0.25, window 5, D_b 1.2 m. Table 6 sweeps D_b
with the fixed-weight DWA, since its D_b = 1.2 m row (7 switches, 16.74 s) is the paper's Table 10
look-ahead / Table 11 fixed-weight row; Table 7's nominal row (15.24 s, 0.92) is the Table 11 fuzzy
row. Identical configurations in several tables are one job each (the runner keys jobs by content).
"""

from __future__ import annotations

from dataclasses import dataclass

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
PLANNERS_T9 = (
    ("dijkstra", "dijkstra", {}),
    ("astar-euclidean", "astar-euclidean", {}),
    ("astar (octile)", "astar", {}),
    ("jps", "jps", {}),
    ("adaptive-jps", "adaptive-jps", {"alpha": ALPHA, "window": WINDOW}),
    ("weighted-astar (adaptive, w=1.5)", "weighted-astar", {"weight": 1.5, "heuristic": "adaptive"}),
)


#: DWA presets an episode job can name instead of the defaults: "spec" = ``DWAConfig.spec()``
DWA_PRESETS = ("spec",)
#: Table 11's extra scope: the three policies with SPEC section 4's literal DWA, on the main map only
SPEC_DWA_SCOPE = "spec-dwa"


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
) -> dict:
    """An episode job: map, waypoint strategy, weight policy; everything else is the Scenario default
    (planning inflation = robot radius, ``DWAConfig()``). ``dwa="spec"``: ``DWAConfig.spec()`` instead."""
    sp = {"base_distance_m": base_distance_m} if strategy == "look-ahead" else {}
    cfg = {"map": map_id, "strategy": strategy, "strategy_params": sp, "policy": policy}
    if perturb_seed is not None:
        cfg["perturb"] = {"seed": perturb_seed, "fraction": PERTURB_FRACTION}
    if dwa is not None:
        if dwa not in DWA_PRESETS:
            raise InvalidParameterError(f"unknown DWA preset '{dwa}'; valid: {', '.join(DWA_PRESETS)}")
        cfg["dwa"] = dwa
    return cfg


def build_rows(only: tuple[str, ...], reps: int, maps: tuple[str, ...] = ("home",)) -> list[Row]:
    """Every row of every selected table. ``maps[0]`` is the paper's map for T4-T7."""
    reps = check_reps(reps)
    seeds = tuple(range(reps))
    rows: list[Row] = []
    main = maps[0]
    for table in only:
        if table not in TABLE_NAMES:
            continue
        table_maps = maps if table in MULTIMAP_TABLES else (main,)
        for m in table_maps:
            if table in GLOBAL_TABLES:
                for scope in ("fixed", "pairs"):
                    for label, planner, params in _global_rows(table):
                        cfg = plan_config(m, scope, reps, planner, params)
                        rows.append(Row(table, scope, m, label, "plan", cfg, seeds))
            else:
                for label, cfg in _sim_rows(table, m):
                    rows.append(Row(table, "episodes", m, label, "episode", cfg, seeds))
        if table == "T11":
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


def _sim_rows(table: str, m: str):
    if table == "T6":
        return [(f"D_b={d:.1f}", episode_config(m, "look-ahead", d, "fixed")) for d in BASE_DISTANCES]
    if table == "T7":
        out = [("nominal", episode_config(m, "look-ahead", BASE_DISTANCE, "fuzzy"))]
        out += [
            (f"perturbed set {k}", episode_config(m, "look-ahead", BASE_DISTANCE, "fuzzy", perturb_seed=k))
            for k in PERTURB_SEEDS
        ]
        return out
    if table == "T10":
        return [
            ("all-jump-points", episode_config(m, "all-jump-points", None, "fixed")),
            ("look-ahead", episode_config(m, "look-ahead", BASE_DISTANCE, "fixed")),
        ]
    return [(p, episode_config(m, "look-ahead", BASE_DISTANCE, p)) for p in ("fixed", "fuzzy", "pso")]


def parse_maps(spec: str | None, data_dir=None) -> tuple[str, ...]:
    """``--maps`` text -> map ids (the first is the main map).

    Items, comma-separated: ``home``; ``layouts:N`` or ``layouts:N:RxC`` (N seeded generated homes,
    seeds 0..N-1, default 40x40); ``ros`` (the ROS home maps in the shared data: turtlebot3_world,
    aws_small_house); ``houseexpo:N`` (the first N HouseExpo renders, sorted by id); ``shared``
    (= ``ros,houseexpo:5``); ``all`` (= ``home,layouts:10,ros,houseexpo:5``); or a map file path.
    ``home`` is always included first (the paper's map).
    """
    from pathlib import Path

    from homenav.maps.shared_data import shared_data_dir

    if spec is None or not spec.strip():
        return ("home",)
    data = Path(data_dir) if data_dir is not None else shared_data_dir()
    items = [s.strip() for s in spec.split(",") if s.strip()]
    expanded: list[str] = []
    for it in items:
        if it == "all":
            expanded += ["home", "layouts:10", "ros", "houseexpo:5"]
        elif it == "shared":
            expanded += ["ros", "houseexpo:5"]
        else:
            expanded.append(it)
    out: list[str] = ["home"]
    for it in expanded:
        low = it.lower()
        if low == "home":
            continue
        if low.startswith("layouts:"):
            parts = it.split(":")
            try:
                n = int(parts[1])
                size = parts[2] if len(parts) > 2 else "40x40"
                r, c = (int(v) for v in size.lower().split("x"))
            except (ValueError, IndexError):
                raise InvalidParameterError(
                    f"bad --maps item '{it}'; use layouts:N or layouts:N:40x40"
                ) from None
            if n < 1 or r < 12 or c < 12:
                raise InvalidParameterError(f"bad --maps item '{it}': need N >= 1 and at least 12x12 cells")
            out += [f"layout:{k}:{r}x{c}" for k in range(n)]
        elif low == "ros":
            for sub in ("turtlebot3_world/map.yaml", "aws_small_house/map.yaml"):
                p = data / "ros" / sub
                if not p.is_file():
                    raise InvalidParameterError(
                        f"--maps ros: {p} not found (set HOMENAV_DATA to the shared data)"
                    )
                out.append(f"file:{p.resolve()}")
        elif low.startswith("houseexpo:"):
            try:
                n = int(it.split(":", 1)[1])
            except ValueError:
                raise InvalidParameterError(f"bad --maps item '{it}'; use houseexpo:N") from None
            pngs = sorted((data / "houseexpo" / "png").glob("*.png"))
            if not pngs:
                raise InvalidParameterError(
                    f"--maps {it}: no HouseExpo renders under {data / 'houseexpo' / 'png'}"
                )
            out += [f"file:{p.resolve()}" for p in pngs[: max(0, n)]]
        else:
            p = Path(it).expanduser()
            if not p.is_file():
                raise InvalidParameterError(
                    f"unknown --maps item '{it}': not home, layouts:N, ros, houseexpo:N, shared, all "
                    "or a map file"
                )
            out.append(f"file:{p.resolve()}")
    seen: dict[str, None] = {}
    for m in out:
        seen.setdefault(m, None)
    return tuple(seen)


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
