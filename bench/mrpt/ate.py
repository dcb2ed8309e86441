#!/usr/bin/env python3
"""Quick absolute trajectory error of an estimated TUM trajectory against a reference one.

Poses are associated by timestamp (nearest within --max-dt seconds), the estimate is
aligned to the reference by the SE(2) rigid transform (rotation about z + translation, no
scale) that minimises the squared position error (closed-form Umeyama/Kabsch in 2D), and the
script prints the RMSE of the positions and of the headings after alignment.

Usage: ate.py REFERENCE.tum ESTIMATE.tum [--max-dt 0.001]
Output (one line): `ate_rmse_m=... ate_max_m=... heading_rmse_deg=... matched=N/M`
"""
import argparse
import math
import sys

import numpy as np


def read_tum(path):
    stamps, xy, yaw = [], [], []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t or t[0].startswith("#") or len(t) < 8:
                continue
            v = [float(x) for x in t[:8]]
            qx, qy, qz, qw = v[4:8]
            stamps.append(v[0])
            xy.append((v[1], v[2]))
            yaw.append(math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)))
    return np.array(stamps), np.array(xy), np.array(yaw)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("reference")
    ap.add_argument("estimate")
    ap.add_argument("--max-dt", type=float, default=1e-3)
    a = ap.parse_args()

    rs, rxy, ryaw = read_tum(a.reference)
    es, exy, eyaw = read_tum(a.estimate)
    if len(rs) == 0 or len(es) == 0:
        sys.exit("ate.py: empty trajectory")
    order = np.argsort(rs)
    rs, rxy, ryaw = rs[order], rxy[order], ryaw[order]
    pos = np.clip(np.searchsorted(rs, es), 1, len(rs) - 1)
    nearer = np.where(np.abs(rs[pos - 1] - es) <= np.abs(rs[pos] - es), pos - 1, pos)
    ok = np.abs(rs[nearer] - es) <= a.max_dt
    ri = nearer[ok]
    P, Q = exy[ok], rxy[ri]  # estimate, reference
    if len(P) < 2:
        sys.exit("ate.py: fewer than 2 associated poses")

    mp, mq = P.mean(axis=0), Q.mean(axis=0)
    H = (P - mp).T @ (Q - mq)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    t = mq - R @ mp
    err = np.linalg.norm((P @ R.T + t) - Q, axis=1)
    dyaw = np.arctan2(np.sin(eyaw[ok] + math.atan2(R[1, 0], R[0, 0]) - ryaw[ri]),
                      np.cos(eyaw[ok] + math.atan2(R[1, 0], R[0, 0]) - ryaw[ri]))
    print(
        "ate_rmse_m=%.4f ate_max_m=%.4f heading_rmse_deg=%.3f matched=%d/%d"
        % (math.sqrt(np.mean(err**2)), err.max(), math.degrees(math.sqrt(np.mean(dyaw**2))),
           len(P), len(es))
    )


if __name__ == "__main__":
    main()
