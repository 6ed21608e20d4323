"""The book's chapter 2 routines transcribed as printed, bugs included.

These exist to *show* the errata (``chapters/errata.toml``), never to draw
with: use :mod:`toon3d.raster.clip`, :mod:`toon3d.raster.lines` and
:mod:`toon3d.raster.scanline` instead. Each function follows the printed
C++ statement by statement and imitates C where Python differs:

- ``(int)`` of a double truncates towards zero (:func:`c_int`); of an
  infinity or NaN it is undefined behaviour, reported as
  :class:`UndefinedBehaviour`;
- doubles divide as IEEE 754 does (``x / 0.0`` is ``inf``, ``0 / 0.0`` NaN),
  which is what the book's Visual C++ did;
- ``(BYTE)`` keeps the low 8 bits, and binds tighter than ``>>``;
- pointers are byte offsets into the canvas's ``bits``; a write outside them
  (memory corruption in C) raises :class:`OutOfBuffer`;
- an uninitialised variable has whatever value you pass in.

Book: ch. 2, p. 22 (``CCanvas::Clip``), pp. 23-24 (``CCanvas::DrawLine``),
pp. 30-31 (``CPolygon::DrawFlat``).
"""

from __future__ import annotations

import math

import numpy as np


class UndefinedBehaviour(ArithmeticError):
    """The printed code does something C++ leaves undefined."""


class OutOfBuffer(IndexError):
    """The printed code writes outside the canvas's bytes."""


class DidNotFinish(RuntimeError):
    """The printed loop was still going after its pass limit; ``trace`` holds
    the passes made."""

    def __init__(self, message, trace):
        super().__init__(message)
        self.trace = trace


def c_int(v: float) -> int:
    """C's ``(int)`` of a double: truncate towards zero."""
    if not math.isfinite(v):
        raise UndefinedBehaviour(f"(int) of {v!r} is undefined behaviour in C++")
    return int(v)


