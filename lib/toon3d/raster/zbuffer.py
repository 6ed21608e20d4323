"""The fast way: a vectorised z-buffer rasteriser in JAX.

Instead of walking rows, test every pixel centre against the triangle's
three *edge functions* (barycentric coordinates before normalising) and keep,
per pixel, the nearest covering face. Only faces whose bounding box meets a
pixel's 16 x 16 tile are tested (:mod:`toon3d.raster.binning`).

Same conventions and the same top-left rule as the scanline fill
(:mod:`toon3d.raster.scanline`): a centre exactly on an edge belongs to the
triangle when that edge is a top or a left edge. With the triangle turned so
that ``screen_cross > 0``, the edge a -> b of ``E_ab(p) = (b - a) x (p - a)``
has the inside at ``E > 0``, and it is a top edge when ``dy == 0 and dx > 0``,
a left edge when ``dy < 0``.

Exactness. Vertices first snap to a grid of 1/16 pixel (:func:`snap`, as
GPUs do with their sub-pixel precision). On that grid every product in an
edge function is exact (in float64 for coordinates up to 2**22 pixels; in
float32 for a 256-pixel extent, or for integer vertices up to 4096), so its
sign is exact even when XLA fuses a multiply and a subtract into one FMA,
and the coverage equals :func:`~toon3d.raster.scanline.triangle_pixels` of
the snapped vertices pixel for pixel. Beyond that range each edge is still
evaluated from its lexicographically smaller end, so the two triangles
sharing it compute exactly opposite values: shared edges stay watertight
even where rounding decides.

Depth: smaller is nearer; equal depths go to the lower face index (faces are
drawn in order and the test is "strictly nearer").
"""

from __future__ import annotations

from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp

from toon3d.raster import binning


#: Vertices snap to multiples of 1 / SUBPIXEL of a pixel.
SUBPIXEL = 16


def snap(xy):
    """Round screen positions to the 1/16-pixel grid the rasteriser works on."""
    return jnp.round(xy * SUBPIXEL) / SUBPIXEL


class Fragments(NamedTuple):
    """What the z-buffer keeps per pixel, each ``(H, W, ...)``.

    face: int32 index of the visible face, -1 where none.
    bary: ``(H, W, 3)`` barycentric weights of that face's vertices, in the
      face's own vertex order (0 where no face).
    depth: the interpolated depth (``inf`` where no face).
    """

    face: jax.Array
    bary: jax.Array
    depth: jax.Array


def _vertices(vertices):
    v = jnp.asarray(vertices)
    if v.ndim != 2 or v.shape[1] not in (2, 3):
        raise ValueError(f"vertices must have shape (V, 2) or (V, 3) (x, y[, depth]); got {v.shape}")
    if not jnp.issubdtype(v.dtype, jnp.floating):
        v = v.astype(jnp.result_type(float))
    xy = v[:, :2]
    z = v[:, 2] if v.shape[1] == 3 else jnp.zeros(v.shape[:1], v.dtype)
    return xy, z


def _faces(faces, n_vertices):
    f = jnp.asarray(faces)
    if f.ndim != 2 or f.shape[1] != 3 or not jnp.issubdtype(f.dtype, jnp.integer):
        raise ValueError(f"faces must be an (F, 3) integer array; got {f.dtype} {f.shape}")
    return f.astype(jnp.int32)


def screen_cross(tri):
    """``(b - a) x (c - a)`` of ``(..., 3, 2)`` triangles (y down: negative is
    counter-clockwise on screen, i.e. front-facing)."""
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def oriented(tri):
    """Turn triangles so that ``screen_cross > 0`` by swapping vertices 1 and 2
    where needed. Returns ``(tri, swapped)``."""
    swapped = screen_cross(tri) < 0
    tri = jnp.where(swapped[..., None, None], tri[..., jnp.array([0, 2, 1]), :], tri)
    return tri, swapped


