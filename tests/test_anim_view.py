"""Smoke tests of toon3d.view.animation: every figure helper draws, and the
scrubber is a widget live and a strip of frames headless."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from toon3d import skin  # noqa: E402
from toon3d.view import animation as va  # noqa: E402


@pytest.fixture(scope="module")
def box():
    return skin.box_character()


def test_character_and_poses_draw(box):
    ax = va.character(box.points, box.faces, np.asarray(box.skeleton.pivots), box.skeleton.parents)
    assert len(ax.collections) == 1 and len(ax.collections[0].get_paths()) == len(box.faces)
    fig = va.poses([box.points, box.points + 0.1], box.faces, titles=["a", "b"], view="front")
    assert len(fig.axes) == 2


def test_triangles_padded_with_minus_one_draw(box):
    faces = np.array([[0, 1, 2, -1], [0, 2, 3, 1]])
    ax = va.character(box.points, faces)
    assert len(ax.collections[0].get_paths()) == 2


def test_curves_and_chains_draw():
    t = np.linspace(0, 1, 11)
    ax = va.curves(t, np.stack([t, t * t], 1), labels=["a", "b"], keys=([0, 1], [0, 1]), marks=[0.5])
    assert len(ax.lines) >= 3
    ax = va.chains([np.zeros((3, 3)), np.eye(3)], target=np.ones(3), labels=["x", "y"])
    assert len(ax.lines) == 3


def test_scrubber_headless_is_a_strip_of_frames(monkeypatch, box):
    monkeypatch.setenv("TOON3D_STATIC", "1")
    drawn = []
    fig = va.scrubber(lambda i, ax: (drawn.append(i), va.character(box.points, box.faces, ax=ax)),
                      30, static_frames=4)
    assert drawn == [0, 10, 19, 29] and len(fig.axes) == 4


def test_scrubber_live_is_a_play_button_and_slider(monkeypatch, box):
    monkeypatch.delenv("TOON3D_STATIC", raising=False)
    ipywidgets = pytest.importorskip("ipywidgets")
    drawn = []
    box_widget = va.scrubber(lambda i, ax: drawn.append(i), 12)
    controls = box_widget.children[0].children
    assert isinstance(controls[0], ipywidgets.Play) and isinstance(controls[1], ipywidgets.IntSlider)
    controls[1].value = 7
    assert drawn[0] == 0 and drawn[-1] == 7
