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
# Generated floors: FLOORS floors of bench/gen_floor.py (seeds 1..FLOORS; straight and
# L-shaped corridors, openings between rooms, furniture of every kind, tables of nearly the
# same height side by side, people walking, the building turned), simulated with their
# people; after the table, the worst floor and the mean over them, hybrid next to 2D alone.
#
# Per row: door F1, hidden = recall of the walls hidden behind furniture from the planar
# scanners, lost = true doors 2D alone found and the hybrid map did not, phantom = m2 of
# occupied cells on true open floor more than 0.15 m from any true object, chairs = share
# of the seen chairs' seat area occupied (pooled / worst chair).
#
# Usage: bench/map.sh [RUNS] [FLOORS] [PLANS]   (defaults 3, 20, yes; PLANS=no skips the
# shared floor plans, which take ten minutes)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
floors=${2:-20}
with_plans=${3:-yes}
[ -n "${HYBRIDMAP_BIN:-}" ] || cargo build --release --quiet   # HYBRIDMAP_BIN: a binary built elsewhere
bin=${HYBRIDMAP_BIN:-$PWD/target/release/hybridmap}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

median() { sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

worlds=(office office+people lab_floor)
for seed in $(seq 1 "$floors"); do
  python3 bench/gen_floor.py "$seed" >"$work/floor_$seed.toml"
  worlds+=("gen:$work/floor_$seed.toml")
done
plans=../shared/data/floorplans
if [ "$with_plans" = no ]; then
  :
elif [ -d "$plans" ]; then
  for f in "$plans"/*_furnitures.png; do worlds+=("plan:${f%_furnitures.png}.png"); done
else
  echo "SKIPPED the floor plans: no $plans"
fi

printf "%-13s %-6s %6s %8s %8s %5s %11s %6s %6s %4s %7s %11s %11s %6s %7s %7s %7s\n" \
  world map ATE_cm rooms doors F1 "IoU_min/mn" walls% hidden lost phantom chairs tables "ht_cm" "time_s" "RSS_MiB" people
for world in "${worlds[@]}"; do
  name=$world
  n=$runs
  case $world in
    plan:*) name=$(basename "${world#plan:}" .png); name=${name%_scan} ;;
    gen:*) name=$(basename "${world#gen:}" .toml) ;;
  esac
  run=$work/run_$name
  case $world in
    *+people) "$bin" simulate --world "${world%+people}" --people --out "$run" --force >/dev/null 2>&1 ;;
    gen:*) "$bin" simulate --world "${world#gen:}" --people --out "$run" --force >/dev/null 2>&1; n=1 ;;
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
  case $world in gen:*) rows=$work/generated.jsonl ;; *) rows=/dev/null ;; esac
  python3 - "$work/map_$name/evaluation.json" "$name" "$t" "$((rss / 1024))" "$rows" <<'PY'
import json, sys
e = json.load(open(sys.argv[1])); name, t, rss, rows = sys.argv[2], float(sys.argv[3]), sys.argv[4], sys.argv[5]
def line(kind, topo, walls, hidden, obst, tables, time, mem):
    print("%-13s %-6s %6.2f %8s %8s %5.2f %11s %6.1f %6.1f %4s %7.3f %11s %11s %6s %7s %7s %7s" % (
        name, kind, 100 * e["pose"]["ate_rmse_m"],
        "%d/%d+%d" % (topo["rooms_found"], len(topo["rooms"]), topo["extra_rooms"]),
        "%d/%d+%d" % (topo["doors_found"], len(topo["doors"]), topo["extra_doors"]),
        topo["door_f1"], "%.2f/%.2f" % (topo["min_iou"], topo["mean_iou"]), 100 * walls["recall"],
        100 * hidden["recall"], "" if kind == "2D" else str(e["doors_lost"]), obst["phantom_m2"],
        "%.2f/%.2f" % (obst["chair_seat_marked"], obst["worst_chair_marked"]) if obst["chairs_seen"] else "-",
        tables, "" if kind == "2D" else "%.1f" % (100 * e["tables"]["max_height_error_m"]), time, mem,
        "" if kind == "2D" or not e["people"]["cells"] else "%d/%d" % (e["people"]["left_in_hybrid"], e["people"]["cells"])))
line("2D", e["topology_2d"], e["walls_2d"], e["hidden_walls_2d"], e["obstacles_2d"], "-", "", "")
tb = e["tables"]
line("hybrid", e["topology"], e["walls"], e["hidden_walls"], e["obstacles"],
     "%d/%d(%d/%d)" % (tb["found"], tb["true_tables"], tb["observable_found"], tb["observable"]), "%.2f" % t, rss)
with open(rows, "a") as f:
    f.write(json.dumps({"name": name, "time_s": t, "e": e}) + "\n")
PY
done

if [ -s "$work/generated.jsonl" ]; then
  python3 - "$work/generated.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print("\nover %d generated floors: worst floor / mean" % len(rows))
def fig(label, get, worst, fmt="%.3f"):
    for kind in ("2D", "hybrid"):
        v = [get(r["e"], kind) for r in rows]
        w = worst(v)
        at = rows[v.index(w)]["name"]
        print("  %-34s %-6s worst " % (label, kind) + fmt % w + " (%s), mean " % at + "%.3f" % (sum(v) / len(v)))
topo = lambda e, k: e["topology_2d" if k == "2D" else "topology"]
fig("rooms found share", lambda e, k: topo(e, k)["rooms_found"] / len(topo(e, k)["rooms"]), min)
fig("extra rooms", lambda e, k: topo(e, k)["extra_rooms"], max, "%d")
fig("rectangle IoU, smallest room", lambda e, k: topo(e, k)["min_iou"], min)
fig("rectangle IoU, mean", lambda e, k: topo(e, k)["mean_iou"], min)
fig("door F1", lambda e, k: topo(e, k)["door_f1"], min)
fig("doors of 2D lost", lambda e, k: 0 if k == "2D" else e["doors_lost"], max, "%d")
fig("wall recall", lambda e, k: e["walls_2d" if k == "2D" else "walls"]["recall"], min)
fig("hidden wall recall", lambda e, k: e["hidden_walls_2d" if k == "2D" else "hidden_walls"]["recall"], min)
fig("phantom obstacles, m2", lambda e, k: e["obstacles_2d" if k == "2D" else "obstacles"]["phantom_m2"], max)
fig("chair seats marked (pooled)", lambda e, k: e["obstacles_2d" if k == "2D" else "obstacles"]["chair_seat_marked"], min)
fig("people cells left", lambda e, k: 0 if k == "2D" else e["people"]["left_in_hybrid"], max, "%d")
fig("ATE, m", lambda e, k: e["pose"]["ate_rmse_m"], max)
PY
fi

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
echo "targets (generated floors, worst and mean): every room; mean IoU >= 0.93, none < 0.8; door F1 >= 0.95; no door lost; phantom <= 0.05 m2; chairs >= 90 %; walls >= 97 %; hidden >= 95 %; demo <= 20 s"
