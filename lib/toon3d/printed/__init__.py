"""The book **exactly as printed**, mistakes included.

Nothing else in toon3d draws or computes with these: they exist so that the
errata (``chapters/errata.toml``) can be shown numerically in the notebooks
and proved by the tests against the correct versions in the library.

- :mod:`~toon3d.printed.ch1`: chapter 1's formulas (matrices, normals,
  angles), plain NumPy, one item at a time;
- :mod:`~toon3d.printed.ch2`: chapter 2's C++ routines (``Clip``,
  ``DrawLine``, ``DrawFlat``, ``GetPixelAddress``) statement by statement,
  imitating C where Python differs.

Each function names the page it transcribes and the erratum it carries.
"""

from toon3d.printed import ch1, ch2

__all__ = ["ch1", "ch2"]
