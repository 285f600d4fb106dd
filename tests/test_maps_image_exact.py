"""The image readers (canav.maps.image) on tiny hand-made PGM and PNG files, values by hand.

What tests/test_maps_ros.py leaves open: the Raster accessors on non-square images of every
band layout, PGM header limits at their exact values (width/height 1 and 0, maxval 1, 255, 256,
65535, 65536), comments ended by a carriage return, the one whitespace byte before a P5 raster
when it is a space and the raster holds a newline byte, the length of a shown bad token; PNGs
built chunk by chunk: 1-bit, 16-bit grey with and without tRNS, grey/RGB/palette with tRNS, the
pixel cap (width and height not swapped), a decompression bomb, and the broken files Pillow
reports at open (OSError, ValueError) and at load (OSError, SyntaxError, ValueError).
"""
from __future__ import annotations

import dataclasses
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from canav.errors import InputError
from canav.maps.image import Raster, parse_pgm, read_image, read_pgm, read_png

CAP_TAIL = "(a coarser --cell-size, or raise the cap with --max-cells)"


def error_of(call, *args) -> str:
    with pytest.raises(InputError) as e:
        call(*args)
    return str(e.value)


# ---------------------------------------------------------------------------------------------
# PNG files made chunk by chunk (PNG specification: signature, IHDR, [PLTE], [tRNS], IDAT, IEND)

SIGNATURE = b"\x89PNG\r\n\x1a\n"


def chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def ihdr(width: int, height: int, depth: int, colour: int) -> bytes:
    return chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0))


def png(path: Path, width: int, height: int, depth: int, colour: int, rows: list[bytes],
        before_idat: bytes = b"", after_idat: bytes = b"") -> Path:
    """A PNG of raw scanlines ``rows`` (filter type 0 prepended to each)."""
    idat = chunk(b"IDAT", zlib.compress(b"".join(b"\x00" + r for r in rows)))
    path.write_bytes(SIGNATURE + ihdr(width, height, depth, colour) + before_idat + idat
                     + after_idat + chunk(b"IEND", b""))
    return path


# ---------------------------------------------------------------------------------------------
# Raster


def test_raster_accessors_for_every_band_layout():
    grey = Raster(np.array([[1, 2, 3, 4, 5], [6, 7, 8, 9, 10]], np.uint8), 255, "L", "g")
    assert (grey.height, grey.width, grey.has_alpha) == (2, 5, False)
    assert [c.tolist() for c in grey.color_channels()] == [grey.pixels.tolist()] * 3
    assert grey.alpha().tolist() == [[255] * 5] * 2 and grey.alpha().dtype == np.uint8

    la = Raster(np.array([[[10, 200], [20, 100], [30, 0]]], np.uint8), 255, "LA", "la")
    assert (la.height, la.width, la.has_alpha) == (1, 3, True)
    assert [c.tolist() for c in la.color_channels()] == [[[10, 20, 30]]] * 3
    assert la.alpha().tolist() == [[200, 100, 0]]

    px = np.arange(1, 1 + 2 * 5 * 3, dtype=np.uint8).reshape(2, 5, 3)
    rgb = Raster(px, 255, "RGB", "rgb")
    assert (rgb.height, rgb.width, rgb.has_alpha) == (2, 5, False)
    assert [c.tolist() for c in rgb.color_channels()] == [px[..., k].tolist() for k in range(3)]
    assert rgb.alpha().shape == (2, 5) and int(rgb.alpha().min()) == 255

    px4 = np.array([[[1, 2, 3, 40], [5, 6, 7, 80]]], np.uint16)
    rgba = Raster(px4, 65535, "RGBA", "rgba")
    assert (rgba.height, rgba.width, rgba.has_alpha) == (1, 2, True)
    assert [c.tolist() for c in rgba.color_channels()] == [[[1, 5]], [[2, 6]], [[3, 7]]]
    assert rgba.alpha().tolist() == [[40, 80]]
    assert Raster(np.zeros((3, 2), np.uint16), 65535, "L", "g16").alpha().tolist() == [[65535] * 2] * 3


