"""The polygon mesh: points, triangles and quads, UVs, surfaces and vertex groups.

Book: chapter 1, "Connecting points to form triangles and quads" (p. 6) and
chapter 5, "Creating low polygon characters" (p. 78). Like the book's
Toon3D engine, a mesh keeps one list of points and one list of polygons of
three or four sides; everything else (normals, the triangles a rasteriser
draws) is derived from those two.

Layout (``N`` points, ``F`` polygons):

- ``points``: ``(N, 3)`` float positions, right-handed, y up.
- ``polygons``: ``(F, 4)`` int32 vertex indices, counter-clockwise seen from
  outside (front faces). A triangle stores ``-1`` as its fourth index.
- ``uvs``: ``(F, 4, 2)`` float texture coordinates per polygon *corner*, or
  ``None``. Per corner, not per point, because a seam (where the texture's
  u wraps from 1 back to 0) gives one point two different u values.
  Unused fourth corners of triangles hold 0.
- ``polygon_surface``: ``(F,)`` int32, the index of each polygon's surface.
- ``surfaces``: a tuple of :class:`Surface` (name, colour, texture file).
- ``groups``: ``{name: (k,) int32 point indices}``, the vertex groups a
  skinning step binds to bones (chapter 7).

A ``Mesh`` is a JAX pytree whose array fields are leaves and whose surfaces
are static, so a jitted function can take one. Functions that need the
topology's concrete values (:meth:`Mesh.triangles`) run on the host; they
say "not jittable".
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from toon3d import vec


class Surface(NamedTuple):
    """How a set of polygons looks: a name, a base colour and an optional
    texture image (a file name, resolved by the caller).

    Book: LightWave calls these surfaces (chapter 10); OBJ and glTF call them
    materials.
    """

    name: str
    colour: tuple[float, float, float] = (0.8, 0.8, 0.8)
    texture: str | None = None


DEFAULT_SURFACE = Surface("default")


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Mesh:
    """A polygon mesh of triangles and quads. See the module docstring for
    the layout of each field; build one with :func:`from_polygons`."""

    points: jax.Array
    polygons: jax.Array
    uvs: jax.Array | None = None
    polygon_surface: jax.Array | None = None
    groups: dict = dataclasses.field(default_factory=dict)
    surfaces: tuple = dataclasses.field(default=(DEFAULT_SURFACE,),
                                        metadata=dict(static=True))

    # -- sizes -------------------------------------------------------------
    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_polygons(self) -> int:
        return int(self.polygons.shape[0])

    def n_triangles(self) -> int:
        """How many triangles the mesh draws: one per triangle, two per quad
        (the number a polygon budget counts). Not jittable."""
        return int(np.sum(np.where(np.asarray(self.polygons)[:, 3] < 0, 1, 2)))

    # -- derived topology ---------------------------------------------------
    def triangles(self) -> np.ndarray:
        """``(T, 3)`` int32 triangles: each quad ``a b c d`` split into
        ``a b c`` and ``a c d`` (both counter-clockwise, like the quad).
        Not jittable (``T`` depends on the data)."""
        tri, _ = _triangulate(np.asarray(self.polygons))
        return tri

    def triangle_polygon(self) -> np.ndarray:
        """``(T,)`` the polygon each triangle of :meth:`triangles` came from."""
        _, src = _triangulate(np.asarray(self.polygons))
        return src

    def triangles_padded(self):
        """``(2F, 3)`` triangles, two per polygon, jittable: a triangle's second
        half is the degenerate ``a c c``, which has zero area, so it adds
        nothing to normals and covers no pixel."""
        return _triangles_padded(jnp.asarray(self.polygons))

    def triangle_uvs(self) -> np.ndarray:
        """``(T, 3, 2)`` the corner UVs of :meth:`triangles`. Not jittable."""
        if self.uvs is None:
            raise ValueError("this mesh has no UVs; generate them with toon3d.texture "
                             "(e.g. cylindrical_uv) and attach them with with_uvs")
        uv = np.asarray(self.uvs)
        src = self.triangle_polygon()
        quad_second = _second_half(np.asarray(self.polygons))
        corners = np.where(quad_second[:, None], [[0, 2, 3]], [[0, 1, 2]])
        return uv[src[:, None], corners]

    # -- geometry -------------------------------------------------------------
    def face_normals(self):
        """``(F, 3)`` unit polygon normals. A quad's normal is the normalised
        sum of its two triangles' area vectors, which is exact for a planar
        quad and a sensible average for a slightly bent one."""
        return _face_normals(jnp.asarray(self.points), jnp.asarray(self.polygons))

    def vertex_normals(self):
        """``(N, 3)`` area-weighted point normals (book p. 7), for smooth shading."""
        return _vertex_normals(jnp.asarray(self.points), jnp.asarray(self.polygons))

    def bounds(self):
        """``(2, 3)``: the lowest and highest corner of the bounding box."""
        p = jnp.asarray(self.points)
        return jnp.stack([p.min(axis=0), p.max(axis=0)])

    # -- edits (return a new mesh) --------------------------------------------
    def with_points(self, points) -> Mesh:
        """The same mesh with moved points (e.g. after skinning), ``(N, 3)``."""
        if tuple(np.shape(points)) != (self.n_points, 3):
            raise ValueError(f"points must have shape ({self.n_points}, 3); got {np.shape(points)}")
        return dataclasses.replace(self, points=points)

    def with_uvs(self, uvs) -> Mesh:
        """The same mesh with per-corner UVs ``(F, 4, 2)``."""
        if tuple(np.shape(uvs)) != (self.n_polygons, 4, 2):
            raise ValueError(f"uvs must have shape ({self.n_polygons}, 4, 2); got {np.shape(uvs)}")
        return dataclasses.replace(self, uvs=uvs)

    def with_surfaces(self, surfaces, polygon_surface) -> Mesh:
        """The same mesh with new surfaces and a surface index per polygon."""
        surfaces = tuple(s if isinstance(s, Surface) else Surface(*s) for s in surfaces)
        polygon_surface = np.asarray(polygon_surface, dtype=np.int32)
        if polygon_surface.shape != (self.n_polygons,):
            raise ValueError(f"polygon_surface must have shape ({self.n_polygons},); "
                             f"got {polygon_surface.shape}")
        if polygon_surface.size and not 0 <= polygon_surface.min() <= polygon_surface.max() < len(surfaces):
            raise ValueError(f"polygon_surface indexes surfaces 0..{len(surfaces) - 1}; "
                             f"got {polygon_surface.min()}..{polygon_surface.max()}")
        return dataclasses.replace(self, surfaces=surfaces, polygon_surface=polygon_surface)

    def group_mask(self, name: str) -> np.ndarray:
        """``(N,)`` bool, True for the points in vertex group ``name``."""
        if name not in self.groups:
            raise KeyError(f"no vertex group {name!r}; groups are {sorted(self.groups)}")
        mask = np.zeros(self.n_points, dtype=bool)
        mask[np.asarray(self.groups[name])] = True
        return mask

    def point_group(self, names=None) -> np.ndarray:
        """``(N,)`` int32: for each point, the index in ``names`` (default: the
        groups in insertion order) of the first group that holds it, or -1."""
        names = list(self.groups) if names is None else list(names)
        out = np.full(self.n_points, -1, dtype=np.int32)
        for i, name in reversed(list(enumerate(names))):
            out[np.asarray(self.groups[name])] = i
        return out


# Compiled once per mesh size: building a character asks for normals many
# times, and op-by-op JAX would compile every operation for every size.

def _triangles_padded(polygons):
    d = jnp.where(polygons[:, 3] < 0, polygons[:, 2], polygons[:, 3])
    second = jnp.stack([polygons[:, 0], polygons[:, 2], d], axis=-1)
    return jnp.stack([polygons[:, :3], second], axis=1).reshape(-1, 3)


@jax.jit
def _face_normals(points, polygons):
    tri = _triangles_padded(polygons)
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    area = vec.cross(b - a, c - a).reshape(-1, 2, 3).sum(axis=1)
    return vec.normalize(area)


@jax.jit
def _vertex_normals(points, polygons):
    return vec.vertex_normals(points, _triangles_padded(polygons))


def from_polygons(points, polygons, *, uvs=None, polygon_surface=None, surfaces=None,
                  groups=None) -> Mesh:
    """A checked :class:`Mesh` from points and a list of triangles and quads.

    Args:
      points: ``(N, 3)`` positions.
      polygons: an ``(F, 3)`` or ``(F, 4)`` integer array, or a list of 3- and
        4-index sequences (mixed), counter-clockwise seen from outside.
      uvs: ``(F, 4, 2)`` (or ``(F, 3, 2)`` for triangles) per-corner UVs, or None.
      polygon_surface: ``(F,)`` surface indices (default all 0).
      surfaces: a sequence of :class:`Surface` (default one grey surface).
      groups: ``{name: point indices}``.
    Raises:
      ValueError: a polygon with other than 3 or 4 sides, an index out of
        range, a repeated index, or arrays of mismatched sizes.
    Not jittable (it checks values).
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3); got {points.shape}")
    polys = _as_polygon_array(polygons)
    n = len(points)
    used = polys[polys >= 0]
    if used.size and (used.min() < 0 or used.max() >= n):
        raise ValueError(f"polygons index points 0..{n - 1}; got {used.min()}..{used.max()}")
    if np.any(polys[:, :3] < 0):
        raise ValueError("polygons need at least 3 non-negative indices; "
                         f"polygon {int(np.argmax(np.any(polys[:, :3] < 0, axis=1)))} has fewer")
    k = np.where(polys[:, 3] < 0, 3, 4)
    for f in np.flatnonzero(_has_repeats(polys)):
        raise ValueError(f"polygon {f} repeats a point: {polys[f, :k[f]].tolist()}")
    if uvs is not None:
        uvs = np.asarray(uvs, dtype=np.float64)
        if uvs.shape == (len(polys), 3, 2):
            uvs = np.concatenate([uvs, np.zeros((len(polys), 1, 2))], axis=1)
        if uvs.shape != (len(polys), 4, 2):
            raise ValueError(f"uvs must have shape ({len(polys)}, 4, 2); got {uvs.shape}")
    surfaces = (DEFAULT_SURFACE,) if surfaces is None else tuple(
        s if isinstance(s, Surface) else Surface(*s) for s in surfaces)
    if polygon_surface is None:
        polygon_surface = np.zeros(len(polys), dtype=np.int32)
    mesh = Mesh(points, polys, uvs, np.zeros(len(polys), np.int32), {}, surfaces)
    mesh = mesh.with_surfaces(surfaces, polygon_surface)
    return dataclasses.replace(mesh, groups=_check_groups(groups or {}, n))


