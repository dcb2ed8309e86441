"""The readers under test: for each, its seeds, how it is mutated, and the command that
reaches it. `prepare` lays one case out in a directory and gives its command line.

Argument templates: {in} the mutated input (or the YAML naming a mutated PGM), {out} a fresh
output folder, {run} the case's copy of the small run, {seeds} the seeds directory.
"""

import os
import re
import shlex
import shutil

from formats import pcd_text_end, pgm_header_end, ply_text_end

M = re.M
PCD_COUNTS = [re.compile(rb"^(?:WIDTH|HEIGHT|POINTS)[ \t]+(\d+)", M),
              re.compile(rb"^(?:SIZE|COUNT)[ \t]+(?:\d+[ \t]+)*?(\d+)", M)]
PLY_COUNTS = [re.compile(rb"^element[ \t]+\S+[ \t]+(\d+)", M)]
CARMEN_COUNTS = [re.compile(rb"^(?:FLASER|RLASER)[ \t]+(\d+)", M)]
YAML_SPECIALS = [b".nan", b".inf", b"-.inf", b"~", b"null", b"true", b"[]", b"0x7fffffff"]
TOML_SPECIALS = [b"+nan", b"-nan", b"+inf", b"1e400", b'"x"', b"[]", b"true", b"0x7fffffffffffffff"]
JSON_SPECIALS = [b"NaN", b"Infinity", b"-Infinity", b"null", b'"x"', b"[]", b"{}", b"1e400"]


def _pgm_text(d):
    return len(d) if d.startswith(b"P2") else pgm_header_end(d)


def _pgm_binary(d):
    return None if d.startswith(b"P2") else pgm_header_end(d)


TEXT = {"lines": True}
PCD_BIN = {"text": pcd_text_end, "binary": pcd_text_end, "counts": PCD_COUNTS, "lines": True}

# name: (seed variants [(kind, seed path in the seeds dir)], extension, profile, command)
READERS = {
    "carmen": ([("file", "log.clf")], "clf", dict(TEXT, counts=CARMEN_COUNTS),
               "slam {in} --out {out} --particles 4"),
    "carmen_gz": ([("file", "log.clf.gz")], "clf.gz",
                  dict(TEXT, counts=CARMEN_COUNTS, struct="gz"), "slam {in} --out {out} --particles 4"),
    "pcd_ascii": ([("file", "cloud_ascii.pcd")], "pcd", dict(TEXT, counts=PCD_COUNTS),
                  "planes {in} --out {out}"),
    "pcd_binary": ([("file", "cloud_binary.pcd")], "pcd", PCD_BIN, "planes {in} --out {out}"),
    "pcd_compressed": ([("file", "cloud_compressed.pcd")], "pcd",
                       dict(PCD_BIN, struct="lzf", binary=lambda d: pcd_text_end(d) + 8),
                       "planes {in} --out {out}"),
    "ply_ascii": ([("file", "cloud_ascii.ply")], "ply",
                  dict(TEXT, counts=PLY_COUNTS + [re.compile(rb"^(\d+) \d+ \d+ \d+\s*$", M)]),
                  "planes {in} --out {out}"),
    "ply_binary": ([("file", "cloud_binary_little_endian.ply"), ("file", "cloud_binary_big_endian.ply")],
                   "ply", {"text": ply_text_end, "binary": ply_text_end, "counts": PLY_COUNTS,
                           "lines": True}, "planes {in} --out {out}"),
    "xyz": ([("file", "cloud.xyz")], "xyz", TEXT, "planes {in} --out {out}"),
    "mapserver_yaml": ([("yaml", "map/map.yaml")], "yaml", dict(TEXT, specials=YAML_SPECIALS),
                       "rooms {in} --out {out}"),
    "mapserver_pgm": ([("pgm", "map/map.pgm"), ("pgm", "map/map_p2.pgm")], "pgm",
                      {"text": _pgm_text, "binary": _pgm_binary, "lines": True},
                      "rooms {in} --out {out}"),
    "png": ([("file", "plan_%s.png" % k) for k in ("grey8", "rgb8", "rgba8", "grey16", "palette")],
            "png", {"textual": False, "struct": "png"}, "rooms {in} --out {out}"),
    "tum": ([("file", "est.tum")], "tum", TEXT, "eval trajectory {in} {seeds}/truth.tum"),
    "world": ([("file", "office.toml"), ("file", "small.toml")], "toml",
              dict(TEXT, specials=TOML_SPECIALS),
              "simulate --world {in} --config {seeds}/worldcfg.toml --seed 1 --out {out}"),
    "plan": ([("yaml", "map/map.yaml"), ("pgm", "map/map.pgm")], None,
             dict(TEXT, specials=YAML_SPECIALS),
             "simulate --world {in} --config {seeds}/worldcfg.toml --seed 1 --out {out}"),
    "sweeps": ([("run", "small_run/sweeps.json")], "json",
               dict(TEXT, struct="json", specials=JSON_SPECIALS, bytes=b"[{"),
               "map {run} --out {out} --force --config {seeds}/mapcfg.toml"),
    "config": ([("run", "small_run/config.json")], "json",
               dict(TEXT, struct="json", specials=JSON_SPECIALS, bytes=b"[{"),
               "map {run} --out {out} --force --config {seeds}/mapcfg.toml"),
}
# The PGM variants of `plan` take the PGM profile.
PGM_PROFILE = READERS["mapserver_pgm"][2]


