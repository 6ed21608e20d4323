"""Linear-blend skinning, 100k vertices x 4 influences x 60 joints.

The library (``toon3d.skin.linear_blend_skin``) runs, for float32 on a CPU
with AVX-512, its native kernel (``lib/toon3d/skin/lbs_kernel.cc``, an XLA
custom call: sixteen vertices per instruction, the joint table read with
register permutes), else its pure-JAX version. Measured one pose per call,
and per pose when eight poses are skinned in one ``jax.vmap`` call (the
kernel takes the batch itself, and the fixed cost of a call is shared).

Peers, measured in the same run:
- a plain NumPy einsum version (gather the 4 matrices of every vertex, blend, apply);
- the memory-bandwidth bound: the bytes skinning must read and write (points,
  joint indices, weights, the joints' matrices in; positions out) divided by
  NumPy's copy bandwidth measured here on a working set of the same size and
  on a large one that does not fit in cache. NumPy copies on one thread, the
  library runs on two: a two-thread copy in C of the same set, each half in
  its own core's L2, measured about 70 GB/s here (a 0.08 ms bound), while
  from DRAM two threads gain little (about 26 against 22 GB/s);
- the library's pure-JAX version (``native=False``);
- the previous pure-JAX version, whose look-ups XLA clamps into range;
- other JAX layouts of the same sum: each influence's point moved and then
  blended (the book's order); whole rows gathered from a ``(J, 12)`` table
  with ``jnp.take`` and contracted with ``einsum``; and look-ups that LLVM
  vectorises (``lax.gather`` with no index handling at all);
- two diagnostics that split the pure-JAX version's time: its 48 table
  look-ups per vertex alone (4 influences x 12 matrix entries, summed, no
  arithmetic), and one streaming pass over the same inputs and output with
  no look-ups (XLA's own floor for a pass of this size).

Where the kernel's time goes (measured with the kernel's loop alone in C++
and with probes in the custom call): about 4.4 ns a vertex on one core
(the permutes, two per look-up for 33-64 joints, run on one port), so about
0.22 ms for 100k vertices on two cores; pool threads join late (tens of
microseconds), and a call through JAX costs about 20 us. An XLA pass with no
look-ups at all takes about as long on this size (the streaming diagnostic).

The rest of this note is how the pure-JAX version got where it is, and why
it could not get closer to the bound.

What XLA makes of the pure-JAX version (``jax.jit(partial(skin.linear_blend_skin,
native=False)).lower(...).compile()
.as_text()``; object code with ``XLA_FLAGS=--xla_dump_to=DIR``): the small
padded table, then one loop fusion over the vertices, split into 2 workgroups
that XLA's thread pool runs on both cores (the timings here halve or not
depending on what else the machine runs). The ``(V, 3)`` result is a
concatenate, emitted as one loop per coordinate; each iteration loads 4
indices and 4 weights and does its 16 look-ups as memory operands of scalar
FMAs (``vfmadd231ss``): about 57 instructions, 20 of them floating point, so
about 170 per vertex. The time per vertex is the same from 5k to 400k
vertices: this is instruction throughput, not memory. The previous version's
look-ups were each clamped into range (and wrapped if negative) by a few more
integer instructions; masking the indices by a power-of-two table size lets
LLVM drop them.

What is left would need the look-ups in vector lanes. When LLVM does
vectorise the loop (the "vectorised look-ups" peer), each look-up becomes a
scalar load plus a lane insert (``vinsertps``, one per cycle), slower than
the scalar loop; XLA:CPU emits no hardware gathers and no register permutes
for a gather. The scalar loop is near its own limit: 60 floating-point
instructions a vertex on the core's 2 FMA ports take at least 30 cycles, and
XLA's loop takes about 37 (1.2 ms for 100k vertices on one core at the
~3.1 GHz measured here). Measured once in C on this machine (gcc 12 -O3
-march=native, one core, same sizes): plain scalar code 1.8 ms, hardware
gathers (``vgatherdps``) 0.63 ms, a 64-entry table held in registers and read
with ``vpermt2ps`` 0.38 ms; on two cores that would be about 1.7x and 1x the
same-size bound. So within 2x of the bound needs instructions XLA:CPU does
not generate here; the library is as close as its scalar code gets.

Tried after that (jaxlib 0.10.2, Sapphire Rapids with AVX-512, GDS "not
affected"), none of which gave a hardware gather or a register permute.
No CPU that ``--xla_cpu_max_isa`` can select got a ``llvm.masked.gather``
in the optimised IR: not sapphirerapids (the host), skylake-avx512,
cascadelake, cooperlake or haswell. That fits LLVM's prefer-no-gather tuning
on these Intel targets, and haswell lacks fast-gather. XLA builds its target
from the host's name and features and has no ``-mattr`` or tuning
override.
``--xla_backend_extra_options`` does reach LLVM (an unknown option is
reported), but ``-force-target-supports-gather-scatter-ops``,
``-force-vector-width=16``, ``-vectorize-slp``, ``--xla_cpu_prefer_vector_width=512``
and ``--xla_cpu_enable_fast_math`` left the library loop scalar. LLVM's
remark on that loop: "cannot identify array bounds". The peers that LLVM does
vectorise still got scalar loads plus ``vinsertps``. Their times, each against
the library measured in the same process: ``vectorised look-ups`` 1.5x,
``take_along_axis`` on a broadcast table 1.9x, 16-lane at width 512 1.7x.
``--xla_cpu_use_fusion_emitters=false`` made the library 1.5-2.6x slower
(measured in separate processes while the machine's load changed).
Rows of a (64, 16) table gathered into a (V, 4) or (V, 3) output
stayed scalar (1.3-1.9x). A uint64 look-up of two packed entries needs
``jax_enable_x64``: without it the uint64 is silently uint32, and the
results are wrong.

float32, the library's default.
``python -m benchmarks bench_skin``.
"""

