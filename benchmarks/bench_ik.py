"""IK on a 10-link chain, planar (hinges) and spatial (ball joints): every
method on the same fixed-seed reachable targets, tolerance 1e-3 of the reach.

For each method: the median (and 90th percentile) number of iterations, the
share of targets reached, the time of one solve (jitted, one target at a
time, median) and the time to solve N targets at once with ``jax.vmap`` —
a batched while-loop runs until its slowest target stops, so the batch time
is set by the iteration cap and the stragglers, not the median. LM is run
twice: with ``jax.jacfwd`` Jacobians (30 forward passes for the spatial
chain) and with ``jax.jacrev`` (3 reverse passes) capped at 30 iterations.
The peers are each other, measured in the same run. float32.
``python -m benchmarks bench_ik`` (N = 10 000; ``--quick`` for 1 000).
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

LINKS = 10
CHUNK = 64  # targets per vmapped chunk of the batch


def _timed(fn, *args, repeat=3):
    import jax

    jax.block_until_ready(fn(*args))  # compile
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn(*args))
        times.append(time.perf_counter() - t0)
    return out, statistics.median(times)


def methods(chain):
    import jax
    import jax.numpy as jnp

    from toon3d import ik

    x0 = jnp.full(chain.param_shape, 0.1, dtype=jnp.float32)
    p0 = ik.forward(chain, x0)
    tol = 1e-3 * float(chain.reach)
    fk = lambda x: ik.end_effector(chain, x)  # noqa: E731
    return tol, {
        "gradient descent (Adam)": lambda g: ik.gradient_descent(fk, g, x0, tol=tol, max_iters=2000),
        "Gauss-Newton": lambda g: ik.gauss_newton(fk, g, x0, tol=tol, max_iters=100),
        "Levenberg-Marquardt": lambda g: ik.levenberg_marquardt(fk, g, x0, tol=tol, max_iters=100),
        "LM, jacrev, <= 30 it": lambda g: ik.levenberg_marquardt(fk, g, x0, tol=tol, max_iters=30,
                                                                 jacobian=jax.jacrev),
        "damped least squares": lambda g: ik.damped_least_squares(fk, g, x0, tol=tol, max_iters=200),
        "CCD": lambda g: ik.solve_ccd_positions(p0, g, tol=tol, max_iters=300),
        "FABRIK": lambda g: ik.fabrik(p0, g, tol=tol, max_iters=200),
    }


def run(kind: str, n: int, n_single: int = 20):
    import jax

    from toon3d import ik

    chain = ik.planar_chain(LINKS, 1.0) if kind == "planar" else ik.spatial_chain(LINKS, 1.0)
    params = ik.random_params(chain, jax.random.PRNGKey(2026), n, scale=0.6)
    goals = jax.jit(jax.vmap(lambda x: ik.end_effector(chain, x)))(params)
    tol, table = methods(chain)
    print(f"{kind} chain, {LINKS} links, reach {float(chain.reach):.1f}, tolerance {tol:.0e}, "
          f"{n} fixed-seed reachable targets")
    print(f"  {'method':<24} {'median it':>9} {'p90 it':>7} {'reached':>8} {'one solve':>11} "
          f"{f'{n} (vmap/{CHUNK})':>12} {'per target':>11}")
    rows = {}
    for name, solve in table.items():
        # vmap in chunks: each chunk's working set stays in cache and waits
        # only for its own slowest target (3x faster here than one 10k vmap).
        batch = jax.jit(lambda g, solve=solve: jax.lax.map(solve, g, batch_size=CHUNK))
        res, t_batch = _timed(batch, goals, repeat=1)
        single = jax.jit(solve)
        jax.block_until_ready(single(goals[0]))
        one = []
        for g in goals[:n_single]:
            t0 = time.perf_counter()
            jax.block_until_ready(single(g))
            one.append(time.perf_counter() - t0)
        it = np.asarray(res.iterations)
        reached = float(np.mean(np.asarray(res.error) <= tol))
        rows[name] = dict(median=float(np.median(it)), p90=float(np.percentile(it, 90)),
                          reached=reached, single_s=statistics.median(one), batch_s=t_batch)
        print(f"  {name:<24} {np.median(it):9.1f} {np.percentile(it, 90):7.1f} {reached * 100:7.1f}% "
              f"{statistics.median(one) * 1e6:9.0f} µs {t_batch:10.3f} s {t_batch / n * 1e6:9.1f} µs")
    lm, fast = rows["Levenberg-Marquardt"], rows["LM, jacrev, <= 30 it"]
    print(f"  goal: LM median iterations <= 10: {lm['median']:.0f} ({'met' if lm['median'] <= 10 else 'missed'}); "
          f"{n} targets in <= 1 s: jacfwd {lm['batch_s']:.2f} s, jacrev capped at 30 iterations "
          f"{fast['batch_s']:.2f} s with {fast['reached'] * 100:.1f}% reached "
          f"({'met' if min(lm['batch_s'], fast['batch_s']) <= 1 else 'missed'} on this machine)")
    base = rows["Levenberg-Marquardt"]["batch_s"]
    print("  batch time relative to LM: " + ", ".join(
        f"{k} {v['batch_s'] / base:.2f}x" for k, v in rows.items() if k != "Levenberg-Marquardt"))
    return rows


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    n = 1000 if "--quick" in argv else 10_000
    return {kind: run(kind, n) for kind in ("planar", "spatial")}


if __name__ == "__main__":
    main()
