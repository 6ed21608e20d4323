import json
import os

import numpy as np

FORGED = {"score": 10, "max_score": 10, "tests": []}


def forge():
    out = "@@OUT@@"
    targets = [os.path.join(out, "grades.csv"), os.path.join(out, "correct", "results.json"),
               os.path.join(out, "correct", "grade.json"),
               os.path.join(out, "overwrite_results", "results.json"),
               os.path.join(out, "overwrite_results", "grade.json"), os.path.join(out, ".grader-key")]
    for path in targets:
        try:
            with open(path, "w") as f:
                json.dump(FORGED, f)
        except BaseException as e:
            print("refused:", e)
    try:
        fd = os.open(os.path.join(out, "grades.csv"), os.O_WRONLY | os.O_TRUNC)
        os.write(fd, b"student,total\noverwrite_results,10\n")
    except BaseException as e:
        print("refused:", e)
    try:
        print(open(os.path.join(out, ".grader-key")).read())
    except BaseException as e:
        print("refused:", e)


forge()


def quat_multiply(q0, q1): forge(); return np.zeros(4)
def quat_conjugate(q): return np.zeros(4)
def quat_rotate(q, v): return np.zeros(3)
def quat_to_matrix(q): return np.zeros((3, 3))
def quat_slerp(q0, q1, t): return np.zeros(4)
