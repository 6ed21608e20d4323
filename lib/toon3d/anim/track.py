"""Tracks: keyed vectors and orientations, sampled many times at once.

Book: ch. 8. A *track* is a channel whose keys are vectors (a position, a
scale, morph weights) or unit quaternions (an orientation). Every sampler
here is vectorised the same way: ``searchsorted`` finds each time's key
interval, the interval's keys are gathered, and the blend is computed for
every time in one expression — jittable, differentiable, and batched over
times of any shape.

:func:`sample_gltf` implements the glTF 2.0 animation samplers exactly as the
specification defines them (section 3.11 and Appendix C, "Interpolation"):

- ``STEP``: the value of the key at or before ``t``;
- ``LINEAR``: ``(1 - s) v_k + s v_{k+1}`` with ``s = (t - t_k) / (t_{k+1} - t_k)``,
  and for rotations spherical linear interpolation, the short way;
- ``CUBICSPLINE``: each key stores ``(a_k, v_k, b_k)`` — in-tangent, value,
  out-tangent, in units per second — and

      p(s) = (2s^3 - 3s^2 + 1) v_k + t_d (s^3 - 2s^2 + s) b_k
           + (-2s^3 + 3s^2) v_{k+1} + t_d (s^3 - s^2) a_{k+1}     (8.2)

  with ``t_d = t_{k+1} - t_k``; a rotation is normalised afterwards.

Times before the first key take the first key's value, after the last the
last key's (the glTF clamp).
"""

from __future__ import annotations

import jax.numpy as jnp

from toon3d import quat
from toon3d._checks import as_float

INTERPOLATIONS = ("STEP", "LINEAR", "CUBICSPLINE")


def find_interval(times, t):
    """Key interval of each ``t``: ``k`` with ``times[k] <= t < times[k+1]``
    (clamped to ``[0, N - 2]``) and the fraction ``s`` in ``[0, 1]``.

    Args:
      times: ``(N,)`` increasing, ``N >= 2``. t: any shape.
    Returns:
      ``(k, s)``, both of ``t``'s shape.
    """
    times = as_float(times, "times")
    t = as_float(t, "t")
    n = times.shape[0]
    k = jnp.clip(jnp.searchsorted(times, t, side="right") - 1, 0, n - 2)
    t0, t1 = times[k], times[k + 1]
    s = jnp.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return k, s


def _expand(x, ndim):
    return x.reshape(x.shape + (1,) * ndim)


def hermite(v0, m0, v1, m1, s, dt):
    """The cubic Hermite blend (8.2) with tangents ``m`` in units per second."""
    s = _expand(s, v0.ndim - s.ndim)
    dt = _expand(dt, v0.ndim - dt.ndim)
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * v0 + dt * (s3 - 2 * s2 + s) * m0
            + (-2 * s3 + 3 * s2) * v1 + dt * (s3 - s2) * m1)


