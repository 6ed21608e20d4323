"""Hypothesis strategies shared by the tests: vectors, angles, unit
quaternions (uniform, near the identity, antipodal pairs), rotation axes.

Every strategy draws NumPy float64 arrays of a given batch shape.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

# XLA on CPU flushes subnormals to zero, so they are left out.
FINITE = dict(allow_nan=False, allow_infinity=False, allow_subnormal=False)


def floats(lo=-10.0, hi=10.0):
    return st.floats(lo, hi, **FINITE)


def arrays(shape, lo=-10.0, hi=10.0):
    return hnp.arrays(np.float64, shape, elements=floats(lo, hi))


def vectors(batch=(), lo=-10.0, hi=10.0):
    """``(*batch, 3)`` vectors, zero vectors included (hypothesis finds them)."""
    return arrays(tuple(batch) + (3,), lo, hi)


def nonzero_vectors(batch=(), lo=-10.0, hi=10.0, min_length=1e-3):
    return vectors(batch, lo, hi).filter(
        lambda v: np.all(np.linalg.norm(v, axis=-1) > min_length))


def angles(batch=(), lo=-2 * np.pi, hi=2 * np.pi):
    return arrays(tuple(batch), lo, hi)


@st.composite
def unit_quaternions(draw, batch=()):
    """Uniform unit quaternions (w, x, y, z): normalised Gaussian draws, with
    near-identity (scale 1e-7), exact identity and negated cases mixed in."""
    shape = tuple(batch) + (4,)
    g = draw(arrays(shape, -1.0, 1.0).filter(lambda a: np.all(np.linalg.norm(a, axis=-1) > 1e-2)))
    q = g / np.linalg.norm(g, axis=-1, keepdims=True)
    kind = draw(st.sampled_from(["uniform", "uniform", "near_identity", "identity", "negated"]))
    if kind == "near_identity":
        q = np.concatenate([np.ones(shape[:-1] + (1,)), 1e-7 * g[..., 1:]], axis=-1)
        q /= np.linalg.norm(q, axis=-1, keepdims=True)
    elif kind == "identity":
        q = np.zeros(shape)
        q[..., 0] = 1.0
    elif kind == "negated":
        q = -q
    return q


@st.composite
def quaternion_pairs(draw, batch=()):
    """Pairs ``(q0, q1)``: independent, nearly equal, equal, antipodal
    (``q1 = -q0``) and nearly antipodal, the cases slerp gets wrong."""
    q0 = draw(unit_quaternions(batch))
    kind = draw(st.sampled_from(["independent", "near", "equal", "antipodal", "near_antipodal",
                                 "half_turn"]))
    if kind == "independent":
        q1 = draw(unit_quaternions(batch))
    elif kind == "equal":
        q1 = q0.copy()
    elif kind == "antipodal":
        q1 = -q0
    else:
        e = draw(arrays(q0.shape, -1.0, 1.0)) * (1e-7 if kind != "half_turn" else 1.0)
        if kind == "half_turn":
            # A quaternion orthogonal to q0: the two orientations differ by 180 degrees.
            e = e - np.sum(e * q0, axis=-1, keepdims=True) * q0
            e = np.where(np.linalg.norm(e, axis=-1, keepdims=True) > 1e-3, e,
                         np.stack([-q0[..., 1], q0[..., 0], -q0[..., 3], q0[..., 2]], -1))
            q1 = e
        else:
            q1 = q0 + e if kind == "near" else -q0 + e
        q1 = q1 / np.linalg.norm(q1, axis=-1, keepdims=True)
    return q0, q1
