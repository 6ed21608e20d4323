"""The fast way: a vectorised z-buffer rasteriser in JAX.

Instead of walking rows, test pixel centres against the triangle's three
*edge functions* (barycentric coordinates before normalising) and keep, per
pixel, the nearest covering face. Two passes:

1. **Visibility** (integer work, not differentiated): every face's bounding
   box is cut into 8 x 8 pixel blocks; blocks go through a loop a chunk at a
   time, each block's 64 pixels are tested against its face's edge functions
   and the covered ones are written into a depth buffer and a face buffer by
   scatter-min. The loop runs as many chunks as the scene has blocks, so
   there is no fixed-size buffer to overflow (the cost grows with the
   faces' bounding-box area, as on a GPU).
2. **Resolve** (differentiable in the depths): each pixel recomputes its
   winning face's barycentric weights and depth.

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
drawn in order and the test is "strictly nearer"). Depths are compared as
computed, not quantised.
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


#: Side of the pixel blocks a face's bounding box is cut into.
BLOCK = 8


def _chunk(height: int, width: int) -> int:
    """Blocks per step of the visibility loop: as many as one face covering
    the whole image has (a power of two, 16 to 512)."""
    n = (-(-height // BLOCK)) * (-(-width // BLOCK))
    return int(min(512, max(16, 1 << (n - 1).bit_length())))


def _setup(xy, z, faces, cull_backfaces):
    """Per face: valid (drawn at all), and the oriented triangle's edge arrays
    (:func:`edge_setup`), area and vertex depths."""
    tri = xy[faces]                                              # (F, 3, 2)
    cross = screen_cross(tri)
    valid = cross != 0
    if cull_backfaces:
        valid &= cross < 0
    otri, swapped = oriented(tri)
    lo, d, s, top_left = edge_setup(otri)
    area = screen_cross(otri)                                    # > 0 where valid
    zf = z[faces]
    zf = jnp.where(swapped[:, None], zf[:, jnp.array([0, 2, 1])], zf)
    return valid, lo, d, s, top_left, area, zf


def _visible(xy, z, faces, *, height, width, cull_backfaces):
    """The visibility pass: ``(H * W,)`` int32, each pixel's nearest covering
    face, ``F`` where there is none."""
    xy, z = jax.lax.stop_gradient(xy), jax.lax.stop_gradient(z)
    n = faces.shape[0]
    valid, lo, d, s, top_left, area, zf = _setup(xy, z, faces, cull_backfaces)
    box = binning.pixel_boxes(xy, faces)                         # the top-left rule's candidates
    x_lo, x_hi = jnp.maximum(box[:, 0], 0), jnp.minimum(box[:, 1], width - 1)
    y_lo, y_hi = jnp.maximum(box[:, 2], 0), jnp.minimum(box[:, 3], height - 1)
    some = valid & (x_hi >= x_lo) & (y_hi >= y_lo)
    nbx = jnp.where(some, (x_hi - x_lo) // BLOCK + 1, 0)
    blocks = nbx * jnp.where(some, (y_hi - y_lo) // BLOCK + 1, 0)
    end = jnp.cumsum(blocks, dtype=jnp.int32)                    # face f owns blocks [end - n_f, end)
    total = end[-1]
    # One row per face, gathered once per block: what its 64 pixels need.
    ftab = jnp.concatenate([lo.reshape(n, 6), d.reshape(n, 6), s, top_left.astype(xy.dtype),
                            area[:, None], zf], axis=1)
    itab = jnp.stack([x_lo, y_lo, x_hi, y_hi, jnp.maximum(nbx, 1), end - blocks], axis=1)
    k = jnp.arange(BLOCK * BLOCK, dtype=jnp.int32)
    kx, ky = k % BLOCK, k // BLOCK
    npix = height * width
    chunk = _chunk(height, width)
    # Which face owns each block: comparing with every face's end is cheap for
    # a few hundred faces (and compiles faster); a binary search beyond.
    search = "compare_all" if n <= 1024 else "scan_unrolled"

    def candidates(i):
        """The pixels of blocks ``i * chunk ...`` that their faces cover, as
        ``(pixel, depth, face)``, each ``(chunk, 64)``; uncovered slots get
        pixel ``npix``."""
        j = i * chunk + jnp.arange(chunk, dtype=jnp.int32)      # block numbers
        f = jnp.minimum(jnp.searchsorted(end, j, side="right", method=search), n - 1)
        it, ft = itab[f], ftab[f]
        r = j - it[:, 5]
        by = r // it[:, 4]
        px = (it[:, 0] + BLOCK * (r - by * it[:, 4]))[:, None] + kx[None]
        py = (it[:, 1] + BLOCK * by)[:, None] + ky[None]        # (chunk, 64)
        inside = (j < total)[:, None] & (px <= it[:, 2:3]) & (py <= it[:, 3:4])
        fx, fy = px.astype(xy.dtype), py.astype(xy.dtype)
        depth = jnp.zeros(inside.shape, xy.dtype)
        for q in range(3):   # edge q as in edge_values, written out: no (..., 3) reductions
            col = lambda m: ft[:, m:m + 1]  # noqa: E731
            e = col(12 + q) * (col(6 + 2 * q) * (fy - col(2 * q + 1))
                               - col(7 + 2 * q) * (fx - col(2 * q)))
            inside &= (e > 0) | ((e == 0) & (col(15 + q) > 0.5))
            depth = depth + (e / col(18)) * col(19 + q)
        # Kept (chunk, 64): flattening here would cost XLA its vectorised loops.
        return (jnp.where(inside, py * width + px, npix), jnp.where(inside, depth, jnp.inf),
                jnp.broadcast_to(f[:, None], inside.shape))

    def step(state):
        # Chunk i's candidates are computed here but written in the next step:
        # passing them through the loop state stores them once, so that the
        # scatter and the comparisons below read the very same depths (XLA
        # would otherwise recompute them inside each consumer).
        i, zbuf, fbuf, (pix, depth, face) = state
        # Nearest first, then the lowest face: a pixel whose depth this chunk
        # lowers forgets its old face; ties keep the lower index.
        old = zbuf.at[pix].get(mode="fill", fill_value=jnp.inf)
        zbuf = zbuf.at[pix].min(depth, mode="drop")
        new = zbuf.at[pix].get(mode="fill", fill_value=jnp.inf)
        fbuf = fbuf.at[jnp.where(new < old, pix, npix)].set(n, mode="drop")
        fbuf = fbuf.at[jnp.where(depth == new, pix, npix)].min(face, mode="drop")
        return i + 1, zbuf, fbuf, candidates(i + 1)

    state = (jnp.int32(0), jnp.full(npix, jnp.inf, xy.dtype), jnp.full(npix, n, jnp.int32),
             candidates(jnp.int32(0)))
    return jax.lax.while_loop(lambda st: st[0] * chunk < total, step, state)[2]


def _bary_planes(tri):
    """Per face ``(F, 3, 2)``, its vertex 0 and the gradients of barycentric
    weights 1 and 2 on the screen: ``b_k(p) = gx_k (px - x0) + gy_k (py -
    y0)`` and ``b_0 = 1 - b_1 - b_2``. Six ``(F,)`` arrays."""
    (x0, y0), (x1, y1), (x2, y2) = (tri[:, i].T for i in range(3))
    area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    # Degenerate faces never win a pixel; keep their (unused) planes finite.
    inv = 1.0 / jnp.where(area != 0, area, 1.0)
    return x0, y0, (y2 - y0) * inv, -(x2 - x0) * inv, -(y1 - y0) * inv, (x1 - x0) * inv


@partial(jax.jit, static_argnames=("height", "width", "cull_backfaces"))
def _rasterize(xy, z, faces, *, height, width, cull_backfaces):
    xy = snap(xy)
    n = faces.shape[0]
    if n == 0:
        return Fragments(jnp.full((height, width), -1, jnp.int32),
                         jnp.zeros((height, width, 3), xy.dtype),
                         jnp.full((height, width), jnp.inf, xy.dtype))
    face = _visible(xy, z, faces, height=height, width=width,
                    cull_backfaces=cull_backfaces).reshape(height, width)
    hit = face < n
    f = jnp.where(hit, face, 0)
    # The resolve: the winning face's barycentric weights at each pixel centre,
    # from per-face planes gathered column by column (one pass over the image).
    x0, y0, g1x, g1y, g2x, g2y = (c[f] for c in _bary_planes(xy[faces]))
    px = jnp.arange(width, dtype=xy.dtype)[None, :] - x0
    py = jnp.arange(height, dtype=xy.dtype)[:, None] - y0
    b1 = jnp.where(hit, g1x * px + g1y * py, 0.0)
    b2 = jnp.where(hit, g2x * px + g2y * py, 0.0)
    b0 = jnp.where(hit, 1.0 - b1 - b2, 0.0)
    zf = z[faces]
    depth = jnp.where(hit, b0 * zf[f, 0] + b1 * zf[f, 1] + b2 * zf[f, 2], jnp.inf)
    # Stacked along a new first axis, then moved: XLA writes each weight as a
    # plain loop (stacking along the last axis interleaves them, unvectorised).
    bary = jnp.moveaxis(jnp.stack([b0, b1, b2]), 0, -1)
    return Fragments(jnp.where(hit, face, -1), bary, depth)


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
    """The most faces any ``tile`` x ``tile`` tile meets, rounded up to a
    multiple of 8: a measure of how crowded the scene is (the tile-binned
    soft rasteriser's capacity). :func:`rasterize` no longer needs it. Not
    jittable (returns a Python int)."""
    xy, _ = _vertices(vertices)
    return binning.capacity_for(_max_tile_count(xy, _faces(faces, xy.shape[0]), height=int(height),
                                                width=int(width), tile=int(tile),
                                                cull_backfaces=bool(cull_backfaces)))


def rasterize(vertices, faces, height: int, width: int, *, cull_backfaces: bool = False,
              tile: int = 16, max_faces_per_tile: int | None = None) -> Fragments:
    """Rasterise triangles into a z-buffer: per pixel, the nearest covering face.

    Jittable as it is (the image size is static); differentiable in the
    depths (the returned ``depth``), not in which face covers a pixel.

    Args:
      vertices: ``(V, 2)`` screen x, y (pixels, y down) or ``(V, 3)`` with a
        depth (smaller is nearer). x and y snap to 1/16 pixel (:func:`snap`).
      faces: ``(F, 3)`` vertex indices.
      height, width: the image size.
      cull_backfaces: drop faces that run clockwise on screen.
      tile, max_faces_per_tile: accepted for callers of the earlier
        tile-binned rasteriser and ignored: this one has no per-tile face
        list (nor any other fixed-size buffer), so it cannot overflow.

    Returns:
      :class:`Fragments` of shape ``(height, width)``.
    """
    del tile, max_faces_per_tile
    xy, z = _vertices(vertices)
    faces = _faces(faces, xy.shape[0])
    z = z.astype(xy.dtype)
    if faces.shape[0]:
        # Pad to power-of-two counts (zero vertices, degenerate faces that
        # cover nothing), so that scenes of similar size share one compiled
        # rasteriser instead of compiling one each.
        nv, nf = _bucket(xy.shape[0]), _bucket(faces.shape[0])
        xy = jnp.concatenate([xy, jnp.zeros((nv - xy.shape[0], 2), xy.dtype)])
        z = jnp.concatenate([z, jnp.zeros(nv - z.shape[0], z.dtype)])
        faces = jnp.concatenate([faces, jnp.zeros((nf - faces.shape[0], 3), faces.dtype)])
    return _rasterize(xy, z, faces, height=int(height), width=int(width),
                      cull_backfaces=bool(cull_backfaces))


def _bucket(n: int) -> int:
    return max(16, 1 << (int(n) - 1).bit_length())


def coverage(vertices, faces, height: int, width: int, **kw) -> jax.Array:
    """``(H, W)`` int32 face index per pixel (-1 for none): :func:`rasterize`'s
    ``face``."""
    return rasterize(vertices, faces, height, width, **kw).face


def shade_flat(fragments: Fragments, face_colours, background=(0.0, 0.0, 0.0)) -> jax.Array:
    """An ``(H, W, C)`` image: each pixel the colour (``(F, C)``) of its face."""
    col = jnp.asarray(face_colours)
    bg = jnp.broadcast_to(jnp.asarray(background, col.dtype), col.shape[1:])
    hit = fragments.face >= 0
    face = jnp.maximum(fragments.face, 0)
    # One channel at a time: XLA vectorises (H, W) gathers, not (H, W, 3) ones.
    return jnp.stack([jnp.where(hit, col[:, c][face], bg[c]) for c in range(col.shape[1])], -1)


def shade_gouraud(fragments: Fragments, faces, vertex_colours,
                  background=(0.0, 0.0, 0.0)) -> jax.Array:
    """An ``(H, W, C)`` image: vertex colours ``(V, C)`` interpolated by the
    barycentric weights (Gouraud shading, the scanline version's result)."""
    col = jnp.asarray(vertex_colours)
    corner = col[jnp.asarray(faces)]                            # (F, 3, C)
    bg = jnp.broadcast_to(jnp.asarray(background, col.dtype), col.shape[1:])
    hit = fragments.face >= 0
    face = jnp.maximum(fragments.face, 0)
    b = [fragments.bary[..., q] for q in range(3)]
    # The three corners summed by hand, one channel at a time (see shade_flat).
    return jnp.stack([jnp.where(hit, b[0] * corner[:, 0, c][face] + b[1] * corner[:, 1, c][face]
                                + b[2] * corner[:, 2, c][face], bg[c])
                      for c in range(col.shape[1])], -1)
