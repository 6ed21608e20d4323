"""Kinematic chains for inverse kinematics: links, joints and their limits.

Book: ch. 9, "Inverse kinematics" (pp. 168-183). A chain is a base point
and ``L`` links; link ``i`` is the bone vector ``offsets[i]`` turned by the
rotations of joints ``0..i``:

    p_0 = base,  p_{i+1} = p_i + (R_0 R_1 ... R_i) offsets[i]      (9.1)

and the end effector is ``p_L``. Two joint kinds:

- ``"hinge"``: one angle about a fixed axis (``axes[i]``) — a knee, an
  elbow, every joint of a planar chain;
- ``"ball"``: a rotation vector (axis times angle) through the exponential
  map — a hip, a shoulder. The exponential map is smooth at zero, so the
  forward kinematics, its gradient and its Jacobian are finite in the
  straight, rest pose (an axis-angle pair would divide by zero there).

Joint limits are a box ``[lower, upper]`` on the parameters (an angle range
for a hinge, a range per rotation-vector component for a ball joint).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from toon3d import quat
from toon3d._checks import as_float, trailing

KINDS = ("hinge", "ball")


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Chain:
    """A serial chain.

    Attributes:
      base: ``(3,)``. offsets: ``(L, 3)`` bone vectors in the rest pose.
      axes: ``(L, 3)`` hinge axes, each in its parent link's frame (hinges only).
      lower, upper: joint limits, ``(L,)`` for hinges, ``(L, 3)`` for balls.
      kind: ``"hinge"`` or ``"ball"`` (static).
    """

    base: jax.Array
    offsets: jax.Array
    axes: jax.Array
    lower: jax.Array
    upper: jax.Array
    kind: str = dataclasses.field(default="hinge", metadata=dict(static=True))

    @property
    def n_links(self) -> int:
        return self.offsets.shape[0]

    @property
    def param_shape(self) -> tuple[int, ...]:
        return (self.n_links,) if self.kind == "hinge" else (self.n_links, 3)

    @property
    def reach(self):
        return jnp.sum(jnp.linalg.norm(self.offsets, axis=-1))


def make_chain(offsets, kind="hinge", axes=(0.0, 0.0, 1.0), base=(0.0, 0.0, 0.0),
               lower=-np.inf, upper=np.inf) -> Chain:
    """A :class:`Chain`; ``axes``, ``lower`` and ``upper`` broadcast per joint."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}; got {kind!r}")
    offsets = trailing(offsets, (3,), "offsets")
    n = offsets.shape[0]
    shape = (n,) if kind == "hinge" else (n, 3)
    axes = jnp.broadcast_to(trailing(axes, (3,), "axes"), (n, 3)).astype(offsets.dtype)
    lower = jnp.broadcast_to(as_float(lower, "lower"), shape).astype(offsets.dtype)
    upper = jnp.broadcast_to(as_float(upper, "upper"), shape).astype(offsets.dtype)
    return Chain(trailing(base, (3,), "base").astype(offsets.dtype), offsets, axes, lower,
                 upper, kind)


def planar_chain(n_links: int = 10, length: float = 1.0, limit=None) -> Chain:
    """``n_links`` equal links along +x turning about z (a planar arm), total
    length ``length``; optional symmetric limit (radians) on every joint."""
    offsets = jnp.tile(jnp.array([[length / n_links, 0.0, 0.0]]), (n_links, 1))
    lim = np.inf if limit is None else limit
    return make_chain(offsets, "hinge", (0.0, 0.0, 1.0), lower=-lim, upper=lim)


def spatial_chain(n_links: int = 10, length: float = 1.0, limit=None) -> Chain:
    """``n_links`` equal links along +x with ball joints (a tentacle)."""
    offsets = jnp.tile(jnp.array([[length / n_links, 0.0, 0.0]]), (n_links, 1))
    lim = np.inf if limit is None else limit
    return make_chain(offsets, "ball", lower=-lim, upper=lim)


def joint_rotations(chain: Chain, params):
    """Each joint's rotation relative to its parent link, ``(L, 3, 3)``."""
    params = as_float(params, "params")
    if params.shape != chain.param_shape:
        raise ValueError(f"params must have shape {chain.param_shape} for a {chain.kind} chain "
                         f"of {chain.n_links} links; got {params.shape}")
    if chain.kind == "hinge":
        q = quat.from_axis_angle(chain.axes, params)
    else:
        q = quat.from_rotation_vector(params)
    return quat.to_matrix(q)


def forward(chain: Chain, params):
    """Every joint position and the end effector, ``(L + 1, 3)`` (9.1).
    One chain — batch with ``jax.vmap``.

    The loop over links is unrolled at trace time (``L`` is static) and the
    3x3 products are written as broadcast multiply-and-sum: under ``vmap``
    and ``jacfwd`` XLA then fuses the whole chain into a few elementwise
    loops, where batched tiny matrix products would each be a separate,
    slow call on CPU.
    """
    r = joint_rotations(chain, params)
    rot = jnp.eye(3, dtype=r.dtype)
    p = chain.base.astype(r.dtype)
    points = [p]
    for i in range(chain.n_links):
        rot = jnp.sum(rot[:, :, None] * r[i][None, :, :], axis=1)
        p = p + jnp.sum(rot * chain.offsets[i].astype(r.dtype)[None, :], axis=1)
        points.append(p)
    return jnp.stack(points, axis=0)


def end_effector(chain: Chain, params):
    """The end of the last link, ``(3,)``."""
    return forward(chain, params)[-1]


def clamp(chain: Chain, params):
    """Project parameters onto the joint limits (a box)."""
    return jnp.clip(params, chain.lower, chain.upper)


def random_params(chain: Chain, key, n: int, scale: float = 1.0):
    """``n`` random joint parameters within the limits (and within ``scale``
    radians per joint), ``(n, *param_shape)`` — reachable targets come from
    their end effectors."""
    lo = jnp.maximum(chain.lower, -scale)[None]
    hi = jnp.minimum(chain.upper, scale)[None]
    u = jax.random.uniform(key, (n,) + chain.param_shape, dtype=chain.offsets.dtype)
    return lo + u * (hi - lo)
