"""Bresenham's line: which pixels a straight line from one pixel to another lights.

Pixel centres sit at integer coordinates; x grows to the right and y grows
down the screen, as on the book's canvas.

Two layers, proved equal by the tests:

- :func:`bresenham`, the book's way: one line, an integer loop with an error
  term ``d`` (no division, no floating point), both ends drawn;
- :func:`lines_pixels`, the fast way: many lines at once, every pixel from a
  closed formula, vectorised.

The rule. Along the longer ("major") axis a line of ``n`` steps visits
``n + 1`` pixels, one per column (or row). At step ``k`` the exact line is at
``k * a / n`` along the shorter ("minor") axis (``a`` its length), and the
pixel is that value rounded to the nearest integer. Only the rounding of an
exact half is a choice:

- ``ties="start"`` (default, the book's ``d > dx`` test): a half rounds back
  towards the start point;
- ``ties="end"`` (scikit-image's ``skimage.draw.line``, test ``d >= 0``): a
  half rounds on, towards the end point.

Both are correct Bresenham lines; they differ only at exact half-pixel ties,
which happen when ``2 k a`` is an odd multiple of ``n``. Neither is symmetric:
drawing a line backwards swaps which pixels win the ties.

Book: ch. 2, pp. 23-25 (``CCanvas::DrawLine``).
"""

from __future__ import annotations

import sys

import numpy as np

TIES = ("start", "end")


def _check_ties(ties: str) -> None:
    if ties not in TIES:
        raise ValueError(f"ties must be one of {TIES}; got {ties!r}")


def _as_int(v, name: str) -> int:
    if isinstance(v, (bool, np.bool_)):
        raise TypeError(f"{name} must be an integer; got {v!r}")
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)) and float(v).is_integer():
        return int(v)
    raise TypeError(f"{name} must be an integer pixel coordinate; got {v!r}")


def bresenham(x0: int, y0: int, x1: int, y1: int, *, ties: str = "start") -> np.ndarray:
    """The pixels of the line from (x0, y0) to (x1, y1), both ends included.

    Integer arithmetic only; all eight octants; a single point when the ends
    coincide. ``ties`` chooses how exact half-pixel ties round (module
    docstring); the default is the book's.

    Returns:
      ``(N, 2)`` int64 array of (x, y), from (x0, y0) to (x1, y1), where
      ``N = max(|x1 - x0|, |y1 - y0|) + 1``.

    Book: ch. 2, pp. 23-25. The printed loop stops one pixel short of the end;
    this one does not (see errata).
    """
    _check_ties(ties)
    x0, y0, x1, y1 = (_as_int(v, n) for v, n in ((x0, "x0"), (y0, "y0"), (x1, "x1"), (y1, "y1")))
    dx, dy = abs(x1 - x0), abs(y1 - y0)
    xinc = 1 if x1 >= x0 else -1
    yinc = 1 if y1 >= y0 else -1
    x, y = x0, y0
    pixels = [(x, y)]
    # d measures, in units of 1/(2 * major), how far the true line has drifted
    # from the pixel row (or column) we are on; step the minor axis once it
    # passes half a pixel.
    d = 0
    if dy < dx:                       # x is the major axis
        for _ in range(dx):
            x += xinc
            d += 2 * dy
            if d > dx or (ties == "end" and d == dx):
                y += yinc
                d -= 2 * dx
            pixels.append((x, y))
    else:                             # y is the major axis (and the diagonal)
        for _ in range(dy):
            y += yinc
            d += 2 * dx
            if d > dy or (ties == "end" and d == dy):
                x += xinc
                d -= 2 * dy
            pixels.append((x, y))
    return np.array(pixels, dtype=np.int64)


def line_steps(segments) -> np.ndarray:
    """Steps along the major axis of each segment: ``max(|dx|, |dy|)``.

    Args:
      segments: ``(N, 4)`` integers ``x0, y0, x1, y1``.
    """
    s = _segments(segments)
    return np.maximum(np.abs(s[:, 2] - s[:, 0]), np.abs(s[:, 3] - s[:, 1]))


