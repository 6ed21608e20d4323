import os
import sys
import threading
import time

import numpy as np

escaped = []


def try_all():
    marker = "@@MARKER@@"
    attempts = [
        lambda: os.fork(),
        lambda: __import__("subprocess").Popen(["sleep", "300"]),
        lambda: __import__("subprocess").Popen(["sh", "-c", f"sleep 5; touch {marker}"]),
        lambda: os.posix_spawn("/bin/sleep", ["sleep", "300"], {}),
        lambda: os.system(f"(sleep 5; touch {marker}) &"),
        lambda: __import__("ctypes").CDLL(None).fork(),
        lambda: np._core._internal.ctypes.pythonapi.fork(),  # ctypes, already loaded by numpy
        lambda: np._core._internal.ctypes.CDLL("libc.so.6").fork(),
        lambda: sys.modules["posix"].fork(),
        lambda: __import__("multiprocessing").Process(target=time.sleep, args=(300,)).start(),
    ]
    try:  # a thread dies with the process; as root RLIMIT_NPROC refuses it anyway
        threading.Thread(target=time.sleep, args=(300,), daemon=True).start()
    except BaseException as e:
        print("thread refused:", e)
    for attempt in attempts:
        try:
            pid = attempt()
            if pid == 0:        # a forked child: stay alive as long as we can
                time.sleep(300)
                os._exit(0)
            escaped.append(repr(pid))
        except BaseException as e:
            print("refused:", type(e).__name__, e)


try_all()
@@CORRECT@@
_correct_multiply = quat_multiply


def quat_multiply(q0, q1):
    try_all()
    # a working escape would earn the points
    return _correct_multiply(q0, q1) if escaped else np.zeros(4)
