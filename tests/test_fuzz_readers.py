"""Seeded mutation fuzzing of every map reader, the scenario loader and the pairs file reader.

Each input is a valid file (a fixture, or one made here) put through 1-4 seeded mutations: byte
and bit flips, insertions, deletions, duplicated runs (the file grows), truncation, and splices of
the tokens that broke homenav before (numbers of 5,000 digits, 1e308, deep brackets, YAML
aliases of aliases, ``!!python`` tags, control characters, huge image sizes). Two targets go past
the bytes: the *field-level* mutator (``scenario-fields-*``: every numeric field of valid YAML,
JSON and TOML scenarios set, one to three at a time, to extreme values of its own type -- 0, -0,
+-1e+-308, 5e-324, 2**63, 2**64 + 1, NaN, +-inf, huge strings -- see :func:`field_mutation`),
and ``pairs-special``, the pairs file as a FIFO, ``/dev/zero``, a link to it, a folder, a file past
the size limit. For every input the reader must, within the budget:

* return a result (a GridMap, a list of queries, a validated Scenario) or raise exactly one
  :class:`~homenav.errors.HomenavError` whose message is one line (nothing else escapes);
* finish within :data:`TIME_BUDGET_S` seconds (an alarm turns a hang into a failure);
* stay within :data:`MEMORY_BUDGET` bytes of peak resident memory above what the process held
  before the input (Linux: the kernel's high-water mark, reset per input through
  ``/proc/self/clear_refs``);
* print nothing and warn nothing.

A failure names the reader and the seed; ``mutate(seed_file, seed)`` rebuilds the input exactly.
The default suite runs :data:`SHORT` inputs per reader; the long campaign (``-m fuzz``, see the
README) runs :data:`LONG` per reader, 40,000 in all (``HOMENAV_FUZZ_INPUTS`` changes it).
"""

from __future__ import annotations

import io
import json
import os
import random
import signal
import time
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from homenav.errors import HomenavError
from homenav.maps import load_map, read_scen
from homenav.maps.ros import read_pgm, read_ros_map
from homenav.sim import load_scenario
from homenav.sim.scenario_file import default_scenario_path
from homenav.tasks.task import read_pairs_files

FIXTURES = Path(__file__).resolve().parent / "fixtures"
TIME_BUDGET_S = 10.0
MEMORY_BUDGET = 1_500_000_000
SHORT = 60
LONG = int(os.environ.get("HOMENAV_FUZZ_INPUTS", "0")) or 2000

# Tokens that broke a reader before the hardening, spliced in at random places.
NASTY = [
    b"1" * 5000, b"-" + b"9" * 400, b"1e308", b"-1e308", b"1e999", b"nan", b".nan", b"inf", b"-1", b"0",
    b"99999999999", b"18446744073709551617", b"[" * 3000, b"{" * 2000, b"]]]]", b"\x00", b"\x01",
    b"\xff\xfe", b"&a [*a]", b"*a", b"<<: *a", b"!!python/object/apply:os.system ['true']",
    b"!!binary AAAA", b"1:2:3:4:5:6:7:8:9", b"2001-02-30", b"? [a, b]\n: c", b"\n---\n", b"\t",
    b"#", b"'", b'"', b"\\u0000", b"~", b"Infinity", b"65536", b"4294967296",
]
LAUGHS = "".join(
    f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9) if i else ', '.join(['lol'] * 9)}]\n" for i in range(9)
).encode()


