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

    Coordinates below 2**19 take the fast path (:func:`_lines_pixels_lanes`);
    larger ones the exact int64 formula.

    Vectorised NumPy on the host: the output size depends on the data, so
    this is not jittable.
    """
    _check_ties(ties)
    s = _segments(segments)
    steps = line_steps(s)
    size = int(np.abs(s).max(initial=0))
    if size < 2 ** 19:
        return _lines_pixels_lanes(s, steps, ties, size)
    pixels, seg = _lines_pixels_exact(s, steps, ties)
    if size < 2 ** 31:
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


#: Pixels per block in :func:`_lines_pixels_lanes` (its scratch arrays stay in cache).
_BLOCK = 1 << 15


def _lines_pixels_lanes(s, steps, ties, extent):
    """The batch formula, fast, for coordinates below 2**19 in size.

    Every coordinate, x and y alike, is ``floor(m k + c)`` for per-segment
    constants ``m``, ``c``: along the major axis ``m = +-1`` and
    ``c = start + 1/2``; along the minor axis the pixel is
    ``start + sign floor(t)``, ``t = (2 k a + bias) / (2 n)``
    (:func:`line_pixel`), a multiple of ``1/(2n)``, so any value in
    ``(t, t + 1/(2n))`` floors the same: ``m = sign 2a / (2n)`` and
    ``c = start + [sign < 0] + sign (bias + 1/2) / (2n)`` aim at
    ``t + 1/(4n)`` (a negative sign uses ``-floor(t) = floor(-t - d) + 1``,
    ``0 < d <= 1/(2n)``). The constants are in int32 fixed point when the
    values allow (:func:`_fixed_point_lanes`: canvases up to about 1024
    pixels), in float64 otherwise (:func:`_float_lanes`, ~1.5x slower).

    The (x, y) pairs are computed as they are stored, one ``(M, 2)`` array,
    by two ``np.repeat`` of per-segment ``(m_x, m_y)``, ``(c_x, c_y)`` over
    cache-sized blocks: a multiply by the step ramp, an add, and the floor
    written into the result. Within a block ``k`` is counted from the
    block's first pixel, each ``c`` moved by its segment's first slot there.
    """
    count = steps + 1
    end = np.cumsum(count)
    start = end - count
    total = int(end[-1]) if len(end) else 0
    cuts = np.searchsorted(end, np.arange(_BLOCK, total, _BLOCK), side="left") + 1
    bounds = np.unique(np.concatenate([[0], cuts, [len(s)]]))
    k0 = start - np.repeat(start[bounds[:-1]], np.diff(bounds))
    # Per-lane constants as (2, N) rows (x, y): contiguous, so cheap to form.
    ends = np.ascontiguousarray(s.T)
    d = ends[2:] - ends[:2]
    span = np.abs(d)
    major = np.empty(d.shape, dtype=bool)
    major[0] = span[1] < span[0]                           # x-major, as in bresenham
    major[1] = ~major[0]
    two_n = np.maximum(2 * steps, 1)
    two_a = 2 * np.minimum(span[0], span[1])
    bias = np.maximum(steps - 1 if ties == "start" else steps, 0)   # 0 for a point
    n_max = int(steps.max(initial=0))
    frac = max(1, (2 * n_max * (n_max + 1)).bit_length())
    lanes = _fixed_point_lanes if (extent + 1) << frac <= 2 ** 31 else _float_lanes
    m, c = lanes(ends[:2], d < 0, major, two_n, two_a, bias, frac)
    c -= k0 * m
    if m.dtype == np.int32:
        c = (((c + 2 ** 31) & (2 ** 32 - 1)) - 2 ** 31).astype(np.int32)   # wrap, exactly
    m, c = np.ascontiguousarray(m.T), np.ascontiguousarray(c.T)            # (N, 2), as stored
    # The step ramp 0, 0, 1, 1, 2, 2, ... as (k, k) rows.
    ramp = (np.arange(2 * (int(count.max(initial=1)) + _BLOCK), dtype=np.int32) >> 1)
    ramp = ramp.astype(m.dtype, copy=False).reshape(-1, 2)
    floor = m.dtype.kind == "f" and int(s.min(initial=0)) < 0    # else the cast truncates = floors
    out = np.empty((total, 2), dtype=np.int32)
    for s0, s1 in zip(bounds[:-1], bounds[1:]):
        n = count[s0:s1]
        o = int(start[s0])
        pixels = int(end[s1 - 1]) - o
        v = np.repeat(m[s0:s1], n, axis=0)
        v *= ramp[:pixels]
        v += np.repeat(c[s0:s1], n, axis=0)
        if m.dtype == np.int32:
            np.right_shift(v, frac, out=out[o:o + pixels])
        else:
            if floor:
                np.floor(v, out=v)
            np.copyto(out[o:o + pixels], v, casting="unsafe")
    seg = np.repeat(np.arange(len(s), dtype=np.int32), count)
    return out, seg


def _fixed_point_lanes(p0, negative, major, two_n, two_a, bias, frac):
    """:func:`_lines_pixels_lanes`' constants ``(m, c)``, each ``(2, N)``, in
    fixed point with ``frac`` fraction bits (``m`` int32, ``c`` int64), the
    floor a right shift.

    ``m`` and ``c`` are rounded to the nearest ``2**-frac``, which misses
    ``t + 1/(4n)`` by at most ``(n + 1) / 2**(frac + 1)``: less than
    ``1/(4n)`` when ``2**frac > 2 n (n + 1)``. Every value ``m k + c`` lies
    within one pixel of the segment's ends, so below ``(extent + 1) 2**frac``
    in size, which the caller checks fits int32. Moving ``c`` to the block's
    first pixel can leave int32; the caller wraps it, exactly, because the
    sum ``m k + c`` it enters fits.
    """
    one = 1 << frac
    slope = ((two_a << frac) + two_n // 2) // two_n
    offset = (((2 * bias + 1) << frac) + two_n) // (2 * two_n)
    sign = 1 - 2 * negative
    m = sign * _choose(major, one, slope)
    c = (p0 << frac) + _choose(major, one // 2, negative * one + sign * offset)
    return m.astype(np.int32), c


def _float_lanes(p0, negative, major, two_n, two_a, bias, frac):
    """:func:`_lines_pixels_lanes`' constants ``(m, c)`` in float64, the floor
    a cast. The values ``m k + c`` are below 2**20 and at least ``1/(4n)``
    (2**-21) from an integer; float64 misses them by less than 2**-29."""
    offset = (bias + 0.5) / two_n
    sign = 1 - 2 * negative
    m = sign * _choose(major, 1.0, two_a / two_n)
    c = p0 + _choose(major, 0.5, negative + sign * offset)
    return m, c


def _choose(mask, a, b):
    """``np.where(mask, a, b)`` as ``mask a + ~mask b``: exact (one term is
    0), and branch-free, so several times faster on a random mask."""
    return mask * a + ~mask * b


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
