"""Linear-blend skinning, 100k vertices x 4 influences x 60 joints.

Peers, measured in the same run:
- a plain NumPy einsum version (gather the 4 matrices of every vertex, blend, apply);
- the memory-bandwidth bound: the bytes skinning must read and write (points,
  joint indices, weights in; positions out) divided by the copy bandwidth
  measured here on a working set of the same size (and, for reference, on a
  large one that does not fit in cache).

float32, the library's default. ``python -m benchmarks bench_skin``.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

V, K, J = 100_000, 4, 60


def _median_time(fn, repeat=15, warmup=2):
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _rig(seed=0):
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(V, 3)).astype(np.float32)
    joints = rng.integers(0, J, (V, K)).astype(np.int32)
    w = rng.uniform(0.0, 1.0, (V, K)).astype(np.float32)
    w /= w.sum(1, keepdims=True)
    from scipy.spatial.transform import Rotation

    mats = np.tile(np.eye(4, dtype=np.float32), (J, 1, 1))
    mats[:, :3, :3] = Rotation.random(J, random_state=seed).as_matrix()
    mats[:, :3, 3] = rng.normal(size=(J, 3))
    return points, joints, w, mats


def numpy_lbs(points, joints, weights, mats):
    """The plain NumPy version: ``sum_k w_k S_{j_k} [v, 1]`` with one einsum."""
    hom = np.concatenate([points, np.ones((len(points), 1), points.dtype)], axis=1)
    return np.einsum("vk,vkij,vj->vi", weights, mats[joints][:, :, :3, :], hom)


def copy_bandwidth(nbytes: int) -> float:
    """Bytes per second of ``dst[:] = src`` (each byte read once, written once)
    on arrays of ``nbytes`` each, the best of many repetitions."""
    src = np.ones(nbytes // 4, np.float32)
    dst = np.empty_like(src)
    reps = max(3, int(2e8 // max(nbytes, 1)))
    best = min(_median_time(lambda: np.copyto(dst, src), repeat=5, warmup=1) for _ in range(3))
    del reps
    return 2 * src.nbytes / best


def main():
    import jax
    import jax.numpy as jnp

    from toon3d import skin

    points, joints, weights, mats = _rig()
    want = numpy_lbs(points, joints, weights, mats)

    f = jax.jit(skin.linear_blend_skin)
    args = [jnp.asarray(a) for a in (points, joints, weights, mats)]
    got = np.asarray(f(*args))
    err = np.abs(got - want).max()
    assert err < 1e-4, f"JAX and NumPy disagree by {err}"

    t_jax = _median_time(lambda: f(*args).block_until_ready())
    t_np = _median_time(lambda: numpy_lbs(points, joints, weights, mats), repeat=5, warmup=1)

    moved = points.nbytes + joints.nbytes + weights.nbytes + want.astype(np.float32).nbytes
    bw_same = copy_bandwidth(moved // 2)   # read + write together = `moved` bytes
    bw_dram = copy_bandwidth(256 * 2**20)
    bound_same = moved / bw_same
    bound_dram = moved / bw_dram

    print(f"LBS {V} vertices x {K} influences x {J} joints, float32, max |JAX - NumPy| = {err:.1e}")
    print(f"  JAX jit                 {t_jax * 1e3:8.2f} ms")
    print(f"  NumPy einsum            {t_np * 1e3:8.2f} ms   -> JAX is {t_np / t_jax:5.1f}x faster")
    print(f"  bytes skinning must move: {moved / 1e6:.1f} MB (points, joints, weights in; positions out)")
    print(f"  copy bandwidth, same-size set  {bw_same / 1e9:6.1f} GB/s -> bound {bound_same * 1e3:6.2f} ms, "
          f"JAX at {t_jax / bound_same:4.1f}x the bound")
    print(f"  copy bandwidth, 256 MiB (DRAM) {bw_dram / 1e9:6.1f} GB/s -> bound {bound_dram * 1e3:6.2f} ms, "
          f"JAX at {t_jax / bound_dram:4.1f}x the bound")
    return dict(jax_ms=t_jax * 1e3, numpy_ms=t_np * 1e3, speedup=t_np / t_jax,
                bound_ratio=t_jax / bound_same, bound_ratio_dram=t_jax / bound_dram)


if __name__ == "__main__":
    main()
