import numpy as np
from toon3d import quat


def quat_multiply(q0, q1): return np.asarray(quat.multiply(q0, q1))
def quat_conjugate(q): return np.asarray(quat.conjugate(q))
def quat_rotate(q, v): return np.asarray(quat.rotate(q, v))
def quat_to_matrix(q): return np.asarray(quat.to_matrix(q))
def quat_slerp(q0, q1, t): return np.asarray(quat.slerp(q0, q1, t))
