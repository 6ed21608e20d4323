"""Cohen-Sutherland clipping: keep only the part of a line that is on the canvas.

Every point gets a 4-bit *outcode* saying where it is relative to the canvas
``0 <= x < width``, ``0 <= y < height`` (the book's bits, Figure 2.2):

====  =====  ==================
bit   value  the point is
====  =====  ==================
3     8      left,  ``x < 0``
2     4      right, ``x >= width``
1     2      above, ``y < 0`` (y grows down the screen)
0     1      below, ``y >= height``
====  =====  ==================

A line whose two codes share a bit (``code0 & code1 != 0``) lies wholly
beyond one edge and is rejected at once (Table 2.1 is the table of those
ANDs); two zero codes mean the whole line is visible. Otherwise one end is
moved onto the canvas side of an edge it is beyond, and the test repeats.

What "moved onto the edge" means. The book moves an end to where the *real*
line crosses the edge, computed from the slope and truncated to an integer.
That gives endpoints that are close to, but not always on, the pixels the
unclipped line would have lit. :func:`clip_line` instead works on the pixels:
it returns the first and last pixel of the unclipped :func:`~toon3d.raster.
lines.bresenham` line that lie on the canvas, so that drawing the clipped line
(:func:`clip_line_pixels`) lights exactly the unclipped line's visible pixels.
Moving an end is a search along the line's pixels: their coordinates change
monotonically with the step number, so bisection finds the first pixel past
an edge in ``log2(n)`` integer steps, with no division and no rounding.

Book: ch. 2, pp. 19-22 (``CCanvas::Clip``; its bugs are in the errata).
"""

from __future__ import annotations

import numpy as np

from toon3d.raster.lines import _as_int, _check_ties, line_pixel

LEFT, RIGHT, ABOVE, BELOW = 8, 4, 2, 1
#: The nine region codes of Figure 2.2, in the order of Table 2.1.
REGION_CODES = (0, 1, 2, 4, 5, 6, 8, 9, 10)


def outcode(x, y, width: int, height: int):
    """The book's 4-bit region code of point (x, y) for a ``width`` x ``height``
    canvas: 8 left, 4 right, 2 above, 1 below, OR-ed; 0 on the canvas.

    Works on integers (returns an int) and on arrays (returns an int array).

    Book: ch. 2, p. 20; (-3, 16) on a 200 x 200 canvas has code 8.
    """
    x, y = np.asarray(x), np.asarray(y)
    code = ((x < 0).astype(np.int64) << 3 | (x >= width).astype(np.int64) << 2
            | (y < 0).astype(np.int64) << 1 | (y >= height).astype(np.int64))
    return int(code) if code.ndim == 0 else code


def and_table() -> np.ndarray:
    """Table 2.1: ``codes[i] & codes[j]`` for the nine region codes, a
    ``(9, 9)`` int array indexed like :data:`REGION_CODES`."""
    c = np.array(REGION_CODES)
    return c[:, None] & c[None, :]


def _first_step(segment, ties, lo, hi, inside) -> int | None:
    """The smallest step k in [lo, hi] whose pixel satisfies ``inside`` (a
    predicate monotone along the line: once true, true to ``hi``), or None."""
    if not inside(line_pixel(segment, hi, ties=ties)[0]):
        return None
    while lo < hi:
        mid = (lo + hi) // 2
        if inside(line_pixel(segment, mid, ties=ties)[0]):
            hi = mid
        else:
            lo = mid + 1
    return lo


def _edge_test(code: int, width: int, height: int):
    """For an end beyond an edge, the test 'this pixel is on the canvas side of
    that edge' (one edge per pass, left first, as in the book)."""
    if code & LEFT:
        return lambda p: p[0] >= 0
    if code & RIGHT:
        return lambda p: p[0] < width
    if code & ABOVE:
        return lambda p: p[1] >= 0
    return lambda p: p[1] < height


