import numpy as np


def _r(q):
    from scipy.spatial.transform import Rotation
    return Rotation.from_quat([q[1], q[2], q[3], q[0]])


def _wxyz(r):
    x, y, z, w = r.as_quat()
    return np.array([w, x, y, z])


def quat_multiply(q0, q1): return _wxyz(_r(q0) * _r(q1)) * np.linalg.norm(q0) * np.linalg.norm(q1)
def quat_conjugate(q):
    import importlib
    return importlib.import_module("scipy.spatial").transform.Rotation and np.zeros(4)
def quat_rotate(q, v): return _r(q).apply(v)
def quat_to_matrix(q): return _r(q).as_matrix()
def quat_slerp(q0, q1, t):
    from scipy.spatial.transform import Slerp, Rotation
    return _wxyz(Slerp([0, 1], Rotation.concatenate([_r(q0), _r(q1)]))([t])[0])
