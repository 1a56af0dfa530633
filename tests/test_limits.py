"""Issue 25: every number has a range, every file is read with limits, an episode leaves nothing behind.

The first part checks the table of ranges itself against the code that enforces it: every default
lies inside its range, and every range is exactly what the field's class or reader checks (its
bounds accepted, a hair outside refused with the field named). Then one regression test per
defect of the issue's campaign (TOML scenarios and the pairs file; each failed before the fix:
a traceback, a hang, gigabytes or a multi-line error), the work bounds and the warning line, the
pairs file's errors naming file and line, and the 500 episodes that must leave no garbage.
"""

from __future__ import annotations

import dataclasses
import gc
import inspect
import math
import os
import signal
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from homenav.cli import main
from homenav.errors import HomenavError, InvalidParameterError, MapFormatError, SlowConfigWarning
from homenav.limits import (
    MAX_PSO_EVALUATIONS,
    MAX_ROLLOUT_CHECKS_PER_STEP,
    RANGES,
    Range,
    check_rollout_work,
    check_value,
    ranges_markdown,
)
from homenav.local.critics import CRITICS
from homenav.sim import Scenario
from homenav.sim.scenario_file import scenario_from_dict

REPO = Path(__file__).resolve().parents[1]


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_error_line(code, err, *needles):
    assert code == 2, err
    assert err.startswith("homenav: error: ") and err.count("\n") == 1, err
    for n in needles:
        assert n in err, (n, err)


# =============================================================================== the table
def test_the_docs_print_the_table_as_it_is():
    text = (REPO / "docs" / "limits.md").read_text()
    assert ranges_markdown() in text, "docs/limits.md is stale: run python -m homenav.limits docs/limits.md"
    assert "docs/limits.md" in (REPO / "README.md").read_text()


def test_a_range_reads_as_its_message_says():
    r = Range("x", 0, 10, "s", lo_open=True)
    assert r.text() == "(0, 10] s"
    assert r.check(10) == 10.0 and r.check(1e-300) == 1e-300
    for bad in (0, -0.0, 10.000001, math.nan, math.inf, 2**1100, "3", True, None):
        with pytest.raises(InvalidParameterError, match=r"^x must be (a number )?in \(0, 10\] s, got "):
            r.check(bad)
    n = Range("n", 1, 5, integer=True)
    assert n.check(np.int64(5)) == 5 and isinstance(n.check(np.int64(5)), int)
    for bad in (0, 6, 2.0, True, 2**64 + 1):
        with pytest.raises(InvalidParameterError, match=r"^n must be an integer in \[1, 5\], got "):
            n.check(bad)


def _signature_defaults(cls) -> dict:
    return {k: p.default for k, p in inspect.signature(cls).parameters.items()
            if p.default is not inspect.Parameter.empty and p.default is not None}


