"""The episode viewer in a real browser: headless Chromium opens viewer.html and is driven as a user.

What is checked against independent data: the robot drawn at a slider position (found by its
colour in the canvas pixels) against ``steps.csv``; the map drawn (dark and white cells) against
the grid; the pointer readout against ``GridMap.world_to_cell``; the chosen DWA rollout drawn
where the DWA put it; a screenshot compared loosely (cell by cell, not pixel-exact) with the map.
Chromium is Debian's ``chromium`` (``.ci/run`` installs it); without it these tests skip with the
reason, and under ``CI=true`` they fail instead. Runtime: ~20 s.
"""

from __future__ import annotations

import csv
import dataclasses
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from homenav.cli import main
from homenav.plotting.viewer import run_from_episode, write_viewer
from homenav.sim import Scenario, run_episode
from viewer_helpers import Chromium, dwa_samples, find_chromium

ROBOT_RGB = (31, 119, 180)  # run 1's colour, #1f77b4
OCCUPIED_RGB = (58, 58, 58)  # #3a3a3a


@pytest.fixture(scope="module")
def browser():
    exe = find_chromium()
    if exe is None:
        msg = "no Chromium on this machine (Debian: apt-get install -y chromium; .ci/run installs it)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(msg + "; under CI=true a missing browser is a failure")
        pytest.skip(msg)
    b = Chromium(exe)
    yield b
    b.close()


def open_page(b: Chromium, path: Path) -> dict:
    b.open(path)
    b.wait_for("window.homenavViewer && (window.homenavViewer.ready || window.homenavViewer.error)")
    assert b.eval("window.homenavViewer.error") is None
    return {"kMax": b.eval("homenavViewer.kMax"), "loadMs": b.eval("homenavViewer.loadMs")}


def move_slider(b: Chromium, k: int) -> None:
    """What a user's drag does: the range input's value changes and it fires ``input``."""
    b.eval(f"(() => {{ const s = document.getElementById('slider'); s.value = '{k}';"
           "s.dispatchEvent(new Event('input', {bubbles: true})); })()")


def only_layers(b: Chromium, *keep: str) -> None:
    names = ["map", "inflated", "path", "points", "waypoints", "waypoint", "trail", "obstacles", "samples",
             "robot", "ends"]
    for n in names:
        b.eval(f"homenavViewer.setLayer('{n}', {'true' if n in keep else 'false'})")


def colour_centroid(b: Chromium, rgb, tol: int = 0):
    """Centroid (CSS px in the map canvas) and count of the canvas pixels of colour ``rgb``."""
    r, g, bl = rgb
    return b.eval(f"""(() => {{
        const c = homenavViewer.mapCanvas, d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        const box = c.getBoundingClientRect(), sx_ = c.width / box.width, sy_ = c.height / box.height;
        let sx = 0, sy = 0, n = 0;
        for (let y = 0; y < c.height; y++) for (let x = 0; x < c.width; x++) {{
            const i = 4 * (y * c.width + x);
            if (Math.abs(d[i] - {r}) <= {tol} && Math.abs(d[i + 1] - {g}) <= {tol}
                && Math.abs(d[i + 2] - {bl}) <= {tol}) {{ sx += x + 0.5; sy += y + 0.5; n++; }}
        }}
        return n ? [sx / n / sx_, sy / n / sy_, n] : [null, null, 0];
    }})()""")


def to_canvas(b: Chromium, xy) -> tuple[float, float]:
    """The page's own world -> canvas transform (CSS px)."""
    x, y = (float(v) for v in xy)
    return tuple(b.eval(f"homenavViewer.worldToCanvas({x!r}, {y!r})"))


def pixel_at(b: Chromium, px: float, py: float):
    return b.eval(f"""(() => {{
        const c = homenavViewer.mapCanvas, b = c.getBoundingClientRect();
        const x = Math.floor({px} * c.width / b.width), y = Math.floor({py} * c.height / b.height);
        return Array.from(c.getContext('2d').getImageData(x, y, 1, 1).data);
    }})()""")


