#!/usr/bin/env bash
# Times `hybridmap planes` (release build) — the whole command: load, extract, classify,
# write — against Open3D's segment_plane loop and detect_planar_patches on the same clouds,
# and reports the accuracy against the simulator's truth where there is one.
#
# Inputs, made here: the embedded office simulated twice (seeds 1 and 2); 1 stop (office_1),
# 4 stops (four rooms) and 16 stops (8 stops of each run, merged by the true poses), about
# 240,000 points per stop; then the real clouds of ../shared/data/clouds when present.
#
# Open3D comes from pip in a virtual environment (PLANES_VENV, default
# /tmp/hybridmap-open3d-venv); it needs libusb-1.0-0 from the system. Open3D's times exclude
# loading the cloud; ours include everything. Our runs for the ratios are made three at a
# time before each of Open3D's runs, so that both are timed over the same minutes of a
# shared machine whose speed changes. Peak memory is /usr/bin/time's %M, from a run of its
# own.
#
# Usage: bench/planes.sh [RUNS]   (default 5 runs of our command; the median is shown)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
cargo build --release --quiet
bin=$PWD/target/release/hybridmap
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

venv=${PLANES_VENV:-/tmp/hybridmap-open3d-venv}
open3d=""
if [ ! -x "$venv/bin/python" ]; then
  echo "creating the Open3D environment in $venv (pip install open3d-cpu) ..."
  python3 -m venv "$venv" && "$venv/bin/pip" install --quiet open3d-cpu || echo "note: could not install Open3D"
fi
if "$venv/bin/python" -c "import open3d" 2>/dev/null; then
  open3d="$venv/bin/python bench/planes_open3d.py"
else
  echo "note: Open3D does not import (is libusb-1.0-0 installed?); its columns stay empty"
fi

echo "simulating the office twice ..."
"$bin" simulate --world office --seed 1 --out "$work/run1" >/dev/null
"$bin" simulate --world office --seed 2 --out "$work/run2" >/dev/null

median() { sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

# time_planes NAME ARGS...: runs `hybridmap planes ARGS --out DIR` $runs times; sets
# wall (median seconds) and peak (MB, from one more run under /usr/bin/time, whose own
# start-up is kept out of the times) and leaves the outputs in $work/NAME.
time_planes() {
  local name=$1
  shift
  last_run=("$bin" planes "$@" --out "$work/$name" --force)
  local walls=()
  for _ in $(seq 1 "$runs"); do
    local t0=$EPOCHREALTIME
    "$bin" planes "$@" --out "$work/$name" --force >"$work/$name.log"
    local t1=$EPOCHREALTIME
    walls+=("$(awk -v a="$t1" -v b="$t0" 'BEGIN {print a - b}')")
  done
  wall=$(printf '%s\n' "${walls[@]}" | median)
  /usr/bin/time -f %M -o "$work/mem" "$bin" planes "$@" --out "$work/$name" --force >"$work/$name.log"
  peak=$(($(cat "$work/mem") / 1024))
}

# accuracy INDEX STOPS...: precision recall labels rectangle errors from --evaluate.
accuracy() {
  local index=$1
  shift
  "$bin" planes "$index" "$@" --out "$work/eval" --force --evaluate >/dev/null
  python3 - "$work/eval/evaluation.json" <<'EOF'
import json, sys
e = json.load(open(sys.argv[1]))
d, r = e["detection"], e.get("room_errors")
rect = f"{r['center_m']*100:.1f}/{max(r['width_m'], r['depth_m'])*100:.1f} cm {r['yaw_deg']:.2f} deg" if r else "-"
print(f"{d['precision']:.2f} {d['recall']:.2f} {e['label_accuracy']:.3f} {rect}")
EOF
}

rows=()
row() { rows+=("$(printf '%-30s %9s %8s %8s %7s %10s %11s %7s %7s  %s' "$@")"); }
row input points ours_s s/Mpoint peakMB o3d_loop_s o3d_patch_s x_loop x_patch "precision recall labels rect(center/size yaw)"

compare() {
  # compare NAME POINTS CLOUD_FOR_OPEN3D ACCURACY [--skip-patches]
  local name=$1 points=$2 cloud=$3 acc=$4 skip=${5:-}
  local loop=- patch=- xl=- xp=-
  if [ -n "$open3d" ]; then
    local o3runs=3
    [ "$points" -gt 2000000 ] && o3runs=1
    local j
    # Our command again, a few runs before each of Open3D's: the ratio is taken over the
    # same minutes.
    j=$($open3d "$cloud" --runs "$o3runs" $skip --ours "${last_run[@]}")
    wall=$(python3 -c "import json,sys; print(json.loads(sys.argv[1])['ours_s'])" "$j")
    loop=$(python3 -c "import json,sys; print(f\"{json.loads(sys.argv[1])['segment_plane_s']:.3f}\")" "$j")
    xl=$(awk -v a="$loop" -v b="$wall" 'BEGIN {printf "%.1f", a / b}')
    if [ -z "$skip" ]; then
      patch=$(python3 -c "import json,sys; print(f\"{json.loads(sys.argv[1])['patches_s']:.3f}\")" "$j")
      xp=$(awk -v a="$patch" -v b="$wall" 'BEGIN {printf "%.1f", a / b}')
    fi
  fi
  local per
  per=$(awk -v a="$wall" -v n="$points" 'BEGIN {printf "%.3f", a * 1000000 / n}')
  row "$name" "$points" "$(printf '%.3f' "$wall")" "$per" "$peak" "$loop" "$patch" "$xl" "$xp" "$acc"
}

points_of() { grep -E '^input' "$work/$1.log" | awk '{print $4}'; }

echo "timing ..."
# One stop (office_1), from the run directory (odometry poses), as a robot would.
time_planes stop1 "$work/run1/sweeps.json" --stops 1
compare "1 stop (office_1)" "$(points_of stop1)" "$work/stop1/segmented.pcd" "$(accuracy "$work/run1/truth/sweeps.json" --stops 1)"
# Four stops in four rooms, merged.
time_planes stops4 "$work/run1/truth/sweeps.json" --stops 1,2,5,8
compare "4 stops" "$(points_of stops4)" "$work/stops4/segmented.pcd" "$(accuracy "$work/run1/truth/sweeps.json" --stops 1,2,5,8)"
# Sixteen stops: eight of each run (the same places scanned twice, other noise).
time_planes stops16 "$work/run1/truth/sweeps.json" "$work/run2/truth/sweeps.json" --stops 0,1,2,3,4,5,6,7
compare "16 stops" "$(points_of stops16)" "$work/stops16/segmented.pcd" "-" --skip-patches

clouds=../shared/data/clouds
if [ -d "$clouds" ]; then
  for f in bobkov_office_room1_labelled pcl_room_scan1 pcl_sac_plane_test; do
    time_planes "$f" "$clouds/$f.pcd"
    compare "$f" "$(points_of "$f")" "$clouds/$f.pcd" "-"
  done
else
  echo "note: $clouds is absent: the real clouds are skipped"
fi

# Every stop of both runs on its own (as the robot scans), the detections pooled per run.
pooled() {
  local run=$1 stops
  stops=$(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['stops']))" "$run/truth/sweeps.json")
  for s in $(seq 0 $((stops - 1))); do
    "$bin" planes "$run/truth/sweeps.json" --stops "$s" --out "$work/pool$s" --force --evaluate >/dev/null
  done
  python3 - "$work" "$stops" <<'EOF'
import json, sys
work, n = sys.argv[1], int(sys.argv[2])
c = f = t = 0
labels = []
for s in range(n):
    e = json.load(open(f"{work}/pool{s}/evaluation.json"))
    d = e["detection"]
    c, f, t = c + d["correct"], f + d["found"], t + d["truth"]
    labels.append(e["label_accuracy"])
print(f"precision {c / f:.3f} recall {c / t:.3f} ({c} correct of {f} found, {t} true) labels >= {min(labels):.3f}")
EOF
}
pool1=$(pooled "$work/run1")
pool2=$(pooled "$work/run2")

echo
printf '%s\n' "${rows[@]}"
echo
echo "office, every stop on its own, pooled (Hoover et al., 80% overlap, planes of >= 400 points):"
echo "  seed 1: $pool1"
echo "  seed 2: $pool2"
echo
echo "ours: median wall time of the whole command (load, extract, classify, write): with Open3D, of"
echo "the runs made three at a time before each of Open3D's runs; otherwise of $runs runs;"
echo "s/Mpoint: ours per million points (flat = linear cost); x_*: Open3D's time / ours (Open3D"
echo "without loading; 16 stops: one Open3D run, no planar patches)."
