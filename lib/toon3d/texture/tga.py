"""Truevision TGA: raw and run-length encoded; colour-mapped, grey and true
colour, with or without alpha; any origin.

Book: chapter 6, "Loading a TGA file": TGA is the format the book uses for
textures with an alpha channel.

Layout: an 18-byte header (id length, colour-map type, image type, colour
map first index / length / entry bits, x/y origin, width, height, bits per
pixel, descriptor), the image id, the colour map, then the pixels, bottom row
first unless descriptor bit 5 is set (bit 4 stores rows right to left).
Image types 1, 2, 3 are raw colour-mapped, true-colour and grey; 9, 10, 11
are the same run-length encoded: each packet is a header byte whose top bit
says "run" (one pixel repeated) or "raw" (literal pixels), and whose low 7
bits give the count minus one. A TGA 2.0 file ends with a footer naming an
extension area, whose attributes byte can say "this alpha is not alpha".

Output follows Pillow: 24-bit gives RGB; 32-bit and 16-bit (A1 R5 G5 B5) give
RGBA, a 16-bit pixel's top bit set meaning transparent (Pillow's "15Z");
8-bit grey gives ``(H, W)``, 16-bit grey + alpha gives RGBA; colour-mapped
images give RGB or RGBA as their map's entries do.
"""

from __future__ import annotations

import numpy as np

from toon3d.texture._binary import Bytes, chain, check_size, expand_packets

_FOOTER = b"TRUEVISION-XFILE.\x00"
_KINDS = {1: "colour-mapped", 2: "true-colour", 3: "grey"}


def read_tga(source, name=None) -> np.ndarray:
    """Decode a TGA file (a path, or its bytes).

    Returns:
      uint8 ``(H, W)`` grey, ``(H, W, 3)`` RGB or ``(H, W, 4)`` RGBA, top row first.
    Raises:
      toon3d.io.FormatError: truncated, inconsistent or unsupported, naming the offset.
    """
    src = source if isinstance(source, Bytes) else Bytes(source, name)
    (id_len, map_type, kind, map_first, map_len, map_bits, _, _, w, hgt, bits,
     descriptor) = src.unpack("<BBBHHBHHHHBB", 0, "an 18-byte TGA header")
    if map_type not in (0, 1):
        raise src.error("colour-map type 0 or 1", map_type, 1)
    if kind & 7 not in _KINDS or kind & ~8 & 0xF0:
        raise src.error("image type 1, 2, 3 (raw) or 9, 10, 11 (RLE)", kind, 2)
    base = kind & 7
    check_size(src, w, hgt, 12)
    allowed = {1: (8, 16), 2: (15, 16, 24, 32), 3: (1, 8, 16)}[base]
    if bits not in allowed:
        raise src.error(f"{list(allowed)} bits per pixel for a {_KINDS[base]} image", bits, 16)
    if base == 1 and map_type != 1:
        raise src.error("a colour map for a colour-mapped image", "colour-map type 0", 1)
    if bits == 1 and kind & 8:
        raise src.error("1-bit grey stored raw", "run-length encoding", 2)
    pos = 18 + id_len
    palette = None
    if map_type == 1:
        if map_bits not in (15, 16, 24, 32):
            raise src.error("colour-map entries of 15, 16, 24 or 32 bits", map_bits, 7)
        size = (map_bits + 7) // 8
        entries = src.array(pos, map_len * size, f"a colour map of {map_len} entries")
        palette = _colours(entries.reshape(map_len, size), map_bits)
        pos += map_len * size
        # The map's first entry stands for index map_first.
        palette = np.concatenate([np.zeros((map_first, palette.shape[1]), np.uint8), palette])
    if bits == 1:
        row = (w + 7) // 8
        raw = np.unpackbits(src.array(pos, row * hgt, "1-bit pixels").reshape(hgt, row), axis=1)
        image = raw[:, :w] * np.uint8(255)
    else:
        size = (bits + 7) // 8
        if kind & 8:
            pixels = _rle(src, pos, w * hgt, size)
        else:
            pixels = src.array(pos, w * hgt * size, f"{w} x {hgt} pixels of {bits} bits")
        pixels = pixels.reshape(hgt, w, size)
        image = _decode(src, pixels, base, bits, palette, map_first)
    if descriptor & 0x20 == 0:  # bottom-left origin: the first row stored is the bottom one
        image = image[::-1]
    if descriptor & 0x10:  # right-to-left rows
        image = image[:, ::-1]
    if image.ndim == 3 and image.shape[2] == 4 and bits == 32 and _alpha_is_unused(src):
        image = image.copy()
        image[..., 3] = 255
    return np.ascontiguousarray(image)


