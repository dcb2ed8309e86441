#!/usr/bin/env bash
# The whole pipeline (`hybridmap map`) on simulated worlds against their truth, the hybrid
# map side by side with 2D alone (the planar SLAM grid and the rooms found on it): pose
# ATE, rooms and doors found, room rectangle IoU (min and mean), wall recall by length,
# table tops and their height error, and the wall time (median of RUNS) and peak memory of
# `map`, and of `demo` (simulate + map) on the default office.
#
# Worlds: the embedded office, the office with its people walking (`--people`: how many of
# the cells people were seen in end up as obstacles), lab_floor, and the ten floor plans of
# ../shared/data/floorplans where that folder exists, each furnished from its
# `_furnitures.png` variant, segmented into rooms and scanned once per room (their truth
# rooms are the plan's own segmentation; `map` is timed once on each, as it takes up to a
# minute on the large ones).
#
# Usage: bench/map.sh [RUNS]   (default 3)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
[ -n "${HYBRIDMAP_BIN:-}" ] || cargo build --release --quiet   # HYBRIDMAP_BIN: a binary built elsewhere
bin=${HYBRIDMAP_BIN:-$PWD/target/release/hybridmap}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

median() { sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

worlds=(office office+people lab_floor)
plans=../shared/data/floorplans
if [ -d "$plans" ]; then
  for f in "$plans"/*_furnitures.png; do worlds+=("plan:${f%_furnitures.png}.png"); done
else
  echo "SKIPPED the floor plans: no $plans"
fi

printf "%-13s %-8s %7s %7s %7s %13s %9s %13s %9s %8s %7s %8s\n" \
  world map ATE_cm rooms doors "IoU_min/mean" walls_% tables "height_cm" "time_s" "RSS_MiB" people
for world in "${worlds[@]}"; do
  name=$world
  n=$runs
  case $world in
    plan:*) name=$(basename "${world#plan:}" .png); name=${name%_scan} ;;
  esac
  run=$work/run_$name
  case $world in
    *+people) "$bin" simulate --world "${world%+people}" --people --out "$run" --force >/dev/null 2>&1 ;;
    plan:*)
      plan=${world#plan:}
      "$bin" simulate --world "$plan" --plan-furniture "${plan%.png}_furnitures.png" --out "$run" --force >/dev/null 2>&1
      n=1 ;;
    *) "$bin" simulate --world "$world" --out "$run" --force >/dev/null 2>&1 ;;
  esac
  times=()
  for _ in $(seq 1 "$n"); do
    /usr/bin/time -f '%e %M' -o "$work/t" "$bin" map "$run" --out "$work/map_$name" --force >"$work/log_$name" 2>/dev/null
    read -r wall rss <"$work/t"
    times+=("$wall")
  done
  t=$(printf "%s\n" "${times[@]}" | median)
  python3 - "$work/map_$name/evaluation.json" "$name" "$t" "$((rss / 1024))" <<'PY'
import json, sys
e = json.load(open(sys.argv[1])); name, t, rss = sys.argv[2], float(sys.argv[3]), sys.argv[4]
def line(kind, topo, walls, tables, time, mem):
    print("%-13s %-8s %7.2f %7s %7s %13s %9.1f %13s %9s %8s %7s %8s" % (
        name, kind, 100 * e["pose"]["ate_rmse_m"],
        "%d/%d+%d" % (topo["rooms_found"], len(topo["rooms"]), topo["extra_rooms"]),
        "%d/%d+%d" % (topo["doors_found"], len(topo["doors"]), topo["extra_doors"]),
        "%.3f/%.3f" % (topo["min_iou"], topo["mean_iou"]), 100 * walls["recall"],
        tables, "" if kind == "2D" else "%.1f" % (100 * e["tables"]["max_height_error_m"]), time, mem,
        "" if kind == "2D" or not e["people"]["cells"] else "%d/%d" % (e["people"]["left_in_hybrid"], e["people"]["cells"])))
line("2D", e["topology_2d"], e["walls_2d"], "-", "", "")
tb = e["tables"]
line("hybrid", e["topology"], e["walls"], "%d/%d (%d/%d)" % (tb["found"], tb["true_tables"], tb["observable_found"], tb["observable"]), "%.2f" % t, rss)
PY
done

# The demo on a clean output folder, as a user runs it.
times=()
for _ in $(seq 1 "$runs"); do
  rm -rf "$work/demo"
  /usr/bin/time -f '%e %M' -o "$work/t" "$bin" demo --out "$work/demo" >/dev/null 2>&1
  read -r wall rss <"$work/t"
  times+=("$wall")
done
echo
echo "demo (simulate + map, office): median $(printf "%s\n" "${times[@]}" | median) s, peak $((rss / 1024)) MiB"
echo "tables: found / true table tops (found / observable: at least 200 points in the sweeps)"
echo "people: cells people were seen in that are obstacles in the hybrid grid / all such cells"
echo "targets: ATE <= 3 cm; every room and door; hybrid IoU >= 0.9 and above 2D; walls >= 95 %; table height <= 3 cm; people rejected; demo < 60 s"
