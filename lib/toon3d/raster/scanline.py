"""Filling triangles row by row, the book's way: flat, Gouraud and textured.

Conventions (the book's canvas):

- screen x grows to the right, y grows **down**; pixel (x, y) has its centre
  at the integer point (x, y);
- a triangle is *front-facing* when its vertices run counter-clockwise as you
  look at the screen. With y down that is a **negative** :func:`screen_cross`
  (the same test as the book's ``CPolygon::Facing``). Filling ignores the
  winding; culling is the separate step :func:`is_front_facing`.

The fill rule (top-left). A pixel is covered when its centre is inside the
triangle, or exactly on a *top* edge (horizontal, the triangle below it) or
a *left* edge (the triangle to its right). Centres on bottom or right edges
belong to the neighbour. Two triangles sharing an edge therefore cover no
pixel twice and leave no gap between them, and a mesh covers every pixel
under it exactly once. For one row this is the half-open span
``x_left <= x < x_right``, and the rows are ``y_top <= y < y_bottom``: so
``ceil`` of each crossing gives the first pixel in, and of each far end the
first pixel out.

The split (Figure 2.5). Sort the vertices by y; the middle one splits the
triangle into an upper part and a lower part, each with a horizontal side
through D, the point of the long (top-to-bottom) edge at the middle vertex's
height. One side of every row is on the long edge, the other on the upper or
lower short edge.

Arithmetic. Crossings are computed exactly with :class:`fractions.Fraction`
(floats and ints convert to fractions without rounding), so the rule holds at
every exact tie. Colours and texture coordinates are interpolated in floating
point. One triangle at a time, readable beside the book; the batch form is
:func:`toon3d.raster.triangles_pixels` and the vectorised JAX form is
:func:`toon3d.raster.rasterize`.

Book: ch. 2, pp. 26-31 (``CPolygon``, ``DrawFlat``; worked example p. 28).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np


def _point(p, name="vertex") -> tuple[Fraction, Fraction]:
    if len(p) < 2:
        raise ValueError(f"{name} must be (x, y); got {p!r}")
    try:
        x, y = Fraction(p[0]), Fraction(p[1])
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must hold finite numbers; got {p!r}") from None
    return x, y


def screen_cross(a, b, c):
    """``(b - a) x (c - a)`` in screen coordinates (y down): twice the signed
    area, **negative** when a, b, c run counter-clockwise on screen."""
    (ax, ay), (bx, by), (cx, cy) = (_point(p) for p in (a, b, c))
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def is_front_facing(a, b, c) -> bool:
    """True when a, b, c run counter-clockwise as seen on the screen (the
    book's ``Facing``). A degenerate triangle faces neither way (False)."""
    return screen_cross(a, b, c) < 0


def split_triangle(a, b, c):
    """The book's split of a triangle at its middle vertex (Figure 2.5).

    Returns:
      ``(top, middle, bottom, d)``: the vertices sorted by y (ties keep their
      order) and D, the point of the top-bottom edge at the middle vertex's
      y, as float (x, y) pairs. For a triangle with a horizontal side D is
      that side's other end.

    Book: ch. 2, p. 28; A(28, 16), B(268, 76), C(150, 291) give D = (54.62, 76).
    """
    top, mid, bot = sorted((_point(p) for p in (a, b, c)), key=lambda p: p[1])
    if bot[1] == top[1]:
        dx = top[0]
    else:
        dx = top[0] + (mid[1] - top[1]) * (bot[0] - top[0]) / (bot[1] - top[1])
    as_float = lambda p: (float(p[0]), float(p[1]))  # noqa: E731
    return as_float(top), as_float(mid), as_float(bot), (float(dx), float(mid[1]))


def _x_at(p, q, y):
    """x of the edge p-q at height y (p, q not level): x as a function of y, so
    that a vertical edge needs no special case."""
    return p[0] + (y - p[1]) * (q[0] - p[0]) / (q[1] - p[1])


def _edges_at(top, mid, bot, y):
    """(long-edge x, short-edge x, the short edge's ends) at row y."""
    short = (top, mid) if y < mid[1] else (mid, bot)
    return _x_at(top, bot, y), _x_at(*short, y), short


def triangle_spans(a, b, c) -> list[tuple[int, int, int]]:
    """The rows of pixels a triangle covers, top-left rule, any winding.

    Returns:
      ``[(y, x_start, x_stop), ...]`` from the top row down; each row covers
      ``x_start <= x < x_stop`` (the book's ``HorzLine`` calls, half-open).
      Rows with no pixel are left out.
    """
    top, mid, bot = sorted((_point(p) for p in (a, b, c)), key=lambda p: p[1])
    if screen_cross(top, mid, bot) == 0:
        return []                                   # no area, no pixels
    # Is the middle vertex left of the long edge? Then the short edges are
    # the left side of every row.
    mid_left = mid[0] < _x_at(top, bot, mid[1])
    spans = []
    for y in range(math.ceil(top[1]), math.ceil(bot[1])):
        x_long, x_short, _ = _edges_at(top, mid, bot, y)
        xl, xr = (x_short, x_long) if mid_left else (x_long, x_short)
        x0, x1 = math.ceil(xl), math.ceil(xr)
        if x1 > x0:
            spans.append((y, x0, x1))
    return spans


def triangle_pixels(a, b, c) -> np.ndarray:
    """The pixels a triangle covers under the top-left rule (module docstring),
    whatever its winding: ``(N, 2)`` int64 (x, y), row by row from the top,
    left to right. Empty for a triangle with no area."""
    out = [(x, y) for y, x0, x1 in triangle_spans(a, b, c) for x in range(x0, x1)]
    return np.array(out, dtype=np.int64).reshape(-1, 2)


def polygon_pixels(points) -> np.ndarray:
    """The pixels of a convex polygon (the book's triangles and quads), as the
    fan of triangles (p0, p_i, p_i+1) that ``DrawFlat`` draws one by one.
    The top-left rule makes the fan's shared edges seamless, so each pixel
    appears once."""
    pts = list(points)
    if len(pts) < 3:
        raise ValueError(f"a polygon needs at least 3 points; got {len(pts)}")
    parts = [triangle_pixels(pts[0], pts[i], pts[i + 1]) for i in range(1, len(pts) - 1)]
    return np.concatenate(parts, axis=0)


def interpolate_triangle(a, b, c, values, *, w=None):
    """Per-pixel values interpolated across a triangle, scanline by scanline.

    Each row's two ends get values interpolated along their edges, and the
    pixels between get values interpolated between the ends. This is what
    Gouraud shading does with colours and texture mapping with (u, v).

    Args:
      a, b, c: the screen vertices (x, y).
      values: ``(3, C)`` values at a, b, c.
      w: optional ``(3,)`` positive depths (the w of each vertex after the
        perspective transform). Given, interpolation is perspective-correct:
        ``value / w`` and ``1 / w`` are what vary linearly on screen. Without
        it the interpolation is affine in screen space.

    Returns:
      ``(pixels, values)``: ``(N, 2)`` int64, as :func:`triangle_pixels`, and
      ``(N, C)`` float64.
    """
    vals = np.asarray(values, dtype=np.float64)
    if vals.ndim != 2 or vals.shape[0] != 3:
        raise ValueError(f"values must have shape (3, C); got {vals.shape}")
    if w is not None:
        w = np.asarray(w, dtype=np.float64)
        if w.shape != (3,) or not np.all(w > 0):
            raise ValueError(f"w must be 3 positive depths; got {w!r}")
        # Carry value/w and 1/w; divide back at each pixel.
        vals = np.concatenate([vals / w[:, None], 1.0 / w[:, None]], axis=1)
    pts = [_point(p) for p in (a, b, c)]
    table = {pts[i]: vals[i] for i in range(3)}
    order = sorted(range(3), key=lambda i: pts[i][1])
    top, mid, bot = (pts[i] for i in order)
    pixels, out = [], []
    if screen_cross(top, mid, bot) != 0:
        mid_left = mid[0] < _x_at(top, bot, mid[1])

        def along(p, q, y):                      # the value on edge p-q at row y
            t = float((y - p[1]) / (q[1] - p[1]))
            return (1 - t) * table[p] + t * table[q]

        for y in range(math.ceil(top[1]), math.ceil(bot[1])):
            x_long, x_short, short = _edges_at(top, mid, bot, y)
            v_long, v_short = along(top, bot, y), along(*short, y)
            (xl, vl), (xr, vr) = (((x_short, v_short), (x_long, v_long)) if mid_left
                                  else ((x_long, v_long), (x_short, v_short)))
            for x in range(math.ceil(xl), math.ceil(xr)):
                s = float((x - xl) / (xr - xl))
                pixels.append((x, y))
                out.append((1 - s) * vl + s * vr)
    pixels = np.array(pixels, dtype=np.int64).reshape(-1, 2)
    out = np.array(out, dtype=np.float64).reshape(-1, vals.shape[1])
    if w is not None:
        out = out[:, :-1] / out[:, -1:]
    return pixels, out


def shaded_triangle(a, b, c, colours):
    """A Gouraud-shaded triangle: ``colours`` ``(3, 3)`` RGB in [0, 1] at the
    vertices, interpolated across (:func:`interpolate_triangle`).

    Returns:
      ``(pixels (N, 2), colours (N, 3))``.
    """
    return interpolate_triangle(a, b, c, colours)


def sample_nearest(texture, uv) -> np.ndarray:
    """Nearest-texel lookup. ``texture`` is ``(h, w, C)``; ``uv`` ``(N, 2)`` in
    [0, 1], u across and v down the texture image (its first row is v = 0).
    Texel (i, j) covers ``[i/w, (i+1)/w) x [j/h, (j+1)/h)``; coordinates
    outside [0, 1] are clamped to the border texel."""
    tex = np.asarray(texture)
    uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    h, w = tex.shape[:2]
    i = np.clip(np.floor(uv[:, 0] * w).astype(np.int64), 0, w - 1)
    j = np.clip(np.floor(uv[:, 1] * h).astype(np.int64), 0, h - 1)
    return tex[j, i]


def textured_triangle(a, b, c, uv, texture, *, w=None):
    """A textured triangle: ``uv`` ``(3, 2)`` texture coordinates at the
    vertices, interpolated affinely (``w=None``) or perspective-correctly
    (``w`` the vertices' depths), then looked up with :func:`sample_nearest`.

    Returns:
      ``(pixels (N, 2), colours (N, C))``, and the interpolated ``uv (N, 2)``
      as a third item, so that the two interpolations can be compared.
    """
    pixels, uvs = interpolate_triangle(a, b, c, uv, w=w)
    return pixels, sample_nearest(texture, uvs), uvs


def paint(image, pixels, colours) -> np.ndarray:
    """A copy of ``image`` (``(H, W, C)``) with ``colours`` (``(N, C)`` or one
    ``(C,)`` colour) written at ``pixels`` (``(N, 2)`` x, y); pixels off the
    image are skipped, later pixels overwrite earlier ones."""
    img = np.array(image, dtype=np.float64, copy=True)
    p = np.asarray(pixels, dtype=np.int64).reshape(-1, 2)
    col = np.broadcast_to(np.asarray(colours, dtype=np.float64), (len(p), img.shape[2]))
    ok = (p[:, 0] >= 0) & (p[:, 0] < img.shape[1]) & (p[:, 1] >= 0) & (p[:, 1] < img.shape[0])
    img[p[ok, 1], p[ok, 0]] = col[ok]
    return img


def coverage_counts(triangles, height: int, width: int) -> np.ndarray:
    """How many of ``triangles`` (``(F, 3, 2)`` screen vertices) cover each
    pixel of a ``height`` x ``width`` image, by :func:`triangle_pixels`:
    ``(H, W)`` int. A watertight mesh gives 1 under it and 0 elsewhere."""
    count = np.zeros((height, width), dtype=np.int64)
    for tri in np.asarray(triangles):
        p = triangle_pixels(*tri)
        ok = (p[:, 0] >= 0) & (p[:, 0] < width) & (p[:, 1] >= 0) & (p[:, 1] < height)
        np.add.at(count, (p[ok, 1], p[ok, 0]), 1)
    return count
