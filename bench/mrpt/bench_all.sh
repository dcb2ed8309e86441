#!/usr/bin/env bash
# Runs MRPT rbpf-slam (bench/mrpt/run.sh) on the reference logs and on a simulated run, and
# prints ATE (SE(2)-aligned position RMSE, bench/mrpt/ate.py), wall time and peak memory.
# Usage: bench/mrpt/bench_all.sh [OUT_ROOT] [LOG_NAME...]
#   OUT_ROOT   where the runs go (default /tmp/mrpt-bench)
#   LOG_NAME   any of intel aces freiburg-079 sim sim-rear (default: all)
# The real logs come from ../shared/data/laser2d (skipped, with a note, when absent); the
# simulated log from SIM_RUN (a `hybridmap simulate` run directory), else one made now with
# `cargo run --release -- simulate` (embedded office, seed 1).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="${1:-/tmp/mrpt-bench}"
shift || true
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(intel aces freiburg-079 sim sim-rear)
data="$root/../shared/data/laser2d"
mkdir -p "$out"

sim_run() {
  if [ -n "${SIM_RUN:-}" ]; then echo "$SIM_RUN"; return; fi
  if [ ! -f "$out/simrun/log.clf" ]; then
    (cd "$root" && cargo run --release --quiet -- simulate --out "$out/simrun" --force >&2)
  fi
  echo "$out/simrun"
}

printf '%-14s %10s %10s %10s %12s %7s\n' log ate_m ate_max_m wall_s peak_rss_mb scans
for name in "${names[@]}"; do
  case "$name" in
    sim | sim-rear)
      run="$(sim_run)"
      log="$run/log.clf"
      ref="$run/truth/trajectory.tum"
      rear=0
      [ "$name" = sim-rear ] && rear=1
      ;;
    *)
      log="$data/$name.clf.gz"
      ref="$data/$name.gmapping.tum"
      rear=0
      ;;
  esac
  if [ ! -f "$log" ]; then
    echo "$name: $log not found, skipped" >&2
    continue
  fi
  MRPT_REAR=$rear "$here/run.sh" "$log" "$out/$name" 2>"$out/$name.stderr" || {
    echo "$name: run.sh failed, see $out/$name.stderr" >&2
    continue
  }
  read -r wall rss scans <"$out/$name/time.txt"
  ate="$(python3 "$here/ate.py" "$ref" "$out/$name/trajectory.tum")"
  rmse="$(sed -n 's/.*ate_rmse_m=\([^ ]*\).*/\1/p' <<<"$ate")"
  amax="$(sed -n 's/.*ate_max_m=\([^ ]*\).*/\1/p' <<<"$ate")"
  printf '%-14s %10s %10s %10s %12.0f %7s\n' "$name" "$rmse" "$amax" "$wall" "$((rss / 1024))" "$scans"
done