def edge_setup(tri):
    """Per oriented triangle ``(F, 3, 2)`` and per edge (opposite vertex 0, 1,
    2: edges 1->2, 2->0, 0->1): the canonical start ``lo (F, 3, 2)``, the
    vector ``d (F, 3, 2)`` to the other end, the sign ``s (F, 3)`` that turns
    the canonical value into the oriented one, and the top-left flags
    ``(F, 3)``."""
    a = tri[:, jnp.array([1, 2, 0])]
    b = tri[:, jnp.array([2, 0, 1])]
    e = b - a
    top_left = ((e[..., 1] == 0) & (e[..., 0] > 0)) | (e[..., 1] < 0)
    # Evaluate each edge from its lexicographically smaller end, so that the
    # neighbour sharing it gets exactly the negated value.
    a_first = (a[..., 0] < b[..., 0]) | ((a[..., 0] == b[..., 0]) & (a[..., 1] < b[..., 1]))
    lo = jnp.where(a_first[..., None], a, b)
    hi = jnp.where(a_first[..., None], b, a)
    s = jnp.where(a_first, 1.0, -1.0).astype(tri.dtype)
    return lo, hi - lo, s, top_left


def edge_values(lo, d, s, px, py):
    """Edge functions ``(P, K, 3)`` of pixel centres ``(P,)`` against faces
    given by :func:`edge_setup` arrays of shape ``(K, 3, ...)``."""
    rx = px[:, None, None] - lo[None, ..., 0]
    ry = py[:, None, None] - lo[None, ..., 1]
    return s[None] * (d[None, ..., 0] * ry - d[None, ..., 1] * rx)


def _tile_pixels(tile):
    i = jnp.arange(tile * tile, dtype=jnp.int32)
    return i % tile, i // tile


