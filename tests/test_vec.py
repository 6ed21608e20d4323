"""toon3d.vec against NumPy, over batch shapes, zero vectors and tiny angles."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import pyvista as pv
from hypothesis import given
from hypothesis import strategies as st

from conftest import BATCH_SHAPES
from strategies import nonzero_vectors, vectors
from toon3d import vec

batches = pytest.mark.parametrize("batch", BATCH_SHAPES, ids=str)


@batches
@given(data=st.data())
def test_products_and_lengths_match_numpy(batch, data):
    a, b = data.draw(vectors(batch)), data.draw(vectors(batch))
    np.testing.assert_allclose(vec.add(a, b), a + b)
    np.testing.assert_allclose(vec.subtract(a, b), a - b)
    np.testing.assert_allclose(vec.dot(a, b), np.einsum("...i,...i", a, b), atol=1e-12)
    np.testing.assert_allclose(vec.cross(a, b), np.cross(a, b), atol=1e-12)
    np.testing.assert_allclose(vec.length(a), np.linalg.norm(a, axis=-1), atol=1e-12)
    # Anticommutative, and orthogonal to both factors.
    np.testing.assert_allclose(vec.cross(b, a), -np.asarray(vec.cross(a, b)), atol=1e-12)
    c = vec.cross(a, b)
    np.testing.assert_allclose(vec.dot(c, a), 0.0, atol=1e-9)


@batches
@given(data=st.data())
def test_normalize(batch, data):
    v = data.draw(nonzero_vectors(batch))
    n = vec.normalize(v)
    np.testing.assert_allclose(vec.length(n), 1.0, atol=1e-12)
    np.testing.assert_allclose(n, v / np.linalg.norm(v, axis=-1, keepdims=True), atol=1e-12)


def test_zero_vector_is_safe():
    z = jnp.zeros(3)
    np.testing.assert_array_equal(vec.normalize(z), z)
    assert vec.length(z) == 0.0
    assert vec.angle_between(z, jnp.array([1.0, 0, 0])) == 0.0
    for f in (vec.length, lambda v: vec.normalize(v).sum()):
        assert np.all(np.isfinite(jax.grad(f)(z)))


@given(a=nonzero_vectors(), b=nonzero_vectors())
def test_angle_between_matches_arccos_where_arccos_is_accurate(a, b):
    c = np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)
    if abs(c) < 0.99:
        np.testing.assert_allclose(vec.angle_between(a, b), np.arccos(c), atol=1e-10)
    assert 0.0 <= vec.angle_between(a, b) <= np.pi


@pytest.mark.parametrize("angle", [1e-12, 1e-8, 1e-4, np.pi - 1e-8, np.pi])
def test_angle_between_is_accurate_at_tiny_and_straight_angles(angle):
    a = jnp.array([2.0, 0.0, 0.0])
    b = 3.0 * jnp.array([np.cos(angle), np.sin(angle), 0.0])
    np.testing.assert_allclose(vec.angle_between(a, b), angle, rtol=1e-6)


def test_polygon_normal_points_out_of_counter_clockwise_face():
    a, b, c = jnp.array([0.0, 0, 0]), jnp.array([1.0, 0, 0]), jnp.array([0.0, 1, 0])
    np.testing.assert_array_equal(vec.polygon_normal(a, b, c), [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(vec.polygon_normal(a, c, b), [0.0, 0.0, -1.0])
    np.testing.assert_array_equal(vec.polygon_normal(a, a, b), [0.0, 0.0, 0.0])  # degenerate


@batches
@given(data=st.data())
def test_polygon_normal_is_unit_and_orthogonal(batch, data):
    a, b, c = (data.draw(vectors(batch)) for _ in range(3))
    n = np.asarray(vec.polygon_normal(a, b, c))
    area2 = np.linalg.norm(np.cross(b - a, c - a), axis=-1)
    ok = area2 > 1e-6
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1)[ok], 1.0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("...i,...i", n, b - a)[ok], 0.0, atol=1e-8)


def sphere():
    s = pv.Sphere(radius=2.0, theta_resolution=48, phi_resolution=48).triangulate().clean()
    return np.asarray(s.points, dtype=float), s.faces.reshape(-1, 4)[:, 1:]


def test_vertex_normals_of_a_sphere_are_radial():
    points, faces = sphere()
    n = np.asarray(vec.vertex_normals(points, faces))
    radial = points / np.linalg.norm(points, axis=-1, keepdims=True)
    assert np.min(np.einsum("ij,ij->i", n, radial)) > np.cos(np.radians(2.0))


def test_vertex_normals_agree_with_vtk():
    """VTK's vtkPolyDataNormals averages face normals too (unweighted), so on a
    fine sphere the two agree to within a degree."""
    points, faces = sphere()
    mesh = pv.PolyData(points, np.hstack([np.full((len(faces), 1), 3), faces]).ravel())
    vtk_n = mesh.compute_normals(point_normals=True, cell_normals=True, split_vertices=False,
                                 auto_orient_normals=False, consistent_normals=False)
    np.testing.assert_allclose(vec.face_normals(points, faces), vtk_n.cell_data["Normals"],
                               atol=1e-6)
    cos = np.einsum("ij,ij->i", vec.vertex_normals(points, faces), vtk_n.point_data["Normals"])
    assert cos.min() > np.cos(np.radians(1.0))


def test_vertex_normals_area_weighting():
    """A big and a tiny face sharing a vertex: the big face dominates."""
    points = jnp.array([[0.0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 0.01], [0.01, 0, 0]])
    faces = jnp.array([[0, 1, 2], [0, 3, 4]])
    n = vec.vertex_normals(points, faces)
    assert n[0, 2] > 0.99
    np.testing.assert_array_equal(vec.vertex_normals(points[:4].at[3].set(5.0), faces[:1])[3],
                                  [0.0, 0.0, 0.0])  # unused vertex


def test_mesh_input_errors_are_clear():
    with pytest.raises(ValueError, match=r"faces must be integers of shape \(F, 3\)"):
        vec.vertex_normals(jnp.zeros((3, 3)), jnp.zeros((1, 4), int))
    with pytest.raises(ValueError, match=r"faces index vertices 0\.\.2; got indices 0\.\.3"):
        vec.vertex_normals(jnp.zeros((3, 3)), jnp.array([[0, 1, 3]]))
    with pytest.raises(ValueError, match=r"a must have shape \(\.\.\., 3\); got \(2,\)"):
        vec.dot(jnp.zeros(2), jnp.zeros(3))


def test_vertex_normals_jit():
    points, faces = sphere()
    f = jax.jit(vec.vertex_normals)
    np.testing.assert_allclose(f(points, faces), vec.vertex_normals(points, faces), atol=1e-12)