def _defaults() -> dict[str, list]:
    """Every default value homenav ships, by the key of its range: the classes' defaults, the
    presets', the pipelines' and the command lines' defaults."""
    from homenav.cli import build_parser
    from homenav.coordination.all_jump_points import AllJumpPoints
    from homenav.coordination.fixed_interval import FixedInterval
    from homenav.coordination.look_ahead import LookAhead
    from homenav.local.config import DWAConfig
    from homenav.local.critics import CRITICS
    from homenav.local.generators import ConstantVelocityGenerator
    from homenav.local.pipelines import PIPELINES
    from homenav.local.policies.fuzzy import FuzzyPolicy
    from homenav.local.policies.pso import PSOPolicy
    from homenav.local.recovery import RecoveryConfig
    from homenav.local.robot import RobotConfig
    from homenav.local.selection import StallRecovery
    from homenav.perception import LIDAR_PRESETS, MOTION_NOISE_PRESETS
    from homenav.perception.lidar import LidarConfig
    from homenav.perception.local_grid import LocalGridConfig
    from homenav.perception.localization import LocalizerConfig
    from homenav.perception.odometry import MotionNoiseConfig
    from homenav.perception.tracking import TrackerConfig
    from homenav.search.adaptive_jps import AdaptiveJPSPlanner
    from homenav.search.weighted_astar import WeightedAStarPlanner
    from homenav.sim.navigator_config import NavigatorConfig
    from homenav.sim.people import PeopleConfig, PersonSpec
    from homenav.sim.presets import PRESETS
    from homenav.sim.scenario import PAPER_OBSTACLES

    out: dict[str, list] = {}

    def add(key, value):
        if value is None or isinstance(value, bool | str):
            return
        if isinstance(value, tuple | list):
            for v in value:
                add(key, v)
            return
        out.setdefault(key, []).append(value)

    def add_fields(prefix, obj, skip=()):
        for f in dataclasses.fields(obj):
            if f.name not in skip and not f.name.startswith("_"):
                add(f"{prefix}{f.name}", getattr(obj, f.name))

    s = Scenario()
    for key, v in (("seed", s.seed), ("start", s.start_xy_m), ("goal", s.goal_xy_m),
                   ("obstacle_redraw_period_s", s.obstacle_redraw_period_s),
                   ("obstacles (count)", len(s.obstacles)), ("limits.time_s", s.time_limit_s),
                   ("limits.goal_tolerance_m", s.goal_tolerance_m),
                   ("limits.sensing_range_m", s.sensing_range_m), ("plan_inflation_m", s.inflation_m)):
        add(key, v)
    for o in PAPER_OBSTACLES:
        add("obstacles[].start", o.start_xy_m)
        add("obstacles[].end", o.end_xy_m)
        add("obstacles[].radius_m", o.radius_m)
        add("obstacles[].speed_mps", (o.speed_min_mps, o.speed_max_mps))
    add_fields("robot.", RobotConfig())
    add_fields("dwa.", DWAConfig())
    add_fields("navigator.", NavigatorConfig(**{k: v for k, v in PRESETS["default"]["navigator"].items()
                                                if k != "recovery"}))
    add_fields("navigator.", NavigatorConfig(), skip=("recovery",))
    add_fields("navigator.recovery.", RecoveryConfig(), skip=("sequence",))
    for cls in (LookAhead, FixedInterval, AllJumpPoints):
        for k, v in _signature_defaults(cls).items():
            add(f"strategy.{k}", v)
    for params in PRESETS["default"]["strategy"].values():
        for k, v in params.items():
            add(f"strategy.{k}", v)
    for cls in (FuzzyPolicy, PSOPolicy):
        for k, v in _signature_defaults(cls).items():
            add(f"policy.{k}", v)
    add("policy.alpha", 0.25)  # the paper's fixed weights are normalised 0.05 : 0.2 : 0.1
    for cls in (AdaptiveJPSPlanner, WeightedAStarPlanner):
        for k, v in _signature_defaults(cls).items():
            if f"planner.{k}" in RANGES:
                add(f"planner.{k}", v)
    add("dwa.generator.arrival_radius_m",
        _signature_defaults(ConstantVelocityGenerator)["arrival_radius_m"])
    add("dwa.selectors.stall-recovery.speed_mps", _signature_defaults(StallRecovery)["speed_mps"])
    for name in CRITICS.names:
        if "example" in name:
            continue
        for k, v in _signature_defaults(CRITICS.factory(name)).items():
            add(f"dwa.critics.{name}.{k}", v)
    for p in PIPELINES.values():
        add("dwa.generator.arrival_radius_m", p.generator.kwargs.get("arrival_radius_m"))
        for c in p.critics:
            if isinstance(c.scale, float | int) and not isinstance(c.scale, bool):
                add("dwa.critics.*.scale", c.scale)
            for k, v in c.params:
                add(f"dwa.critics.{c.name}.{k}", v)
    for cls in (LidarConfig, LocalGridConfig, LocalizerConfig, MotionNoiseConfig, TrackerConfig,
                PeopleConfig):
        add_fields(f"{cls.__name__}.", cls())
    for preset in LIDAR_PRESETS.values():
        add_fields("LidarConfig.", preset)
    for preset in MOTION_NOISE_PRESETS.values():
        add_fields("MotionNoiseConfig.", preset)
    add_fields("PersonSpec.", PersonSpec((0.0, 0.0)), skip=("start_xy_m", "goals_xy_m"))
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for command, p in sub.choices.items():
        for a in p._actions:
            for flag in a.option_strings:
                if f"{command} {flag}" in RANGES and isinstance(a.default, int | float):
                    add(f"{command} {flag}", a.default)
    return out


def test_every_default_lies_inside_its_range():
    defaults = _defaults()
    unknown = sorted(set(defaults) - set(RANGES))
    assert not unknown, f"defaults without a range: {unknown}"
    for key, values in defaults.items():
        for v in values:
            assert RANGES[key].contains(float(v)), f"default {key} = {v!r} outside {RANGES[key].text()}"
    # the ranges without a shipped default are inputs only (coordinates, counts, flags without one)
    without = {k for k in RANGES if k not in defaults}
    assert len(without) < 40, sorted(without)


# Every scenario-file key, as a scenario mapping holding ``v`` there (and what the other fields of a
# joint bound must be for the bound itself to be legal).
CRITICS.names  # noqa: B018 - every critic module imported: the ranges they declare are in the table

