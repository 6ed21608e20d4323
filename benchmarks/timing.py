"""Timing and bandwidth helpers every benchmark shares.

Every timed call waits for its result (``jax.block_until_ready``; NumPy
results pass through), so asynchronous JAX dispatch is never timed as done.
On these shared machines compare ratios measured in the same run, not
absolute times.
"""

from __future__ import annotations

import os
import statistics
import time

import jax
import numpy as np


def _once(f) -> float:
    t0 = time.perf_counter()
    jax.block_until_ready(f())
    return time.perf_counter() - t0


def best_of(f, repeats: int = 7) -> float:
    """The fastest of ``repeats`` runs of ``f()``, in seconds, after one warm-up
    (which also compiles)."""
    jax.block_until_ready(f())
    return min(_once(f) for _ in range(repeats))


def median_of(f, repeats: int = 15, warmup: int = 2) -> float:
    """The median of ``repeats`` runs of ``f()``, in seconds, after ``warmup``."""
    for _ in range(warmup):
        jax.block_until_ready(f())
    return statistics.median(_once(f) for _ in range(repeats))


def interleaved_medians(fns: dict, repeats: int = 41, warmup: int = 2) -> dict:
    """The median time of each of ``fns`` (name -> callable), calling them in
    turn for ``repeats`` rounds: other work on the machine slows every one
    alike, so their ratios stay steady when absolute times do not."""
    for f in fns.values():
        for _ in range(warmup):
            jax.block_until_ready(f())
    times = {name: [] for name in fns}
    for _ in range(repeats):
        for name, f in fns.items():
            times[name].append(_once(f))
    return {name: statistics.median(t) for name, t in times.items()}


def copy_bandwidth(nbytes: int) -> float:
    """Bytes per second of ``dst[:] = src`` on arrays of ``nbytes`` each (every
    byte read once and written once), the best of several copies."""
    src = np.ones(max(nbytes // 8, 1))
    dst = np.empty_like(src)
    return 2 * src.nbytes / best_of(lambda: np.copyto(dst, src), repeats=9)


def write_bandwidth(nbytes: int) -> float:
    """Bytes per second of filling a fresh array of ``nbytes`` (what a new
    result costs: its pages are touched for the first time)."""
    def fresh():
        a = np.empty(max(nbytes // 8, 1))
        a.fill(1.0)
        return a
    return nbytes / best_of(fresh, repeats=5)


def cores_used(f, calls: int = 40) -> float:
    """This process's CPU time over wall time while calling ``f``: how many
    cores XLA's thread pool actually got (the machine is shared)."""
    jax.block_until_ready(f())
    c0, t0 = os.times(), time.perf_counter()
    for _ in range(calls):
        jax.block_until_ready(f())
    c1, t1 = os.times(), time.perf_counter()
    return (c1.user - c0.user + c1.system - c0.system) / (t1 - t0)
