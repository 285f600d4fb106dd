"""The ROS map loader (canav.maps.ros) on tiny hand-made maps, every value worked out by hand.

What tests/test_maps_ros.py leaves open: the default thresholds of ``occupancy_from_raster``
(pixels one grey level either side of them), thresholds on the bounds 0 and 1, scale-mode
values 99 and 100 against ``lethal_threshold``, ``GridMap.unknown`` at the map resolution and
resampled (a cell beyond the map is unknown), the exact wording of each YAML error (the line of
the problem, not of its context; the message of a reader error), the origin's far-from-0 limit
at its threshold, the cell cap of the planning grid (rows and columns not mixed up), cell
boundaries that touch to within ``OVERLAP_EPS``, and the keyword-only options.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from canav.errors import InputError
from canav.maps import nav2_rules
from canav.maps.image import Raster
from canav.maps.ros import (
    FREE, OCCUPIED, UNKNOWN, load_ros_map, occupancy_from_raster, planning_shape, read_ros_map,
    resample_conservative, resample_conservative_reference, ros_map_to_grid,
)

CAP_TAIL = "(a coarser --cell-size, or raise the cap with --max-cells)"


def write_yaml(folder: Path, image: str, *, resolution="0.05", origin="[0.0, 0.0, 0.0]",
               negate="0", occ="0.65", free="0.196", extra="", name="map.yaml") -> Path:
    p = folder / name
    p.write_text(f"image: {image}\nresolution: {resolution}\norigin: {origin}\nnegate: {negate}\n"
                 f"occupied_thresh: {occ}\nfree_thresh: {free}\n{extra}")
    return p


def write_p5(path: Path, rows) -> Path:
    px = np.asarray(rows, dtype=np.uint8)
    path.write_bytes(f"P5\n{px.shape[1]} {px.shape[0]}\n255\n".encode() + px.tobytes())
    return path


def error_of(call, *args, **kwargs) -> str:
    with pytest.raises(InputError) as e:
        call(*args, **kwargs)
    return str(e.value)


# ---------------------------------------------------------------------------------------------
# values


def test_ros_values_are_100_0_and_minus_1_as_in_nav2_rules():
    assert (OCCUPIED, FREE, UNKNOWN) == (100, 0, -1)
    assert (OCCUPIED, FREE, UNKNOWN) == (nav2_rules.OCCUPIED, nav2_rules.FREE, nav2_rules.UNKNOWN)


def test_default_thresholds_of_occupancy_from_raster_are_065_and_0196():
    # occ = 1 - g/255 in float32: 89 -> 0.65098 (>= 0.65, occupied), 90 -> 0.64706 (unknown),
    # 205 -> 0.196078 (> 0.196: unknown), 206 -> 0.192157 (free), 200 -> 0.215686 (unknown,
    # where nav2_rules' own default free_thresh 0.25 would say free)
    grey = Raster(np.array([[89, 90, 205, 206, 200, 0, 255]], np.uint8), 255, "L", "t.pgm")
    assert occupancy_from_raster(grey).tolist() == [[100, -1, -1, 0, -1, 100, 0]]
    # negate is off by default; with it on occ = g/255: 89 and 90 -> 0.35 (unknown), 205, 206
    # and 200 -> 0.78..0.81 (occupied), black free, white occupied
    assert occupancy_from_raster(grey, negate=True).tolist() == [[-1, -1, 100, 100, 100, 0, 100]]


def test_thresholds_on_the_bounds_0_and_1_are_accepted(tmp_path):
    write_p5(tmp_path / "m.pgm", [[0, 254, 255]])
    m = read_ros_map(write_yaml(tmp_path, "m.pgm", occ="1.0", free="0.0"))
    # occ(0) = 1.0 >= 1.0 occupied; occ(254) = 1/255 neither; occ(255) = 0.0 <= 0.0 free
    assert m.occupancy.tolist() == [[100, -1, 0]]
    assert (m.occupied_thresh, m.free_thresh) == (1.0, 0.0)


def scale_map(tmp_path: Path) -> Path:
    # (grey, alpha): scale mode with free 0 and occupied 1 gives round(occ * 100) between them
    la = np.array([[[0, 255], [1, 255], [3, 255], [128, 255], [255, 255], [0, 0]]], np.uint8)
    Image.fromarray(la, "LA").save(tmp_path / "s.png")
    return write_yaml(tmp_path, "s.png", occ="1.0", free="0.0", extra="mode: scale\n")


def test_scale_mode_counts_and_the_lethal_threshold(tmp_path):
    y = scale_map(tmp_path)
    m = read_ros_map(y)
    # 0 -> occ 1.0 (on occupied_thresh) 100; 1 -> 99.6 -> 100; 3 -> 98.8 -> 99; 128 -> 49.8 -> 50;
    # 255 -> 0 (on free_thresh) free; alpha 0 -> unknown
    assert m.occupancy.tolist() == [[100, 100, 99, 50, 0, -1]] and m.shape == (1, 6)
    assert m.counts() == {"occupied": 2, "free": 1, "unknown": 1, "other": 2}
    assert m.obstacle_mask().tolist() == [[True, True, False, False, False, True]]
    assert m.obstacle_mask(99).tolist() == [[True, True, True, False, False, True]]
    assert m.obstacle_mask(50).tolist() == [[True, True, True, True, False, True]]
    g = load_ros_map(y)
    assert g.obstacles.tolist() == [[True, True, False, False, False, True]]
    assert g.unknown.tolist() == [[False, False, False, False, False, True]]
    g99 = load_ros_map(y, lethal_threshold=99)
    assert g99.obstacles.tolist() == [[True, True, True, False, False, True]]
    assert g99.unknown.tolist() == [[False, False, False, False, False, True]]


# ---------------------------------------------------------------------------------------------
# the planning grid: obstacles and unknown cells


def four_by_four(tmp_path: Path) -> Path:
    # image rows, top first: F = 254 (free), O = 0 (occupied), U = 205 (unknown under 0.196)
    write_p5(tmp_path / "q.pgm", [[254, 254, 254, 254],
                                  [254, 0, 254, 205],
                                  [254, 254, 254, 254],
                                  [205, 254, 254, 254]])
    return write_yaml(tmp_path, "q.pgm", origin="[-0.25, 0.5, 0.75]")


def test_unknown_cells_at_the_map_resolution(tmp_path):
    g = load_ros_map(four_by_four(tmp_path))
    # bottom row first: iy 0 = the last image row
    assert g.obstacles.astype(int).tolist() == [[1, 0, 0, 0], [0, 0, 0, 0], [0, 1, 0, 1], [0, 0, 0, 0]]
    assert g.unknown.astype(int).tolist() == [[1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]]
    assert g.origin == (-0.25, 0.5) and g.yaw == 0.75 and g.cell_size == 0.05
    assert read_ros_map(four_by_four(tmp_path)).origin == (-0.25, 0.5, 0.75)


def test_unknown_cells_resampled_exactly_and_beyond_the_map(tmp_path):
    y = four_by_four(tmp_path)
    # 0.10 m cells = 2 x 2 pixels: (0,0) holds only U; (1,0) holds O; (1,1) holds only U
    g = load_ros_map(y, cell_size=0.1)
    assert g.obstacles.tolist() == [[True, False], [True, True]]
    assert g.unknown.tolist() == [[True, False], [False, True]]
    # 0.15 m cells = 3 x 3 pixels: 2 x 2 cells, all but (0,0) reach beyond the map (unknown);
    # (0,0) holds U and O: an obstacle, not unknown
    g = load_ros_map(y, cell_size=0.15)
    assert g.obstacles.tolist() == [[True, True], [True, True]]
    assert g.unknown.tolist() == [[False, True], [True, True]]
    assert g.origin == (-0.25, 0.5) and g.yaw == 0.75 and g.cell_size == 0.15


def test_cell_boundaries_within_overlap_eps_touch():
    # 1 m pixels, cells of 1 + 1e-9 m: cell 0 ends 1e-9 pixel into pixel 1, which is touching,
    # so cell 0 is pixel 0 alone; cell 1 reaches beyond the 2-pixel map
    # (1e-9 pixel beyond the map's edge is not beyond it either); the same down a column
    m = np.array([[False, True]])
    for f in (resample_conservative, resample_conservative_reference):
        assert f(m, 1.0, 1.000000001).tolist() == [[False, True]]
        assert f(m.T, 1.0, 1.000000001).tolist() == [[False], [True]]
    # cells of 1 - 1e-9 m: cell 1 starts 1e-9 pixel before the end of pixel 0, which is touching,
    # so cell 1 is pixel 1 alone; cell 2 reaches beyond
    m = np.array([[True, False]])
    for f in (resample_conservative, resample_conservative_reference):
        assert f(m, 1.0, 0.999999999).tolist() == [[True, False, True]]
        assert f(m.T, 1.0, 0.999999999).tolist() == [[True], [False], [True]]


def test_planning_shape_of_a_one_pixel_map_and_the_cell_cap(monkeypatch):
    assert planning_shape((1, 1), 0.05, 10.0) == (1, 1)
    assert planning_shape((3, 7), 0.05, 0.1) == (2, 4)
    monkeypatch.setenv("CANAV_MAX_CELLS", "10")
    # 2 x 5 and 5 x 2 are 10 cells, within the cap whichever way round
    assert planning_shape((2, 5), 1.0, 1.0) == (2, 5)
    assert planning_shape((5, 2), 1.0, 1.0) == (5, 2)
    msg = error_of(planning_shape, (2, 6), 1.0, 1.0)
    assert msg == f"planning grid of 1 m cells: 6 x 2 = 12 cells, more than the cap of 10 {CAP_TAIL}"


def test_a_planning_grid_over_the_cap_names_the_yaml(tmp_path, monkeypatch):
    write_p5(tmp_path / "m.pgm", [[0, 254]])
    y = write_yaml(tmp_path, "m.pgm")
    monkeypatch.setenv("CANAV_MAX_CELLS", "10")
    # 2 x 1 pixels of 5 cm at 1 cm cells: 10 x 5 cells
    assert error_of(load_ros_map, y, cell_size=0.01) == (
        f"{y}: planning grid of 0.01 m cells: 10 x 5 = 50 cells, more than the cap of 10 {CAP_TAIL}")


# ---------------------------------------------------------------------------------------------
# YAML fields: the exact messages


def test_resolution_zero_or_negative(tmp_path):
    write_p5(tmp_path / "m.pgm", [[0]])
    for text in ("0", "-0.05"):
        y = write_yaml(tmp_path, "m.pgm", resolution=text)
        assert error_of(read_ros_map, y) == f"{y}: resolution: must be > 0 m/pixel, got {text}"


def test_free_above_occupied_names_the_relation_of_the_mode(tmp_path):
    write_p5(tmp_path / "m.pgm", [[0]])
    y = write_yaml(tmp_path, "m.pgm", occ="0.65", free="0.7")
    assert error_of(read_ros_map, y) == f"{y}: free_thresh: must be <= occupied_thresh (0.7 vs 0.65)"
    y = write_yaml(tmp_path, "m.pgm", occ="0.5", free="0.5", extra="mode: scale\n")
    assert error_of(read_ros_map, y) == f"{y}: free_thresh: must be < occupied_thresh (0.5 vs 0.5)"


def test_origin_far_from_zero_at_the_threshold(tmp_path):
    # 0.2 m pixels need world coordinates 2e-7 m apart or closer: below 2**30 they are 2**-23
    # (1.19e-7) apart, from 2**30 on 2**-22 (2.38e-7); the origin alone decides
    write_p5(tmp_path / "m.pgm", [[0, 254]])
    for x in ("1073741823.5", "-1073741823.5"):
        m = read_ros_map(write_yaml(tmp_path, "m.pgm", resolution="0.2", origin=f"[{x}, 0.0, 0.0]"))
        assert m.origin == (float(x), 0.0, 0.0)
    y = write_yaml(tmp_path, "m.pgm", resolution="0.2", origin="[1073741824.5, 0.0, 0.0]")
    assert error_of(read_ros_map, y) == (
        f"{y}: origin: (1.07374e+09, 0) is too far from 0 for cells of 0.2 m "
        f"(world coordinates there are 2.38e-07 m apart)")


def test_yaml_syntax_error_names_the_line_of_the_problem(tmp_path):
    p = tmp_path / "flow.yaml"
    # the flow sequence opens on line 1 (the context); the problem, ':', is on line 2
    p.write_text("image: [a, b\nresolution: 1\n")
    assert error_of(read_ros_map, p) == f"{p}:2: YAML syntax error: expected ',' or ']', but got ':'"


def test_yaml_reader_error_message(tmp_path):
    p = tmp_path / "ctrl.yaml"
    p.write_text("image: m.pgm\nresolution: 0.05\x01\n")
    assert error_of(read_ros_map, p) == (
        f"{p}: YAML syntax error: unacceptable character #x0001: special characters are not allowed")


def test_yaml_duplicate_key_is_not_called_a_syntax_error(tmp_path):
    p = tmp_path / "twice.yaml"
    p.write_text("image: m.pgm\nresolution: 0.05\nresolution: 0.1\n")
    assert error_of(read_ros_map, p) == (
        f"{p}:3: duplicate key 'resolution' (first on line 2; nav2 keeps the first value, "
        f"PyYAML the last: give it once)")


def test_yaml_nested_too_deeply(tmp_path):
    p = tmp_path / "deep.yaml"
    p.write_text("[" * 1000 + "]" * 1000 + "\n")
    assert error_of(read_ros_map, p) == f"{p}: YAML nested too deeply to read"


# ---------------------------------------------------------------------------------------------
# the objects and the call signatures


def test_ros_map_is_frozen_read_only_and_compared_by_identity(tmp_path):
    write_p5(tmp_path / "m.pgm", [[0, 254]])
    y = write_yaml(tmp_path, "m.pgm")
    m = read_ros_map(y)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.resolution = 0.1
    with pytest.raises(ValueError):
        m.occupancy[0, 0] = 0
    assert m.occupancy.flags.writeable is False
    again = read_ros_map(y)
    assert m == m and m != again and len({m, again}) == 2  # eq=False: identity, hashable


def test_options_are_keyword_only(tmp_path):
    write_p5(tmp_path / "m.pgm", [[0, 254]])
    y = write_yaml(tmp_path, "m.pgm")
    grey = Raster(np.array([[0, 255]], np.uint8), 255, "L", "t.pgm")
    m = read_ros_map(y)
    with pytest.raises(TypeError):
        occupancy_from_raster(grey, "raw")
    with pytest.raises(TypeError):
        read_ros_map(y, "humble")
    with pytest.raises(TypeError):
        resample_conservative(np.zeros((2, 2), bool), 0.05, 0.1, False)
    with pytest.raises(TypeError):
        ros_map_to_grid(m, None, 50)
    with pytest.raises(TypeError):
        load_ros_map(y, None, 50)
    # the leading arguments may be named
    assert ros_map_to_grid(ros_map=m, cell_size=None).obstacles.tolist() == [[True, False]]
    assert load_ros_map(yaml_path=y, cell_size=0.1).obstacles.tolist() == [[True]]
    assert read_ros_map(yaml_path=y).occupancy.tolist() == [[100, 0]]


@pytest.mark.parametrize("resolution, cell", [(0.05, 0.07), (0.1, 0.04), (0.05, 0.1), (0.05, 0.15)])
def test_every_single_pixel_lands_in_the_cells_the_plain_rule_names(resolution, cell):
    # one obstacle pixel at a time on a 4 x 5 map: the fast resampling equals the per-cell loop
    for iy in range(4):
        for ix in range(5):
            mask = np.zeros((4, 5), bool)
            mask[iy, ix] = True
            np.testing.assert_array_equal(resample_conservative(mask, resolution, cell),
                                          resample_conservative_reference(mask, resolution, cell))
    # by hand at 7 cm cells over 5 cm pixels (1.4 pixels a cell): pixel (iy 1, ix 2) is in cells
    # 0 and 1 down ([0, 1.4) and [1.4, 2.8)) and 1 and 2 across ([1.4, 2.8) and [2.8, 4.2));
    # row 2 and column 3 reach beyond the map
    if (resolution, cell) == (0.05, 0.07):
        mask = np.zeros((4, 5), bool)
        mask[1, 2] = True
        assert resample_conservative_reference(mask, 0.05, 0.07).astype(int).tolist() == [
            [0, 1, 1, 1], [0, 1, 1, 1], [1, 1, 1, 1]]


@pytest.mark.parametrize("field, value, message", [
    ("resolution", "abc", "resolution: expected a number, got 'abc'"),
    ("resolution", "[0.05]", "resolution: expected a number, got [0.05]"),
    ("resolution", "true", "resolution: expected a number, got True"),
    ("occupied_thresh", "1.5", "occupied_thresh: must be within [0, 1], got 1.5"),
    ("free_thresh", "-0.1", "free_thresh: must be within [0, 1], got -0.1"),
    ("mode", "3", "mode: unknown map mode 3 (use trinary, scale or raw)"),
    ("mode", "fancy", "mode: unknown map mode 'fancy' (use trinary, scale or raw)"),
    ("negate", "2", "negate: expected 0, 1, true or false, got 2"),
    ("negate", "-1", "negate: expected 0, 1, true or false, got -1"),
    ("negate", "'1'", "negate: expected 0, 1, true or false, got '1'"),
])
def test_bad_field_messages(tmp_path, field, value, message):
    write_p5(tmp_path / "m.pgm", [[0]])
    y = write_yaml(tmp_path, "m.pgm")
    text = y.read_text().splitlines()
    text = [ln for ln in text if not ln.startswith(f"{field}:")] + [f"{field}: {value}"]
    y.write_text("\n".join(text) + "\n")
    assert error_of(read_ros_map, y) == f"{y}: {message}"


def test_negate_1_and_true_and_equal_trinary_thresholds(tmp_path):
    write_p5(tmp_path / "m.pgm", [[0, 128, 255]])
    for negate in ("1", "true"):
        m = read_ros_map(write_yaml(tmp_path, "m.pgm", negate=negate))
        assert m.negate is True and m.occupancy.tolist() == [[0, -1, 100]]
    m = read_ros_map(write_yaml(tmp_path, "m.pgm", negate="0"))
    assert m.negate is False and m.occupancy.tolist() == [[100, -1, 0]]
    # trinary accepts equal thresholds: occ(128) = 127/255 = 0.498 <= 0.5, free
    m = read_ros_map(write_yaml(tmp_path, "m.pgm", occ="0.5", free="0.5"))
    assert m.occupancy.tolist() == [[100, 0, 0]]


def test_broken_image_message_names_the_yaml_then_the_image(tmp_path):
    (tmp_path / "bad.pgm").write_bytes(b"P5 2 2 255\n\x00")
    y = write_yaml(tmp_path, "bad.pgm")
    assert error_of(read_ros_map, y) == (
        f"{y}: image: {tmp_path / 'bad.pgm'}: PGM raster too short: 2 x 2 pixels need 4 bytes, "
        f"the file has 1 after the header")
