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


def levenberg_marquardt(fk, target, x0, tol=1e-3, max_iters=100, damping=1e-2,
                        damping_fixed=False, lower=None, upper=None) -> IKResult:
    """Levenberg-Marquardt with Marquardt's scaling ``D = diag(J^T J) + I``.

    One iteration is one Jacobian (``jax.jacfwd``) and one small linear solve;
    a refused step still counts. With ``damping_fixed=True`` the damping
    never changes (Gauss-Newton when it is tiny).
    """
    target = jnp.ravel(target)
    f, v0, shape = _flat(fk, x0)
    lo, hi = _r(lower), _r(upper)
    n = v0.shape[0]

    def cond(state):
        _, _, i, err = state
        return (err > tol) & (i < max_iters)

    def body(state):
        v, lam, i, err = state
        r = f(v) - target
        jac = jax.jacfwd(f)(v)
        jtj = jac.T @ jac
        scale = jnp.diag(jtj) + 1.0
        step = jnp.linalg.solve(jtj + lam * jnp.diag(scale) + 1e-12 * jnp.eye(n, dtype=v.dtype),
                                -jac.T @ r)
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


def gauss_newton(fk, target, x0, tol=1e-3, max_iters=100, lower=None, upper=None) -> IKResult:
    """Plain Gauss-Newton: Levenberg-Marquardt with a fixed, tiny damping
    (1e-6, enough to keep the solve finite at a singular pose)."""
    return levenberg_marquardt(fk, target, x0, tol, max_iters, damping=1e-6,
                               damping_fixed=True, lower=lower, upper=upper)


def damped_least_squares(fk, target, x0, tol=1e-3, max_iters=200, damping=0.05,
                         max_step=None, lower=None, upper=None) -> IKResult:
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
        jac = jax.jacfwd(f)(v)
        y = jnp.linalg.solve(jac @ jac.T + damping ** 2 * jnp.eye(m, dtype=v.dtype), e)
        v = _project(v + jac.T @ y, lo, hi)
        return v, i + 1, jnp.linalg.norm(f(v) - target)

    err0 = jnp.linalg.norm(f(v0) - target)
    v, i, err = jax.lax.while_loop(cond, body, (v0, 0, err0))
    return IKResult(v.reshape(shape), i, err)
