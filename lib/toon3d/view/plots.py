"""2D figures with matplotlib: curves, vectors in the plane, tables of numbers.

Each helper draws one figure and returns its ``Axes`` (the notebook shows the
figure when the cell ends).
"""

from __future__ import annotations

import numpy as np


def _axes(ax=None, figsize=(6, 3.5)):
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def curves(x, ys, *, labels=None, xlabel="", ylabel="", title="", log=False, ax=None):
    """Several curves over the same x, one per column of ``ys``."""
    ax = _axes(ax)
    ys = np.asarray(ys)
    ys = ys[:, None] if ys.ndim == 1 else ys
    for i in range(ys.shape[1]):
        ax.plot(x, ys[:, i], label=None if labels is None else labels[i])
    if log:
        ax.set_yscale("log")
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    if labels is not None:
        ax.legend()
    ax.grid(alpha=0.3)
    return ax


def screen(points, faces=None, *, width, height, labels=None, facing=None, ax=None, title=""):
    """Points on the screen in pixels, with y growing downwards as on the
    book's canvas; optional faces drawn as outlines (filled when ``facing``
    marks them as front faces)."""
    from matplotlib.patches import Polygon

    ax = _axes(ax, figsize=(4.5, 4.5 * height / width))
    pts = np.asarray(points, dtype=float)
    if faces is not None:
        for i, f in enumerate(np.asarray(faces)):
            front = facing is None or bool(np.asarray(facing)[i])
            # Back faces dotted underneath, front faces filled on top.
            ax.add_patch(Polygon(pts[f], closed=True, fill=front, ec="k", lw=1.5 if front else 1,
                                 fc=(0.27, 0.51, 0.71, 0.35), ls="-" if front else ":",
                                 zorder=2 if front else 1))
    ax.plot(pts[:, 0], pts[:, 1], "ko", ms=4)
    for i, name in enumerate(labels or []):
        ax.annotate(name, pts[i], xytext=(4, -4), textcoords="offset points")
    ax.set(xlim=(0, width), ylim=(height, 0), aspect="equal", title=title,
           xlabel="sx (pixels)", ylabel="sy (pixels)")
    return ax


def gimbal(heading, pitch, bank, ax=None):
    """The three axes that H P B turns about, drawn in 3D: heading about the
    world y-axis, pitch about H's x-axis, bank about (H P)'s z-axis. At
    pitch = +-90 degrees the first and last coincide: gimbal lock."""
    import matplotlib.pyplot as plt

    from toon3d import rotation

    if ax is None:
        fig = plt.figure(figsize=(4.2, 4.2), layout="constrained")
        ax = fig.add_subplot(projection="3d")
    h = np.asarray(rotation.heading_matrix(heading))
    hp = h @ np.asarray(rotation.pitch_matrix(pitch))
    axes = {"heading axis": np.array([0.0, 1.0, 0.0]), "pitch axis": h[:, 0],
            "bank axis": hp[:, 2]}
    for (name, a), colour, width in zip(axes.items(), ("tab:green", "tab:red", "tab:blue"), (5, 3, 2)):
        # Plot y up: matplotlib's 3D axes have z up, so show (x, z, y).
        ax.quiver(0, 0, 0, a[0], a[2], a[1], color=colour, lw=width, label=name,
                  arrow_length_ratio=0.15)
    ax.set(xlim=(-1, 1), ylim=(-1, 1), zlim=(-1, 1), xlabel="x", ylabel="z", zlabel="y",
           title=f"h={np.degrees(heading):.0f}°  p={np.degrees(pitch):.0f}°  b={np.degrees(bank):.0f}°")
    ax.legend(loc="upper left", fontsize=8)
    return ax


def table(rows, columns):
    """A small table as HTML for the notebook (no pandas needed)."""
    from html import escape

    from IPython.display import HTML

    head = "".join(f"<th style='text-align:left'>{escape(str(c))}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td style='text-align:left'>{escape(str(v))}</td>" for v in r)
                   + "</tr>" for r in rows)
    return HTML(f"<table><tr>{head}</tr>{body}</table>")
