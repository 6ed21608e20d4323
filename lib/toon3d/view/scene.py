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