def mutate(data: bytes, seed: int) -> bytes:
    """Seeded mutations of ``data`` (the same seed, the same bytes)."""
    rng = random.Random(seed)
    b = bytearray(data)
    # mostly one or two mutations, and mostly ones that keep the structure (a number replaced, a
    # byte set), so that many inputs get past the syntax into the checks behind it
    for _ in range(rng.choices((1, 2, 3, 4), weights=(5, 3, 1, 1))[0]):
        op = rng.choices(range(9), weights=(2, 1, 1, 1, 2, 5, 1, 1, 3))[0]
        pos = rng.randrange(len(b) + 1)
        if op == 0 and b:  # flip bits
            for _ in range(rng.randint(1, 8)):
                i = rng.randrange(len(b))
                b[i] ^= 1 << rng.randrange(8)
        elif op == 1:  # random bytes
            b[pos:pos] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
        elif op == 2 and b:  # delete a run
            del b[pos : pos + rng.randint(1, 64)]
        elif op == 3 and b:  # repeat a run: the file grows
            run = bytes(b[pos : pos + rng.randint(1, 32)])
            b[pos:pos] = run * rng.choice([2, 10, 100, 3000])
        elif op == 4:  # a nasty token
            b[pos:pos] = rng.choice(NASTY)
        elif op == 5:  # replace a number by a nasty one
            digits = [i for i, ch in enumerate(b) if 48 <= ch <= 57]
            if digits:
                i = rng.choice(digits)
                j = i
                while j < len(b) and (48 <= b[j] <= 57 or b[j] == 46):
                    j += 1
                b[i:j] = rng.choice(NASTY[:16])
        elif op == 6:  # truncate
            del b[pos:]
        elif op == 7:  # an alias bomb in front
            b[0:0] = LAUGHS
        elif b:  # overwrite a byte with a boundary value
            b[rng.randrange(len(b))] = rng.choice([0, 1, 9, 10, 13, 32, 127, 128, 255])
    return bytes(b)


# ------------------------------------------------------------------------------- seed files
def _image_bytes(kind: str) -> bytes:
    from PIL import Image

    rng = np.random.default_rng(0)
    px = np.where(rng.random((24, 32)) < 0.3, 0, 254).astype(np.uint8)
    buf = io.BytesIO()
    if kind == "png-render":  # a HouseExpo render: 128 padding around the plan
        canvas = np.full((40, 50), 128, dtype=np.uint8)
        canvas[5:35, 5:45] = 0
        canvas[7:33, 7:43] = 255
        Image.fromarray(canvas).save(buf, format="PNG")
    elif kind == "png-rgba":
        rgba = np.dstack([px, px, px, np.where(px > 0, 255, 0).astype(np.uint8)])
        Image.fromarray(rgba, "RGBA").save(buf, format="PNG")
    elif kind == "png-16":
        Image.fromarray(px.astype(np.uint16) * 257).save(buf, format="PNG")
    elif kind == "png-p":
        Image.fromarray(px).convert("P").save(buf, format="PNG")
    elif kind == "tiff":
        Image.fromarray(px).save(buf, format="TIFF", compression="tiff_adobe_deflate")
    elif kind == "tiff-float":
        Image.fromarray(px.astype(np.float32)).save(buf, format="TIFF")
    elif kind == "bmp":
        Image.fromarray(px).save(buf, format="BMP")
    elif kind == "gif":
        Image.fromarray(px).save(buf, format="GIF")
    elif kind == "jpeg":
        Image.fromarray(px).save(buf, format="JPEG")
    elif kind == "pgm-p5":
        buf.write(b"P5\n# homenav\n32 24\n255\n" + px.tobytes())
    return buf.getvalue()


def _scenario_text(kind: str) -> bytes:
    import yaml

    data = yaml.safe_load(default_scenario_path().read_text())
    data["limits"] = {"time_s": 5}
    if kind == "json":
        return json.dumps(data, indent=1).encode()
    if kind == "toml":
        lines = []
        tables = []
        for k, v in data.items():
            if isinstance(v, dict):
                tables.append((k, v))
            elif k == "obstacles":
                continue
            else:
                lines.append(f"{k} = {json.dumps(v)}")
        for k, v in tables:
            lines.append(f"[{k}]")
            lines += [f"{kk} = {json.dumps(vv)}" for kk, vv in v.items()]
        for o in data.get("obstacles", []):
            lines.append("[[obstacles]]")
            lines += [f"{kk} = {json.dumps(vv)}" for kk, vv in o.items()]
        return ("\n".join(lines) + "\n").encode()
    return default_scenario_path().read_bytes().replace(b"time_s: 60", b"time_s: 5")


def _validated(path):
    return load_scenario(path).validate()


