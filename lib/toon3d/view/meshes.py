"""Figures for chapters 5 and 6: box-modelling steps, the character with its
parts and skeleton, polygon budgets, and textured meshes.

Each helper is one line in a notebook and returns what pyvista's
``Plotter.show()`` returns (a static PNG headless, a widget in Jupyter) or a
matplotlib ``Axes``.
"""

from __future__ import annotations

import numpy as np

from toon3d.view.scene import plotter

#: A camera for the standing character, a little to its left and above.
CHARACTER = ((1.6, 1.5, 3.6), (0.0, 0.9, 0.0), (0.0, 1.0, 0.0))
#: The same, seen from behind (where the texture seams are).
CHARACTER_BACK = ((-1.6, 1.5, -3.6), (0.0, 0.9, 0.0), (0.0, 1.0, 0.0))


def _finish(p):
    """Show a finished plotter (a PNG headless, a widget in Jupyter); tests
    replace this to take a screenshot instead."""
    return p.show()


def _palette(n):
    import matplotlib

    cmap = matplotlib.colormaps["tab20"]
    return np.array([cmap(i % 20)[:3] for i in range(n)])


def polydata(mesh, *, triangulate=False):
    """A ``pyvista.PolyData`` of a toon3d mesh (quads kept unless ``triangulate``)."""
    import pyvista as pv

    pts = np.asarray(mesh.points, dtype=float)
    if triangulate:
        tri = mesh.triangles()
        return pv.PolyData(pts, np.hstack([np.full((len(tri), 1), 3), tri]).ravel())
    polys = np.asarray(mesh.polygons)
    k = np.where(polys[:, 3] < 0, 3, 4)
    cells = np.concatenate([np.r_[n, p[:n]] for n, p in zip(k, polys)]) if len(polys) else []
    return pv.PolyData(pts, np.asarray(cells, dtype=np.int64))


def _add_mesh(p, mesh, face_colours=None, *, edges=True, opacity=1.0):
    poly = polydata(mesh)
    if face_colours is None:
        face_colours = np.array([s.colour for s in mesh.surfaces])[np.asarray(mesh.polygon_surface)]
    poly.cell_data["colour"] = (np.clip(face_colours, 0, 1) * 255).astype(np.uint8)
    p.add_mesh(poly, scalars="colour", rgb=True, show_edges=edges, edge_color="#333333",
               line_width=1, opacity=opacity)


def show_steps(steps, *, columns=5, camera=CHARACTER, size=220, zoom=1.0):
    """The box-modelling steps side by side, each captioned."""
    import pyvista as pv

    rows = -(-len(steps) // columns)
    p = pv.Plotter(shape=(rows, columns), window_size=[size * columns, int(size * 1.3) * rows],
                   border=False)
    p.set_background("white")
    for k, (what, mesh) in enumerate(steps):
        p.subplot(k // columns, k % columns)
        _add_mesh(p, mesh)
        # Pixel coordinates keep the caption small (VTK scales edge-anchored text).
        p.add_text(f"{k + 1}. {what}", font_size=6, color="black",
                   position=(6, int(size * 1.3) - 22))
        p.camera_position = list(camera)
        p.camera.zoom(zoom)
    return _finish(p)


def show_character(character, *, colour_by="part", skeleton=True, labels=False,
                   camera=CHARACTER, window_size=(480, 520), opacity=None):
    """The character coloured by part (or by surface), with its joints and bones."""
    import pyvista as pv

    m = character.mesh
    p = plotter(window_size, camera)
    colours = None
    if colour_by == "part":
        colours = _palette(len(character.parts))[character.polygon_part]
    _add_mesh(p, m, colours, opacity=opacity if opacity is not None else (0.35 if skeleton else 1.0))
    if skeleton:
        names = list(character.joints)
        j = character.joint_array(names)
        lines = [[2, names.index(c), names.index(par)] for c, par in character.joint_parents.items()
                 if par is not None]
        bones = pv.PolyData(j, lines=np.asarray(lines).ravel())
        p.add_mesh(bones, color="black", line_width=4)
        p.add_points(j, color="crimson", point_size=10, render_points_as_spheres=True)
        if labels:
            p.add_point_labels(j, names, font_size=10, shape_opacity=0.0, show_points=False)
    return _finish(p)


def show_textured(mesh, image, *, camera=CHARACTER, window_size=(480, 520), smooth=True,
                  lighting=True):
    """A mesh with per-corner UVs and its texture (uint8 or float image).

    VTK keeps one texture coordinate per point, so every triangle corner
    gets its own point here (that is what splitting at seams means).
    """
    import pyvista as pv

    if mesh.uvs is None:
        raise ValueError("the mesh has no UVs; attach some with mesh.with_uvs(...)")
    tri = mesh.triangles()
    pts = np.asarray(mesh.points, dtype=float)[tri.reshape(-1)]
    uv = mesh.triangle_uvs().reshape(-1, 2)
    cells = np.hstack([np.full((len(tri), 1), 3), np.arange(3 * len(tri)).reshape(-1, 3)])
    poly = pv.PolyData(pts, cells.ravel())
    poly.active_texture_coordinates = np.asarray(uv, dtype=np.float32)
    if smooth:
        poly.point_data["Normals"] = np.asarray(mesh.vertex_normals(), dtype=np.float32)[tri.reshape(-1)]
        poly.point_data.active_normals_name = "Normals"
    image = np.asarray(image)
    if image.dtype != np.uint8:
        image = (np.clip(image, 0, 1) * 255).astype(np.uint8)
    if image.ndim == 2:
        image = np.repeat(image[..., None], 3, axis=2)
    # pyvista turns the image's top row into v = 1 itself, as toon3d's uvs expect.
    tex = pv.Texture(np.ascontiguousarray(image))
    tex.repeat = True
    p = plotter(window_size, camera)
    p.add_mesh(poly, texture=tex, smooth_shading=smooth, lighting=lighting)
    return _finish(p)


def budget_chart(character, ax=None):
    """Triangles per part: where the polygon budget goes."""
    import matplotlib.pyplot as plt

    m = character.mesh
    tri_part = character.polygon_part[m.triangle_polygon()]
    counts = np.bincount(tri_part, minlength=len(character.parts))
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3), layout="constrained")
    ax.bar(range(len(counts)), counts, color=_palette(len(counts)))
    ax.set_xticks(range(len(counts)), character.parts, rotation=60, ha="right", fontsize=8)
    ax.set(ylabel="triangles", title=f"{m.n_triangles()} triangles in all")
    ax.grid(axis="y", alpha=0.3)
    return ax
