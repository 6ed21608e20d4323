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

Joint limits project each step onto a box. Every solver is one item, runs
under ``jax.jit`` as a ``lax.while_loop`` that stops at ``tol`` (distance)
or ``max_iters``, and batches with ``jax.vmap`` (10k targets at once).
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


def gradient_descent(fk, target, x0, optimizer=None, tol=1e-3, max_iters=1000,
                     lower=None, upper=None) -> IKResult:
    """Minimise ``1/2 |fk(x) - target|^2`` with an optax optimiser
    (default ``optax.adam(0.05)``)."""
    opt = optax.adam(0.05) if optimizer is None else optimizer
    target = jnp.ravel(target)
    f, v0, shape = _flat(fk, x0)

    def loss(v):
        r = f(v) - target
        return 0.5 * jnp.sum(r * r)

    def cond(state):
        _, _, i, err = state
        return (err > tol) & (i < max_iters)

    def body(state):
        v, s, i, _ = state
        g = jax.grad(loss)(v)
        updates, s = opt.update(g, s, v)
        v = _project(optax.apply_updates(v, updates), _r(lower), _r(upper))
        return v, s, i + 1, jnp.linalg.norm(f(v) - target)

    err0 = jnp.linalg.norm(f(v0) - target)
    v, _, i, err = jax.lax.while_loop(cond, body, (v0, opt.init(v0), 0, err0))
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


def levenberg_marquardt(fk, target, x0, tol=1e-3, max_iters=100, damping=1e-2,
                        damping_fixed=False, lower=None, upper=None,
                        jacobian=jax.jacfwd) -> IKResult:
    """Levenberg-Marquardt with Marquardt's scaling ``D = diag(J^T J) + I``.

    One iteration is one Jacobian and one small linear solve; a refused step
    still counts. With ``damping_fixed=True`` the damping never changes
    (Gauss-Newton when it is tiny). ``jacobian`` is ``jax.jacfwd`` (one
    forward pass per parameter) or ``jax.jacrev`` (one reverse pass per
    effector coordinate: cheaper for a 3D effector on a long chain; see
    ``benchmarks/bench_ik.py``).
    """
    target = jnp.ravel(target)
    f, v0, shape = _flat(fk, x0)
    lo, hi = _r(lower), _r(upper)
    m = target.shape[0]

    def cond(state):
        _, _, i, err = state
        return (err > tol) & (i < max_iters)

    def body(state):
        v, lam, i, err = state
        r = f(v) - target
        jac = jacobian(f)(v)
        # (J^T J + lam D) dx = -J^T r with D = diag(J^T J) + 1. Scaling by
        # D^(-1/2) and the push-through identity (A^T A + lam I)^-1 A^T =
        # A^T (A A^T + lam I)^-1 turn the n x n system into an m x m one
        # (m = 3 for a point effector), solved in closed form.
        scale = jnp.sum(jac * jac, axis=0) + 1.0
        jac_s = jac / jnp.sqrt(scale)[None]
        y = solve_spd(_gram(jac_s) + lam * jnp.eye(m, dtype=v.dtype), -r)
        step = jnp.sum(jac_s * y[:, None], axis=0) / jnp.sqrt(scale)
        v_new = _project(v + step, lo, hi)
        err_new = jnp.linalg.norm(f(v_new) - target)
        better = err_new < err
        if damping_fixed:
            lam_new = lam
            v, err = v_new, err_new
        else:
            lam_new = jnp.where(better, jnp.maximum(lam / 3.0, 1e-9), jnp.minimum(lam * 4.0, 1e9))
            v = jnp.where(better, v_new, v)
            err = jnp.where(better, err_new, err)
        return v, lam_new, i + 1, err

    err0 = jnp.linalg.norm(f(v0) - target)
    lam0 = jnp.asarray(damping, dtype=v0.dtype)
    v, _, i, err = jax.lax.while_loop(cond, body, (v0, lam0, 0, err0))
    return IKResult(v.reshape(shape), i, err)


def gauss_newton(fk, target, x0, tol=1e-3, max_iters=100, lower=None, upper=None,
                 jacobian=jax.jacfwd) -> IKResult:
    """Plain Gauss-Newton: Levenberg-Marquardt with a fixed, tiny damping
    (1e-6, enough to keep the solve finite at a singular pose)."""
    return levenberg_marquardt(fk, target, x0, tol, max_iters, damping=1e-6,
                               damping_fixed=True, lower=lower, upper=upper, jacobian=jacobian)


def damped_least_squares(fk, target, x0, tol=1e-3, max_iters=200, damping=0.05,
                         max_step=None, lower=None, upper=None,
                         jacobian=jax.jacfwd) -> IKResult:
    """Damped least squares: ``dx = J^T (J J^T + damping^2 I)^-1 e`` with
    ``e = target - fk(x)``, its length capped at ``max_step`` if given
    (Buss 2004, section 5)."""
    target = jnp.ravel(target)
    f, v0, shape = _flat(fk, x0)
    lo, hi = _r(lower), _r(upper)
    m = target.shape[0]

    def cond(state):
        _, i, err = state
        return (err > tol) & (i < max_iters)

    def body(state):
        v, i, _ = state
        e = target - f(v)
        if max_step is not None:
            norm = jnp.linalg.norm(e)
            e = e * jnp.minimum(1.0, max_step / jnp.maximum(norm, 1e-30))
        jac = jacobian(f)(v)
        y = solve_spd(_gram(jac) + damping ** 2 * jnp.eye(m, dtype=v.dtype), e)
        v = _project(v + jnp.sum(jac * y[:, None], axis=0), lo, hi)
        return v, i + 1, jnp.linalg.norm(f(v) - target)

    err0 = jnp.linalg.norm(f(v0) - target)
    v, i, err = jax.lax.while_loop(cond, body, (v0, 0, err0))
    return IKResult(v.reshape(shape), i, err)
