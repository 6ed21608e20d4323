"""Texture mapping (book chapter 6): reading images, generating texture
coordinates, sampling.

- :func:`read_image`: BMP and TGA with toon3d's own decoders
  (:mod:`toon3d.texture.bmp`, :mod:`toon3d.texture.tga`), JPEG and PNG
  through imageio.
"""

from toon3d.texture.bmp import read_bmp
from toon3d.texture.image import read_image, to_float
from toon3d.texture.tga import read_tga

__all__ = ["read_image", "read_bmp", "read_tga", "to_float"]
