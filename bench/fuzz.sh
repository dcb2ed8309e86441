#!/usr/bin/env bash
# CLI mutation fuzzing of every reader: seeds made with the binary itself (CARMEN plain and
# gz, PCD ascii / binary / binary_compressed, PLY ascii and binary, XYZ, map_server YAML +
# PGM, PNG, TUM, world TOML, a floor plan for simulate, a run's sweeps.json and config.json)
# are mutated (byte flips, deletions, insertions, truncation, a digit for a decimal point and
# back, number tokens as nan / inf / -0 / 1e308 / 2^31 / 2^32 ..., negative and huge counts;
# gzip, LZF, PNG and JSON mutated beneath their checksums) and run through the CLI, each case
# under a 30 s time limit with its peak RSS measured. Prints one table; panics, signals, hangs
# and runs above 1 GiB are findings, kept in target/fuzz/findings/<reader>/<case>.<ext> with a
# <case>.txt beside it (command to reproduce, exit status, peak RSS, time, stderr tail).
# Exits non-zero if there is any finding. Python 3 standard library only: bench/fuzz/*.py.
#
# Usage: bench/fuzz.sh [CASES_PER_READER]   (default 200; the target run is 10000)
# Environment: READERS="carmen pcd ..." restricts the readers (a name also selects the
# readers `<name>_*`: pcd = pcd_ascii pcd_binary pcd_compressed); SEED=N seeds the mutations
# (default 1; same seed, same cases); JOBS=N parallel cases (default 2); BIN=/path runs that
# binary instead of building the release one; TIMEOUT=S (30) and MEM_MIB=M (1024) per case;
# AS_GIB=G (8) the address-space safety net of each run (an allocation it refuses is an
# over-memory finding); RECHECK=K (4) runs the first 20 hangs again alone with K times the
# limit, to tell slow from stuck (0: no); OUT=DIR (target/fuzz: findings/ is emptied at the
# start, seeds/ rewritten, cases.tsv lists every case, summary.txt holds the table).
# The binary is copied to a temporary folder first: a rebuild does not disturb a running fuzz.
set -euo pipefail
cd "$(dirname "$0")/.."
cases=${1:-200}
if [ -z "${BIN:-}" ]; then
  cargo build --release --quiet
  BIN=$PWD/target/release/hybridmap
fi
[ -x "$BIN" ] || { echo "no binary at $BIN" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp -p "$BIN" "$work/hybridmap"
python3 bench/fuzz/fuzz.py --bin "$work/hybridmap" --shown-bin "$BIN" --repo "$PWD" \
  --work "$work" --out "${OUT:-$PWD/target/fuzz}" --cases "$cases" --readers "${READERS:-}" \
  --seed "${SEED:-1}" --jobs "${JOBS:-2}" --timeout "${TIMEOUT:-30}" --mem-mib "${MEM_MIB:-1024}" \
  --as-gib "${AS_GIB:-8}" --recheck "${RECHECK:-4}"