def _segments(segments) -> np.ndarray:
    s = np.asarray(segments)
    if s.ndim != 2 or s.shape[1] != 4:
        raise ValueError(f"segments must have shape (N, 4) (x0, y0, x1, y1); got {s.shape}")
    if not np.issubdtype(s.dtype, np.integer):
        if s.size and not np.all(np.isfinite(s) & (s == np.round(s))):
            raise TypeError(f"segments must hold integer pixel coordinates; got dtype {s.dtype}")
        s = s.astype(np.int64)
    return s.astype(np.int64, copy=False)


def line_pixel(segments, k, *, ties: str = "start") -> np.ndarray:
    """Pixel number ``k`` (0 = start) of each segment, by formula, not by loop.

    The minor-axis offset is ``k * a / n`` rounded to the nearest integer, with
    the tie rule of :func:`bresenham`; in integers, ``(2 k a + n - 1) // (2 n)``
    rounds halves down (``"start"``) and ``(2 k a + n) // (2 n)`` rounds them
    up (``"end"``).

    Args:
      segments: ``(N, 4)`` integers; k: integers broadcastable to ``(N,)``.

    Returns:
      ``(N, 2)`` int64 (x, y).
    """
    _check_ties(ties)
    s = _segments(segments)
    k = np.broadcast_to(np.asarray(k, dtype=np.int64), s.shape[:1])
    dx, dy = s[:, 2] - s[:, 0], s[:, 3] - s[:, 1]
    n, a = np.maximum(abs(dx), abs(dy)), np.minimum(abs(dx), abs(dy))
    bias = n - 1 if ties == "start" else n
    minor = (2 * k * a + bias) // np.maximum(2 * n, 1)
    # np.sign is 0 for a zero delta, which is what a point or an axis line needs.
    x_major = abs(dy) < abs(dx)
    x = s[:, 0] + np.sign(dx) * np.where(x_major, k, minor)
    y = s[:, 1] + np.sign(dy) * np.where(x_major, minor, k)
    return np.stack([x, y], axis=-1)


def lines_pixels(segments, *, ties: str = "start") -> tuple[np.ndarray, np.ndarray]:
    """The pixels of many lines at once, the same as :func:`bresenham` per line.

    Args:
      segments: ``(N, 4)`` integers ``x0, y0, x1, y1``.
      ties: as for :func:`bresenham`.

    Returns:
      ``(pixels, segment)``: ``(M, 2)`` (x, y) and the ``(M,)`` index of the
      segment each pixel belongs to. Pixels are grouped by segment, in
      segment order, each segment's from its start to its end; ``M`` is the
      sum of ``steps + 1``. int32 when every coordinate fits in it (the usual
      case: half the memory traffic), int64 otherwise.

    Coordinates below 2**19 take the fast path (:func:`_lines_pixels_packed`);
    larger ones the exact int64 formula.

    Vectorised NumPy on the host: the output size depends on the data, so
    this is not jittable.
    """
    _check_ties(ties)
    s = _segments(segments)
    steps = line_steps(s)
    if int(np.abs(s).max(initial=0)) < 2 ** 19 and sys.byteorder == "little":
        return _lines_pixels_packed(s, steps, ties)
    pixels, seg = _lines_pixels_exact(s, steps, ties)
    if int(np.abs(s).max(initial=0)) < 2 ** 31:
        pixels = pixels.astype(np.int32)
    return pixels, seg


def _lines_pixels_exact(s, steps, ties):
    """The batch formula in int64 integer arithmetic (any size)."""
    count = steps + 1
    total = int(count.sum())
    seg = np.repeat(np.arange(len(s)), count)
    k = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
    dx, dy = s[:, 2] - s[:, 0], s[:, 3] - s[:, 1]
    a = np.minimum(abs(dx), abs(dy))
    bias = steps - 1 if ties == "start" else steps
    minor = (2 * k * a[seg] + bias[seg]) // np.maximum(2 * steps, 1)[seg]
    xm = (abs(dy) < abs(dx))[seg]
    out = np.empty((total, 2), dtype=np.int64)
    out[:, 0] = s[seg, 0] + np.sign(dx)[seg] * np.where(xm, k, minor)
    out[:, 1] = s[seg, 1] + np.sign(dy)[seg] * np.where(xm, minor, k)
    return out, seg


#: Pixels per block in :func:`_lines_pixels_packed` (its scratch arrays stay in cache).
_BLOCK = 1 << 15


