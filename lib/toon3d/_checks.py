"""Small shared helpers: input conversion and shape checks with clear errors.

Shapes are static under ``jax.jit``, so these checks run once at trace time
and cost nothing inside compiled code.
"""

from __future__ import annotations

import jax.numpy as jnp


def as_float(x, name: str = "x"):
    """``x`` as a JAX float array (float32, or float64 with ``jax_enable_x64``).

    Integer and boolean input is promoted; complex input is rejected.
    """
    x = jnp.asarray(x)
    if jnp.issubdtype(x.dtype, jnp.complexfloating):
        raise TypeError(f"{name} must be real; got dtype {x.dtype}")
    if not jnp.issubdtype(x.dtype, jnp.floating):
        x = x.astype(jnp.result_type(float))
    return x


def trailing(x, shape: tuple[int, ...], name: str = "x"):
    """``x`` as floats, checked to end in ``shape`` (e.g. ``(3,)`` or ``(3, 3)``)."""
    x = as_float(x, name)
    n = len(shape)
    if x.ndim < n or x.shape[x.ndim - n:] != tuple(shape):
        want = ", ".join(["..."] + [str(s) for s in shape])
        raise ValueError(f"{name} must have shape ({want}); got {x.shape}")
    return x


def broadcast_batch(*arrays_and_cores):
    """Broadcast the leading (batch) axes of several arrays explicitly.

    Each argument is ``(array, core_ndim)``; the core axes (e.g. the final 3
    of a point) are kept, the batch axes are broadcast together. Explicit
    broadcasting keeps toon3d working under ``jax_numpy_rank_promotion="raise"``.
    """
    batches = [a.shape[: a.ndim - k] for a, k in arrays_and_cores]
    batch = jnp.broadcast_shapes(*batches)
    return tuple(jnp.broadcast_to(a, batch + a.shape[a.ndim - k:])
                 for a, k in arrays_and_cores)


def tiny(x):
    """The smallest safe divisor for ``x``'s dtype (its machine epsilon squared
    would underflow gradients; epsilon itself is what we want)."""
    return jnp.finfo(x.dtype).eps


def safe_norm(x, axis=-1):
    """The Euclidean norm along ``axis``, with value 0 and gradient 0 (not NaN)
    at the zero vector."""
    s = jnp.sum(x * x, axis=axis)
    positive = s > 0
    return jnp.where(positive, jnp.sqrt(jnp.where(positive, s, 1.0)), 0.0)
