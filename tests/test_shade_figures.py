"""Smoke tests of the chapter 3 and 4 figure helpers (toon3d.view.opengl,
toon3d.view.lighting): each draws, headless, and shows what it should."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from toon3d import shade
from toon3d.view import lighting, opengl

matplotlib.use("Agg")

CAM = shade.camera((2.0, 2.0, 4.0), (0.0, 0.5, 0.0), view_angle_degrees=35.0, width=96, height=80)
TETRA = np.array([[0.0, 1.7, 0.0], [-1.0, 0.0, 0.6], [0.0, 0.0, -1.1], [1.0, 0.0, 0.6]])
FACES = np.array([[0, 1, 3], [0, 3, 2], [0, 2, 1], [1, 2, 3]])


@pytest.fixture
def shots(monkeypatch):
    """Replace showing a plotter by taking its screenshot."""
    taken = []

    def finish(p):
        p.show(auto_close=False)
        taken.append(opengl.screenshot(p))
        p.close()
        return taken[-1]

    monkeypatch.setattr(opengl, "_finish", finish)
    return taken


def test_pyvista_views_draw_something(shots):
    opengl.show_points(CAM, TETRA)
    opengl.show_lines(CAM, TETRA, [[0, 1], [1, 2]])
    opengl.show_polygons(CAM, TETRA, FACES, face_colours=np.eye(4, 3), edges=True,
                         labels=list("ABCD"))
    opengl.show_polygons(CAM, TETRA, FACES, vertex_colours=np.eye(4, 3), culling="back")
    for image in shots:
        assert image.shape == (80, 96, 3)
        assert (np.abs(image - 1.0).max(axis=-1) > 0.1).sum() > 20      # not just background


def test_render_and_colours_present():
    colours = np.array([[0.9, 0.1, 0.1], [0.1, 0.9, 0.1], [0.1, 0.1, 0.9], [0.9, 0.9, 0.1]])
    image = opengl.render(CAM, TETRA, FACES, face_colours=colours, culling="back")
    present = opengl.colours_present(image, colours)
    assert 1 <= present.sum() <= 3          # a tetrahedron shows one to three faces


def test_sprites_are_found_where_vtk_says():
    image, display = opengl.render_sprites(CAM, TETRA, size=9)
    found = opengl.sprite_centres(image, n=4)
    np.testing.assert_allclose(found, display - 0.5, atol=0.3)


def test_matplotlib_figures():
    import matplotlib.pyplot as plt

    img = np.ones((8, 10, 3))
    assert opengl.projection_overlay(img, np.zeros((2, 2)), np.ones((2, 2))) is not None
    assert len(opengl.buffering_strip([img, img * 0.5], img * 0.2)) == 2
    assert opengl.pipeline_diagram() is not None
    assert len(lighting.show_row([img, img], ["a", "b"], notes=["x", "y"])) == 2
    assert lighting.show_grid([[img, img], [img, img]], ["a", "b"], row_labels=["r", "s"]).shape == (2, 2)
    assert lighting.cosine_law([0, 90], [1, 0]) is not None
    assert lighting.highlight_lobes([0, 1], [[1, 0]], ["x"]) is not None
    t = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    circle = np.stack([np.cos(t), np.sin(t), 0 * t], -1)
    ax = lighting.normals_under_scale(circle, circle[:, [1, 0, 2]] * [-1, 1, 0], circle, circle)
    assert "0.0°" in ax.get_title()
    plt.close("all")


def test_vtk_lights_carry_toon3d_lights():
    lights = shade.combine(shade.directional_light((0.0, -1.0, 0.0), (2.0, 1.0, 0.5)),
                           shade.spot_light((0.0, 3.0, 0.0), (0.0, -1.0, 0.0), 0.4, exponent=2.0))
    sun, spot = lighting.vtk_lights(lights)
    assert not sun.positional and np.allclose(np.subtract(sun.focal_point, sun.position), [0, -1, 0])
    assert sun.GetIntensity() == 2.0 and np.allclose(sun.GetDiffuseColor(), (1.0, 0.5, 0.25))
    assert spot.positional and spot.cone_angle == pytest.approx(np.degrees(0.4))
    assert spot.exponent == 2.0


def test_scene_builders():
    points, faces, uv = lighting.floor(cells=2)
    assert points.shape == (9, 3) and faces.shape == (8, 3) and uv.min() == 0 and uv.max() == 1
    sc = lighting.sphere_on_floor(segments=6, rings=4, cells=2)
    assert sc["points"].shape == sc["normals"].shape
    np.testing.assert_allclose(np.linalg.norm(sc["normals"], axis=-1), 1.0)