from __future__ import annotations


import numpy as np

from benchmarks.timing import copy_bandwidth, cores_used, interleaved_medians, median_of

V, K, J = 100_000, 4, 60
POSES = 8          # poses per call in the batched measurement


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


def apply_then_blend(points, joints, weights, mats):
    """Each influence's matrix applied to the point, then the results blended
    by weight (the book's order, :func:`toon3d.skin.skin_vertex`), with the
    same structure-of-arrays look-ups as the library."""
    import jax.numpy as jnp

    n = mats.shape[0]
    table = jnp.swapaxes(mats[:, :3, :].reshape(n, 12), 0, 1)
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    out = [0.0, 0.0, 0.0]
    for k in range(joints.shape[1]):
        e = [table[c].at[joints[:, k]].get(mode="promise_in_bounds") for c in range(12)]
        for i in range(3):
            out[i] = out[i] + weights[:, k] * (e[4 * i] * x + e[4 * i + 1] * y + e[4 * i + 2] * z
                                               + e[4 * i + 3])
    return jnp.stack(out, axis=-1)


def take_rows(points, joints, weights, mats):
    """Rows of a ``(J, 12)`` table gathered with ``jnp.take`` into ``(V, K, 12)``,
    blended and applied with ``einsum``."""
    import jax.numpy as jnp

    rows = jnp.take(mats[:, :3, :].reshape(mats.shape[0], 12), joints, axis=0)
    blended = jnp.einsum("vk,vkc->vc", weights, rows).reshape(-1, 3, 4)
    return jnp.einsum("vrc,vc->vr", blended[..., :3], points) + blended[..., 3]


def clamped_lookups(points, joints, weights, mats):
    """The previous library version: the same sum, on an unpadded table, so
    XLA clamps (and jnp wraps) every look-up's index."""
    import jax.numpy as jnp

    n = mats.shape[0]
    table = jnp.swapaxes(mats[:, :3, :].reshape(n, 12), 0, 1)
    acc = [0.0] * 12
    for k in range(joints.shape[1]):
        for c in range(12):
            acc[c] = acc[c] + weights[:, k] * table[c].at[joints[:, k]].get(mode="promise_in_bounds")
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    return jnp.stack([acc[4 * i] * x + acc[4 * i + 1] * y + acc[4 * i + 2] * z + acc[4 * i + 3]
                      for i in range(3)], axis=-1)


def vectorised_lookups(points, joints, weights, mats):
    """The same sum with ``lax.gather`` and no index handling: LLVM then
    vectorises the loop, one lane insert per look-up."""
    import jax.numpy as jnp
    from jax import lax

    def look_up(row, idx):
        return lax.gather(row, idx[:, None], lax.GatherDimensionNumbers((), (0,), (0,)), (1,),
                          mode="promise_in_bounds")

    n = mats.shape[0]
    table = jnp.swapaxes(mats[:, :3, :].reshape(n, 12), 0, 1)
    acc = [0.0] * 12
    for k in range(joints.shape[1]):
        for c in range(12):
            acc[c] = acc[c] + weights[:, k] * look_up(table[c], joints[:, k])
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    return jnp.stack([acc[4 * i] * x + acc[4 * i + 1] * y + acc[4 * i + 2] * z + acc[4 * i + 3]
                      for i in range(3)], axis=-1)


def lookups_only(points, joints, weights, mats):
    """Diagnostic: the library's 48 look-ups per vertex (padded table, masked
    indices), summed, nothing else."""
    import jax.numpy as jnp

    n = mats.shape[0]
    size = 1 << max(n - 1, 0).bit_length()
    table = jnp.swapaxes(jnp.pad(mats[:, :3, :].reshape(n, 12), ((0, size - n), (0, 0))), 0, 1)
    idx = jnp.bitwise_and(joints, size - 1)
    total = 0.0
    for k in range(joints.shape[1]):
        for c in range(12):
            total = total + table[c].at[idx[:, k]].get(mode="promise_in_bounds")
    return total


def stream_only(points, joints, weights, mats):
    """Diagnostic: every input read once and a ``(V, 3)`` output written, no look-ups."""
    s = sum(weights[:, k] + joints[:, k].astype(weights.dtype) for k in range(joints.shape[1]))
    return points * s[:, None]


