"""toon3d: the interactive companion to Nik Lever's *Real-time 3D Character
Animation with Visual C++* (Focal Press, 2002).

Modules are named in the book's vocabulary, one idea each; see DESIGN.md.
Conventions: right-handed, y up; points ``(..., 3)``; quaternions ``(..., 4)``
in w, x, y, z order; matrices act on column vectors; angles in radians.
"""

__version__ = "0.1.0"
