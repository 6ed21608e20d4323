"""IK by gradient methods, from one forward-kinematics function.

Every solver here takes ``fk(x) -> (m,)`` (the effector positions of joint
parameters ``x``, any shape), a target ``(m,)`` and a start ``x0``, and
minimises the residual ``r(x) = fk(x) - target``:

- :func:`gradient_descent`: an optax optimiser (Adam by default) on
  ``1/2 |r|^2`` with ``jax.grad`` — simple, needs many steps;
- :func:`levenberg_marquardt`: Gauss-Newton steps ``(J^T J + lambda D) dx = -J^T r``
  with ``J = jax.jacfwd(fk)`` and the damping ``lambda`` adapted — shrunk
  after a step that lowers the error, grown (and the step refused) after one
  that does not (Levenberg 1944, Marquardt 1963); ``damping_fixed=True``
  with a tiny ``lambda`` is plain Gauss-Newton;
- :func:`damped_least_squares`: ``dx = J^T (J J^T + lambda^2 I)^-1 e``, the
  robotics form (Wampler 1986; Buss, "Introduction to inverse kinematics
  with Jacobian transpose, pseudoinverse and damped least squares", 2004).

The Jacobian comes from the same ``fk`` by ``jax.jacfwd`` (or
``jax.jacrev``); a solver also takes ``value_and_jacobian``, a function
computing ``fk`` and its Jacobian together, such as the chain's closed-form
:func:`toon3d.ik.effector_jacobian`, which the tests check against
``jax.jacfwd``. Joint limits project each step onto a box. Every solver is
one item, runs under ``jax.jit`` as a ``lax.while_loop`` that stops at
``tol`` (distance) or ``max_iters``, and batches with ``jax.vmap``: one
``vmap`` over 10 000 targets runs a single loop until the slowest target
stops, every operation in it elementwise over the batch.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import optax


class IKResult(NamedTuple):
    x: jax.Array            # solved parameters
    iterations: jax.Array   # steps taken (int)
    error: jax.Array        # final |fk(x) - target|


def _project(x, lower, upper):
    if lower is None and upper is None:
        return x
    lo = -jnp.inf if lower is None else lower
    hi = jnp.inf if upper is None else upper
    return jnp.clip(x, lo, hi)


def _flat(fk, x0):
    """``fk`` as a function of a flat parameter vector."""
    shape = x0.shape

    def f(v):
        return jnp.ravel(fk(v.reshape(shape)))

    return f, jnp.ravel(x0), shape


def _residuals(fk, target, shape, jacobian, value_and_jacobian):
    """``v -> (r, J)``: the residual ``fk(x) - target`` ``(m,)`` and its
    Jacobian ``(m, n)`` at the flat parameters ``v``, from ``jacobian(fk)`` or
    from a ``value_and_jacobian`` that computes both in one pass."""
    m = target.shape[0]
    if value_and_jacobian is None:
        def f(v):
            return jnp.ravel(fk(v.reshape(shape)))

        def rj(v):
            return f(v) - target, jacobian(f)(v)
    else:
        def rj(v):
            value, jac = value_and_jacobian(v.reshape(shape))
            return jnp.ravel(value) - target, jnp.reshape(jac, (m, -1))
    return rj


def _norm(r):
    return jnp.sqrt(jnp.sum(r * r))


def gradient_descent(fk, target, x0, optimizer=None, tol=1e-3, max_iters=1000,
                     lower=None, upper=None, value_and_jacobian=None) -> IKResult:
    """Minimise ``1/2 |fk(x) - target|^2`` with an optax optimiser
    (default ``optax.adam(0.05)``).

    The gradient is ``jax.grad`` of that loss, or ``J^T r`` when
    ``value_and_jacobian`` (``x -> (fk(x), d fk / dx)``, e.g.
    :func:`toon3d.ik.effector_jacobian`) is given. One iteration evaluates the
    function and its gradient once: at the new point, which both measures the
    error and gives the next step.
    """
    opt = optax.adam(0.05) if optimizer is None else optimizer
    target = jnp.ravel(target)
    f, v0, shape = _flat(fk, x0)
    lo, hi = _r(lower), _r(upper)

    if value_and_jacobian is None:
        def error_and_grad(v):
            loss, g = jax.value_and_grad(lambda v: 0.5 * jnp.sum((f(v) - target) ** 2))(v)
            return jnp.sqrt(2.0 * loss), g
    else:
        rj = _residuals(fk, target, shape, None, value_and_jacobian)

        def error_and_grad(v):
            r, jac = rj(v)
            return _norm(r), jnp.sum(jac * r[:, None], axis=0)

    def cond(state):
        _, _, i, err, _ = state
        return (err > tol) & (i < max_iters)

    def body(state):
        v, s, i, _, g = state
        updates, s = opt.update(g, s, v)
        v = _project(optax.apply_updates(v, updates), lo, hi)
        err, g = error_and_grad(v)
        return v, s, i + 1, err, g

    err0, g0 = error_and_grad(v0)
    v, _, i, err, _ = jax.lax.while_loop(cond, body, (v0, opt.init(v0), 0, err0, g0))
    return IKResult(v.reshape(shape), i, err)


def _r(b):
    return None if b is None else jnp.ravel(b)


def _gram(jac):
    """``J J^T`` (``(m, m)``) as multiply-and-sum, which fuses under vmap."""
    return jnp.sum(jac[:, None, :] * jac[None, :, :], axis=-1)


def solve_spd(a, b):
    """Solve ``a x = b`` for a small symmetric positive-definite ``a``
    (``(m, m)``): in closed form (the adjugate) when ``m <= 3`` — a 3D
    effector's normal equations — so that a vmapped batch of solves is
    elementwise arithmetic; ``jnp.linalg.solve`` otherwise."""
    m = a.shape[-1]
    if m == 1:
        return b / a[..., 0]
    if m == 2:
        det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
        return jnp.stack([a[1, 1] * b[0] - a[0, 1] * b[1], a[0, 0] * b[1] - a[1, 0] * b[0]]) / det
    if m == 3:
        c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
        c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
        c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
        c11 = a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]
        c12 = a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]
        c22 = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
        det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
        return jnp.stack([c00 * b[0] + c01 * b[1] + c02 * b[2],
                          c01 * b[0] + c11 * b[1] + c12 * b[2],
                          c02 * b[0] + c12 * b[1] + c22 * b[2]]) / det
    return jnp.linalg.solve(a, b)


def _column_norms2(jac):
    """``diag(J^T J)``, ``(n,)``; row by row for a point effector (elementwise under vmap)."""
    if jac.shape[0] <= 3:
        return sum(jac[a] * jac[a] for a in range(jac.shape[0]))
    return jnp.sum(jac * jac, axis=0)


def _damped_step(jac, r, damping, scale=None):
    """``J_s^T (J_s J_s^T + damping I)^-1 r`` with ``J_s = J diag(scale)^-1/2``
    (no scaling if ``scale`` is None), unscaled back: ``(n,)``.

    For ``m <= 3`` rows the ``m x m`` system is built and solved entry by
    entry, so that under ``vmap`` every operation is elementwise over the
    batch or a short sum over the parameters (no ``(B, m, n)`` products).
    """
    m = jac.shape[0]
    inv = None if scale is None else 1.0 / scale
    if m <= 3:
        rows = [jac[a] for a in range(m)]
        weighted = rows if inv is None else [row * inv for row in rows]
        gram = jnp.stack([jnp.stack([jnp.sum(weighted[a] * rows[b]) + (damping if a == b else 0.0)
                                     for b in range(m)]) for a in range(m)])
        y = solve_spd(gram, r)
        return sum(weighted[a] * y[a] for a in range(m))
    jac_s = jac if inv is None else jac * jnp.sqrt(inv)[None]
    y = solve_spd(_gram(jac_s) + damping * jnp.eye(m, dtype=jac.dtype), r)
    step = jnp.sum(jac_s * y[:, None], axis=0)
    return step if inv is None else step * jnp.sqrt(inv)


def levenberg_marquardt(fk, target, x0, tol=1e-3, max_iters=100, damping=1e-1,
                        damping_fixed=False, lower=None, upper=None,
                        jacobian=jax.jacfwd, value_and_jacobian=None) -> IKResult:
    """Levenberg-Marquardt with Marquardt's scaling ``D = diag(J^T J) + I``.

    One iteration is one trial step: a small linear solve, then the function
    and its Jacobian at the trial point (kept if the step is taken, so the
    next iteration needs no new evaluation). A refused step still counts.
    With ``damping_fixed=True`` the damping never changes (Gauss-Newton when
    it is tiny). ``jacobian`` is ``jax.jacfwd`` (one forward pass per
    parameter) or ``jax.jacrev`` (one reverse pass per effector coordinate);
    ``value_and_jacobian``, a function ``x -> (fk(x), d fk / dx)`` such as
    :func:`toon3d.ik.effector_jacobian` (one pass for both), replaces them.
    See ``benchmarks/bench_ik.py`` for what each costs.

    The starting damping, 0.1 of the scaled ``J^T J``, keeps the first steps
    from a nearly straight chain short: a smaller one (1e-2) lets them swing
    the chain far past the target and costs the slowest tenth of targets
    15-20 iterations instead of 5-6.
    """
    target = jnp.ravel(target)
    _, v0, shape = _flat(fk, x0)
    rj = _residuals(fk, target, shape, jacobian, value_and_jacobian)
    lo, hi = _r(lower), _r(upper)

    def cond(state):
        _, _, _, _, i, err = state
        return (err > tol) & (i < max_iters)

    def body(state):
        v, r, jac, lam, i, err = state
        # (J^T J + lam D) dx = -J^T r with D = diag(J^T J) + 1. Scaling by
        # D^(-1/2) and the push-through identity (A^T A + lam I)^-1 A^T =
        # A^T (A A^T + lam I)^-1 turn the n x n system into an m x m one
        # (m = 3 for a point effector), solved in closed form.
        scale = _column_norms2(jac) + 1.0
        v_new = _project(v + _damped_step(jac, -r, lam, scale), lo, hi)
        r_new, jac_new = rj(v_new)
        err_new = _norm(r_new)
        if damping_fixed:
            return v_new, r_new, jac_new, lam, i + 1, err_new
        better = err_new < err
        lam = jnp.where(better, jnp.maximum(lam / 3.0, 1e-9), jnp.minimum(lam * 4.0, 1e9))

        def keep(new, old):
            return jnp.where(better, new, old)

        return (keep(v_new, v), keep(r_new, r), keep(jac_new, jac), lam, i + 1,
                keep(err_new, err))

    r0, jac0 = rj(v0)
    lam0 = jnp.asarray(damping, dtype=v0.dtype)
    v, _, _, _, i, err = jax.lax.while_loop(cond, body, (v0, r0, jac0, lam0, 0, _norm(r0)))
    return IKResult(v.reshape(shape), i, err)


def gauss_newton(fk, target, x0, tol=1e-3, max_iters=100, lower=None, upper=None,
                 jacobian=jax.jacfwd, value_and_jacobian=None) -> IKResult:
    """Plain Gauss-Newton: Levenberg-Marquardt with a fixed, tiny damping
    (1e-6, enough to keep the solve finite at a singular pose)."""
    return levenberg_marquardt(fk, target, x0, tol, max_iters, damping=1e-6,
                               damping_fixed=True, lower=lower, upper=upper, jacobian=jacobian,
                               value_and_jacobian=value_and_jacobian)


def damped_least_squares(fk, target, x0, tol=1e-3, max_iters=200, damping=0.05,
                         max_step=None, lower=None, upper=None,
                         jacobian=jax.jacfwd, value_and_jacobian=None) -> IKResult:
    """Damped least squares: ``dx = J^T (J J^T + damping^2 I)^-1 e`` with
    ``e = target - fk(x)``, its length capped at ``max_step`` if given
    (Buss 2004, section 5). ``jacobian`` and ``value_and_jacobian`` as for
    :func:`levenberg_marquardt`; one iteration is one step and one
    evaluation of the function and its Jacobian."""
    target = jnp.ravel(target)
    _, v0, shape = _flat(fk, x0)
    rj = _residuals(fk, target, shape, jacobian, value_and_jacobian)
    lo, hi = _r(lower), _r(upper)

    def cond(state):
        _, _, _, i, err = state
        return (err > tol) & (i < max_iters)

    def body(state):
        v, r, jac, i, err = state
        e = -r
        if max_step is not None:
            e = e * jnp.minimum(1.0, max_step / jnp.maximum(err, 1e-30))
        v = _project(v + _damped_step(jac, e, damping ** 2), lo, hi)
        r, jac = rj(v)
        return v, r, jac, i + 1, _norm(r)

    r0, jac0 = rj(v0)
    v, _, _, i, err = jax.lax.while_loop(cond, body, (v0, r0, jac0, 0, _norm(r0)))
    return IKResult(v.reshape(shape), i, err)
