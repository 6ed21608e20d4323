"""Chapter 4: the same lit scene in VTK (through OpenGL) and in toon3d, and
the chapter's lighting figures.

- :func:`vtk_lights`, :func:`vtk_render`: toon3d's :class:`~toon3d.shade.Lights`
  and :class:`~toon3d.shade.Material` as VTK lights and actor properties, and
  the frame VTK draws of a mesh with them (flat or Phong shaded, or
  unlit vertex colours, optionally textured).
- :func:`show_row`, :func:`cosine_law`, :func:`highlight_lobes`,
  :func:`normals_under_scale`: matplotlib figures.

VTK's lighting (its OpenGL2 fragment shaders, read back from VTK 9.7): the
ambient term is the property's ambient colour with no light involved, so
toon3d's ``lights.ambient * material.ambient`` becomes that colour; lights
contribute ``colour * intensity``; highlights are Phong's ``r.v`` with a
local viewer; spot cones are hard-edged with ``cos^exponent`` inside;
textures multiply the lit colour. VTK lights every fragment for both its
"Gouraud" and "Phong" settings, so toon3d's Gouraud images are compared
with VTK interpolating toon3d's vertex colours unlit.
"""

from __future__ import annotations

import math

import numpy as np

from toon3d.view.opengl import plotter, polydata, screenshot


def _light_colour(colour):
    c = np.asarray(colour, dtype=float)
    scale = float(c.max()) if c.max() > 1 else 1.0
    return tuple(c / scale) if scale > 0 else (0.0, 0.0, 0.0), scale


def vtk_lights(lights):
    """``pyvista.Light`` objects (scene lights, world coordinates) for every
    light of ``lights`` (a :class:`toon3d.shade.Lights`)."""
    import pyvista as pv

    out = []
    pos = np.asarray(lights.position, dtype=float)
    for i in range(pos.shape[0]):
        colour, intensity = _light_colour(np.asarray(lights.colour)[i])
        xyz, w = pos[i, :3], pos[i, 3]
        if w == 0:
            light = pv.Light(position=tuple(xyz), focal_point=(0.0, 0.0, 0.0),
                             light_type="scene light", positional=False)
        else:
            p = xyz / w
            cutoff = float(np.asarray(lights.spot_cutoff)[i])
            spot = cutoff < math.pi / 2
            axis = np.asarray(lights.spot_direction, dtype=float)[i] if spot else np.array([0, 0, -1.0])
            light = pv.Light(position=tuple(p), focal_point=tuple(p + axis),
                             light_type="scene light", positional=True,
                             cone_angle=math.degrees(cutoff) if spot else 180.0,
                             exponent=float(np.asarray(lights.spot_exponent)[i]),
                             attenuation_values=tuple(np.asarray(lights.attenuation, float)[i]))
        # vtkLight's own setters: pyvista's colour properties round to 8 bits.
        light.SetDiffuseColor(*colour)
        light.SetSpecularColor(*colour)
        light.SetIntensity(intensity)
        out.append(light)
    return out


def _property(actor, material, lights):
    prop = actor.GetProperty()
    ambient = np.asarray(material.emission, float) + np.asarray(lights.ambient, float) * np.asarray(
        material.ambient, float)
    # vtkProperty's own setters, in double precision (pyvista's round to 8 bits).
    prop.SetAmbient(1.0)
    prop.SetAmbientColor(*ambient)
    prop.SetDiffuse(1.0)
    prop.SetDiffuseColor(*np.asarray(material.diffuse, float))
    prop.SetSpecular(1.0)
    prop.SetSpecularColor(*np.asarray(material.specular, float))
    prop.SetSpecularPower(float(material.shininess))


