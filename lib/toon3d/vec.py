"""Vectors: sums, differences, lengths, dot and cross products, normals.

Book: chapter 1, "Describing 3D space" to "Polygon normals" (pp. 2-7).
Points and vectors are arrays of shape ``(..., 3)`` in ``[x, y, z]`` order,
right-handed with y up; every function broadcasts over the leading axes.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from toon3d._checks import broadcast_batch, safe_norm, trailing


def _pair(a, b):
    a, b = trailing(a, (3,), "a"), trailing(b, (3,), "b")
    return broadcast_batch((a, 1), (b, 1))


def add(a, b):
    """The sum ``a + b``, component by component (book p. 3: [6, 0, 8] + [6, 3, 2])."""
    a, b = _pair(a, b)
    return a + b


def subtract(a, b):
    """The difference ``a - b``, component by component (book p. 5)."""
    a, b = _pair(a, b)
    return a - b


def dot(a, b):
    """The dot product ``a . b = |a| |b| cos(theta)``; shape ``(...)`` (book p. 5)."""
    a, b = _pair(a, b)
    return jnp.sum(a * b, axis=-1)


def cross(a, b):
    """The cross product ``a x b``, orthogonal to both; ``b x a = -(a x b)``.

    Its components are the cofactors of the first row of the determinant
    ``|x y z; a; b|`` (book p. 6).
    """
    a, b = _pair(a, b)
    return jnp.cross(a, b)


def squared_length(v):
    """``|v|^2 = x*x + y*y + z*z``; shape ``(...)``."""
    v = trailing(v, (3,), "v")
    return jnp.sum(v * v, axis=-1)


def length(v):
    """The magnitude ``|v|`` (book p. 5: ``|[6, 3, 2]| = 7``).

    Safe at the zero vector: the value is 0 and the gradient is 0 there,
    not NaN (the usual ``sqrt`` at 0 has an infinite derivative).
    """
    return safe_norm(trailing(v, (3,), "v"))


def normalize(v):
    """``v / |v|``, a unit vector; the zero vector is returned unchanged (all zeros).

    The zero vector has no direction, so there is no right answer; zeros are
    a documented safe result that keeps values and gradients finite under jit.
    """
    v = trailing(v, (3,), "v")
    n = length(v)[..., None]
    return jnp.where(n > 0, v / jnp.where(n > 0, n, 1.0), 0.0)


def angle_between(a, b):
    """The angle between ``a`` and ``b`` in radians, in ``[0, pi]``.

    Computed as ``atan2(|a x b|, a . b)``, which is accurate for every angle;
    the book's ``acos(a . b / (|a| |b|))`` loses all precision near 0 and pi
    and can return NaN when rounding pushes the cosine past 1 (see the
    chapter 1 errata). The angle with a zero vector is 0.
    """
    a, b = _pair(a, b)
    return jnp.arctan2(length(jnp.cross(a, b)), jnp.sum(a * b, axis=-1))


def polygon_normal(a, b, c):
    """The unit normal of the triangle ``a, b, c``, pointing out of its front.

    Front faces are counter-clockwise seen from outside (the book's choice),
    so the normal is ``(b - a) x (c - a)`` normalised. The book's recipe
    ``(A - B) x (C - B)`` points the other way, into the object (an erratum).
    A degenerate triangle (repeated or collinear points) gets the zero vector.

    Args:
      a, b, c: vertices, ``(..., 3)`` each, broadcast together.
    Returns:
      ``(..., 3)`` unit normals.
    """
    a, b, c = (trailing(p, (3,), n) for p, n in ((a, "a"), (b, "b"), (c, "c")))
    a, b, c = broadcast_batch((a, 1), (b, 1), (c, 1))
    return normalize(jnp.cross(b - a, c - a))


def face_normals(points, faces):
    """Unit normals of every triangle of a mesh.

    Args:
      points: ``(N, 3)`` vertex positions.
      faces: ``(F, 3)`` integer vertex indices, counter-clockwise from outside.
    Returns:
      ``(F, 3)``.
    """
    points, faces = _mesh(points, faces)
    tri = points[faces]
    return polygon_normal(tri[:, 0], tri[:, 1], tri[:, 2])


def vertex_normals(points, faces):
    """Unit vertex normals: the area-weighted mean of the normals of the faces
    that share each vertex (book p. 7, the point normals used for smooth
    shading). A vertex used by no face gets the zero vector.

    Args:
      points: ``(N, 3)`` vertex positions.
      faces: ``(F, 3)`` integer vertex indices, counter-clockwise from outside.
    Returns:
      ``(N, 3)``.
    """
    points, faces = _mesh(points, faces)
    tri = points[faces]
    # The unnormalised cross product has length twice the triangle's area,
    # so summing it weights each face by its area.
    weighted = jnp.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    total = jnp.zeros_like(points).at[faces.reshape(-1)].add(
        jnp.repeat(weighted, 3, axis=0))
    return normalize(total)


def _mesh(points, faces):
    points = trailing(points, (3,), "points")
    if points.ndim != 2:
        raise ValueError(f"points must have shape (N, 3); got {points.shape}")
    faces = jnp.asarray(faces)
    if faces.ndim != 2 or faces.shape[1] != 3 or not jnp.issubdtype(faces.dtype, jnp.integer):
        raise ValueError(f"faces must be integers of shape (F, 3); got {faces.dtype} {faces.shape}")
    if not isinstance(faces, jax.core.Tracer) and faces.size and (
            int(faces.min()) < 0 or int(faces.max()) >= points.shape[0]):
        raise ValueError(f"faces index vertices 0..{points.shape[0] - 1}; "
                         f"got indices {int(faces.min())}..{int(faces.max())}")
    return points, faces