def sample_gltf(times, values, interpolation: str, t, rotation: bool = False):
    """Sample a glTF animation sampler at times ``t`` (8.2).

    Args:
      times: ``(N,)`` the sampler's input (seconds).
      values: its output, ``(N, C)`` for STEP and LINEAR, ``(3N, C)`` (or
        ``(N, 3, C)``) for CUBICSPLINE, ordered in-tangent, value, out-tangent.
      interpolation: ``"STEP"``, ``"LINEAR"`` or ``"CUBICSPLINE"``.
      t: times, any shape ``(...)``.
      rotation: the values are unit quaternions (slerp for LINEAR, normalise
        for CUBICSPLINE). Any component order works; toon3d's is wxyz.
    Returns:
      ``(..., C)``.
    """
    if interpolation not in INTERPOLATIONS:
        raise ValueError(f"interpolation must be one of {INTERPOLATIONS}; got {interpolation!r}")
    times, values, t = as_float(times, "times"), as_float(values, "values"), as_float(t, "t")
    n = times.shape[0]
    if interpolation == "CUBICSPLINE":
        if values.ndim == 2:
            if values.shape[0] != 3 * n:
                raise ValueError(f"CUBICSPLINE output must have 3 x {n} = {3 * n} elements "
                                 f"(in-tangent, value, out-tangent per key); got {values.shape[0]}")
            values = values.reshape(n, 3, values.shape[-1])
        a, v, b = values[:, 0], values[:, 1], values[:, 2]
    else:
        if values.shape[0] != n:
            raise ValueError(f"output must have one element per input time ({n}); "
                             f"got {values.shape[0]}")
        v = values
    if n == 1:
        out = jnp.broadcast_to(v[0], t.shape + v.shape[1:])
        return quat.normalize(out) if rotation else out
    k, s = find_interval(times, t)
    if interpolation == "STEP":
        # At or past the next key (only possible at the last key), take it.
        return jnp.where(_expand(t >= times[k + 1], 1), v[k + 1], v[k])
    if interpolation == "LINEAR":
        if rotation:
            return quat.slerp(v[k], v[k + 1], s)
        s1 = _expand(s, 1)
        return (1 - s1) * v[k] + s1 * v[k + 1]
    out = hermite(v[k], b[k], v[k + 1], a[k + 1], s, times[k + 1] - times[k])
    return quat.normalize(out) if rotation else out


def sample_linear(times, values, t):
    """Piecewise-linear vector track, ``values (N, C)`` -> ``(..., C)``."""
    return sample_gltf(times, values, "LINEAR", t)


def sample_step(times, values, t):
    """Stepped (held) vector track."""
    return sample_gltf(times, values, "STEP", t)


def kochanek_bartels_tangents(times, values, tension=0.0, continuity=0.0, bias=0.0,
                              cyclic: bool = False, period=None):
    """Incoming and outgoing tangents (units per second) of a Kochanek-Bartels
    spline through vector keys ``values (N, C)`` at ``times (N,)``.

    With ``cyclic=True`` the keys are one loop of period ``period`` (the
    first key repeats at ``times[0] + period``), and the end keys take their
    neighbours across the seam, so the curve and its velocity are continuous
    around the loop. Otherwise the end tangents are one-sided differences.
    Tangents are per second, scaled for uneven key spacing as in (8.1).

    Returns:
      ``(tangent_in, tangent_out)``, each ``(N, C)``.
    """
    t, v = as_float(times, "times"), as_float(values, "values")
    if cyclic:
        if period is None:
            raise ValueError("a cyclic spline needs its period")
        t_prev = jnp.concatenate([t[-1:] - period, t[:-1]])
        t_next = jnp.concatenate([t[1:], t[:1] + period])
        v_prev = jnp.concatenate([v[-1:], v[:-1]])
        v_next = jnp.concatenate([v[1:], v[:1]])
    else:
        t_prev = jnp.concatenate([t[:1], t[:-1]])
        t_next = jnp.concatenate([t[1:], t[-1:]])
        v_prev = jnp.concatenate([v[:1], v[:-1]])
        v_next = jnp.concatenate([v[1:], v[-1:]])
    back = (v - v_prev) / _expand(jnp.maximum(t - t_prev, 1e-12), v.ndim - 1)
    fwd = (v_next - v) / _expand(jnp.maximum(t_next - t, 1e-12), v.ndim - 1)
    ten, con, bi = tension, continuity, bias
    # Per second, the uneven-spacing scale of (8.1) becomes a weighting of the
    # two one-sided slopes by the length of their spans; the open ends get
    # weight 0 on the missing side, as LightWave's end keys do.
    w_back = _expand(t - t_prev, v.ndim - 1)
    w_fwd = _expand(t_next - t, v.ndim - 1)
    total = jnp.maximum(w_back + w_fwd, 1e-12)
    out = (1 - ten) * ((1 + con) * (1 + bi) * back * w_back
                       + (1 - con) * (1 - bi) * fwd * w_fwd) / total
    inc = (1 - ten) * ((1 - con) * (1 + bi) * back * w_back
                       + (1 + con) * (1 - bi) * fwd * w_fwd) / total
    return inc, out


