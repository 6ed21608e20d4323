"""2D figures for chapter 6: images side by side, magnified texels, and uv
layouts drawn over their texture."""

from __future__ import annotations

import numpy as np


def show_images(images, titles=None, *, zoom=None, size=3.0):
    """Images in a row (uint8 or float; grey, RGB or RGBA), each titled with
    its shape. ``zoom=(r0, r1, c0, c1)`` shows only that crop, texels as blocks."""
    import matplotlib.pyplot as plt

    images = list(images)
    fig, axes = plt.subplots(1, len(images), figsize=(size * len(images), size),
                             layout="constrained", squeeze=False)
    for k, (ax, im) in enumerate(zip(axes[0], images)):
        im = np.asarray(im)
        shown = im if zoom is None else im[zoom[0]:zoom[1], zoom[2]:zoom[3]]
        ax.imshow(shown, cmap="gray" if shown.ndim == 2 else None, interpolation="nearest",
                  vmin=0, vmax=255 if shown.dtype == np.uint8 else 1)
        title = titles[k] if titles else ""
        ax.set_title(f"{title}\n{im.dtype} {im.shape}", fontsize=9)
        ax.set_xticks([]), ax.set_yticks([])
    return axes[0]


def show_uv_layout(uv, *, image=None, polygons=None, ax=None, title="uv layout", colour="k"):
    """Polygons drawn in texture space (u right, v up) over their image.

    Args:
      uv: ``(F, K, 2)`` corner uvs. polygons: ``(F, K)`` with -1 for absent corners.
      image: drawn under the layout, covering [0, 1]^2.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    uv = np.asarray(uv)
    if ax is None:
        _, ax = plt.subplots(figsize=(4.5, 4.5), layout="constrained")
    if image is not None:
        ax.imshow(np.asarray(image), extent=(0, 1, 0, 1), interpolation="bilinear")
    valid = np.ones(uv.shape[:2], bool) if polygons is None else np.asarray(polygons) >= 0
    ax.add_collection(PolyCollection([f[v] for f, v in zip(uv, valid)], facecolors="none",
                                     edgecolors=colour, linewidths=0.6))
    lo, hi = min(0, uv[..., 0][valid].min()), max(1, uv[..., 0][valid].max())
    ax.set(xlim=(lo - 0.02, hi + 0.02), ylim=(-0.02, 1.02), xlabel="u", ylabel="v", title=title)
    ax.set_aspect("equal")
    return ax
