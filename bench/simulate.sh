#!/usr/bin/env bash
# Times `hybridmap simulate` on the embedded office tour (release build): wall time of the
# whole command (plan, ray cast, write the run directory), peak memory, points per stop.
# Usage: bench/simulate.sh [RUNS]   (default 5 runs; prints the median)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
cargo build --release --quiet
bin=target/release/hybridmap
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

printf '%-6s %10s %12s %14s %10s\n' run wall_s sim_s peak_rss_mb points/stop
walls=()
for i in $(seq 1 "$runs"); do
  /usr/bin/time -f '%e %M' -o "$out/time" "$bin" simulate --world office --seed "$i" --out "$out/run" --force >"$out/summary"
  read -r wall rss_kb <"$out/time"
  sim=$(awk '/^simulated in/ {print $3}' "$out/summary")
  per_stop=$(awk '/^3D points/ {print $6}' "$out/summary")
  printf '%-6s %10s %12s %14.0f %10s\n' "$i" "$wall" "$sim" "$((rss_kb / 1024))" "$per_stop"
  walls+=("$wall")
done
median=$(printf '%s\n' "${walls[@]}" | sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}')
echo
grep -E '^(world|tour|planar scans|3D points)' "$out/summary"
echo "median wall time over $runs runs: ${median} s (target: under 20 s)"