def from_triangles(points, triangles, **kwargs) -> Mesh:
    """A :class:`Mesh` of triangles only; ``triangles`` is ``(F, 3)``."""
    triangles = np.asarray(triangles)
    if triangles.ndim != 2 or triangles.shape[1] != 3:
        raise ValueError(f"triangles must have shape (F, 3); got {triangles.shape}")
    return from_polygons(points, triangles, **kwargs)


def edges(mesh: Mesh) -> np.ndarray:
    """``(E, 2)`` the unique undirected edges, each as ``(low, high)``. Not jittable."""
    directed = _directed_edges(np.asarray(mesh.polygons))
    return np.unique(np.sort(directed, axis=1), axis=0)


def euler_characteristic(mesh: Mesh) -> int:
    """``V - E + F`` counted over the points that polygons use: 2 for a
    closed mesh shaped like a sphere, whatever its polygon count."""
    used = np.unique(np.asarray(mesh.polygons)[np.asarray(mesh.polygons) >= 0])
    return int(len(used) - len(edges(mesh)) + mesh.n_polygons)


def is_closed(mesh: Mesh) -> bool:
    """True when every edge has exactly two polygons and they run it in
    opposite directions (a watertight, consistently wound surface)."""
    directed = _directed_edges(np.asarray(mesh.polygons))
    forward = {tuple(e) for e in directed.tolist()}
    if len(forward) != len(directed):  # an edge run twice the same way: flipped neighbour
        return False
    return all((b, a) in forward for a, b in forward)


