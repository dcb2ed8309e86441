"""Seed inputs of every reader, made with the binary itself (and converted here), so that a
fuzz run depends on nothing but the binary and the embedded office world's text.

The seeds directory, once written:
  office_run/, small_run/   `simulate` runs (office; a two-room world) with few 3D points
  log.clf, log.clf.gz       the office log cut to its first 300 lines (CARMEN)
  cloud_*.pcd|ply, cloud.xyz one stop of the office run in every cloud format
  map/map.yaml, map/map.pgm `slam` of the small run (map_server; P5), map/map_p2.pgm (P2)
  plan_*.png                the same map as PNGs: grey 8/16-bit, RGB, RGBA, palette
  est.tum, truth.tum        `slam`'s trajectory of the small run and the run's truth
  office.toml, small.toml   world files; simcfg.toml (the seeds' runs), worldcfg.toml and mapcfg.toml (the cases)
"""

import gzip
import os
import shutil
import struct
import subprocess

from formats import PCD_STRUCT, lzf_compress, pcd_split, png_file, read_pgm

# Few 3D points per stop: simulate and planes stay fast.
SIMCFG = "[rotating]\nsweeps = 1\npan_steps = 60\nfan_beams = 101\n"
# Planar scans at 2 Hz of 61 beams too: a world case (a tour of the office) in 0.3 s
# instead of 2 s. The seeds' own runs keep the full planar scanner.
WORLDCFG = SIMCFG + "[planar]\nbeams = 61\nrate_hz = 2.0\n"
# Two particles and no pose graph: `map` on the small run in 0.2 s (its log is not what
# the sweeps.json and config.json cases mutate).
MAPCFG = "[slam]\nparticles = 2\n[slam.graph]\nenabled = false\n"
SMALL_WORLD = """\
# Two rooms joined by a door, one scan stop each: a short tour for `map`.
name = "small"
wall_thickness_m = 0.12
ceiling_z_m = 2.8
start = [1.0, 2.0, 0.0]

[[rooms]]
name = "room_a"
kind = "office"
polygon = [[0, 0], [4, 0], [4, 4], [0, 4]]
scan_stops = [[2.0, 2.0]]

[[rooms]]
name = "room_b"
kind = "office"
polygon = [[4, 0], [8, 0], [8, 4], [4, 4]]
scan_stops = [[6.0, 2.0]]

[[walls]]
from = [0, 0]
to = [8, 0]
thickness_m = 0.24
[[walls]]
from = [8, 0]
to = [8, 4]
[[walls]]
from = [8, 4]
to = [0, 4]
[[walls]]
from = [0, 4]
to = [0, 0]
[[walls]]
from = [4, 0]
to = [4, 4]

[[doors]]
center = [4.0, 2.0]
width_m = 1.0

[[furniture]]
kind = "desk"
at = [1.2, 0.54]
yaw_deg = 180
"""
LOG_LINES = 300


def _run(argv):
    r = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if r.returncode != 0:
        raise RuntimeError("seed command failed (%d): %s\n%s" % (
            r.returncode, " ".join(argv), r.stderr.decode(errors="replace")[-2000:]))


def _write(path, data):
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def _read_pcd(path):
    """(header dict, field specs [(name, type, size, count)], rows) of a binary PCD."""
    with open(path, "rb") as f:
        data = f.read()
    lines, start = pcd_split(data)
    head = {}
    for line in lines:
        if line and not line.startswith("#"):
            key, _, rest = line.partition(" ")
            head[key] = rest.split()
    assert head["DATA"] == ["binary"], path
    fields = list(zip(head["FIELDS"], head["TYPE"], map(int, head["SIZE"]), map(int, head["COUNT"])))
    fmt = "<" + "".join(PCD_STRUCT[(t, s)] * c for _, t, s, c in fields)
    n = int(head["POINTS"][0])
    rows = list(struct.iter_unpack(fmt, data[start:start + n * struct.calcsize(fmt)]))
    return head, fields, rows


def _pcd_header(head, encoding):
    keys = ["VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS"]
    text = "# .PCD v0.7 - Point Cloud Data file format\n"
    text += "".join("%s %s\n" % (k, " ".join(head[k])) for k in keys)
    return (text + "DATA %s\n" % encoding).encode()


def _value(v):
    return "%.9g" % v if isinstance(v, float) else str(v)


