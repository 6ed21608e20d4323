"""Placing objects in the world and on the screen: pivots, scaling,
translation, 4x4 homogeneous matrices and the perspective transform.

Book: chapter 1, "Rotation about a point other than the origin" to "Using
4x4 matrix representations" (pp. 11-13).

Matrices act on **column vectors**: ``p' = M @ p``, with the translation in
the last column of a 4x4 matrix. The book prints its 4x4 matrix with the
translation in the bottom row, which is the layout for row vectors
(``p' = p M``); :func:`from_row_vector_layout` converts.

Screen coordinates follow the book's canvas: ``(0, 0)`` is the top-left
pixel, x grows to the right and y grows downwards.
"""

from __future__ import annotations

import jax.numpy as jnp

from toon3d import vec
from toon3d._checks import as_float, broadcast_batch, trailing


def scale_matrix(scale):
    """The book's S, ``diag(Sx, Sy, Sz)`` (p. 12), shape ``(..., 3, 3)``.

    ``scale`` is ``(..., 3)``, or a scalar for uniform scaling.
    """
    s = as_float(scale, "scale")
    if s.ndim == 0 or s.shape[-1] != 3:
        s = jnp.stack([s, s, s], axis=-1)
    return s[..., :, None] * jnp.broadcast_to(jnp.eye(3, dtype=s.dtype), s.shape[:-1] + (3, 3))


def object_to_world(points, rotation, scale=1.0, translation=0.0, pivot=0.0):
    """The book's full placement of a vertex, ``R S (v - p) + t + p`` (p. 12):
    scale and rotate about the pivot ``p``, then move by ``t``.

    Args:
      points: ``(..., 3)`` vertices ``v`` in object space.
      rotation: ``(..., 3, 3)`` rotation ``R``.
      scale: ``(..., 3)`` or scalar. translation, pivot: ``(..., 3)`` or 0.
    Returns:
      ``(..., 3)`` world-space points.
    """
    v = trailing(points, (3,), "points")
    r = trailing(rotation, (3, 3), "rotation")
    p = _point(pivot, v.dtype, "pivot")
    t = _point(translation, v.dtype, "translation")
    rs = r @ scale_matrix(scale)
    v, rs, t, p = broadcast_batch((v, 1), (rs, 2), (t, 1), (p, 1))
    return (rs @ (v - p)[..., None])[..., 0] + t + p


def object_to_world_matrix(rotation, scale=1.0, translation=0.0, pivot=0.0):
    """The 4x4 matrix of :func:`object_to_world`:
    ``[[R S, t + p - R S p], [0, 0, 0, 1]]``, shape ``(..., 4, 4)``.

    Precomputing ``R S`` and ``t + p - R S p`` once per object is the speed-up
    the book recommends (p. 12).
    """
    r = trailing(rotation, (3, 3), "rotation")
    rs = r @ scale_matrix(scale)
    p = _point(pivot, rs.dtype, "pivot")
    t = _point(translation, rs.dtype, "translation")
    rs, t, p = broadcast_batch((rs, 2), (t, 1), (p, 1))
    offset = t + p - (rs @ p[..., None])[..., 0]
    return from_linear_translation(rs, offset)


def from_linear_translation(linear, translation):
    """``[[A, t], [0, 0, 0, 1]]`` from a 3x3 ``A`` and a translation ``t``."""
    a = trailing(linear, (3, 3), "linear")
    t = trailing(translation, (3,), "translation")
    a, t = broadcast_batch((a, 2), (t, 1))
    top = jnp.concatenate([a, t[..., :, None]], axis=-1)
    bottom = jnp.broadcast_to(jnp.array([0.0, 0.0, 0.0, 1.0], dtype=a.dtype),
                              top.shape[:-2] + (1, 4))
    return jnp.concatenate([top, bottom], axis=-2)


def translation_matrix(translation):
    """The 4x4 matrix that moves points by ``translation`` (``(..., 3)``)."""
    t = trailing(translation, (3,), "translation")
    return from_linear_translation(jnp.broadcast_to(jnp.eye(3, dtype=t.dtype),
                                                    t.shape[:-1] + (3, 3)), t)


def homogeneous(points):
    """``[x, y, z] -> [x, y, z, 1]``, shape ``(..., 4)`` (p. 13)."""
    p = trailing(points, (3,), "points")
    return jnp.concatenate([p, jnp.ones_like(p[..., :1])], axis=-1)


def apply(matrix, points):
    """``M @ [p, 1]`` for a 4x4 affine ``M``, returning the first three
    components, shape ``(..., 3)``. Use :func:`project` when ``M`` has a
    perspective row."""
    m = trailing(matrix, (4, 4), "matrix")
    p = homogeneous(points)
    m, p = broadcast_batch((m, 2), (p, 1))
    return (m @ p[..., None])[..., :3, 0]