# -- helpers -----------------------------------------------------------------

def _as_polygon_array(polygons) -> np.ndarray:
    if isinstance(polygons, np.ndarray) or hasattr(polygons, "shape"):
        p = np.asarray(polygons)
        if p.ndim != 2 or p.shape[1] not in (3, 4):
            raise ValueError(f"polygons must have shape (F, 3) or (F, 4); got {p.shape}")
        if p.size and not np.issubdtype(p.dtype, np.integer):
            raise ValueError(f"polygons must be integers; got dtype {p.dtype}")
        if p.shape[1] == 3:
            p = np.concatenate([p, np.full((len(p), 1), -1)], axis=1)
        return p.astype(np.int32)
    out = np.full((len(polygons), 4), -1, dtype=np.int32)
    for i, poly in enumerate(polygons):
        if len(poly) not in (3, 4):
            raise ValueError(f"polygon {i} has {len(poly)} sides; a mesh holds triangles and quads")
        out[i, :len(poly)] = poly
    return out


def _has_repeats(polys):
    # Absent corners (-1) become distinct negative numbers so they never match.
    s = np.sort(np.where(polys < 0, -np.arange(1, 5), polys), axis=1)
    return np.any(s[:, 1:] == s[:, :-1], axis=1)


def _second_half(polys):
    _, src = _triangulate(polys)
    first = np.r_[True, src[1:] != src[:-1]]
    return ~first


def _triangulate(polys):
    quad = polys[:, 3] >= 0
    a = polys[:, [0, 1, 2]]
    b = polys[:, [0, 2, 3]]
    both = np.stack([a, b], axis=1).reshape(-1, 3)
    keep = np.stack([np.ones_like(quad), quad], axis=1).reshape(-1)
    src = np.repeat(np.arange(len(polys)), 2)[keep]
    return both[keep].astype(np.int32), src


def _directed_edges(polys):
    k = np.where(polys[:, 3] < 0, 3, 4)
    out = []
    for size in (3, 4):
        p = polys[k == size, :size]
        out.append(np.stack([p, np.roll(p, -1, axis=1)], axis=-1).reshape(-1, 2))
    return np.concatenate(out).astype(np.int64)


def _check_groups(groups, n):
    out = {}
    for name, idx in groups.items():
        idx = np.unique(np.asarray(idx, dtype=np.int32))
        if idx.size and (idx.min() < 0 or idx.max() >= n):
            raise ValueError(f"group {name!r} indexes points 0..{n - 1}; got {idx.min()}..{idx.max()}")
        out[str(name)] = idx
    return out
