"""Anchoring feet while the rest of a character animates: foot planting.

Book: ch. 9, "The problem of anchoring parts of a character while
continuing to animate the remainder" (pp. 168-183). A keyed walk moves the
hips forward at a constant speed, but a foot swung by keyed joint angles
does not travel backwards at exactly that speed, so it slides on the ground
while it should be standing: *foot slip*. The fix: while a foot is in its
stance, fix its ankle where it landed and solve each leg's hip and knee with
the analytic two-bone IK (:func:`toon3d.ik.two_bone`), the foot itself kept
at its keyed world orientation. Near lift-off and landing the correction is
blended in and out, so the leg never snaps.

Also here: a general IK on a skeleton (reach a point with a hand) by
Levenberg-Marquardt over a few joints' rotation vectors.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from toon3d import quat
from toon3d.anim.action import WALK_JOINTS, Action, pose, stance_mask
from toon3d.ik.baselines import rotation_between, two_bone
from toon3d.ik.solvers import levenberg_marquardt
from toon3d.skin.skeleton import Skeleton, forward_kinematics, skinning_matrices
from toon3d import transform


class Planted(NamedTuple):
    rotations: jax.Array      # (T, J, 4) corrected joint rotations
    root: jax.Array           # (T, 3) root translation (unchanged)
    ankles_before: jax.Array  # (T, 2, 3) ankle world positions, keyed
    ankles_after: jax.Array   # (T, 2, 3) after planting
    stance: jax.Array         # (T, 2) bool, the feet on the ground
    weight: jax.Array         # (T, 2) how much of the plant is applied


def _smoothstep(x):
    x = jnp.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def plant_weight(local_phase, stance: float = 0.55, blend: float = 0.06):
    """How much of the plant to apply at a foot's own phase in [0, 1) (0 at
    its heel strike): 1 through the stance, easing to 0 over the last
    ``blend`` of it before lift-off, 0 in the swing. No ramp is needed at
    landing: the ankle is pinned where it lands, so the correction starts at 0."""
    p = jnp.mod(local_phase, 1.0)
    return jnp.where(p < stance, _smoothstep((stance - p) / blend), 0.0)


def _world_rotations(world):
    return world[..., :3, :3]


def _local_from_world(skeleton: Skeleton, world_rot):
    """Local rotation matrices from world rotation matrices ``(J, 3, 3)``."""
    local = []
    for j, p in enumerate(skeleton.parents):
        local.append(world_rot[j] if p < 0 else world_rot[p].T @ world_rot[j])
    return jnp.stack(local)


def plant_frame(skeleton: Skeleton, rotations, root, targets, weights, names=None):
    """Correct one frame: move each ankle towards its target by its weight
    (``targets (2, 3)`` left and right, ``weights (2,)``), solving hip and knee
    by two-bone IK with the knee's bend direction kept, the foot's world
    orientation kept. Returns new joint rotations ``(J, 4)``."""
    names = {**WALK_JOINTS, **(names or {})}
    world = forward_kinematics(skeleton, rotations, root)
    world_rot = _world_rotations(world)
    for k, side in enumerate("lr"):
        hip_j = skeleton.index(names[f"{side}_thigh"])
        knee_j = skeleton.index(names[f"{side}_shin"])
        foot_j = skeleton.index(names[f"{side}_foot"])
        hip, knee, ankle = (world[j, :3, 3] for j in (hip_j, knee_j, foot_j))
        goal = ankle + weights[k] * (targets[k] - ankle)
        # Bend towards the current knee, pushed forward a little so a straight
        # leg still knows which way its knee points.
        forward_dir = world_rot[hip_j] @ jnp.array([0.0, 0.0, 1.0], world.dtype)
        new_knee, new_ankle = two_bone(hip, knee, ankle, goal, pole=knee + 0.05 * forward_dir)
        turn_thigh = quat.to_matrix(rotation_between(knee - hip, new_knee - hip))
        thigh_rot = turn_thigh @ world_rot[hip_j]
        shin_rot = turn_thigh @ world_rot[knee_j]
        turned_ankle_dir = turn_thigh @ (ankle - knee)
        turn_shin = quat.to_matrix(rotation_between(turned_ankle_dir, new_ankle - new_knee))
        world_rot = world_rot.at[hip_j].set(thigh_rot)
        world_rot = world_rot.at[knee_j].set(turn_shin @ shin_rot)
        # the foot keeps its keyed world rotation
    return quat.from_matrix(_local_from_world(skeleton, world_rot))


def ankle_positions(skeleton: Skeleton, rotations, root, names=None):
    """World positions of the left and right ankles, ``(..., 2, 3)``."""
    names = {**WALK_JOINTS, **(names or {})}
    world = forward_kinematics(skeleton, rotations, root)
    idx = jnp.array([skeleton.index(names["l_foot"]), skeleton.index(names["r_foot"])])
    return jnp.take(world[..., :3, 3], idx, axis=-2)


def plant_feet(skeleton: Skeleton, action: Action, times, stance: float = 0.55,
               blend: float = 0.06, names=None) -> Planted:
    """Foot planting over an action sampled at ``times (T,)``: each foot's
    ankle is pinned where it was at its heel strike for the whole stance.
    Jitted per frame with ``jax.vmap``."""
    times = jnp.asarray(times)
    n = times.shape[0]
    period = action.period
    phases = jnp.stack([times / period, times / period - 0.5], axis=1)  # left, right
    strike_times = jnp.floor(phases) * period + jnp.array([0.0, 0.5])[None] * period
    # The frames and the heel strikes posed together: one pose and one FK in
    # the compiled function instead of two of each.
    rot_all, root_all = pose(action, jnp.concatenate([times, strike_times.reshape(-1)]))
    ankles_all = ankle_positions(skeleton, rot_all, root_all, names)
    rot, root, before = rot_all[:n], root_all[:n], ankles_all[:n]
    strike_ankles = ankles_all[n:].reshape(n, 2, 2, 3)  # (T, strike of l/r, ankle l/r, 3)
    targets = jnp.stack([strike_ankles[:, 0, 0], strike_ankles[:, 1, 1]], axis=1)
    stance_now = jnp.stack([stance_mask(times / period, "l", stance),
                            stance_mask(times / period, "r", stance)], axis=1)
    local_phase = jnp.mod(phases, 1.0)
    weight = plant_weight(local_phase, stance, blend)
    fix = jax.vmap(lambda r, t, g, w: plant_frame(skeleton, r, t, g, w, names))
    new_rot = fix(rot, root, targets, weight)
    after = ankle_positions(skeleton, new_rot, root, names)
    return Planted(new_rot, root, before, after, stance_now, weight)


def foot_slip(ankles, stance, dt):
    """Ground-plane distance the ankles travel while their foot is down:
    ``(2,)`` metres per foot over the sampled frames (``ankles (T, 2, 3)``,
    ``stance (T, 2)`` bool, ``dt`` seconds between frames). Zero for a
    perfectly planted foot."""
    step = jnp.diff(ankles, axis=0)
    ground = jnp.linalg.norm(step[..., jnp.array([0, 2])], axis=-1)
    both = stance[1:] & stance[:-1]
    return jnp.sum(jnp.where(both, ground, 0.0), axis=0)


def reach(skeleton: Skeleton, rotations, root, joints, effector_joint, effector_bind, target,
          tol=1e-4, max_iters=50):
    """Turn ``joints`` (indices) so that the point ``effector_bind`` (bind pose,
    carried rigidly by ``effector_joint``) reaches ``target``, by
    Levenberg-Marquardt on their rotation vectors (composed with their
    current rotations). Returns ``(rotations (J, 4), IKResult)``."""
    joints = jnp.asarray(joints)

    def apply(x):
        delta = quat.from_rotation_vector(x)
        return rotations.at[joints].set(quat.multiply(rotations[joints], delta))

    def fk(x):
        s = skinning_matrices(skeleton, apply(x), root)[effector_joint]
        return transform.apply(s, effector_bind)

    x0 = jnp.zeros((joints.shape[0], 3), dtype=rotations.dtype)
    result = levenberg_marquardt(fk, target, x0, tol=tol, max_iters=max_iters)
    return apply(result.x), result
