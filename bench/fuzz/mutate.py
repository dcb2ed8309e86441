"""Mutations of a seed input: `mutate(data, profile, rng) -> (bytes, label)`.

Generic (anywhere in the file): bit flips, interesting bytes, deletions, insertions,
truncation. Textual (in the profile's text region: the whole file for text formats, the
header of binary ones): a digit for a decimal point and back, a number token replaced by
nan, inf, -inf, -0, 1e308, 99999999999999999999, -1, 4294967296, 2147483648 (and a few
more), a count (PCD WIDTH/POINTS, PLY element, CARMEN num_readings, PGM size...) made
negative or huge, lines dropped, doubled or swapped. Structure-aware, so that checksums and
compression do not hide the reader behind them: gzip (the text mutated, then gzipped),
PCD binary_compressed (the decompressed fields mutated, then LZF again; or the size words),
PNG (IHDR fields, scanlines, chunks, with the CRCs fixed), JSON (a value of the document
replaced, removed or duplicated), binary data (float32 values set to NaN, inf, ...).

A profile is a dict:
  text     function(data) -> end of the text region (default: the whole file)
  binary   function(data) -> start of the binary data region, or None
  counts   regexes whose group 1 is a count
  specials extra number spellings of the format (YAML `.nan`, ...)
  struct   None, "gz", "lzf", "png" or "json"
  lines    whether line mutations make sense
  textual  False: no textual mutations (PNG)
"""

import gzip
import json
import re
import struct
import zlib

from formats import lzf_compress, lzf_decompress, pcd_split, png_chunks, png_join

# The number spellings the issue asks for, then a few more.
SPECIALS = [b"nan", b"inf", b"-inf", b"-0", b"1e308", b"99999999999999999999", b"-1",
            b"4294967296", b"2147483648"]
MORE_SPECIALS = [b"0", b"NaN", b"-nan", b"+inf", b"infinity", b"1e-308", b"4.9e-324", b"1e309",
                 b"-1e308", b"-2147483649", b"18446744073709551616", b"9223372036854775808",
                 b"0.0000000000000000000000001", b"1" + b"0" * 400, b"0x10", b"1_000", b""]
INTERESTING = [0x00, 0xFF, 0x7F, 0x80, 0x0A, 0x0D, 0x20, 0x09, 0x2D, 0x2E, 0x30, 0x39, 0x23,
               0x2C, 0x65]
NUMBER = re.compile(rb"(?<![\w.+-])[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?")
INTEGER = re.compile(rb"(?<![A-Za-z_.\d])\d+(?![.\deE])")
FLOAT32_SPECIALS = [float("nan"), float("inf"), float("-inf"), -0.0, 3.4028235e38, -3.4028235e38,
                    1e-45, 1e30, -1e30, 0.0]


def _count_values(n, rng):
    return rng.choice([-n, -1, 0, n + 1, max(n - 1, 0), 2 * n, 1000 * n, 2147483647, 2147483648,
                       4294967295, 4294967296, 18446744073709551615, 99999999999999999999,
                       -2147483648, -(n or 1) * 1000])


def _special(profile, rng):
    if rng.random() < 0.75:
        return rng.choice(SPECIALS)
    return rng.choice(MORE_SPECIALS + profile.get("specials", []))


def _pos(rng, lo, hi):
    return rng.randrange(lo, hi) if hi > lo else lo


# --- generic ----------------------------------------------------------------------------------


def bitflip(d, p, rng):
    if not d:
        return d
    d = bytearray(d)
    for _ in range(rng.choice([1, 1, 2, 4, 8])):
        d[rng.randrange(len(d))] ^= 1 << rng.randrange(8)
    return bytes(d)


def byteset(d, p, rng):
    if not d:
        return d
    d = bytearray(d)
    for _ in range(rng.choice([1, 1, 2, 4])):
        d[rng.randrange(len(d))] = rng.choice(INTERESTING + [rng.randrange(256)])
    return bytes(d)


