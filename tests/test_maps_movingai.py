"""Moving AI .map / .scen: every shared file, fixtures, round trips, and each malformed-input case."""

from __future__ import annotations

import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import MapFormatError
from homenav.maps import GridMap, read_map, read_scen, scen_map_path, write_map, write_scen
from homenav.maps.grid import MAX_CELLS
from homenav.maps.movingai import TOL_MOVINGAI, format_map
from search_helpers import heap_shortest_path


def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    p = tmp_path / name
    p.write_bytes(text.encode() if isinstance(text, str) else text)
    return p


# ------------------------------------------------------------------------------ shared files
def test_every_shared_map_loads_with_its_declared_shape(shared_data):
    maps = sorted((shared_data / "movingai").rglob("*.map"))
    assert len(maps) == 14
    for p in maps:
        head = p.read_text().splitlines()[:3]
        h, w = int(head[1].split()[1]), int(head[2].split()[1])
        g = read_map(p)
        assert g.shape == (h, w), p
        assert g.name == p.stem
        assert 0.0 < g.occupied.mean() < 1.0, p
        # the file's own characters, independently classified
        body = p.read_text().splitlines()[4 : 4 + h]
        assert g.occupied[h // 2].tolist() == [ch not in ".GS" for ch in body[h // 2]], p


def test_every_shared_scen_parses_and_references_its_map(shared_data):
    scens = sorted((shared_data / "movingai").rglob("*.scen"))
    assert len(scens) == 14
    for p in scens:
        qs = read_scen(p)
        assert len(qs) > 100, p
        map_path = scen_map_path(p, qs)
        g = read_map(map_path)
        for q in qs:
            assert (q.map_width, q.map_height) == (g.cols, g.rows), p
            assert q.start_cell == (q.start_xy[1], q.start_xy[0])
            assert not g.occupied[q.start_cell] and not g.occupied[q.goal_cell], (p, q.line)
            assert q.bucket == math.floor(q.optimal_length / 4) or q.dialect == "hog2", (p, q.line)


def test_scen_dialects_and_tolerances(shared_data):
    m = read_scen(shared_data / "movingai/room/8room_000.map.scen")
    h = read_scen(shared_data / "movingai/room/16room_000.map.scen")
    assert {q.dialect for q in m} == {"movingai"} and {q.tolerance for q in m} == {TOL_MOVINGAI}
    assert {q.dialect for q in h} == {"hog2"}
    assert all(q.tolerance >= 5e-3 and q.tolerance >= 1e-5 * q.optimal_length for q in h)
    assert h[0].map_name == "maps/rooms/16room_000.map" and h[0].map_basename == "16room_000.map"
    f = h[0]
    assert (f.bucket, f.start_xy, f.goal_xy, f.optimal_length) == (1, (297, 4), (293, 3), 4.41421)


def test_shared_scen_lengths_match_an_oracle_within_tolerance(shared_data):
    """A few lines of each dialect (the planners' tests check every line)."""
    for scen in ("dao/arena.map.scen", "mapf/room-32-32-4-random-1.scen"):
        qs = read_scen(shared_data / "movingai" / scen)
        g = read_map(scen_map_path(shared_data / "movingai" / scen, qs))
        for q in qs[:: max(1, len(qs) // 15)]:
            cost = heap_shortest_path(g.occupied, q.start_cell, q.goal_cell)[0]
            assert q.matches(cost), (scen, q.line)


def test_berlin_map_without_final_newline(shared_data):
    p = shared_data / "movingai/street/Berlin_0_256.map"
    assert not p.read_bytes().endswith(b"\n")
    assert read_map(p).shape == (256, 256)


# ----------------------------------------------------------------------------------- fixtures
def test_tiny_map_terrain_codes(fixtures_dir):
    g = read_map(fixtures_dir / "tiny.map", resolution_m=0.5, name="tiny")
    assert g.shape == (5, 7) and g.resolution_m == 0.5 and g.name == "tiny"
    blocked = {tuple(c) for c in np.argwhere(g.occupied)}
    # @ @ T on row 1; W (water, read as blocked) on row 2; O on row 3; G and S are passable
    assert blocked == {(1, 1), (1, 2), (1, 4), (2, 5), (3, 2)}


@pytest.mark.parametrize("name", ["tiny.map.scen", "tiny_hog2.scen"])
def test_tiny_scen_both_dialects_match_oracle(fixtures_dir, name):
    qs = read_scen(fixtures_dir / name)
    assert len(qs) == 5
    assert {q.dialect for q in qs} == {"movingai" if name == "tiny.map.scen" else "hog2"}
    g = read_map(scen_map_path(fixtures_dir / name, qs))
    for q in qs:
        assert q.matches(heap_shortest_path(g.occupied, q.start_cell, q.goal_cell)[0]), q
        assert not q.matches(q.optimal_length + 2 * q.tolerance)
    assert qs[0].start_xy == (0, 0) and qs[0].goal_xy == (6, 4) and qs[0].goal_cell == (4, 6)


def test_crlf_and_missing_final_newline(tmp_path, fixtures_dir):
    ref = read_map(fixtures_dir / "tiny.map")
    text = (fixtures_dir / "tiny.map").read_text()
    crlf = read_map(write(tmp_path, "crlf.map", text.replace("\n", "\r\n")))
    bare = read_map(write(tmp_path, "bare.map", text.rstrip("\n")))
    crlf_bare = read_map(write(tmp_path, "crlf_bare.map", text.replace("\n", "\r\n").rstrip("\r\n")))
    blank_tail = read_map(write(tmp_path, "tail.map", text + "\n\n"))
    for g in (crlf, bare, crlf_bare, blank_tail):
        np.testing.assert_array_equal(g.occupied, ref.occupied)


def test_crlf_scen(tmp_path, fixtures_dir):
    text = (fixtures_dir / "tiny.map.scen").read_text().replace("\n", "\r\n")
    assert read_scen(write(tmp_path, "c.scen", text)) == read_scen(fixtures_dir / "tiny.map.scen")


# --------------------------------------------------------------------------------- round trips
def test_map_write_read_round_trip_identical(tmp_path, shared_data):
    g = read_map(shared_data / "movingai/dao/den312d.map")
    out = tmp_path / "den.map"
    write_map(out, g)
    np.testing.assert_array_equal(read_map(out).occupied, g.occupied)
    write_map(out, read_map(out))
    assert out.read_text() == format_map(g)


@settings(max_examples=40, deadline=None)
@given(rows=st.integers(1, 20), cols=st.integers(1, 20), seed=st.integers(0, 2**31))
def test_map_round_trip_property(tmp_path_factory, rows, cols, seed):
    occ = np.random.default_rng(seed).random((rows, cols)) < 0.4
    out = tmp_path_factory.mktemp("rt") / "g.map"
    write_map(out, GridMap(occ, 0.2))
    back = read_map(out, 0.2)
    np.testing.assert_array_equal(back.occupied, occ)
    assert back.resolution_m == 0.2 and back.origin_xy_m == (0.0, 0.0)


def test_scen_write_read_round_trip(tmp_path, fixtures_dir):
    qs = read_scen(fixtures_dir / "tiny.map.scen")
    write_scen(tmp_path / "o.scen", qs)
    assert read_scen(tmp_path / "o.scen") == qs


def test_write_map_is_atomic(tmp_path, monkeypatch):
    out = tmp_path / "a.map"
    out.write_text("old")
    import homenav.maps.movingai as mai

    def boom(grid):
        raise RuntimeError("disk full")

    monkeypatch.setattr(mai, "format_map", boom)
    with pytest.raises(RuntimeError):
        write_map(out, GridMap(np.zeros((2, 2), dtype=bool)))
    assert out.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.map"]


# ------------------------------------------------------------------------------ malformed .map
GOOD_HEADER = "type octile\nheight 2\nwidth 3\nmap\n"


@pytest.mark.parametrize(
    ("text", "line", "match"),
    [
        ("", 1, "type octile"),
        ("height 2\nwidth 3\nmap\n...\n...\n", 1, "type octile"),
        ("type tile\nheight 2\nwidth 3\nmap\n...\n...\n", 1, "unsupported map type"),
        ("type octile\nheight two\nwidth 3\nmap\n...\n...\n", 2, "positive integer"),
        ("type octile\nheight 0\nwidth 3\nmap\n", 2, "positive integer"),
        ("type octile\nheight 2\nheight 3\nmap\n", 3, "'height H' or 'width W'"),
        ("type octile\nheight 2\n", 3, "header ends early"),
        ("type octile\nheight 2\nwidth 3\ngrid\n...\n...\n", 4, "'map'"),
    ],
)
def test_bad_header(tmp_path, text, line, match):
    p = write(tmp_path, "bad.map", text)
    with pytest.raises(MapFormatError, match=match) as e:
        read_map(p)
    assert e.value.line == line and str(p) in str(e.value)


def test_width_before_height_is_accepted(tmp_path):
    g = read_map(write(tmp_path, "wh.map", "type octile\nwidth 3\nheight 2\nmap\n..@\n...\n"))
    assert g.shape == (2, 3) and g.occupied[0, 2]


def test_wrong_row_length(tmp_path):
    p = write(tmp_path, "row.map", GOOD_HEADER + "...\n....\n")
    with pytest.raises(MapFormatError, match="grid row 1 has 4 characters, expected width 3") as e:
        read_map(p)
    assert e.value.line == 6


def test_too_few_and_too_many_rows(tmp_path):
    with pytest.raises(MapFormatError, match="only 1 grid rows") as e:
        read_map(write(tmp_path, "few.map", GOOD_HEADER + "...\n"))
    assert e.value.line == 6
    with pytest.raises(MapFormatError, match="more grid rows") as e:
        read_map(write(tmp_path, "many.map", GOOD_HEADER + "...\n...\n...\n"))
    assert e.value.line == 7


def test_unknown_character(tmp_path):
    p = write(tmp_path, "chr.map", GOOD_HEADER + "...\n.x.\n")
    with pytest.raises(MapFormatError, match=r"unknown terrain character 'x' at column 1") as e:
        read_map(p)
    assert e.value.line == 6 and str(p) in str(e.value)


def test_huge_declared_size_refused_before_allocating(tmp_path):
    side = 1_000_000  # 10^12 cells: allocating them would take a terabyte
    assert side * side > MAX_CELLS
    p = write(tmp_path, "huge.map", f"type octile\nheight {side}\nwidth {side}\nmap\n...\n")
    tracemalloc.start()
    try:
        with pytest.raises(MapFormatError, match="exceeds the limit") as e:
            read_map(p)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert e.value.line == 2
    assert peak < 1_000_000


def test_missing_map_file(tmp_path):
    with pytest.raises(MapFormatError, match="file not found"):
        read_map(tmp_path / "nope.map")


# ----------------------------------------------------------------------------- malformed .scen
SCEN_OK = "0\ttiny.map\t7\t5\t0\t0\t1\t0\t1.00000000"


@pytest.mark.parametrize(
    ("text", "line", "match"),
    [
        ("", 1, "version 1"),
        ("version 2\n" + SCEN_OK + "\n", 1, "version 1"),
        ("version 1\n" + SCEN_OK + "\n0\ttiny.map\t7\t5\t0\t0\t1\n", 3, "9 TAB-separated fields, got 7"),
        ("version 1\n0\ttiny.map\t7\t5\tx\t0\t1\t0\t1.0\n", 2, "start_x must be an integer"),
        ("version 1\n0\ttiny.map\t7\t5\t0\t0\t7\t0\t1.0\n", 2, r"goal \(7, 0\) is outside"),
        ("version 1\n0\ttiny.map\t7\t5\t0\t0\t1\t0\tabc\n", 2, "optimal_length must be a number"),
        ("version 1\n0\ttiny.map\t7\t5\t0\t0\t1\t0\tnan\n", 2, "finite"),
        ("version 1\n0\ttiny.map\t0\t5\t0\t0\t1\t0\t1.0\n", 2, "map size must be positive"),
        ("version 1\n0\t\t7\t5\t0\t0\t1\t0\t1.0\n", 2, "empty map name"),
    ],
)
def test_bad_scen_line(tmp_path, text, line, match):
    p = write(tmp_path, "bad.scen", text)
    with pytest.raises(MapFormatError, match=match) as e:
        read_scen(p)
    assert e.value.line == line and str(p) in str(e.value)


def test_scen_not_text(tmp_path):
    with pytest.raises(MapFormatError, match="not a text file"):
        read_scen(write(tmp_path, "b.scen", b"version 1\n\xff\xfe\x00"))


def test_scen_map_path_errors(tmp_path, fixtures_dir):
    p = write(tmp_path, "x.scen", "version 1\n" + SCEN_OK + "\n")
    with pytest.raises(MapFormatError, match="not found beside it"):
        scen_map_path(p)
    two = write(tmp_path, "y.scen", "version 1\n" + SCEN_OK + "\n" + SCEN_OK.replace("tiny", "other") + "\n")
    with pytest.raises(MapFormatError, match="several maps"):
        scen_map_path(two)
