"""ROS-exact maps: the unknown mask, Nav2's map_io pixel rule, round trips, ``--unknown``.

The oracle below is written from the rule of Nav2's ``loadMapFromFile`` (nav2_map_server map_io,
Humble: channel mean with alpha averaged in for trinary, strict thresholds; raw = the grey value in
percent, negate ignored), in plain numpy on pixels decoded by Pillow, not by homenav. It returns
Nav2's OccupancyGrid values: 0 free, 100 occupied, -1 unknown (and 1..99 graded in scale/raw).
A second oracle follows the newer Jazzy+ loader for grey images (float32, inclusive thresholds):
on the shared maps both must agree, as the reader's module doc says.
"""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from homenav.cli import main
from homenav.errors import InvalidParameterError, MapFormatError, ScenarioError
from homenav.maps import GridMap, load_map, read_ros_map, write_ros_map
from homenav.rosbag import occupancy_grid_data

#: every ROS map of the shared data (SOURCES.md); the glob test below catches additions
SHARED_ROS_MAPS = (
    "turtlebot3_world/map.yaml",
    "aws_small_house/map.yaml",
    "nav2_depot/depot.yaml",
    "willow_garage/willow-2010-02-18-0.10.yaml",
)


# ----------------------------------------------------------------------------------- oracles
def nav2_values(yaml_path: Path) -> np.ndarray:
    """Nav2 (Humble) OccupancyGrid values per pixel, image row 0 first (int16)."""
    meta = yaml.safe_load(Path(yaml_path).read_text())
    img = Image.open(Path(yaml_path).parent / meta["image"])
    mode = meta.get("mode", "trinary")
    negate = bool(int(meta.get("negate", 0)))
    ot, ft = float(meta["occupied_thresh"]), float(meta["free_thresh"])
    has_alpha = img.mode in ("RGBA", "LA") or (img.mode == "P" and "transparency" in img.info)
    rgba = np.asarray(img.convert("RGBA"), dtype=np.int64)
    channels = [rgba[..., 0], rgba[..., 1], rgba[..., 2]]  # grey images: R = G = B = grey
    if mode == "trinary" and has_alpha:
        channels.append(rgba[..., 3])
    shade = sum(channels) / len(channels) / 255.0
    out = np.empty(shade.shape, dtype=np.int16)
    if mode == "raw":
        pct = np.floor(shade * 255.0 + 0.5)
        out[:] = np.where(pct <= 100, pct, -1)
        return out
    occ = shade if negate else 1.0 - shade
    out[:] = -1
    if mode == "scale":
        graded = np.rint((occ - ft) / (ot - ft) * 100.0)
        out[:] = np.clip(graded, 0, 100)
    out[occ > ot] = 100
    out[occ < ft] = 0
    if mode == "scale" and has_alpha:
        out[rgba[..., 3] != 255] = -1
    return out


def nav2_jazzy_classes_grey(yaml_path: Path) -> np.ndarray:
    """Classes by the Jazzy+ loader for an 8-bit grey image without alpha (float32, >= and <=)."""
    meta = yaml.safe_load(Path(yaml_path).read_text())
    v = np.asarray(Image.open(Path(yaml_path).parent / meta["image"]))
    assert v.ndim == 2 and v.dtype == np.uint8
    n = v.astype(np.float32) / np.float32(255.0)
    if not int(meta.get("negate", 0)):
        n = np.float32(1.0) - n
    out = np.full(v.shape, -1, dtype=np.int16)
    out[n >= meta["occupied_thresh"]] = 100
    out[n <= meta["free_thresh"]] = 0
    return out


def classes_of_values(values: np.ndarray, meta: dict) -> np.ndarray:
    """Nav2's values as three classes (-1 unknown, 0 free, 1 occupied): graded scale values are
    unknown; graded raw values as map_saver's trinary rule (<= rint(100 ft) free, >= rint(100 ot))."""
    out = np.full(values.shape, -1, dtype=np.int8)
    if meta.get("mode", "trinary") == "raw":
        ok = (values >= 0) & (values <= 100)
        out[ok & (values >= round(100 * meta["occupied_thresh"]))] = 1
        out[ok & (values <= round(100 * meta["free_thresh"]))] = 0
        return out
    out[values == 100] = 1
    out[values == 0] = 0
    return out


