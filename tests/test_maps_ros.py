"""ROS map_server YAML + image: the shared maps, every mode, PGM P2/P5, round trips, bad input."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from homenav.errors import InvalidParameterError, MapFormatError
from homenav.maps import GridMap, read_ros_map, write_ros_map
from homenav.maps.grid import MAX_CELLS
from homenav.maps.ros import read_pgm

# tests/fixtures/tiny_ros.pgm, row 0 first
TINY = np.array(
    [[254, 254, 254, 254, 0], [254, 0, 205, 254, 0], [254, 254, 128, 100, 254], [0, 254, 254, 254, 254]],
    dtype=np.uint8,
)
TINY_OCC = {(0, 4), (1, 1), (1, 4), (3, 0)}
TINY_UNKNOWN = {(1, 2), (2, 2), (2, 3)}  # 205, 128, 100: p between free_thresh and occupied_thresh


def cells(grid: GridMap) -> set[tuple[int, int]]:
    return {(int(r), int(c)) for r, c in np.argwhere(grid.occupied)}


def p5(values: np.ndarray, maxval: int = 255, comment: bool = True) -> bytes:
    h, w = values.shape
    head = b"P5\n" + (b"# CREATOR: test\n" if comment else b"") + f"{w} {h}\n{maxval}\n".encode()
    return head + values.astype(">u2" if maxval > 255 else np.uint8).tobytes()


def make_map(tmp_path: Path, image_bytes: bytes | None = None, image: str | None = "m.pgm", **keys) -> Path:
    """A map yaml in ``tmp_path``; a key given as None is left out."""
    meta = {
        "image": image,
        "resolution": 0.1,
        "origin": "[0.0, 0.0, 0.0]",
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    meta.update(keys)
    if image_bytes is not None:
        (tmp_path / (image or "m.pgm")).write_bytes(image_bytes)
    y = tmp_path / "m.yaml"
    y.write_text("".join(f"{k}: {v}\n" for k, v in meta.items() if v is not None))
    return y


# ------------------------------------------------------------------------------- shared maps
@pytest.mark.parametrize(
    ("yaml_name", "shape", "origin", "res"),
    [
        ("turtlebot3_world/map.yaml", (384, 384), (-10.0, -10.0), 0.05),
        ("aws_small_house/map.yaml", (500, 500), (-12.5, -12.5), 0.05),
        ("nav2_depot/depot.yaml", (307, 604), (0.0, 0.0), 0.05),
        ("willow_garage/willow-2010-02-18-0.10.yaml", (608, 566), (0.0, 0.0), 0.1),
    ],
)
def test_shared_ros_maps_load_with_sane_ratios(shared_data, yaml_name, shape, origin, res):
    path = shared_data / "ros" / yaml_name
    safe = read_ros_map(path)
    optimistic = read_ros_map(path, unknown="free")
    assert safe.shape == optimistic.shape == shape
    assert safe.origin_xy_m == origin and safe.resolution_m == res
    walls = optimistic.occupied.mean()
    assert 0.001 < walls < 0.2, walls  # walls are thin lines
    assert (safe.occupied | ~optimistic.occupied).all()  # unknown=occupied only adds cells
    assert (~safe.occupied).sum() > 2000  # a real free area remains
    # independent check of the trinary rule on the raw pixels
    px = np.asarray(Image.open(path.with_suffix(".pgm"))).astype(float)
    p = (255 - px) / 255
    np.testing.assert_array_equal(optimistic.occupied, p > 0.65)
    np.testing.assert_array_equal(safe.occupied, ~(p < read_free_thresh(path)))


def read_free_thresh(path: Path) -> float:
    import yaml

    return float(yaml.safe_load(path.read_text())["free_thresh"])


def test_shared_ros_map_round_trip(shared_data, tmp_path):
    g = read_ros_map(shared_data / "ros/turtlebot3_world/map.yaml")
    write_ros_map(tmp_path / "out.yaml", g)
    back = read_ros_map(tmp_path / "out.yaml")
    np.testing.assert_array_equal(back.occupied, g.occupied)
    assert back.resolution_m == g.resolution_m and back.origin_xy_m == g.origin_xy_m


# ---------------------------------------------------------------------------------- fixture
def test_fixture_trinary_p2_with_comments(fixtures_dir):
    np.testing.assert_array_equal(read_pgm(fixtures_dir / "tiny_ros.pgm"), TINY)
    safe = read_ros_map(fixtures_dir / "tiny_ros.yaml")
    assert safe.shape == (4, 5) and safe.resolution_m == 0.5 and safe.origin_xy_m == (-1.0, 2.0)
    assert cells(safe) == TINY_OCC | TINY_UNKNOWN
    assert cells(read_ros_map(fixtures_dir / "tiny_ros.yaml", unknown="free")) == TINY_OCC
    # image row 0 is the top: cell (0, 0) centre is at the top-left, origin is the lower-left corner
    np.testing.assert_allclose(safe.cell_to_world((0, 0)), (-0.75, 3.75))
    np.testing.assert_allclose(safe.cell_to_world((3, 0)), (-0.75, 2.25))


def test_p5_png_and_p2_agree(tmp_path, fixtures_dir):
    ref = read_ros_map(fixtures_dir / "tiny_ros.yaml", unknown="free")
    a = read_ros_map(make_map(tmp_path, p5(TINY)), unknown="free")
    Image.fromarray(TINY).save(tmp_path / "m.png")
    b = read_ros_map(make_map(tmp_path, image="m.png"), unknown="free")
    rgb = np.repeat(TINY[..., None], 3, axis=2)
    Image.fromarray(rgb).save(tmp_path / "c.png")
    c = read_ros_map(make_map(tmp_path, image="c.png"), unknown="free")
    for g in (a, b, c):
        np.testing.assert_array_equal(g.occupied, ref.occupied)


def test_p5_16_bit_and_low_maxval(tmp_path):
    vals16 = (TINY.astype(np.int64) * 257).astype(np.uint16)
    np.testing.assert_allclose(read_pgm_bytes(tmp_path, p5(vals16, 65535)), TINY, atol=1e-9)
    low = np.array([[0, 1], [2, 3]])
    np.testing.assert_allclose(read_pgm_bytes(tmp_path, p5(low, 3)), low * 85.0)


def read_pgm_bytes(tmp_path: Path, data: bytes) -> np.ndarray:
    p = tmp_path / "x.pgm"
    p.write_bytes(data)
    return read_pgm(p)


def test_negate(tmp_path):
    g = read_ros_map(make_map(tmp_path, p5(TINY), negate=1), unknown="free")
    # negate: p = v / 255, so 254 and 205 (p 0.80) are occupied, 0 free, 128 and 100 unknown
    expect = {(r, c) for r in range(4) for c in range(5) if TINY[r, c] in (254, 205)}
    assert cells(g) == expect
    assert cells(read_ros_map(make_map(tmp_path, p5(TINY), negate=1))) == expect | {(2, 2), (2, 3)}


def test_thresholds_decide(tmp_path):
    # p(128) = 0.498, p(100) = 0.608: occupied once occupied_thresh drops below them
    g = read_ros_map(make_map(tmp_path, p5(TINY), occupied_thresh=0.45), unknown="free")
    assert cells(g) == TINY_OCC | {(2, 2), (2, 3)}
    g = read_ros_map(make_map(tmp_path, p5(TINY), free_thresh=0.55), unknown="occupied")
    assert cells(g) == TINY_OCC | {(2, 3)}


def test_scale_mode_alpha_zero_is_unknown(tmp_path):
    rgba = np.zeros((4, 5, 4), dtype=np.uint8)
    rgba[..., :3] = TINY[..., None]
    rgba[..., 3] = 255
    rgba[0, 0, 3] = 0  # transparent but white
    Image.fromarray(rgba, "RGBA").save(tmp_path / "a.png")
    y = make_map(tmp_path, image="a.png", mode="scale")
    assert cells(read_ros_map(y, unknown="free")) == TINY_OCC
    # 205 lies just above free_thresh: Nav2's scale mode grades it rint(0.02) = 0, free
    assert cells(read_ros_map(y)) == TINY_OCC | (TINY_UNKNOWN - {(1, 2)}) | {(0, 0)}
    # trinary averages alpha in, as Nav2 (Humble) and ROS 1 do: the opaque 205 becomes
    # (3 * 205 + 255) / 4 = 217.5 (free); the transparent white (3 * 254 + 0) / 4 = 190.5 (unknown)
    y = make_map(tmp_path, image="a.png", mode="trinary")
    assert cells(read_ros_map(y)) == TINY_OCC | (TINY_UNKNOWN - {(1, 2)}) | {(0, 0)}


def test_raw_mode(tmp_path):
    raw = np.array([[0, 19, 50, 66, 100, 255]], dtype=np.uint8)
    y = make_map(tmp_path, p5(raw), mode="raw")
    assert cells(read_ros_map(y, unknown="free")) == {(0, 3), (0, 4)}
    assert cells(read_ros_map(y)) == {(0, 2), (0, 3), (0, 4), (0, 5)}


def test_yaw_refused_or_ignored_with_warning(tmp_path):
    y = make_map(tmp_path, p5(TINY), origin="[1.0, 2.0, 0.5]")
    with pytest.raises(MapFormatError, match="yaw") as e:
        read_ros_map(y)
    assert e.value.key == "origin"
    with pytest.warns(UserWarning, match="yaw"):
        g = read_ros_map(y, ignore_yaw=True)
    assert g.origin_xy_m == (1.0, 2.0)


def test_two_element_origin_and_defaults(tmp_path):
    y = make_map(tmp_path, p5(TINY), origin="[0.5, 0.5]", negate=None, occupied_thresh=None, free_thresh=None)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        g = read_ros_map(y, unknown="free")
    assert g.origin_xy_m == (0.5, 0.5) and cells(g) == TINY_OCC


# ------------------------------------------------------------------------------- round trips
def test_write_read_round_trip_random(tmp_path):
    rng = np.random.default_rng(7)
    for i in range(5):
        occ = rng.random((rng.integers(1, 30), rng.integers(1, 30))) < 0.3
        g = GridMap(occ, 0.05 * (i + 1), (rng.normal() * 10, rng.normal() * 10), "r")
        write_ros_map(tmp_path / f"r{i}.yaml", g)
        back = read_ros_map(tmp_path / f"r{i}.yaml", unknown="free")
        np.testing.assert_array_equal(back.occupied, occ)
        assert back.resolution_m == g.resolution_m and back.origin_xy_m == g.origin_xy_m
        assert (tmp_path / f"r{i}.pgm").is_file()


def test_write_custom_image_name(tmp_path):
    g = GridMap(np.eye(3, dtype=bool), 0.1)
    write_ros_map(tmp_path / "a.yaml", g, image_name="pic.pgm")
    assert "image: pic.pgm" in (tmp_path / "a.yaml").read_text()
    np.testing.assert_array_equal(read_ros_map(tmp_path / "a.yaml").occupied, g.occupied)
    with pytest.raises(InvalidParameterError, match="plain file name"):
        write_ros_map(tmp_path / "b.yaml", g, image_name="../x.pgm")


def test_write_both_files_or_neither(tmp_path, monkeypatch):
    g = GridMap(np.eye(3, dtype=bool), 0.1)
    real_replace = os.replace
    calls = []

    def flaky(src, dst):
        calls.append(dst)
        if str(dst).endswith(".yaml"):
            raise OSError("disk full")
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", flaky)
    with pytest.raises(OSError, match="disk full"):
        write_ros_map(tmp_path / "m.yaml", g)
    assert len(calls) == 2
    assert list(tmp_path.iterdir()) == []  # no image, no yaml, no temporary left


# ---------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("key", ["image", "resolution", "origin"])
def test_yaml_missing_key(tmp_path, key):
    y = make_map(tmp_path, p5(TINY), **{key: None}) if key != "image" else make_map(tmp_path, image=None)
    with pytest.raises(MapFormatError, match="required key is missing") as e:
        read_ros_map(y)
    assert e.value.key == key and str(y) in str(e.value)


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("resolution", "-0.1", "> 0"),
        ("resolution", "abc", "finite number"),
        ("resolution", ".nan", "finite number"),
        ("origin", "[0.0]", r"\[x, y, yaw\]"),
        ("origin", "[0, a, 0]", r"\[x, y, yaw\]"),
        ("negate", "2", "0 or 1"),
        ("occupied_thresh", "1.5", r"in \[0, 1\]"),
        ("free_thresh", "0.9", "above occupied_thresh"),
        ("mode", "fancy", "trinary, scale, raw"),
        ("image", "[1, 2]", "file name"),
    ],
)
def test_yaml_bad_value(tmp_path, key, value, match):
    y = make_map(tmp_path, p5(TINY), **{key: value})
    with pytest.raises(MapFormatError, match=match) as e:
        read_ros_map(y)
    assert e.value.key == key


def test_yaml_missing_image(tmp_path):
    y = make_map(tmp_path, None, image="gone.pgm")
    with pytest.raises(MapFormatError, match="image file not found") as e:
        read_ros_map(y)
    assert e.value.key == "image"


def test_yaml_syntax_error_names_line(tmp_path):
    y = tmp_path / "s.yaml"
    y.write_text("image: a.pgm\nresolution: [0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(MapFormatError, match="not valid YAML") as e:
        read_ros_map(y)
    assert e.value.line is not None


def test_yaml_not_a_mapping_and_missing_file(tmp_path):
    y = tmp_path / "l.yaml"
    y.write_text("- 1\n- 2\n")
    with pytest.raises(MapFormatError, match="YAML mapping"):
        read_ros_map(y)
    with pytest.raises(MapFormatError, match="file not found"):
        read_ros_map(tmp_path / "none.yaml")
    with pytest.raises(InvalidParameterError, match="unknown must be"):
        read_ros_map(y, unknown="maybe")


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"P5\n5 4\n255\n" + bytes(7), "truncated"),
        (b"P5\n# only a comment\n", "malformed PGM header"),
        (b"P5\n100000 100000\n255\n", "exceeds the limit"),
        (b"P5\n0 4\n255\n", "must be positive"),
        (b"P5\n2 1\n70000\n\x00\x00", "maxval"),
        (b"P2\n2 2\n255\n1 2 3\n", "P2 raster has 3 values"),
        (b"P2\n2 1\n10\n1 11\n", "exceeds maxval"),
        (b"P2\n2 1\n255\n1 x\n", "non-integer"),
        (b"not an image at all", "cannot read image"),
    ],
)
def test_bad_image(tmp_path, data, match):
    assert 100000 * 100000 > MAX_CELLS
    y = make_map(tmp_path, data)
    with pytest.raises(MapFormatError, match=match) as e:
        read_ros_map(y)
    assert "m.pgm" in str(e.value)
