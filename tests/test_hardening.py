"""Issue 10: every hostile input a clean error, no hangs, no blow-ups, one writer per folder.

Each test is one case of the issue's campaign (the comment names it); on the code before the fix
each of them failed (a traceback, a hang, gigabytes, a mixed folder). The seeded fuzzing of every
reader is in ``test_fuzz_readers.py``; the package checks in ``test_packaging.py``.
"""

from __future__ import annotations

import doctest
import importlib
import json
import math
import os
import signal
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the declared backport
    import tomli as tomllib
from hypothesis import given
from hypothesis import strategies as st

from homenav.cli import main
from homenav.errors import HomenavError, InvalidParameterError, MapFormatError, OutputInUseError
from homenav.maps import GridMap, load_map, read_scen
from homenav.sim import load_scenario

REPO = Path(__file__).resolve().parents[1]
LONG_NUMBER = "1" * 5000  # past Python's 4,300-digit int-string limit
BIG_NAME = "a" * 300  # past the 255-byte limit of a path component


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    """Run ``homenav ARGV`` in-process; argparse's usage errors count as exit status too."""
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_error_line(code, err, *needles):
    assert code == 2, err
    assert err.startswith("homenav: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, (n, err)


def _default_sigint() -> None:
    # as a terminal starts a command: Ctrl-C not ignored (a child inherits an ignored SIGINT, and
    # Python then never raises KeyboardInterrupt)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def homenav_proc(*argv: str, **kw) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    kw.setdefault("preexec_fn", _default_sigint)
    return subprocess.Popen([sys.executable, "-m", "homenav", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, **kw)


def test_an_interrupt_in_main_called_in_process_leaves_the_callers_sigint_alone(monkeypatch, capsys):
    # main() ignored SIGINT after a Ctrl-C, also when called in-process: every process started
    # afterwards (here: the Ctrl-C tests' reproduce runs, in the same pytest worker) inherited the
    # ignored signal and could not be interrupted
    import argparse

    import homenav.cli as cli_module

    def interrupted(_args):
        raise KeyboardInterrupt

    def parser(only=None):
        p = argparse.ArgumentParser()
        p.set_defaults(_run=interrupted)
        return p

    monkeypatch.setattr(cli_module, "build_parser", parser)
    before = signal.getsignal(signal.SIGINT)
    assert cli_module.main([]) == 130
    assert signal.getsignal(signal.SIGINT) is before
    assert capsys.readouterr().err.startswith("homenav: interrupted")


def p5(values: np.ndarray) -> bytes:
    h, w = values.shape
    return f"P5\n{w} {h}\n255\n".encode() + values.astype(np.uint8).tobytes()


def ros_map(folder: Path, yaml_text: str | None = None, image: bytes | None = None) -> Path:
    (folder / "m.pgm").write_bytes(image if image is not None else p5(np.full((4, 5), 254)))
    y = folder / "m.yaml"
    y.write_text(yaml_text if yaml_text is not None else "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    return y


# ------------------------------------------------------------------- numbers past the int limit
def _long_number_files(tmp: Path) -> dict[str, tuple]:
    scen = tmp / "a.scen"
    scen.write_text(f"version 1\n0\tm.map\t5\t5\t1\t{LONG_NUMBER}\t2\t2\t1.0\n")
    ros = ros_map(tmp, f"image: m.pgm\nresolution: {LONG_NUMBER}\norigin: [0, 0, 0]\n")
    (tmp / "p2.pgm").write_bytes(b"P2\n2 1\n255\n1 " + LONG_NUMBER.encode() + b"\n")
    (tmp / "p2h.pgm").write_bytes(b"P2\n" + LONG_NUMBER.encode() + b" 1\n255\n1\n")
    (tmp / "h.json").write_text('{"verts": [[0, 0], [1, 0], [1, ' + LONG_NUMBER + "]]}")
    (tmp / "s.yaml").write_text(f"seed: {LONG_NUMBER}\n")
    (tmp / "s.json").write_text(f'{{"seed": {LONG_NUMBER}}}')
    (tmp / "s.toml").write_text(f"seed = {LONG_NUMBER}\n")
    return {
        "scen": (read_scen, scen), "ros yaml": (load_map, ros), "pgm p2 value": (load_map, tmp / "p2.pgm"),
        "pgm p2 header": (load_map, tmp / "p2h.pgm"), "houseexpo json": (load_map, tmp / "h.json"),
        "scenario yaml": (load_scenario, tmp / "s.yaml"), "scenario json": (load_scenario, tmp / "s.json"),
        "scenario toml": (load_scenario, tmp / "s.toml"),
    }


@pytest.mark.parametrize("case", ["scen", "ros yaml", "pgm p2 value", "pgm p2 header", "houseexpo json",
                                  "scenario yaml", "scenario json", "scenario toml"])
def test_a_number_of_5000_digits_is_a_clean_error(tmp_path, case):
    reader, path = _long_number_files(tmp_path)[case]
    with pytest.raises(HomenavError) as e:
        reader(path)
    assert str(path) in str(e.value) and "\n" not in str(e.value)
    assert len(str(e.value)) < 600  # the number is not echoed whole


def test_an_integer_beyond_a_double_is_refused_not_overflowed(tmp_path):
    # 400 digits pass Python's int limit but math.isfinite(int) overflows on it
    (tmp_path / "s.toml").write_text("seed = 3\n[limits]\ntime_s = " + "9" * 400 + "\n")
    with pytest.raises(MapFormatError, match="too large"):
        load_scenario(tmp_path / "s.toml")


# ---------------------------------------------------------------------------- deep nesting
@pytest.mark.parametrize("kind", ["ros yaml", "houseexpo json", "scenario yaml", "scenario json",
                                  "scenario toml"])
def test_deeply_nested_documents_are_a_clean_error(tmp_path, kind):
    depth = 20_000
    if kind == "ros yaml":
        path = ros_map(tmp_path, "image: m.pgm\nresolution: 0.1\norigin: " + "[" * depth + "]" * depth + "\n")
        reader = load_map
    elif kind == "houseexpo json":
        path = tmp_path / "h.json"
        path.write_text('{"verts": ' + "[" * depth + "]" * depth + "}")
        reader = load_map
    else:
        suffix = kind.split()[1]
        path = tmp_path / f"s.{suffix}"
        nest = "[" * depth + "]" * depth
        path.write_text({"yaml": f"start: {nest}\n", "json": f'{{"start": {nest}}}',
                         "toml": f"start = {nest}\n"}[suffix])
        reader = load_scenario
    with pytest.raises(MapFormatError, match="nested") as e:
        reader(path)
    assert str(path) in str(e.value)


# ---------------------------------------------------------------------------- overflows
def test_pgm_p2_pixel_above_int64_is_a_clean_error(tmp_path):
    (tmp_path / "o.pgm").write_bytes(b"P2\n2 1\n255\n1 99999999999999999999999\n")
    with pytest.raises(MapFormatError, match="exceeds maxval"):
        load_map(tmp_path / "o.pgm")


@pytest.mark.parametrize("coord", ["1e308", "-1e308"])
def test_houseexpo_coordinates_near_the_double_limit_are_a_clean_error(tmp_path, coord):
    (tmp_path / "h.json").write_text(f'{{"verts": [[0, 0], [{coord}, 0], [1, {coord}]]}}')
    with pytest.raises(HomenavError, match="limit") as e:
        load_map(tmp_path / "h.json")
    assert str(tmp_path / "h.json") in str(e.value)


# ------------------------------------------------------------------- names the OS refuses
@pytest.mark.parametrize("flag", ["--map", "--scen", "--plot"])
def test_plan_path_component_over_255_bytes(tmp_path, capsys, flag):
    value = str(tmp_path / f"{BIG_NAME}.{ {'--map': 'map', '--scen': 'scen', '--plot': 'png'}[flag] }")
    code, _, err = cli(capsys, "plan", flag, value)
    assert_one_error_line(code, err, "too long")


def test_navigate_out_component_over_255_bytes(tmp_path, capsys):
    code, _, err = cli(capsys, "navigate", "--out", str(tmp_path / BIG_NAME), "--time-limit", "1")
    assert_one_error_line(code, err, "too long")


def test_ros_yaml_image_key_over_255_bytes(tmp_path):
    y = ros_map(tmp_path, f"image: {BIG_NAME}.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(MapFormatError, match="too long") as e:
        load_map(y)
    assert e.value.key == "image"


def test_output_folder_that_cannot_be_written_is_refused_before_the_work(tmp_path, capsys, monkeypatch):
    import homenav.sim

    def never(*a, **k):
        raise AssertionError("the episode ran before the output folder was checked")

    monkeypatch.setattr(homenav.sim, "run_episode", never)
    # /proc refuses new folders whoever asks (a read-only folder does not stop root)
    code, _, err = cli(capsys, "navigate", "--out", "/proc/homenav-out", "--time-limit", "1")
    assert_one_error_line(code, err, "/proc/homenav-out")
    f = tmp_path / "a_file"
    f.write_text("x")
    code, _, err = cli(capsys, "navigate", "--out", str(f / "sub"), "--time-limit", "1")
    assert_one_error_line(code, err, "a part of its path is a file")


def test_permission_denied_while_staging_is_one_line(tmp_path, capsys, monkeypatch):
    import tempfile as tf

    def denied(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tf, "mkdtemp", denied)
    code, _, err = cli(capsys, "navigate", "--out", str(tmp_path / "o"), "--time-limit", "1")
    assert_one_error_line(code, err, "Permission denied")


# ------------------------------------------------------------ ROS-exact world <-> cell
@given(st.integers(1, 40), st.integers(1, 40), st.sampled_from([0.05, 0.1, 0.2, 0.25, 1.0]),
       st.floats(-50, 50), st.floats(-50, 50), st.floats(-60, 60), st.floats(-60, 60))
def test_world_to_cell_is_costmap_2d_world_to_map(rows, cols, res, ox, oy, x, y):
    g = GridMap(np.zeros((rows, cols), dtype=bool), res, (ox, oy))
    mx = math.floor((x - ox) / res)  # costmap_2d worldToMap
    my = math.floor((y - oy) / res)
    assert g.world_to_cell((x, y)).tolist() == [rows - 1 - my, mx]


def test_world_to_cell_on_exact_cell_edges():
    g = GridMap(np.zeros((40, 40), dtype=bool), 0.2)
    assert g.world_to_cell((0.5, 0.0)).tolist() == [39, 2]  # the lower edge is in the bottom row
    assert g.world_to_cell((0.4, 0.2)).tolist() == [38, 2]  # an edge belongs to the cell above it
    assert g.world_to_cell((0.0, 7.99)).tolist() == [0, 0]
    assert g.world_to_cell((0.0, 8.0)).tolist() == [-1, 0]  # the top edge is outside


def test_turtlebot3_readme_start_is_in_the_ros_cell(shared_data):
    g = load_map(shared_data / "ros/turtlebot3_world/map.yaml")
    # README example start (-2, -0.5): ROS my = floor((-0.5 + 10) / 0.05) = 190 -> row 384 - 1 - 190
    assert g.world_to_cell((-2.0, -0.5)).tolist() == [193, 160]


def test_start_on_the_lower_map_edge_is_a_clean_error(tmp_path, capsys):
    code, _, err = cli(capsys, "navigate", "--start", "0.5,0", "--out", str(tmp_path / "o"),
                       "--no-animation", "--time-limit", "1")
    assert_one_error_line(code, err, "start (0.5, 0) m")
    (tmp_path / "s.yaml").write_text("start: [0.5, 0.0]\n")
    code, _, err = cli(capsys, "navigate", "--scenario", str(tmp_path / "s.yaml"), "--out",
                       str(tmp_path / "p"), "--no-animation")
    assert_one_error_line(code, err, "start (0.5, 0) m")


# --------------------------------------------------------------- flags that allocate
def test_navigate_time_limit_past_the_limit(tmp_path, capsys):
    code, _, err = cli(capsys, "navigate", "--time-limit", "1e308", "--out", str(tmp_path / "o"))
    assert_one_error_line(code, err, "HOMENAV_MAX_TIME_LIMIT_S")
    (tmp_path / "s.yaml").write_text("limits: {time_s: 1.0e+308}\n")
    code, _, err = cli(capsys, "navigate", "--scenario", str(tmp_path / "s.yaml"), "--json")
    assert_one_error_line(code, err, "limits.time_s")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("limit_s", [1e308, 1e7])
def test_a_scenario_built_in_code_past_the_time_limit_is_refused(limit_s):
    """The library's own check (no file, no CLI): a huge limit would preallocate the step log."""
    import dataclasses

    from homenav.errors import InvalidParameterError
    from homenav.sim import Scenario, run_episode

    with pytest.raises(InvalidParameterError, match="HOMENAV_MAX_TIME_LIMIT_S"):
        run_episode(dataclasses.replace(Scenario(), time_limit_s=limit_s, obstacles=()))


def test_plan_with_a_window_of_a_billion_cells_is_lean(capsys):
    from homenav.maps import load_builtin

    grid = load_builtin("home").grid
    tracemalloc.start()
    try:
        rho = GridMap(grid.occupied, 0.2).density(1_000_000_001)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 1_000_000  # 40 x 40 cells: kilobytes, whatever the window (was 6.94 EiB)
    # every box covers the map and is almost all "outside": occupied
    occupied_outside = (1_000_000_001**2 - grid.occupied.size + grid.occupied.sum()) / 1_000_000_001**2
    np.testing.assert_allclose(rho, occupied_outside)
    code, out, _ = cli(capsys, "plan", "--window", "1000000001", "--json")
    assert code == 0 and json.loads(out)["found"]


def test_density_with_clipped_boxes_equals_padding():
    rng = np.random.default_rng(5)
    for _ in range(30):
        occ = rng.random((rng.integers(1, 15), rng.integers(1, 15))) < 0.3
        g = GridMap(occ)
        for w in (1, 3, 5, 9, 31):
            k = w // 2
            for outside, fill in (("occupied", 1), ("ignore", 0)):
                pad = np.pad(occ.astype(float), k, constant_values=fill)
                inside = np.pad(np.ones(occ.shape), k)
                box = np.lib.stride_tricks.sliding_window_view(pad, (w, w)).sum(axis=(2, 3))
                area = np.lib.stride_tricks.sliding_window_view(inside, (w, w)).sum(axis=(2, 3))
                want = box / (w * w) if outside == "occupied" else box / area
                np.testing.assert_array_equal(g.density(w, outside), want)


def test_plan_scen_negative_seed(capsys, fixtures_dir):
    code, _, err = cli(capsys, "plan", "--scen", str(fixtures_dir / "tiny.map.scen"), "--sample", "2",
                       "--seed", "-1")
    assert_one_error_line(code, err, "--seed")


@pytest.mark.parametrize("argv, needle", [
    (["--reps", "1000000000"], "HOMENAV_MAX_REPS"),
    (["--maps", "layouts:2:99999x99999"], "HOMENAV_MAX_CELLS"),
    (["--workers", "1000"], "HOMENAV_MAX_WORKERS"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--connect-timeout", "nan"], "--connect-timeout"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--connect-timeout", "inf"], "--connect-timeout"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--connect-timeout", "-1"], "--connect-timeout"),
    (["--scheduler", "tcp://127.0.0.1:notaport"], "port in 1..65535"),
    (["--scheduler", "tcp://127.0.0.1:99999"], "port in 1..65535"),
])
def test_reproduce_flags_are_bounded_before_anything_is_written(tmp_path, capsys, argv, needle):
    t0 = time.monotonic()
    code, _, err = cli(capsys, "reproduce", *argv, "--out", str(tmp_path / "o"), "--no-progress")
    assert_one_error_line(code, err, needle)
    assert not (tmp_path / "o").exists()
    assert time.monotonic() - t0 < 60  # no allocation of gigabytes, no connect attempt


def test_no_more_worker_processes_than_batches(tmp_path, monkeypatch):
    from homenav.experiments import runner

    seen = []

    def spy(fn, batches, workers, record):
        seen.append((len(batches), workers))
        for b in batches:
            record(runner.run_batch(fn, b))

    monkeypatch.setattr(runner, "_run_pool", spy)
    out = runner.prepare_output(tmp_path, {})
    try:
        jobs = [runner.Job.make("t", {"k": k}, 0) for k in range(3)]
        runner.run_jobs(jobs, _echo, out, workers=8, progress=False)
    finally:
        runner.release_output(out)
    assert seen and seen[0][1] <= seen[0][0] <= 3


def _echo(job):
    return {"k": job.config["k"]}


def test_pillow_floor_has_the_apis_the_animation_uses():
    # Image.Quantize / Image.Dither (used by the GIF writer) appeared in Pillow 9.1
    deps = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]
    pillow = next(d for d in deps if d.lower().startswith("pillow"))
    floor = tuple(int(x) for x in pillow.split(">=")[1].split(",")[0].split(";")[0].strip().split("."))
    assert floor >= (9, 1)
    src = (REPO / "src/homenav/plotting/navigation.py").read_text()
    assert "Image.Quantize" in src  # if this goes, the floor may go down again


# ------------------------------------------------------------------- alias bombs, tags
LAUGHS = "".join(
    f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9) if i else ', '.join(['lol'] * 9)}]\n" for i in range(9)
)


