"""Chapter 3: drawing with a graphics library. pyvista drives VTK, which
drives OpenGL; these helpers set it up the way the chapter describes (one
pinned camera shared with toon3d, no lights for unshaded drawing) and read
its pixels back.

- :func:`plotter`, :func:`set_camera`: a pyvista window with the camera of a
  :class:`toon3d.shade.Camera` (position, focal point, up, view angle, size).
- :func:`screenshot`: the rendered frame as an ``(H, W, 3)`` float image.
- :func:`sprite_centres`: where distinctly coloured point sprites landed.
- :func:`show_points`, :func:`show_lines`, :func:`show_polygons`: the
  chapter's primitives, one line each in the notebook.
- :func:`projection_overlay`, :func:`buffering_strip`, :func:`pipeline_diagram`:
  the chapter's matplotlib figures.
"""

from __future__ import annotations

import math

import numpy as np

#: Distinct sprite colours (uint8 RGB), one per vertex.
SPRITE_COLOURS = np.array([[230, 25, 75], [60, 180, 75], [0, 130, 200], [245, 130, 48],
                           [145, 30, 180], [70, 240, 240], [240, 50, 230], [210, 245, 60],
                           [250, 190, 212], [0, 128, 128], [170, 110, 40], [128, 0, 0]],
                          dtype=np.uint8)


def _finish(p):
    """Show a finished plotter (a PNG headless, a widget in Jupyter)."""
    return p.show()


def _camera_numbers(cam):
    return (tuple(float(x) for x in np.asarray(cam.eye)),
            tuple(float(x) for x in np.asarray(cam.target)),
            tuple(float(x) for x in np.asarray(cam.up)),
            math.degrees(float(cam.view_angle_radians)))


def set_camera(p, cam, clipping_range=None):
    """Give pyvista plotter ``p`` the camera ``cam`` (a toon3d.shade.Camera):
    position, focal point, up and the vertical view angle in degrees. The
    clipping range defaults to 1/100 to 100 times the eye-target distance."""
    eye, target, up, angle = _camera_numbers(cam)
    c = p.camera
    c.position, c.focal_point, c.up = eye, target, up
    c.view_angle = angle
    dist = float(np.linalg.norm(np.subtract(eye, target)))
    c.clipping_range = clipping_range or (dist / 100, dist * 100)
    return p


def plotter(cam, *, background="white", lighting="none", off_screen=None, anti_aliasing=False):
    """A pyvista Plotter of ``cam``'s window size with ``cam``'s camera.

    ``lighting="none"``: no lights at all (VTK adds a light kit by default);
    add them explicitly (:mod:`toon3d.view.lighting`). Anti-aliasing is off
    so that pixels can be compared with toon3d's rasteriser."""
    import pyvista as pv

    p = pv.Plotter(window_size=[cam.width, cam.height], lighting=lighting, off_screen=off_screen)
    p.set_background(background)
    if not anti_aliasing:
        p.disable_anti_aliasing()
    set_camera(p, cam)
    return p


def screenshot(p):
    """The frame ``p`` draws, as ``(H, W, 3)`` floats in [0, 1] (row 0 at the top)."""
    img = p.screenshot(return_img=True)
    return np.asarray(img[..., :3], dtype=np.float64) / 255.0


def polydata(points, faces=None, lines=None):
    """A ``pyvista.PolyData`` of points, optional faces ``(F, k)`` and line
    segments ``(S, 2)``."""
    import pyvista as pv

    points = np.asarray(points, dtype=float)
    kw = {}
    if faces is not None:
        faces = np.asarray(faces, dtype=np.int64)
        kw["faces"] = np.hstack([np.full((len(faces), 1), faces.shape[1]), faces]).ravel()
    if lines is not None:
        lines = np.asarray(lines, dtype=np.int64)
        kw["lines"] = np.hstack([np.full((len(lines), 1), lines.shape[1]), lines]).ravel()
    return pv.PolyData(points, **kw)


def add_sprites(p, points, colours=None, size=11):
    """Draw each point as a flat, round sprite ``size`` pixels across in its
    own colour (``(N, 3)`` uint8; default :data:`SPRITE_COLOURS`), unlit."""
    points = np.asarray(points, dtype=float)
    if colours is None:
        if len(points) > len(SPRITE_COLOURS):
            raise ValueError(f"at most {len(SPRITE_COLOURS)} sprites have default colours; "
                             f"got {len(points)} points")
        colours = SPRITE_COLOURS[:len(points)]
    cloud = polydata(points)
    cloud["colour"] = np.asarray(colours, dtype=np.uint8)
    p.add_mesh(cloud, scalars="colour", rgb=True, point_size=size,
               render_points_as_spheres=True, lighting=False)


