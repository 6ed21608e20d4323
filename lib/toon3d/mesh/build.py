"""Box modelling: build a low-polygon mesh from a box by extruding faces,
moving points and mirroring one half.

Book: chapter 5, "Creating low polygon characters" (p. 78). A modeller
starts from a box, pulls faces out of it one at a time (each pull, an
*extrusion*, turns one face into a cap plus a ring of side quads), shapes
the result by moving points, models only one half of a symmetric body and
mirrors it. Every function here takes a :class:`~toon3d.mesh.Mesh` and
returns a new one; they run on the host in NumPy (not jittable: every step
changes the number of points).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from toon3d.mesh.polymesh import Mesh, Surface, from_polygons

#: The 6 quads of :func:`box`, counter-clockwise seen from outside. Corner
#: ``i`` of the box has x = bit 0, y = bit 1, z = bit 2 of ``i``.
BOX_QUADS = np.array([
    [0, 4, 6, 2],  # -x
    [1, 3, 7, 5],  # +x
    [0, 1, 5, 4],  # -y
    [2, 6, 7, 3],  # +y
    [0, 2, 3, 1],  # -z
    [4, 5, 7, 6],  # +z
], dtype=np.int32)

#: The outward normal of each quad of :func:`box`, in the order of BOX_QUADS.
BOX_FACE_AXES = ("-x", "+x", "-y", "+y", "-z", "+z")


def box(size=(1.0, 1.0, 1.0), center=(0.0, 0.0, 0.0), *, group: str | None = None,
        surface: Surface | None = None) -> Mesh:
    """An axis-aligned box: 8 points and 6 quads facing outwards.

    Args:
      size: ``(3,)`` edge lengths along x, y, z. center: ``(3,)``.
      group: put all 8 points in this vertex group.
      surface: the box's surface (default grey).
    Returns:
      A mesh whose polygon ``i`` faces ``BOX_FACE_AXES[i]``.
    """
    size, center = np.asarray(size, float), np.asarray(center, float)
    if size.shape != (3,) or np.any(size <= 0):
        raise ValueError(f"size must be 3 positive lengths; got {size}")
    bits = (np.arange(8)[:, None] >> np.arange(3)) & 1
    points = center + (bits - 0.5) * size
    groups = {group: np.arange(8)} if group else {}
    return from_polygons(points, BOX_QUADS, surfaces=[surface] if surface else None,
                         groups=groups)


def extrude(mesh: Mesh, polygon: int, offset=(0.0, 0.0, 0.0), scale=1.0, *,
            group: str | None = None, pivot=None) -> tuple[Mesh, int, np.ndarray]:
    """Pull one polygon out of the mesh.

    The polygon's corners are copied, scaled about ``pivot`` (default their
    centroid; a scalar or per-axis ``(3,)`` factor, in world axes) and moved
    by ``offset``;
    the polygon is re-attached to the copies (it becomes the *cap*) and each
    of its edges gets a side quad joining old corners to new ones, wound so
    that the sides face outwards too.

    Args:
      mesh: the mesh. polygon: the index of the polygon to extrude.
      offset: ``(3,)`` how far to move the cap.
      scale: scalar or ``(3,)``, the cap's size relative to the polygon.
      group: a vertex group for the new points (added to, or created).
      pivot: ``(3,)`` the fixed point of the scaling. On a half model, a
        pivot on the mirror plane keeps the cut edge on the plane.
    Returns:
      ``(mesh, cap, sides)``: the new mesh, the cap's polygon index (the
      same as ``polygon``), and the indices of the new side quads, one per
      edge of the polygon in its corner order.
    """
    polys = np.asarray(mesh.polygons)
    if not 0 <= polygon < len(polys):
        raise IndexError(f"polygon {polygon} out of range 0..{len(polys) - 1}")
    corners = polys[polygon][polys[polygon] >= 0]
    points = np.asarray(mesh.points, dtype=float)
    old = points[corners]
    pivot = old.mean(axis=0) if pivot is None else np.asarray(pivot, float)
    new = pivot + np.asarray(scale, float) * (old - pivot) + np.asarray(offset, float)
    n0, k = len(points), len(corners)
    fresh = n0 + np.arange(k)
    polys = polys.copy()
    polys[polygon, :k] = fresh
    sides = np.full((k, 4), -1, dtype=np.int32)
    for i in range(k):
        j = (i + 1) % k
        sides[i] = [corners[i], corners[j], fresh[j], fresh[i]]
    surface = np.asarray(mesh.polygon_surface)
    out = dataclasses.replace(
        mesh, points=np.concatenate([points, new]), polygons=np.concatenate([polys, sides]),
        polygon_surface=np.concatenate([surface, np.full(k, surface[polygon], np.int32)]),
        uvs=None, groups=_add_to_group(mesh.groups, group, fresh))
    return out, polygon, len(polys) + np.arange(k)


def move_points(mesh: Mesh, indices, offset=(0.0, 0.0, 0.0), scale=1.0, center=None) -> Mesh:
    """Move some points: scale them about ``center`` (default their centroid),
    then translate by ``offset``."""
    idx = np.asarray(indices, dtype=np.int64)
    points = np.asarray(mesh.points, dtype=float).copy()
    c = points[idx].mean(axis=0) if center is None else np.asarray(center, float)
    points[idx] = c + np.asarray(scale, float) * (points[idx] - c) + np.asarray(offset, float)
    return dataclasses.replace(mesh, points=points)


def polygon_points(mesh: Mesh, polygon: int) -> np.ndarray:
    """The point indices of one polygon (3 or 4)."""
    p = np.asarray(mesh.polygons)[polygon]
    return p[p >= 0]


def facing(mesh: Mesh, polygons, direction) -> int:
    """Of the given polygons, the one whose normal points most along
    ``direction`` (e.g. the front side quad of an extrusion)."""
    polygons = np.asarray(polygons)
    normals = np.asarray(mesh.face_normals())[polygons]
    return int(polygons[np.argmax(normals @ np.asarray(direction, float))])


def mirror(mesh: Mesh, axis: int = 0, *, rename=None, tol: float = 1e-9) -> Mesh:
    """Join a half model to its mirror image across the plane ``x = 0``
    (``axis=0``; 1 and 2 mirror across y = 0 and z = 0).

    Polygons lying in the plane (the cut face of the half) are removed,
    points on the plane are shared by both halves (so the result is one
    seamless mesh), and the mirrored polygons have their corner order
    reversed: a reflection turns counter-clockwise into clockwise, and the
    reversal turns it back so the copy still faces outwards.

    Args:
      mesh: one half, with its cut on the plane.
      axis: 0, 1 or 2.
      rename: maps a group name to its mirrored name (e.g. ``"arm_l"`` to
        ``"arm_r"``); a group whose name maps to itself gets both halves.
        Default: identity.
      tol: how close to the plane a point must be to count as on it.
    """
    rename = rename or (lambda name: name)
    points = np.asarray(mesh.points, dtype=float)
    polys = np.asarray(mesh.polygons)
    on_plane = np.abs(points[:, axis]) <= tol
    valid = polys >= 0
    in_plane = np.all(np.where(valid, on_plane[np.maximum(polys, 0)], True), axis=1)
    keep = polys[~in_plane]
    n = len(points)
    # The mirror of point i is itself on the plane, else a new point.
    off = ~on_plane
    image = np.arange(n)
    image[off] = n + np.arange(int(off.sum()))
    mirrored = points[off].copy()
    mirrored[:, axis] *= -1
    mpolys = np.where(keep >= 0, image[np.maximum(keep, 0)], -1)
    k = np.where(keep[:, 3] < 0, 3, 4)
    # Reverse the corner order, keeping corner 0: a b c d -> a d c b; a b c -> a c b.
    rev4 = mpolys[:, [0, 3, 2, 1]]
    rev3 = np.concatenate([mpolys[:, [0, 2, 1]], np.full((len(mpolys), 1), -1)], axis=1)
    mpolys = np.where((k == 4)[:, None], rev4, rev3)
    surface = np.asarray(mesh.polygon_surface)[~in_plane]
    groups = {}
    for name, idx in mesh.groups.items():
        groups = _add_to_group(groups, name, idx)
        groups = _add_to_group(groups, rename(name), image[np.asarray(idx)])
    return from_polygons(np.concatenate([points, mirrored]), np.concatenate([keep, mpolys]),
                         polygon_surface=np.concatenate([surface, surface]),
                         surfaces=mesh.surfaces, groups=groups)


def merge(*meshes: Mesh) -> Mesh:
    """One mesh holding several: points and polygons appended, surfaces
    concatenated, groups of the same name joined."""
    points, polys, surf, surfaces, groups, base = [], [], [], [], {}, 0
    for m in meshes:
        p = np.asarray(m.polygons)
        points.append(np.asarray(m.points, float))
        polys.append(np.where(p >= 0, p + base, -1))
        surf.append(np.asarray(m.polygon_surface) + len(surfaces))
        surfaces.extend(m.surfaces)
        for name, idx in m.groups.items():
            groups = _add_to_group(groups, name, np.asarray(idx) + base)
        base += m.n_points
    return from_polygons(np.concatenate(points), np.concatenate(polys),
                         polygon_surface=np.concatenate(surf), surfaces=surfaces, groups=groups)


def _add_to_group(groups, name, indices):
    groups = dict(groups)
    if name:
        old = np.asarray(groups.get(name, np.zeros(0, np.int32)))
        groups[name] = np.unique(np.concatenate([old, np.asarray(indices)])).astype(np.int32)
    return groups


def cylinder(segments: int = 12, rows: int = 1, *, radius: float = 1.0, height: float = 2.0,
             caps: bool = True, phase: float | None = None) -> Mesh:
    """A cylinder round the y axis, centred on the origin: ``segments`` columns
    of quads in ``rows`` bands, closed by two polygon fans of triangles.

    ``phase`` turns the columns (default half a column, so that no column
    edge lies exactly on the texture seam behind, at -z).
    """
    if segments < 3 or rows < 1:
        raise ValueError(f"a cylinder needs segments >= 3 and rows >= 1; got {segments}, {rows}")
    phase = np.pi / segments if phase is None else phase
    ang = phase + 2 * np.pi * np.arange(segments) / segments
    ys = np.linspace(-height / 2, height / 2, rows + 1)
    pts = [[radius * np.sin(a), y, radius * np.cos(a)] for y in ys for a in ang]
    n = segments
    polys = [[r * n + i, r * n + (i + 1) % n, (r + 1) * n + (i + 1) % n, (r + 1) * n + i]
             for r in range(rows) for i in range(n)]
    if caps:
        bottom, top = len(pts), len(pts) + 1
        pts += [[0.0, -height / 2, 0.0], [0.0, height / 2, 0.0]]
        polys += [[bottom, (i + 1) % n, i] for i in range(n)]
        polys += [[rows * n + i, rows * n + (i + 1) % n, top] for i in range(n)]
    return from_polygons(np.array(pts), polys)


def uv_sphere(segments: int = 16, rings: int = 8, *, radius: float = 1.0,
              phase: float | None = None) -> Mesh:
    """A latitude-longitude sphere: quads between ``rings - 1`` rings of
    ``segments`` points, triangle fans into the two poles (points exactly on
    the y axis). ``phase`` as for :func:`cylinder`."""
    if segments < 3 or rings < 2:
        raise ValueError(f"a sphere needs segments >= 3 and rings >= 2; got {segments}, {rings}")
    phase = np.pi / segments if phase is None else phase
    ang = phase + 2 * np.pi * np.arange(segments) / segments
    lats = np.pi * (np.arange(1, rings) / rings - 0.5)
    n = segments
    pts = [[0.0, -radius, 0.0]]
    pts += [[radius * np.cos(t) * np.sin(a), radius * np.sin(t), radius * np.cos(t) * np.cos(a)]
            for t in lats for a in ang]
    pts.append([0.0, radius, 0.0])
    top = len(pts) - 1
    polys = [[0, 1 + (i + 1) % n, 1 + i] for i in range(n)]
    polys += [[1 + r * n + i, 1 + r * n + (i + 1) % n, 1 + (r + 1) * n + (i + 1) % n,
               1 + (r + 1) * n + i] for r in range(rings - 2) for i in range(n)]
    last = 1 + (rings - 2) * n
    polys += [[last + i, last + (i + 1) % n, top] for i in range(n)]
    return from_polygons(np.array(pts), polys)
