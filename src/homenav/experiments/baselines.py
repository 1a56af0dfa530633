"""Strong fixed-weight baselines for Table 11 and the headline comparisons (issue 9, item 1).

The paper's fixed-weight DWA uses weights it does not give; SPEC takes the classic MATLAB ratio
0.05 : 0.2 : 0.1 (``classic``). A claim "fuzzy weights beat fixed weights" is only a claim about
*adaptation* if the fuzzy controller also beats good constant weights, so two more baselines run:

* ``tuned`` -- the best constant (alpha, beta, gamma) found by a seeded, deterministic search on
  **training** maps and seeds, disjoint from every evaluation map and seed: the simplex grid of
  step ``1 / grid_divisions`` (66 points at 10), screened on ``screen_seeds`` episode seeds per
  training map; the ``keep`` best then run on every training seed of every map, and the best of
  those by the mean training objective wins (ties: the better screening rank, then grid order).
* ``fuzzy-mean`` -- the mean of the weights the fuzzy controller gave over its training episodes
  (every control step the DWA chose, pooled over the episodes), normalised to sum 1: the constant
  that matches the controller's average weight level. One per fuzzy distance-input reading.

The training objective of one episode (higher is better; not the paper's numbers, nothing is
tuned toward them) is ``1 - time_penalty * t / T`` for an arrival after ``t`` seconds (``T`` the
time limit), and ``-time_penalty - progress_penalty * min(1, d / L)`` for a failure, ``d`` the
distance left to the goal when it ended and ``L`` the planned path's length: an extra success
outweighs any time saving, and among failures getting further is better (on the training layouts
the paper configuration rarely arrives, so success alone would leave most grid points tied).
Remaining ties go to the grid point nearest the classic weights (the training data cannot tell
them apart, so the paper's baseline is the neutral choice), then to grid order.
Training maps are generated layouts (:data:`TRAIN_LAYOUT_SEEDS`, 40 x 40) with their own queries
and movers; training episode seeds are :data:`TRAIN_EPISODE_SEEDS`. Episodes run as ordinary
episode jobs through the caller's runner (parallel, resumable, in ``results.jsonl``), with the
look-ahead strategy and the configuration being evaluated. The outcomes are cached on disk
(``HOMENAV_TUNING_DIR``, default ``~/.cache/homenav/tuning``; one entry for the tuned weights, one
per fuzzy reading's mean), keyed by the code digest and every tuning setting, so a later
reproduction with the same code reuses them without running an episode.

Cost: ``G x maps x screen_seeds + keep x maps x (seeds - screen_seeds)`` fixed-weight episodes
plus ``maps x seeds`` episodes per fuzzy reading and for the classic weights (at the defaults
198 + 54 + 12 x 3), once per code version.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from homenav.errors import InvalidParameterError
from homenav.experiments import configs
from homenav.experiments.runner import Job, canonical
from homenav.local.types import Weights

#: generated layouts the tuning trains on (evaluation layouts use seeds 0 .. N-1, sweeps 500 +)
TRAIN_LAYOUT_SEEDS = (9001, 9002, 9003)
#: episode seeds of the training episodes (evaluation seeds are 0 .. reps - 1)
TRAIN_EPISODE_SEEDS = (10_000, 10_001, 10_002, 10_003)


@dataclass(frozen=True)
class TuningSpec:
    """How the strong baselines are found (module docstring). Frozen; part of the cache key."""

    grid_divisions: int = 10
    train_maps: tuple[str, ...] = tuple(f"layout:{s}:40x40" for s in TRAIN_LAYOUT_SEEDS)
    train_seeds: tuple[int, ...] = TRAIN_EPISODE_SEEDS
    screen_seeds: int = 1
    keep: int = 6
    time_penalty: float = 0.25

    def __post_init__(self) -> None:
        for name in ("grid_divisions", "screen_seeds", "keep"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise InvalidParameterError(f"tuning {name} must be an integer >= 1, got {v!r}")
        object.__setattr__(self, "train_maps", tuple(str(m) for m in self.train_maps))
        object.__setattr__(self, "train_seeds", tuple(int(s) for s in self.train_seeds))
        if not self.train_maps:
            raise InvalidParameterError("tuning needs at least one training map")
        if not self.train_seeds or len(set(self.train_seeds)) != len(self.train_seeds):
            raise InvalidParameterError(f"tuning needs distinct training seeds, got {self.train_seeds!r}")
        if self.screen_seeds > len(self.train_seeds):
            raise InvalidParameterError(f"tuning screen_seeds ({self.screen_seeds}) exceeds the training "
                                        f"seeds ({len(self.train_seeds)})")
        if not (math.isfinite(self.time_penalty) and 0 <= self.time_penalty < 1):
            raise InvalidParameterError(f"tuning time_penalty must lie in [0, 1), got {self.time_penalty!r}")

    def as_dict(self) -> dict:
        return {"grid_divisions": self.grid_divisions, "train_maps": list(self.train_maps),
                "train_seeds": list(self.train_seeds), "screen_seeds": self.screen_seeds, "keep": self.keep,
                "time_penalty": self.time_penalty}

    def check_disjoint(self, eval_maps: tuple[str, ...], eval_seeds: tuple[int, ...]) -> None:
        """Refuse training maps or seeds that are also evaluated (tuning on test episodes)."""
        maps = sorted(set(self.train_maps) & set(eval_maps))
        if maps:
            raise InvalidParameterError(f"tuning maps {maps} are also evaluation maps; tuning must use "
                                        "maps disjoint from the evaluation")
        seeds = sorted(set(self.train_seeds) & set(int(s) for s in eval_seeds))
        if seeds:
            raise InvalidParameterError(f"tuning seeds {seeds[:5]} are also evaluation seeds; tuning must "
                                        "use seeds disjoint from them")


def simplex_grid(divisions: int) -> list[tuple[float, float, float]]:
    """Every ``(i, j, k) / divisions`` with ``i + j + k = divisions``, ``i`` then ``j`` ascending.

    Examples
    --------
    >>> simplex_grid(2)
    [(0.0, 0.0, 1.0), (0.0, 0.5, 0.5), (0.0, 1.0, 0.0), (0.5, 0.0, 0.5), (0.5, 0.5, 0.0), (1.0, 0.0, 0.0)]
    """
    n = int(divisions)
    return [(i / n, j / n, (n - i - j) / n) for i in range(n + 1) for j in range(n + 1 - i)]


def episode_objective(result: dict, time_penalty: float, progress_penalty: float = 0.5) -> float:
    """The training objective of one episode record (module docstring).

    Examples
    --------
    >>> episode_objective({"success": True, "navigation_time_s": 30.0}, 0.25)
    0.875
    >>> episode_objective({"success": False, "final_goal_distance_m": 5.0, "plan_length_m": 10.0}, 0.25)
    -0.5
    """
    if result.get("success"):
        from homenav.sim.scenario import Scenario

        limit = Scenario().time_limit_s  # the reproduction's episodes all use the default limit
        return 1.0 - time_penalty * float(result["navigation_time_s"]) / limit
    left, length = result.get("final_goal_distance_m"), result.get("plan_length_m")
    frac = 1.0
    if left is not None and length is not None and float(length) > 0:
        frac = min(1.0, max(0.0, float(left) / float(length)))
    return -time_penalty - progress_penalty * frac


@dataclass
class Baselines:
    """The strong baselines of one configuration: the tuned weights, the fuzzy-mean weights per
    fuzzy distance input, and how they were found (for the report)."""

    config: str
    spec: TuningSpec
    tuned: Weights | None
    fuzzy_mean: dict[str, Weights]
    candidates: list[dict] = field(default_factory=list)
    training: dict[str, dict] = field(default_factory=dict)
    episodes: int = 0
    cached: bool = False

    def as_dict(self) -> dict:
        return {
            "config": self.config, "spec": self.spec.as_dict(),
            "tuned": None if self.tuned is None else list(self.tuned.as_tuple()),
            "fuzzy_mean": {k: list(w.as_tuple()) for k, w in self.fuzzy_mean.items()},
            "candidates": self.candidates, "training": self.training, "episodes": self.episodes,
        }

    @classmethod
    def from_dict(cls, d: dict, cached: bool = True) -> Baselines:
        sp = d["spec"]
        spec = TuningSpec(sp["grid_divisions"], tuple(sp["train_maps"]), tuple(sp["train_seeds"]),
                          sp["screen_seeds"], sp["keep"], sp["time_penalty"])
        tuned = None if d["tuned"] is None else Weights(*d["tuned"])
        return cls(d["config"], spec, tuned, {k: Weights(*v) for k, v in d["fuzzy_mean"].items()},
                   d.get("candidates", []), d.get("training", {}), int(d.get("episodes", 0)), cached)


def tuning_dir() -> Path:
    """Where tuned baselines are cached (``HOMENAV_TUNING_DIR``, default ``~/.cache/homenav/tuning``)."""
    return Path(os.environ.get("HOMENAV_TUNING_DIR") or Path.home() / ".cache" / "homenav" / "tuning")


def _cache_path(kind: str, spec: TuningSpec, config: str, code: str, extra: str = "") -> Path:
    """One cache entry: ``kind`` "tuned" (the tuned weights, the grid's objectives, the classic
    weights' training summary) or "fuzzy" (one distance input's mean weights), keyed by the code
    digest and every setting it depends on."""
    blob = canonical({"code": code, "spec": spec.as_dict(), "config": config, "kind": kind, "extra": extra,
                      "format": 2})
    return tuning_dir() / f"{kind}-{hashlib.sha256(blob.encode()).hexdigest()[:20]}.json"


def _load(path: Path, use_cache: bool) -> dict | None:
    if not use_cache or not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None  # a damaged entry: computed again


def _store(path: Path, data: dict, use_cache: bool) -> None:
    if not use_cache:
        return
    try:
        from homenav.fileio import atomic_write_text

        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps(data, indent=1, sort_keys=True))
    except OSError:
        pass  # an unwritable cache only costs time next run


def _job(map_id: str, seed: int, config: str, policy: str, policy_params: dict | None = None) -> Job:
    cfg = configs.episode_config(map_id, "look-ahead", configs.BASE_DISTANCE, policy, config=config,
                                 policy_params=policy_params)
    return Job.make("episode", cfg, seed)


def tune_baselines(
    run: Callable[[list[Job]], dict[str, dict]],
    config: str = configs.PRIMARY_CONFIG,
    spec: TuningSpec | None = None,
    fuzzy_inputs: tuple[str, ...] = ("any",),
    tuned: bool = True,
    code: str = "",
    use_cache: bool = True,
) -> Baselines:
    """Find the strong baselines of ``config`` (module docstring), or load them from the cache.

    Parameters
    ----------
    run : callable
        ``run(jobs) -> {job key: record}``: runs episode jobs (the reproduction's runner) and
        returns their records (``record["result"]`` the episode's result dict).
    config : str
        The navigation configuration the baselines are for.
    spec : TuningSpec, optional
        The search (default ``TuningSpec()``).
    fuzzy_inputs : tuple of str
        Fuzzy distance-input readings to compute a fuzzy-mean baseline for.
    tuned : bool
        Whether to search the tuned weights (False: only the fuzzy means).
    code : str
        The code digest, part of the cache key.
    use_cache : bool
        Read and write the on-disk cache.

    Returns
    -------
    Baselines
    """
    spec = spec or TuningSpec()
    from homenav.local.policies.fuzzy import DISTANCE_INPUTS

    for fi in fuzzy_inputs:
        if fi not in DISTANCE_INPUTS:
            raise InvalidParameterError(
                f"unknown fuzzy distance input '{fi}'; valid: {', '.join(DISTANCE_INPUTS)}")
    episodes = 0
    screen = spec.train_seeds[: spec.screen_seeds]
    rest = spec.train_seeds[spec.screen_seeds:]
    candidates: list[dict] = []
    training: dict[str, dict] = {}
    best_w = None
    cached = True
    if tuned:
        path = _cache_path("tuned", spec, config, code)
        entry = _load(path, use_cache)
        if entry is None:
            cached = False
            best_w, candidates, training["classic"], n = _tune(run, spec, config, screen, rest)
            episodes += n
            _store(path, {"tuned": None if best_w is None else list(best_w.as_tuple()),
                          "candidates": candidates, "classic": training["classic"], "episodes": n}, use_cache)
        else:
            best_w = None if entry["tuned"] is None else Weights(*entry["tuned"])
            candidates, training["classic"] = entry["candidates"], entry["classic"]
            episodes += int(entry["episodes"])
    fuzzy_mean: dict[str, Weights] = {}
    for fi in fuzzy_inputs:
        path = _cache_path("fuzzy", spec, config, code, fi)
        entry = _load(path, use_cache)
        if entry is None:
            cached = False
            js = [_job(m, s, config, "fuzzy", {} if fi == "any" else {"distance_input": fi})
                  for m in spec.train_maps for s in spec.train_seeds]
            recs = run(js)
            res = [recs[j.key]["result"] for j in js]
            n = np.array([r.get("weight_steps", 0) for r in res], dtype=float)
            w = None
            if n.sum() > 0:
                means = [sum(r[f"{k}_mean"] * c for r, c in zip(res, n, strict=True) if c > 0) / n.sum()
                         for k in ("alpha", "beta", "gamma")]
                w = Weights.normalised(*means)
            entry = {"weights": None if w is None else list(w.as_tuple()),
                     "training": _summary(res, spec.time_penalty), "episodes": len(js)}
            _store(path, entry, use_cache)
        episodes += int(entry["episodes"])
        training[f"fuzzy ({fi})"] = entry["training"]
        if entry["weights"] is not None:
            fuzzy_mean[fi] = Weights(*entry["weights"])
    return Baselines(config, spec, best_w, fuzzy_mean, candidates, training, episodes, cached=cached)


def _tune(run, spec: TuningSpec, config: str, screen, rest):
    """The grid search of the tuned baseline: ``(weights, candidate rows, classic summary, episodes)``."""
    from homenav.local.policies.fixed import default_weights

    episodes = 0
    grid = simplex_grid(spec.grid_divisions)
    jobs = {w: [_job(m, s, config, "fixed", configs.weight_params(w))
                for m in spec.train_maps for s in screen] for w in grid}
    classic_jobs = [_job(m, s, config, "fixed") for m in spec.train_maps for s in spec.train_seeds]
    recs = run([j for js in jobs.values() for j in js] + classic_jobs)
    episodes += sum(len(js) for js in jobs.values()) + len(classic_jobs)
    classic = np.array(default_weights().as_tuple())
    near = {w: float(np.linalg.norm(np.array(w) - classic)) for w in grid}
    scored = []
    for order, w in enumerate(grid):
        vals = [episode_objective(recs[j.key]["result"], spec.time_penalty) for j in jobs[w]]
        scored.append((-round(float(np.mean(vals)), 12), order, w, vals))
    scored.sort(key=lambda t: (t[0], near[t[2]], t[1]))
    finalists = scored[: spec.keep]
    more = {w: [_job(m, s, config, "fixed", configs.weight_params(w))
                for m in spec.train_maps for s in rest] for _, _, w, _ in finalists}
    recs2 = run([j for js in more.values() for j in js]) if rest else {}
    episodes += sum(len(js) for js in more.values())
    final = []
    for rank, (_, order, w, vals) in enumerate(finalists):
        vals_all = vals + [episode_objective(recs2[j.key]["result"], spec.time_penalty) for j in more[w]]
        final.append((-round(float(np.mean(vals_all)), 12), rank, order, w, len(vals_all)))
    final.sort(key=lambda t: (t[0], t[1], t[2]))
    best_w = Weights.normalised(*final[0][3]) if final else None
    by_w = {w: (f, n) for f, _, _, w, n in final}
    candidates = []
    for neg, _, w, vals in scored:
        row = {"weights": list(w), "screen_objective": -neg, "screen_n": len(vals)}
        if w in by_w:
            row["objective"], row["n"] = -by_w[w][0], by_w[w][1]
        candidates.append(row)
    classic_summary = _summary([recs[j.key]["result"] for j in classic_jobs], spec.time_penalty)
    return best_w, candidates, classic_summary, episodes


def _summary(results: list[dict], time_penalty: float) -> dict:
    vals = [episode_objective(r, time_penalty) for r in results]
    succ = [bool(r.get("success")) for r in results]
    return {"n": len(results), "objective": float(np.mean(vals)) if vals else math.nan,
            "success": float(np.mean(succ)) if succ else math.nan}


__all__ = ["TRAIN_EPISODE_SEEDS", "TRAIN_LAYOUT_SEEDS", "Baselines", "TuningSpec", "episode_objective",
           "simplex_grid", "tune_baselines", "tuning_dir"]
