"""``homenav reproduce`` on bad input: each is a one-line error with status 2, fast, nothing mixed."""

from __future__ import annotations

import time

from homenav.cli import main


def test_unknown_table_name(tmp_path, capsys):
    assert main(["reproduce", "--only", "T9,T8", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "unknown table or figure 'T8'" in err and "T11" in err
    assert not (tmp_path / "o").exists()
    assert main(["reproduce", "--only", "F9..F3", "--out", str(tmp_path / "o")]) == 2


def test_non_positive_reps(tmp_path, capsys):
    for bad in ("0", "-3"):
        assert main(["reproduce", "--reps", bad, "--out", str(tmp_path / "o")]) == 2
        assert "reps must be a positive integer" in capsys.readouterr().err
    assert main(["reproduce", "--workers", "0", "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


def test_unreachable_scheduler_fails_within_seconds(tmp_path, capsys):
    t0 = time.monotonic()
    code = main(["reproduce", "--reps", "1", "--only", "T9", "--out", str(tmp_path / "o"), "--no-progress",
                 "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "2"])
    assert code == 2
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in capsys.readouterr().err
    assert time.monotonic() - t0 < 30  # a hang would be the default 30 s+ connect retry, or forever
    assert main(["reproduce", "--scheduler", "localhost:8786", "--out", str(tmp_path / "p")]) == 2


def test_folder_of_another_configuration_is_refused(tmp_path, capsys):
    out = str(tmp_path / "o")
    assert main(["reproduce", "--reps", "1", "--only", "T4", "--out", out, "--no-progress"]) == 0
    before = (tmp_path / "o" / "results.jsonl").read_text()
    capsys.readouterr()
    assert main(["reproduce", "--reps", "2", "--only", "T4", "--out", out, "--no-progress"]) == 2
    assert "different configuration" in capsys.readouterr().err
    assert (tmp_path / "o" / "results.jsonl").read_text() == before
    # the same configuration resumes (nothing to run), --force starts over
    assert main(["reproduce", "--reps", "1", "--only", "T4", "--out", out, "--no-progress"]) == 0
    assert "0 jobs run" in capsys.readouterr().out
    assert main(["reproduce", "--reps", "2", "--only", "T4", "--out", out, "--no-progress", "--force"]) == 0


def test_unknown_reading_or_baseline_lists_the_valid_ones(tmp_path, capsys):
    out = str(tmp_path / "o")
    assert main(["reproduce", "--readings", "on-arrival,sideways", "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("homenav: error:")
    assert "unknown reading 'sideways'" in err
    assert "on-arrival, one-pass, fuzzy-movers, fuzzy-ahead" in err
    assert main(["reproduce", "--baselines", "tuned,oracle", "--out", out]) == 2
    err = capsys.readouterr().err
    assert "unknown baseline 'oracle'" in err and "classic, tuned, fuzzy-mean" in err
    for flag, bad in (("--tune-grid", "0"), ("--tune-seeds", "0")):
        assert main(["reproduce", flag, bad, "--out", out]) == 2
        assert "must be" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_bad_sweeps_are_refused_with_the_limit(tmp_path, capsys):
    out = str(tmp_path / "o")
    cases = {
        "clutter=0.1:0.05:3": "empty --sweep clutter range",
        "clutter=0:0.1:0": "empty --sweep clutter range",
        "size=40:40:3": "empty --sweep size range",
        "clutter=0:1.2:3": "[0, 1)",
        "clutter=-0.1": "[0, 1)",
        "size=8:40:3": "below the layout generator's minimum of 12",
        "density=0:1:2": "valid sweep axes: clutter, size, real",
        "clutter=lots": "bad --sweep clutter range",
        "clutter=nan": "must be finite",
        "size=3000": "exceeds the limit of 4000000 cells (set HOMENAV_MAX_CELLS",
        "size=20:80:20000": "number of levels 20000 exceeds the limit of 10000",
    }
    for text, msg in cases.items():
        assert main(["reproduce", "--sweep", text, "--out", out]) == 2, text
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, (text, err)
    assert main(["reproduce", "--sweep", "size", "--sweep-layouts", "0", "--out", out]) == 2
    assert "--sweep-layouts must be an integer in [1, 10000], got 0" in capsys.readouterr().err
    assert main(["reproduce", "--sweep", "size", "--sweep-reps", "20000", "--out", out]) == 2
    assert "--sweep-reps must be an integer in [1, 10000], got 20000 (set HOMENAV_MAX_REPS" in \
        capsys.readouterr().err
    assert not (tmp_path / "o").exists()
