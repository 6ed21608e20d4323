"""Outcodes and Cohen-Sutherland clipping on the pixels of the line: the
clipped ends are the unclipped line's first and last visible pixels."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from toon3d import raster
from toon3d.canvas import Canvas

W, H = 23, 17


def visible(pixels, width=W, height=H):
    p = np.asarray(pixels)
    ok = (p[:, 0] >= 0) & (p[:, 0] < width) & (p[:, 1] >= 0) & (p[:, 1] < height)
    return p[ok]


@st.composite
def lines(draw, lo=-30, hi=50):
    x0, y0 = draw(st.integers(lo, hi)), draw(st.integers(lo, hi))
    kind = draw(st.sampled_from(["any", "any", "any", "vertical", "horizontal", "point",
                                 "corner"]))
    if kind == "vertical":
        return x0, y0, x0, draw(st.integers(lo, hi))
    if kind == "horizontal":
        return x0, y0, draw(st.integers(lo, hi)), y0
    if kind == "point":
        return x0, y0, x0, y0
    if kind == "corner":
        # Lines that pass close to a corner, inside or outside it.
        cx, cy = draw(st.sampled_from([(0, 0), (W - 1, 0), (0, H - 1), (W - 1, H - 1)]))
        d = draw(st.integers(-3, 3))
        t = draw(st.integers(5, 25))
        return cx - t, cy + d + t, cx + t, cy + d - t
    return x0, y0, draw(st.integers(lo, hi)), draw(st.integers(lo, hi))


def test_outcode_bits():
    assert raster.outcode(5, 5, W, H) == 0
    assert raster.outcode(-1, 5, W, H) == raster.LEFT == 8
    assert raster.outcode(W, 5, W, H) == raster.RIGHT == 4
    assert raster.outcode(5, -1, W, H) == raster.ABOVE == 2
    assert raster.outcode(5, H, W, H) == raster.BELOW == 1
    assert raster.outcode(-1, -1, W, H) == 10 and raster.outcode(W, H, W, H) == 5
    assert raster.outcode(W - 1, H - 1, W, H) == 0 and raster.outcode(0, 0, W, H) == 0


def test_outcode_on_arrays():
    x = np.array([-1, 0, W, 3])
    y = np.array([0, -4, H, 3])
    np.testing.assert_array_equal(raster.outcode(x, y, W, H), [8, 2, 5, 0])


def test_and_table_is_symmetric_and_idempotent():
    t = raster.and_table()
    np.testing.assert_array_equal(t, t.T)
    np.testing.assert_array_equal(np.diag(t), raster.REGION_CODES)


@given(lines())
def test_clip_gives_the_first_and_last_visible_pixel(seg):
    for ties in raster.lines.TIES:
        vis = visible(raster.bresenham(*seg, ties=ties))
        got = raster.clip_line(*seg, W, H, ties=ties)
        if len(vis) == 0:
            assert got is None
        else:
            assert got == (*vis[0], *vis[-1])


@given(lines())
def test_clipped_pixels_are_the_visible_pixels_of_the_unclipped_line(seg):
    for ties in raster.lines.TIES:
        np.testing.assert_array_equal(raster.clip_line_pixels(*seg, W, H, ties=ties),
                                      visible(raster.bresenham(*seg, ties=ties)).reshape(-1, 2))


@given(lines())
def test_clipped_ends_are_on_the_canvas(seg):
    got = raster.clip_line(*seg, W, H)
    if got is not None:
        x0, y0, x1, y1 = got
        assert raster.outcode(x0, y0, W, H) == 0 and raster.outcode(x1, y1, W, H) == 0


@pytest.mark.parametrize("seg, want", [
    ((3, 4, 10, 12), (3, 4, 10, 12)),              # fully inside: unchanged
    ((-5, -5, -1, 30), None),                      # fully left
    ((30, 2, 40, 9), None),                        # fully right
    ((5, -3, 5, 40), (5, 0, 5, H - 1)),           # vertical, both ends outside
    ((-8, 6, 50, 6), (0, 6, W - 1, 6)),           # horizontal, both ends outside
    ((7, 7, 7, 7), (7, 7, 7, 7)),                 # a point inside
    ((7, -7, 7, -7), None),                       # a point outside
    ((W - 1, 5, W, 5), (W - 1, 5, W - 1, 5)),     # one pixel visible
])
def test_clip_cases(seg, want):
    assert raster.clip_line(*seg, W, H) == want


def test_line_passing_outside_a_corner_is_rejected():
    # (17, -24)-(-25, 6) passes above-left of (0, 0): no pixel on the canvas.
    assert raster.clip_line(17, -24, -25, 6, 200, 200) is None
    assert len(visible(raster.bresenham(17, -24, -25, 6), 200, 200)) == 0


def test_redrawing_between_clipped_ends_can_differ():
    # Why clip_line_pixels exists: a new line between the clipped ends has a
    # different slope. Find such a case among a few lines, deterministically.
    rng = np.random.default_rng(0)
    found = 0
    for seg in rng.integers(-40, 60, (300, 4)):
        ends = raster.clip_line(*seg, W, H)
        if ends is None:
            continue
        true = raster.clip_line_pixels(*seg, W, H)
        found += not np.array_equal(raster.bresenham(*ends), true)
    assert found > 0


def test_draw_line_paints_the_visible_pixels():
    c = Canvas.create(W, H, 24)
    n = raster.draw_line(c, -10, -3, 40, 20, (255, 128, 0))
    pix = visible(raster.bresenham(-10, -3, 40, 20))
    assert n == len(pix)
    img = c.to_rgb8()
    lit = np.argwhere(img.any(axis=-1))[:, ::-1]
    assert {tuple(p) for p in lit} == {tuple(p) for p in pix}
    assert tuple(img[pix[0][1], pix[0][0]]) == (255, 128, 0)


def test_clip_refuses_an_empty_canvas_and_fractional_ends():
    with pytest.raises(ValueError, match="positive size"):
        raster.clip_line(0, 0, 1, 1, 0, 10)
    with pytest.raises(TypeError, match="must be an integer"):
        raster.clip_line(0.5, 0, 1, 1, 10, 10)
