"""The polygon mesh and low-polygon builders (book chapter 5).

- :mod:`toon3d.mesh.polymesh`: :class:`Mesh`, :class:`Surface`, constructors
  and topology checks.
- :mod:`toon3d.mesh.build`: box modelling (box, extrude, mirror, merge).
- :mod:`toon3d.mesh.character`: the low-polygon humanoid of chapters 5-9.
- :mod:`toon3d.mesh.export`: OBJ and glTF writers.
"""

from toon3d.mesh.build import box, cylinder, extrude, facing, merge, mirror, move_points, polygon_points, uv_sphere
from toon3d.mesh.character import (JOINT_PARENTS, JOINTS, PART_JOINT, PARTS, Character,
                                   humanoid, humanoid_steps)
from toon3d.mesh.export import gltf_document, write_gltf, write_obj
from toon3d.mesh.polymesh import (Mesh, Surface, edges, euler_characteristic, from_polygons,
                                  from_triangles, is_closed)

__all__ = [
    "Mesh", "Surface", "from_polygons", "from_triangles", "edges", "euler_characteristic",
    "is_closed", "box", "cylinder", "uv_sphere", "extrude", "facing", "merge", "mirror", "move_points", "polygon_points",
    "write_obj", "write_gltf", "gltf_document",
    "Character", "humanoid", "humanoid_steps", "PARTS", "JOINTS", "JOINT_PARENTS", "PART_JOINT",
]
