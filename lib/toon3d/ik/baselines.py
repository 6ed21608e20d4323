"""Geometric IK baselines: cyclic coordinate descent and FABRIK, and the
analytic two-bone leg.

Book: ch. 9. **CCD** (Wang and Chen 1991; the method of most games of the
book's time) visits the joints from the end effector back to the base and
turns each so that the effector points at the target as seen from that
joint. **FABRIK** (Aristidou and Lasenby 2011) drags the chain to the target
and back to the base along straight lines, keeping link lengths. Both work
on joint positions; :func:`solve_ccd` also works on a :class:`Chain`'s joint
parameters, so it can respect joint limits.

:func:`two_bone` places a knee (or elbow) exactly by the law of cosines —
the solver a game uses for every leg on every frame.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from toon3d import quat
from toon3d._checks import safe_norm, trailing
from toon3d.ik.chain import Chain, forward, joint_rotations
from toon3d.ik.solvers import IKResult


def rotation_between(a, b):
    """The unit quaternion of the smallest rotation turning direction ``a``
    onto direction ``b`` (``(..., 3)`` each). Opposite directions turn by pi
    about an axis perpendicular to ``a``; a zero vector gives the identity."""
    a = a / jnp.maximum(safe_norm(a)[..., None], 1e-30)
    b = b / jnp.maximum(safe_norm(b)[..., None], 1e-30)
    w = 1.0 + jnp.sum(a * b, axis=-1, keepdims=True)
    v = jnp.cross(a, b)
    # Antiparallel: pick the axis perpendicular to a that is furthest from x.
    helper = jnp.where(jnp.abs(a[..., :1]) < 0.9, jnp.array([1.0, 0.0, 0.0], a.dtype),
                       jnp.array([0.0, 1.0, 0.0], a.dtype))
    perp = jnp.cross(a, helper)
    opposite = w < 1e-12
    q = jnp.where(opposite, jnp.concatenate([jnp.zeros_like(w), perp], -1),
                  jnp.concatenate([w, v], -1))
    return quat.normalize(q)


def ccd_sweep(positions, target):
    """One CCD sweep over a chain of joint positions ``(n, 3)`` (base first,
    end effector last): for each joint from the one before the effector back
    to the base, turn everything beyond it about it so that the effector lies
    on the line from the joint to ``target``. Link lengths are kept.

    Returns:
      ``(n, 3)`` the new positions; the base never moves.
    """
    p = trailing(positions, (3,), "positions")
    target = trailing(target, (3,), "target")
    n = p.shape[0]
    index = jnp.arange(n)

    def joint(k, p):
        i = n - 2 - k
        pivot = p[i]
        q = rotation_between(p[-1] - pivot, target - pivot)
        moved = quat.rotate(jnp.broadcast_to(q, p.shape[:-1] + (4,)), p - pivot[None]) + pivot[None]
        return jnp.where((index > i)[:, None], moved, p)

    return jax.lax.fori_loop(0, n - 1, joint, p)


def solve_ccd_positions(positions, target, tol=1e-3, max_iters=200) -> IKResult:
    """Repeat :func:`ccd_sweep` until the effector is within ``tol``."""
    target = trailing(target, (3,), "target")

    def cond(s):
        _, i, err = s
        return (err > tol) & (i < max_iters)

    def body(s):
        p, i, _ = s
        p = ccd_sweep(p, target)
        return p, i + 1, jnp.linalg.norm(p[-1] - target)

    p0 = trailing(positions, (3,), "positions")
    p, i, err = jax.lax.while_loop(cond, body, (p0, 0, jnp.linalg.norm(p0[-1] - target)))
    return IKResult(p, i, err)


def _ccd_joint(chain: Chain, params, i, target):
    """Turn joint ``i`` of a chain towards the target, within its limits."""
    pts = forward(chain, params)
    rots = joint_rotations(chain, params)
    # Frame of link i - 1: product of the rotations before joint i.
    frames = jax.lax.associative_scan(jnp.matmul, rots)
    eye = jnp.eye(3, dtype=rots.dtype)
    parent = jnp.where(i > 0, frames[jnp.maximum(i - 1, 0)], eye)
    a, b = pts[-1] - pts[i], target - pts[i]
    if chain.kind == "hinge":
        w = parent @ chain.axes[i]
        w = w / jnp.linalg.norm(w)
        a_p, b_p = a - jnp.dot(a, w) * w, b - jnp.dot(b, w) * w
        angle = jnp.arctan2(jnp.dot(w, jnp.cross(a_p, b_p)), jnp.dot(a_p, b_p))
        new = jnp.clip(params[i] + angle, chain.lower[i], chain.upper[i])
    else:
        q_world = quat.to_matrix(rotation_between(a, b))
        local = parent.T @ q_world @ parent @ rots[i]
        new = jnp.clip(quat.to_rotation_vector(quat.from_matrix(local)),
                       chain.lower[i], chain.upper[i])
    return params.at[i].set(new)


def solve_ccd(chain: Chain, target, x0, tol=1e-3, max_iters=200) -> IKResult:
    """CCD on a chain's joint parameters, joint limits respected; one
    iteration is one sweep from the last joint to the first."""
    target = trailing(target, (3,), "target")
    n = chain.n_links

    def sweep(x):
        return jax.lax.fori_loop(0, n, lambda k, x: _ccd_joint(chain, x, n - 1 - k, target), x)

    def cond(s):
        _, i, err = s
        return (err > tol) & (i < max_iters)

    def body(s):
        x, i, _ = s
        x = sweep(x)
        return x, i + 1, jnp.linalg.norm(forward(chain, x)[-1] - target)

    err0 = jnp.linalg.norm(forward(chain, x0)[-1] - target)
    x, i, err = jax.lax.while_loop(cond, body, (x0, 0, err0))
    return IKResult(x, i, err)


def fabrik(positions, target, tol=1e-3, max_iters=100) -> IKResult:
    """FABRIK (Aristidou and Lasenby 2011) on joint positions ``(n, 3)``.
    An unreachable target gets the chain stretched straight towards it.
    One iteration is one backward and one forward pass."""
    p0 = trailing(positions, (3,), "positions")
    target = trailing(target, (3,), "target")
    lengths = jnp.linalg.norm(jnp.diff(p0, axis=0), axis=-1)
    base = p0[0]

    def toward(a, b, d):  # the point at distance d from a towards b
        v = b - a
        return a + d * v / jnp.maximum(jnp.linalg.norm(v), 1e-30)

    def backward(p):
        def step(nxt, x):
            cur, d = x
            new = toward(nxt, cur, d)
            return new, new
        _, rest = jax.lax.scan(step, target, (p[:-1][::-1], lengths[::-1]))
        return jnp.concatenate([rest[::-1], target[None]], axis=0)

    def forward_pass(p):
        def step(prev, x):
            cur, d = x
            new = toward(prev, cur, d)
            return new, new
        _, rest = jax.lax.scan(step, base, (p[1:], lengths))
        return jnp.concatenate([base[None], rest], axis=0)

    def cond(s):
        _, i, err = s
        return (err > tol) & (i < max_iters)

    def body(s):
        p, i, _ = s
        p = forward_pass(backward(p))
        return p, i + 1, jnp.linalg.norm(p[-1] - target)

    reachable = jnp.linalg.norm(target - base) <= jnp.sum(lengths)
    along = jnp.concatenate([jnp.zeros(1, p0.dtype), jnp.cumsum(lengths)])[:, None]
    direction = (target - base) / jnp.maximum(jnp.linalg.norm(target - base), 1e-30)
    straight = base[None] + along * direction[None]
    p, i, err = jax.lax.while_loop(cond, body, (p0, 0, jnp.linalg.norm(p0[-1] - target)))
    p = jnp.where(reachable, p, straight)
    return IKResult(p, jnp.where(reachable, i, 1), jnp.linalg.norm(p[-1] - target))


def two_bone(root, mid, end, target, pole=None):
    """The analytic two-bone solve: new ``(mid, end)`` with both bone lengths
    kept, the end on ``target`` (or as near as the bones reach), and the
    middle joint bent towards ``pole`` (default: where it bends now).

    With ``a = |mid - root|``, ``b = |end - mid|`` and ``d`` the distance
    to the target (clamped into ``[|a - b|, a + b]``), the angle at the root
    is ``acos((a^2 + d^2 - b^2) / (2 a d))`` (the law of cosines). All
    arguments ``(..., 3)``; differentiable away from full stretch.
    """
    root, mid, end = (trailing(x, (3,), n) for x, n in ((root, "root"), (mid, "mid"),
                                                         (end, "end")))
    target = trailing(target, (3,), "target")
    pole = mid if pole is None else trailing(pole, (3,), "pole")
    a = jnp.linalg.norm(mid - root, axis=-1)
    b = jnp.linalg.norm(end - mid, axis=-1)
    to_target = target - root
    dist = jnp.linalg.norm(to_target, axis=-1)
    eps = 1e-9 * (a + b)
    d = jnp.clip(dist, jnp.abs(a - b) + eps, a + b - eps)
    # A target on the root gives no direction: keep the leg's current one.
    current = (end - root) / jnp.maximum(jnp.linalg.norm(end - root, axis=-1), 1e-30)[..., None]
    direction = jnp.where((dist > eps)[..., None],
                          to_target / jnp.maximum(dist, 1e-30)[..., None], current)
    cos_root = jnp.clip((a * a + d * d - b * b) / (2 * a * d), -1.0, 1.0)
    sin_root = jnp.sqrt(1.0 - cos_root * cos_root)
    bend = pole - root
    bend = bend - jnp.sum(bend * direction, -1, keepdims=True) * direction
    bend = bend / jnp.maximum(jnp.linalg.norm(bend, axis=-1, keepdims=True), 1e-30)
    new_mid = root + a[..., None] * (cos_root[..., None] * direction + sin_root[..., None] * bend)
    new_end = root + d[..., None] * direction
    return new_mid, new_end
