"""Behaviour does not change: the battery of :mod:`battery` against its recorded digest.

The digest (``tests/data/battery_digest.txt``) holds every episode's outcome, step count and a
hash of its final pose's exact floats -- the static benchmark pairs, the paper scenario seeds
0-49 and 50 layouts with two crossing movers, in both configurations and with both policies -- and
a reproduction's ``results.csv``. The default suite replays every 8th episode of each part; the
whole battery is ``pytest -m battery tests/test_battery.py`` (about 6 minutes on 2 cores).

Episodes are bit-exact on one machine and numpy/numba build (README, "Conventions"): where the
digest was recorded on another CPU family or other library versions, these tests skip and say so.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import battery

DIGEST = battery.read_digest()
EVERY = 8


def _recorded_here() -> dict:
    flavour = battery.cpu_flavour()
    d = DIGEST.get(flavour)
    if d is None:
        pytest.skip(f"no battery digest for a {flavour} machine (x86 with and without AVX-512 are recorded)")
    sig = battery.machine_signature(flavour)
    if d.get("machine") != sig:
        pytest.skip(f"the battery digest was recorded on '{d.get('machine')}', this is '{sig}': episodes are "
                    "bit-exact per machine and numpy/numba build only, so they are not compared here")
    return d


@pytest.mark.parametrize("part", ["paper", "layouts", "static"])
def test_a_sample_of_the_battery_is_unchanged(part, request):
    if part == "static":
        request.getfixturevalue("shared_data")
    d = _recorded_here()
    got = battery.run_part(part, every=EVERY, workers=1)
    assert len(got) > 10
    assert battery.compare(part, got, d[part][::EVERY]) == []


def test_the_digest_holds_the_whole_battery():
    for flavour in ("native", "portable"):
        d = DIGEST[flavour]
        assert {p: len(d[p]) for p in battery.PARTS} == {"static": 848, "paper": 200, "layouts": 200,
                                                         "reproduce": 325}
        outcomes = {v[0] for p in ("static", "paper", "layouts") for v in d[p]}
        assert outcomes <= set(battery._OUTCOME.values()) and "r" in outcomes and "c" in outcomes


@pytest.mark.battery
def test_the_whole_battery_is_unchanged():
    _recorded_here()
    cmd = [sys.executable, str(Path(battery.__file__)), "check", "--flavour", battery.cpu_flavour()]
    r = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
