#!/usr/bin/env bash
# Every benchmark of labial, each run side by side with its baseline in the same run, then one
# table of the results: what was measured, labial's figure, the baseline's, the ratio, the goal.
#
#   bash scripts/bench.sh [BUILD_DIR]      (default build/release; built here when needed)
#
# Each bench program under bench/ prints its own detailed table and, for the summary, lines
#   RESULT|what|labial|baseline|ratio|goal|met or MISSED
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
grep -h '^RESULT|' "$results"/*.txt | cut -d'|' -f2- |
  awk -F'|' 'BEGIN { printf "%-58s %-12s %-24s %-16s %-18s %s\n", "measure", "labial",
                     "baseline", "ratio", "goal", "status" }
             { printf "%-58s %-12s %-24s %-16s %-18s %s\n", $1, $2, $3, $4, $5, $6 }'
if grep -hq '^RESULT|.*|MISSED' "$results"/*.txt; then exit 1; fi
