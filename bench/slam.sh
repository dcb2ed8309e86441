#!/usr/bin/env bash
# Grid SLAM benchmark: hybridmap slam against MRPT's rbpf-slam, side by side, on the simulated
# office tour (truth from the simulator) and on the real logs of ../shared/data/laser2d
# (against their published corrected poses). Release build; prints one table.
#
# Usage: bench/slam.sh [RUNS]     RUNS = repetitions on the office log for the median (default 3)
# Environment: PEER=0 skips MRPT; LOGS="office intel" restricts the logs; WALLS=1 turns on
# the wall-based pose correction ([walls] enabled = true) for hybridmap.
# The peer needs `apt-get install -y mrpt-apps libmrpt-dev` (see bench/mrpt/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
cargo build --release --quiet
bin=$PWD/target/release/hybridmap
data=../shared/data/laser2d
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
peer=${PEER:-1}
extra=()
if [ "${WALLS:-0}" = 1 ]; then
  printf '[walls]\nenabled = true\n' >"$work/walls.toml"
  extra=(--config "$work/walls.toml")
fi
if [ "$peer" = 1 ] && ! command -v rbpf-slam >/dev/null; then
  echo "note: rbpf-slam not installed (apt-get install -y mrpt-apps libmrpt-dev): peer skipped"
  peer=0
fi

"$bin" simulate --world office --seed 1 --out "$work/office" >/dev/null
declare -A LOG TRUTH RES
LOG[office]=$work/office/log.clf;      TRUTH[office]=$work/office/truth/trajectory.tum; RES[office]=0.035
# Other simulated layouts: floor plans of the IPA benchmark extruded into walls.
for plan in office_a lab_d_scan; do
  if [ -f "../shared/data/floorplans/$plan.png" ]; then
    "$bin" simulate --world "../shared/data/floorplans/$plan.png" --seed 1 --out "$work/$plan" >/dev/null
    LOG[$plan]=$work/$plan/log.clf; TRUTH[$plan]=$work/$plan/truth/trajectory.tum; RES[$plan]=0.035
  fi
done
for name in intel aces freiburg-079; do
  LOG[$name]=$data/$name.clf.gz; TRUTH[$name]=$data/$name.gmapping.tum; RES[$name]=0.05
done
[ -d "$data" ] || echo "note: $data is absent: the real logs are skipped"
logs=${LOGS:-office office_a lab_d_scan intel aces freiburg-079}

median() { sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
ate() { "$bin" eval trajectory "$1" "$2" --json | python3 -c 'import json,sys; e=json.load(sys.stdin); print("%.4f %.3f" % (e["ate_rmse_m"], e["rotation_rmse_deg"]))'; }

printf '%-13s %-10s %9s %6s %9s %9s %10s %9s %9s\n' log method particles cells ATE_m rot_deg scans/s wall_s peak_MiB
row() { printf '%-13s %-10s %9s %6s %9s %9s %10.0f %9.2f %9.0f\n' "$@"; }
for name in $logs; do
  log=${LOG[$name]:-}
  [ -n "$log" ] && [ -f "$log" ] || continue
  reps=1; [ "$name" = office ] && reps=$runs
  walls=(); rss=0
  for i in $(seq 1 "$reps"); do
    /usr/bin/time -f '%e %M' -o "$work/t" "$bin" slam "$log" --out "$work/hm_$name" --force --resolution "${RES[$name]}" "${extra[@]}" >"$work/out" 2>/dev/null
    read -r w r <"$work/t"; walls+=("$w"); rss=$r
  done
  wall=$(printf '%s\n' "${walls[@]}" | median)
  scans=$(awk '/^scans/ {print $2}' "$work/out")
  read -r a rot < <(ate "$work/hm_$name/trajectory.tum" "${TRUTH[$name]}")
  row "$name" hybridmap 30 "${RES[$name]}" "$a" "$rot" "$(echo "$scans / $wall" | bc -l)" "$wall" "$((rss / 1024))"
  if [ "$peer" = 1 ]; then
    if bench/mrpt/run.sh "$log" "$work/mrpt_$name" 30 "${RES[$name]}" >/dev/null 2>"$work/mrpt.err"; then
      read -r w r s <"$work/mrpt_$name/time.txt"
      read -r a rot < <(ate "$work/mrpt_$name/trajectory.tum" "${TRUTH[$name]}")
      row "$name" rbpf-slam 30 "${RES[$name]}" "$a" "$rot" "$(echo "$s / $w" | bc -l)" "$w" "$((r / 1024))"
    else
      echo "$name: rbpf-slam failed: $(tail -1 "$work/mrpt.err")"
    fi
  fi
  mkdir -p bench/out && cp "$work/hm_$name/map.png" "bench/out/slam_$name.png"
done
# The memory target: 100 particles on the largest log.
if [ -f "${LOG[freiburg-079]}" ] && [[ " $logs " == *" freiburg-079 "* ]]; then
  /usr/bin/time -f '%e %M' -o "$work/t" "$bin" slam "${LOG[freiburg-079]}" --out "$work/hm100" --force --resolution 0.05 --particles 100 >"$work/out" 2>/dev/null
  read -r w r <"$work/t"
  read -r a rot < <(ate "$work/hm100/trajectory.tum" "${TRUTH[freiburg-079]}")
  row freiburg-079 hybridmap 100 0.05 "$a" "$rot" "$(echo "4791 / $w" | bc -l)" "$w" "$((r / 1024))"
fi
echo "maps: bench/out/slam_*.png"