def test_raster_is_frozen_and_compared_by_identity():
    r = Raster(np.zeros((1, 2), np.uint8), 255, "L", "g")
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.maxval = 1
    s = Raster(np.zeros((1, 2), np.uint8), 255, "L", "g")
    assert r == r and r != s and len({r, s}) == 2


# ---------------------------------------------------------------------------------------------
# PGM headers


@pytest.mark.parametrize("data, message", [
    (b"P51 1 255\n\x00", "broken PGM header: no whitespace after the magic number"),
    (b"P5 0 1 255\n", "broken PGM header: width and height must be >= 1, got 0 x 1"),
    (b"P5 1 0 255\n", "broken PGM header: width and height must be >= 1, got 1 x 0"),
    (b"P2 1 1 65536\n0", "broken PGM header: maxval must be in 1..65535, got 65536"),
    (b"P5 1 1 0\n\x00", "broken PGM header: maxval must be in 1..65535, got 0"),
    (b"P5 1 1 255", "broken PGM header: no whitespace after maxval"),
    (b"P5 2 2 255\n\x01\x02\x03", "PGM raster too short: 2 x 2 pixels need 4 bytes, the file has 3 after the header"),
    (b"P2 2 2 255\n1 2 3", "PGM raster too short: 2 x 2 pixels need 4 values, the file has 3"),
    (b"P5 1 1 255#to the end", "broken PGM header: no whitespace after maxval"),
    (b"P5", "broken PGM header: width is missing"),
    (b"P5 abcdefghijklmnopqrstuvwxyz 1 255\n",
     "broken PGM header: width must be a decimal integer, got 'abcdefghijklmnopqrst'"),
    (b"P2 1 1 255\nabcdefghijklmnopqrstuvwxyz",
     "PGM raster: value 'abcdefghijklmnopqrst' is not a decimal integer"),
])
def test_pgm_header_errors(data, message):
    assert error_of(parse_pgm, data, "h.pgm") == f"h.pgm: {message}"


def test_pgm_limits_that_are_allowed():
    # one pixel; maxval 1 (values 0 and 1); maxval 255 is the last one-byte value
    assert parse_pgm(b"P5 1 1 255\n\x07")[0].tolist() == [[7]]
    px, maxval = parse_pgm(b"P2 2 1 1\n0 1")
    assert px.tolist() == [[0, 1]] and maxval == 1 and px.dtype == np.uint8
    px, _ = parse_pgm(b"P5 2 1 255\n\x00\xff")
    assert px.tolist() == [[0, 255]] and px.dtype == np.uint8
    # maxval 256 is the first two-byte one: samples are big-endian 16 bit
    px, maxval = parse_pgm(b"P5 2 1 256\n\x01\x00\x00\xff")
    assert px.tolist() == [[256, 255]] and maxval == 256 and px.dtype == np.uint16
    px, _ = parse_pgm(b"P2 2 1 256\n256 0")
    assert px.tolist() == [[256, 0]] and px.dtype == np.uint16
    px, maxval = parse_pgm(b"P5 1 2 65535\n\xff\xff\x00\x01")
    assert px.tolist() == [[65535], [1]] and maxval == 65535


def test_pgm_separators():
    # a space before the P5 raster, whose first byte is a newline (10) and second a tab (9)
    assert parse_pgm(b"P5 2 1 255 \n\t")[0].tolist() == [[10, 9]]
    # comments ended by a carriage return, in the header and right after maxval
    assert parse_pgm(b"P2\r#c\r2 1\r#m\r255\r1 2")[0].tolist() == [[1, 2]]
    assert parse_pgm(b"P5 1 1 255#c\r\x07")[0].tolist() == [[7]]
    # a comment right after the magic number
    assert parse_pgm(b"P2#c\n1 1 255 7")[0].tolist() == [[7]]
    assert parse_pgm(b"P5#c\n1 1 255\n\x07")[0].tolist() == [[7]]
    # a Windows line end after a comment, and a comment right after a token
    assert parse_pgm(b"P2 #c\r\n2#w\n1 255 3 4")[0].tolist() == [[3, 4]]