@pytest.mark.parametrize("where", ["ros origin", "ros image", "scenario name", "scenario map",
                                   "scenario start", "scenario robot"])
def test_billion_laughs_is_refused_quickly_and_small(tmp_path, where):
    # aliases of aliases: 9^9 values from 600 bytes
    if where.startswith("ros"):
        key = where.split()[1]
        rest = {"origin": "image: m.pgm\nresolution: 0.1\n",
                "image": "resolution: 0.1\norigin: [0, 0, 0]\n"}[key]
        path = ros_map(tmp_path, LAUGHS + rest + f"{key}: *l8\n")
        reader = load_map
    else:
        # the anchors live inside a valid key the loader reads last, so the target key is reached
        anchors = ", ".join(line.split(": ", 1)[1] for line in LAUGHS.splitlines())
        path = tmp_path / "s.yaml"
        path.write_text(f"limits: {{time_s: 60, unused: [{anchors}]}}\n{where.split()[1]}: *l8\n")
        reader = load_scenario
    tracemalloc.start()
    t0 = time.process_time()
    try:
        with pytest.raises(MapFormatError, match="aliases"):
            reader(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 50_000_000 and time.process_time() - t0 < 10


def test_merge_key_bomb_is_refused(tmp_path):
    text = "a0: &a0 {x: 1, y: 2}\n" + "".join(
        f"a{i}: &a{i} {{<<: [{', '.join([f'*a{i - 1}'] * 4)}]}}\n" for i in range(1, 14)
    )
    (tmp_path / "s.yaml").write_text(text)
    with pytest.raises(MapFormatError, match="aliases"):
        load_scenario(tmp_path / "s.yaml")


def test_self_referencing_alias_is_refused(tmp_path):
    (tmp_path / "s.yaml").write_text("robot: &r {radius_m: *r}\n")
    with pytest.raises(MapFormatError, match="aliases"):
        load_scenario(tmp_path / "s.yaml")


@pytest.mark.parametrize("tag", ["!!python/object/apply:os.system", "!!python/object/new:os.system",
                                 "!!python/name:os.system", "!!python/module:os"])
def test_python_tags_execute_nothing(tmp_path, tag):
    marker = tmp_path / "pwned"
    arg = f"['touch {marker}']" if "apply" in tag or "new" in tag else "''"
    ros = ros_map(tmp_path, f"image: m.pgm\nresolution: 0.1\norigin: {tag} {arg}\n")
    for path, reader in ((ros, load_map), (tmp_path / "s.yaml", load_scenario)):
        if reader is load_scenario:
            path.write_text(f"name: {tag} {arg}\n")
        with pytest.raises(MapFormatError, match="constructor"):
            reader(path)
    assert not marker.exists()


# ---------------------------------------------------------------------- memory per input
def test_a_55_byte_houseexpo_plan_cannot_ask_for_gigabytes(tmp_path):
    (tmp_path / "h.json").write_text('{"verts": [[0, 0], [800, 0], [800, 800], [0, 800]]}')  # 8000^2 cells
    tracemalloc.start()
    try:
        with pytest.raises(HomenavError, match="HOMENAV_MAX_CELLS"):
            load_map(tmp_path / "h.json")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 10_000_000


def test_a_plan_at_the_cell_limit_rasterises_in_bounded_memory(tmp_path, monkeypatch):
    monkeypatch.setenv("HOMENAV_MAX_CELLS", "4000000")
    (tmp_path / "h.json").write_text('{"verts": [[0, 0], [199, 0], [199, 199], [0, 199], [100, 100]]}')
    tracemalloc.start()
    try:
        g = load_map(tmp_path / "h.json")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert g.occupied.size > 3_900_000
    assert peak < 12 * g.occupied.size  # was ~90 bytes a cell (meshgrids of float64)


def test_an_ascii_pgm_reads_in_memory_near_its_size(tmp_path):
    n = 600
    values = np.random.default_rng(0).integers(0, 256, (n, n))
    text = " ".join(map(str, values.ravel())).encode()
    (tmp_path / "a.pgm").write_bytes(b"P2\n%d %d\n255\n" % (n, n) + text)
    tracemalloc.start()
    try:
        from homenav.maps.ros import read_pgm

        a = read_pgm(tmp_path / "a.pgm")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    np.testing.assert_array_equal(a, values)
    size = (tmp_path / "a.pgm").stat().st_size
    # the file, the raster, bounded pieces: 26 bytes a pixel here, 16 at 2000 x 2000 (the reader
    # before: 62, a Python int and a bytes object per value)
    assert peak < size + 16 * n * n + 4_000_000


def test_a_huge_declared_pgm_is_refused_at_the_default_limit(tmp_path):
    (tmp_path / "a.pgm").write_bytes(b"P2\n8000 8000\n255\n0\n")
    with pytest.raises(MapFormatError, match="HOMENAV_MAX_CELLS"):
        load_map(tmp_path / "a.pgm")


def test_the_cell_limit_can_be_raised(tmp_path, monkeypatch):
    (tmp_path / "a.map").write_text("type octile\nheight 3\nwidth 4\nmap\n" + "....\n" * 3)
    monkeypatch.setenv("HOMENAV_MAX_CELLS", "11")
    with pytest.raises(MapFormatError, match="limit of 11 cells"):
        load_map(tmp_path / "a.map")
    monkeypatch.setenv("HOMENAV_MAX_CELLS", "12")
    assert load_map(tmp_path / "a.map").shape == (3, 4)
    monkeypatch.setenv("HOMENAV_MAX_CELLS", "many")
    with pytest.raises(InvalidParameterError, match="HOMENAV_MAX_CELLS"):
        load_map(tmp_path / "a.map")


@pytest.mark.parametrize("side, limit", [(5000, "HOMENAV_MAX_PIXELS"), (2500, "HOMENAV_MAX_CELLS")])
def test_a_small_png_over_the_default_limits_is_refused_before_decoding(tmp_path, side, limit):
    from PIL import Image

    Image.new("L", (side, side), 255).save(tmp_path / "big.png")  # millions of pixels from ~10 KB
    tracemalloc.start()
    try:
        with pytest.raises(MapFormatError, match=limit):
            load_map(tmp_path / "big.png")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 5_000_000


def test_a_small_png_declaring_a_big_image_decodes_within_the_limit(tmp_path):
    from PIL import Image

    Image.new("L", (1900, 1900), 255).save(tmp_path / "big.png")  # 3.6 M pixels from ~4 KB
    assert (tmp_path / "big.png").stat().st_size < 100_000
    tracemalloc.start()
    try:
        g = load_map(tmp_path / "big.png")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert g.shape == (1900, 1900) and not g.occupied.any()
    assert peak < 30 * g.occupied.size  # float grey + masks (was ~2.5 GB at 8000^2)


# ---------------------------------------------------------------------------- noise
def test_ros_yaml_with_a_control_character_is_one_line(tmp_path, capsys):
    y = ros_map(tmp_path, "image: m.pgm\nresolution: 0.1\x01\norigin: [0, 0, 0]\n")
    code, _, err = cli(capsys, "plan", "--map", str(y), "--start", "0,0", "--goal", "1,1")
    assert_one_error_line(code, err, "m.yaml", "#x0001")


def test_corrupt_tiffs_print_nothing_whether_they_load_or_not(tmp_path, capfd):
    import io

    from PIL import Image

    rng = np.random.default_rng(1)
    buf = io.BytesIO()
    Image.fromarray((rng.random((30, 40)) * 255).astype(np.uint8)).save(buf, format="TIFF",
                                                                        compression="tiff_adobe_deflate")
    data = buf.getvalue()
    outcomes = set()
    for i in range(40):
        b = bytearray(data)
        for pos in rng.integers(0, len(b), 6):
            b[pos] = int(rng.integers(0, 256))
        p = tmp_path / f"c{i}.tif"
        p.write_bytes(bytes(b))
        try:
            load_map(p)
            outcomes.add("loaded")
        except HomenavError as e:
            assert str(p) in str(e) and "\n" not in str(e)
            outcomes.add("error")
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""
    assert outcomes == {"loaded", "error"}  # both paths were exercised


def _wait_for(pred, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.1)
    return False


def test_ctrl_c_during_reproduce_is_one_line_with_how_to_resume(tmp_path):
    from homenav.experiments.runner import load_results

    out = tmp_path / "r"
    argv = ("reproduce", "--only", "T10", "--reps", "200", "--workers", "2", "--no-figures", "--no-progress",
            "--out", str(out))
    proc = homenav_proc(*argv, start_new_session=True)  # its own group: Ctrl-C reaches parent and workers
    results = out / "results.jsonl"
    try:
        started = _wait_for(lambda: results.is_file() and results.stat().st_size > 0, 240)
        assert started, proc.stderr.read() if proc.poll() is not None else "no result within 240 s"
        os.killpg(proc.pid, signal.SIGINT)  # what the terminal does on Ctrl-C
        _, err = proc.communicate(timeout=60)  # a hang (workers blocked on the result pipe) fails here
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("homenav: interrupted"), err  # no worker tracebacks
    assert "run the same command again to resume" in lines[0] and str(results) in lines[0]
    kept = load_results(results)
    assert 0 < len(kept) < 400 and len(kept) == len(results.read_text().splitlines())  # whole records


# ---------------------------------------------------------------------- one writer per folder
_HOLD = """
import sys, time
from homenav.experiments.runner import prepare_output
prepare_output(sys.argv[1], {"holder": 1})
print("locked", flush=True)
time.sleep(120)
"""


def test_a_second_writer_is_refused_and_a_killed_one_releases(tmp_path, capsys):
    out = tmp_path / "o"
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        from homenav.experiments.runner import prepare_output, release_output

        with pytest.raises(OutputInUseError, match="another homenav run"):
            prepare_output(out, {"holder": 1})
        code, _, err = cli(capsys, "reproduce", "--only", "T4", "--reps", "1", "--out", str(out),
                           "--no-progress")
        assert_one_error_line(code, err, "being written by another homenav run")
        code, _, err = cli(capsys, "navigate", "--out", str(out), "--force", "--time-limit", "1")
        assert_one_error_line(code, err, "being written by another homenav run")
    finally:
        holder.kill()  # SIGKILL: no cleanup code runs, the OS drops the lock
        holder.wait()
    prepare_output(out, {"holder": 1})
    release_output(out)


def test_a_second_reproduce_on_a_busy_folder_is_refused_and_nothing_is_counted_twice(tmp_path):
    out = tmp_path / "o"
    argv = ("reproduce", "--only", "T10", "--reps", "200", "--workers", "1", "--no-figures", "--no-progress",
            "--out", str(out))
    first = homenav_proc(*argv, start_new_session=True)
    results = out / "results.jsonl"
    try:
        assert _wait_for(lambda: results.is_file() and results.stat().st_size > 0, 240)
        # the same command again while the first runs: before, both ran the same jobs and both
        # appended (records twice); now the second is refused at once
        second = subprocess.run([sys.executable, "-m", "homenav", *argv], capture_output=True, text=True,
                                timeout=300)
        assert second.returncode == 2, second.stderr
        assert second.stderr.startswith("homenav: error: ") and second.stderr.count("\n") == 1
        assert "being written by another homenav run" in second.stderr
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGINT)
        first.communicate(timeout=120)
    keys = [json.loads(x)["key"] for x in results.read_text().splitlines()]
    assert keys and len(keys) == len(set(keys))