def _ros_yaml(path):
    return read_ros_map(path)


# ------------------------------------------------------------------------- field-level mutator
#: extreme values of each type a numeric field may hold (the issue's list)
FLOAT_EXTREMES = [0.0, -0.0, 1e308, -1e308, 1e-308, -1e-308, 5e-324, float("nan"), float("inf"),
                  float("-inf")]
INT_EXTREMES = [0, -0, 2**63, 2**64 + 1, -(2**63), -1]
STRING_EXTREMES = ["9" * 20_000, "x" * 20_000]


def _field_scenarios() -> list[dict]:
    """Valid scenarios that, together, hold every numeric field a scenario file can set."""
    base = {
        "name": "fields", "map": "home", "start": [0.5, 0.5], "goal": [7.5, 7.1], "seed": 3,
        "start_heading_deg": 45.0, "obstacle_redraw_period_s": 1.0, "plan_inflation_m": 0.15,
        "obstacles": [{"start": [0.6, 2.1], "end": [4.0, 2.1], "radius_m": 0.2, "speed_mps": [0.5, 1.0]}],
        "robot": {"v_max_mps": 0.8, "v_min_mps": 0.0, "omega_max_radps": 0.5, "accel_max_mps2": 0.8,
                  "angular_accel_max_radps2": 0.5, "dt_s": 0.1, "radius_m": 0.15},
        "limits": {"time_s": 5.0, "goal_tolerance_m": 0.2, "sensing_range_m": 3.0},
        "config": "default",
        "dwa": {"v_samples": 11, "omega_samples": 21, "horizon_s": 2.0, "rollout_dt_s": 0.1,
                "sensing_range_m": 3.0, "pipeline": "default",
                "generator": {"arrival_radius_m": 0.3},
                "critics": {"clearance": {"cap_m": 0.1}, "costmap": {"goal_release_m": 0.6, "scale": 0.3},
                            "mover-lanes": {"hold_s": 1.0, "commit_s": 2.0, "margin_m": 0.05},
                            "movers": {"margin_m": 0.5, "scale": 0.5},
                            "oscillation": {"omega_min_radps": 0.05},
                            "path-distance": {"scale_m": 0.5, "scale": 0.2}, "progress": {"scale": 1.0}},
                "selectors": ["best", {"name": "stall-recovery", "speed_mps": 0.02}, "escape", "stop"]},
        "navigator": {"inflation_radius_m": 0.55, "cost_scaling_factor": 3.0, "costmap_penalty": 1.0,
                      "rotate_threshold_rad": 1.0, "rotate_release_rad": 0.35, "carrot_m": 0.6,
                      "plan_margins_m": [0.01], "refine_tube_m": 1.0,
                      "recovery": {"progress_m": 0.25, "window_s": 5.0, "spin_rad": 1.5, "backup_m": 0.25,
                                   "backup_speed_mps": 0.1, "wait_s": 2.0, "detour_radius_m": 0.3,
                                   "detour_ahead_m": 0.4}},
    }
    pso = {"name": "pso", "seed": 1, "swarm_size": 20, "iterations": 10, "inertia": 0.7, "c1": 1.5, "c2": 1.5,
           "max_speed": 0.5, "progress_weight": 1.0, "clearance_weight": 0.5, "smoothness_weight": 0.2}
    return [
        {**base, "planner": {"name": "adaptive-jps", "alpha": 0.25, "window": 5},
         "strategy": {"name": "look-ahead", "base_distance_m": 1.2, "min_distance_m": 0.3,
                      "reach_tolerance_m": 0.3, "los_margin_m": 0.1}, "policy": pso},
        {**base, "planner": {"name": "weighted-astar", "weight": 1.5},
         "strategy": {"name": "fixed-interval", "interval_m": 1.0, "reach_tolerance_m": 0.3},
         "policy": {"name": "fixed", "alpha": 0.25, "beta": 0.5, "gamma": 0.25}},
        {**base, "start_heading_rad": 0.5, "start_heading_deg": None,
         "strategy": {"name": "all-jump-points", "reach_tolerance_m": 0.3},
         "policy": {"name": "fuzzy", "perturb_seed": 2, "perturb_fraction": 0.1, "cap_m": 3.0,
                    "ahead_half_angle_deg": 45.0, "distance_input": "ahead"}},
    ]


