"""3D views with pyvista: meshes, their normals, axes and pinned cameras.

Every helper returns what ``Plotter.show()`` returns, so a notebook cell ends
with one call and shows one picture (static PNG or interactive widget, see
:mod:`toon3d.view.backend`).
"""

from __future__ import annotations

import numpy as np

#: A camera for small objects near the origin, looking down -z from +z and a
#: little above: ``(position, focal point, view up)``.
FRONT = ((0.8, 1.6, 5.0), (0.0, 0.6, 0.0), (0.0, 1.0, 0.0))


def polydata(points, faces):
    """A ``pyvista.PolyData`` of a triangle (or quad) mesh.

    Args:
      points: ``(N, 3)``. faces: ``(F, k)`` vertex indices, all faces of one size k.
    """
    import pyvista as pv

    points = np.asarray(points, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    cells = np.hstack([np.full((len(faces), 1), faces.shape[1]), faces]).ravel()
    return pv.PolyData(points, cells)


def plotter(window_size=(480, 360), camera=FRONT):
    """A pyvista Plotter with toon3d's defaults: white background, pinned camera."""
    import pyvista as pv

    p = pv.Plotter(window_size=list(window_size))
    p.set_background("white")
    p.camera_position = list(camera)
    return p


def add_normals(p, points, faces, normals, scale=0.6, color="crimson"):
    """Draw one arrow per face, from its centroid along its normal."""
    import pyvista as pv

    centroids = np.asarray(points, dtype=float)[np.asarray(faces)].mean(axis=1)
    cloud = pv.PolyData(centroids)
    cloud["normal"] = np.asarray(normals, dtype=float)
    arrows = cloud.glyph(orient="normal", scale=False, factor=scale, geom=pv.Arrow())
    p.add_mesh(arrows, color=color)


def add_labels(p, points, labels, color="black"):
    """Label points (e.g. the vertices A-D of the book's tetrahedron)."""
    p.add_point_labels(np.asarray(points, dtype=float), list(labels), font_size=18,
                       text_color=color, point_color=color, point_size=8,
                       shape_opacity=0.0, always_visible=True)


def show_mesh(points, faces, *, normals=None, labels=None, face_colors=None,
              opacity=1.0, camera=FRONT, window_size=(480, 360), edges=True):
    """Show a mesh with optional per-face normals (arrows), vertex labels and
    per-face colours (``(F, 3)`` floats in [0, 1])."""
    p = plotter(window_size, camera)
    mesh = polydata(points, faces)
    kwargs = dict(show_edges=edges, opacity=opacity, line_width=2)
    if face_colors is not None:
        mesh.cell_data["colour"] = (np.asarray(face_colors) * 255).astype(np.uint8)
        p.add_mesh(mesh, scalars="colour", rgb=True, **kwargs)
    else:
        p.add_mesh(mesh, color="lightsteelblue", **kwargs)
    if normals is not None:
        add_normals(p, points, faces, normals)
    if labels is not None:
        add_labels(p, points, labels)
    p.add_axes()
    return p.show()


def room(boxes, *, size=(16.0, 10.0, 14.0), box_size=2.0, labels=None, camera=None,
         window_size=(560, 400)):
    """The book's simple room (p. 1): a floor and two walls meeting at the
    origin, axes along their edges, and cubes of side ``box_size`` resting at
    each position of ``boxes`` (``(K, 3)``, in the book's 10 cm units)."""
    import pyvista as pv

    sx, sy, sz = size
    camera = camera or ((34.0, 20.0, 40.0), (6.0, 2.0, 6.0), (0.0, 1.0, 0.0))
    p = plotter(window_size, camera)
    p.add_mesh(pv.Plane(center=(sx / 2, 0, sz / 2), direction=(0, 1, 0), i_size=sz, j_size=sx),
               color="wheat", opacity=0.6)
    p.add_mesh(pv.Plane(center=(sx / 2, sy / 2, 0), direction=(0, 0, 1), i_size=sx, j_size=sy),
               color="lightgrey", opacity=0.5)
    p.add_mesh(pv.Plane(center=(0, sy / 2, sz / 2), direction=(1, 0, 0), i_size=sz, j_size=sy),
               color="gainsboro", opacity=0.5)
    for axis, colour in zip(np.eye(3), ("red", "green", "blue")):
        p.add_mesh(pv.Arrow(start=(0, 0, 0), direction=axis, scale=max(size) * 0.8, tip_length=0.05,
                            shaft_radius=0.004, tip_radius=0.012), color=colour)
    palette = ["steelblue", "darkorange", "seagreen", "purple"]
    for i, b in enumerate(np.atleast_2d(np.asarray(boxes, dtype=float))):
        centre = b + np.array([box_size / 2, box_size / 2, box_size / 2])
        p.add_mesh(pv.Cube(center=centre, x_length=box_size, y_length=box_size, z_length=box_size),
                   color=palette[i % len(palette)], show_edges=True)
        if labels is not None:
            add_labels(p, [b + np.array([0, box_size * 1.6, 0])], [labels[i]])
    p.add_point_labels([[max(size) * 0.82, 0, 0], [0, max(size) * 0.82, 0], [0, 0, max(size) * 0.82]],
                       ["x", "y", "z"], font_size=20, shape_opacity=0.0, point_size=1,
                       always_visible=True)
    return p.show()


def turntable(points, faces, frames, *, keep=None, titles=None, camera=FRONT,
              window_size=(900, 260)):
    """A row of views of one mesh: ``frames`` is a list of ``(N, 3)`` point
    arrays (the mesh moved), ``keep`` an optional list of boolean ``(F,)``
    masks choosing the faces drawn in each frame (e.g. only front faces)."""
    import pyvista as pv

    p = pv.Plotter(shape=(1, len(frames)), window_size=list(window_size), border=False)
    p.set_background("white")
    faces = np.asarray(faces)
    for i, pts in enumerate(frames):
        p.subplot(0, i)
        chosen = faces if keep is None else faces[np.asarray(keep[i], bool)]
        if len(chosen):
            p.add_mesh(polydata(pts, chosen), color="lightsteelblue", show_edges=True, line_width=2)
        p.add_mesh(pv.PolyData(np.asarray(pts, dtype=float)), color="black", point_size=6,
                   render_points_as_spheres=True)
        if titles is not None:
            p.add_text(titles[i], font_size=10, color="black")
        p.camera_position = list(camera)
    return p.show()
