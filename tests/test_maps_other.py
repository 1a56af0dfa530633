"""Plain images, HouseExpo plans and renders, load_map dispatch, and the built-in home map."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.path import Path as MplPath
from PIL import Image

from homenav.errors import InvalidParameterError, MapFormatError
from homenav.maps import (
    BUILTIN_NAMES,
    load_builtin,
    load_map,
    read_houseexpo_json,
    read_houseexpo_png,
    read_image,
    write_map,
)
from homenav.maps.houseexpo import rasterise_polygon
from search_helpers import heap_shortest_path


# ------------------------------------------------------------------------------- plain image
def test_read_image_threshold_invert_alpha(tmp_path):
    px = np.array([[0, 100, 127, 128, 200, 255]], dtype=np.uint8)
    Image.fromarray(px).save(tmp_path / "a.png")
    g = read_image(tmp_path / "a.png", resolution_m=0.25, origin_xy_m=(1.0, 2.0))
    assert g.occupied.tolist() == [[True, True, True, False, False, False]]
    assert g.resolution_m == 0.25 and g.origin_xy_m == (1.0, 2.0) and g.name == "a"
    assert read_image(tmp_path / "a.png", threshold=0.7).occupied.tolist() == [[1, 1, 1, 1, 0, 0]]
    assert read_image(tmp_path / "a.png", invert=True).occupied.tolist() == [[0, 0, 0, 1, 1, 1]]
    rgba = np.full((1, 2, 4), 255, dtype=np.uint8)
    rgba[0, 1, 3] = 0
    Image.fromarray(rgba, "RGBA").save(tmp_path / "t.png")
    assert read_image(tmp_path / "t.png").occupied.tolist() == [[False, True]]


def test_read_image_on_a_shared_pgm(shared_data):
    g = read_image(shared_data / "ros/turtlebot3_world/map.pgm", resolution_m=0.05)
    px = np.asarray(Image.open(shared_data / "ros/turtlebot3_world/map.pgm"))
    np.testing.assert_array_equal(g.occupied, px < 128)


def test_read_image_bad_input(tmp_path):
    with pytest.raises(InvalidParameterError, match="threshold"):
        read_image(tmp_path / "x.png", threshold=2.0)
    (tmp_path / "x.png").write_bytes(b"garbage")
    with pytest.raises(MapFormatError, match="cannot read image"):
        read_image(tmp_path / "x.png")
    with pytest.raises(MapFormatError, match="not found"):
        read_image(tmp_path / "missing.png")


# ------------------------------------------------------------------------------ HouseExpo JSON
def test_fixture_plan_exact_cells(fixtures_dir):
    g = read_houseexpo_json(fixtures_dir / "tiny_houseexpo.json", resolution_m=0.1)
    assert g.name == "homenav_tiny_plan"
    assert g.shape == (22, 42) and g.origin_xy_m == pytest.approx((-0.1, -0.1))
    free = ~g.occupied
    # one ring of wall cells; walls on grid lines cost no free cell
    assert not free[0].any() and not free[-1].any() and not free[:, 0].any() and not free[:, -1].any()
    assert free[1:-1, 1:-1].sum() == 40 * 20 - 2 * 8
    # the 0.1 m interior wall (x 1.95..2.05, y 1.2..2.0) blocks 2 columns x 8 rows; below it a doorway
    assert not free[1:9, 20:22].any() and free[9:21, 20:22].all()


def test_thin_slit_wall_still_blocks():
    # a 0.01 m wall from the top down to y = 0.5 across a 2 m x 2 m room: centre sampling misses it
    verts = np.array([[0, 0], [2, 0], [2, 2], [1.005, 2], [1.005, 0.5], [0.995, 0.5], [0.995, 2], [0, 2]])
    occ = rasterise_polygon(verts, 20, 20, 0.1, (0.0, 0.0))
    assert occ[:15, 9:11].any(axis=1).all()  # every row above y = 0.5 is cut
    assert not occ[15:, :].any()  # the gap below stays open
    cost, _ = heap_shortest_path(occ, (0, 0), (0, 19))
    assert cost > 25  # must go round through the gap, not straight across


@pytest.mark.parametrize("res", [0.05, 0.1, 0.23])
def test_rasterisation_is_conservative(res):
    """Every free cell lies inside the polygon: check on a dense sample of points in it."""
    rng = np.random.default_rng(3)
    ang = np.sort(rng.uniform(0, 2 * np.pi, 12))
    rad = rng.uniform(0.8, 2.0, 12)
    verts = np.column_stack([2.5 + rad * np.cos(ang), 2.5 + rad * np.sin(ang)])
    occ = rasterise_polygon(verts, int(5 / res), int(5 / res), res, (0.0, 0.0))
    rows = occ.shape[0]
    poly = MplPath(verts)
    offs = np.linspace(0.0, 1.0, 7)
    ou, ov = np.meshgrid(offs, offs)
    for r, c in np.argwhere(~occ):
        x = (c + ou.ravel()) * res
        y = (rows - 1 - r + ov.ravel()) * res
        assert poly.contains_points(np.column_stack([x, y]), radius=1e-9).all(), (r, c)
    # and it is not trivially conservative: most cells whose centre is inside are free
    rc = np.argwhere(np.ones_like(occ))
    centres = np.column_stack([(rc[:, 1] + 0.5) * res, (rows - 0.5 - rc[:, 0]) * res])
    inside = poly.contains_points(centres).sum()
    assert (~occ).sum() > 0.6 * inside


def test_shared_houseexpo_json_plans_load(shared_data):
    files = sorted((shared_data / "houseexpo/json").glob("*.json"))
    assert len(files) == 4
    for p in files:
        doc = json.loads(p.read_text())
        g = read_houseexpo_json(p, resolution_m=0.1)
        lo, hi = np.min(doc["verts"], axis=0), np.max(doc["verts"], axis=0)
        h, w = (math.ceil((hi[i] - lo[i]) / 0.1 - 1e-9) + 2 for i in (1, 0))
        assert g.shape == (h, w)
        assert g.name == doc["id"]
        assert 0.3 < (~g.occupied).mean() < 0.95, p
        assert g.occupied[0].all() and g.occupied[:, -1].all()
    g = read_houseexpo_json(shared_data / "houseexpo/json/house_expo_room_0000.json")
    assert g.name == "0004d52d1aeeb8ae6de39d6bd993e992"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('{"verts": [[0, 0], [1, 0]', "not valid JSON"),
        ('{"id": "x"}', "required key is missing"),
        ('{"verts": [[0, 0], [1, 0]]}', "at least 3"),
        ('{"verts": [[0, 0], [1, "a"], [1, 1]]}', "list of"),
        ('{"verts": [[0, 0], [1, 0], [1, Infinity]]}', "non-finite"),
    ],
)
def test_houseexpo_json_bad_input(tmp_path, text, match):
    p = tmp_path / "bad.json"
    p.write_text(text)
    with pytest.raises(MapFormatError, match=match) as e:
        read_houseexpo_json(p)
    assert str(p) in str(e.value)


def test_houseexpo_json_bad_parameters(fixtures_dir):
    with pytest.raises(InvalidParameterError):
        read_houseexpo_json(fixtures_dir / "tiny_houseexpo.json", resolution_m=0)
    with pytest.raises(InvalidParameterError, match="margin_cells"):
        read_houseexpo_json(fixtures_dir / "tiny_houseexpo.json", margin_cells=-1)
    with pytest.raises(InvalidParameterError, match="exceeds the limit"):
        read_houseexpo_json(fixtures_dir / "tiny_houseexpo.json", resolution_m=1e-4)


# ------------------------------------------------------------------------------- HouseExpo PNG
def brute_downsample(free: np.ndarray, f: int) -> np.ndarray:
    h, w = free.shape
    out = np.ones((-(-h // f), -(-w // f)), dtype=bool)
    for r in range(out.shape[0]):
        for c in range(out.shape[1]):
            block = free[r * f : (r + 1) * f, c * f : (c + 1) * f]
            full = block.shape == (f, f)
            out[r, c] = not (full and block.all())
    return out


def test_png_downsampling_matches_brute_force_on_synthetic_render(tmp_path):
    canvas = np.full((200, 300), 128, dtype=np.uint8)
    canvas[40:163, 50:241] = 0  # the plan's box (walls / outside polygon)
    canvas[45:158, 55:236] = 255
    canvas[100:103, 55:150] = 0  # an interior wall 3 cm thick
    Image.fromarray(canvas).save(tmp_path / "r.png")
    for res in (0.01, 0.05, 0.1, 0.2):
        g = read_houseexpo_png(tmp_path / "r.png", resolution_m=res)
        f = round(res * 100)
        np.testing.assert_array_equal(g.occupied, brute_downsample(canvas[40:163, 50:241] == 255, f))
        assert g.resolution_m == res and g.origin_xy_m == (0.0, 0.0)


def test_shared_pngs_load(shared_data):
    files = sorted((shared_data / "houseexpo/png").glob("*.png"))
    assert len(files) == 60
    for p in files[:3]:
        g = read_houseexpo_png(p, resolution_m=0.2)
        px = np.asarray(Image.open(p))
        rows, cols = np.flatnonzero((px != 128).any(axis=1)), np.flatnonzero((px != 128).any(axis=0))
        crop = px[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
        assert g.shape == (math.ceil(crop.shape[0] / 20), math.ceil(crop.shape[1] / 20))
        assert 0.2 < (~g.occupied).mean() < 0.95
        # conservative: the free area shrinks, never grows
        assert (~g.occupied).sum() * 400 <= (crop == 255).sum()
        assert g.occupied[0].all() and g.occupied[-1].all()


def test_png_bad_input(tmp_path):
    Image.fromarray(np.full((10, 10), 128, dtype=np.uint8)).save(tmp_path / "pad.png")
    with pytest.raises(MapFormatError, match="only padding"):
        read_houseexpo_png(tmp_path / "pad.png")
    with pytest.raises(InvalidParameterError, match="whole multiple"):
        read_houseexpo_png(tmp_path / "pad.png", resolution_m=0.015)
    with pytest.raises(MapFormatError, match="not found"):
        read_houseexpo_png(tmp_path / "none.png")


# ----------------------------------------------------------------------------------- load_map
def test_load_map_dispatches_by_suffix(shared_data, fixtures_dir, tmp_path):
    home = load_map("home")
    assert home.shape == (40, 40) and home.resolution_m == 0.2
    m = load_map(fixtures_dir / "tiny.map")
    assert m.shape == (5, 7) and m.resolution_m == 1.0
    assert load_map(str(fixtures_dir / "tiny.map"), resolution_m=0.2).resolution_m == 0.2
    assert load_map(fixtures_dir / "tiny_ros.yaml").resolution_m == 0.5
    assert load_map(fixtures_dir / "tiny_houseexpo.json").shape == (22, 42)
    assert load_map(fixtures_dir / "tiny_houseexpo.json", 0.2).shape == (12, 22)
    # a HouseExpo render is recognised by its padding; another image is one cell per pixel
    png = sorted((shared_data / "houseexpo/png").glob("*.png"))[0]
    assert load_map(png, 0.2).shape == read_houseexpo_png(png, 0.2).shape
    Image.fromarray(np.array([[0, 255]], dtype=np.uint8)).save(tmp_path / "p.png")
    g = load_map(tmp_path / "p.png")
    assert g.occupied.tolist() == [[True, False]] and g.resolution_m == 0.05
    assert load_map(shared_data / "ros/nav2_depot/depot.yaml").shape == (307, 604)
    upper = tmp_path / "UP.MAP"
    write_map(upper, m)
    assert load_map(upper).shape == (5, 7)


def test_load_map_errors(tmp_path, fixtures_dir):
    with pytest.raises(InvalidParameterError, match="known suffixes"):
        load_map(tmp_path / "plan.dwg")
    with pytest.raises(MapFormatError, match="file not found"):
        load_map(tmp_path / "gone.map")
    with pytest.raises(InvalidParameterError, match="not a built-in map"):
        load_map("hoem")
    with pytest.raises(InvalidParameterError, match="own resolution"):
        load_map("home", resolution_m=0.1)
    with pytest.raises(InvalidParameterError, match="own resolution"):
        load_map(fixtures_dir / "tiny_ros.yaml", resolution_m=0.1)
    assert load_map("home", resolution_m=0.2).resolution_m == 0.2
    with pytest.raises(InvalidParameterError, match="resolution_m"):
        load_map(fixtures_dir / "tiny.map", resolution_m=-1)
    with pytest.raises(InvalidParameterError, match="built-in name or a file path"):
        load_map(3)
    (tmp_path / "d.map").mkdir()
    with pytest.raises(MapFormatError, match="not a file"):
        load_map(tmp_path / "d.map")


# ------------------------------------------------------------------------------ built-in home
def test_builtin_home_map():
    assert BUILTIN_NAMES == ("home",)
    b = load_builtin("home")
    g = b.grid
    assert g.shape == (40, 40) and g.resolution_m == 0.2 and g.origin_xy_m == (0.0, 0.0) and g.name == "home"
    assert g.occupied[0].all() and g.occupied[-1].all() and g.occupied[:, 0].all() and g.occupied[:, -1].all()
    start = g.check_free(g.world_to_cell(b.start_xy_m), "start")
    goal = g.check_free(g.world_to_cell(b.goal_xy_m), "goal")
    assert b.start_xy_m == (0.5, 0.5) and b.goal_xy_m == (7.5, 7.1)
    cost, path = heap_shortest_path(g.occupied, start, goal)
    assert 45 < cost < 60  # about 10.5 m: the paper's own map gave 55.6 cells (11.12 m)
    rho = g.density(5)
    along = [rho[c] for c in path]
    # the path crosses open areas and dense ones (the narrow corridor and doorways)
    assert min(along) == 0.0 and max(along) >= 0.3


def test_builtin_unknown_name():
    with pytest.raises(InvalidParameterError, match="valid built-in map names: home"):
        load_builtin("office")


def test_builtin_map_file_is_a_valid_movingai_map(tmp_path):
    from importlib import resources

    text = (resources.files("homenav.maps") / "data" / "home.map").read_text()
    assert text.startswith("type octile\nheight 40\nwidth 40\nmap\n")
    assert set(text.split("map\n", 1)[1]) <= set(".@T\n")
    p = Path(tmp_path / "h.map")
    write_map(p, load_builtin("home").grid)
    assert np.array_equal(load_map(p, 0.2).occupied, load_builtin("home").grid.occupied)


@pytest.mark.parametrize("mode", ["1", "P", "RGB", "LA", "I;16"])
def test_read_image_pillow_modes(tmp_path, mode):
    base = Image.fromarray(np.array([[0, 255, 255], [255, 0, 255]], dtype=np.uint8))
    if mode == "I;16":
        im = Image.fromarray(np.asarray(base).astype(np.uint16) * 257)
    else:
        im = base.convert(mode)
    im.save(tmp_path / "m.png")
    assert read_image(tmp_path / "m.png").occupied.tolist() == [[True, False, False], [False, True, False]]


def _png_declaring(width: int, height: int) -> bytes:
    """A PNG whose header declares width x height; it carries no real pixel data."""
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    idat = chunk(b"IDAT", zlib.compress(b"\0"))
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + idat + chunk(b"IEND", b"")


# 8500^2 is above MAX_CELLS but below Pillow's bomb warning; 10^4 squared triggers the warning,
# 10^5 squared Pillow's DecompressionBombError: all three must give the same homenav error
@pytest.mark.parametrize("side", [8500, 10_000, 100_000])
def test_huge_png_header_refused_before_allocating(tmp_path, side):
    import tracemalloc
    import warnings

    from homenav.maps.grid import MAX_CELLS

    assert side * side > MAX_CELLS
    p = tmp_path / "big.png"
    p.write_bytes(_png_declaring(side, side))
    readers = [read_image, read_houseexpo_png, load_map]
    tracemalloc.start()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # Pillow's DecompressionBombWarning must not leak
            for reader in readers:
                with pytest.raises(MapFormatError, match="exceeds the limit") as e:
                    reader(p)
                assert str(e.value).startswith(f"{p}: ") and str(e.value).count("big.png") == 1
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 5_000_000


def test_home_map_page_matches_the_map_and_an_independent_search():
    """docs/home_map.md: its drawing, areas, furniture, doorways and default-query numbers."""
    import re
    from importlib import resources

    doc = (Path(__file__).resolve().parents[1] / "docs" / "home_map.md").read_text()
    flat = " ".join(doc.split())  # prose without its line breaks
    b = load_builtin("home")
    g = b.grid
    text = (resources.files("homenav.maps") / "data" / "home.map").read_text()
    chars = np.array([list(row) for row in text.split("map\n", 1)[1].split()])  # '@' wall, 'T' furniture
    assert chars.shape == (40, 40) and np.array_equal(chars != ".", g.occupied)

    drawn = re.findall(r"^ *(\d+)  ([@.TSG]{40})$", doc, re.M)
    assert [int(r) for r, _ in drawn] == list(range(40))
    picture = np.array([list(row) for _, row in drawn])
    assert np.array_equal(np.where(np.isin(picture, ["S", "G"]), ".", picture), chars)
    start, goal = (tuple(int(v) for v in np.argwhere(picture == m)[0]) for m in "SG")
    assert start == tuple(int(v) for v in g.world_to_cell(b.start_xy_m))
    assert goal == tuple(int(v) for v in g.world_to_cell(b.goal_xy_m))

    rows = [ln.split("|")[1:-1] for ln in doc.splitlines() if re.match(r"\| \w.* \| \d+–\d+, \d+–\d+ \|", ln)]
    assert len(rows) == 5
    boxes = 0
    for area, cells, world, contents in rows:
        r0, r1, c0, c1 = (int(v) for v in re.findall(r"\d+", cells))
        x0, x1, y0, y1 = (float(v) for v in re.findall(r"[\d.]+", world))
        assert (x0, x1) == pytest.approx((c0 * 0.2, (c1 + 1) * 0.2))  # cell edges, y up
        assert (y0, y1) == pytest.approx(((40 - r1 - 1) * 0.2, (40 - r0) * 0.2))
        for m in re.finditer(r"\((\d+)–?(\d+)?, (\d+)–(\d+)(?:; (\d+)–(\d+), (\d+)–(\d+))?\)", contents):
            nums = [int(v) if v else None for v in m.groups()]
            for a, bb, c, d in (nums[:4], nums[4:]):
                if a is None:
                    continue
                bb = a if bb is None else bb
                assert r0 <= a <= bb <= r1 and c0 <= c <= d <= c1, (area, m.group(0))
                box = chars[a:bb + 1, c:d + 1] == "T"
                # the stated box is the cluster's tight bounding box, and no furniture touches it
                assert box.any(1)[[0, -1]].all() and box.any(0)[[0, -1]].all(), (area, m.group(0))
                ring = chars[a - 1:bb + 2, c - 1:d + 2] == "T"
                assert ring.sum() == box.sum(), (area, m.group(0))
                boxes += 1
    assert boxes == 16
    corridor = g.occupied[1:18, 17:20]
    assert not corridor.any() and g.occupied[1:18, 16].sum() >= 12 and g.occupied[1:18, 20].sum() >= 12

    doors = re.findall(r"\((col|row) (\d+), (?:rows|cols) (\d+)–(\d+)(?:: ([\d.]+) m)?", flat)
    assert len(doors) == 6
    for kind, k, a, bb, width in doors:
        k, a, bb = int(k), int(a), int(bb)
        line = g.occupied[k, :] if kind == "row" else g.occupied[:, k]
        assert not line[a:bb + 1].any() and line[a - 1] and line[bb + 1], (kind, k, a, bb)
        assert (bb - a + 1) * 0.2 == pytest.approx(float(width) if width else 0.8)

    cost, path = heap_shortest_path(g.occupied, start, goal)
    straight = math.hypot(goal[0] - start[0], goal[1] - start[1])
    rho = g.density(5)
    m = re.search(r"costs ([\d.]+) cells = ([\d.]+) m against a straight line of ([\d.]+) cells "
                  r"\(path efficiency ([\d.]+)\)", flat)
    assert m, "default-query sentence not found"
    assert float(m.group(1)) == pytest.approx(cost, abs=0.005)
    assert float(m.group(2)) == pytest.approx(cost * 0.2, abs=0.005)
    assert float(m.group(3)) == pytest.approx(straight, abs=0.005)
    assert float(m.group(4)) == pytest.approx(straight / cost, abs=0.005)
    assert min(rho[c] for c in path) == 0.0
    assert re.search(r"ρ up to ([\d.]+)", flat).group(1) == f"{max(rho[c] for c in path):.2f}"
    # the described route: the corridor's mouth, up the corridor to row 13, the corridor-kitchen door
    assert {(18, c) for c in range(17, 20)} & set(path)
    assert min(r for r, c in path if 17 <= c <= 19) == 13
    assert {(r, 20) for r in range(10, 14)} & set(path)
    assert "Row 30 is an open aisle across the whole flat" in flat and not g.occupied[30, 1:-1].any()