def counts(classes: np.ndarray) -> dict[str, int]:
    return {"free": int((classes == 0).sum()), "occupied": int((classes == 1).sum()),
            "unknown": int((classes == -1).sum())}


def classes(grid: GridMap) -> np.ndarray:
    return grid.cell_classes()


def make_map(tmp_path: Path, image: str, **keys) -> Path:
    meta = {"image": image, "resolution": 0.1, "origin": "[0.0, 0.0, 0.0]", "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196, **keys}
    y = tmp_path / f"{Path(image).stem}.yaml"
    y.write_text("".join(f"{k}: {v}\n" for k, v in meta.items()))
    return y


def grey_pgm(path: Path, values) -> None:
    a = np.asarray(values, dtype=np.uint8)
    path.write_bytes(f"P5\n{a.shape[1]} {a.shape[0]}\n255\n".encode() + a.tobytes())


# --------------------------------------------------------------------------- the shared maps
def check_shared_map(yaml_path: Path, tmp_path: Path) -> dict[str, int]:
    meta = yaml.safe_load(yaml_path.read_text())
    want = classes_of_values(nav2_values(yaml_path), meta)
    safe = read_ros_map(yaml_path)
    free = read_ros_map(yaml_path, unknown="free")
    for g in (safe, free):
        np.testing.assert_array_equal(classes(g), want, err_msg=str(yaml_path))
    # the unknown choice acts on ``occupied`` only
    np.testing.assert_array_equal(safe.occupied, want != 0)
    np.testing.assert_array_equal(free.occupied, want == 1)
    if meta.get("mode", "trinary") == "trinary" and Image.open(yaml_path.parent / meta["image"]).mode == "L":
        jazzy = classes_of_values(nav2_jazzy_classes_grey(yaml_path), meta)
        np.testing.assert_array_equal(jazzy, want)
    # read -> write -> read keeps every class, for homenav and for Nav2's rule on the new file
    for i, g in enumerate((safe, free)):
        out = tmp_path / f"{yaml_path.stem}-{i}.yaml"
        write_ros_map(out, g)
        np.testing.assert_array_equal(classes(read_ros_map(out, unknown=("occupied", "free")[i])), want)
        written = classes_of_values(nav2_values(out), yaml.safe_load(out.read_text()))
        np.testing.assert_array_equal(written, want)
        px = np.asarray(Image.open(out.with_suffix(".pgm")))
        np.testing.assert_array_equal(px, np.select([want == 1, want == 0], [0, 254], 205))
    return counts(want)


@pytest.mark.parametrize("name", SHARED_ROS_MAPS)
def test_shared_map_classes_match_nav2_and_round_trip(shared_data, tmp_path, name):
    c = check_shared_map(shared_data / "ros" / name, tmp_path)
    assert c["free"] > 2000 and c["occupied"] > 100  # a real map, not an empty oracle


def test_every_shared_ros_map_is_checked(shared_data, tmp_path):
    found = sorted(str(p.relative_to(shared_data / "ros")) for p in (shared_data / "ros").glob("*/*.y*ml"))
    assert set(SHARED_ROS_MAPS) <= set(found)
    for name in sorted(set(found) - set(SHARED_ROS_MAPS)):  # maps added later are checked too
        check_shared_map(shared_data / "ros" / name, tmp_path)


def test_turtlebot3_rewrite_keeps_its_795_walls(shared_data, tmp_path):
    # the measurement: a rewrite used to turn unknown into walls (139,517 occupied)
    g = read_ros_map(shared_data / "ros/turtlebot3_world/map.yaml")
    write_ros_map(tmp_path / "tb3.yaml", g)
    assert counts(classes_of_values(nav2_values(tmp_path / "tb3.yaml"), {}))["occupied"] == 795


# ------------------------------------------------------------------------- synthetic cases
RAW = [[0, 19, 20, 21, 50, 64, 65, 66, 100, 101, 205, 255]]
#             free free free unk unk unk occ occ occ unk unk unk  (thresholds 0.196 -> 20, 0.65 -> 65)
RAW_CLASSES = [[0, 0, 0, -1, -1, -1, 1, 1, 1, -1, -1, -1]]


@pytest.mark.parametrize("negate", [0, 1])
def test_raw_mode_ignores_negate(tmp_path, negate):
    grey_pgm(tmp_path / "raw.pgm", RAW)
    y = make_map(tmp_path, "raw.pgm", mode="raw", negate=negate)
    assert classes(read_ros_map(y)).tolist() == RAW_CLASSES
    assert classes_of_values(nav2_values(y), {"mode": "raw", "occupied_thresh": 0.65,
                                              "free_thresh": 0.196}).tolist() == RAW_CLASSES
    assert read_ros_map(y, unknown="free").occupied.tolist() == [[c == 1 for c in RAW_CLASSES[0]]]


def test_raw_mode_colour_image_uses_the_colour_mean(tmp_path):
    rgb = np.zeros((1, 3, 3), dtype=np.uint8)
    rgb[0, 0] = (0, 0, 1)  # mean 1/3 -> 0: free
    rgb[0, 1] = (100, 100, 101)  # mean 100.33 -> 100: occupied
    rgb[0, 2] = (100, 101, 101)  # mean 100.67 -> 101: unknown
    Image.fromarray(rgb).save(tmp_path / "rgb.png")
    y = make_map(tmp_path, "rgb.png", mode="raw")
    assert classes(read_ros_map(y)).tolist() == [[0, 1, -1]]


def rgba_cases() -> np.ndarray:
    px = [
        (205, 205, 205, 255),  # opaque 205: (3 * 205 + 255) / 4 = 217.5, occ 0.147 -> free
        (254, 254, 254, 0),  # transparent white: 190.5, occ 0.253 -> unknown
        (0, 0, 0, 0),  # transparent black: occ 1 -> occupied
        (255, 255, 255, 128),  # half transparent white: occ 0.125 -> free
        (0, 0, 0, 255),  # opaque black: 63.75, occ 0.75 -> occupied
        (60, 60, 60, 255),  # 108.75, occ 0.574 -> unknown (the grey alone, 0.765, is occupied)
        (254, 254, 254, 255),  # free
    ]
    return np.array([px], dtype=np.uint8)


def test_trinary_averages_alpha_in(tmp_path):
    Image.fromarray(rgba_cases(), "RGBA").save(tmp_path / "a.png")
    y = make_map(tmp_path, "a.png")
    want = [[0, -1, 1, 0, 1, -1, 0]]
    assert classes(read_ros_map(y)).tolist() == want
    assert classes_of_values(nav2_values(y), {}).tolist() == want
    # without an alpha channel the same colours are read as grey alone
    Image.fromarray(rgba_cases()[..., :3], "RGB").save(tmp_path / "c.png")
    assert classes(read_ros_map(make_map(tmp_path, "c.png"))).tolist() == [[-1, 0, 1, 0, 1, 1, 0]]


def test_grey_alpha_counts_the_grey_three_times(tmp_path):
    la = np.array([[(205, 255), (100, 255), (254, 0), (0, 0)]], dtype=np.uint8)
    Image.fromarray(la, "LA").save(tmp_path / "la.png")
    y = make_map(tmp_path, "la.png")
    # (3 * 205 + 255) / 4 = 217.5 free; (300 + 255) / 4 = 138.75 unknown; 190.5 unknown; 0 occupied
    assert classes(read_ros_map(y)).tolist() == [[0, -1, -1, 1]]
    assert classes_of_values(nav2_values(y), {}).tolist() == [[0, -1, -1, 1]]


def test_palette_alpha_only_with_a_transparent_entry(tmp_path):
    idx = np.array([[0, 1, 2]], dtype=np.uint8)
    pal = [205, 205, 205, 0, 0, 0, 254, 254, 254] + [0] * (256 * 3 - 9)
    im = Image.fromarray(idx, "P")
    im.putpalette(pal)
    im.save(tmp_path / "p.png")
    assert classes(read_ros_map(make_map(tmp_path, "p.png"))).tolist() == [[-1, 1, 0]]  # no alpha
    im.save(tmp_path / "pt.png", transparency=2)  # entry 2 (white) transparent: 190.5 -> unknown
    want = [[0, 1, -1]]  # 205 opaque: 217.5 -> free
    y = make_map(tmp_path, "pt.png")
    assert classes(read_ros_map(y)).tolist() == want
    assert classes_of_values(nav2_values(y), {}).tolist() == want


def test_scale_mode(tmp_path):
    rgba = np.zeros((1, 6, 4), dtype=np.uint8)
    rgba[0, :, :3] = np.array([254, 0, 128, 254, 0, 205])[:, None]
    rgba[0, :, 3] = [255, 255, 255, 254, 0, 255]  # any alpha below 255 is unknown (Nav2)
    Image.fromarray(rgba, "RGBA").save(tmp_path / "s.png")
    y = make_map(tmp_path, "s.png", mode="scale")
    # 128: graded 67, unknown here; 205: occ 0.196078 just above free_thresh, graded rint(0.02) = 0: free
    assert nav2_values(y).tolist() == [[0, 100, 67, -1, -1, 0]]
    want = [[0, 1, -1, -1, -1, 0]]
    assert classes(read_ros_map(y)).tolist() == want
    assert classes_of_values(nav2_values(y), {"mode": "scale"}).tolist() == want
    # a graded value that rounds to 100 is occupied: with occupied_thresh 0.648, pixel 90 (occ
    # 0.64706) grades rint(99.79) = 100, pixel 92 (occ 0.63922) rint(98.06) = 98
    grey_pgm(tmp_path / "top.pgm", [[90, 92]])
    top = make_map(tmp_path, "top.pgm", mode="scale", occupied_thresh=0.648)
    assert nav2_values(top).tolist() == [[100, 98]]
    assert classes(read_ros_map(top)).tolist() == [[1, -1]]
    negated = make_map(tmp_path, "s.png", mode="scale", negate=1)
    assert classes(read_ros_map(negated)).tolist() == [[1, 0, -1, -1, -1, 1]]


# ----------------------------------------------------------------------- the grid's mask
def test_unknown_mask_is_read_only_optional_and_checked():
    occ = np.array([[True, False], [False, False]])
    unk = np.array([[True, False], [False, True]])
    g = GridMap(occ, 0.5, unknown=unk)
    assert g.has_unknown and not g.unknown.flags.writeable
    unk[0, 0] = False  # a copy was stored
    assert g.unknown[0, 0]
    assert GridMap(occ).unknown is None and not GridMap(occ).has_unknown
    assert GridMap(occ, unknown=np.zeros((2, 2), dtype=bool)).unknown is None  # all known
    with pytest.raises(InvalidParameterError, match="shape"):
        GridMap(occ, unknown=np.zeros((2, 3), dtype=bool))
    with pytest.raises(InvalidParameterError, match="bool"):
        GridMap(occ, unknown=np.zeros((2, 2)))
    assert g.cell_classes().tolist() == [[-1, 0], [0, -1]]


def test_derived_grids_keep_unknown_only_where_occupancy_is_unchanged():
    occ = np.zeros((9, 9), dtype=bool)
    occ[4, 4] = True
    unk = np.zeros_like(occ)
    unk[4, 5] = unk[1, 1] = True  # next to the wall, and away from it (an unknown="free" reading)
    g = GridMap(occ, 1.0, unknown=unk)
    inf = g.inflated(0.9)
    assert inf.occupied[4, 5] and not inf.unknown[4, 5]  # blocked by the inflation: decided
    assert inf.unknown[1, 1] and not inf.occupied[1, 1] and inf.unknown.sum() == 1
    # unknown read as occupied: inflation leaves those cells occupied, so they stay unknown
    safe = GridMap(occ | unk, 1.0, unknown=unk).inflated(0.9)
    np.testing.assert_array_equal(safe.unknown, unk)
    assert g.inflated(0.0) is g
    w = g.with_occupied(occ | unk)
    assert w.unknown is None  # both unknown cells became occupied
    assert g.with_occupied(np.zeros((3, 3), dtype=bool)).unknown is None  # another shape: dropped
    assert GridMap(occ).with_occupied(occ).unknown is None


def test_pickle_keeps_the_mask_read_only():
    occ = np.eye(3, dtype=bool)
    g = GridMap(occ, 0.1, (1.0, 2.0), "p", unknown=~occ)
    h = pickle.loads(pickle.dumps(g))
    np.testing.assert_array_equal(h.unknown, g.unknown)
    np.testing.assert_array_equal(h.occupied, g.occupied)
    assert not h.unknown.flags.writeable and not h.occupied.flags.writeable
    assert h.name == "p" and h.origin_xy_m == (1.0, 2.0)
    assert g == g and g != h and hash(g) == hash(g)  # identity equality, as before
    plain = pickle.loads(pickle.dumps(GridMap(occ)))
    assert plain.unknown is None


def test_bag_data_and_written_pgm_carry_unknown(tmp_path):
    occ = np.array([[True, False, False]])
    unk = np.array([[False, False, True]])
    g = GridMap(occ, 0.5, unknown=unk)
    assert occupancy_grid_data(g).tolist() == [100, 0, -1]
    write_ros_map(tmp_path / "w.yaml", g)
    assert np.asarray(Image.open(tmp_path / "w.pgm")).tolist() == [[0, 254, 205]]
    back = read_ros_map(tmp_path / "w.yaml", unknown="free")
    assert back.occupied.tolist() == [[True, False, False]] and back.unknown.tolist() == unk.tolist()


# ---------------------------------------------------------------------- --unknown, files
def corridor_map(tmp_path: Path) -> Path:
    """A 3 x 7 ROS map whose only way from left to right crosses an unknown column."""
    px = np.full((3, 7), 254, dtype=np.uint8)
    px[0, :] = px[2, :] = 0
    px[1, 3] = 205
    grey_pgm(tmp_path / "corr.pgm", px)
    return make_map(tmp_path, "corr.pgm", resolution=0.5)


def test_load_map_unknown_choice(tmp_path):
    y = corridor_map(tmp_path)
    assert load_map(y).occupied[1, 3] and not load_map(y, unknown="free").occupied[1, 3]
    assert load_map(y, unknown="free").unknown[1, 3]
    with pytest.raises(InvalidParameterError, match="unknown must be free or occupied, got 'maybe'"):
        load_map(y, unknown="maybe")


@pytest.mark.parametrize("command", ["plan", "navigate"])
@pytest.mark.parametrize("value", ["maybe", "", "FREE", "unknown"])
def test_cli_unknown_other_values_refused_in_one_line(tmp_path, capsys, command, value):
    y = corridor_map(tmp_path)
    code = main([command, "--map", str(y), "--unknown", value])
    err = capsys.readouterr().err.strip()
    assert code != 0
    assert err == f"homenav: error: --unknown must be free or occupied, got {value!r}"


def test_cli_plan_unknown_free_opens_the_corridor(tmp_path, capsys):
    import json

    y = corridor_map(tmp_path)
    argv = ["plan", "--map", str(y), "--start", "0,1", "--goal", "6,1", "--json"]
    assert main([*argv, "--unknown", "free"]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[0])["found"] is True
    main(argv)  # default: unknown is occupied, the corridor is shut
    out = capsys.readouterr()
    assert '"found": true' not in out.out


def test_cli_navigate_unknown_reaches_the_scenario(tmp_path):
    from homenav.cli import navigate

    y = corridor_map(tmp_path)
    args = navigate.add_parser(__import__("argparse").ArgumentParser().add_subparsers()).parse_args(
        ["--map", str(y), "--unknown", "free", "--start", "0.25,0.75", "--goal", "3.25,0.75"])
    base, _ = navigate.build_scenarios(args)
    assert base.unknown == "free" and not base.load_grid().occupied[1, 3]


def test_scenario_file_unknown_key(tmp_path):
    from homenav.sim import Scenario, load_scenario, scenario_to_dict

    y = corridor_map(tmp_path)
    f = tmp_path / "s.yaml"
    f.write_text(f"map: {y}\nstart: [0.25, 0.75]\ngoal: [3.25, 0.75]\nunknown: free\n")
    s = load_scenario(f)
    assert s.unknown == "free" and not s.load_grid().occupied[1, 3]
    assert scenario_to_dict(s)["unknown"] == "free"
    assert "unknown" not in scenario_to_dict(Scenario())  # default records unchanged
    assert Scenario().unknown == "occupied"
    for bad in ("maybe", "3", "[free]", "yes"):
        f.write_text(f"map: {y}\nunknown: {bad}\n")
        with pytest.raises(MapFormatError) as e:
            load_scenario(f)
        assert e.value.key == "unknown" and "must be free or occupied" in str(e.value)
        assert "\n" not in str(e.value)
    with pytest.raises(ScenarioError, match="unknown must be free or occupied"):
        Scenario(unknown="maybe")


def test_scenario_file_bad_unknown_through_the_cli(tmp_path, capsys):
    y = corridor_map(tmp_path)
    f = tmp_path / "s.yaml"
    f.write_text(f"map: {y}\nunknown: maybe\n")
    code = main(["navigate", "--scenario", str(f)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1
    assert "unknown" in err[0] and "must be free or occupied, got 'maybe'" in err[0]