def sprite_centres(image, colours=None, n=None):
    """The centroid of the pixels of each sprite colour in a screenshot:
    ``(N, 2)`` (x right, y down, pixel centres at integers), NaN for a
    colour that does not appear.

    Args:
      image: ``(H, W, 3)`` uint8 or float in [0, 1].
      colours: ``(N, 3)`` uint8 sprite colours (default the first ``n`` of
        :data:`SPRITE_COLOURS`).
    """
    img = np.asarray(image)
    if img.dtype != np.uint8:
        img = np.round(np.clip(img, 0, 1) * 255).astype(np.uint8)
    colours = SPRITE_COLOURS[:n] if colours is None else np.asarray(colours, np.uint8)
    out = np.full((len(colours), 2), np.nan)
    for i, c in enumerate(colours):
        ys, xs = np.nonzero(np.all(img[..., :3] == c, axis=-1))
        if len(xs):
            out[i] = xs.mean(), ys.mean()
    return out


def _coloured(mesh, colours, where):
    colours = np.asarray(colours, dtype=float)
    getattr(mesh, where)["colour"] = np.round(np.clip(colours, 0, 1) * 255).astype(np.uint8)


def _add_unshaded(p, mesh, face_colours, vertex_colours, **kw):
    """Add ``mesh`` to plotter ``p`` in its vertex colours (blended across
    each face), else its face colours, else one plain colour."""
    if vertex_colours is not None:
        _coloured(mesh, vertex_colours, "point_data")
        p.add_mesh(mesh, scalars="colour", rgb=True, **kw)
    elif face_colours is not None:
        _coloured(mesh, face_colours, "cell_data")
        p.add_mesh(mesh, scalars="colour", rgb=True, **kw)
    else:
        p.add_mesh(mesh, color="lightsteelblue", **kw)


def show_points(cam, points, *, colours=None, size=14, spheres=True):
    """Drawing a point (``GL_POINTS``): each point as a dot ``size`` pixels
    across, in its own colour (``(N, 3)`` floats), unlit."""
    p = plotter(cam)
    cloud = polydata(points)
    if colours is None:
        colours = SPRITE_COLOURS[np.arange(len(cloud.points)) % len(SPRITE_COLOURS)] / 255
    _coloured(cloud, colours, "point_data")
    p.add_mesh(cloud, scalars="colour", rgb=True, point_size=size,
               render_points_as_spheres=spheres, lighting=False)
    return _finish(p)


def show_lines(cam, points, segments, *, colour=(0.1, 0.1, 0.1), width=3.0, points_too=True):
    """Drawing lines (``GL_LINES``): segments ``(S, 2)`` of point indices."""
    p = plotter(cam)
    p.add_mesh(polydata(points, lines=segments), color=colour, line_width=width, lighting=False)
    if points_too:
        add_sprites(p, points, np.tile([[200, 30, 30]], (len(points), 1)), size=9)
    return _finish(p)


def show_polygons(cam, points, faces, *, face_colours=None, vertex_colours=None, edges=False,
                  culling=None, labels=None):
    """Drawing unshaded polygons: one flat colour per face (``(F, 3)``), or
    vertex colours (``(V, 3)``) blended across each face, no lighting.
    ``culling="back"`` hides faces that turn away (``glCullFace``)."""
    p = plotter(cam)
    mesh = polydata(points, faces)
    kw = dict(lighting=False, show_edges=edges, edge_color="black", line_width=2)
    if culling:
        kw["culling"] = culling
    _add_unshaded(p, mesh, face_colours, vertex_colours, **kw)
    if labels is not None:
        p.add_point_labels(np.asarray(points, float), list(labels), font_size=16,
                           text_color="black", shape_opacity=0.0, show_points=False,
                           always_visible=True)
    return _finish(p)


def render(cam, points, faces, *, face_colours=None, vertex_colours=None, culling=None,
           background="white"):
    """Off screen: the unshaded mesh (flat face colours, or vertex colours
    blended) as VTK draws it, ``(H, W, 3)`` floats."""
    p = plotter(cam, off_screen=True, background=background)
    mesh = polydata(points, faces)
    kw = dict(lighting=False, culling=culling)
    _add_unshaded(p, mesh, face_colours, vertex_colours, **kw)
    image = screenshot(p)
    p.close()
    return image


def colours_present(image, colours, min_pixels=1):
    """Which of ``colours`` (``(K, 3)`` floats) appear in ``image``: ``(K,)`` bool."""
    img = np.round(np.clip(np.asarray(image), 0, 1) * 255).astype(np.uint8).reshape(-1, 3)
    want = np.round(np.clip(np.asarray(colours), 0, 1) * 255).astype(np.uint8)
    return np.array([np.sum(np.all(img == c, axis=-1)) >= min_pixels for c in want])


