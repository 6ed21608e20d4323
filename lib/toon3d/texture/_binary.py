"""Bounds-checked little-endian reads over a file's bytes.

Every read either returns a value or raises :class:`toon3d.io.FormatError`
naming the file and the offset where the bytes ran out, so a decoder never
indexes past the end of its data.
"""

from __future__ import annotations

import struct
from os import PathLike
from pathlib import Path

import numpy as np

from toon3d.io import FormatError

#: The largest image a reader will allocate (Pillow warns at 89 million
#: pixels); a mutated header that claims more is rejected before allocation.
MAX_PIXELS = 1 << 26


class Bytes:
    """A file's bytes and its name, for reading with offsets in errors."""

    def __init__(self, source, name=None):
        if isinstance(source, (str, PathLike)):
            self.name = str(source) if name is None else name
            self.data = Path(source).read_bytes()
        else:
            self.name = "<bytes>" if name is None else name
            self.data = bytes(source)
        self.view = memoryview(self.data)

    def __len__(self):
        return len(self.data)

    def error(self, expected, found, offset=None):
        return FormatError(self.name, expected, found, offset=offset)

    def need(self, offset: int, n: int, what: str):
        """Check that ``n`` bytes of ``what`` exist at ``offset``."""
        if offset < 0 or n < 0 or offset + n > len(self.data):
            have = max(0, len(self.data) - max(offset, 0))
            raise self.error(f"{n} bytes of {what}",
                             f"{have} (the file is {len(self.data)} bytes long)", offset)

    def unpack(self, fmt: str, offset: int, what: str):
        size = struct.calcsize(fmt)
        self.need(offset, size, what)
        return struct.unpack_from(fmt, self.data, offset)

    def u8(self, offset, what):
        return self.unpack("<B", offset, what)[0]

    def u16(self, offset, what):
        return self.unpack("<H", offset, what)[0]

    def u32(self, offset, what):
        return self.unpack("<I", offset, what)[0]

    def i32(self, offset, what):
        return self.unpack("<i", offset, what)[0]

    def array(self, offset: int, n: int, what: str) -> np.ndarray:
        """``n`` bytes at ``offset`` as a read-only uint8 array (no copy)."""
        self.need(offset, n, what)
        return np.frombuffer(self.data, dtype=np.uint8, count=n, offset=offset)


def check_size(src: Bytes, width: int, height: int, offset: int):
    if width <= 0 or height <= 0:
        raise src.error("a positive width and height", f"{width} x {height}", offset)
    if width * height > MAX_PIXELS:
        raise src.error(f"at most {MAX_PIXELS} pixels", f"{width} x {height}", offset)


def run_gather(starts, counts, steps, total):
    """Source positions for run-length packets, without a per-pixel loop.

    Packet ``k`` produces ``counts[k]`` values read from
    ``starts[k] + steps[k] * i`` for ``i = 0 .. counts[k] - 1`` (step 0 repeats
    one value: an RLE run; step 1 copies a literal block).

    Returns the ``(total,)`` int64 source index of every output value.
    """
    starts = np.asarray(starts, dtype=np.int64)
    counts = np.asarray(counts, dtype=np.int64)
    steps = np.asarray(steps, dtype=np.int64)
    first = np.cumsum(counts) - counts  # output index where each packet begins
    # Output j of packet k reads starts[k] + steps[k] (j - first[k]): an offset
    # and a slope per packet, spread over its outputs by two repeats.
    base = np.repeat(starts - steps * first, counts)
    return base + np.repeat(steps, counts) * np.arange(total, dtype=np.int64)


def gather_pixels(data: bytes, offsets, size: int) -> np.ndarray:
    """``(len(offsets), size)`` uint8: the ``size`` bytes at each offset, read
    as rows of a sliding-window view (one row copy per pixel, not ``size``
    separate element reads)."""
    buf = np.frombuffer(data, np.uint8)
    if size == 1:
        return buf[offsets][:, None]
    windows = np.lib.stride_tricks.sliding_window_view(buf, size)
    return windows[offsets]


#: The most memory (bytes) the doubling tables of :func:`chain` may take;
#: past it a decoder falls back to its one-packet-at-a-time scan.
CHAIN_MEMORY = 1 << 28


def chain(successor, start: int):
    """The positions of a linked chain, found without walking it.

    A run-length stream is a chain: packet ``k + 1`` starts where packet
    ``k`` ends, and where that is depends only on packet ``k``'s header. So
    compute a successor for *every* position at once (most are not packet
    starts, it does not matter), then jump by 1, 2, 4, 8 ... packets by
    composing the successor with itself (pointer doubling), and unfold the
    chain from ``start`` in ``log2(packets)`` vectorised steps.

    Args:
      successor: ``(L,)`` int, for each position the next one (greater than
        it), or ``>= L`` where the stream ends or the position is final.
      start: the first position.
    Returns:
      the chain's positions in increasing order (all ``< L``), or None when
      the doubling tables would exceed :data:`CHAIN_MEMORY`.
    """
    n = len(successor)
    if not 0 <= start < n:
        return np.zeros(0, np.int64)
    dtype = np.int32 if n < (1 << 31) - 1 else np.int64
    table = np.append(np.minimum(successor, n), n).astype(dtype)  # position n is the sink
    levels = [table]
    while levels[-1][start] != n:
        if (len(levels) + 1) * table.nbytes > CHAIN_MEMORY:
            return None
        t = levels[-1]
        levels.append(t[t])  # jump twice as far
    found = np.array([start], dtype)
    for jump in reversed(levels[:-1]):
        ahead = jump[found]
        found = np.concatenate([found, ahead[ahead < n]])
    return np.sort(found).astype(np.int64)


def expand_packets(data: bytes, starts, counts, runs, size: int) -> np.ndarray:
    """The pixels of consecutive run-length packets, ``(sum(counts), size)`` uint8.

    A run packet stores one pixel (``size`` bytes at ``starts[k]``) for
    ``counts[k]`` outputs; a raw packet stores ``counts[k]`` pixels one after
    another. Keep exactly the stored pixel bytes (a mask built from the
    packets' extents drops the headers), then repeat each run's pixel: two
    passes over the bytes, whatever the mix of packets.
    """
    starts = np.asarray(starts, np.int64)
    counts = np.asarray(counts, np.int64)
    runs = np.asarray(runs, bool)
    stored = np.where(runs, 1, counts)  # pixels stored per packet
    buf = np.frombuffer(data, np.uint8)
    # Packets do not overlap, so +1 at each start and -1 at each end marks them.
    edges = np.zeros(len(buf) + 1, np.int8)
    edges[starts] = 1
    edges[starts + stored * size] -= 1
    keep = np.cumsum(edges[:-1], dtype=np.int8).astype(bool)
    pixels = buf[keep].reshape(-1, size)
    if not runs.any():
        return pixels
    if size in (1, 2, 4):  # repeat whole pixels as single machine words
        word = {1: np.uint8, 2: np.uint16, 4: np.uint32}[size]
        reps = np.repeat(np.where(runs, counts, 1), stored)
        return np.repeat(pixels.view(word)[:, 0], reps).view(np.uint8).reshape(-1, size)
    return np.repeat(pixels, np.repeat(np.where(runs, counts, 1), stored), axis=0)
