"""Chapter 1's formulas **exactly as printed**, mistakes included.

Nothing else in toon3d uses this module: it exists so that the errata
(``chapters/errata.toml``) can be shown numerically in the notebooks and
proved by the tests against the correct versions in the library. Each
function names the page it transcribes and the erratum it carries.

Plain NumPy, one item at a time.
"""

from __future__ import annotations

import math

import numpy as np


def hpb_matrix(h, p, b):
    """The combined H P B matrix of p. 9, as printed. Its entry (2, 1) reads
    ``-cos(p) sin(p)``; the product of the printed H, P and B has
    ``-cos(p) sin(b)`` there."""
    ch, sh, cp, sp, cb, sb = (math.cos(h), math.sin(h), math.cos(p), math.sin(p),
                              math.cos(b), math.sin(b))
    return np.array([
        [ch * cb - sh * sp * sb, ch * sb + sh * sp * cb, sh * cp],
        [-cp * sp, cp * cb, -sp],
        [-sh * cb - ch * sp * sb, -sh * sb + ch * sp * cb, ch * cp],
    ])


def axis_angle_matrix(axis, theta):
    """The angle-and-axis matrix of p. 10, as printed. Entry (3, 3) reads
    ``1 + (-y^2 - z^2)(1 - cos)``; Rodrigues' formula has ``-x^2 - y^2``.
    The formula also assumes, without saying so, a unit axis."""
    x, y, z = axis
    c, s = math.cos(theta), math.sin(theta)
    k = 1 - c
    return np.array([
        [1 + (-z * z - y * y) * k, -z * s + y * x * k, y * s + z * x * k],
        [z * s + y * x * k, 1 + (-z * z - x * x) * k, -x * s + z * y * k],
        [-y * s + z * x * k, x * s + z * y * k, 1 + (-y * y - z * z) * k],
    ])


def quaternion_matrix(q):
    """The unit-quaternion matrix of p. 11, as printed (``q = [w, x, y, z]``).
    Entry (1, 1) reads ``1 - 2y^2 - 2x^2`` (should be ``- 2z^2``) and entries
    (2, 3) and (3, 2) are both ``2yz - 2wx``; the rest is the transpose of the
    matrix that acts on column vectors."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * y * y - 2 * x * x, 2 * x * y + 2 * w * z, 2 * x * z - 2 * w * y],
        [2 * x * y - 2 * w * z, 1 - 2 * x * x - 2 * z * z, 2 * y * z - 2 * w * x],
        [2 * x * z + 2 * w * y, 2 * y * z - 2 * w * x, 1 - 2 * x * x - 2 * y * y],
    ])


def polygon_normal(a, b, c):
    """The polygon normal as the text of p. 7 describes it: N = A - B,
    M = C - B, normal = N x M, scaled to unit length."""
    a, b, c = (np.asarray(v, dtype=float) for v in (a, b, c))
    n = np.cross(a - b, c - b)
    return n / np.linalg.norm(n)


def angle_between_vectors(v1, v2):
    """The ``angleBetweenVectors`` routine of p. 5, in double precision as in C
    (with its typos ``doubles`` and the undeclared ``s`` fixed so it runs):
    ``acos(dot / (|v1| |v2|))``, with the product forced to 0.00001 when zero.
    C's ``acos`` returns NaN outside [-1, 1]; so does this."""
    mag1 = math.sqrt(v1[0] * v1[0] + v1[1] * v1[1] + v1[2] * v1[2])
    mag2 = math.sqrt(v2[0] * v2[0] + v2[1] * v2[1] + v2[2] * v2[2])
    s = mag1 * mag2
    if s == 0.0:
        s = 0.00001
    dot = v1[0] * v2[0] + v1[1] * v2[1] + v1[2] * v2[2]
    c = dot / s
    return math.acos(c) if -1.0 <= c <= 1.0 else math.nan


def perspective_to_screen(p, camera, d, width, height):
    """The screen position of p. 12, as printed:
    ``sx = ((Px - Cx) d) / (Pz - Cz) + Cx + width / 2`` and
    ``sy = height / 2 - (((Py - Cy) d) / (Pz - Cz) + Cy)``."""
    px, py, pz = p
    cx, cy, cz = camera
    sx = ((px - cx) * d) / (pz - cz) + cx + width / 2
    sy = height / 2 - (((py - cy) * d) / (pz - cz) + cy)
    return np.array([sx, sy])


def matrix4(r, t):
    """The 4x4 matrix of p. 13, as printed: the 3x3 rotation in the top left,
    the translation in the bottom row, used (as the text says) with the
    column vector ``[x, y, z, 1]^T``."""
    m = np.eye(4)
    m[:3, :3] = r
    m[3, :3] = t
    return m
