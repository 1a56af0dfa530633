"""The pieces of a navigation stack built from their names and parameters, with errors that name them.

Every piece a scenario names -- planner, waypoint strategy, weight policy, DWA, navigator -- is
built here, from plain names and mappings, so that :meth:`homenav.sim.scenario.Scenario.validate`
(which builds each once to check it) and :func:`homenav.sim.stack.build_stack` (which builds them
for an episode) build them the same way. A scenario's ``dwa`` mapping holds the
:class:`~homenav.local.config.DWAConfig` fields and the pipeline keys ``pipeline`` (a built-in
pipeline's name), ``generator``, ``critics`` and ``selectors``
(:meth:`homenav.local.pipelines.DWAPipeline.overridden`); the keys of the DWA before its pieces
had names are refused with where each went (:data:`MOVED_DWA_KEYS`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from homenav.errors import InvalidParameterError, cut, shorten

#: the pipeline keys of a scenario's ``dwa`` mapping
PIPELINE_KEYS = ("pipeline", "generator", "critics", "selectors")
#: the DWA keys of earlier homenav versions, and where each went
MOVED_DWA_KEYS = {
    "fallback": "the fallbacks are selectors now: selectors: [best, stall-recovery, escape, stop] "
                "(escape, max-clearance or stop)",
    "stall_recovery": "stall recovery is a selector now: selectors: [best, stall-recovery, ...] "
                      "(leave it out for none)",
    "stall_speed_mps": "selectors: [best, {name: stall-recovery, speed_mps: ...}, ...]",
    "stationary_sample": "removed: the study found no gain once stall recovery is on (docs/dwa_study.md)",
    "arrival_radius_m": "a generator option now: generator: {arrival_radius_m: ...}",
    "rollout_model": "the generator now: generator: constant or generator: ramp",
    "goal_stop": "a generator option now: generator: {stop_at_goal: true}",
    "dist_cap_m": "a clearance critic option now: critics: {clearance: {cap_m: ...}}",
    "dist_cap_route": "a clearance critic option now: critics: {clearance: {route_cap: true}}",
    "vel_saturation": "a velocity critic option now: critics: {velocity: {saturation: ...}}",
    "braking": "the braking critic's rule now: critics: {braking: {rule: along-rollout}}",
    "terminal_brake": "a critic now: list terminal-brake among the critics",
    "mover_hold_s": "a mover-lanes critic option now: critics: {mover-lanes: {hold_s: ...}}",
    "mover_commit_s": "a mover-lanes critic option now: critics: {mover-lanes: {commit_s: ...}}",
    "lane_margin_m": "a mover-lanes critic option now: critics: {mover-lanes: {margin_m: ...}}",
    "obstacle_prediction": "the navigator's now: navigator: {prediction: frozen}",
    "dynamic_dist_cap_m": "removed: the moving-obstacle study found no gain (docs/dwa_study.md)",
    "obstacle_horizon_s": "removed: the moving-obstacle study found no gain (docs/dwa_study.md)",
    "dynamic_clearance": "removed: the moving-obstacle study found no gain (docs/dwa_study.md)",
}


def with_params(kind: str, name: str, factory, params: dict):
    """``factory(name, **params)``, a wrong parameter reported as a homenav error naming ``kind``."""
    try:
        return factory(name, **params)
    except TypeError as exc:
        raise InvalidParameterError(
            f"bad parameters for {kind} '{name}' {shorten(params)}: {cut(exc)}") from None


def build_planner(name: str, params: dict):
    """The global planner ``name`` with ``params`` (:func:`homenav.search.make_planner`)."""
    from homenav.search import make_planner

    return with_params("planner", name, make_planner, params)


def build_strategy(name: str, params: dict):
    """The waypoint strategy ``name`` with ``params`` (:func:`homenav.coordination.make_strategy`)."""
    from homenav.coordination import make_strategy

    return with_params("waypoint strategy", name, make_strategy, params)


def build_policy(name: str, params: dict, seed_seq: np.random.SeedSequence | None = None):
    """The weight policy ``name`` with ``params``; a policy that takes a ``seed`` and was given none
    gets one drawn from ``seed_seq`` (so an episode's seed fixes the PSO swarm too)."""
    from homenav.local.policies import POLICIES, POLICY_NAMES, make_policy

    if seed_seq is not None and name in POLICY_NAMES and "seed" not in params:
        if "seed" in (POLICIES.parameters(name) or ()):
            return make_policy(name, **params, seed=int(seed_seq.generate_state(1)[0]))
    return with_params("policy", name, make_policy, params)


def split_dwa_params(params: dict):
    """``(DWAConfig, DWAPipeline)`` of a scenario's ``dwa`` mapping (module docstring)."""
    from homenav.local.config import DWAConfig
    from homenav.local.pipelines import named_pipeline

    fields = {f.name for f in dataclasses.fields(DWAConfig)}
    for key in params:
        if key in MOVED_DWA_KEYS:
            raise InvalidParameterError(f"dwa.{key}: {MOVED_DWA_KEYS[key]}")
        if key not in fields and key not in PIPELINE_KEYS:
            raise InvalidParameterError(
                f"dwa has no parameter {shorten(key)}; valid: {', '.join([*sorted(fields), *PIPELINE_KEYS])}")
    config = DWAConfig(**{k: v for k, v in params.items() if k in fields})
    pipeline = named_pipeline(params.get("pipeline", "paper"))
    changes = {k: params[k] for k in PIPELINE_KEYS[1:] if k in params}
    return config, pipeline.overridden(changes) if changes else pipeline


def build_dwa(params: dict, robot):
    """The DWA of a scenario's ``dwa`` mapping for ``robot`` (module docstring)."""
    from homenav.local.dwa import DWA

    config, pipeline = split_dwa_params(params)
    return DWA(config, robot, pipeline)


def build_navigator_config(params: dict):
    """The :class:`homenav.sim.navigator_config.NavigatorConfig` of a scenario's ``navigator`` mapping."""
    from homenav.sim.navigator_config import NavigatorConfig

    try:
        return NavigatorConfig(**params)
    except TypeError as exc:
        raise InvalidParameterError(f"bad navigator parameters {shorten(params)}: {cut(exc)}") from None


def check_pieces(strategy: tuple[str, dict], planner: tuple[str, dict], policy: tuple[str, dict],
                 dwa_params: dict, navigator_params: dict, robot=None) -> None:
    """Build every piece once (names and parameters need no map), so a bad one fails here; with
    ``robot``, the DWA for it (the work of a control step depends on its control period)."""
    build_strategy(*strategy)
    build_planner(*planner)
    build_policy(*policy)
    if robot is None:
        split_dwa_params(dwa_params)
    else:
        build_dwa(dwa_params, robot)
    build_navigator_config(navigator_params)


__all__ = ["MOVED_DWA_KEYS", "PIPELINE_KEYS", "build_dwa", "build_navigator_config",
           "build_planner", "build_policy", "build_strategy", "check_pieces", "split_dwa_params",
           "with_params"]