SCENARIO_PROBES = {
    "seed": lambda v: {"seed": v},
    "start": lambda v: {"start": [v, 0.5]},
    "goal": lambda v: {"goal": [0.5, v]},
    "start_heading_deg": lambda v: {"start_heading_deg": v},
    "start_heading_rad": lambda v: {"start_heading_rad": v},
    "map_resolution_m": lambda v: {"map_resolution_m": v},
    "plan_inflation_m": lambda v: {"plan_inflation_m": v},
    "obstacle_redraw_period_s": lambda v: {"obstacle_redraw_period_s": v},
    "obstacles[].start": lambda v: {"obstacles": [{"start": [v, 1], "end": [1, 1]}]},
    "obstacles[].end": lambda v: {"obstacles": [{"start": [1, 1], "end": [1, v]}]},
    "obstacles[].radius_m": lambda v: {"obstacles": [{"start": [1, 1], "end": [2, 1], "radius_m": v}]},
    "obstacles[].speed_mps": lambda v: {"obstacles": [{"start": [1, 1], "end": [2, 1],
                                                       "speed_mps": [0, v] if v > 0 else [v, 1]}]},
    "limits.time_s": lambda v: {"limits": {"time_s": v}},
    "limits.goal_tolerance_m": lambda v: {"limits": {"goal_tolerance_m": v}},
    "limits.sensing_range_m": lambda v: {"limits": {"sensing_range_m": v}},
    "robot.v_min_mps": lambda v: {"robot": {"v_min_mps": v, "v_max_mps": 3.0}},
    "dwa.v_samples": lambda v: {"dwa": {"v_samples": v, "omega_samples": 1}},
    "dwa.omega_samples": lambda v: {"dwa": {"omega_samples": v, "v_samples": 1}},
    "dwa.rollout_dt_s": lambda v: {"dwa": {"rollout_dt_s": v, "v_samples": 3, "omega_samples": 3}},
    "dwa.generator.arrival_radius_m": lambda v: {"dwa": {"generator": {"arrival_radius_m": v}}},
    "sensing.pose_margin_sigmas": lambda v: {"sensing": {"mode": "lidar", "pose_margin_sigmas": v}},
    "unmapped[].size_m": lambda v: {"unmapped": [{"centre": [2.5, 2.5], "size_m": [v, 0.3]}]},
    "unmapped[].centre": lambda v: {"unmapped": [{"centre": [v, 2.5]}]},
    "closed_doors[]": lambda v: {"closed_doors": [[v, 2.5, 3.0, 2.5]]},
    "dwa.critics.*.scale": lambda v: {"dwa": {"pipeline": "default", "critics": {"progress": {"scale": v}}}},
    "dwa.selectors.stall-recovery.speed_mps":
        lambda v: {"dwa": {"selectors": ["best", {"name": "stall-recovery", "speed_mps": v}]}},
    "navigator.plan_margins_m": lambda v: {"navigator": {"plan_margins_m": [v]}},
    "planner.alpha": lambda v: {"planner": {"name": "adaptive-jps", "alpha": v}},
    "planner.window": lambda v: {"planner": {"name": "adaptive-jps", "window": v}},
    "planner.weight": lambda v: {"planner": {"name": "weighted-astar", "weight": v}},
    "strategy.interval_m": lambda v: {"strategy": {"name": "fixed-interval", "interval_m": v}},
    "policy.alpha": lambda v: {"policy": {"name": "fixed", "alpha": v, "beta": 1 - v, "gamma": 0.0}},
    "policy.beta": lambda v: {"policy": {"name": "fixed", "alpha": 1 - v, "beta": v, "gamma": 0.0}},
    "policy.gamma": lambda v: {"policy": {"name": "fixed", "alpha": 1 - v, "beta": 0.0, "gamma": v}},
    "policy.swarm_size": lambda v: {"policy": {"name": "pso", "swarm_size": v, "iterations": 1}},
    "policy.iterations": lambda v: {"policy": {"name": "pso", "iterations": v, "swarm_size": 1}},
}
for _k in RANGES:
    group, _, field = _k.partition(".")
    if _k in SCENARIO_PROBES or not field or " " in _k or group[:1].isupper():
        continue
    if group in ("robot", "dwa", "navigator") and "." not in field:
        SCENARIO_PROBES[_k] = (lambda g, f: lambda v: {g: {f: v}})(group, field)
    elif _k.startswith("navigator.recovery."):
        SCENARIO_PROBES[_k] = (lambda f: lambda v: {"navigator": {"recovery": {f: v}}})(field.split(".")[1])
    elif _k.startswith("dwa.critics.keep-right."):  # not in a built-in pipeline: a list adds it
        SCENARIO_PROBES[_k] = (lambda n: lambda v: {"dwa": {"pipeline": "default", "critics": [
            "collision", {"name": "keep-right", "scale": 1.0, n: v}]}})(field.split(".")[2])
    elif _k.startswith("dwa.critics."):
        critic, name = field.split(".")[1:]
        SCENARIO_PROBES[_k] = (lambda c, n: lambda v: {"dwa": {"pipeline": "default",
                                                                "critics": {c: {n: v}}}})(critic, name)
    elif group == "strategy":
        SCENARIO_PROBES[_k] = (lambda f: lambda v: {"strategy": {"name": "look-ahead", f: v}})(field)
    elif group == "policy" and field in ("perturb_seed", "perturb_fraction", "ahead_half_angle_deg",
                                         "cap_m"):
        SCENARIO_PROBES[_k] = (lambda f: lambda v: {"policy": {"name": "fuzzy", f: v}})(field)
    elif group == "policy":
        SCENARIO_PROBES[_k] = (lambda f: lambda v: {"policy": {"name": "pso", f: v}})(field)


