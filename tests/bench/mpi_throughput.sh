#!/usr/bin/env bash
# The MPI executor's throughput with 1, 2 and 3 ranks (one worker each, one thread per solve) on
# tests/bench/throughput.toml (8 coarse kicks), against the local executor with one worker, and
# rank 0's cost per case as it prints it at the end of the run (handing out, reading, writing,
# receiving). Ranks are oversubscribed on a small machine: past its cores, more ranks add no
# throughput, which is the point of the 3-rank line on 2 cores. Run on an idle machine.
#   tests/bench/mpi_throughput.sh [build/motopt]
set -euo pipefail
cd "$(dirname "$0")/../.."
motopt=${1:-build/motopt}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
study=tests/bench/throughput.toml
run() {  # tag, command…
  local tag=$1; shift
  local start end wall cases
  start=$(date +%s.%N)
  "$@" > "$dir/$tag.out" 2> "$dir/$tag.err" || { echo "$tag: failed:"; tail -5 "$dir/$tag.err"; exit 1; }
  end=$(date +%s.%N)
  wall=$(echo "$end - $start" | bc -l)
  cases=$("$motopt" query "$dir/$tag.sqlite" "SELECT count(*) FROM cases WHERE status = 'done'" --format csv | tail -1)
  printf '%-8s %s cases in %6.2f s: %5.1f cases/min\n' "$tag" "$cases" "$wall" "$(echo "$cases * 60 / $wall" | bc -l)"
  grep -h "rank 0 per case" "$dir/$tag.err" | sed 's/^motopt: MPI: /         /' || true
}
run local "$motopt" run "$study" --jobs 1 --threads 1 --db "$dir/local.sqlite" --quiet
for n in 1 2 3; do
  run "mpi-$n" mpirun --oversubscribe --allow-run-as-root -n "$n" "$motopt" run "$study" --mpi --jobs 1 --threads 1 \
    --db "$dir/mpi-$n.sqlite" --quiet
done
echo "database write microbenchmarks (per case: one mark_running and one record_result transaction):"
if [ -x build/tests/motopt_bench ]; then
  build/tests/motopt_bench --benchmark_filter='BM_(ReadResultLine|ParseCaseText|RecordResult)' 2>/dev/null | grep BM_ || true
fi
