"""Smoke tests of the chapter 5 and 6 figure helpers (toon3d.view.meshes,
toon3d.view.images): each draws something, headless."""

import numpy as np
import pytest

from toon3d import mesh as M
from toon3d.view import images, meshes


@pytest.fixture
def shots(monkeypatch):
    taken = []

    def finish(p):
        p.show(auto_close=False)
        taken.append(p.screenshot(return_img=True))
        p.close()

    monkeypatch.setattr(meshes, "_finish", finish)
    return taken


def drawn(img):
    """The fraction of pixels that are not the white background."""
    return float(np.mean(np.any(np.asarray(img)[..., :3] < 240, axis=-1)))


def test_show_steps_and_character(shots):
    hero = M.humanoid()
    meshes.show_steps(M.humanoid_steps()[:3], columns=3, size=120)
    meshes.show_character(hero, colour_by="part", skeleton=True, labels=True, window_size=(160, 160))
    meshes.show_character(hero, colour_by="surface", skeleton=False, window_size=(160, 160))
    assert len(shots) == 3 and all(drawn(s) > 0.02 for s in shots)


def test_show_textured(shots):
    m = M.box((1.0, 1.0, 1.0))
    uv = np.tile([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], (6, 1, 1))
    checker = (np.indices((8, 8)).sum(0) % 2 * 255).astype(np.uint8)
    meshes.show_textured(m.with_uvs(uv), checker, camera=((2, 2, 3), (0, 0, 0), (0, 1, 0)),
                         window_size=(120, 120))
    assert drawn(shots[0]) > 0.1
    with pytest.raises(ValueError, match="has no UVs"):
        meshes.show_textured(m, checker)


def test_budget_chart_and_image_helpers():
    import matplotlib.pyplot as plt

    ax = meshes.budget_chart(M.humanoid())
    assert sum(b.get_height() for b in ax.patches) == M.humanoid().mesh.n_triangles()
    axes = images.show_images([np.zeros((4, 4), np.uint8), np.ones((4, 4, 3))], ["a", "b"], zoom=(0, 2, 0, 2))
    assert len(axes) == 2
    ax = images.show_uv_layout(np.array([[[0, 0], [1, 0], [1, 1], [0, 0]]], float),
                               polygons=np.array([[0, 1, 2, -1]]), image=np.ones((2, 2, 3)))
    assert len(ax.collections) == 1
    plt.close("all")