def test_stale_temporaries_of_a_killed_writer_do_not_block(tmp_path, capsys):
    out = tmp_path / "o"
    proc = homenav_proc("navigate", "--out", str(out), "--time-limit", "60", "--no-animation")
    try:
        staged = _wait_for(
            lambda: out.is_dir() and any(p.name.startswith(".homenav-tmp-") for p in out.iterdir()), 120
        )
        assert staged, "the staging folder never appeared"
    finally:
        proc.kill()  # SIGKILL mid-run
        proc.communicate()
    (out / ".homenav-tmp-trajectory.png.abc.png").write_bytes(b"half")  # as a killed atomic write leaves
    code, stdout, err = cli(capsys, "navigate", "--out", str(out), "--time-limit", "1", "--no-animation")
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "path.csv", "plan.json", "steps.csv",
                                                     "trajectory.png", "velocity.png", "viewer.html",
                                                     "weights.png"]


def test_force_replaces_the_previous_runs_files_and_keeps_others(tmp_path, capsys):
    out = tmp_path / "o"
    code, _, err = cli(capsys, "navigate", "--compare", "policy=fixed,fuzzy", "--time-limit", "1",
                       "--no-animation", "--out", str(out))
    assert code == 0, err
    assert (out / "steps_policy-fixed.csv").is_file()
    (out / "notes.txt").write_text("mine")
    code, stdout, err = cli(capsys, "navigate", "--time-limit", "1", "--no-animation", "--out", str(out),
                            "--force")
    assert code == 0, err
    assert "wrote 8 files" in stdout
    # the --compare run's steps_*, plan_* and path_* files are gone, notes.txt is kept
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "notes.txt", "path.csv", "plan.json",
                                                     "steps.csv", "trajectory.png", "velocity.png",
                                                     "viewer.html", "weights.png"]