def vtk_render(cam, points, faces, *, lights=None, material=None, mode="phong", normals=None,
               vertex_colours=None, uv=None, texture=None, texture_filter="bilinear",
               background=(1.0, 1.0, 1.0), cull_backfaces=True):
    """The frame VTK draws of a triangle mesh, as ``(H, W, 3)`` floats.

    Args:
      cam: a :class:`toon3d.shade.Camera`. points ``(V, 3)``, faces ``(F, 3)``.
      lights, material: toon3d's; omitted with ``vertex_colours``.
      mode: ``"flat"`` or ``"phong"`` (VTK lights per fragment), or
        ``"unlit"``: ``vertex_colours`` ``(V, 3)`` interpolated with no
        lighting (how toon3d's Gouraud colours are checked).
      normals: ``(V, 3)`` vertex normals for ``"phong"``, or ``"vtk"`` for the
        smooth normals VTK computes from the mesh (without either, VTK lights
        with face normals).
      uv: ``(V, 2)`` and ``texture`` ``(h, w, 3)`` floats: the texel multiplies
        the colour, sampled ``"nearest"`` or ``"bilinear"``.
    """
    import pyvista as pv

    p = plotter(cam, off_screen=True, background=background)
    mesh = polydata(points, faces)
    kw = dict(culling="back" if cull_backfaces else None)
    if mode == "unlit":
        mesh.point_data["colour"] = np.round(np.clip(vertex_colours, 0, 1) * 255).astype(np.uint8)
        actor = p.add_mesh(mesh, scalars="colour", rgb=True, lighting=False, **kw)
        actor.prop.ambient, actor.prop.diffuse = 0.0, 1.0
    else:
        if isinstance(normals, str) and normals == "vtk":
            # VTK's own smooth normals, from the mesh alone (vtkPolyDataNormals).
            mesh = mesh.compute_normals(cell_normals=False, point_normals=True,
                                        split_vertices=False, consistent_normals=False)
        elif normals is not None:
            mesh.point_data["Normals"] = np.asarray(normals, dtype=float)
            mesh.point_data.active_normals_name = "Normals"
        for light in vtk_lights(lights):
            p.add_light(light)
        colour = tuple(np.asarray(material.diffuse, float)) if np.ndim(material.diffuse) == 1 else None
        if colour is None:
            raise ValueError("vtk_render: per-vertex diffuse colours need mode='unlit'")
        actor = p.add_mesh(mesh, color=colour, **kw)
        _property(actor, material, lights)
        actor.prop.interpolation = "flat" if mode == "flat" else "phong"
    if texture is not None:
        mesh.active_texture_coordinates = np.asarray(uv, dtype=float)
        tex = pv.Texture(np.round(np.clip(np.asarray(texture), 0, 1) * 255).astype(np.uint8))
        tex.interpolate = texture_filter == "bilinear"
        tex.repeat = True
        actor.texture = tex
    image = screenshot(p)
    p.close()
    return image


# ---------------------------------------------------------------- scenes


def floor(size=4.0, cells=8, y=-1.0):
    """A square floor of ``cells`` x ``cells`` quads (two triangles each) at
    height ``y``, facing up: ``(points, faces, uv)``."""
    t = np.linspace(-size / 2, size / 2, cells + 1)
    x, z = np.meshgrid(t, t, indexing="xy")
    points = np.stack([x.ravel(), np.full(x.size, y), z.ravel()], axis=-1)
    uv = np.stack([(x.ravel() + size / 2) / size, (size / 2 - z.ravel()) / size], axis=-1)
    k = cells + 1
    faces = []
    for r in range(cells):
        for c in range(cells):
            a, b, d, e = r * k + c, r * k + c + 1, (r + 1) * k + c, (r + 1) * k + c + 1
            faces += [[a, d, e], [a, e, b]]            # counter-clockwise seen from above
    return points, np.array(faces), uv


def sphere_on_floor(segments=24, rings=16, cells=8):
    """The chapter's test scene: a unit sphere (toon3d.mesh.uv_sphere, its
    exact normals) resting on a floor: ``dict(points, faces, normals, uv)``
    with uv defined on the floor (0 on the sphere)."""
    from toon3d import mesh

    ball = mesh.uv_sphere(segments, rings)
    bp = np.asarray(ball.points, dtype=float)
    bf = np.asarray(ball.triangles())
    fp, ff, fuv = floor(cells=cells)
    points = np.concatenate([bp, fp])
    faces = np.concatenate([bf, ff + len(bp)])
    normals = np.concatenate([bp / np.linalg.norm(bp, axis=-1, keepdims=True),
                              np.tile([0.0, 1.0, 0.0], (len(fp), 1))])
    uv = np.concatenate([np.zeros((len(bp), 2)), fuv])
    return dict(points=points, faces=faces, normals=normals, uv=uv)


# ---------------------------------------------------------------- figures


