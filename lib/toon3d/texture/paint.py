"""Textures made in code, and the chapter 6 character's texture atlas.

Book: chapter 6 textures the character. A real one would be painted by an
artist in the uv layout the modeller unwrapped; here the layout is made by
projection (a cylinder round every body part's bone, each part in its own
tile of one atlas image) and the "painting" is procedural, so the notebook
needs no image files it may not redistribute.
"""

from __future__ import annotations

from functools import partial

import jax
import numpy as np

from toon3d.texture import uv as tuv

#: The atlas grid: 17 parts in 5 x 4 tiles.
COLUMNS, ROWS = 5, 4


def checker(size: int = 256, squares: int = 8, colours=((0.95, 0.95, 0.95), (0.15, 0.3, 0.6))):
    """A checkerboard ``(size, size, 3)`` float image with an arrow-free
    orientation mark: the bottom-left square is red, so flips show."""
    i, j = np.indices((size, size)) * squares // size
    img = np.where(((i + j) % 2 == 0)[..., None], colours[0], colours[1]).astype(np.float32)
    cell = size // squares
    img[size - cell:, :cell] = (0.85, 0.1, 0.1)  # uv (0, 0) is the bottom-left
    return img


def _bone_axis(character, part):
    joint = character.part_joint[part]
    kids = [j for j, p in character.joint_parents.items() if p == joint]
    if part == "pelvis" or part.startswith(("head", "neck", "chest", "abdomen")):
        return np.array([0.0, 1.0, 0.0])
    d = character.joints[kids[0]] - character.joints[joint]
    return d / np.linalg.norm(d)


def character_uvs(character, *, margin: float = 0.04):
    """Per-corner uvs ``(F, 4, 2)`` of the character's texture atlas.

    Each part is wrapped by a cylinder round its bone (the y axis for the
    head, neck, chest, abdomen and pelvis), seam behind (or below, for the
    limbs held out to the side), its v spanning the part's extent along the
    bone; the seam is fixed per polygon and the part is packed into its tile
    (part ``k`` of ``character.parts`` in tile ``k``, row by row from the
    top-left). Host NumPy (the extents depend on the data).
    """
    m = character.mesh
    pts = np.asarray(m.points, dtype=float)
    polys = np.asarray(m.polygons)
    # Every part's corners in its own cylinder frame, (side, along / length,
    # front), so that one call of cylindrical_uv round y (front +z) maps them
    # all: one shape to compute (and compile) instead of one per part.
    local = np.zeros((m.n_polygons, 4, 3))
    for k, part in enumerate(character.parts):
        mine = np.flatnonzero(character.polygon_part == k)
        corners = pts[polys[mine]]  # (f, 4, 3)
        axis = _bone_axis(character, part)
        along = corners @ axis
        lo, hi = along.min(), along.max()
        centre = corners.reshape(-1, 3).mean(0)
        centre = centre + ((lo + hi) / 2 - centre @ axis) * axis
        # Front for the limbs held out sideways: +z; the trunk and head face +z too.
        front, side, axis = tuv._frame(axis, (0.0, 0.0, 1.0))
        d = corners - centre
        local[mine] = np.stack([d @ side, (d @ axis) / (hi - lo), d @ front], axis=-1)
    # The wrap stays eager: a corner exactly on a seam gets u = 0 or 1 by the
    # last bit of atan2, and compiled code may round it the other way.
    uv = tuv.cylindrical_uv(local, axis="y", height=1.0)
    return np.asarray(_atlas(uv, np.asarray(character.polygon_part), margin=float(margin)))


@partial(jax.jit, static_argnames="margin")
def _atlas(uv, tiles, *, margin):
    """Fix the seams and pack the tiles: compiled once, not op by op."""
    return tuv.pack_tiles(tuv.fix_seam(uv), tiles, COLUMNS, ROWS, margin)


def paint_character(character, size: int = 512, *, margin: float = 0.04) -> np.ndarray:
    """The character's atlas image, uint8 ``(size, size, 3)``: skin, a striped
    shirt, trousers with a crease, shoes with soles, and a face and hair on
    the head tile, each painted in its tile's own (u around the part, v along it).
    """
    img = np.ones((size, size, 3), np.float32)
    rows = np.arange(size)
    for k, part in enumerate(character.parts):
        col, row = k % COLUMNS, k // COLUMNS
        surface = character.mesh.surfaces[int(np.bincount(
            np.asarray(character.mesh.polygon_surface)[character.polygon_part == k]).argmax())]
        # The tile's pixels and their local coordinates: s round the part, t along it.
        y0, y1 = row * size // ROWS, (row + 1) * size // ROWS
        x0, x1 = col * size // COLUMNS, (col + 1) * size // COLUMNS
        t = 1 - ((rows[y0:y1] + 0.5) / size * ROWS - row - margin) / (1 - 2 * margin)
        s = ((np.arange(x0, x1) + 0.5) / size * COLUMNS - col - margin) / (1 - 2 * margin)
        span = _span(character, k, margin)
        s = (s * span) % 1.0  # the strip past the seam repeats the start of the part
        S, T = np.meshgrid(s, t)
        img[y0:y1, x0:x1] = _paint(part, surface, S, T)
    return (np.clip(img, 0, 1) * 255).round().astype(np.uint8)


def _span(character, k, margin):
    uv = character_uvs(character, margin=margin)[character.polygon_part == k]
    col = k % COLUMNS
    u = (uv[..., 0] * COLUMNS - col - margin) / (1 - 2 * margin)
    return max(float(u.max()), 1.0)


def _paint(part, surface, s, t):
    base = np.array(surface.colour, np.float32)
    c = np.broadcast_to(base, s.shape + (3,)).copy()
    name = part.rsplit("_", 1)[0] if part[-2:] in ("_l", "_r") else part
    front = np.abs(s - 0.5)  # 0 at the front (u = 0.5), 0.5 at the back seam
    if surface.name == "shirt":
        c *= np.where((np.floor(t * 6) % 2 == 0)[..., None], 1.0, 0.8)
    elif surface.name == "trousers":
        c *= np.where((np.abs(front - 0.0) < 0.012)[..., None], 0.6, 1.0)  # the crease
    elif surface.name == "shoes":
        c = np.where((t < 0.25)[..., None], [0.1, 0.08, 0.06], c)
    if name == "head":
        hair = (t > 0.78) | ((front > 0.3) & (t > 0.35))
        c = np.where(hair[..., None], [0.28, 0.17, 0.08], c)
        for side in (-1, 1):  # eyes
            eye = (np.abs(s - 0.5 - side * 0.07) < 0.025) & (np.abs(t - 0.55) < 0.035)
            c = np.where(eye[..., None], [0.1, 0.1, 0.15], c)
        mouth = (np.abs(s - 0.5) < 0.06) & (np.abs(t - 0.27) < 0.015)
        c = np.where(mouth[..., None], [0.6, 0.2, 0.2], c)
    return c
