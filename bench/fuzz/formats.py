"""Byte-level helpers for the fuzz harness: LZF, PNG chunks and filters, PCD and PGM headers.

Only what the seeds and the structure-aware mutations need; Python standard library only.
"""

import struct
import zlib

# --- LZF (the compression of PCD `binary_compressed`) ---------------------------------------


def lzf_compress(data):
    """LZF as liblzf writes it: literal runs (control L-1, L <= 32, then L bytes) and back
    references (3-bit length, 13-bit offset, an extra length byte when the length is 7)."""
    out = bytearray()
    n = len(data)
    table = {}
    i = lit = 0

    def literals(end):
        s = lit
        while s < end:
            k = min(32, end - s)
            out.append(k - 1)
            out.extend(data[s:s + k])
            s += k

    while i + 2 < n:
        key = data[i:i + 3]
        ref = table.get(key)
        table[key] = i
        if ref is not None and i - ref - 1 < 8192:
            off = i - ref - 1
            most = min(264, n - i)
            length = 3
            while length < most and data[ref + length] == data[i + length]:
                length += 1
            literals(i)
            code = length - 2
            if code < 7:
                out.append((code << 5) | (off >> 8))
            else:
                out.append((7 << 5) | (off >> 8))
                out.append(code - 7)
            out.append(off & 0xFF)
            i += length
            lit = i
        else:
            i += 1
    literals(n)
    return bytes(out)


def lzf_decompress(data, size):
    """The inverse of lzf_compress (raises ValueError on a corrupt stream)."""
    out = bytearray()
    i = 0
    while i < len(data):
        ctrl = data[i]
        i += 1
        if ctrl < 32:
            k = ctrl + 1
            if i + k > len(data):
                raise ValueError("literal run past the end")
            out.extend(data[i:i + k])
            i += k
        else:
            length = ctrl >> 5
            if length == 7:
                length += data[i]
                i += 1
            ref = len(out) - ((ctrl & 0x1F) << 8) - data[i] - 1
            i += 1
            if ref < 0:
                raise ValueError("back reference before the start")
            for _ in range(length + 2):
                out.append(out[ref])
                ref += 1
    if len(out) != size:
        raise ValueError("size mismatch")
    return bytes(out)


# --- PNG --------------------------------------------------------------------------------------

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_chunk(kind, body):
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def png_chunks(data):
    """[(kind, body)] of a PNG file; raises ValueError if it is not one."""
    if not data.startswith(PNG_SIGNATURE):
        raise ValueError("no PNG signature")
    chunks, i = [], len(PNG_SIGNATURE)
    while i + 8 <= len(data):
        (length,) = struct.unpack(">I", data[i:i + 4])
        kind = data[i + 4:i + 8]
        chunks.append((kind, data[i + 8:i + 8 + length]))
        i += 12 + length
        if kind == b"IEND":
            break
    return chunks


def png_join(chunks):
    return PNG_SIGNATURE + b"".join(png_chunk(k, b) for k, b in chunks)


def _paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def png_filtered(rows, bpp):
    """Scanlines with a filter byte each, cycling through the five filter types."""
    out = bytearray()
    prev = bytes(len(rows[0])) if rows else b""
    for y, row in enumerate(rows):
        kind = y % 5
        out.append(kind)
        for i, x in enumerate(row):
            a = row[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            pred = (0, a, b, (a + b) >> 1, _paeth(a, b, c))[kind]
            out.append((x - pred) & 0xFF)
        prev = row
    return bytes(out)


def png_file(width, height, depth, colour, rows, bpp, palette=None):
    """A PNG of raw rows (bytes each, already packed at the bit depth)."""
    ihdr = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0)
    chunks = [(b"IHDR", ihdr)]
    if palette is not None:
        chunks.append((b"PLTE", palette))
    chunks += [(b"IDAT", zlib.compress(png_filtered(rows, bpp), 9)), (b"IEND", b"")]
    return png_join(chunks)


# --- PGM --------------------------------------------------------------------------------------


def pgm_header_end(data):
    """Offset of the first pixel byte of a P5/P2 file: after magic, width, height, maxval and
    the one whitespace that follows (comments skipped); len(data) if the header is cut."""
    i, tokens = 0, 0
    while i < len(data) and tokens < 4:
        c = data[i:i + 1]
        if c == b"#":
            while i < len(data) and data[i:i + 1] != b"\n":
                i += 1
        elif c.isspace():
            i += 1
        else:
            while i < len(data) and not data[i:i + 1].isspace():
                i += 1
            tokens += 1
    return min(i + 1, len(data))


def read_pgm(data):
    """(width, height, pixels) of an 8-bit P5 file."""
    end = pgm_header_end(data)
    text = b"\n".join(l.split(b"#")[0] for l in data[:end].split(b"\n"))
    magic, w, h, maxval = text.split()[:4]
    assert magic == b"P5" and int(maxval) < 256, "an 8-bit P5 PGM"
    w, h = int(w), int(h)
    return w, h, data[end:end + w * h]


# --- PCD --------------------------------------------------------------------------------------

PCD_STRUCT = {("F", 4): "f", ("F", 8): "d", ("U", 1): "B", ("U", 2): "H", ("U", 4): "I",
              ("I", 1): "b", ("I", 2): "h", ("I", 4): "i"}


def pcd_split(data):
    """(header lines as str, offset of the data) of a PCD file: the header ends after DATA."""
    lines, i = [], 0
    while i < len(data):
        j = data.find(b"\n", i)
        j = len(data) if j < 0 else j
        line = data[i:j].decode("ascii", "replace")
        lines.append(line)
        i = j + 1
        if line.startswith("DATA"):
            break
    return lines, min(i, len(data))


def pcd_text_end(data):
    """End of the textual header of a PCD file (after the DATA line)."""
    return pcd_split(data)[1]


def ply_text_end(data):
    """End of the textual header of a PLY file (after `end_header`)."""
    i = data.find(b"end_header")
    if i < 0:
        return min(len(data), 4096)
    j = data.find(b"\n", i)
    return len(data) if j < 0 else j + 1
