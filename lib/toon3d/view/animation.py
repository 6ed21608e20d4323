"""Figures for chapters 7-9: characters drawn from the side or the front,
animation curves, IK chains, and a timeline scrubber.

Characters are drawn with matplotlib as flat-shaded polygons in an
orthographic view (painter's order), which is fast enough to redraw every
frame of a scrubber. :func:`scrubber` is an ipywidgets timeline (play
button and slider) in a live notebook; executed headless
(``TOON3D_STATIC=1``) it degrades to a strip of static frames.
"""

from __future__ import annotations

import numpy as np

from toon3d.view import backend

#: View directions: (horizontal axis, vertical axis, depth axis towards the eye).
VIEWS = {"side": (2, 1, 0), "front": (0, 1, 2), "top": (0, 2, 1)}


def _axes(ax=None, figsize=(4, 4)):
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def draw_mesh(ax, points, faces, view="side", color=(0.55, 0.65, 0.85), light=(0.4, 0.6, 0.7),
              edges=True, alpha=1.0):
    """Flat-shaded orthographic drawing of a mesh on ``ax``, far faces first."""
    from matplotlib.collections import PolyCollection

    h, v, d = VIEWS[view]
    p = np.asarray(points, dtype=float)
    f = np.asarray(faces)
    corners = p[np.where(f < 0, f[:, :1], f)]  # pad short polygons with their first point
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    light = np.asarray(light) / np.linalg.norm(light)
    shade = 0.35 + 0.65 * np.abs(normal @ light)
    order = np.argsort(corners[:, :, d].mean(axis=1))
    colours = np.clip(np.asarray(color)[None] * shade[:, None], 0, 1)
    polys = PolyCollection(corners[order][:, :, [h, v]], facecolors=colours[order],
                           edgecolors="0.25" if edges else "none", linewidths=0.3, alpha=alpha)
    ax.add_collection(polys)
    ax.set_aspect("equal")
    ax.autoscale_view()
    return ax


def draw_skeleton(ax, joints, parents, view="side", color="crimson"):
    """Bones as lines from each joint to its parent, joints as dots."""
    h, v, _ = VIEWS[view]
    j = np.asarray(joints, dtype=float)
    for i, p in enumerate(parents):
        if p >= 0:
            ax.plot(j[[p, i], h], j[[p, i], v], color=color, lw=1.5, zorder=5)
    ax.plot(j[:, h], j[:, v], "o", color=color, ms=3, zorder=6)
    return ax


def character(points, faces, joints=None, parents=None, view="side", ax=None, title="",
              limits=None, ground=True, **kw):
    """One character pose: mesh, optional skeleton, the ground line."""
    ax = _axes(ax)
    draw_mesh(ax, points, faces, view, **kw)
    if joints is not None:
        draw_skeleton(ax, joints, parents, view)
    if ground:
        ax.axhline(0.0, color="0.5", lw=0.8)
    if limits is not None:
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
    ax.set_title(title, fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    return ax


def poses(frames, faces, titles=None, view="side", joints=None, parents=None, limits=None,
          size=2.2, **kw):
    """Several poses side by side (``frames (N, V, 3)``), one axes each."""
    import matplotlib.pyplot as plt

    frames = np.asarray(frames)
    n = len(frames)
    fig, axes = plt.subplots(1, n, figsize=(size * n, size * 1.3), layout="constrained",
                             squeeze=False)
    if limits is None:
        h, v, _ = VIEWS[view]
        lo, hi = frames.reshape(-1, 3).min(0), frames.reshape(-1, 3).max(0)
        pad = 0.05 * (hi - lo).max()
        limits = ((lo[h] - pad, hi[h] + pad), (min(lo[v], 0) - pad, hi[v] + pad))
    for i, ax in enumerate(axes[0]):
        character(frames[i], faces, None if joints is None else joints[i], parents, view, ax,
                  "" if titles is None else titles[i], limits, **kw)
    return fig


def curves(t, ys, labels=None, keys=None, xlabel="time (s)", ylabel="", title="", ax=None,
           marks=None):
    """Animation curves over time, with optional key markers ``keys=(times,
    values)`` and vertical marks (e.g. the loop seam)."""
    ax = _axes(ax, figsize=(6, 3))
    ys = np.asarray(ys)
    ys = ys[:, None] if ys.ndim == 1 else ys
    for i in range(ys.shape[1]):
        ax.plot(t, ys[:, i], label=None if labels is None else labels[i])
    if keys is not None:
        ax.plot(np.asarray(keys[0]), np.asarray(keys[1]), "ko", ms=4, label="keys")
    for m in marks or []:
        ax.axvline(m, color="0.6", ls="--", lw=0.8)
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    if labels is not None or keys is not None:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return ax


def chains(solutions, target=None, labels=None, ax=None, title=""):
    """Planar IK chains (each ``(n, 3)`` joint positions) in the xy plane."""
    ax = _axes(ax, figsize=(4.5, 4))
    for i, p in enumerate(solutions):
        p = np.asarray(p)
        ax.plot(p[:, 0], p[:, 1], "-o", ms=3, label=None if labels is None else labels[i])
    if target is not None:
        ax.plot(*np.asarray(target)[:2], "k*", ms=12, label="target")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    return ax


def scrubber(render, n_frames: int, fps: float = 24.0, static_frames: int = 6, label="frame"):
    """A timeline for an animation: ``render(i, ax)`` draws frame ``i`` on a
    matplotlib axes.

    In a live notebook: a play button and slider (ipywidgets) redrawing one
    figure. Headless (``TOON3D_STATIC=1``, the tests and the book build): a
    strip of ``static_frames`` evenly spaced frames instead, so the
    executed notebook still shows the motion.
    """
    import matplotlib.pyplot as plt

    if backend.is_static():
        picks = np.linspace(0, n_frames - 1, static_frames).round().astype(int)
        fig, axes = plt.subplots(1, len(picks), figsize=(2.1 * len(picks), 2.8),
                                 layout="constrained", squeeze=False)
        for ax, i in zip(axes[0], picks):
            render(int(i), ax)
            ax.set_title(f"{label} {i}", fontsize=9)
        return fig
    import ipywidgets as widgets
    from IPython.display import display

    out = widgets.Output()
    play = widgets.Play(min=0, max=n_frames - 1, step=1, interval=int(1000 / fps))
    slider = widgets.IntSlider(min=0, max=n_frames - 1, description=label)
    widgets.jslink((play, "value"), (slider, "value"))

    def draw(change=None):
        with out:
            out.clear_output(wait=True)
            fig, ax = plt.subplots(figsize=(4, 4), layout="constrained")
            render(slider.value, ax)
            plt.show()

    slider.observe(draw, names="value")
    draw()
    box = widgets.VBox([widgets.HBox([play, slider]), out])
    display(box)
    return box