def project(matrix, points):
    """``M @ [p, 1]`` followed by the divide by its fourth component:
    ``(..., 3)``. With :func:`perspective_matrix` the result is
    ``(sx, sy, 1 / depth)``."""
    m = trailing(matrix, (4, 4), "matrix")
    p = homogeneous(points)
    m, p = broadcast_batch((m, 2), (p, 1))
    h = (m @ p[..., None])[..., 0]
    return h[..., :3] / h[..., 3:]


def from_row_vector_layout(matrix):
    """Convert a 4x4 matrix in the book's printed layout (translation in the
    bottom row, for row vectors ``p' = p M``) to toon3d's column-vector layout
    (translation in the last column, ``p' = M p``): the transpose."""
    m = trailing(matrix, (4, 4), "matrix")
    return jnp.swapaxes(m, -1, -2)


def to_row_vector_layout(matrix):
    """The inverse of :func:`from_row_vector_layout` (also the transpose)."""
    return from_row_vector_layout(matrix)


def perspective_to_screen(points, camera, distance, width, height):
    """The book's perspective transform to screen pixels (p. 12), corrected.

    A camera at ``C`` looks down the -z axis (z points out of the screen) at a
    screen ``d`` units in front of it; by similar triangles a point ``P`` at
    depth ``C.z - P.z`` in front of the camera lands at

        sx = width / 2  + d (P.x - C.x) / (C.z - P.z)
        sy = height / 2 - d (P.y - C.y) / (C.z - P.z)

    with ``(0, 0)`` the top-left corner of the window and y growing downwards:
    OpenGL's window coordinates, in which pixel ``i`` covers ``[i, i + 1)``
    and its centre is ``i + 1/2``. Chapter 2's rasteriser puts pixel centres
    at integers, so :func:`toon3d.shade.to_screen` subtracts
    :data:`toon3d.shade.PIXEL_CENTRE` before rasterising. The book divides
    by ``P.z - C.z`` (negative for every visible point, which mirrors the
    picture) and adds ``C.x`` and ``C.y`` (world units) to pixel coordinates;
    see the errata. Points at or behind the camera give non-finite or
    meaningless values: clip them first.

    Args:
      points: ``(..., 3)`` world points. camera: ``(3,)`` camera position.
      distance: ``d``, camera to screen in pixels (the book suggests about twice
        the window width).
    Returns:
      ``(..., 2)`` screen positions ``(sx, sy)`` as floats.
    """
    p = trailing(points, (3,), "points")
    c = trailing(camera, (3,), "camera")
    p, c = broadcast_batch((p, 1), (c, 1))
    depth = c[..., 2] - p[..., 2]
    sx = width / 2 + distance * (p[..., 0] - c[..., 0]) / depth
    sy = height / 2 - distance * (p[..., 1] - c[..., 1]) / depth
    return jnp.stack([sx, sy], axis=-1)


def perspective_matrix(distance, width, height, dtype=None):
    """The 4x4 matrix taking camera-space points (camera at the origin looking
    down -z) to the screen through :func:`project`: ``(sx, sy, 1 / depth)``,
    the same ``sx, sy`` as :func:`perspective_to_screen` with the camera at
    the origin. The third output, ``1 / depth``, falls with distance and is
    what a z-buffer compares.
    """
    d, w, h = distance, width / 2, height / 2
    return jnp.array([[d, 0.0, -w, 0.0],
                      [0.0, -d, -h, 0.0],
                      [0.0, 0.0, 0.0, 1.0],
                      [0.0, 0.0, -1.0, 0.0]], dtype=dtype)


def look_at(eye, target, up=(0.0, 1.0, 0.0)):
    """The world-to-camera 4x4 matrix of a camera at ``eye`` looking at
    ``target``: in camera space the camera sits at the origin looking down -z
    with y up, as :func:`perspective_matrix` expects. One item."""
    eye = trailing(eye, (3,), "eye")
    target = trailing(target, (3,), "target")
    up = trailing(up, (3,), "up")
    back = vec.normalize(eye - target)
    right = vec.normalize(vec.cross(up, back))
    true_up = vec.cross(back, right)
    r = jnp.stack([right, true_up, back], axis=-2)  # rows: the camera axes in world space
    return from_linear_translation(r, -(r @ eye[..., None])[..., 0])


def _point(x, dtype, name):
    """A ``(..., 3)`` point, or the scalar 0 meaning the origin."""
    x = jnp.asarray(x, dtype=dtype)
    if x.ndim == 0:
        return jnp.broadcast_to(x, (3,))
    return trailing(x, (3,), name)