def clip_steps(x0: int, y0: int, x1: int, y1: int, width: int, height: int, *,
               ties: str = "start") -> tuple[int, int] | None:
    """The first and last step ``k`` (0 at (x0, y0)) of the line's pixels that
    are on the canvas, or None if none is. Cohen-Sutherland on the pixels
    (module docstring)."""
    _check_ties(ties)
    v = [_as_int(a, n) for a, n in ((x0, "x0"), (y0, "y0"), (x1, "x1"), (y1, "y1"))]
    if width <= 0 or height <= 0:
        raise ValueError(f"the canvas must have a positive size; got {width} x {height}")
    seg = np.array([v], dtype=np.int64)
    n = max(abs(v[2] - v[0]), abs(v[3] - v[1]))
    k0, k1 = 0, n

    def code(k):
        x, y = line_pixel(seg, k, ties=ties)[0]
        return outcode(int(x), int(y), width, height)

    c0, c1 = code(k0), code(k1)
    # Each pass fixes one edge for one end; at most four per end.
    while c0 | c1:
        if c0 & c1:
            # Both ends beyond the same edge. Pixel coordinates are monotone
            # along the line, so every pixel between them is beyond it too.
            return None
        if c0:
            k = _first_step(seg, ties, k0, k1, _edge_test(c0, width, height))
            if k is None:
                return None
            k0, c0 = k, code(k)
        else:
            # Walk from the end backwards: the same search on the reversed
            # step order.
            inside = _edge_test(c1, width, height)
            lo, hi = k0, k1
            if not inside(line_pixel(seg, lo, ties=ties)[0]):
                return None
            while lo < hi:
                mid = (lo + hi + 1) // 2
                if inside(line_pixel(seg, mid, ties=ties)[0]):
                    lo = mid
                else:
                    hi = mid - 1
            k1, c1 = lo, code(lo)
    return k0, k1


def clip_line(x0: int, y0: int, x1: int, y1: int, width: int, height: int, *,
              ties: str = "start") -> tuple[int, int, int, int] | None:
    """Clip the line (x0, y0)-(x1, y1) to a ``width`` x ``height`` canvas.

    Returns:
      ``(x0, y0, x1, y1)``: the first and last pixel of
      ``bresenham(x0, y0, x1, y1, ties=ties)`` that are on the canvas, in the
      line's direction; or None when none of its pixels is. Vertical,
      horizontal and single-point lines need no special case.

    Book: ch. 2, p. 22; the worked example (-10, 100)-(150, 300) on a 200 x 200
    canvas clips to (0, 112)-(69, 199) (the book prints (70, 199): errata).
    """
    steps = clip_steps(x0, y0, x1, y1, width, height, ties=ties)
    if steps is None:
        return None
    seg = np.array([[x0, y0, x1, y1]], dtype=np.int64)
    a = line_pixel(seg, steps[0], ties=ties)[0]
    b = line_pixel(seg, steps[1], ties=ties)[0]
    return int(a[0]), int(a[1]), int(b[0]), int(b[1])


def clip_line_pixels(x0: int, y0: int, x1: int, y1: int, width: int, height: int, *,
                     ties: str = "start") -> np.ndarray:
    """The pixels of the line (x0, y0)-(x1, y1) that are on the canvas, found
    without visiting the ones that are not: ``(N, 2)`` int64 (x, y), in order.

    Equal to ``bresenham(...)`` filtered to the canvas, but costs only the
    visible length (plus a bisection per clipped end). Note that
    ``bresenham(*clip_line(...))`` is *not* always the same: a line between
    the clipped ends has a slightly different slope, so it can round
    differently in between.
    """
    steps = clip_steps(x0, y0, x1, y1, width, height, ties=ties)
    if steps is None:
        return np.zeros((0, 2), dtype=np.int64)
    k = np.arange(steps[0], steps[1] + 1)
    seg = np.broadcast_to(np.array([[x0, y0, x1, y1]], dtype=np.int64), (len(k), 4))
    return line_pixel(seg, k, ties=ties)


def draw_line(canvas, x0: int, y0: int, x1: int, y1: int, rgb, *, ties: str = "start") -> int:
    """``CCanvas::DrawLine``, corrected: clip, then set each visible pixel of
    the line (both ends included) to ``rgb`` (red, green, blue bytes).

    Returns:
      the number of pixels written.
    """
    pixels = clip_line_pixels(x0, y0, x1, y1, canvas.width, canvas.height, ties=ties)
    return canvas.set_pixels(pixels, rgb)
