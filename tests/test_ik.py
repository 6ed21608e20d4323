"""toon3d.ik: chain kinematics finite at zero angle, the gradient solvers,
CCD (two layers) and FABRIK, limits, the two-bone leg, foot planting."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from strategies import vectors
from toon3d import anim, ik, skin


@pytest.fixture(scope="module")
def planar():
    return ik.planar_chain(6, 1.0)


@pytest.fixture(scope="module")
def spatial():
    return ik.spatial_chain(5, 1.0)


def _targets(chain, n=24, seed=0, scale=0.7):
    p = ik.random_params(chain, jax.random.PRNGKey(seed), n, scale)
    return jax.vmap(lambda x: ik.end_effector(chain, x))(p)


def test_forward_matches_scipy_composition(spatial):
    x = np.random.default_rng(0).normal(size=(5, 3)) * 0.5
    pts = np.asarray(ik.forward(spatial, jnp.asarray(x)))
    rot, p, want = np.eye(3), np.zeros(3), [np.zeros(3)]
    for i in range(5):
        rot = rot @ Rotation.from_rotvec(x[i]).as_matrix()
        p = p + rot @ np.asarray(spatial.offsets[i])
        want.append(p)
    np.testing.assert_allclose(pts, np.stack(want), atol=1e-12)


def test_planar_chain_stays_in_its_plane(planar):
    pts = ik.forward(planar, jnp.linspace(-1, 1, 6))
    np.testing.assert_allclose(pts[:, 2], 0.0, atol=1e-15)
    np.testing.assert_allclose(jnp.linalg.norm(jnp.diff(pts, axis=0), axis=1), 1 / 6, atol=1e-12)


@pytest.mark.parametrize("kind", ["hinge", "ball"])
def test_values_and_gradients_are_finite_at_zero_angle(kind, planar, spatial):
    chain = planar if kind == "hinge" else spatial
    x0 = jnp.zeros(chain.param_shape)
    f = jax.jit(lambda x: jnp.sum(ik.end_effector(chain, x) * jnp.array([0.3, 1.0, -0.7])))
    g = jax.jit(jax.grad(f))(x0)
    jac = jax.jit(jax.jacfwd(lambda x: ik.end_effector(chain, x)))(x0)
    assert np.all(np.isfinite(g)) and np.all(np.isfinite(jac))
    h = 1e-6
    e = np.zeros(chain.param_shape)
    e.flat[1] = h
    numeric = (f(x0 + e) - f(x0 - e)) / (2 * h)
    np.testing.assert_allclose(np.asarray(g).flat[1], numeric, rtol=1e-6, atol=1e-9)


def _tilted_hinges():
    """A 3D hinge chain with uneven links and axes of every direction (not unit length)."""
    rng = np.random.default_rng(4)
    return ik.make_chain(rng.normal(size=(5, 3)) * 0.3, "hinge", axes=rng.normal(size=(5, 3)),
                         base=(0.1, -0.2, 0.3))


@pytest.mark.parametrize("kind", ["hinge", "tilted hinge", "ball"])
def test_effector_jacobian_is_jacfwd_of_the_forward_kinematics(kind, planar, spatial):
    """The closed-form (geometric) Jacobian equals jax.jacfwd of the same
    forward kinematics, in random poses and in the straight rest pose, and so
    do its own derivatives there (finite at zero angle)."""
    chain = {"hinge": planar, "tilted hinge": _tilted_hinges(), "ball": spatial}[kind]
    fk = lambda x: ik.end_effector(chain, x)  # noqa: E731
    x = ik.random_params(chain, jax.random.PRNGKey(1), 6, 1.5).at[0].set(0.0)
    e, jac = jax.jit(jax.vmap(lambda x: ik.effector_jacobian(chain, x)))(x)
    np.testing.assert_allclose(e, jax.vmap(fk)(x), atol=1e-14)
    np.testing.assert_allclose(jac, jax.jit(jax.vmap(jax.jacfwd(fk)))(x), atol=1e-13)
    zero = jnp.zeros(chain.param_shape)
    d_jac = jax.jit(jax.jacfwd(lambda x: ik.effector_jacobian(chain, x)[1]))(zero)
    assert np.all(np.isfinite(d_jac))
    np.testing.assert_allclose(d_jac, jax.jit(jax.jacfwd(jax.jacfwd(fk)))(zero), atol=1e-13)


def test_wrong_param_shape_is_an_error(planar):
    with pytest.raises(ValueError, match="params must have shape \\(6,\\) for a hinge chain"):
        ik.forward(planar, jnp.zeros((6, 3)))


SOLVERS = {
    "adam": lambda fk, t, x0, tol, lo, hi, vj=None: ik.gradient_descent(
        fk, t, x0, tol=tol, max_iters=3000, lower=lo, upper=hi, value_and_jacobian=vj),
    "gauss_newton": lambda fk, t, x0, tol, lo, hi, vj=None: ik.gauss_newton(
        fk, t, x0, tol=tol, lower=lo, upper=hi, value_and_jacobian=vj),
    "levenberg_marquardt": lambda fk, t, x0, tol, lo, hi, vj=None: ik.levenberg_marquardt(
        fk, t, x0, tol=tol, lower=lo, upper=hi, value_and_jacobian=vj),
    "dls": lambda fk, t, x0, tol, lo, hi, vj=None: ik.damped_least_squares(
        fk, t, x0, tol=tol, lower=lo, upper=hi, value_and_jacobian=vj),
}


@pytest.mark.parametrize("name", sorted(SOLVERS))
@pytest.mark.parametrize("kind", ["hinge", "ball"])
def test_gradient_solvers_reach_reachable_targets(name, kind, planar, spatial):
    chain = planar if kind == "hinge" else spatial
    targets = _targets(chain)
    tol = 1e-3 * float(chain.reach)
    x0 = jnp.full(chain.param_shape, 0.1)
    fk = lambda x: ik.end_effector(chain, x)  # noqa: E731
    solve = jax.jit(jax.vmap(lambda t: SOLVERS[name](fk, t, x0, tol, None, None)))
    res = solve(targets)
    assert np.mean(np.asarray(res.error) <= tol) >= 0.95
    # the reported error is the true one
    ends = jax.vmap(fk)(res.x)
    np.testing.assert_allclose(jnp.linalg.norm(ends - targets, axis=1), res.error, atol=1e-12)


@pytest.mark.parametrize("name", sorted(SOLVERS))
@pytest.mark.parametrize("kind", ["hinge", "ball"])
def test_closed_form_jacobian_takes_the_same_steps_as_jacfwd(name, kind, planar, spatial):
    """value_and_jacobian=effector_jacobian only changes how J is computed:
    every solver takes the same steps as with jax.jacfwd (or jax.grad)."""
    chain = planar if kind == "hinge" else spatial
    targets = _targets(chain, 4, seed=5)
    x0 = jnp.full(chain.param_shape, 0.1)
    tol = 1e-3 * float(chain.reach)
    fk = lambda x: ik.end_effector(chain, x)  # noqa: E731
    vj = lambda x: ik.effector_jacobian(chain, x)  # noqa: E731
    solve = SOLVERS[name]
    ref, fast = jax.jit(jax.vmap(lambda t: (solve(fk, t, x0, tol, None, None),
                                            solve(fk, t, x0, tol, None, None, vj))))(targets)
    np.testing.assert_array_equal(fast.iterations, ref.iterations)
    np.testing.assert_allclose(fast.x, ref.x, atol=1e-9)
    np.testing.assert_allclose(fast.error, ref.error, atol=1e-12)


def test_lm_needs_few_iterations(planar):
    targets = _targets(planar, 40, seed=3)
    fk = lambda x: ik.end_effector(planar, x)  # noqa: E731
    res = jax.jit(jax.vmap(lambda t: ik.levenberg_marquardt(fk, t, jnp.full(6, 0.1), tol=1e-3)))(targets)
    assert np.median(np.asarray(res.iterations)) <= 10


def test_joint_limits_are_respected():
    chain = ik.planar_chain(4, 1.0, limit=0.3)
    target = jnp.array([0.0, 0.9, 0.0])  # needs more bend than the limits allow
    fk = lambda x: ik.end_effector(chain, x)  # noqa: E731
    solvers = jax.jit(lambda t: (
        ik.levenberg_marquardt(fk, t, jnp.zeros(4), lower=chain.lower, upper=chain.upper),
        ik.damped_least_squares(fk, t, jnp.zeros(4), lower=chain.lower, upper=chain.upper),
        ik.solve_ccd(chain, t, jnp.zeros(4)),
        ik.levenberg_marquardt(fk, t, jnp.full(4, 0.1))))
    *limited, free = solvers(target)
    for res in limited:
        assert np.all(np.abs(np.asarray(res.x)) <= 0.3 + 1e-12)
    assert float(free.error) < 1e-3 < float(res.error)


# --- CCD: the positions layer and the parameters layer ---


_CHAIN4 = ik.spatial_chain(4, 1.0)


@jax.jit
def _sweep_from(seed, target):
    x = ik.random_params(_CHAIN4, jax.random.PRNGKey(seed), 1, 1.0)[0]
    p = ik.forward(_CHAIN4, x)
    return p, ik.ccd_sweep(p, target)


@given(st.integers(0, 1000), vectors(lo=-0.8, hi=0.8))
def test_ccd_sweep_keeps_the_base_and_the_link_lengths(seed, target):
    p, q = _sweep_from(seed, jnp.asarray(target))
    np.testing.assert_allclose(q[0], p[0], atol=1e-12)
    np.testing.assert_allclose(jnp.linalg.norm(jnp.diff(q, axis=0), axis=1),
                               jnp.linalg.norm(jnp.diff(p, axis=0), axis=1), atol=1e-9)
    # the last joint turned the effector onto the line to the target: never further away
    assert float(jnp.linalg.norm(q[-1] - target)) <= float(jnp.linalg.norm(p[-1] - target)) + 1e-9


def test_ccd_sweep_last_step_points_the_base_joint_at_the_target():
    p = jnp.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    target = jnp.array([0.0, 1.5, 0.0])
    q = ik.ccd_sweep(p, target)
    direction = (q[-1] - q[0]) / jnp.linalg.norm(q[-1] - q[0])
    np.testing.assert_allclose(direction, [0.0, 1.0, 0.0], atol=1e-12)


def test_parameter_ccd_equals_position_ccd_for_ball_joints(spatial):
    """Two layers: turning each ball joint by the smallest rotation (params)
    moves the joints exactly as rotating the positions beyond it does."""
    x0 = jnp.full((5, 3), 0.1)
    target = jnp.array([0.3, 0.5, -0.2])
    by_params = ik.solve_ccd(spatial, target, x0, tol=0.0, max_iters=3)
    by_points = ik.solve_ccd_positions(ik.forward(spatial, x0), target, tol=0.0, max_iters=3)
    np.testing.assert_allclose(ik.forward(spatial, by_params.x), by_points.x, atol=1e-9)


def test_ccd_and_fabrik_converge(planar):
    targets = _targets(planar, 16, seed=1)
    x0 = jnp.full(6, 0.1)
    p0 = ik.forward(planar, x0)
    ccd = jax.jit(jax.vmap(lambda t: ik.solve_ccd(planar, t, x0, tol=1e-3, max_iters=500)))(targets)
    fab = jax.jit(jax.vmap(lambda t: ik.fabrik(p0, t, tol=1e-3)))(targets)
    assert np.mean(np.asarray(ccd.error) <= 1e-3) >= 0.9
    assert np.all(np.asarray(fab.error) <= 1e-3)
    lengths = jnp.linalg.norm(jnp.diff(fab.x, axis=1), axis=-1)
    np.testing.assert_allclose(lengths, 1 / 6, atol=1e-9)


def test_fabrik_unreachable_target_straightens_towards_it():
    p0 = jnp.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 1.0, 0]])
    res = ik.fabrik(p0, jnp.array([0.0, 5.0, 0.0]))
    np.testing.assert_allclose(res.x, [[0, 0, 0], [0, 1, 0], [0, 2, 0]], atol=1e-12)


# --- the analytic two-bone leg ---


_two_bone = jax.jit(ik.two_bone)


@given(vectors(lo=-1.5, hi=1.5))
def test_two_bone_keeps_lengths_and_reaches_when_it_can(target):
    root, mid, end = jnp.zeros(3), jnp.array([0.0, -0.8, 0.1]), jnp.array([0.0, -1.5, 0.0])
    new_mid, new_end = _two_bone(root, mid, end, jnp.asarray(target))
    a, b = np.linalg.norm(mid - root), np.linalg.norm(end - mid)
    assert np.all(np.isfinite(new_mid)) and np.all(np.isfinite(new_end))
    np.testing.assert_allclose(np.linalg.norm(new_mid - root), a, rtol=1e-9)
    d = np.linalg.norm(target)
    if abs(a - b) + 1e-6 < d < a + b - 1e-6:
        np.testing.assert_allclose(np.linalg.norm(new_end - new_mid), b, rtol=1e-9)
        np.testing.assert_allclose(new_end, target, atol=1e-9)
    else:  # as close as the bones allow, along the line to the target
        assert abs(np.linalg.norm(new_end) - np.clip(d, abs(a - b), a + b)) < 1e-6


def test_two_bone_bends_towards_the_pole():
    root, mid, end = jnp.zeros(3), jnp.array([0.0, -1.0, 0.0]), jnp.array([0.0, -2.0, 0.0])
    target = jnp.array([0.0, -1.5, 0.0])
    m_fwd, _ = ik.two_bone(root, mid, end, target, pole=jnp.array([0.0, -1.0, 1.0]))
    m_back, _ = ik.two_bone(root, mid, end, target, pole=jnp.array([0.0, -1.0, -1.0]))
    assert m_fwd[2] > 0.1 and m_back[2] < -0.1


# --- foot planting and reaching ---


@pytest.fixture(scope="module")
def planted():
    skel = skin.box_skeleton()
    walk = anim.walk_cycle(skel)
    times = np.linspace(0, float(walk.period), 61)[:-1]
    return times, jax.jit(lambda t: ik.plant_feet(skel, walk, t))(times)


def test_planting_removes_foot_slip(planted):
    times, pl = planted
    dt = times[1] - times[0]
    before = np.asarray(ik.foot_slip(pl.ankles_before, pl.stance, dt))
    after = np.asarray(ik.foot_slip(pl.ankles_after, pl.stance, dt))
    assert np.all(before > 0.05)               # the keyed walk slides
    assert np.all(after < 0.25 * before)       # planting removes most of it
    full = np.asarray(pl.weight) > 1 - 1e-9
    np.testing.assert_allclose(ik.foot_slip(pl.ankles_after, full, dt), 0.0, atol=1e-9)


def test_planting_leaves_the_swing_leg_alone(planted):
    _, pl = planted
    swing = ~np.asarray(pl.stance)
    np.testing.assert_allclose(np.asarray(pl.ankles_after)[swing], np.asarray(pl.ankles_before)[swing],
                               atol=1e-9)


def test_reach_puts_the_hand_on_the_target():
    skel = skin.box_skeleton()
    rot = jnp.tile(jnp.array([1.0, 0, 0, 0]), (skel.n_joints, 1))
    j = skel.index
    hand = jnp.array([0.22, 0.87, 0.0])
    target = jnp.array([0.4, 1.3, 0.3])
    new, res = ik.reach(skel, rot, jnp.zeros(3), [j("l_upper_arm"), j("l_forearm")], j("l_forearm"),
                        hand, target)
    s = skin.skinning_matrices(skel, new)[j("l_forearm")]
    np.testing.assert_allclose(s[:3, :3] @ hand + s[:3, 3], target, atol=1e-4)
    np.testing.assert_allclose(new[j("l_thigh")], rot[j("l_thigh")])  # other joints untouched


def test_lm_with_reverse_mode_jacobians_takes_the_same_steps(spatial):
    fk = lambda x: ik.end_effector(spatial, x)  # noqa: E731
    target = _targets(spatial, 1, seed=9)[0]
    x0 = jnp.full((5, 3), 0.1)
    fwd, rev = jax.jit(lambda t: (ik.levenberg_marquardt(fk, t, x0),
                                  ik.levenberg_marquardt(fk, t, x0, jacobian=jax.jacrev)))(target)
    assert int(fwd.iterations) == int(rev.iterations)
    np.testing.assert_allclose(fwd.x, rev.x, atol=1e-10)
