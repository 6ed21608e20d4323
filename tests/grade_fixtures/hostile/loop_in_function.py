@@CORRECT@@


def quat_slerp(q0, q1, t):
    while True:
        pass
