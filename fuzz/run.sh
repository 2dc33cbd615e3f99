#!/bin/bash
# Runs each harness of BIN_DIR (bin/fuzz_*) for SECONDS, one at a time, from its committed seeds
# (fuzz/corpus/<name>/, read only) and a work corpus in WORK_DIR; prints executions and executions per
# second per harness. Exit 1 when any harness found a crash, leak, timeout or escaped exception; the
# input that did it is in WORK_DIR/artifacts/<name>/ (replay: BIN_DIR/fuzz_<name> FILE).
set -u
bin_dir=$1
seconds=${2:-20}
work=${3:-$bin_dir/../fuzz-work}
only=${FUZZ_ONLY:-}
# Leaks inside libassimp (its STL reader) are not ours to fix; every other leak is a finding.
export LSAN_OPTIONS="suppressions=$(cd "$(dirname "$0")" && pwd)/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
here=$(cd "$(dirname "$0")" && pwd)
failed=0
printf '%-14s %8s %12s %10s %s\n' harness seconds executions execs/s result
for exe in "$bin_dir"/fuzz_*; do
  name=${exe##*/fuzz_}
  if [ -n "$only" ] && [[ ",$only," != *",$name,"* ]]; then continue; fi
  mkdir -p "$work/corpus/$name" "$work/artifacts/$name"
  log=$work/$name.log
  "$exe" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2560 -print_final_stats=1 \
    -artifact_prefix="$work/artifacts/$name/" "$work/corpus/$name" "$here/corpus/$name" >"$log" 2>&1
  rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  result=ok
  if [ $rc -ne 0 ]; then
    result="FOUND (rc $rc, $log)"
    failed=1
  fi
  printf '%-14s %8s %12s %10s %s\n' "$name" "$seconds" "${runs:-?}" "${rate:-?}" "$result"
done
exit $failed