def _colours(px: np.ndarray, bits: int) -> np.ndarray:
    """Pixels of 15/16, 24 or 32 bits (BGR byte order) as RGB or RGBA."""
    if bits == 24:
        return px[..., 2::-1]
    if bits == 32:
        return px[..., [2, 1, 0, 3]]
    v = px[..., 0].astype(np.uint16) | (px[..., 1].astype(np.uint16) << 8)
    rgb = [((v >> s) & 31).astype(np.uint16) * 255 // 31 for s in (10, 5, 0)]
    # Pillow's BGRA;15Z: the attribute bit set means transparent.
    alpha = np.where(v & 0x8000, 0, 255)
    return np.stack(rgb + [alpha], axis=-1).astype(np.uint8)


def _decode(src, pixels, base, bits, palette, map_first):
    if base == 2:
        return _colours(pixels, bits)
    if base == 3:
        if bits == 8:
            return pixels[..., 0]
        grey, alpha = pixels[..., 0], pixels[..., 1]
        return np.stack([grey, grey, grey, alpha], axis=-1)
    index = pixels[..., 0].astype(np.int64)
    if bits == 16:
        index = index | (pixels[..., 1].astype(np.int64) << 8)
    if index.size and int(index.max()) >= len(palette):
        raise src.error(f"colour indices below {len(palette)} (the map's end)",
                        int(index.max()), 5)
    return palette[index]


#: Streams shorter than this are scanned packet by packet (it is faster there).
VECTOR_SCAN_BYTES = 4096


def _rle(src: Bytes, pos: int, n_pixels: int, size: int, method: str = "auto") -> np.ndarray:
    """Run-length decoding: find the packets (each header's place depends on
    the packet before it), then write every pixel with one vectorised gather.

    ``method`` picks how the packets are found: ``"loop"``, one at a time;
    ``"vector"``, all at once by pointer doubling (:func:`chain`); ``"auto"``
    the loop for short streams."""
    if method == "vector" or (method == "auto" and len(src) - pos > VECTOR_SCAN_BYTES
                              and _bytes_per_packet(src.data, pos, size) < 32):
        found = _packets_vector(src, pos, n_pixels, size)
        if found is not None:
            starts, counts, steps = found
            return expand_packets(src.data, starts, counts, steps == 0, size)
    return _rle_loop(src, pos, n_pixels, size)


def _bytes_per_packet(data: bytes, pos: int, size: int, sample: int = 256) -> float:
    """The mean packet length over the first ``sample`` packets. Doubling costs
    about log2(packets) passes over every byte, the loop one step per packet,
    so the vectorised scan pays off only when packets are short."""
    start, end = pos, len(data)
    for _ in range(sample):
        if pos >= end:
            break
        h = data[pos]
        pos += 1 + (size if h & 0x80 else ((h & 0x7F) + 1) * size)
    return (pos - start) / sample


def _packets_vector(src: Bytes, pos: int, n_pixels: int, size: int):
    """Every packet's pixel source, count and step, without a Python loop over
    packets (None if the stream is too long for the doubling tables)."""
    head = np.frombuffer(src.data, np.uint8)[pos:].astype(np.int64)
    run = head >= 0x80
    count = (head & 0x7F) + 1
    ends = np.arange(len(head)) + 1 + np.where(run, size, count * size)  # one past each packet
    at = chain(ends, 0)
    if at is None:
        return None
    if not len(at):
        raise src.error(f"an RLE packet header ({n_pixels} pixels still to decode)",
                        "the end of the file", pos)
    counts = count[at]
    total = np.cumsum(counts)
    need = int(np.searchsorted(total, n_pixels)) + 1  # packets up to the one that fills the image
    if need > len(at):  # the chain left the file before the image was full
        last = int(at[-1])
        if ends[last] > len(head):
            n = int(count[last])
            raise src.error(f"{'one pixel' if run[last] else f'{n} pixels'} of an RLE packet",
                            f"{len(head) - last - 1} bytes", pos + last + 1)
        raise src.error(f"an RLE packet header ({n_pixels - int(total[-1])} pixels still to decode)",
                        "the end of the file", pos + int(ends[last]))
    at, counts = at[:need], counts[:need].copy()
    if ends[at[-1]] > len(head):
        last, n = int(at[-1]), int(count[at[-1]])
        raise src.error(f"{'one pixel' if run[last] else f'{n} pixels'} of an RLE packet",
                        f"{len(head) - last - 1} bytes", pos + last + 1)
    counts[-1] -= int(total[need - 1]) - n_pixels  # a packet may not run past the image's end
    return pos + at + 1, counts, np.where(run[at], 0, size)


def _rle_loop(src: Bytes, pos: int, n_pixels: int, size: int) -> np.ndarray:
    """The packet-by-packet scan (the reference the vectorised one is tested against)."""
    data, end = src.data, len(src.data)
    starts, counts, steps = [], [], []
    done = 0
    while done < n_pixels:
        if pos >= end:
            raise src.error(f"an RLE packet header ({n_pixels - done} pixels still to decode)",
                            "the end of the file", pos)
        header = data[pos]
        n = (header & 0x7F) + 1
        if header & 0x80:  # run: one pixel value, repeated n times
            starts.append(pos + 1), steps.append(0)
            pos += 1 + size
        else:  # raw: n literal pixels
            starts.append(pos + 1), steps.append(size)
            pos += 1 + n * size
        if pos > end:
            raise src.error(f"{'one pixel' if header & 0x80 else f'{n} pixels'} of an RLE packet",
                            f"{end - starts[-1]} bytes", starts[-1])
        n = min(n, n_pixels - done)  # a packet may not run past the image's end
        counts.append(n)
        done += n
    return expand_packets(data, starts, counts, np.asarray(steps) == 0, size)


def _alpha_is_unused(src: Bytes) -> bool:
    """TGA 2.0: the extension area's attributes type 0 means 'no alpha'
    (Pillow then makes the image opaque)."""
    if len(src) < 26 or src.data[-18:] != _FOOTER:
        return False
    ext = int.from_bytes(src.data[-26:-22], "little")
    return bool(ext) and ext + 494 < len(src) and src.data[ext + 494] == 0