def main():
    import os

    import jax
    import jax.numpy as jnp

    from toon3d import skin
    from toon3d.skin import native

    points, joints, weights, mats = _rig()
    want = numpy_lbs(points, joints, weights, mats)

    f = jax.jit(skin.linear_blend_skin)
    args = [jnp.asarray(a) for a in (points, joints, weights, mats)]
    got = np.asarray(f(*args))
    err = np.abs(got - want).max()
    assert err < 1e-4, f"the library and NumPy disagree by {err}"
    poses = jnp.asarray(np.stack([mats] + [_rig(seed)[3] for seed in range(1, POSES)]))
    batched = jax.jit(jax.vmap(skin.linear_blend_skin, (None, None, None, 0)))
    got = np.asarray(batched(*args[:3], poses))
    assert np.abs(got[0] - want).max() < 1e-4

    t_np = median_of(lambda: numpy_lbs(points, joints, weights, mats), repeats=5, warmup=1)
    compiled = {"library": f,
                f"library, {POSES} poses per call": lambda *a: batched(*a[:3], poses)}
    for name, fn, check in (("pure-JAX version (native=False)",
                             lambda *a: skin.linear_blend_skin(*a, native=False), True),
                            ("previous: clamped look-ups", clamped_lookups, True),
                            ("apply, then blend", apply_then_blend, True),
                            ("jnp.take rows + einsum", take_rows, True),
                            ("vectorised look-ups", vectorised_lookups, True),
                            ("look-ups alone (diagnostic)", lookups_only, False),
                            ("streaming alone (diagnostic)", stream_only, False)):
        g = jax.jit(fn)
        out = g(*args)
        if check:
            assert np.abs(np.asarray(out) - want).max() < 1e-4, name
        compiled[name] = g
    # The machine is shared, so its load changes within a run: time the JAX
    # versions round-robin so that every one sees the same conditions.
    others = interleaved_medians({k: (lambda g=g: g(*args).block_until_ready())
                                  for k, g in compiled.items()})
    t_lib = others.pop("library")
    t_pose = others.pop(f"library, {POSES} poses per call") / POSES
    t_jax = others["pure-JAX version (native=False)"]
    cores = cores_used(lambda: f(*args).block_until_ready())

    moved = (points.nbytes + joints.nbytes + weights.nbytes + mats.nbytes
             + want.astype(np.float32).nbytes)
    bw_same = copy_bandwidth(moved // 2)   # read + write together = `moved` bytes
    bw_dram = copy_bandwidth(256 * 2**20)
    bound_same = moved / bw_same
    bound_dram = moved / bw_dram

    print(f"LBS {V} vertices x {K} influences x {J} joints, float32, max |library - NumPy| = "
          f"{err:.1e}")
    print(f"  native kernel: {native.status()}")
    print(f"  library, one pose per call    {t_lib * 1e3:8.2f} ms   (on {cores:.1f} of "
          f"{os.cpu_count()} cores: CPU time / wall time)")
    print(f"  library, per pose of {POSES} a call {t_pose * 1e3:8.2f} ms   (jax.vmap over the poses)")
    print(f"  NumPy einsum                  {t_np * 1e3:8.2f} ms   -> the library is "
          f"{t_np / t_lib:5.1f}x faster (goal >= 2x)")
    for name, t in others.items():
        print(f"  {name:<35} {t * 1e3:8.2f} ms   ({t / t_lib:4.2f}x the library's time)")
    print(f"  bytes skinning must move: {moved / 1e6:.1f} MB (points, joint indices, weights, "
          f"matrices in; positions out)")
    for label, bw, bound in (("same-size set ", bw_same, bound_same),
                             ("256 MiB (DRAM)", bw_dram, bound_dram)):
        print(f"  copy bandwidth, {label} {bw / 1e9:6.1f} GB/s -> bound {bound * 1e3:6.2f} ms: "
              f"library at {t_lib / bound:4.1f}x (per pose of {POSES}: {t_pose / bound:4.1f}x, "
              f"pure JAX: {t_jax / bound:4.1f}x; goal within 2x)")
    print(f"  what limits the pure-JAX version: its look-ups alone take "
          f"{others['look-ups alone (diagnostic)'] / t_jax:.0%} of its time "
          f"({others['look-ups alone (diagnostic)'] / (V * K * 12) * 1e9:.2f} ns per look-up); "
          f"a JAX pass with no look-ups is {others['streaming alone (diagnostic)'] / bound_same:.1f}x "
          f"the bound")
    return dict(library_ms=t_lib * 1e3, per_pose_ms=t_pose * 1e3, numpy_ms=t_np * 1e3,
                speedup=t_np / t_lib, bound_ratio=t_lib / bound_same,
                bound_ratio_per_pose=t_pose / bound_same, bound_ratio_dram=t_lib / bound_dram,
                cores=cores, native=native.available(), **{k: v * 1e3 for k, v in others.items()})


if __name__ == "__main__":
    main()
