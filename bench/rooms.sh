#!/usr/bin/env bash
# Room segmentation on the IPA benchmark's floor plans (../shared/data/floorplans): per map,
# plain and furnished, the IPA per-room recall and precision, the door F1 and the wall time
# of the whole `hybridmap rooms` command (read, segment, write rooms.png, topology.json and
# topology.svg; median of RUNS runs, release build) and its own segmentation time.
#
# The peer figures are the IPA Voronoi method's (Bormann et al. 2016): 95.0 / 94.8 (plain)
# and 86.6 / 94.5 (furnished) published on all 20 maps; 95.0 / 97.2 and 86.1 / 96.5 from
# the IPA code run on maps of this benchmark, at 1-24 s per map. The IPA code is a ROS
# package that cannot be fetched here, so its figures are printed as reference.
#
# Usage: bench/rooms.sh [RUNS]   (default 3; ROOMS_CONFIG=FILE passes --config FILE)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
plans=${FLOORPLANS:-../shared/data/floorplans}
if [ ! -d "$plans" ]; then
  echo "no floor plans at $plans (set FLOORPLANS); nothing to measure"
  exit 0
fi
cargo build --release --quiet
bin=$PWD/target/release/hybridmap
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

median() { sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

printf "%-10s %-18s %7s %7s %7s %6s %9s %9s\n" kind map recall prec doorF1 doors "wall_ms" "seg_ms"
for kind in plain furnished; do
  sum=$work/sum_$kind
  : >"$sum"
  for gt in "$plans"/*_gt_segmentation.png; do
    name=$(basename "$gt" _gt_segmentation.png)
    plain=$plans/$name.png
    input=$plain
    [ "$kind" = furnished ] && input=$plans/${name}_furnitures.png
    [ -f "$input" ] || continue
    out=$work/$kind-$name
    walls=() segs=()
    for _ in $(seq 1 "$runs"); do
      t0=$EPOCHREALTIME
      "$bin" rooms "$input" --out "$out" --force ${ROOMS_CONFIG:+--config "$ROOMS_CONFIG"} >"$out.log"
      t1=$EPOCHREALTIME
      walls+=("$(echo "($t1 - $t0) * 1000" | bc -l)")
      segs+=("$(awk '/^time/ {print $(NF-1)}' "$out.log")")
    done
    wall=$(printf "%s\n" "${walls[@]}" | median)
    seg=$(printf "%s\n" "${segs[@]}" | median)
    "$bin" eval rooms "$out/rooms.png" "$gt" --map "$plain" --json >"$out.json"
    python3 - "$out.json" "$kind" "$name" "$wall" "$seg" "$sum" <<'EOF'
import json, sys
e = json.load(open(sys.argv[1]))
kind, name, wall, seg, sumfile = sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5]), sys.argv[6]
r, d = e["rooms"], e["doors"]
print("%-10s %-18s %7.1f %7.1f %7.3f %6s %9.1f %9.1f" % (kind, name, 100 * r["recall"], 100 * r["precision"],
      d["f1"], "%d/%d" % (d["matched"], d["true_doors"]), wall, seg))
with open(sumfile, "a") as f:
    f.write("%f %f %f %d %d %d %f\n" % (r["recall"], r["precision"], d["f1"], d["matched"], d["found_doors"], d["true_doors"], wall))
EOF
  done
  python3 - "$sum" "$kind" <<'EOF'
import sys
rows = [list(map(float, l.split())) for l in open(sys.argv[1]) if l.strip()]
n = len(rows)
m, f, t = sum(r[3] for r in rows), sum(r[4] for r in rows), sum(r[5] for r in rows)
p, rc = m / f if f else 1.0, m / t if t else 1.0
f1 = 2 * p * rc / (p + rc) if p + rc else 0.0
walls = sorted(r[6] for r in rows)
print("%-10s %-18s %7.1f %7.1f %7.3f %6s %9.1f   (recall, precision: mean of %d maps; door F1 pooled; wall time: median map %.1f ms, worst %.1f ms)" % (
    sys.argv[2], "ALL", 100 * sum(r[0] for r in rows) / n, 100 * sum(r[1] for r in rows) / n, f1,
    "%d/%d" % (m, t), walls[n // 2], n, walls[n // 2], walls[-1]))
EOF
done
echo
echo "peer (IPA Voronoi, reference): plain 95.0 / 97.2, furnished 86.1 / 96.5 (IPA code on this benchmark's maps, 1-24 s per map)"
echo "targets: plain >= 96 / 96, furnished >= 92 / 95, door F1 >= 0.9, <= 100 ms per map"
