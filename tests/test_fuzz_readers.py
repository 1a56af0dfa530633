"""Seeded mutation fuzzing of every map reader, the scenario loader and the pairs file reader.

Each input is a valid file (a fixture, or one made here) put through 1-4 seeded mutations: byte
and bit flips, insertions, deletions, duplicated runs (the file grows), truncation, and splices of
the tokens that broke homenav before (numbers of 5,000 digits, 1e308, deep brackets, YAML
aliases of aliases, ``!!python`` tags, control characters, huge image sizes). For every input the
reader must, within the budget:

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
from homenav.tasks.pairs import read_pairs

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
        "pairs-csv": ("pairs.csv", b"map,start_x_m,start_y_m,goal_x_m,goal_y_m,seed\n# comment\n"
                      b"home,0.5,0.5,7.5,7.1,0\nlayout:3,2.5,7.300000000000001,2.3,0.9,7000\n"
                      b'"a,b.yaml",-1e-3,2,3,4,18446744073709551615\n', read_pairs, {}),
    }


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
            blob = mutate(data, seed)
            path = tmp / fname
            path.write_bytes(blob)
            where = f"{name} seed {seed} ({len(blob)} bytes)"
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