def c_div(a: float, b: float) -> float:
    """IEEE 754 double division, as Visual C++ performs it (no trap)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.float64(a) / np.float64(b))


def clip(xs: int, ys: int, xe: int, ye: int, width: int, height: int, *,
         garbage=(1, 1), max_loops: int = 100):
    """``CCanvas::Clip`` as printed.

    Args:
      xs, ys, xe, ye: the line (ints).
      width, height: the canvas (the book's ``m_width``, ``m_height``).
      garbage: the values the uninitialised ``cs`` and ``ce`` happen to hold
        when ``while (cs|ce)`` first reads them. Anything non-zero enters the
        loop (what the book's printout shows); ``(0, 0)`` skips it.
      max_loops: give up (:class:`DidNotFinish`) after this many passes.

    Returns:
      ``(visible, (xs, ys, xe, ye), trace)``: the function's result, the
      endpoints as it leaves them, and one ``(cs, ce, (xs, ys), (xe, ye))``
      per pass, as in the book's printout.
    """
    cs, ce = garbage
    m = c_div(ye - ys, xe - xs)               # slope; xe == xs divides by zero
    trace = []
    loops = 0
    while cs | ce:                            # first test reads cs, ce unset
        loops += 1
        if loops > max_loops:
            raise DidNotFinish(f"the printed Clip did not finish in {max_loops} passes", trace)
        cs = (xs < 0) << 3 | (xs >= width) << 2 | (ys < 0) << 1 | (ys >= height)
        ce = (xe < 0) << 3 | (xe >= width) << 2 | (ye < 0) << 1 | (ye >= height)
        trace.append((cs, ce, (xs, ys), (xe, ye)))
        if cs & ce:
            return False, (xs, ys, xe, ye), trace
        if cs:
            if cs & 8:
                ys -= c_int(xs * m); xs = 0                                  # noqa: E702
            elif cs & 4:
                ys += c_int((width - xs) * m); xs = width - 1                # noqa: E702
            elif cs & 2:
                xs -= c_int(c_div(ys, m)); ys = 0                            # noqa: E702
            elif cs & 1:
                xs += c_int(c_div(height - ys, m)); ys = height - 1          # noqa: E702
        if ce:
            if ce & 8:
                ye += c_int((0 - xe) * m); xe = 0                            # noqa: E702
            elif ce & 4:
                ye += c_int((width - xe) * m); xe = width - 1                # noqa: E702
            elif ce & 2:
                xe += c_int(c_div(0 - ye, m)); ye = 0                        # noqa: E702
            elif ce & 1:
                xe += c_int(c_div(height - ye, m)); ye = height - 1          # noqa: E702
    return True, (xs, ys, xe, ye), trace


def colour_bytes(col: int) -> tuple[int, int, int]:
    """DrawLine's colour extraction as printed, ``green = (BYTE)(col&0xFF00)>>8``:
    the cast keeps the low byte of ``col & 0xFF00`` (always 0) before the
    shift, so green and blue are always 0."""
    red = (col & 0xFF) & 0xFF                # (BYTE) col&0xFF: cast, then mask
    green = ((col & 0xFF00) & 0xFF) >> 8     # (BYTE)(col&0xFF00), then >> 8
    blue = ((col & 0xFF0000) & 0xFF) >> 16
    return red, green, blue


def draw_line_loop(xs: int, ys: int, xe: int, ye: int) -> list[tuple[int, int]]:
    """The (x, y) that DrawLine's loop plots, tracking its ``x`` and ``y``
    variables (not its pointer): the algorithm as the text explains it.
    Clipping is left out. The loop stops when it *reaches* the end, before
    plotting it."""
    x, y = xs, ys
    dx, dy = xe - xs, ye - ys
    xinc = yinc = 1
    if dx < 0:
        xinc, dx = -1, -dx
    if dy < 0:
        yinc, dy = -1, -dy
    d = 0
    out = []
    if dy < dx:
        c, m = 2 * dx, 2 * dy
        while x != xe:
            out.append((x, y))
            x += xinc
            d += m
            if d > dx:
                y += yinc
                d -= c
    else:
        c, m = 2 * dy, 2 * dx
        while y != ye:
            out.append((x, y))
            y += yinc
            d += m
            if d > dy:
                x += xinc
                d -= c
    return out


def draw_line(canvas, xs: int, ys: int, xe: int, ye: int, col: int, *, garbage=(1, 1)):
    """``CCanvas::DrawLine`` as printed, writing bytes into a 24-bit ``canvas``
    through its pointer arithmetic, after the printed :func:`clip`.

    Returns:
      the byte offsets written, in order.

    Raises:
      OutOfBuffer: a write falls outside ``canvas.bits`` (the printed row step
        goes the wrong way; in C this corrupts memory).
    """
    if canvas.bit_depth != 24:
        raise ValueError("the printed DrawLine only has a 24-bit case")
    visible, (xs, ys, xe, ye), _ = clip(xs, ys, xe, ye, canvas.width, canvas.height,
                                        garbage=garbage)
    if not visible:
        return []
    bits = canvas.bits
    written = []

    def put(p, v, add=False):
        if not 0 <= p < bits.size:
            raise OutOfBuffer(f"the printed DrawLine writes byte {p}, outside the "
                              f"{bits.size}-byte canvas")
        bits[p] = (int(bits[p]) + v) & 0xFF if add else v
        written.append(p)

    width = canvas.storage_width
    x, y = xs, ys
    dx, dy = xe - xs, ye - ys
    ptr = canvas.pixel_address(x, y)
    xinc = yinc = 1
    if dx < 0:
        xinc, dx = -1, -dx
    if dy < 0:
        yinc, dy, width = -1, -dy, -width
    red, green, blue = colour_bytes(col)
    d = 0
    if dy < dx:
        c, m = 2 * dx, 2 * dy
        while x != xe:
            put(ptr, blue); put(ptr + 1, green); put(ptr + 2, red)             # noqa: E702
            ptr += 3
            x += xinc
            d += m
            if xinc < 0:
                ptr -= 6
            if d > dx:
                y += yinc
                d -= c
                ptr -= width                 # y grew, but the pointer goes up a row
    else:
        c, m = 2 * dy, 2 * dx
        while y != ye:
            put(ptr, blue); put(ptr + 1, green)                                  # noqa: E702
            ptr += 2
            put(ptr, red, add=True)          # *ptr+=red: adds, and does not advance
            y += yinc
            d += m
            ptr -= width
            ptr -= 2
            if d > dy:
                x += xinc
                d -= c
                ptr += 3 * xinc
    return written


def draw_flat_rows(points, *, epsilon: float = 1e-6, facing: bool = False):
    """The ``HorzLine(buf, (int)u, (int)v, i)`` calls of ``CPolygon::DrawFlat``
    for a triangle or quad of integer screen points, as printed (with
    ``int x[3], y[3]`` for the undeclared ``c`` and ``i--`` for ``i-``).

    Args:
      points: 3 or 4 (x, y) integer screen points (``pts[i].sx, .sy``).
      epsilon: the value of the unprinted ``EPSILON`` that replaces a zero x
        distance (a vertical edge).
      facing: if True, return no rows when the points wind clockwise on
        screen (the printed ``if (!Facing()) return;``); default off, to look
        at the fill alone.

    Returns:
      a list of ``(y, x1, x2)``: one call per row, in the order made.
    """
    pts = [(int(p[0]), int(p[1])) for p in points]
    if facing and _screen_cross(pts[0], pts[1], pts[2]) > 0:
        return []
    rows = []
    count = 1
    while count < len(pts) - 1:
        x = [pts[0][0], pts[count][0], pts[count + 1][0]]
        y = [pts[0][1], pts[count][1], pts[count + 1][1]]
        mx = 1 if y[0] < y[1] else 0
        mx = 2 if y[mx] < y[2] else mx
        mn = 0 if y[0] < y[1] else 1
        mn = mn if y[mn] < y[2] else 2
        md = 3 - (mx + mn)
        q = float(x[mx] - x[mn]) or epsilon
        m2 = (y[mx] - y[mn]) / q
        d2 = y[mx] - m2 * x[mx]
        if y[mx] != y[mn]:
            q = float(x[md] - x[mx]) or epsilon
            m1 = (y[md] - y[mx]) / q
            d1 = y[md] - m1 * x[md]
            for i in range(y[mx], y[md], -1):
                u, v = (i - d1) / m1, (i - d2) / m2
                rows.append((i, c_int(u), c_int(v)))
        if y[md] != y[mn]:
            q = float(x[md] - x[mn]) or epsilon
            m1 = (y[md] - y[mn]) / q
            d1 = y[md] - m1 * x[md]
            for i in range(y[md], y[mn], -1):
                u, v = (i - d1) / m1, (i - d2) / m2
                rows.append((i, c_int(u), c_int(v)))
        count += 1
    return rows


def _screen_cross(a, b, c) -> int:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def draw_flat_pixels(points, *, epsilon: float = 1e-6, facing: bool = False) -> np.ndarray:
    """The pixels DrawFlat paints, assuming the unprinted ``HorzLine`` fills
    from the smaller to the larger x, both included: ``(N, 2)`` int (x, y),
    a pixel once per time it is painted."""
    out = [(x, y) for y, u, v in draw_flat_rows(points, epsilon=epsilon, facing=facing)
           for x in range(min(u, v), max(u, v) + 1)]
    return np.array(out, dtype=np.int64).reshape(-1, 2)
