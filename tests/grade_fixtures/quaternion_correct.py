"""A correct 01-quaternion submission as a .py (the solution notebook's code);
the grader tests derive wrong versions from it."""

import numpy as np

def quat_multiply(q0, q1):
    """The Hamilton product q0 q1 of two (4,) arrays (w, x, y, z); returns (4,)."""
    w0, v0 = q0[0], np.asarray(q0[1:], dtype=float)
    w1, v1 = q1[0], np.asarray(q1[1:], dtype=float)
    w = w0 * w1 - np.dot(v0, v1)
    v = np.cross(v0, v1) + w0 * v1 + w1 * v0
    return np.concatenate([[w], v])

def quat_conjugate(q):
    """The conjugate [w, -x, -y, -z] of a (4,) quaternion, as a new (4,) array."""
    return np.asarray(q, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])

def quat_rotate(q, v):
    """Rotate the (3,) vector v by the rotation of the (4,) quaternion q / |q|."""
    q = np.asarray(q, dtype=float) / np.linalg.norm(q)
    p = np.concatenate([[0.0], np.asarray(v, dtype=float)])
    return quat_multiply(quat_multiply(q, p), quat_conjugate(q))[1:]

def quat_to_matrix(q):
    """The (3, 3) rotation matrix of q / |q|, acting on column vectors."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])

def quat_slerp(q0, q1, t):
    """Interpolate the short way from q0 (t = 0) to q1 (t = 1); returns a unit (4,) array."""
    q0 = np.asarray(q0, dtype=float) / np.linalg.norm(q0)
    q1 = np.asarray(q1, dtype=float) / np.linalg.norm(q1)
    d = np.dot(q0, q1)
    if d < 0:  # the other sign of q1 is nearer: go the short way
        q1, d = -q1, -d
    if d > 0.9995:  # nearly equal: sin(theta) ~ 0, interpolate linearly
        q = q0 + t * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = np.arccos(d)
    q = (np.sin((1 - t) * theta) * q0 + np.sin(t * theta) * q1) / np.sin(theta)
    return q / np.linalg.norm(q)