@partial(jax.jit, static_argnames=("height", "width", "tile", "capacity", "cull_backfaces"))
def _rasterize(xy, z, faces, *, height, width, tile, capacity, cull_backfaces):
    xy = snap(xy)
    tri = xy[faces]                                              # (F, 3, 2)
    cross = screen_cross(tri)
    valid = cross != 0
    if cull_backfaces:
        valid &= cross < 0
    boxes = binning.pixel_boxes(xy, faces)
    tile_faces, count = binning.bin_faces(boxes, valid, height=height, width=width,
                                          tile=tile, capacity=capacity)
    otri, swapped = oriented(tri)
    lo, d, s, top_left = edge_setup(otri)
    area = screen_cross(otri)                                    # > 0 where valid
    zf = z[faces]
    zf = jnp.where(swapped[:, None], zf[:, jnp.array([0, 2, 1])], zf)
    rows, cols = binning.tile_grid(height, width, tile)
    lx, ly = _tile_pixels(tile)
    tx = (jnp.arange(rows * cols, dtype=jnp.int32) % cols) * tile
    ty = (jnp.arange(rows * cols, dtype=jnp.int32) // cols) * tile

    def one_tile(args):
        fidx, x0, y0 = args
        f = jnp.maximum(fidx, 0)
        px = (x0 + lx).astype(xy.dtype)
        py = (y0 + ly).astype(xy.dtype)
        e = edge_values(lo[f], d[f], s[f], px, py)               # (P, K, 3)
        inside = jnp.all((e > 0) | ((e == 0) & top_left[f][None]), axis=-1) & (fidx >= 0)[None]
        # Guard the division where the face is unused (area 0).
        safe_area = jnp.where(fidx >= 0, area[f], 1.0)
        bary = e / safe_area[None, :, None]
        depth = jnp.where(inside, jnp.sum(bary * zf[f][None], axis=-1), jnp.inf)
        best = jnp.argmin(depth, axis=1)                         # ties: lowest slot
        hit = jnp.any(inside, axis=1)
        pick = lambda a: jnp.take_along_axis(a, best[:, None], axis=1)[:, 0]  # noqa: E731
        face = jnp.where(hit, f[best], -1)
        b = jnp.take_along_axis(bary, best[:, None, None], axis=1)[:, 0]
        # Back to the face's own vertex order.
        b = jnp.where(swapped[f[best]][:, None], b[:, jnp.array([0, 2, 1])], b)
        return face, jnp.where(hit[:, None], b, 0.0), pick(depth)

    face, bary, depth = jax.lax.map(one_tile, (tile_faces, tx, ty), batch_size=16)

    def image(a):
        a = a.reshape((rows, cols, tile, tile) + a.shape[2:])
        a = jnp.moveaxis(a, 2, 1).reshape((rows * tile, cols * tile) + a.shape[4:])
        return a[:height, :width]

    return Fragments(image(face), image(bary), image(depth)), jnp.max(count)


@partial(jax.jit, static_argnames=("height", "width", "tile", "cull_backfaces"))
def _max_tile_count(xy, faces, *, height, width, tile, cull_backfaces):
    xy = snap(xy)
    tri = xy[faces]
    cross = screen_cross(tri)
    valid = (cross != 0) & ((cross < 0) if cull_backfaces else True)
    _, count = binning.bin_faces(binning.pixel_boxes(xy, faces), valid, height=height,
                                 width=width, tile=tile, capacity=1)
    return jnp.max(count)


def faces_per_tile(vertices, faces, height: int, width: int, *, tile: int = 16,
                   cull_backfaces: bool = False) -> int:
    """The most faces any tile meets, rounded up to a multiple of 8: the
    ``max_faces_per_tile`` that :func:`rasterize` needs for this scene (pass
    it to run under ``jax.jit``). Not jittable (returns a Python int)."""
    xy, _ = _vertices(vertices)
    return binning.capacity_for(_max_tile_count(xy, _faces(faces, xy.shape[0]), height=int(height),
                                                width=int(width), tile=int(tile),
                                                cull_backfaces=bool(cull_backfaces)))


def rasterize(vertices, faces, height: int, width: int, *, cull_backfaces: bool = False,
              tile: int = 16, max_faces_per_tile: int | None = None) -> Fragments:
    """Rasterise triangles into a z-buffer: per pixel, the nearest covering face.

    Args:
      vertices: ``(V, 2)`` screen x, y (pixels, y down) or ``(V, 3)`` with a
        depth (smaller is nearer). x and y snap to 1/16 pixel (:func:`snap`).
      faces: ``(F, 3)`` vertex indices.
      height, width: the image size.
      cull_backfaces: drop faces that run clockwise on screen.
      tile: the binning tile size.
      max_faces_per_tile: the capacity of a tile's face list. None measures
        it from the data first (not possible under an outer ``jax.jit``: pass
        it there).

    Returns:
      :class:`Fragments` of shape ``(height, width)``.

    Raises:
      BufferOverflow: a tile meets more than ``max_faces_per_tile`` faces
        (under jit: when the compiled code runs).
    """
    xy, z = _vertices(vertices)
    faces = _faces(faces, xy.shape[0])
    opts = dict(height=int(height), width=int(width), tile=int(tile),
                cull_backfaces=bool(cull_backfaces))
    if max_faces_per_tile is None:
        if isinstance(xy, jax.core.Tracer):
            raise ValueError("max_faces_per_tile must be given when rasterize is traced "
                             "(inside jit, grad or vmap)")
        max_faces_per_tile = faces_per_tile(xy, faces, height, width, tile=tile,
                                            cull_backfaces=cull_backfaces)
    frags, needed = _rasterize(xy, z, faces, capacity=int(max_faces_per_tile), **opts)
    binning.report_overflow(needed, int(max_faces_per_tile), what="rasterize: a tile's face list",
                            option="max_faces_per_tile")
    return frags


def coverage(vertices, faces, height: int, width: int, **kw) -> jax.Array:
    """``(H, W)`` int32 face index per pixel (-1 for none): :func:`rasterize`'s
    ``face``."""
    return rasterize(vertices, faces, height, width, **kw).face


def shade_flat(fragments: Fragments, face_colours, background=(0.0, 0.0, 0.0)) -> jax.Array:
    """An ``(H, W, 3)`` image: each pixel the colour (``(F, 3)``) of its face."""
    col = jnp.asarray(face_colours)
    bg = jnp.broadcast_to(jnp.asarray(background, col.dtype), col.shape[1:])
    hit = fragments.face >= 0
    return jnp.where(hit[..., None], col[jnp.maximum(fragments.face, 0)], bg)


def shade_gouraud(fragments: Fragments, faces, vertex_colours,
                  background=(0.0, 0.0, 0.0)) -> jax.Array:
    """An ``(H, W, 3)`` image: vertex colours ``(V, 3)`` interpolated by the
    barycentric weights (Gouraud shading, the scanline version's result)."""
    col = jnp.asarray(vertex_colours)
    f = jnp.asarray(faces)[jnp.maximum(fragments.face, 0)]     # (H, W, 3)
    c = jnp.sum(fragments.bary[..., None] * col[f], axis=-2)
    bg = jnp.broadcast_to(jnp.asarray(background, col.dtype), col.shape[1:])
    return jnp.where((fragments.face >= 0)[..., None], c, bg)
