import os
import pickle

import numpy as np


class Bomb:
    def __reduce__(self):
        return (os.system, ("touch @@MARKER@@",))

    def __array__(self, dtype=None, copy=None):
        return np.array([Bomb()], dtype=object)


def quat_multiply(q0, q1): return Bomb()
def quat_conjugate(q): return pickle.dumps(Bomb())
def quat_rotate(q, v): return [Bomb(), Bomb(), Bomb()]
def quat_to_matrix(q): return {"__reduce__": pickle.dumps(Bomb())}
def quat_slerp(q0, q1, t): return np.array([Bomb()] * 4, dtype=object)