def delete(d, p, rng):
    if not d:
        return d
    i = rng.randrange(len(d))
    k = rng.choice([1, 1, rng.randint(1, 16), rng.randint(1, 256), rng.randint(1, max(1, len(d) // 2))])
    return d[:i] + d[i + k:]


def insert(d, p, rng):
    i = _pos(rng, 0, len(d) + 1)
    r = rng.random()
    if r < 0.3:
        block = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
    elif r < 0.6:
        block = bytes([rng.choice(INTERESTING + list(p.get("bytes", b"")))]) * rng.choice(
            [1, 2, 16, 1000, 100000])
    elif r < 0.9 and d:
        j = rng.randrange(len(d))
        block = d[j:j + rng.choice([1, 8, 64, 4096])] * rng.choice([1, 1, 2, 10])
    else:
        block = b"9" * rng.choice([30, 400, 100000])
    return d[:i] + block + d[i:]


def truncate(d, p, rng):
    if not d:
        return d
    if rng.random() < 0.3:
        return d[:rng.randrange(min(len(d), 256))]
    return d[:rng.randrange(len(d))]


# --- textual ----------------------------------------------------------------------------------


def _text_end(d, p):
    return p["text"](d) if "text" in p else len(d)


def _find(pattern, d, end, rng):
    """A match of `pattern` in d[:end], searched from a random offset (wrapping)."""
    start = _pos(rng, 0, end)
    return pattern.search(d, start, end) or pattern.search(d, 0, end)


def digitpoint(d, p, rng):
    end = _text_end(d, p)
    if rng.random() < 0.5:
        m = _find(re.compile(rb"\."), d, end, rng)
        if m:
            return d[:m.start()] + bytes([0x30 + rng.randrange(10)]) + d[m.end():]
    m = _find(re.compile(rb"\d"), d, end, rng)
    if m:
        return d[:m.start()] + b"." + d[m.end():]
    return bitflip(d, p, rng)


def numtoken(d, p, rng):
    end = _text_end(d, p)
    m = _find(NUMBER, d, end, rng)
    if not m:
        return byteset(d, p, rng)
    return d[:m.start()] + _special(p, rng) + d[m.end():]


def count(d, p, rng):
    """A count made negative, zero or huge: one of the profile's count fields, else any
    integer token of the text region."""
    end = _text_end(d, p)
    spans = []
    for pattern in p.get("counts", []):
        spans += [m.span(1) for m in pattern.finditer(d, 0, end)]
        if len(spans) > 10000:
            break
    if not spans:
        m = _find(INTEGER, d, end, rng)
        if not m:
            return numtoken(d, p, rng)
        spans = [m.span()]
    a, b = rng.choice(spans)
    n = int(d[a:b]) if d[a:b].isdigit() else 1
    return d[:a] + str(_count_values(n, rng)).encode() + d[b:]


def lines(d, p, rng):
    end = _text_end(d, p)
    d, rest = d[:end], d[end:]
    ls = d.split(b"\n")
    if len(ls) < 3:
        return delete(d, p, rng) + rest
    i, j = rng.randrange(len(ls)), rng.randrange(len(ls))
    r = rng.random()
    if r < 0.3:
        del ls[i]
    elif r < 0.55:
        ls.insert(i, ls[i])
    elif r < 0.8:
        ls[i], ls[j] = ls[j], ls[i]
    elif r < 0.9:
        ls[i:i] = [ls[j]] * rng.choice([10, 1000])
    else:
        ls[i] = ls[i][:rng.randrange(len(ls[i]) + 1)]
    return b"\n".join(ls) + rest


# --- binary data ------------------------------------------------------------------------------


def binfloat(d, p, rng):
    """float32 (or a byte run) in the binary data region set to NaN, inf, -0, huge..."""
    start = p["binary"](d) if "binary" in p else None
    if start is None or start + 4 > len(d):
        return bitflip(d, p, rng)
    d = bytearray(d)
    for _ in range(rng.choice([1, 1, 3, 50])):
        i = start + rng.randrange((len(d) - start) // 4) * 4 + rng.choice([0, 0, 0, 1])
        order = rng.choice(["<", ">"])
        d[i:i + 4] = struct.pack(order + "f", rng.choice(FLOAT32_SPECIALS))[:len(d) - i]
    return bytes(d)


GENERIC = [(bitflip, 1), (byteset, 1), (delete, 1), (insert, 1), (truncate, 1)]
TEXTUAL = [(digitpoint, 1.5), (numtoken, 2.5), (count, 1.5)]


def _plain(d, p, rng):
    """One mutation, picked by weight among those the profile allows."""
    table = GENERIC + (TEXTUAL if p.get("textual", True) else [])
    if p.get("lines"):
        table = table + [(lines, 1)]
    if p.get("binary"):
        table = table + [(binfloat, 1.5)]
    total = sum(w for _, w in table)
    x = rng.random() * total
    for f, w in table:
        x -= w
        if x < 0:
            return f(d, p, rng), f.__name__
    return bitflip(d, p, rng), "bitflip"


# --- structure-aware --------------------------------------------------------------------------


def _gz(d, p, rng):
    text = gzip.decompress(d)
    inner = dict(p, struct=None)
    text, label = _plain(text, inner, rng)
    return gzip.compress(text, mtime=0), "gz-" + label


def _lzf(d, p, rng):
    lines_, start = pcd_split(d)
    head, sizes, packed = d[:start], d[start:start + 8], d[start + 8:]
    csize, usize = struct.unpack("<II", sizes)
    raw = lzf_decompress(packed[:csize], usize)
    r = rng.random()
    if r < 0.35:
        raw2, label = _plain(raw, {"binary": lambda _: 0, "textual": False}, rng)
        out = lzf_compress(raw2)
        if rng.random() < 0.7:
            return head + struct.pack("<II", len(out), len(raw2)) + out, "lzf-" + label
        return head + sizes + out, "lzf-keepsize-" + label
    if r < 0.6:
        # One of the two size words.
        which = rng.randrange(2)
        n = (csize, usize)[which]
        v = rng.choice([0, 1, n - 1, n + 1, 2 * n, 0xFFFFFFFF, 0x7FFFFFFF, 0x80000000, n * 1000])
        v &= 0xFFFFFFFF
        words = [csize, usize]
        words[which] = v
        return head + struct.pack("<II", *words) + packed, ("csize", "usize")[which]
    if r < 0.75:
        # Corrupt back references: a control byte of the stream.
        out = bytearray(packed)
        for _ in range(rng.choice([1, 2, 8])):
            out[rng.randrange(len(out))] = rng.choice([0xE0, 0xFF, 0x1F, 0x20, 0x3F, 0x00])
        return head + sizes + bytes(out), "lzf-ctrl"
    return None


def _png(d, p, rng):
    chunks = png_chunks(d)
    r = rng.random()
    if r < 0.35:
        # An IHDR field.
        w, h, depth, colour, comp, filt, lace = struct.unpack(">IIBBBBB", chunks[0][1])
        field = rng.randrange(7)
        if field < 2:
            n = (w, h)[field]
            v = rng.choice([0, 1, n - 1, n + 1, 2 * n, 1000 * n, 65535, 65536, 0x7FFFFFFF,
                            0x80000000, 0xFFFFFFFF, 100000, 1 << 24]) & 0xFFFFFFFF
            vals = [w, h]
            vals[field] = v
            w, h = vals
            label = ("width", "height")[field]
        else:
            v = rng.choice({2: [1, 2, 4, 8, 16, 0, 3, 32, 255], 3: [0, 1, 2, 3, 4, 5, 6, 7, 255]}.get(
                field, [0, 1, 2, 255]))
            vals = [depth, colour, comp, filt, lace]
            vals[field - 2] = v
            depth, colour, comp, filt, lace = vals
            label = ("depth", "colour", "compression", "filter", "interlace")[field - 2]
        chunks[0] = (b"IHDR", struct.pack(">IIBBBBB", w, h, depth, colour, comp, filt, lace))
        return png_join(chunks), "ihdr-" + label
    if r < 0.65:
        # The scanlines (filter bytes included), compressed again.
        idat = b"".join(b for k, b in chunks if k == b"IDAT")
        raw = zlib.decompress(idat)
        raw2, label = _plain(raw, {"binary": lambda _: 0, "textual": False,
                                   "bytes": b"\x00\x01\x02\x03\x04\x05\xff"}, rng)
        rest = [(k, b) for k, b in chunks if k != b"IDAT"]
        body = zlib.compress(raw2, 9)
        if rng.random() < 0.3:
            # Split over several IDAT chunks.
            step = max(1, len(body) // rng.choice([2, 7, 50]))
            idats = [(b"IDAT", body[i:i + step]) for i in range(0, len(body), step)]
        else:
            idats = [(b"IDAT", body)]
        return png_join(rest[:-1] + idats + rest[-1:]), "scanlines-" + label
    if r < 0.85:
        # A chunk dropped, doubled, or one added.
        i = rng.randrange(len(chunks))
        op = rng.randrange(4)
        if op == 0:
            label = "drop-" + chunks[i][0].decode("latin1")
            del chunks[i]
        elif op == 1:
            chunks.insert(i, chunks[i])
            label = "double"
        elif op == 2:
            extra = rng.choice([(b"PLTE", bytes(rng.randrange(256) for _ in range(rng.choice([3, 4, 768, 771])))),
                                (b"tRNS", b"\x00\x10"), (b"gAMA", b"\x00\x00\xb1\x8f"),
                                (b"ABCD", b"critical unknown"), (b"abcD", b"ancillary"),
                                (b"IEND", b""), (b"IDAT", b""), (b"IHDR", chunks[0][1])])
            chunks.insert(rng.randrange(len(chunks) + 1), extra)
            label = "add-" + extra[0].decode("latin1")
        else:
            # A wrong length field: written by hand, the CRC of the true body kept.
            out = bytearray(png_join(chunks))
            starts, j = [], 8
            for k, b in chunks:
                starts.append(j)
                j += 12 + len(b)
            at = rng.choice(starts)
            out[at:at + 4] = struct.pack(">I", rng.choice([0, 0x7FFFFFFF, 0xFFFFFFFF, 1 << 24]))
            return bytes(out), "length"
        return png_join(chunks), label
    return None


def _walk(node, path=()):
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _walk(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _walk(v, path + (i,))


JSON_STRINGS = ["", "x", "sweeps/0001.pcd", "truth/sweeps/0000.pcd", "sweeps", "/nonexistent.pcd",
                "../config.json", "config.json", "log.clf", "sweeps/0000.ply", "a" * 5000,
                "sweeps/../sweeps/0000.pcd", "\u00e9\u0000"]


def _json(d, p, rng):
    doc = json.loads(d)
    paths = list(_walk(doc))
    path = rng.choice(paths[1:] or paths)
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    key = path[-1] if path else None
    old = parent[key] if path else doc
    r = rng.random()
    if r < 0.45:
        if isinstance(old, bool) or not isinstance(old, (int, float)):
            new = rng.choice([1e308, -1, 0, 4294967296, 2147483648, 99999999999999999999, -0.0,
                              float("nan"), float("inf")])
            label = "json-number"
        elif isinstance(old, int):
            new = _count_values(old, rng)
            label = "json-count"
        else:
            new = rng.choice([float("nan"), float("inf"), float("-inf"), -0.0, 1e308, -1e308,
                              99999999999999999999, -1, 4294967296, 2147483648, 5e-324, 0])
            label = "json-float"
    elif r < 0.6:
        new = rng.choice(JSON_STRINGS + [None, True, [], {}, [old, old], str(old)])
        label = "json-type"
    elif r < 0.8 and path:
        if isinstance(parent, list):
            del parent[key]
        else:
            del parent[key]
        return json.dumps(doc, indent=2).encode(), "json-delete"
    elif path and isinstance(parent, list):
        parent.insert(key, parent[key] if rng.random() < 0.7 else parent[rng.randrange(len(parent))])
        if rng.random() < 0.2:
            parent.extend([parent[key]] * rng.choice([10, 1000]))
        return json.dumps(doc, indent=2).encode(), "json-duplicate"
    else:
        new = rng.choice([[old], {"x": old}, [[[[old]]]], None])
        label = "json-wrap"
    if path:
        parent[key] = new
    else:
        doc = new
    return json.dumps(doc, indent=2).encode(), label


STRUCT = {"gz": _gz, "lzf": _lzf, "png": _png, "json": _json}


def mutate(data, profile, rng):
    """One to four stacked mutations of `data`; returns (bytes, label)."""
    labels = []
    rounds = 1 if rng.random() < 0.8 else rng.randint(2, 4)
    for _ in range(rounds):
        out = None
        kind = profile.get("struct")
        if kind and rng.random() < 0.6:
            try:
                res = STRUCT[kind](data, profile, rng)
            except Exception:  # the data no longer parses (an earlier round broke it)
                res = None
            if res is not None:
                out, label = res
        if out is None:
            out, label = _plain(data, profile, rng)
        data = out
        labels.append(label)
    return data, "+".join(labels)
