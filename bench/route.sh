#!/usr/bin/env bash
# Navigation on the maps `hybridmap map` builds, against the truth: on each world, PAIRS
# random start and goal pairs in different true rooms (at least 0.5 m from any true
# obstacle, reachable in the truth), planned with `hybridmap route`'s planner on the hybrid
# grid and on the planar grid alone; the share found, false blocks (reachable in truth,
# declared unreachable by the map), routes colliding with true obstacles in the 0-1.2 m
# band, path length over the optimum on the truth (median / 95th percentile), and the time
# per query next to a whole-building grid A* (no graph) on the same grid and queries.
#
# Worlds: the embedded office and lab_floor, and where ../shared/data/floorplans exists
# two of its furnished plans no one tuned on (Freiburg52, lab_d).
#
# Usage: bench/route.sh [PAIRS]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
pairs=${1:-200}
[ -n "${HYBRIDMAP_BIN:-}" ] || cargo build --release --quiet   # HYBRIDMAP_BIN: a binary built elsewhere
bin=${HYBRIDMAP_BIN:-$PWD/target/release/hybridmap}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

worlds=(office lab_floor)
plans=../shared/data/floorplans
if [ -d "$plans" ]; then
  worlds+=("$plans/Freiburg52_scan.png" "$plans/lab_d_scan.png")
else
  echo "SKIPPED the floor plans: no $plans"
fi
for world in "${worlds[@]}"; do
  name=$(basename "$world" .png)
  run=$work/run_$name
  case $world in
    *.png) "$bin" simulate --world "$world" --plan-furniture "${world%.png}_furnitures.png" --out "$run" --force >/dev/null 2>&1 ;;
    *) "$bin" simulate --world "$world" --out "$run" --force >/dev/null 2>&1 ;;
  esac
  "$bin" map "$run" --out "$work/map_$name" --force >/dev/null 2>&1
  echo "== $name"
  "$bin" eval route "$work/map_$name" "$run" --pairs "$pairs"
done
echo
echo "targets: hybrid 0 colliding where observed; found >= 99 %, blocked <= 1 %; length <= 1.05 (median), <= 1.15 (p95); <= 2 ms median per query and >= 10x faster than the A*"