def _clouds(src, seeds):
    """Every cloud format from one binary PCD: PCD ascii / binary / binary_compressed, PLY
    ascii / binary little and big endian (with a face element), XYZ."""
    head, fields, rows = _read_pcd(src)
    shutil.copy(src, os.path.join(seeds, "cloud_binary.pcd"))
    ascii_rows = "".join(" ".join(map(_value, r)) + "\n" for r in rows)
    _write(os.path.join(seeds, "cloud_ascii.pcd"), _pcd_header(head, "ascii") + ascii_rows.encode())
    # binary_compressed: field-major data, LZF, behind its compressed and raw sizes.
    raw = bytearray()
    col = 0
    for _, t, s, c in fields:
        fmt = "<" + PCD_STRUCT[(t, s)] * c
        for r in rows:
            raw += struct.pack(fmt, *r[col:col + c])
        col += c
    packed = lzf_compress(bytes(raw))
    _write(os.path.join(seeds, "cloud_compressed.pcd"), _pcd_header(head, "binary_compressed")
           + struct.pack("<II", len(packed), len(raw)) + packed)
    # PLY: x y z float, sweep uchar, the viewpoint comment, two triangles.
    faces = [(0, 1, 2), (2, 3, 0)]

    def ply_header(fmt):
        return ("ply\nformat %s 1.0\ncomment made by the hybridmap fuzz harness\n"
                "comment hybridmap viewpoint %s\nelement vertex %d\nproperty float x\n"
                "property float y\nproperty float z\nproperty uchar sweep\nelement face %d\n"
                "property list uchar int vertex_indices\nend_header\n" % (
                    fmt, " ".join(head["VIEWPOINT"]), len(rows), len(faces))).encode()

    text = "".join("%.9g %.9g %.9g %d\n" % r[:4] for r in rows)
    text += "".join("3 %d %d %d\n" % f for f in faces)
    _write(os.path.join(seeds, "cloud_ascii.ply"), ply_header("ascii") + text.encode())
    for name, order in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
        body = b"".join(struct.pack(order + "fffB", *r[:4]) for r in rows)
        body += b"".join(struct.pack(order + "Biii", 3, *f) for f in faces)
        _write(os.path.join(seeds, "cloud_%s.ply" % name), ply_header(name) + body)
    xyz = "# x y z sweep: one stop of the simulated office\n" + ascii_rows
    _write(os.path.join(seeds, "cloud.xyz"), xyz)


def _pngs(pgm, seeds):
    with open(pgm, "rb") as f:
        w, h, px = read_pgm(f.read())
    grey = [px[y * w:(y + 1) * w] for y in range(h)]
    # A palette of 256 greys: index = grey value.
    palette = b"".join(bytes((v, v, v)) for v in range(256))
    kinds = {
        "grey8": (8, 0, grey, 1, None),
        "rgb8": (8, 2, [bytes(v for p in r for v in (p, p, p)) for r in grey], 3, None),
        "rgba8": (8, 6, [bytes(v for p in r for v in (p, p, p, 255)) for r in grey], 4, None),
        "grey16": (16, 0, [b"".join(struct.pack(">H", p * 257) for p in r) for r in grey], 2, None),
        "palette": (8, 3, grey, 1, palette),
    }
    for name, (depth, colour, rows, bpp, pal) in kinds.items():
        _write(os.path.join(seeds, "plan_%s.png" % name), png_file(w, h, depth, colour, rows, bpp, pal))


def make_seeds(binary, seeds, repo):
    """Writes the seeds directory (replacing it) and returns it."""
    if os.path.exists(seeds):
        shutil.rmtree(seeds)
    os.makedirs(seeds)
    p = lambda *a: os.path.join(seeds, *a)
    _write(p("simcfg.toml"), SIMCFG)
    _write(p("worldcfg.toml"), WORLDCFG)
    _write(p("mapcfg.toml"), MAPCFG)
    _write(p("small.toml"), SMALL_WORLD)
    shutil.copy(os.path.join(repo, "crates/world/worlds/office.toml"), p("office.toml"))
    _run([binary, "simulate", "--world", "office", "--config", p("simcfg.toml"), "--seed", "1",
          "--out", p("office_run")])
    _run([binary, "simulate", "--world", p("small.toml"), "--config", p("simcfg.toml"), "--seed",
          "1", "--out", p("small_run")])
    with open(p("office_run", "log.clf"), "rb") as f:
        log = b"".join(f.readlines()[:LOG_LINES])
    _write(p("log.clf"), log)
    _write(p("log.clf.gz"), gzip.compress(log, mtime=0))
    _clouds(p("office_run", "sweeps", "0001.pcd"), seeds)
    _run([binary, "slam", p("small_run", "log.clf"), "--out", p("slam_small")])
    os.makedirs(p("map"))
    shutil.copy(p("slam_small", "map.yaml"), p("map", "map.yaml"))
    shutil.copy(p("slam_small", "map.pgm"), p("map", "map.pgm"))
    with open(p("map", "map.pgm"), "rb") as f:
        w, h, px = read_pgm(f.read())
    p2 = "P2\n# the slam map as text\n%d %d\n255\n" % (w, h)
    p2 += "".join(" ".join(map(str, px[i:i + 17])) + "\n" for i in range(0, len(px), 17))
    _write(p("map", "map_p2.pgm"), p2)
    _pngs(p("map", "map.pgm"), seeds)
    shutil.copy(p("slam_small", "trajectory.tum"), p("est.tum"))
    shutil.copy(p("small_run", "truth", "trajectory.tum"), p("truth.tum"))
    return seeds