def test_read_image_names_the_first_8_bytes_of_an_unknown_format(tmp_path):
    p = tmp_path / "x.gif"
    p.write_bytes(b"GIF89a\x01\x00\x01\x00\x00")
    assert error_of(read_image, p) == f"{p}: not a PGM (P5/P2) or PNG image (magic b'GIF89a\\x01\\x00')"


def test_read_pgm_and_read_image_agree(tmp_path):
    p = tmp_path / "a.pgm"
    p.write_bytes(b"P5 3 1 255\n\x00\x80\xff")
    r = read_image(p)
    assert (r.bands, r.maxval, r.path, r.pixels.tolist()) == ("L", 255, str(p), [[0, 128, 255]])
    assert read_pgm(p)[0].tolist() == [[0, 128, 255]]


# ---------------------------------------------------------------------------------------------
# PNG layouts


def test_png_1_bit_grey_reads_as_0_and_255(tmp_path):
    r = read_png(png(tmp_path / "b.png", 3, 1, 1, 0, [b"\xa0"]))  # bits 1 0 1
    assert (r.bands, r.maxval) == ("L", 255) and r.pixels.tolist() == [[255, 0, 255]]


def test_png_16_bit_grey_keeps_16_bits(tmp_path):
    r = read_png(png(tmp_path / "g.png", 3, 1, 16, 0, [b"\x00\x00\x12\x34\xff\xff"]))
    assert (r.bands, r.maxval, r.pixels.dtype) == ("L", 65535, np.uint16)
    assert r.pixels.tolist() == [[0, 0x1234, 65535]]
    # an image whose brightest sample is below 65535 keeps the same scale
    r = read_png(png(tmp_path / "d.png", 2, 1, 16, 0, [b"\x00\x07\x12\x34"]))
    assert (r.maxval, r.pixels.tolist()) == (65535, [[7, 0x1234]])


def test_png_16_bit_grey_with_trns_gets_an_alpha_band(tmp_path):
    # tRNS names grey 5 transparent
    p = png(tmp_path / "t.png", 2, 2, 16, 0, [b"\x00\x05\xff\xff", b"\x00\x06\x00\x05"],
            before_idat=chunk(b"tRNS", b"\x00\x05"))
    r = read_png(p)
    assert (r.bands, r.maxval, r.pixels.dtype) == ("LA", 65535, np.uint16)
    assert r.pixels.tolist() == [[[5, 0], [65535, 65535]], [[6, 65535], [5, 0]]]


def test_png_grey_and_rgb_with_trns(tmp_path):
    r = read_png(png(tmp_path / "l.png", 2, 1, 8, 0, [b"\x10\x20"],
                     before_idat=chunk(b"tRNS", b"\x00\x10")))
    assert r.bands == "LA" and r.pixels.tolist() == [[[16, 0], [32, 255]]]
    r = read_png(png(tmp_path / "rgb.png", 2, 1, 8, 2, [b"\x01\x02\x03\x04\x05\x06"],
                     before_idat=chunk(b"tRNS", b"\x00\x01\x00\x02\x00\x03")))
    assert r.bands == "RGBA" and r.pixels.tolist() == [[[1, 2, 3, 0], [4, 5, 6, 255]]]
    r = read_png(png(tmp_path / "rgb0.png", 2, 1, 8, 2, [b"\x01\x02\x03\x04\x05\x06"]))
    assert (r.bands, r.maxval) == ("RGB", 255) and r.pixels.tolist() == [[[1, 2, 3], [4, 5, 6]]]


def test_png_palette_with_and_without_trns(tmp_path):
    plte = chunk(b"PLTE", bytes([0, 0, 0, 255, 255, 255, 10, 20, 30]))
    r = read_png(png(tmp_path / "p.png", 3, 1, 8, 3, [b"\x00\x01\x02"], before_idat=plte))
    assert r.bands == "RGB" and r.pixels.tolist() == [[[0, 0, 0], [255, 255, 255], [10, 20, 30]]]
    # one transparent entry (index 2), the others opaque
    r = read_png(png(tmp_path / "pt.png", 3, 1, 8, 3, [b"\x00\x01\x02"],
                     before_idat=plte + chunk(b"tRNS", b"\xff\xff\x00")))
    assert r.bands == "RGBA"
    assert r.pixels.tolist() == [[[0, 0, 0, 255], [255, 255, 255, 255], [10, 20, 30, 0]]]
    # an alpha value per entry
    r = read_png(png(tmp_path / "pa.png", 3, 1, 8, 3, [b"\x00\x01\x02"],
                     before_idat=plte + chunk(b"tRNS", b"\x80\xff\x40")))
    assert r.bands == "RGBA" and r.alpha().tolist() == [[128, 255, 64]]