def sample_spline(times, values, tangent_in, tangent_out, t, period=None):
    """A cubic Hermite vector track with per-key tangents (per second).
    With ``period``, ``t`` wraps and the last key blends into the first at
    ``times[0] + period``. ``values (N, C)`` -> ``(..., C)``."""
    times, values, t = as_float(times, "times"), as_float(values, "values"), as_float(t, "t")
    if period is not None:
        t = times[0] + jnp.mod(t - times[0], period)
        times = jnp.concatenate([times, times[:1] + period])
        values = jnp.concatenate([values, values[:1]])
        tangent_in = jnp.concatenate([tangent_in, tangent_in[:1]])
        tangent_out = jnp.concatenate([tangent_out, tangent_out[:1]])
    k, s = find_interval(times, t)
    return hermite(values[k], tangent_out[k], values[k + 1], tangent_in[k + 1], s,
                   times[k + 1] - times[k])


def bezier_to_hermite(values, handle_in, handle_out, times):
    """Tangents (per second) of a cubic Bézier track whose keys carry handle
    *points* (value space) a third of the way along each span: a Bézier
    segment from ``v0`` with control points ``c0 = v0 + dt m0 / 3`` and
    ``c1 = v1 - dt m1 / 3`` is the Hermite segment with tangents ``m0, m1``.

    Uses the handle of the following span for the outgoing side and of the
    preceding span for the incoming side. Returns ``(tangent_in, tangent_out)``.
    """
    values, times = as_float(values, "values"), as_float(times, "times")
    dt = jnp.diff(times)
    dt_out = _expand(jnp.concatenate([dt, dt[-1:]]), values.ndim - 1)
    dt_in = _expand(jnp.concatenate([dt[:1], dt]), values.ndim - 1)
    return (3.0 * (values - as_float(handle_in)) / dt_in,
            3.0 * (as_float(handle_out) - values) / dt_out)


# --- orientations ---


def squad_controls(quats, cyclic: bool = False):
    """Squad's inner control quaternion at every key, ``(N, ..., 4)``. End keys
    use themselves as the missing neighbour unless ``cyclic``."""
    q = quat.align_hemisphere(quats)
    if cyclic:
        prev, nxt = jnp.roll(q, 1, axis=0), jnp.roll(q, -1, axis=0)
    else:
        prev = jnp.concatenate([q[:1], q[:-1]])
        nxt = jnp.concatenate([q[1:], q[-1:]])
    return quat.squad_control(prev, q, nxt)


def sample_rotation(times, quats, t, method: str = "slerp", period=None):
    """An orientation track: unit quaternions ``(N, ..., 4)`` at ``times (N,)``,
    interpolated by ``"slerp"`` (constant angular speed on each span, a kink
    in angular velocity at each key) or ``"squad"`` (smooth through the keys).
    With ``period`` the keys are one loop and ``t`` wraps.

    Returns:
      ``(t.shape..., ..., 4)``.
    """
    if method not in ("slerp", "squad"):
        raise ValueError(f"method must be 'slerp' or 'squad'; got {method!r}")
    times, t = as_float(times, "times"), as_float(t, "t")
    q = quat.align_hemisphere(as_float(quats, "quats"))
    s_ctrl = squad_controls(q, cyclic=period is not None) if method == "squad" else None
    if period is not None:
        t = times[0] + jnp.mod(t - times[0], period)
        times = jnp.concatenate([times, times[:1] + period])
        q = jnp.concatenate([q, q[:1]])
        if s_ctrl is not None:
            s_ctrl = jnp.concatenate([s_ctrl, s_ctrl[:1]])
    k, s = find_interval(times, t)
    s = _expand(s, q.ndim - 2)
    if method == "slerp":
        return quat.slerp(q[k], q[k + 1], jnp.broadcast_to(s, q[k].shape[:-1]))
    return quat.squad(q[k], q[k + 1], s_ctrl[k], s_ctrl[k + 1],
                      jnp.broadcast_to(s, q[k].shape[:-1]))