def read_steps(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def navigate_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("nav") / "o"
    assert main(["navigate", "--time-limit", "20", "--no-animation", "--out", str(out)]) == 0
    return out


def test_the_slider_moves_the_robot_to_the_logged_poses(browser, navigate_out, capsys):
    capsys.readouterr()
    b = browser
    info = open_page(b, navigate_out / "viewer.html")
    steps = read_steps(navigate_out / "steps.csv")
    assert info["kMax"] == len(steps)
    only_layers(b, "map", "robot")
    grid = Scenario().load_grid()
    for k in (0, 1, 37, len(steps) // 2, len(steps) - 1):
        move_slider(b, k)
        assert b.eval("homenavViewer.step") == k
        assert b.eval("document.getElementById('time').textContent") == f"t = {steps[k]['t_s']:.1f} s"
        cx, cy, n = colour_centroid(b, ROBOT_RGB)
        assert n > 50, f"robot not drawn at step {k}"
        x, y = b.eval(f"homenavViewer.canvasToWorld({cx}, {cy})")
        assert abs(x - steps[k]["x_m"]) < 0.02 and abs(y - steps[k]["y_m"]) < 0.02, (k, x, y, steps[k])
    # the page's transform is checked on the map itself: dark where occupied, white where free
    rng = np.random.default_rng(0)
    cells = rng.integers(0, grid.shape, size=(60, 2))
    for r, c in cells:
        px, py = to_canvas(b, grid.cell_to_world((r, c)))
        want = OCCUPIED_RGB if grid.occupied[r, c] else (255, 255, 255)
        assert tuple(pixel_at(b, px, py)[:3]) == want, (r, c)


def test_step_keys_play_and_pause(browser, navigate_out):
    b = browser
    open_page(b, navigate_out / "viewer.html")
    move_slider(b, 10)
    for key, code in (("ArrowRight", 39), ("ArrowRight", 39), ("ArrowLeft", 37)):
        for t in ("keyDown", "keyUp"):
            b.call("Input.dispatchKeyEvent", {"type": t, "key": key, "code": key,
                                              "windowsVirtualKeyCode": code}, session=True)
    assert b.eval("homenavViewer.step") == 11
    b.eval("document.getElementById('speed').value = '4'; "
           "document.getElementById('speed').dispatchEvent(new Event('change'))")
    b.eval("document.getElementById('play').click()")
    time.sleep(0.5)
    assert b.eval("homenavViewer.playing") is True
    b.eval("document.getElementById('play').click()")
    k = b.eval("homenavViewer.step")
    assert k > 11 and b.eval("homenavViewer.playing") is False
    time.sleep(0.2)
    assert b.eval("homenavViewer.step") == k  # paused


def test_pointer_readout_names_the_world_point_and_cell(browser, navigate_out):
    b = browser
    open_page(b, navigate_out / "viewer.html")
    grid = Scenario().load_grid()
    left, top = b.eval("(() => { const r = homenavViewer.mapCanvas.getBoundingClientRect(); "
                       "return [r.left, r.top]; })()")
    for xy in ((0.53, 0.47), (3.91, 5.22), (7.3, 7.05)):
        px, py = to_canvas(b, xy)
        b.call("Input.dispatchMouseEvent", {"type": "mouseMoved", "x": left + px, "y": top + py},
               session=True)
        text = b.eval("document.getElementById('readout').textContent")
        rx, ry = b.eval("[homenavViewer.lastReadout.x, homenavViewer.lastReadout.y]")
        px_m = 1.0 / (b.eval("homenavViewer.worldToCanvas(1, 0)[0] - homenavViewer.worldToCanvas(0, 0)[0]"))
        # to the pixel: the mouse event lands on a whole pixel
        assert abs(rx - xy[0]) <= px_m and abs(ry - xy[1]) <= px_m
        r, c = (int(v) for v in grid.world_to_cell((rx, ry)))
        assert f"x = {rx:.2f} m, y = {ry:.2f} m" in text and f"cell (row {r}, col {c})" in text
        assert ("occupied" in text) == bool(grid.occupied[r, c])


def test_clicking_a_plot_moves_the_time_and_the_cursor_follows(browser, navigate_out):
    b = browser
    info = open_page(b, navigate_out / "viewer.html")
    rect = b.eval("(() => { const r = document.getElementById('plot-v').getBoundingClientRect(); "
                  "return [r.left, r.top, r.width, r.height]; })()")
    # the plot's time axis runs from 46 px to 8 px before the right edge (viewer.js, plot())
    x = rect[0] + 46 + 0.5 * (rect[2] - 54)
    for t in ("mousePressed", "mouseReleased"):
        b.call("Input.dispatchMouseEvent", {"type": t, "x": x, "y": rect[1] + rect[3] / 2, "button": "left",
                                            "clickCount": 1}, session=True)
    k = b.eval("homenavViewer.step")
    assert abs(k - info["kMax"] / 2) <= 2
    red = b.eval(f"""(() => {{ const c = document.getElementById('plot-v'), d = c.getContext('2d')
        .getImageData(Math.round({x - rect[0]}) - 2, Math.round(c.height / 2), 5, 1).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] > 200 && d[i + 1] < 80 && d[i + 2] < 80) n++;
        return n; }})()""")
    assert red >= 1  # the cursor line is drawn at the clicked time


def test_compare_runs_toggle_as_layers(browser, tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["navigate", "--compare", "policy=fixed,pso", "--seed", "0", "--time-limit", "10",
                 "--no-animation", "--out", str(out)]) == 0
    capsys.readouterr()
    b = browser
    open_page(b, out / "viewer.html")
    assert b.eval("document.querySelectorAll('#runs input').length") == 2
    move_slider(b, 30)
    only_layers(b, "robot")
    assert len(b.eval("homenavViewer.drawn.robots")) == 2
    assert colour_centroid(b, ROBOT_RGB)[2] > 50
    # a click on run 1's checkbox hides it: its colour leaves the map, run 2 stays
    box = b.eval("(() => { const r = document.querySelector('#runs input').getBoundingClientRect(); "
                 "return [r.left + r.width / 2, r.top + r.height / 2]; })()")
    for t in ("mousePressed", "mouseReleased"):
        b.call("Input.dispatchMouseEvent", {"type": t, "x": box[0], "y": box[1], "button": "left",
                                            "clickCount": 1}, session=True)
    assert b.eval("document.querySelector('#runs input').checked") is False
    assert [r["run"] for r in b.eval("homenavViewer.drawn.robots")] == [1]
    assert colour_centroid(b, ROBOT_RGB)[2] == 0
    assert colour_centroid(b, (214, 39, 40))[2] > 50  # run 2, #d62728


def test_dwa_samples_are_drawn_with_the_chosen_one(browser, tmp_path):
    sc = Scenario()
    grid = sc.load_grid()
    r = run_episode(dataclasses.replace(sc, policy="fixed", policy_params={}, time_limit_s=5.0), seed=0)
    samples = dwa_samples(r)
    path = write_viewer(tmp_path / "v.html", [run_from_episode(r, samples=samples)], grid,
                        grid.inflated(sc.inflation_m))
    b = browser
    open_page(b, path)
    # the first step past 2 s where the DWA chose (the default configuration first turns in place,
    # steps with no chosen rollout)
    k = next(i for i in range(20, len(samples)) if samples[i].chosen_index >= 0)
    s = samples[k]
    move_slider(b, k)
    only_layers(b)
    assert b.eval("document.querySelector('[data-layer=samples]').disabled") is False
    blank = colour_centroid(b, (255, 255, 255))[2]
    only_layers(b, "samples")
    drawn = colour_centroid(b, (255, 255, 255))[2]
    assert blank - drawn > 200  # the rollouts cover pixels
    end = s.rollouts_xy_m[s.chosen_index, -1]
    px, py = to_canvas(b, end)
    dark = b.eval(f"""(() => {{ const c = homenavViewer.mapCanvas, d = c.getContext('2d')
        .getImageData(Math.round({px}) - 3, Math.round({py}) - 3, 7, 7).data; let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] < 90 && d[i + 1] < 90 && d[i + 2] < 90) n++;
        return n; }})()""")
    assert dark >= 3  # the chosen rollout (near-black, 2.6 px) ends where the DWA put it
    assert f"chosen #{s.chosen_index}" in b.eval("document.getElementById('info').textContent")


def test_screenshot_matches_the_map_loosely(browser, navigate_out, tmp_path):
    b = browser
    open_page(b, navigate_out / "viewer.html")
    move_slider(b, 60)
    shot = b.screenshot(tmp_path / "viewer.png")
    if os.environ.get("HOMENAV_SCREENSHOTS"):
        Path(os.environ["HOMENAV_SCREENSHOTS"]).mkdir(parents=True, exist_ok=True)
        shutil.copy(shot, Path(os.environ["HOMENAV_SCREENSHOTS"]) / "viewer.png")
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape[0] >= 600 and img.shape[1] >= 900
    left, top = b.eval("(() => { const r = homenavViewer.mapCanvas.getBoundingClientRect(); "
                       "return [r.left + window.scrollX, r.top + window.scrollY]; })()")
    grid = Scenario().load_grid()
    agree = 0
    for r in range(grid.rows):
        for c in range(grid.cols):
            px, py = to_canvas(b, grid.cell_to_world((r, c)))
            dark = img[int(top + py), int(left + px)].sum() < 3 * 110
            agree += dark == grid.occupied[r, c]
    # everything drawn over the map (path, robot, obstacles, waypoints) covers a few cells
    assert agree / grid.occupied.size > 0.97


def test_a_page_without_steps_opens_and_says_why(browser, tmp_path):
    sc = Scenario()
    grid = sc.load_grid()
    run = run_from_episode(run_episode(dataclasses.replace(sc, policy="fixed", time_limit_s=0.2)))
    empty = dataclasses.replace(
        run, outcome="no-path", reason="goal unreachable from start", trajectory_xy_m=run.trajectory_xy_m[:1],
        theta_rad=run.theta_rad[:1], v_mps=run.v_mps[:0], omega_radps=run.omega_radps[:0],
        alpha=run.alpha[:0], beta=run.beta[:0], gamma=run.gamma[:0], waypoint_index=run.waypoint_index[:0],
        obstacle_xy_m=run.obstacle_xy_m[:1], path_xy_m=np.zeros((0, 2)), jump_points_xy_m=np.zeros((0, 2)))
    path = write_viewer(tmp_path / "v.html", [empty], grid)
    b = browser
    info = open_page(b, path)
    assert info["kMax"] == 0
    assert "goal unreachable from start" in b.eval("document.getElementById('notes').textContent")
    assert b.eval("document.getElementById('slider').disabled") is True
    assert b.eval("document.getElementById('play').disabled") is True
    only_layers(b, "robot", "map")
    cx, cy, n = colour_centroid(b, ROBOT_RGB)
    x, y = b.eval(f"homenavViewer.canvasToWorld({cx}, {cy})")
    assert n > 20 and abs(x - sc.start_xy_m[0]) < 0.02 and abs(y - sc.start_xy_m[1]) < 0.02  # at its start


def test_a_downsampled_map_opens_with_its_note(browser, tmp_path):
    from homenav.maps import GridMap

    rng = np.random.default_rng(1)
    occ = rng.random((600, 560)) < 0.05
    big = GridMap(occ, 0.05, name="big")
    sc = Scenario()
    run = run_from_episode(run_episode(dataclasses.replace(sc, policy="fixed", time_limit_s=0.5)))
    path = write_viewer(tmp_path / "v.html", [run], big, max_map_cells=40_000)
    b = browser
    open_page(b, path)
    notes = b.eval("document.getElementById('notes').textContent")
    assert "too large to embed" in notes and "blocks of 3 x 3" in notes
    only_layers(b, "map")
    # a block is dark exactly when one of its 3 x 3 cells is occupied
    blocks = np.zeros((200, 187 * 3), dtype=bool)
    blocks[:, :560] = occ.reshape(200, 3, 560).any(axis=1)
    blocks = blocks.reshape(200, 187, 3).any(axis=2)
    for r, c in rng.integers(0, (200, 186), size=(40, 2)):
        centre = big.cell_to_world((3 * r + 1, 3 * c + 1))
        px, py = to_canvas(b, centre)
        w = b.eval("homenavViewer.mapCanvas.getBoundingClientRect().width")
        if 0 <= px < w:
            got = tuple(pixel_at(b, px, py)[:3])
            assert got == (OCCUPIED_RGB if blocks[r, c] else (255, 255, 255)), (r, c)