def test_force_replaces_a_previous_runs_bag_folder_whole(tmp_path, capsys):
    pytest.importorskip("rosbags")
    out = tmp_path / "o"
    for _ in range(2):  # the second run replaces episode/ (a non-empty folder) in one move
        code, _, err = cli(capsys, "navigate", "--time-limit", "1", "--no-animation", "--bag", "--out",
                           str(out), "--force")
        assert code == 0, err
    bag = sorted(p.name for p in (out / "episode").iterdir())
    assert bag == ["episode.mcap", "metadata.yaml"]
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging left


def test_navigate_json_alone_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "homenav-out").mkdir()
    (tmp_path / "homenav-out" / "old.txt").write_text("x")  # a non-empty default folder: not a problem
    (tmp_path / "my.yaml").write_text("policy: fixed\nlimits: {time_s: 1}\n")
    code, stdout, err = cli(capsys, "navigate", "--scenario", "my.yaml", "--json", "--no-animation")
    assert code == 0, err
    obj = json.loads(stdout)
    assert obj["output_dir"] is None and obj["policy"] == "fixed"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["homenav-out", "my.yaml"]
    assert [p.name for p in (tmp_path / "homenav-out").iterdir()] == ["old.txt"]
    code, _, _ = cli(capsys, "navigate", "--help")
    assert code == 0