def render_sprites(cam, points, *, faces=None, size=11):
    """Off screen: an unlit grey mesh (optional) with a coloured sprite at
    each point; returns ``(image, vtk_display)`` where ``vtk_display`` is VTK's
    own world-to-display conversion of the points, ``(N, 2)`` with y down."""
    p = plotter(cam, off_screen=True)
    if faces is not None:
        p.add_mesh(polydata(points, faces), color="lightgrey", lighting=False)
    add_sprites(p, points, size=size)
    image = screenshot(p)
    ren = p.renderer
    display = []
    for x in np.asarray(points, dtype=float):
        ren.SetWorldPoint(*x, 1.0)
        ren.WorldToDisplay()
        dx, dy, _ = ren.GetDisplayPoint()
        display.append((dx, cam.height - dy))   # VTK counts y up from the bottom edge
    p.close()
    return image, np.array(display)


def projection_overlay(image, found, predicted, *, labels=None, title=None):
    """A screenshot with the sprite centres VTK drew (``found``, circles) and
    toon3d's projections (``predicted``, crosses), both ``(N, 2)``; the
    largest distance in the title."""
    import matplotlib.pyplot as plt

    found, predicted = np.asarray(found), np.asarray(predicted)
    err = np.linalg.norm(found - predicted, axis=-1)
    fig, ax = plt.subplots(figsize=(6, 6 * image.shape[0] / image.shape[1]), layout="constrained")
    ax.imshow(image, interpolation="nearest")
    ax.scatter(*found.T, s=120, facecolors="none", edgecolors="black", label="VTK's pixels")
    ax.scatter(*predicted.T, s=60, marker="+", c="black", label="toon3d")
    for i, (x, y) in enumerate(predicted):
        name = labels[i] if labels is not None else str(i)
        ax.annotate(f"{name}: {err[i]:.2f} px", (x, y), xytext=(8, -8), textcoords="offset points",
                    fontsize=9)
    ax.set_title(title or f"largest distance {err.max():.3f} px")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_xticks([]), ax.set_yticks([])
    return ax


def buffering_strip(frames, partial, titles=None):
    """What the viewer sees: ``frames`` (full pictures) and ``partial`` (the
    next frame half drawn), as a strip: single buffering shows the half-drawn
    picture, double buffering only ever shows finished ones."""
    import matplotlib.pyplot as plt

    panels = [frames[0], partial, frames[1], frames[0], frames[0], frames[1]]
    titles = titles or ["frame 1", "drawing frame 2...", "frame 2",
                        "frame 1", "frame 1 (2 drawn behind)", "swap: frame 2"]
    fig, axes = plt.subplots(2, 3, figsize=(8, 5.6), layout="constrained")
    for ax, im, t in zip(axes.ravel(), panels, titles):
        ax.imshow(im, interpolation="nearest")
        ax.set_title(t, fontsize=9)
        ax.set_xticks([]), ax.set_yticks([])
    axes[0, 0].set_ylabel("single buffer")
    axes[1, 0].set_ylabel("double buffer")
    return axes


def pipeline_diagram():
    """The stages between a vertex and a pixel, as boxes and arrows."""
    import matplotlib.pyplot as plt

    stages = [("vertices\n(world)", "your points\nand faces"),
              ("model-view\nmatrix", "gluLookAt\nlook_at"),
              ("projection\nmatrix", "gluPerspective\nview angle"),
              ("clip, divide\nby w", "NDC\n[-1, 1]"),
              ("viewport", "window\npixels"),
              ("rasterise", "which pixels,\ndepth test"),
              ("fragment\ncolour", "lighting,\ntexture"),
              ("back buffer\n→ swap", "front buffer\non screen")]
    fig, ax = plt.subplots(figsize=(11, 2.2), layout="constrained")
    for i, (name, note) in enumerate(stages):
        ax.add_patch(plt.Rectangle((i * 1.4, 0.3), 1.1, 0.9, fc="#e8eef7", ec="#335"))
        ax.text(i * 1.4 + 0.55, 0.75, name, ha="center", va="center", fontsize=9)
        ax.text(i * 1.4 + 0.55, 0.05, note, ha="center", va="center", fontsize=7.5, color="#555")
        if i:
            ax.annotate("", (i * 1.4, 0.75), (i * 1.4 - 0.3, 0.75),
                        arrowprops=dict(arrowstyle="->", color="#335"))
    ax.set_xlim(-0.1, len(stages) * 1.4 - 0.2)
    ax.set_ylim(-0.3, 1.3)
    ax.axis("off")
    return ax