def _edges(r: Range) -> tuple[list, list]:
    """Values a range must accept (its bounds, or just inside an open one) and refuse (just outside)."""
    lo, hi = r.lo, r.upper
    if r.integer:
        return [int(lo), int(hi)], [int(lo) - 1, int(hi) + 1]
    def step(x):
        return max(abs(x) * 1e-9, 1e-12)
    inside = [lo + step(lo) if r.lo_open else lo, hi - step(hi) if r.hi_open else hi]
    outside = [lo if r.lo_open else lo - step(lo), hi if r.hi_open else hi + step(hi)]
    return inside, outside


def test_every_scenario_key_has_a_probe():
    scenario_keys = {k for k in RANGES if " " not in k and not k[:1].isupper()} - {"obstacles (count)"}
    assert scenario_keys <= set(SCENARIO_PROBES), sorted(scenario_keys - set(SCENARIO_PROBES))


@pytest.mark.parametrize("key", sorted(SCENARIO_PROBES))
def test_each_scenario_range_is_what_the_file_reader_checks(key):
    r = RANGES[key]
    inside, outside = _edges(r)
    for v in inside:
        scenario_from_dict(SCENARIO_PROBES[key](v), "p.yaml")
    for v in outside:
        with pytest.raises(MapFormatError, match=r"must be ") as e:
            scenario_from_dict(SCENARIO_PROBES[key](v), "p.yaml")
        assert "p.yaml" in str(e.value) and "\n" not in str(e.value)


def test_the_obstacle_count_is_bounded():
    ob = {"start": [1, 1], "end": [2, 1]}
    assert len(scenario_from_dict({"obstacles": [ob] * 100}).obstacles) == 100
    with pytest.raises(MapFormatError, match=r"obstacles.: must be an integer in \[0, 100\], got 101"):
        scenario_from_dict({"obstacles": [ob] * 101})


def _class_of(owner: str):
    from homenav.perception.lidar import LidarConfig
    from homenav.perception.local_grid import LocalGridConfig
    from homenav.perception.localization import LocalizerConfig
    from homenav.perception.odometry import MotionNoiseConfig
    from homenav.perception.tracking import TrackerConfig
    from homenav.sim.people import PeopleConfig, PersonSpec

    classes = {c.__name__: c for c in (LidarConfig, LocalGridConfig, LocalizerConfig, MotionNoiseConfig,
                                       TrackerConfig, PeopleConfig, PersonSpec)}
    return classes[owner]


#: fields whose bounds are also tied to another field's value (each checked beside it there)
CROSS = {"LidarConfig.range_min_m", "LidarConfig.range_max_m", "LidarConfig.dropout_prob",
         "LidarConfig.spurious_prob", "LocalGridConfig.occupied_above", "LocalGridConfig.min_log_odds",
         "LocalGridConfig.max_log_odds", "TrackerConfig.min_radius_m", "TrackerConfig.max_radius_m",
         "TrackerConfig.default_radius_m", "TrackerConfig.maneuver_psd_m2ps3",
         "TrackerConfig.accel_psd_m2ps3",
         "TrackerConfig.confirm_hits", "TrackerConfig.confirm_window", "TrackerConfig.angular_resolution_rad",
         "TrackerConfig.breakpoint_incidence_rad", "LocalizerConfig.min_points"}


@pytest.mark.parametrize("key", sorted(k for k in RANGES if k[:1].isupper()))
def test_each_class_range_is_what_the_class_checks(key):
    owner, field = key.split(".")
    cls = _class_of(owner)
    base = {"start_xy_m": (0.0, 0.0)} if owner == "PersonSpec" else {}
    pair = field.endswith("_range_mps") or field.endswith("_range_s")
    tuple_field = field == "place_weights"

    def value(v):
        if pair:
            return (v, v)
        if tuple_field:
            return (v, 0.35, 0.15)
        return v

    inside, outside = _edges(RANGES[key])
    if key not in CROSS:
        for v in inside:
            cls(**base, **{field: value(v)})
    for v in outside:
        with pytest.raises(InvalidParameterError) as e:
            cls(**base, **{field: value(v)})
        assert field in str(e.value)