def test_navigate_help_says_what_json_writes(capsys):
    code, out, _ = cli(capsys, "navigate", "--help")
    assert code == 0 and "no files unless --out is given" in " ".join(out.split())


def test_fuzzy_plot_refuses_a_non_empty_folder_without_force(tmp_path, capsys):
    figs = tmp_path / "figs"
    figs.mkdir()
    (figs / "keep.txt").write_text("x")
    code, _, err = cli(capsys, "fuzzy", "--plot", str(figs), "--resolution", "101")
    assert_one_error_line(code, err, "--force")
    assert [p.name for p in figs.iterdir()] == ["keep.txt"]
    code, out, err = cli(capsys, "fuzzy", "--plot", str(figs), "--resolution", "101", "--force")
    assert code == 0, err
    assert sorted(p.name for p in figs.iterdir()) == ["fuzzy_memberships.png", "fuzzy_surface_alpha.png",
                                                      "fuzzy_surface_beta.png", "fuzzy_surface_gamma.png",
                                                      "keep.txt"]


@pytest.mark.parametrize("argv, needle", [
    (["--surface", "100000"], "--surface"),
    (["--heading", "1", "--distance", "1", "--resolution", "1000000000"], "--resolution"),
    (["--heading", "1", "--distance", "1", "--perturbed", "-1"], "--perturbed"),
])
def test_fuzzy_flags_are_bounded(capsys, argv, needle):
    code, _, err = cli(capsys, "fuzzy", *argv)
    assert_one_error_line(code, err, needle)


