"""Smoke tests of the chapter 2 figure helpers (toon3d.view.pixels): each
draws without error and shows what it claims."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from toon3d import raster  # noqa: E402
from toon3d.canvas import Canvas  # noqa: E402
from toon3d.view import pixels as vp  # noqa: E402


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_pixel_grid_draws_one_square_per_pixel():
    ax = vp.pixel_grid(raster.bresenham(0, 0, 7, 3), line=(0, 0, 7, 3))
    assert len(ax.collections[0].get_paths()) == 8


def test_compare_pixels_counts_in_the_legend():
    ax = vp.compare_pixels([[0, 0], [1, 1], [2, 1]], [[0, 0], [1, 0], [2, 1]], line=(0, 0, 2, 1))
    text = " ".join(t.get_text() for t in ax.get_legend().get_texts())
    assert "right (3)" in text and "not expected (1)" in text and "missing (1)" in text


def test_compare_pixels_png_is_a_png():
    png = vp.compare_pixels_png([[0, 0]], [[0, 0], [1, 1]])
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000


def test_compare_pixels_with_nothing_submitted():
    ax = vp.compare_pixels([], [[0, 0], [1, 1]])
    assert "missing (2)" in " ".join(t.get_text() for t in ax.get_legend().get_texts())


@pytest.mark.parametrize("depth", [16, 24, 32])
def test_canvas_bytes_shows_the_storage_width(depth):
    c = Canvas.create(34, 2, depth)
    ax = vp.canvas_bytes(c)
    assert f"stored in {c.storage_width}" in ax.get_title()
    assert len(ax.patches) == 2 * c.storage_width


def test_outcode_regions_labels_nine_codes():
    ax = vp.outcode_regions(200, 200, points=[(-3, 16)])
    labels = {t.get_text().split("\n")[0] for t in ax.texts}
    assert {str(c) for c in raster.REGION_CODES} <= labels
    assert any("-> 8" in t.get_text() for t in ax.texts)


def test_clip_figure_and_triangle_figure():
    ax = vp.clip_figure((-10, 100, 150, 300), 200, 200, clipped=(0, 112, 69, 199),
                        printed=(0, 112, 70, 199))
    assert "(69, 199)" in " ".join(t.get_text() for t in ax.get_legend().get_texts())
    ax = vp.triangle_figure((28, 16), (268, 76), (150, 291))
    assert any("D(54.62, 76)" in t.get_text() for t in ax.texts)


def test_images_and_coverage_map():
    axes = vp.image_row([np.zeros((4, 4, 3)), np.ones((4, 4, 4))], ["a", "b"])
    assert [a.get_title() for a in axes] == ["a", "b"]
    ax = vp.coverage_map(np.array([[0, 1], [2, 1]]))
    assert "covered twice: 1" in ax.get_title()
