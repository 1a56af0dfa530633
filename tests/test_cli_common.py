"""The dispatcher: one-line usage errors, a closed pipe, no command."""

import subprocess
import sys

import pytest

from homenav.cli import main


@pytest.mark.parametrize("argv", [["--bogus"], ["navigate", "--bogus"], ["plan", "--planner"],
                                  ["fuzzy", "--heading", "x"], ["reproduce", "--reps", "many"]])
def test_usage_errors_are_one_homenav_line_with_status_2(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("homenav: error: ")


def test_no_command_prints_help_and_fails(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_closed_pipe_ends_quietly():
    # `homenav fuzzy --surface 60 --json | head -1`: the reader leaves after one line.
    proc = subprocess.Popen([sys.executable, "-m", "homenav", "fuzzy", "--surface", "60", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = proc.stdout.readline()
    proc.stdout.close()
    _, err = proc.communicate(timeout=120)
    assert first.startswith(b"{")
    assert proc.returncode == 0
    assert b"Traceback" not in err and b"BrokenPipe" not in err