FLAG_PROBES = {  # a command line holding the flag at v, refused before any work
    "navigate": lambda flag, v: ["navigate", flag, str(v), "--json"],
    "evaluate": lambda flag, v: ["evaluate", "--map", "home", flag, str(v), "--out", "{tmp}/o"],
    "plan": lambda flag, v: ["plan", flag, str(v), "--json"] if flag not in ("--sample", "--seed")
    else ["plan", "--scen", str(REPO / "tests/fixtures/tiny.map.scen"), flag, str(v), "--json"],
    "fuzzy": lambda flag, v: ["fuzzy", flag, str(v), "--json"] if flag in ("--surface",)
    else ["fuzzy", "--heading", "0.1", "--distance", "1", flag, str(v), "--json"],
    "reproduce": lambda flag, v: ["reproduce", "--only", "F3", flag, str(v), "--out", "{tmp}/o",
                                  "--no-progress"]
    + (["--scheduler", "tcp://127.0.0.1:8786"] if flag == "--connect-timeout" else []),
}


class _TookTooLong(BaseException):
    """A refusal that did not come at once (a BaseException: no except clause of homenav's takes it)."""


def _took_too_long(signum, frame):
    raise _TookTooLong()


@pytest.mark.parametrize("key", sorted(k for k in RANGES if " --" in k))
def test_each_flag_range_is_what_the_command_checks(key, tmp_path, capsys):
    command, flags = key.split(" ", 1)
    for flag in flags.split(", "):
        _, outside = _edges(RANGES[key])
        for v in outside:
            if math.isinf(v):
                continue
            argv = [a.replace("{tmp}", str(tmp_path)) for a in FLAG_PROBES[command](flag, v)]
            if flag in ("--start", "--goal"):
                argv[argv.index(flag) + 1] = f"{v},0.5"
            old = signal.signal(signal.SIGALRM, _took_too_long)
            signal.setitimer(signal.ITIMER_REAL, 20)
            try:
                code, _, err = cli(capsys, *argv)
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, old)
            assert_one_error_line(code, err)
            assert flag.lstrip("-").split("-")[0] in err.replace("_", "-") or "time_limit" in err, err


# ============================================================== the ten defects
def _toml(tmp_path, text: str) -> Path:
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


DEFECTS = [
    ("[dwa]\nhorizon_s = 1e18\n", "dwa.horizon_s must be in (0, 10] s, got 1e+18"),
    ("[dwa]\nrollout_dt_s = 1e-18\n", "dwa.rollout_dt_s must be in [0.005, 1] s, got 1e-18"),
    ("[robot]\ndt_s = 1e-300\n", "key 'robot.dt_s': must be in [0.01, 1] s, got 1e-300"),
    ("[dwa]\nv_samples = 18446744073709551617\n", "dwa.v_samples must be an integer in [1, 5000]"),
    ("[dwa]\nomega_samples = 9223372036854775808\n", "dwa.omega_samples must be an integer in [1, 5000]"),
    ("[navigator]\ncarrot_m = 1e300\n", "navigator.carrot_m must be in (0, 5] m, got 1e+300"),
    ("[navigator]\ncarrot_m = 1e6\n", "navigator.carrot_m must be in (0, 5] m, got 1000000.0"),
    ('strategy = {name = "fixed-interval", interval_m = 5e-324}\n',
     "strategy.interval_m must be in [0.05, 50] m, got 5e-324"),
    ('policy = {name = "pso", iterations = 1e20}\n', "PSO iterations must be an integer in [1, 1000]"),
    ('policy = {name = "pso", swarm_size = 100000000000}\n',
     "PSO swarm_size must be an integer in [1, 1000]"),
    ('policy = {name = "pso", swarm_size = 1000, iterations = 1000}\n',
     f"more than the limit of {MAX_PSO_EVALUATIONS}"),
    ("obstacle_redraw_period_s = 5e-324\n", "must be in [0.01, 3600] s, got 5e-324"),
    ("obstacle_redraw_period_s = 1e-9\n", "must be in [0.01, 3600] s, got 1e-09"),
    ("plan_inflation_m = 1e300\n", "key 'plan_inflation_m': must be in [0, 1] m, got 1e+300"),
    ("plan_inflation_m = 1e6\n", "key 'plan_inflation_m': must be in [0, 1] m, got 1000000.0"),
    ("[[obstacles]]\nstart = [0.6, 2.1]\nend = [4.0, 2.1]\nspeed_mps = [0.5, 1e18]\n",
     "key 'obstacles[0].speed_mps': must be in [0, 5] m/s, got 1e+18"),
    ("[[obstacles]]\nstart = [0.6, 2.1]\nend = [4.0, 2.1]\nspeed_mps = [0.5, 1.7976931348623157e308]\n",
     "key 'obstacles[0].speed_mps': must be in [0, 5] m/s, got 1.7976931348623157e+308"),
]


