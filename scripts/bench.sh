#!/usr/bin/env bash
# Every benchmark of labial, each run side by side with its baseline in the same run, then one
# table of the results: what was measured, labial's figure, the baseline's, the ratio, the goal.
#
#   bash scripts/bench.sh [BUILD_DIR]      (default build/release; built here when needed)
#
# Each bench program under bench/ prints its own detailed table and, for the summary, lines
#   RESULT|what|labial|baseline|ratio|goal|met or MISSED
# (tracking_bench: per recording, CPU beyond decoding at most 1/10 of the blob-detector +
# cv::triangulatePoints baseline's, and end to end within 1.25x of decoding alone on FFV1, 2x on
# MJPEG and PNG sequences; from CPU time, as every figure the machine's load would distort).
# The full outputs are kept in BUILD_DIR/bench-results/<bench>.txt. Benchmarks make their large
# data on demand (the paper corpus, long synthetic tracks), so a full run takes several minutes.
# Exit status: 0 when every goal is met, 1 otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake --preset release >/dev/null
  build=build/release
fi

mapfile -t benches < <(sed -n 's/^add_executable(\([a-z_]*_bench\) .*/\1/p' bench/*/CMakeLists.txt)
cmake --build "$build" -j2 --target "${benches[@]}" >/dev/null

results="$build/bench-results"
mkdir -p "$results"
rm -f "$results"/*.txt
for b in "${benches[@]}"; do
  exe=$(find "$build/bench" -type f -name "$b" -perm -u+x | head -n 1)
  echo "=== $b ($exe)"
  start=$(date +%s)
  status=0
  "$exe" >"$results/$b.txt" 2>&1 || status=$?
  if ((status != 0)); then
    echo "RESULT|$b|-|-|-|runs without error|MISSED (exit status $status)" >>"$results/$b.txt"
  fi
  grep -v '^RESULT|' "$results/$b.txt" | tail -n 80
  echo "($(($(date +%s) - start)) s)"
done

echo
echo "Summary (full outputs in $results/):"
# One row per goal; the columns as wide as their longest entry.
grep -h '^RESULT|' "$results"/*.txt | cut -d'|' -f2- |
  awk -F'|' 'BEGIN { split("measure|labial|baseline|ratio|goal|status", head, "|")
                     for (c = 1; c <= 6; ++c) { cell[0, c] = head[c]; width[c] = length(head[c]) } }
             { ++rows; for (c = 1; c <= 6; ++c) {
                 cell[rows, c] = $c; if (length($c) > width[c]) width[c] = length($c) } }
             END { for (r = 0; r <= rows; ++r) {
                     line = ""
                     for (c = 1; c <= 6; ++c) line = line sprintf("%-*s  ", width[c], cell[r, c])
                     sub(/ +$/, "", line); print line } }'
if grep -hq '^RESULT|.*|MISSED' "$results"/*.txt; then exit 1; fi