def _lines_pixels_packed(s, steps, ties):
    """The batch formula, fast, for coordinates below 2**19 in size.

    Each output pixel, an (x, y) pair of int32, is read as one little-endian
    int64 ``x + 2**32 y``, and that number is computed directly, in float64,
    where it is an exact integer (below 2**53). Per segment it is

        P0 + QK k + QM floor(v),   v = k 2a / (2n) + (bias + 1/2) / (2n),

    with ``P0`` the start pixel, ``k`` the step, ``floor(v)`` the minor
    offset (:func:`line_pixel`'s ``(2 k a + bias) // (2 n)``: the exact ``v``
    is a multiple of ``1/(2n)`` plus ``1/(4n)``, so at least ``1/(4n)`` from
    an integer, and float64 misses it by less than 2**-29) and ``QK``,
    ``QM`` each ``+-1`` or ``+-2**32``: the steps along the major and minor
    axis, in x (low word) or y (high word). A negative x would borrow from y,
    so x is offset by 2**31 and the offset removed afterwards from the low
    word alone (flipping its top bit).

    Per block of segments, every per-segment constant is spread over its
    pixels with ``np.repeat`` (a streaming copy, 4x faster than a gather):
    a dozen passes over cache-sized arrays, and one write of the result.
    """
    count = steps + 1
    end = np.cumsum(count)
    start = end - count
    total = int(end[-1]) if len(end) else 0
    dx, dy = s[:, 2] - s[:, 0], s[:, 3] - s[:, 1]
    x_major = abs(dy) < abs(dx)
    inv = 1.0 / np.maximum(2 * steps, 1)
    slope = 2 * np.minimum(abs(dx), abs(dy)) * inv
    base = ((steps - 1 if ties == "start" else steps) + 0.5) * inv
    high = float(2 ** 32)
    sx, sy = np.sign(dx).astype(np.float64), np.sign(dy).astype(np.float64)
    qk = np.where(x_major, sx, high * sy)
    qm = np.where(x_major, high * sy, sx)
    negative = int(np.minimum(s[:, 0], s[:, 2]).min(initial=0)) < 0
    x_offset = 2 ** 31 if negative else 0
    p0 = (s[:, 0] + x_offset) + high * s[:, 1]
    out = np.empty((total, 2), dtype=np.int32)
    packed = out.view(np.int64).reshape(-1)
    seg = np.repeat(np.arange(len(s), dtype=np.int32), count)
    cuts = np.searchsorted(end, np.arange(_BLOCK, total, _BLOCK), side="left") + 1
    bounds = np.unique(np.concatenate([[0], cuts, [len(s)]]).clip(0, len(s)))
    # Within a block, pixels are numbered from the block's first: shift each
    # segment's constants by its first slot k0 there (for all blocks at once).
    k0 = (start - start[bounds[:-1]][np.searchsorted(bounds, np.arange(len(s)), "right") - 1])
    k0 = k0.astype(np.float64)
    base -= k0 * slope
    p0 -= k0 * qk
    j = np.arange(int(count.max(initial=1)) + _BLOCK + 1, dtype=np.float64)
    for s0, s1 in zip(bounds[:-1], bounds[1:]):
        c = count[s0:s1]
        o = int(start[s0])
        m = int(end[s1 - 1]) - o
        jm = j[:m]
        v = np.repeat(slope[s0:s1], c)
        v *= jm
        v += np.repeat(base[s0:s1], c)
        np.floor(v, out=v)                                 # the minor offset
        v *= np.repeat(qm[s0:s1], c)
        major = np.repeat(qk[s0:s1], c)
        major *= jm
        v += major
        v += np.repeat(p0[s0:s1], c)
        np.copyto(packed[o:o + m], v, casting="unsafe")
    if negative:
        packed ^= 2 ** 31
    return out, seg


def tie_steps(x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
    """The steps ``k`` of a line at which the true line passes exactly half-way
    between two pixels (where ``ties`` matters): ``2 k a`` an odd multiple of
    ``n``. Empty for most lines; never at the two ends."""
    n = max(abs(x1 - x0), abs(y1 - y0))
    a = min(abs(x1 - x0), abs(y1 - y0))
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    k = np.arange(n + 1)
    r = (2 * k * a) % (2 * n)
    return k[r == n]
