#!/usr/bin/env python3
"""Turn rbpf-slam's output folder into a TUM trajectory with one pose per laser scan.

rbpf-slam (MRPT 2.5.x) writes, at the end of a run, `most_likely_path.txt`: the path of the
particle with the largest weight, as `x y yaw` (3 decimals), one pose more than the number of
particle-filter updates (the first is the initial pose). The filter only runs on a rawlog
entry when the odometry travelled since the last update exceeds `localizeLinDistance` /
`localizeAngDistance_deg`, or when the entry is inserted into the map (`insertionLinDistance`
/ `insertionAngDistance_deg`), and always on the first entry
(CMetricMapBuilderRBPF::processActionObservation). This script replays that decision on the
odometry increments that carmen2rawlog wrote to its index file, checks it against what
rbpf-slam logged (the number of path poses, and the per-step "inserted" flag of
log_times.txt), and gives every scan the pose of its last filter update composed with the
odometry travelled since (what the best particle would have said at that scan, with its
final, resampled history).

It also writes the filter's online estimate (log_estimated_path.txt: the weighted mean of
the particles at each step, plus the odometry since the last update) with --online.

Usage: path2tum.py INDEX RBPF_OUT_DIR CONFIG.ini OUT.tum [--kinds F] [--online OUT2.tum]
"""
import argparse
import configparser
import math
import os
import struct
import sys


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def compose(a, b):
    """SE(2) a * b, poses as (x, y, theta)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap(a[2] + b[2]))


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], wrap(-a[2]))


def f32(v):
    return struct.unpack("f", struct.pack("f", v))[0]


def strip_comment(v):
    for mark in ("//", "#", ";"):
        i = v.find(mark)
        if i >= 0:
            v = v[:i]
    return v.strip()


def read_thresholds(ini_path):
    cp = configparser.ConfigParser(strict=False, interpolation=None, inline_comment_prefixes=None)
    cp.optionxform = str
    with open(ini_path) as f:
        cp.read_string(f.read())
    sec = cp["MappingApplication"]

    def get(name, default):
        return float(strip_comment(sec[name])) if name in sec else default

    # Defaults as in CMetricMapBuilderRBPF::TConstructionOptions (MRPT 2.5), which keeps
    # the thresholds as floats: round them the same way.
    return tuple(
        f32(v)
        for v in (
            get("insertionLinDistance", 1.0),
            math.radians(get("insertionAngDistance_deg", 30.0)),
            get("localizeLinDistance", 0.4),
            math.radians(get("localizeAngDistance_deg", 10.0)),
        )
    )


def read_index(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            t = line.split()
            rows.append(
                dict(
                    step=int(t[0]),
                    kind=t[1],
                    stamp=t[2],
                    odom=(float(t[3]), float(t[4]), float(t[5])),
                    inc=(float(t[6]), float(t[7]), float(t[8])),
                )
            )
    return rows


def read_numbers(path, min_cols):
    out = []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t or t[0].startswith("%") or t[0].startswith("#") or len(t) < min_cols:
                continue
            out.append([float(v) for v in t])
    return out


def replay(rows, ins_lin, ins_ang, loc_lin, loc_ang):
    """The steps at which rbpf-slam ran its filter, and those at which it inserted the scan."""
    first = True
    loc = (0.0, 0.0, 0.0)
    ins = (0.0, 0.0, 0.0)
    pf_steps, inserted = [], []
    for r in rows:
        loc = compose(loc, r["inc"])
        ins = compose(ins, r["inc"])
        do_loc = first or math.hypot(loc[0], loc[1]) > loc_lin or abs(loc[2]) > loc_ang
        do_map = first or math.hypot(ins[0], ins[1]) > ins_lin or abs(ins[2]) > ins_ang
        if do_map:
            do_loc = True
        if do_loc:
            loc = (0.0, 0.0, 0.0)
            pf_steps.append(r["step"])
        if do_map:
            ins = (0.0, 0.0, 0.0)
            first = False
        inserted.append(1 if do_map else 0)
    return pf_steps, inserted


def tum_line(stamp, p):
    return "%s %.6f %.6f 0 0 0 %.9f %.9f\n" % (stamp, p[0], p[1], math.sin(p[2] / 2), math.cos(p[2] / 2))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("index")
    ap.add_argument("rbpf_dir")
    ap.add_argument("ini")
    ap.add_argument("out")
    ap.add_argument("--kinds", default="F", help="scan kinds to write: F (FLASER), R (RLASER), FR")
    ap.add_argument("--online", help="also write the online estimate (log_estimated_path.txt) here")
    a = ap.parse_args()

    rows = read_index(a.index)
    path = read_numbers(os.path.join(a.rbpf_dir, "most_likely_path.txt"), 3)
    steps_run = read_numbers(os.path.join(a.rbpf_dir, "log_times.txt"), 4)
    if len(steps_run) != len(rows):
        sys.exit(
            "path2tum: rbpf-slam processed %d steps but the rawlog has %d entries (crash?)"
            % (len(steps_run), len(rows))
        )

    pf_steps, inserted = replay(rows, *read_thresholds(a.ini))
    logged_inserted = [int(r[3]) for r in steps_run]
    if len(path) != len(pf_steps) + 1 or inserted != logged_inserted:
        bad = sum(1 for x, y in zip(inserted, logged_inserted) if x != y)
        sys.exit(
            "path2tum: cannot map the path to the scans: %d path poses for %d replayed filter "
            "updates, %d insertion flags differ from log_times.txt" % (len(path), len(pf_steps), bad)
        )

    # Pose of each step: last filter update's pose (path[i + 1] for the i-th update) composed
    # with the odometry travelled since that update.
    key_of_step = {}
    for i, s in enumerate(pf_steps):
        key_of_step[s] = (path[i + 1][0], path[i + 1][1], path[i + 1][2])
    n_written = 0
    with open(a.out + ".tmp", "w") as f:
        f.write("# rbpf-slam most likely path, one pose per scan: timestamp tx ty tz qx qy qz qw\n")
        key, key_odom = None, None
        for r in rows:
            if r["step"] in key_of_step:
                key, key_odom = key_of_step[r["step"]], r["odom"]
            pose = compose(key, compose(inverse(key_odom), r["odom"]))
            if r["kind"] in a.kinds:
                f.write(tum_line(r["stamp"], pose))
                n_written += 1
    os.replace(a.out + ".tmp", a.out)

    if a.online:
        est = read_numbers(os.path.join(a.rbpf_dir, "log_estimated_path.txt"), 5)
        with open(a.online + ".tmp", "w") as f:
            f.write("# rbpf-slam online estimate (particle mean) per scan: timestamp tx ty tz qx qy qz qw\n")
            for r, e in zip(rows, est):
                if int(e[0]) != r["step"]:
                    sys.exit("path2tum: log_estimated_path.txt is out of step at %d" % r["step"])
                if r["kind"] in a.kinds:
                    f.write(tum_line(r["stamp"], (e[1], e[2], e[4])))
        os.replace(a.online + ".tmp", a.online)

    print(
        "path2tum: %d steps, %d filter updates, %d map insertions; %d poses written to %s"
        % (len(rows), len(pf_steps), sum(inserted), n_written, a.out)
    )


if __name__ == "__main__":
    main()