# ---------------------------------------------------------------------------------------------
# PNG sizes and broken files


def test_png_pixel_cap_counts_width_times_height(tmp_path, monkeypatch):
    monkeypatch.setenv("CANAV_MAX_CELLS", "12")
    wide = read_png(png(tmp_path / "w.png", 6, 2, 8, 0, [bytes(6)] * 2))
    tall = read_png(png(tmp_path / "t.png", 2, 6, 8, 0, [bytes(2)] * 6))
    assert wide.pixels.shape == (2, 6) and tall.pixels.shape == (6, 2)
    p = png(tmp_path / "big.png", 7, 2, 8, 0, [bytes(7)] * 2)
    assert error_of(read_png, p) == f"{p}: image: 7 x 2 = 14 cells, more than the cap of 12 {CAP_TAIL}"


def test_png_decompression_bomb(tmp_path):
    p = tmp_path / "bomb.png"
    p.write_bytes(SIGNATURE + ihdr(20000, 20000, 8, 0) + chunk(b"IEND", b""))
    msg = error_of(read_png, p)
    # Pillow: "Image size (N pixels) exceeds limit of M pixels, could be decompression bomb ..."
    assert msg.startswith(f"{p}: image too large to read (Image size (400000000 pixels) exceeds limit of ")
    assert msg.endswith(" pixels)") and "could be" not in msg


def broken_pngs(folder: Path) -> dict[str, tuple[Path, str]]:
    """name -> (file, what Pillow says), one per exception type it raises at open and at load."""
    out = {}

    def put(name: str, data: bytes, says: str) -> None:
        (folder / f"{name}.png").write_bytes(data)
        out[name] = (folder / f"{name}.png", says)

    good = png(folder / "good.png", 2, 2, 8, 0, [b"\x00\x10", b"\x20\x30"]).read_bytes()
    put("cut_in_ihdr", good[:21], "Truncated File Read")                         # OSError at open
    put("short_ihdr", SIGNATURE + chunk(b"IHDR", bytes(12)) + chunk(b"IEND", b""),
        "Truncated IHDR chunk")                                                   # ValueError at open
    put("bad_idat", SIGNATURE + ihdr(2, 2, 8, 0) + chunk(b"IDAT", b"not zlib") + chunk(b"IEND", b""),
        "broken data stream when reading image file")                            # OSError at load
    z = zlib.compress(b"\x00\x00\x10\x00\x20\x30")
    put("bad_chunk_type", SIGNATURE + ihdr(2, 2, 8, 0) + chunk(b"IDAT", z[:3])
        + struct.pack(">I", len(z) - 3) + b"I\x01AT" + z[3:] + bytes(4) + chunk(b"IEND", b""),
        "broken PNG file (chunk b'I\\x01AT')")                                    # SyntaxError at load
    put("short_gama", SIGNATURE + ihdr(2, 2, 8, 0) + chunk(b"IDAT", z) + chunk(b"gAMA", b"\x00")
        + chunk(b"IEND", b""), "Truncated gAMA chunk")                            # ValueError at load
    return out


@pytest.mark.parametrize("name", ["cut_in_ihdr", "short_ihdr", "bad_idat", "bad_chunk_type", "short_gama"])
def test_broken_png_is_an_input_error_with_pillows_words(tmp_path, name):
    p, says = broken_pngs(tmp_path)[name]
    assert error_of(read_png, p) == f"{p}: broken PNG image ({says})"
    assert error_of(read_image, p) == f"{p}: broken PNG image ({says})"
