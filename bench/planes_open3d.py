#!/usr/bin/env python3
"""Times Open3D's plane extraction on a point cloud, for bench/planes.sh.

Two methods, as people use them:
  segment_plane loop     RANSAC (3 cm, 1000 iterations) repeatedly, the inliers removed each
                         time, until a plane has fewer than 400 points or 30 were found;
  detect_planar_patches  Open3D's robust planar patch detector (Araujo & Oliveira 2020),
                         on normals estimated from 30 neighbours (the estimate is timed too).

Prints one JSON object: the median wall time of each method (seconds, loading excluded) and
the planes found. With --ours COMMAND..., the command is run (and timed, whole) a few times
before each of Open3D's runs, and its median is printed too: the two are then measured side
by side over the same minutes, which on a shared machine of changing speed is the fair ratio.

Usage: planes_open3d.py CLOUD.pcd [--runs N] [--skip-patches] [--ours-per-run K] [--ours COMMAND...]
"""

import argparse
import json
import statistics
import subprocess
import time

import numpy as np
import open3d as o3d


def segment_plane_loop(pcd):
    rest = pcd
    planes = 0
    while planes < 30 and len(rest.points) >= 400:
        _, inliers = rest.segment_plane(distance_threshold=0.03, ransac_n=3, num_iterations=1000)
        if len(inliers) < 400:
            break
        planes += 1
        rest = rest.select_by_index(inliers, invert=True)
    return planes


def planar_patches(pcd):
    pcd = o3d.geometry.PointCloud(pcd)
    pcd.estimate_normals(search_param=o3d.geometry.KDTreeSearchParamKNN(30))
    patches = pcd.detect_planar_patches(
        normal_variance_threshold_deg=60,
        coplanarity_deg=75,
        outlier_ratio=0.75,
        min_plane_edge_length=0,
        min_num_points=0,
        search_param=o3d.geometry.KDTreeSearchParamKNN(knn=30),
    )
    return len(patches)


def timed(f, pcd, runs, ours):
    """Median seconds of `runs` runs of f(pcd) and its result; `ours()` runs before each."""
    times, found = [], 0
    for _ in range(runs):
        ours()
        t = time.perf_counter()
        found = f(pcd)
        times.append(time.perf_counter() - t)
    return statistics.median(times), found


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cloud")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--skip-patches", action="store_true")
    ap.add_argument("--ours-per-run", type=int, default=3)
    ap.add_argument("--ours", nargs=argparse.REMAINDER, default=[])
    a = ap.parse_args()
    ours_times = []

    def ours():
        for _ in range(a.ours_per_run if a.ours else 0):
            t = time.perf_counter()
            subprocess.run(a.ours, check=True, stdout=subprocess.DEVNULL)
            ours_times.append(time.perf_counter() - t)

    o3d.utility.random.seed(1)
    pcd = o3d.io.read_point_cloud(a.cloud)
    pts = np.asarray(pcd.points)
    pcd = pcd.select_by_index(np.flatnonzero(np.isfinite(pts).all(axis=1)))
    out = {"points": len(pcd.points)}
    out["segment_plane_s"], out["segment_plane_planes"] = timed(segment_plane_loop, pcd, a.runs, ours)
    if not a.skip_patches:
        out["patches_s"], out["patches_planes"] = timed(planar_patches, pcd, a.runs, ours)
    if ours_times:
        out["ours_s"], out["ours_runs"] = statistics.median(ours_times), len(ours_times)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