# ------------------------------------------------------------------ scenario files and maps
def test_a_scenario_file_without_obstacles_on_another_map_has_none(tmp_path, shared_data):
    tb3 = shared_data / "ros/turtlebot3_world/map.yaml"
    (tmp_path / "s.yaml").write_text(f"map: {tb3}\nstart: [-2, -0.5]\ngoal: [1.8, 0.5]\n")
    s = load_scenario(tmp_path / "s.yaml")
    assert s.obstacles == ()
    s.validate()  # was: "obstacle 0 end (4, 2.1) m is in an obstacle"
    (tmp_path / "h.yaml").write_text("map: home\nseed: 2\n")
    assert len(load_scenario(tmp_path / "h.yaml").obstacles) == 2  # the home map keeps the paper's


def test_navigate_help_map_example_runs(tmp_path, capsys, shared_data, monkeypatch):
    from homenav.cli.navigate import EPILOG

    lines = EPILOG.replace("\\\n", " ").splitlines()
    example = next(ln for ln in lines if "--map" in ln).split("#")[0].split()
    assert example[:2] == ["homenav", "navigate"]
    monkeypatch.setenv("HOMENAV_DATA", str(shared_data))
    argv = [os.path.expandvars(a.replace("${HOMENAV_DATA:-../shared/data}", "$HOMENAV_DATA")).strip('"')
            for a in example[2:]]
    argv[argv.index("--out") + 1] = str(tmp_path / "tb3")
    code, _, err = cli(capsys, "navigate", *argv, "--time-limit", "1", "--no-animation")
    assert code == 0, err


def test_the_new_modules_examples_run():
    for name in ("homenav.limits", "homenav.formats", "homenav.fileio", "homenav.errors", "homenav.maps.grid",
                 "homenav.maps.ros", "homenav.maps.houseexpo", "homenav.maps", "homenav.cli.common",
                 "homenav.cli", "homenav.experiments.runner", "homenav.sim.scenario_file"):
        mod = importlib.import_module(name)
        res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
        assert res.failed == 0, name
        assert res.attempted > 0, name