def select(spec):
    """Reader names from a space-separated list: a name selects itself and the readers
    named `<name>_...` (`pcd` = pcd_ascii, pcd_binary, pcd_compressed)."""
    if not spec:
        return list(READERS)
    out = []
    for word in spec.split():
        hits = [r for r in READERS if r == word or r.startswith(word + "_")]
        if not hits:
            raise SystemExit("unknown reader `%s` (readers: %s)" % (word, " ".join(READERS)))
        out += [h for h in hits if h not in out]
    return out


def variant(reader, rng, index=None):
    """(kind, seed path, extension, profile) of one case: a seed variant drawn by `rng`,
    or the one at `index`."""
    variants, ext, profile, _ = READERS[reader]
    kind, seed = rng.choice(variants) if index is None else variants[index]
    if kind == "pgm":
        return kind, seed, "pgm", PGM_PROFILE
    if kind == "yaml":
        return kind, seed, "yaml", profile
    return kind, seed, ext, profile


class Case:
    """One laid-out case: `argv` to run, `kept` the case's own files (copied beside the
    finding), `companions` {name: seed file} a finding's folder needs too, and `repro(dir,
    binary)` the shell command that reproduces it from the finding's folder."""


def prepare(reader, kind, seed, ext, name, data, case_dir, seeds):
    command = READERS[reader][3]
    c = Case()
    c.kept, c.companions = [], {}
    filename = "%s.%s" % (name, ext)
    if kind == "file":
        _write(os.path.join(case_dir, filename), data)
        c.kept, inp = [filename], filename
    elif kind == "yaml":
        # A mutated YAML; the seed's PGM beside it under the name it gives.
        _write(os.path.join(case_dir, filename), data)
        c.kept, inp = [filename], filename
        c.companions["map.pgm"] = os.path.join(seeds, "map", "map.pgm")
    elif kind == "pgm":
        # A mutated PGM; a YAML naming it.
        with open(os.path.join(seeds, "map", "map.yaml")) as f:
            yaml = f.read().replace("map.pgm", filename)
        _write(os.path.join(case_dir, filename), data)
        _write(os.path.join(case_dir, name + ".yaml"), yaml.encode())
        c.kept, inp = [filename, name + ".yaml"], name + ".yaml"
    else:
        # A mutated sweeps.json or config.json inside a copy of the small run.
        run = os.path.join(case_dir, "run")
        shutil.copytree(os.path.join(seeds, "small_run"), run)
        _write(os.path.join(run, os.path.basename(seed)), data)
        _write(os.path.join(case_dir, filename), data)
        c.kept, inp = [filename], None

    def args(where, out):
        fields = {"in": os.path.join(where, inp) if inp else "", "out": out, "seeds": seeds,
                  "run": os.path.join(where, "run")}
        return [a.format(**fields) for a in command.split()]

    c.argv = args(case_dir, os.path.join(case_dir, "out"))

    def repro(where, binary):
        if kind != "run":
            line = " ".join(shlex.quote(a) for a in [binary] + args(where, "@OUT@"))
            return line.replace("@OUT@", "$(mktemp -d)/out")
        finding = shlex.quote(os.path.join(where, filename))
        rest = " ".join('"%s"' % a if a.startswith("$d") else shlex.quote(a) for a in args("$d", "$d/out"))
        return 'd=$(mktemp -d) && cp -r %s/small_run "$d/run" && cp %s "$d/run/%s" && %s %s' % (
            shlex.quote(seeds), finding, os.path.basename(seed), shlex.quote(binary), rest)

    c.repro = repro
    return c


def _write(path, data):
    with open(path, "wb") as f:
        f.write(data)
