"""Many triangles filled at once: the scanline fill, vectorised over rows.

The same rule and the same split as :mod:`toon3d.raster.scanline` (top-left,
pixel centres at integers, rows ``y_top <= y < y_bottom``, spans
``ceil(x_left) <= x < ceil(x_right)``), but every (triangle, row) pair is
computed at once with integer floor division, then every span is expanded
into its pixels at once. Vertices must be integers, like the book's screen
coordinates (``POINT3D::sx, sy``), so the arithmetic is exact.

Vectorised NumPy on the host: the output size depends on the data, so this is
not jittable. For float vertices, depth and barycentrics use
:func:`toon3d.raster.rasterize`.
"""

from __future__ import annotations

import numpy as np


def _ceil_div(p, q):
    """ceil(p / q) for integer arrays, q > 0."""
    return -((-p) // q)


def _triangles(triangles) -> np.ndarray:
    t = np.asarray(triangles)
    if t.ndim != 3 or t.shape[1:] != (3, 2):
        raise ValueError(f"triangles must have shape (F, 3, 2); got {t.shape}")
    if not np.issubdtype(t.dtype, np.integer):
        if t.size and not np.all(np.isfinite(t) & (t == np.round(t))):
            raise TypeError("triangles_pixels needs integer screen coordinates; "
                            f"got dtype {t.dtype} with fractional values (use rasterize)")
    return t.astype(np.int64)


def triangles_spans(triangles):
    """Every covered row of every triangle: ``(tri, y, x_start, x_stop)``, four
    ``(R,)`` int64 arrays, grouped by triangle and top row first; each row covers
    ``x_start <= x < x_stop``. Rows with no pixel are dropped."""
    t = _triangles(triangles)
    order = np.argsort(t[:, :, 1], axis=1, kind="stable")
    s = np.take_along_axis(t, order[:, :, None], axis=1)          # sorted by y
    (x0, y0), (x1, y1), (x2, y2) = (s[:, i].T for i in range(3))
    cross = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    rows = np.where(cross != 0, y2 - y0, 0)                      # y0 <= y < y2
    tri = np.repeat(np.arange(len(t)), rows)
    y = np.arange(int(rows.sum())) - np.repeat(np.cumsum(rows) - rows, rows) + y0[tri]
    X0, Y0, X1, Y1, X2, Y2 = (v[tri] for v in (x0, y0, x1, y1, x2, y2))
    # Long edge top -> bottom; short edge top -> mid above the middle vertex,
    # mid -> bottom from it down. Numerator and denominator of each crossing.
    long_num = X0 * (Y2 - Y0) + (y - Y0) * (X2 - X0)
    upper = y < Y1
    pa_x, pa_y = np.where(upper, X0, X1), np.where(upper, Y0, Y1)
    pb_x, pb_y = np.where(upper, X1, X2), np.where(upper, Y1, Y2)
    short_den = pb_y - pa_y                                        # > 0 on these rows
    short_num = pa_x * short_den + (y - pa_y) * (pb_x - pa_x)
    x_long = _ceil_div(long_num, Y2 - Y0)
    x_short = _ceil_div(short_num, short_den)
    # A negative cross (counter-clockwise on screen, y down) puts the middle
    # vertex, and so the short edges, on the left.
    mid_left = (cross < 0)[tri]
    xs = np.where(mid_left, x_short, x_long)
    xe = np.where(mid_left, x_long, x_short)
    keep = xe > xs
    return tri[keep], y[keep], xs[keep], xe[keep]


def triangles_pixels(triangles) -> tuple[np.ndarray, np.ndarray]:
    """The pixels of many triangles, each as :func:`~toon3d.raster.scanline.
    triangle_pixels` gives them (top-left rule, any winding).

    Args:
      triangles: ``(F, 3, 2)`` integer screen vertices (x, y).

    Returns:
      ``(pixels, triangle)``: ``(M, 2)`` int64 (x, y), grouped by triangle,
      row by row, left to right; and the ``(M,)`` int64 triangle of each.
    """
    tri, y, xs, xe = triangles_spans(triangles)
    n = xe - xs
    total = int(n.sum())
    span = np.repeat(np.arange(len(n)), n)
    out = np.empty((total, 2), dtype=np.int64)
    out[:, 0] = np.arange(total) - np.repeat(np.cumsum(n) - n - xs, n)
    out[:, 1] = y[span]
    return out, tri[span]
