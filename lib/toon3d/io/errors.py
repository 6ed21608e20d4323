"""One error type for every file toon3d cannot read.

Every importer (BMP, TGA, and later LightWave, ASE, BVH, glTF) raises
:class:`FormatError` for a file that is not what it claims to be: truncated,
inconsistent sizes, an unknown compression, or random bytes. The error names
the file, where in it the problem is (a byte offset for binary formats, a
line for text formats) and what was expected against what was found, so a
student can open the file in a hex editor and see the fault.
"""

from __future__ import annotations

from os import PathLike, fspath


class FormatError(ValueError):
    """A file is malformed or uses a feature the reader does not support.

    Attributes:
      path: the file's name (``"<bytes>"`` for data that came from memory).
      offset: the byte offset of the fault, or ``None``.
      line: the 1-based line of the fault (text formats), or ``None``.
      expected: what the reader needed there (e.g. ``"BM signature"``).
      found: what it found instead (e.g. ``"b'PK'"``).

    The message reads ``"<path>: at byte 14: expected <...>; found <...>"``.
    It subclasses ``ValueError`` so that code catching bad values keeps working.
    """

    def __init__(self, path, expected: str, found, *, offset: int | None = None,
                 line: int | None = None):
        self.path = "<bytes>" if path is None else fspath(path) if isinstance(
            path, (str, PathLike)) else str(path)
        self.offset = None if offset is None else int(offset)
        self.line = None if line is None else int(line)
        self.expected = str(expected)
        self.found = found if isinstance(found, str) else repr(found)
        super().__init__(self._message())

    def _message(self) -> str:
        where = ""
        if self.offset is not None:
            where = f"at byte {self.offset}: "
        elif self.line is not None:
            where = f"at line {self.line}: "
        return f"{self.path}: {where}expected {self.expected}; found {self.found}"

    def __reduce__(self):
        # Keyword-only arguments need help to survive pickling (multiprocessing,
        # the grader's subprocesses).
        return (_rebuild, (self.path, self.expected, self.found, self.offset, self.line))


def _rebuild(path, expected, found, offset, line):
    return FormatError(path, expected, found, offset=offset, line=line)
