#!/usr/bin/env bash
# Study-runner throughput with 1 and 2 worker processes on the same grid (run on an idle machine).
#   tests/bench/throughput.sh [build/motopt]
set -euo pipefail
cd "$(dirname "$0")/../.."
motopt=${1:-build/motopt}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
declare -A wall
for jobs in 1 2; do
  start=$(date +%s.%N)
  # One thread per solve in both runs: the ratio measures worker processes, not OpenMP.
  "$motopt" run tests/bench/throughput.toml --jobs "$jobs" --threads 1 --db "$dir/j$jobs.sqlite" --quiet > "$dir/j$jobs.out" 2>/dev/null
  end=$(date +%s.%N)
  wall[$jobs]=$(echo "$end - $start" | bc -l)
  cases=$("$motopt" query "$dir/j$jobs.sqlite" "SELECT count(*) FROM cases WHERE status = 'done'" --format csv | tail -1)
  printf 'jobs %d: %s cases done in %.2f s (%.1f cases/min)\n' "$jobs" "$cases" "${wall[$jobs]}" "$(echo "$cases * 60 / ${wall[$jobs]}" | bc -l)"
done
printf 'throughput ratio (2 jobs / 1 job): %.2f\n' "$(echo "${wall[1]} / ${wall[2]}" | bc -l)"
