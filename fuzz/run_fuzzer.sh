#!/bin/bash
# Runs one libFuzzer binary from its committed seed corpus for a bounded time, and at most RUNS
# inputs when given, keeping the inputs it finds in a scratch directory (the committed corpus
# stays small).
# usage: run_fuzzer.sh FUZZER SEED_DIR SECONDS [RUNS]      (SECONDS 0: no time bound)
# Prints libFuzzer's final stats (stat::number_of_executed_units is the input count). On a finding
# (crash, leak, timeout, out of memory, sanitizer report) prints libFuzzer's whole report and exits
# non-zero; the reproducer is kept in $FUZZ_ARTIFACTS (default /tmp/grasp-fuzz-artifacts).
set -euo pipefail
fuzzer=$1
seeds=$2
seconds=${3:-60}
runs=${4:-}
artifacts=${FUZZ_ARTIFACTS:-/tmp/grasp-fuzz-artifacts}
mkdir -p "$artifacts"
scratch=$(mktemp -d "${TMPDIR:-/tmp}/grasp-fuzz.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
mkdir "$scratch/corpus"
# -rss_limit_mb bounds memory; -timeout flags inputs that hang a single run.
args=(-max_total_time="$seconds" -print_final_stats=1 -rss_limit_mb=2048 -timeout=10
  -artifact_prefix="$artifacts/$(basename "$fuzzer")-")
[[ -z $runs ]] || args+=(-runs="$runs")
status=0
"$fuzzer" "${args[@]}" "$scratch/corpus" "$seeds" >"$scratch/log" 2>&1 || status=$?
if [[ $status == 0 ]]; then
  grep -E "^(stat::|#[0-9]+[[:space:]]+(INITED|DONE)|Done )" "$scratch/log" || true
else
  cat "$scratch/log"
  echo "run_fuzzer: $(basename "$fuzzer") exited $status (reproducer above, in $artifacts)" >&2
fi
exit "$status"
