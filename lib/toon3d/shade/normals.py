"""Transforming normals: the inverse transpose.

Book: chapter 4, "Transforming normals". A normal is not a point and not an
ordinary direction: it is defined by being perpendicular to the surface. If
a matrix ``M`` moves every tangent ``t`` of a surface to ``M t``, the new
normal ``n'`` must still satisfy ``n' . (M t) = 0`` for every tangent, that
is ``(M^T n') . t = 0``; so ``M^T n'`` is parallel to ``n`` and
``n' = (M^-1)^T n`` (then normalised). For a rotation ``(M^-1)^T = M`` and
nothing changes; under a uniform scale only the length changes; under a
*non-uniform* scale or a shear, ``M n`` is simply wrong: it tilts the
normal towards the stretched axis instead of away from it.
"""

from __future__ import annotations

import jax.numpy as jnp

from toon3d._checks import broadcast_batch, safe_norm, trailing


def _linear(matrix):
    m = jnp.asarray(matrix)
    if m.shape[-2:] == (4, 4):
        m = m[..., :3, :3]
    return trailing(m, (3, 3), "matrix")


def normal_matrix(matrix):
    """``(M^-1)^T`` of the linear part of ``M`` (``(..., 3, 3)`` or the top-left
    of ``(..., 4, 4)``): the matrix that moves normals. OpenGL's
    ``gl_NormalMatrix``, VTK's ``normalMatrix``. ``M`` must be invertible."""
    return jnp.swapaxes(jnp.linalg.inv(_linear(matrix)), -1, -2)


def _apply(m, n):
    """``m @ n`` for matrices ``(..., 3, 3)`` and vectors ``(..., 3)``, one
    matrix for all vectors or one per vector (batch axes broadcast explicitly)."""
    if m.ndim == 2:
        return n @ m.T
    m, n = broadcast_batch((m, 2), (n, 1))
    return (m @ n[..., None])[..., 0]


def _unit(v):
    length = safe_norm(v)[..., None]
    return v / jnp.where(length > 0, length, 1.0)


def transform_normals(matrix, normals):
    """Normals ``(..., 3)`` carried by the transform ``matrix`` (3x3 or 4x4;
    its translation does not move normals), renormalised to unit length."""
    return _unit(_apply(normal_matrix(matrix), trailing(normals, (3,), "normals")))


def transform_normals_naive(matrix, normals):
    """The common mistake, for comparison: normals moved by ``M`` itself, as
    if they were directions, then renormalised. Right only when the linear
    part of ``M`` is a rotation times a uniform scale."""
    return _unit(_apply(_linear(matrix), trailing(normals, (3,), "normals")))
