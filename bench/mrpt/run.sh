#!/usr/bin/env bash
# Runs MRPT's rbpf-slam (Debian mrpt-apps 2.5.x) on a CARMEN log and writes its trajectory
# as TUM, with wall time and peak memory.
#
# Usage: bench/mrpt/run.sh LOG.clf[.gz] OUT_DIR [PARTICLES] [RESOLUTION]
#   PARTICLES   number of particles (default 30)
#   RESOLUTION  grid cell size in metres (default: that of the ini, 0.05)
# Environment:
#   MRPT_INI=FILE   the rbpf-slam ini to start from (default: rbpf_sim.ini for logs written by
#                   `hybridmap simulate`, rbpf_real.ini otherwise)
#   MRPT_REAR=1     also feed the rear scans (RLASER) to rbpf-slam, each in the sensory frame
#                   of the FLASER before it (carmen2rawlog --rear-pair); MRPT_REAR=separate
#                   makes them steps of their own (--rear)
#   MRPT_CONVERT_ARGS="..."  extra options for carmen2rawlog (e.g. "--motion ...")
#
# Writes into OUT_DIR:
#   trajectory.tum         best particle's final path, one pose per FLASER scan (scan stamps)
#   trajectory_online.tum  the filter's online estimate (particle mean at each scan)
#   time.txt               `wall_s peak_rss_kb scans` of the rbpf-slam process alone
#   rbpf.ini, log.rawlog(.index.txt), rbpf-slam.log, rbpf/ (rbpf-slam's own output folder,
#   which rbpf-slam empties first), rbpf/finalMap_*.png (the final most likely map)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [ $# -lt 2 ] || [ $# -gt 4 ]; then
  sed -n '5,7p' "$0" >&2
  exit 2
fi
log="$1"
out="$2"
particles="${3:-30}"
resolution="${4:-}"
[ -f "$log" ] || { echo "run.sh: no such log: $log" >&2; exit 1; }
command -v rbpf-slam >/dev/null || {
  echo "run.sh: rbpf-slam not found: apt-get install -y mrpt-apps libmrpt-dev" >&2
  exit 1
}
build="${MRPT_BENCH_BUILD:-$here/build}"
if [ ! -x "$build/carmen2rawlog" ] || [ "$here/carmen2rawlog.cpp" -nt "$build/carmen2rawlog" ]; then
  "$here/build.sh" "$build" >&2
fi

mkdir -p "$out"
out="$(cd "$out" && pwd)"

# Which kind of log: the simulator writes PARAM laser offsets and RLASER scans.
if [ -z "${MRPT_INI:-}" ]; then
  # (Read the head into a variable: under pipefail, `head` closing the pipe early would
  # make a direct `gzip | head | grep` test fail.)
  header="$(gzip -cdf "$log" 2>/dev/null | head -n 50 || true)"
  if grep -q '^PARAM robot_frontlaser_offset' <<<"$header"; then
    MRPT_INI="$here/rbpf_sim.ini"
  else
    MRPT_INI="$here/rbpf_real.ini"
  fi
fi

convert_args=()
case "${MRPT_REAR:-0}" in
  0) ;;
  1 | pair) convert_args+=(--rear-pair) ;;
  separate) convert_args+=(--rear) ;;
  *) echo "run.sh: MRPT_REAR must be 0, 1 (= pair) or separate" >&2; exit 2 ;;
esac
# shellcheck disable=SC2206
[ -n "${MRPT_CONVERT_ARGS:-}" ] && convert_args+=(${MRPT_CONVERT_ARGS})
"$build/carmen2rawlog" "${convert_args[@]}" "$log" "$out/log.rawlog" 2>"$out/convert.log" || {
  cat "$out/convert.log" >&2
  exit 1
}
cat "$out/convert.log" >&2

# The ini actually used: the chosen one with output folder, particles and resolution set.
sed -e "s|^logOutput_dir=.*|logOutput_dir=$out/rbpf|" \
    -e "s|^sampleSize=.*|sampleSize=$particles|" \
    "$MRPT_INI" >"$out/rbpf.ini"
if [ -n "$resolution" ]; then
  sed -i -e "s|^resolution=.*|resolution=$resolution|" "$out/rbpf.ini"
fi

echo "run.sh: rbpf-slam $(basename "$MRPT_INI") particles=$particles" \
  "resolution=$(sed -n 's/^resolution=//p' "$out/rbpf.ini" | head -n1) on $log" >&2
set +e
/usr/bin/time -f '%e %M' -o "$out/time.raw" \
  rbpf-slam "$out/rbpf.ini" "$out/log.rawlog" </dev/null >"$out/rbpf-slam.log" 2>&1
rc=$?
set -e
if [ $rc -ne 0 ] || grep -q 'MRPT exception' "$out/rbpf-slam.log"; then
  echo "run.sh: rbpf-slam failed (exit $rc); last lines of $out/rbpf-slam.log:" >&2
  tail -n 20 "$out/rbpf-slam.log" >&2
  exit 1
fi

python3 "$here/path2tum.py" "$out/log.rawlog.index.txt" "$out/rbpf" "$out/rbpf.ini" \
  "$out/trajectory.tum" --kinds F --online "$out/trajectory_online.tum" >&2
scans=$(grep -vc '^#' "$out/trajectory.tum")
read -r wall rss <"$out/time.raw"
echo "$wall $rss $scans" >"$out/time.txt"
echo "run.sh: wall ${wall} s, peak RSS ${rss} kB, ${scans} scans -> $out/trajectory.tum" >&2
