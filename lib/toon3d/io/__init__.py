"""File formats: importers and exporters, and the error they raise.

Book: chapters 10-12 and 18 (LightWave, 3DS Max ASE, BVH, glTF). Images are
read by :mod:`toon3d.texture`; every reader raises :class:`FormatError`.
"""

from toon3d.io.errors import FormatError as FormatError

__all__ = ["FormatError"]
