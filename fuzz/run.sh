#!/usr/bin/env bash
# Runs every fuzz target of BUILD for SECONDS each, one after the other, from
# the seed corpus (regenerated) plus what earlier runs kept in BUILD/fuzz-corpus.
# Prints executions per target; exits non-zero when any target found something
# (a crash input is left in BUILD/fuzz-findings/).
set -euo pipefail
build=${1:?usage: fuzz/run.sh BUILD [SECONDS]}
seconds=${2:-150}
here="$(cd "$(dirname "$0")" && pwd)"
python3 "$here/make_seeds.py" "$build/fuzz-seeds"
mkdir -p "$build/fuzz-findings"
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
failed=0
summary=""
for format in stl obj off ply; do
  corpus="$build/fuzz-corpus/$format"
  mkdir -p "$corpus"
  log="$build/fuzz-$format.log"
  echo "fuzz: $format for ${seconds} s (log $log)" >&2
  # -malloc_limit_mb: any single allocation above it is a finding (inputs are
  # at most 64 KiB, so no reader needs more); -timeout: an input taking longer
  # than 10 s is a hang.
  set +e
  "$build/fuzz_$format" -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
      -malloc_limit_mb=256 -dict="$here/$format.dict" -print_final_stats=1 \
      -artifact_prefix="$build/fuzz-findings/$format-" "$corpus" "$build/fuzz-seeds/$format" >"$log" 2>&1
  code=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  if [ "$code" -ne 0 ]; then
    failed=1
    summary+="$(printf '%-4s %12s executions  %6s s  coverage %5s  FINDING (exit %d), see %s' "$format" "$runs" "$seconds" "$cov" "$code" "$log")"$'\n'
    tail -n 40 "$log" >&2
  else
    summary+="$(printf '%-4s %12s executions  %6s s  coverage %5s  no finding' "$format" "$runs" "$seconds" "$cov")"$'\n'
  fi
done
printf '%s' "$summary"
exit "$failed"
