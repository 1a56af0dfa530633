"""``homenav fuzzy`` through ``homenav.cli.main`` and the fuzzy figures. Runtime: ~10 s (plots)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from homenav.cli import main
from homenav.local.fuzzy import paper_controller, perturbed_controller
from homenav.plotting.fuzzy import plot_memberships, plot_surfaces


def test_single_point_json(capsys):
    assert main(["fuzzy", "--heading", "0.3", "--distance", "1.0", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    raw = paper_controller().infer(0.3, 1.0)
    assert [rec["raw"][k] for k in ("alpha", "beta", "gamma")] == pytest.approx(raw, abs=1e-15)
    norm = [rec["normalised"][k] for k in ("alpha", "beta", "gamma")]
    assert norm == pytest.approx(np.array(raw) / sum(raw), abs=1e-15)
    assert sum(norm) == pytest.approx(1.0)
    assert rec["heading"] == 0.3 and rec["distance"] == 1.0
    assert (rec["heading_used"], rec["distance_used"], rec["clipped"]) == (0.3, 1.0, False)


def _strict_json(line: str) -> dict:
    def refuse(token):
        raise AssertionError(f"non-standard JSON token {token}")
    return json.loads(line, parse_constant=refuse)


@pytest.mark.parametrize("heading, distance, used", [
    ("9", "-2", (math.pi, 0.0)), ("inf", "1.5", (math.pi, 1.5)), ("-0.5", "inf", (0.0, 3.0)),
    ("-inf", "7", (0.0, 3.0)),
])
def test_out_of_range_inputs_are_clipped_and_the_json_stays_strict(capsys, heading, distance, used):
    # "--heading=-inf": argparse takes a bare "-inf" (not a negative-number pattern) for an option
    assert main(["fuzzy", f"--heading={heading}", f"--distance={distance}", "--json"]) == 0
    rec = _strict_json(capsys.readouterr().out)
    assert rec["clipped"] is True and (rec["heading_used"], rec["distance_used"]) == used
    for key, given in (("heading", float(heading)), ("distance", float(distance))):
        assert rec[key] == (given if math.isfinite(given) else None)
    raw = paper_controller().infer(*used)
    assert [rec["raw"][k] for k in ("alpha", "beta", "gamma")] == pytest.approx(raw, abs=1e-15)


def test_single_point_text_and_clipping(capsys):
    assert main(["fuzzy", "--heading", "9", "--distance", "-2"]) == 0
    text = capsys.readouterr().out
    raw = paper_controller().infer(math.pi, 0.0)
    assert "raw" in text and "normalised" in text
    assert "clipped into the universes: heading 3.14159 rad, distance 0 m" in text
    assert f"{raw[0]:10.6f}" in text


def test_perturbed_option(capsys):
    assert main(["fuzzy", "--heading", "0.8", "--distance", "2.0", "--json", "--perturbed", "4"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["raw"]["beta"] == pytest.approx(perturbed_controller(4).infer(0.8, 2.0)[1], abs=1e-15)


def test_surface_json_lines(capsys):
    assert main(["fuzzy", "--surface", "5", "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 25
    recs = [_strict_json(s) for s in lines]
    headings = sorted({r["heading"] for r in recs})
    distances = sorted({r["distance"] for r in recs})
    assert headings == pytest.approx(np.linspace(0, math.pi, 5))
    assert distances == pytest.approx([0, 0.75, 1.5, 2.25, 3])
    c = paper_controller()
    for r in recs:
        assert [r["raw"][k] for k in ("alpha", "beta", "gamma")] == pytest.approx(
            c.infer(r["heading"], r["distance"]), abs=1e-15)
        assert sum(r["normalised"].values()) == pytest.approx(1.0)


def test_surface_text(capsys):
    assert main(["fuzzy", "--surface", "3"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 + 9 and "alpha" in lines[0]


@pytest.mark.parametrize("argv, message", [
    (["--surface", "0"], "--surface must be an integer in [2, 1001], got 0"),
    (["--surface", "-3", "--json"], "--surface must be an integer in [2, 1001], got -3"),
    (["--heading", "nan", "--distance", "1"], "--heading must be in [-inf, inf] rad, got nan"),
    (["--heading", "0.1", "--distance", "nan"], "--distance must be in [-inf, inf] m, got nan"),
    (["--heading", "0.1"], "--distance is required"),
    ([], "exactly one of"),
    (["--surface", "3", "--heading", "1", "--distance", "1"], "exactly one of"),
    (["--heading", "0.1", "--distance", "1", "--resolution", "1"], "resolution"),
])
def test_bad_arguments_are_one_line_errors(capsys, argv, message):
    assert main(["fuzzy", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("homenav: error:") and message in err and err.count("\n") == 1


def test_plot_writes_figures(tmp_path, capsys):
    out = tmp_path / "figs"
    assert main(["fuzzy", "--plot", str(out), "--resolution", "201"]) == 0
    printed = capsys.readouterr().out.split()
    names = sorted(p.name for p in out.iterdir())
    assert names == ["fuzzy_memberships.png", "fuzzy_surface_alpha.png", "fuzzy_surface_beta.png",
                     "fuzzy_surface_gamma.png"]
    assert sorted(printed) == sorted(str(out / n) for n in names)
    for n in names:
        assert (out / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    not_a_dir = tmp_path / "file"
    not_a_dir.write_text("x")
    assert main(["fuzzy", "--plot", str(not_a_dir)]) == 2


def test_plot_functions_return_written_paths(tmp_path):
    c = perturbed_controller(1, resolution=101)  # perturbed outputs differ: one panel each
    m = plot_memberships(c, tmp_path / "m.png")
    s = plot_surfaces(c, tmp_path / "all.png", n=11)
    assert m == tmp_path / "m.png" and s == [tmp_path / "all.png"]
    assert m.stat().st_size > 1000 and s[0].stat().st_size > 1000
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary files left
