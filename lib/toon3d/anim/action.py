"""Actions: keyed poses of a whole character, and loops without a seam.

Book: ch. 8, "Using Toon3D Creator to animate 'Actions' for your
characters" and "Ensuring the action's loop" (pp. 145-167). An *action* is a
set of key poses — a rotation for every joint and a root translation — at
key times, played as a loop (a walk) or once (a wave).

A loop is seamless when the pose *and its velocity* agree where the last
key hands over to the first. Keying the first pose again at the end gets the
pose right but not the velocity: a spline with open ends has one-sided end
tangents, so the motion jerks at the seam. :func:`pose` interpolates
cyclically instead — the first key's neighbour before it is the last key,
and the last key's after it is the first — so both are continuous;
:func:`seam_jump` measures the jump in value and velocity of any loop.

A character that walks also moves forward: the root's horizontal drift is
kept out of the loop as a constant velocity (LightWave's "offset repeat").
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from toon3d import quat
from toon3d.anim import track
from toon3d._checks import as_float
from toon3d.skin.skeleton import Skeleton, forward_kinematics


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Action:
    """Key poses of one loop (or one play-through) of an action.

    Attributes:
      times: ``(N,)`` key times in ``[0, period)``.
      rotations: ``(N, J, 4)`` joint rotations (quaternions) at each key.
      root: ``(N, 3)`` root translation at each key (the looping part).
      velocity: ``(3,)`` root drift per second, added outside the loop.
      period: seconds per loop.
      method: ``"squad"`` or ``"slerp"`` for the rotations (static).
      cyclic: interpolate across the seam (static); False is the naive loop.
    """

    times: jax.Array
    rotations: jax.Array
    root: jax.Array
    velocity: jax.Array
    period: jax.Array
    method: str = dataclasses.field(default="squad", metadata=dict(static=True))
    cyclic: bool = dataclasses.field(default=True, metadata=dict(static=True))


def _naive_tracks(action: Action):
    """Keys with the first pose repeated at ``period``, open-ended tangents."""
    times = jnp.concatenate([action.times, action.times[:1] + action.period])
    rot = jnp.concatenate([action.rotations, action.rotations[:1]])
    root = jnp.concatenate([action.root, action.root[:1]])
    return times, rot, root


def pose(action: Action, t):
    """Joint rotations ``(..., J, 4)`` and root translation ``(..., 3)`` at
    times ``t`` (seconds, any shape; the loop repeats every ``period``)."""
    t = as_float(t, "t")
    cycles = jnp.floor(t / action.period)
    local = t - cycles * action.period
    drift = t[..., None] * action.velocity.reshape((1,) * t.ndim + (3,))
    if action.cyclic:
        tin, tout = track.kochanek_bartels_tangents(action.times, action.root, cyclic=True,
                                                    period=action.period)
        root = track.sample_spline(action.times, action.root, tin, tout, local,
                                   period=action.period)
        rot = track.sample_rotation(action.times, action.rotations, local, action.method,
                                    period=action.period)
    else:
        times, rots, roots = _naive_tracks(action)
        tin, tout = track.kochanek_bartels_tangents(times, roots)
        root = track.sample_spline(times, roots, tin, tout, local)
        rot = track.sample_rotation(times, rots, local, action.method)
    return rot, root + drift


def seam_jump(fn, period, eps: float = 1e-7):
    """How far a looping signal ``fn(t) -> (..., C)`` jumps where one loop
    ends and the next begins: ``(value jump, velocity jump)``, the largest
    absolute differences between the limits from the left at ``period`` and
    from the right at ``0`` (velocities by forward-mode autodiff)."""
    period = float(period)
    left, right = period * (1 - eps), period * eps

    @jax.jit
    def value_and_rate(x):  # one compiled function: the value and d/dt by one jvp
        return jax.vmap(lambda x: jax.jvp(lambda x: jnp.ravel(fn(x)), (x,), (jnp.ones_like(x),)))(x)

    values, rates = value_and_rate(jnp.asarray([left, right]))
    return jnp.max(jnp.abs(values[0] - values[1])), jnp.max(jnp.abs(rates[0] - rates[1]))


# --- a walk cycle for a two-legged character ---

#: Key poses of a walk, for the left side, at phases 0, 1/8, ..., 7/8 of the
#: cycle (phase 0: left heel strikes with the leg forward; 0-0.55 stance,
#: then swing). Angles in radians: hip flexion (leg forward +), knee bend
#: (+), ankle (toes down +) relative to a flat foot; the right side is the
#: same half a cycle later. Hand-keyed from the classic contact / down /
#: passing / up poses (Williams, "The Animator's Survival Kit").
WALK_KEYS = dict(
    hip=(0.42, 0.30, 0.12, -0.08, -0.28, -0.22, 0.12, 0.38),
    knee=(0.05, 0.28, 0.12, 0.06, 0.16, 0.80, 1.00, 0.35),
    ankle=(-0.15, 0.0, 0.0, 0.0, 0.18, 0.35, 0.0, -0.12),
    bob=(-0.025, -0.04, -0.005, 0.01, -0.025, -0.04, -0.005, 0.01),
)

#: The joint names a walk needs, for the box character (map others with ``names=``).
WALK_JOINTS = dict(pelvis="pelvis", spine="spine", l_thigh="l_thigh", l_shin="l_shin",
                   l_foot="l_foot", r_thigh="r_thigh", r_shin="r_shin", r_foot="r_foot",
                   l_upper_arm="l_upper_arm", l_forearm="l_forearm",
                   r_upper_arm="r_upper_arm", r_forearm="r_forearm")


def _about_x(angle):
    return quat.from_axis_angle(jnp.array([1.0, 0.0, 0.0]), jnp.asarray(angle))


def walk_rotations(skeleton: Skeleton, names=None, keys=WALK_KEYS, arm_rest: float = 0.0):
    """Joint rotations ``(8, J, 4)`` of the walk's key poses.

    ``arm_rest`` turns the arms down from their bind pose first (radians
    about z for the left arm, mirrored for the right): 0 for a character
    bound with its arms hanging, about -1.3 for one bound in a T-pose.
    """
    names = {**WALK_JOINTS, **(names or {})}
    n = len(keys["hip"])
    rot = jnp.asarray(np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (n, skeleton.n_joints, 1)))
    x_axis = jnp.array([1.0, 0.0, 0.0])
    for side, shift in (("l", 0), ("r", n // 2)):
        hip = np.roll(keys["hip"], shift)
        knee = np.roll(keys["knee"], shift)
        ankle = np.roll(keys["ankle"], shift)
        # Forward is +z; a rotation about +x swings a downward leg backwards.
        rot = rot.at[:, skeleton.index(names[f"{side}_thigh"])].set(_about_x(-hip))
        rot = rot.at[:, skeleton.index(names[f"{side}_shin"])].set(_about_x(knee))
        # Keep the foot level with the ground, then add the ankle's own motion.
        rot = rot.at[:, skeleton.index(names[f"{side}_foot"])].set(
            _about_x(hip - knee + ankle))
        # Each arm swings with the opposite leg.
        swing = 0.5 * np.roll(keys["hip"], n // 2 + shift)
        rest = quat.from_axis_angle(jnp.array([0.0, 0.0, 1.0]),
                                    jnp.asarray(arm_rest if side == "l" else -arm_rest))
        upper = quat.multiply(_about_x(-swing), jnp.broadcast_to(rest, (n, 4)))
        rot = rot.at[:, skeleton.index(names[f"{side}_upper_arm"])].set(upper)
        # The elbow bends about the upper arm's own version of the world x axis.
        elbow_axis = quat.rotate(quat.conjugate(rest), x_axis)
        bend = -0.25 - 0.15 * np.maximum(swing, 0.0)
        rot = rot.at[:, skeleton.index(names[f"{side}_forearm"])].set(
            quat.from_axis_angle(jnp.broadcast_to(elbow_axis, (n, 3)), jnp.asarray(bend)))
    return rot


def walk_cycle(skeleton: Skeleton, period: float = 1.1, names=None, method="squad",
               cyclic: bool = True, arm_rest: float = 0.0) -> Action:
    """A looping walk: eight key poses per cycle, a bob of the hips, and a
    forward speed matched to the legs.

    The speed is the one at which the stance foot would stay put between
    heel strike and the other foot's heel strike (its backward travel
    relative to the hips over half a cycle); within the stance it still
    slides a little, because a leg swung by keyed angles does not move its
    foot at a constant speed. Chapter 9 removes that slip with IK.
    """
    names = {**WALK_JOINTS, **(names or {})}
    times, rot, root, velocity = _walk_keys(skeleton, tuple(sorted(names.items())),
                                            jnp.asarray(period), jnp.asarray(arm_rest))
    return Action(times=times, rotations=rot, root=root, velocity=velocity,
                  period=jnp.asarray(period), method=method, cyclic=cyclic)


@functools.partial(jax.jit, static_argnums=(1,))
def _walk_keys(skeleton: Skeleton, names: tuple, period, arm_rest):
    """The walk's key times, rotations, root keys and forward velocity,
    compiled once per skeleton (not op by op)."""
    names = dict(names)
    n = len(WALK_KEYS["hip"])
    times = jnp.arange(n) * (period / n)
    rot = walk_rotations(skeleton, names, arm_rest=arm_rest)
    bob = jnp.asarray(WALK_KEYS["bob"])
    root = jnp.stack([jnp.zeros(n), bob, jnp.zeros(n)], axis=1)
    world = forward_kinematics(skeleton, rot, root)
    foot = world[:, skeleton.index(names["l_foot"]), :3, 3]
    speed = (foot[0, 2] - foot[n // 2, 2]) / (0.5 * period)
    return times, rot, root, jnp.array([0.0, 0.0, 1.0]) * speed


def stance_mask(phase, side: str = "l", stance: float = 0.55):
    """True where the ``side`` foot is on the ground at ``phase`` in [0, 1)
    (left stance from heel strike at 0 to toe-off at ``stance``)."""
    phase = jnp.mod(as_float(phase) - (0.0 if side == "l" else 0.5), 1.0)
    return phase < stance
