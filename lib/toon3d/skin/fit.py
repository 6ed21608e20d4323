"""Fitting skinning weights to example poses by gradient descent.

Given the bind pose, a few example poses (their skinning matrices) and where
an artist (or a simulation, or a scan) put the points in each, find weights
that make linear-blend skinning reproduce them. Weights are kept valid —
non-negative and summing to one over each point's influences — by
parametrising them as a softmax of free logits, so plain unconstrained
optimisers (optax's Adam) apply. This is the idea behind skinning
decomposition methods (e.g. Le and Deng 2012, "Smooth skinning decomposition
with rigid bones"), reduced to its simplest form: the bones are known, only
the weights are fitted.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import optax

from toon3d.skin.blend import linear_blend_skin


class WeightFit(NamedTuple):
    weights: jax.Array   # (V, K)
    losses: jax.Array    # (steps,) mean squared error per step


def weights_from_logits(logits):
    """Softmax over the influences: valid weights from free parameters."""
    return jax.nn.softmax(logits, axis=-1)


def pose_error(weights, points, joints, example_matrices, example_points):
    """Mean squared distance between skinned and example points over all
    example poses. ``example_matrices (P, J, 4, 4)``, ``example_points (P, V, 3)``."""
    skinned = jax.vmap(linear_blend_skin, in_axes=(None, None, None, 0))(
        points, joints, weights, example_matrices)
    return jnp.mean(jnp.sum((skinned - example_points) ** 2, axis=-1))


def fit_weights(points, joints, example_matrices, example_points, initial_weights=None,
                steps: int = 300, learning_rate: float = 0.1) -> WeightFit:
    """Fit ``(V, K)`` weights for the given influences to example poses with
    Adam on softmax logits. Jitted; the loop is a ``lax.scan``.

    Args:
      points: ``(V, 3)`` bind pose. joints: ``(V, K)`` int influences.
      example_matrices: ``(P, J, 4, 4)`` skinning matrices of P poses.
      example_points: ``(P, V, 3)`` target positions.
      initial_weights: ``(V, K)`` start (default: uniform).
    """
    k = joints.shape[1]
    if initial_weights is None:
        logits = jnp.zeros(joints.shape, dtype=jnp.asarray(points).dtype)
    else:
        logits = jnp.log(jnp.clip(jnp.asarray(initial_weights), 1e-6, 1.0))
    del k
    opt = optax.adam(learning_rate)

    def loss(lg):
        return pose_error(weights_from_logits(lg), points, joints, example_matrices,
                          example_points)

    @jax.jit
    def run(lg):
        def step(carry, _):
            lg, state = carry
            value, g = jax.value_and_grad(loss)(lg)
            updates, state = opt.update(g, state, lg)
            return (optax.apply_updates(lg, updates), state), value

        (lg, _), losses = jax.lax.scan(step, (lg, opt.init(lg)), None, length=steps)
        return lg, losses

    lg, losses = run(logits)
    return WeightFit(weights_from_logits(lg), losses)