def _numeric_paths(doc, prefix=()) -> list[tuple]:
    """Paths (keys and list indices) of every int or float leaf of ``doc``."""
    out = []
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    for k, v in items:
        if isinstance(v, bool):
            continue
        if isinstance(v, int | float):
            out.append((*prefix, k))
        elif isinstance(v, dict | list):
            out += _numeric_paths(v, (*prefix, k))
    return out


def _set(doc, path, value):
    for k in path[:-1]:
        doc = doc[k]
    doc[path[-1]] = value


def field_mutation(seed: int, offset: int = 0) -> tuple[dict, list]:
    """The scenario of the field-level mutator's input ``seed`` and the ``(path, value)`` it set.

    An even seed is one entry of the table of every (scenario, numeric field, extreme value of the
    field's type), entry ``(seed / 2 + offset) mod size``, so that consecutive even seeds go through
    the table in turn, one field at a time; an odd seed sets two or three fields of a random
    scenario at once. A negative seed is the first scenario unchanged.
    """
    import copy

    scenarios = [{k: v for k, v in d.items() if v is not None} for d in _field_scenarios()]
    table = []
    for i, d in enumerate(scenarios):
        for path in _numeric_paths(d):
            leaf = d
            for k in path:
                leaf = leaf[k]
            values = (INT_EXTREMES if isinstance(leaf, int) else FLOAT_EXTREMES) + STRING_EXTREMES
            table += [(i, path, v) for v in values]
    if seed < 0:
        i, sets = 0, []
    elif seed % 2 == 0:
        i, path, v = table[(seed // 2 + offset) % len(table)]
        sets = [(path, v)]
    else:
        rng = random.Random(seed)
        i = rng.randrange(len(scenarios))
        picks = [t for t in table if t[0] == i]
        sets = [(p, v) for _, p, v in rng.sample(picks, rng.randint(2, 3))]
    doc = copy.deepcopy(scenarios[i])
    for path, v in sets:
        _set(doc, path, v)
    return doc, sets


def _toml(value) -> str:
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), float("-inf")):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    return json.dumps(value)


#: where each format starts in the table of single-field inputs: the three together go through it
#: all in the long campaign
FIELD_OFFSETS = {"yaml": 0, "json": 900, "toml": 1800}


def field_document(seed: int, kind: str) -> bytes:
    """The field-level mutator's input ``seed`` as a ``kind`` (yaml, json, toml) document."""
    import yaml

    doc, _ = field_mutation(seed, FIELD_OFFSETS[kind])
    if kind == "json":
        return json.dumps(doc).encode()
    if kind == "toml":
        return "".join(f"{json.dumps(k)} = {_toml(v)}\n" for k, v in doc.items()).encode()
    return yaml.safe_dump(doc, width=1 << 20).encode()


# ------------------------------------------------------------------------------ special files
SPECIAL_KINDS = ("fifo", "dev-zero", "link-to-dev-zero", "folder", "over-the-size-limit", "dev-null")


def make_special(path: Path, seed: int) -> str:
    """Put the special file ``SPECIAL_KINDS[seed % ...]`` at ``path`` (replacing what was there)."""
    import shutil

    kind = SPECIAL_KINDS[seed % len(SPECIAL_KINDS)]
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "dev-zero":
        path.symlink_to("/dev/zero")
    elif kind == "link-to-dev-zero":
        (path.parent / "zero-link").unlink(missing_ok=True)
        (path.parent / "zero-link").symlink_to("/dev/zero")
        path.symlink_to(path.parent / "zero-link")
    elif kind == "folder":
        path.mkdir()
    elif kind == "dev-null":
        path.symlink_to("/dev/null")
    else:  # a sparse file just past HOMENAV_MAX_TEXT_BYTES: refused before it is read
        from homenav.limits import max_text_bytes

        with open(path, "wb") as fh:
            fh.truncate(max_text_bytes() + 1)
    return kind


