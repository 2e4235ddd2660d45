#!/usr/bin/env bash
# libFuzzer run over the generated C of one geometry (default: paper_table1):
# every public function on fuzzed inputs under ASan + UBSan, with the contract checks
# of tests/fuzz/exercise.h. Bounded time: FUZZ_SECONDS (default 30).
#   .ci/fuzz.sh [geometry]        FUZZ_SECONDS=300 .ci/fuzz.sh
# Exit status: 0 when the run finds nothing; libFuzzer's crash report otherwise.
set -euo pipefail

cd "$(dirname "$0")/.."
GEOMETRY="${1:-paper_table1}"
UPPER="$(echo "$GEOMETRY" | tr '[:lower:]' '[:upper:]')"
SRC="generated/$GEOMETRY/c"
OUT="${FUZZ_DIR:-build/fuzz/$GEOMETRY}"
SECONDS_BUDGET="${FUZZ_SECONDS:-30}"
CLANG="${CLANG:-clang}"

if ! command -v "$CLANG" >/dev/null 2>&1; then
    echo "fuzz: $CLANG not found; skipped" >&2
    exit 0
fi
mkdir -p "$OUT/corpus"

"$CLANG" -std=c99 -g -O1 -Wall -Wextra -Werror \
    -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
    -DKG_GEOMETRY="$GEOMETRY" -DKG_GEOMETRY_UC="$UPPER" \
    -I"$SRC" -Itests/fuzz \
    tests/fuzz/fuzz_kinematics.c "$SRC/${GEOMETRY}_kinematics.c" -lm -o "$OUT/fuzz_kinematics"

# Seed corpus: home (pose, actuators, previous, seed) and a few rows near it, as the
# raw doubles the target reads.
python3 - "$OUT/corpus" <<'PY'
import struct, sys, pathlib
home = [0, 0, 0, 250, 0, 0, -224.4994432064365, 167.03293088490065, -167.03293088490065,
        -0.6569699986588182, -0.6569699986588182, -0.6569699986588182,
        0, 0, 0, 250, 0, 0, -2.448, -2.448, -2.448]
rows = {"home": home,
        "near": [v + 0.01 * (i % 5) for i, v in enumerate(home)],
        "far": [v * 3 for v in home],
        "nan": [float("nan")] * 21}
for name, row in rows.items():
    pathlib.Path(sys.argv[1], name).write_bytes(struct.pack("<21d", *row))
PY

ASAN_OPTIONS="detect_leaks=1:abort_on_error=1" UBSAN_OPTIONS="print_stacktrace=1" \
    "$OUT/fuzz_kinematics" -max_total_time="$SECONDS_BUDGET" -max_len=168 \
    -print_final_stats=1 "$OUT/corpus" 2>&1 | tail -n 25
exit "${PIPESTATUS[0]}"
