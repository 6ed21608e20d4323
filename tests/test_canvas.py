"""toon3d.canvas: storage width, pixel addresses, BGR and 16-bit bytes, and
the image, BMP and PNG conversions (read back by Pillow, an oracle nobody
here wrote)."""

import io

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

from toon3d import canvas
from toon3d.canvas import Canvas


@pytest.mark.parametrize("width, depth, want", [
    (34, 24, 104), (34, 32, 136), (34, 16, 68), (1, 24, 4), (1, 16, 4), (2, 16, 4),
    (3, 16, 8), (4, 24, 12), (5, 24, 16), (0, 24, 0)])
def test_storage_width_examples(width, depth, want):
    assert canvas.storage_width(width, depth) == want


@given(st.integers(0, 5000), st.sampled_from(canvas.BIT_DEPTHS))
def test_storage_width_is_the_next_multiple_of_four(width, depth):
    sw = canvas.storage_width(width, depth)
    raw = width * depth // 8
    assert sw % 4 == 0 and raw <= sw < raw + 4


@pytest.mark.parametrize("depth", [8, 15, 0, 48])
def test_unsupported_bit_depth_is_refused(depth):
    with pytest.raises(ValueError, match="bit_depth must be one of"):
        canvas.storage_width(10, depth)


def test_create_is_black_and_sized():
    c = Canvas.create(34, 5, 24)
    assert c.storage_width == 104 and c.size == 520 and c.bits.shape == (520,)
    assert not c.bits.any()
    assert c.rows().shape == (5, 104)


def test_pixel_address_and_range():
    c = Canvas.create(34, 5, 24)
    assert c.pixel_address(0, 0) == 0
    assert c.pixel_address(1, 0) == 3
    assert c.pixel_address(0, 1) == 104
    assert c.pixel_address(33, 4) == 4 * 104 + 99
    for x, y in [(34, 0), (0, 5), (-1, 0), (0, -1), (34, 5)]:
        assert c.pixel_address(x, y) is None
    c16 = Canvas.create(7, 3, 16)
    assert c16.pixel_address(3, 2) == 2 * 16 + 6
    c32 = Canvas.create(7, 3, 32)
    assert c32.pixel_address(3, 2) == 2 * 28 + 12


def test_pixels_are_stored_blue_green_red():
    c = Canvas.create(3, 2, 24)
    assert c.set_pixel(1, 1, (10, 20, 30))
    i = c.pixel_address(1, 1)
    assert list(c.bits[i:i + 3]) == [30, 20, 10]
    assert c.get_pixel(1, 1) == (10, 20, 30)
    assert not c.set_pixel(3, 0, (1, 2, 3))          # off the canvas: nothing written
    assert int(c.bits.sum()) == 60


def test_padding_bytes_stay_zero():
    c = Canvas.create(34, 3, 24)
    c.clear((255, 255, 255))
    rows = c.rows()
    assert np.all(rows[:, :102] == 255) and np.all(rows[:, 102:] == 0)


def test_colorref_round_trip_and_layout():
    col = canvas.colorref(0x12, 0x34, 0x56)
    assert col == 0x563412
    assert canvas.colorref_rgb(col) == (0x12, 0x34, 0x56)
    with pytest.raises(ValueError, match="green must be in 0..255"):
        canvas.colorref(0, 256, 0)


def test_rgb16_packing():
    assert canvas.pack_rgb16(255, 255, 255) == 0x7FFF
    assert canvas.pack_rgb16(255, 0, 0) == 0x7C00
    assert canvas.pack_rgb16(0, 255, 0) == 0x03E0
    assert canvas.pack_rgb16(0, 0, 255) == 0x001F
    assert canvas.pack_rgb16(7, 7, 7) == 0                   # below one 5-bit level
    assert canvas.unpack_rgb16(0x7FFF) == (255, 255, 255)
    assert canvas.unpack_rgb16(0) == (0, 0, 0)


@given(st.integers(0, 255), st.integers(0, 255), st.integers(0, 255))
def test_rgb16_keeps_the_top_five_bits(r, g, b):
    back = canvas.unpack_rgb16(canvas.pack_rgb16(r, g, b))
    assert tuple(v >> 3 for v in back) == (r >> 3, g >> 3, b >> 3)


def test_16_bit_pixels_are_little_endian_words():
    c = Canvas.create(3, 1, 16)
    c.set_pixel(1, 0, (255, 0, 0))
    assert list(c.bits[2:4]) == [0x00, 0x7C]
    assert c.get_pixel(1, 0) == (255, 0, 0)


@pytest.mark.parametrize("depth", canvas.BIT_DEPTHS)
def test_image_round_trip(depth):
    rng = np.random.default_rng(depth)
    img = rng.integers(0, 256, (5, 7, 3)) / 255.0
    c = Canvas.from_image(img, depth)
    back = c.to_image()
    assert back.shape == (5, 7, 3) and back.dtype == np.float64
    tol = 8 / 255 if depth == 16 else 1e-12
    np.testing.assert_allclose(back, img, atol=tol)


def test_from_image_refuses_a_bad_shape():
    with pytest.raises(ValueError, match=r"image must have shape \(H, W, 3\|4\); got \(4, 4\)"):
        Canvas.from_image(np.zeros((4, 4)))


@pytest.mark.parametrize("depth", canvas.BIT_DEPTHS)
def test_bmp_is_read_by_pillow_as_the_same_picture(depth, tmp_path):
    rng = np.random.default_rng(1)
    c = Canvas.from_image(rng.integers(0, 256, (6, 34, 3)) / 255.0, depth)
    data = c.to_bmp(tmp_path / "c.bmp")
    assert (tmp_path / "c.bmp").read_bytes() == data
    got = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))
    # Pillow widens 5-bit channels its own way; compare the 5-bit levels.
    want = c.to_rgb8()
    if depth == 16:
        got, want = got >> 3, want >> 3
    np.testing.assert_array_equal(got, want)


def test_bitmap_info_header_is_the_books():
    h = Canvas.create(34, 5, 24).bitmap_info_header()
    import struct

    size, w, hgt, planes, bits, comp, *_ = struct.unpack("<IiiHHIIiiII", h)
    assert (size, w, hgt, planes, bits, comp) == (40, 34, -5, 1, 24, 0)


def test_png_is_read_by_pillow(tmp_path):
    c = Canvas.create(9, 4, 24)
    c.set_pixel(2, 3, (200, 100, 50))
    c.to_png(tmp_path / "c.png")
    got = np.asarray(Image.open(tmp_path / "c.png").convert("RGB"))
    np.testing.assert_array_equal(got, c.to_rgb8())
    assert tuple(got[3, 2]) == (200, 100, 50)


def test_write_png_refuses_floats():
    with pytest.raises(ValueError, match="expected an \\(H, W, 3\\) uint8 array"):
        canvas.write_png(np.zeros((2, 2, 3)))


def test_set_pixels_skips_off_canvas_pixels():
    c = Canvas.create(4, 4, 32)
    n = c.set_pixels([[0, 0], [3, 3], [4, 0], [-1, 2], [1, 5]], (1, 2, 3))
    assert n == 2
    assert c.get_pixel(3, 3) == (1, 2, 3) and c.get_pixel(1, 1) == (0, 0, 0)