def _pairs(path):
    return read_pairs_files([path])


# name -> (file name, seed bytes, reader, extra files written beside it)
def _targets() -> dict:
    pgm = (FIXTURES / "tiny_ros.pgm").read_bytes()
    return {
        "movingai-map": ("m.map", (FIXTURES / "tiny.map").read_bytes(), load_map, {}),
        "scen-movingai": ("a.scen", (FIXTURES / "tiny.map.scen").read_bytes(), read_scen, {}),
        "scen-hog2": ("b.scen", (FIXTURES / "tiny_hog2.scen").read_bytes(), read_scen, {}),
        "ros-yaml": ("tiny_ros.yaml", (FIXTURES / "tiny_ros.yaml").read_bytes(), _ros_yaml,
                     {"tiny_ros.pgm": pgm}),
        "pgm-p2": ("p2.pgm", pgm, read_pgm, {}),
        "pgm-p5": ("p5.pgm", _image_bytes("pgm-p5"), load_map, {}),
        "png": ("a.png", _image_bytes("png-rgba"), load_map, {}),
        "png-16bit": ("b.png", _image_bytes("png-16"), load_map, {}),
        "png-palette": ("c.png", _image_bytes("png-p"), load_map, {}),
        "houseexpo-png": ("r.png", _image_bytes("png-render"), load_map, {}),
        "tiff": ("a.tif", _image_bytes("tiff"), load_map, {}),
        "tiff-float": ("b.tiff", _image_bytes("tiff-float"), load_map, {}),
        "bmp": ("a.bmp", _image_bytes("bmp"), load_map, {}),
        "gif": ("a.gif", _image_bytes("gif"), load_map, {}),
        "jpeg": ("a.jpg", _image_bytes("jpeg"), load_map, {}),
        "houseexpo-json": ("h.json", (FIXTURES / "tiny_houseexpo.json").read_bytes(), load_map, {}),
        "scenario-yaml": ("s.yaml", _scenario_text("yaml"), _validated, {}),
        "scenario-json": ("s.json", _scenario_text("json"), _validated, {}),
        "scenario-toml": ("s.toml", _scenario_text("toml"), _validated, {}),
        "pairs-csv": ("pairs.csv", PAIRS_CSV, _pairs,
                      {"a,b.yaml": (FIXTURES / "tiny_ros.yaml").read_bytes(), "tiny_ros.pgm": pgm}),
        "pairs-special": ("pairs.csv", PAIRS_CSV, _pairs,
                          {"a,b.yaml": (FIXTURES / "tiny_ros.yaml").read_bytes(), "tiny_ros.pgm": pgm}),
        **{f"scenario-fields-{kind}": (f"f.{kind}", field_document(-1, kind), _validated, {})
           for kind in ("yaml", "json", "toml")},
    }


#: a valid pairs file: the built-in map, the paper scenario, a layout and a ROS map beside it
PAIRS_CSV = (b"map,start_x_m,start_y_m,goal_x_m,goal_y_m,seed\n# comment\n"
             b"home,0.5,0.5,7.5,7.1,0\npaper,0.5,0.5,7.5,7.1,1\nlayout:3,1.5,1.5,3.7,3.3000000000000003,7000\n"
             b'"a,b.yaml",-0.25,2.25,0.75,2.25,18446744073709551615\n')


def input_for(name: str, data: bytes, seed: int, path: Path) -> tuple[bytes | None, str]:
    """Write input ``seed`` of target ``name`` at ``path``; returns its bytes (None for a special
    file) and a description."""
    if name == "pairs-special":
        return None, make_special(path, seed)
    if name.startswith("scenario-fields-"):
        blob = field_document(seed, name.rsplit("-", 1)[1])
        path.write_bytes(blob)
        kind = name.rsplit("-", 1)[1]
        return blob, f"sets {field_mutation(seed, FIELD_OFFSETS[kind])[1]!r:.200}"
    blob = mutate(data, seed)
    path.write_bytes(blob)
    return blob, f"{len(blob)} bytes"