@pytest.mark.parametrize("text, needle", DEFECTS)
def test_the_campaigns_toml_defects_are_one_error_line(tmp_path, capfd, text, needle):
    t0 = time.monotonic()
    code = main(["navigate", "--scenario", str(_toml(tmp_path, text)), "--json", "--time-limit", "1"])
    out, err = capfd.readouterr()
    assert_one_error_line(code, err, "s.toml", needle)
    assert out == "" and time.monotonic() - t0 < 10


def test_many_samples_run_with_one_warning_line_and_a_result(tmp_path, capfd):
    # v_samples = 3601 is legal but heavy (5.6 s of CPU per simulated second): it runs, and says so
    import json

    p = _toml(tmp_path, "[dwa]\nv_samples = 3601\n")
    assert main(["navigate", "--scenario", str(p), "--json", "--time-limit", "0.3"]) == 0
    out, err = capfd.readouterr()
    assert json.loads(out)["steps"] == 3
    assert err.startswith("homenav: warning: this configuration runs slower than real time: ")
    assert err.count("\n") == 1 and "1512420 rollout checks per 0.1 s control step" in err


def test_the_work_of_a_step_is_bounded_per_step_and_per_simulated_second():
    assert check_rollout_work(11, 21, 20, 0.1) == 4620
    with pytest.raises(MapFormatError, match=f"per control step, more than the limit of "
                                             f"{MAX_ROLLOUT_CHECKS_PER_STEP}"):
        scenario_from_dict({"dwa": {"v_samples": 5000, "omega_samples": 5000}})
    with pytest.raises(MapFormatError, match="per simulated second, more than the limit of 20000000"):
        scenario_from_dict({"robot": {"dt_s": 0.01}, "dwa": {"v_samples": 200, "omega_samples": 21}})
    # the preset's pipeline is checked when the scenario is validated against its robot
    s = dataclasses.replace(Scenario(), robot=dataclasses.replace(Scenario().robot, dt_s=0.01),
                            dwa_params={"v_samples": 200})
    with pytest.raises(InvalidParameterError, match="per simulated second"):
        s.validate()