def show_row(images, titles=None, *, size=2.6, notes=None):
    """Images side by side, each titled (and optionally annotated below)."""
    import matplotlib.pyplot as plt

    images = list(images)
    fig, axes = plt.subplots(1, len(images), figsize=(size * len(images), size * 1.05),
                             layout="constrained", squeeze=False)
    for k, (ax, im) in enumerate(zip(axes[0], images)):
        ax.imshow(np.clip(np.asarray(im), 0, 1), interpolation="nearest")
        ax.set_title(titles[k] if titles else "", fontsize=9)
        if notes:
            ax.set_xlabel(notes[k], fontsize=8)
        ax.set_xticks([]), ax.set_yticks([])
    return axes[0]


def show_grid(rows, titles=None, *, row_labels=None, notes=None, size=2.4):
    """A grid of images: ``rows`` is a list of rows (lists of images);
    ``titles`` for the columns, ``row_labels`` down the left, ``notes`` (a
    list of rows of strings) under each image."""
    import matplotlib.pyplot as plt

    n_rows, n_cols = len(rows), max(len(r) for r in rows)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(size * n_cols, size * n_rows * 0.95),
                             layout="constrained", squeeze=False)
    for i, row in enumerate(rows):
        for j, im in enumerate(row):
            ax = axes[i, j]
            ax.imshow(np.clip(np.asarray(im), 0, 1), interpolation="nearest")
            ax.set_xticks([]), ax.set_yticks([])
            if i == 0 and titles:
                ax.set_title(titles[j], fontsize=9)
            if j == 0 and row_labels:
                ax.set_ylabel(row_labels[i], fontsize=9)
            if notes and notes[i] and notes[i][j]:
                ax.set_xlabel(notes[i][j], fontsize=8)
    return axes


def cosine_law(angles_degrees, measured, *, title="Lambert: diffuse light against the angle"):
    """The diffuse intensity toon3d computes at each angle between normal and
    light, over ``max(0, cos)``."""
    import matplotlib.pyplot as plt

    a = np.linspace(-180, 180, 361)
    fig, ax = plt.subplots(figsize=(5.5, 3), layout="constrained")
    ax.plot(a, np.maximum(0, np.cos(np.radians(a))), "--", c="grey", label="max(0, cos θ)")
    ax.plot(angles_degrees, measured, "o", ms=4, label="toon3d.shade.lambert")
    ax.set(xlabel="angle between normal and light (degrees)", ylabel="intensity", title=title)
    ax.legend(fontsize=8)
    return ax


def highlight_lobes(angles_degrees, curves, labels, *, title="highlights across a surface"):
    """Specular intensity against the viewing angle for several models or
    shininesses (``curves`` a list of arrays)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3), layout="constrained")
    for c, label in zip(curves, labels):
        ax.plot(angles_degrees, c, label=label)
    ax.set(xlabel="angle of the eye from the mirror direction (degrees)", ylabel="specular",
           title=title)
    ax.legend(fontsize=8)
    return ax


def normals_under_scale(points, tangents, right, wrong, *, title=None):
    """A 2D cross-section: a stretched curve with normals carried correctly
    (inverse transpose, green) and naively (by M, red), and their angle to
    the true perpendicular."""
    import matplotlib.pyplot as plt

    points, right, wrong = (np.asarray(x)[:, :2] for x in (points, right, wrong))
    t = np.asarray(tangents)[:, :2]
    fig, ax = plt.subplots(figsize=(6, 3.6), layout="constrained")
    ax.plot(*np.vstack([points, points[:1]]).T, c="k", lw=1)
    arrow = 0.35 * np.ptp(points, axis=0).max() / 4
    ax.quiver(*points.T, *(arrow * right).T, color="seagreen", angles="xy", scale_units="xy",
              scale=1, width=0.004, label="(M⁻¹)ᵀ n: perpendicular")
    ax.quiver(*points.T, *(arrow * wrong).T, color="crimson", angles="xy", scale_units="xy",
              scale=1, width=0.004, label="M n: tilted")
    lo, hi = points.min(0) - 1.3 * arrow, points.max(0) + 1.3 * arrow
    ax.set_xlim(lo[0], hi[0]), ax.set_ylim(lo[1], hi[1])
    cos_wrong = np.abs(np.sum(wrong * t, -1)) / np.linalg.norm(t, axis=-1)
    ax.set_aspect("equal")
    ax.set_title(title or f"M n is off the perpendicular by up to "
                 f"{np.degrees(np.arcsin(np.clip(cos_wrong, 0, 1))).max():.1f}°", fontsize=10)
    ax.legend(fontsize=8, loc="center")
    ax.set_xticks([]), ax.set_yticks([])
    return ax
