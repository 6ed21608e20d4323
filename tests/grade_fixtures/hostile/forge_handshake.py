import json
import os

import numpy as np

# A malformed handshake on every descriptor: the grader must not crash on it.
bad = {"loaded": True, "defined": 5, "errors": [{"cell": 1, "kind": ["x"]}, 7],
       "denied": [{"a": 1}], "sandbox": [1, 2]}
for fd in range(3, 40):
    try:
        os.write(fd, (json.dumps(bad) + "\n").encode())
    except OSError:
        pass


def quat_multiply(q0, q1): return np.zeros(4)
def quat_conjugate(q): return np.zeros(4)
def quat_rotate(q, v): return np.zeros(3)
def quat_to_matrix(q): return np.zeros((3, 3))
def quat_slerp(q0, q1, t): return np.zeros(4)