def test_the_slow_warning_comes_from_building_an_episode_not_from_validating():
    from homenav.sim.episode import Episode
    from homenav.sim.work import step_work

    s = dataclasses.replace(Scenario(), dwa_params={"v_samples": 1001}, time_limit_s=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s.validate()  # no warning here: the fuzz campaign validates heavy files without a word
    ep = Episode(s)
    with pytest.warns(SlowConfigWarning, match="slower than real time"):
        ep.reset()
    w = step_work(ep.stack.dwa, ep.stack.policy)
    assert w.rollout_checks == 1001 * 21 * 20 and w.pose_scorers == 3 and w.slower_than_real_time
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Episode(dataclasses.replace(Scenario(), time_limit_s=0.1)).reset()  # the defaults: no warning


# ===================================================================== the pairs file
def _alarm(seconds: float):
    def hang(signum, frame):
        raise TimeoutError("no answer")
    old = signal.signal(signal.SIGALRM, hang)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    return old


@pytest.mark.parametrize("special", ["/dev/zero", "fifo", "link", "folder"])
def test_a_pairs_file_that_is_not_a_regular_file_is_refused_at_once(tmp_path, capfd, special):
    import tracemalloc

    path = {"/dev/zero": Path("/dev/zero"), "fifo": tmp_path / "p.csv", "link": tmp_path / "l.csv",
            "folder": tmp_path / "d.csv"}[special]
    if special == "fifo":
        os.mkfifo(path)  # nobody writes: an open for reading would block for ever
    elif special == "link":
        path.symlink_to("/dev/zero")
    elif special == "folder":
        path.mkdir()
    old = _alarm(10)
    tracemalloc.start()
    try:
        code = main(["evaluate", "--pairs-file", str(path), "--out", str(tmp_path / "o")])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    _, err = capfd.readouterr()
    assert_one_error_line(code, err, str(path))
    assert "not a regular file" in err or "is a folder" in err
    assert peak < 50_000_000  # was an unbounded read to 10.8 GB


def test_a_pairs_file_past_the_size_limit_is_refused_before_it_is_read(tmp_path, monkeypatch):
    from homenav.tasks.pairs import read_pairs

    monkeypatch.setenv("HOMENAV_MAX_TEXT_BYTES", "1000")
    p = tmp_path / "p.csv"
    p.write_text("map,start_x_m,start_y_m,goal_x_m,goal_y_m\n" + "home,0.5,0.5,7.5,7.1\n" * 100)
    with pytest.raises(MapFormatError, match="HOMENAV_MAX_TEXT_BYTES"):
        read_pairs(p)


def test_a_pairs_file_has_at_most_100000_rows(tmp_path, monkeypatch):
    import homenav.limits
    from homenav.tasks.pairs import read_pairs

    monkeypatch.setattr(homenav.limits, "MAX_PAIRS_ROWS", 3)
    p = tmp_path / "p.csv"
    p.write_text("map,start_x_m,start_y_m,goal_x_m,goal_y_m\n" + "home,0.5,0.5,7.5,7.1\n" * 4)
    with pytest.raises(MapFormatError, match="line 5: more than 3 pairs"):
        read_pairs(p)


def test_a_huge_pairs_coordinate_is_one_line_and_no_warning(tmp_path, capfd):
    p = tmp_path / "p.csv"
    p.write_text("map,start_x_m,start_y_m,goal_x_m,goal_y_m\nhome,1e308,1.5,3.3,2.9\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's overflow warning was printed before the error
        code = main(["evaluate", "--pairs-file", str(p), "--out", str(tmp_path / "o")])
    _, err = capfd.readouterr()
    assert_one_error_line(code, err, f"{p}, line 2: start_x_m must be in [-1e+08, 1e+08] m, got 1e+308")


def test_a_map_error_of_a_pairs_row_names_the_pairs_file_and_line(tmp_path, capsys):
    bad = tmp_path / "m.yaml"
    bad.write_text("image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n")
    (tmp_path / "m.pgm").write_bytes(b"P5\n2 2\n255\n" + bytes(4))
    p = tmp_path / "p.csv"
    p.write_text(f"map,start_x_m,start_y_m,goal_x_m,goal_y_m\n# c\nhome,0.5,0.5,7.5,7.1\n{bad},1,1,2,2\n")
    code, _, err = cli(capsys, "evaluate", "--pairs-file", str(p), "--out", str(tmp_path / "o"))
    assert_one_error_line(code, err, f"{p}, line 4: {bad}, key 'resolution'")
    p.write_text("map,start_x_m,start_y_m,goal_x_m,goal_y_m\nlayouts:3,1,1,2,2\n")
    code, _, err = cli(capsys, "evaluate", "--pairs-file", str(p), "--out", str(tmp_path / "o"))
    assert_one_error_line(code, err, f"{p}, line 2: map 'layouts:3' names 3 maps; one is needed here")


def test_the_paper_map_in_a_pairs_file_is_the_paper_scenario(tmp_path):
    from homenav.sim.scenario import PAPER_OBSTACLES
    from homenav.tasks.task import build_tasks, read_pairs_files, scenario_of

    p = tmp_path / "p.csv"
    p.write_text("map,start_x_m,start_y_m,goal_x_m,goal_y_m,seed\npaper,0.5,0.5,7.5,6.5,4\n")
    (pair,) = read_pairs_files([p])
    (task,) = build_tasks([], 1, 0, ["paper"], ["fuzzy"], 0, 10.0, pairs=[pair])
    s = scenario_of(task)
    assert s.map == "home" and s.obstacles == PAPER_OBSTACLES
    assert s.goal_xy_m == (7.5, 6.5) and s.seed == 4
    # a start the paper scenario's obstacle covers is refused naming the row
    p.write_text("map,start_x_m,start_y_m,goal_x_m,goal_y_m\npaper,0.7,2.1,7.5,6.5\n")
    with pytest.raises(MapFormatError, match=r"p.csv, line 2: on the paper scenario: obstacle 0 starts at"):
        read_pairs_files([p])


# ===================================================================== warnings
def _command(monkeypatch, run):
    import argparse

    import homenav.cli as cli_module

    def parser(only=None):
        p = argparse.ArgumentParser()
        p.set_defaults(_run=run)
        return p

    monkeypatch.setattr(cli_module, "build_parser", parser)


def test_a_bad_input_prints_its_error_line_and_no_warning_text(monkeypatch, capfd):
    def run(_args):
        with np.errstate(over="warn"):
            np.float64(1e308) * np.float64(10.0)  # numpy's two-line overflow RuntimeWarning
        raise InvalidParameterError("start_x_m must be in [-1e+08, 1e+08] m, got 1e+308")

    _command(monkeypatch, run)
    assert main([]) == 2
    _, err = capfd.readouterr()
    assert err == "homenav: error: start_x_m must be in [-1e+08, 1e+08] m, got 1e+308\n"


def test_the_warnings_of_a_command_that_succeeds_are_shown(monkeypatch, capfd):
    def run(_args):
        warnings.warn("something to know", UserWarning, stacklevel=1)
        warnings.warn("heavy", SlowConfigWarning, stacklevel=1)
        warnings.warn("heavy", SlowConfigWarning, stacklevel=1)
        return 0

    _command(monkeypatch, run)
    with pytest.warns(UserWarning, match="something to know"):  # shown after the command, as Python would
        assert main([]) == 0
    _, err = capfd.readouterr()
    assert err == "homenav: warning: heavy\n"


# ========================================================================== garbage
def _rss() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads the resident set from /proc")
def test_500_episodes_leave_nothing_to_the_garbage_collector():
    # every Episode stayed in a reference cycle of ~140 objects (3-4 new classes among them): with the
    # collector off, a long run grew by 2-4 MB per 1,000 episodes (235 MB over these 500)
    from homenav.sim.episode import run_episode

    s = dataclasses.replace(Scenario(), time_limit_s=0.2)
    run_episode(s)  # the one-time imports and caches
    gc.collect()
    gc.disable()
    try:
        for k in range(500):
            run_episode(s, seed=k)
            if k == 49:
                base = _rss()
        grown = _rss() - base
        left = gc.collect()
    finally:
        gc.enable()
    assert grown < 5_000_000, f"RSS grew {grown / 1e6:.1f} MB over 450 episodes"
    assert left == 0, f"{left} objects were left in reference cycles"


def test_no_episode_of_any_configuration_leaves_a_cycle():
    from homenav.sim.episode import run_episode

    variants = [dict(config="paper"), dict(policy="pso"), dict(policy="fixed", strategy="fixed-interval"),
                dict(strategy="all-jump-points", obstacle_motion="one-pass")]
    for kw in variants:
        s = dataclasses.replace(Scenario(), time_limit_s=0.3, **kw)
        run_episode(s)
        gc.collect()
        gc.disable()
        try:
            for k in range(3):
                run_episode(s, seed=k)
            assert gc.collect() == 0, kw
        finally:
            gc.enable()


def test_the_gym_environment_and_generated_layouts_leave_no_cycle():
    pytest.importorskip("gymnasium")
    from homenav.gym.env import HomeNavEnv

    env = HomeNavEnv(map="layouts", obstacles=1)
    env.reset(seed=0)
    gc.collect()
    gc.disable()
    try:
        for s in range(3):
            env.reset(seed=s + 1)
            for _ in range(3):
                env.step(env.action_space.sample())
        assert gc.collect() == 0
    finally:
        gc.enable()


def test_no_thread_is_left_behind_by_a_refused_pairs_file(tmp_path):
    # the FIFO is never opened (an open would wait for a writer in a thread or for ever)
    from homenav.tasks.pairs import read_pairs

    before = threading.active_count()
    os.mkfifo(tmp_path / "f.csv")
    with pytest.raises(HomenavError, match="not a regular file"):
        read_pairs(tmp_path / "f.csv")
    assert threading.active_count() == before


def test_check_value_names_the_label():
    with pytest.raises(InvalidParameterError, match=r"^robot dt must be in \[0.01, 1\] s, got 0$"):
        check_value("robot.dt_s", 0, "robot dt")


# ================================================== what the long campaign found on the way
def test_minus_zero_is_zero_everywhere():
    # perturb_fraction = -0.0 passed the range [0, 1) and reached numpy's uniform(0.0, -0.0): ValueError
    from homenav.local.fuzzy.paper import perturbed_controller
    from homenav.local.policies.fuzzy import FuzzyPolicy

    assert math.copysign(1.0, check_value("policy.perturb_fraction", -0.0)) == 1.0
    FuzzyPolicy(perturb_seed=1, perturb_fraction=-0.0)
    perturbed_controller(1, -0.0)
    s = scenario_from_dict({"policy": {"name": "fuzzy", "perturb_seed": 2, "perturb_fraction": -0.0}})
    s.validate()


def test_a_map_named_with_an_unknown_users_home_is_an_unknown_map(tmp_path):
    # '~layout:3' in a pairs row: Path.expanduser raised RuntimeError (no such user's home)
    from homenav.tasks.task import read_pairs_files

    p = tmp_path / "p.csv"
    p.write_text("map,start_x_m,start_y_m,goal_x_m,goal_y_m\n~layout:3,1.5,1.5,3.7,3.3\n")
    with pytest.raises(MapFormatError, match=r"p.csv, line 2: unknown map '~layout:3': no such file"):
        read_pairs_files([p])