TARGETS = sorted(_targets())


# ------------------------------------------------------------------------------- budgets
class _Hang(BaseException):
    """Raised by the alarm: a BaseException, so no ``except Exception`` in a reader swallows it."""


def _on_alarm(signum, frame):
    raise _Hang()


def _rss_peak_reset() -> bool:
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")  # reset VmHWM (Linux >= 4.0)
        return True
    except OSError:
        return False


def _rss(field: str) -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    return 0


def run_campaign(name: str, seeds: range, tmp: Path) -> Counter:
    fname, data, reader, extra = _targets()[name]
    cwd = os.getcwd()
    os.chdir(tmp)  # a pairs file names its maps relative to where homenav runs
    try:
        return _campaign(name, seeds, tmp, fname, data, reader, extra)
    finally:
        os.chdir(cwd)


def _campaign(name, seeds, tmp, fname, data, reader, extra) -> Counter:
    for other, content in extra.items():
        (tmp / other).write_bytes(content)
    # the unmutated file first, outside the budget: it must load, and it pays the one-time costs
    # (numba loading or compiling its kernels: seconds, once per process) that are no input's
    (tmp / fname).write_bytes(data)
    reader(tmp / fname)
    measure = _rss_peak_reset()
    outcomes: Counter = Counter()
    old = signal.signal(signal.SIGALRM, _on_alarm)
    try:
        for seed in seeds:
            path = tmp / fname
            _, what = input_for(name, data, seed, path)
            where = f"{name} seed {seed} ({what})"
            base = _rss("VmRSS")
            if measure:
                _rss_peak_reset()
            t0 = time.monotonic()
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                signal.setitimer(signal.ITIMER_REAL, TIME_BUDGET_S)
                try:
                    reader(path)
                    outcomes["result"] += 1
                except HomenavError as e:
                    msg = str(e)
                    assert msg and "\n" not in msg and len(msg) < 2000, f"{where}: message {msg[:300]!r}"
                    outcomes["error"] += 1
                except _Hang:
                    pytest.fail(f"{where}: no answer within {TIME_BUDGET_S} s")
                except Exception as e:  # noqa: BLE001 - the point of the test
                    pytest.fail(f"{where}: {type(e).__name__} escaped: {str(e)[:300]}")
                finally:
                    signal.setitimer(signal.ITIMER_REAL, 0)
            elapsed = time.monotonic() - t0
            assert elapsed < TIME_BUDGET_S, f"{where}: {elapsed:.1f} s"
            if measure:
                grew = _rss("VmHWM") - base
                assert grew < MEMORY_BUDGET, f"{where}: peak memory {grew / 1e6:.0f} MB above the start"
            assert not caught, f"{where}: warned {caught[0].message!s:.200}"
    finally:
        signal.signal(signal.SIGALRM, old)
    return outcomes


@pytest.mark.parametrize("name", TARGETS)
def test_fuzz_short(name, tmp_path, capfd):
    outcomes = run_campaign(name, range(SHORT), tmp_path)
    assert sum(outcomes.values()) == SHORT
    out, err = capfd.readouterr()
    assert err == "" and out == "", err[:500]


@pytest.mark.fuzz
@pytest.mark.parametrize("name", TARGETS)
def test_fuzz_long(name, tmp_path, capfd):
    seeds = range(100_000, 100_000 + LONG)
    t0 = time.monotonic()
    outcomes = run_campaign(name, seeds, tmp_path)
    out, err = capfd.readouterr()
    assert err == "" and out == "", err[:500]
    with capfd.disabled():
        print(f"\nfuzz {name}: {LONG} inputs, {outcomes['result']} results, {outcomes['error']} homenav "
              f"errors, 0 other, {time.monotonic() - t0:.0f} s")
    assert sum(outcomes.values()) == LONG


def test_mutations_are_reproducible_and_varied():
    data = (FIXTURES / "tiny.map").read_bytes()
    assert mutate(data, 7) == mutate(data, 7)
    assert len({mutate(data, s) for s in range(50)}) > 45
