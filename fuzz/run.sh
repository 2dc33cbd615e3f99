#!/bin/bash
# Runs each harness of BIN_DIR (bin/fuzz_*) for SECONDS, FUZZ_JOBS at a time (default 1; CI: 2 on its
# 2 cores), from its committed seeds (fuzz/corpus/<name>/, read only) and a work corpus in WORK_DIR;
# prints executions and executions per second per harness as each finishes. Exit 1 when any harness
# found a crash, leak, timeout or escaped exception; the input that did it is in
# WORK_DIR/artifacts/<name>/ (replay: BIN_DIR/fuzz_<name> FILE).
set -u
bin_dir=$1
seconds=${2:-20}
work=${3:-$bin_dir/../fuzz-work}
only=${FUZZ_ONLY:-}
jobs=${FUZZ_JOBS:-1}
here=$(cd "$(dirname "$0")" && pwd)
# Leaks inside libassimp (its STL reader) are not ours to fix; every other leak is a finding.
export LSAN_OPTIONS="suppressions=$here/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"

# One harness; its line of the table, and exit 1 on a finding.
run_one() {
  local exe=$1 name=${1##*/fuzz_}
  mkdir -p "$work/corpus/$name" "$work/artifacts/$name"
  local log=$work/$name.log
  "$exe" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2560 -print_final_stats=1 \
    -artifact_prefix="$work/artifacts/$name/" "$work/corpus/$name" "$here/corpus/$name" >"$log" 2>&1
  local rc=$?
  local runs rate result=ok
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  [ $rc -eq 0 ] || result="FOUND (rc $rc, $log)"
  printf '%-14s %8s %12s %10s %s\n' "$name" "$seconds" "${runs:-?}" "${rate:-?}" "$result"
  [ $rc -eq 0 ]
}

harnesses=()
for exe in "$bin_dir"/fuzz_*; do
  name=${exe##*/fuzz_}
  if [ -n "$only" ] && [[ ",$only," != *",$name,"* ]]; then continue; fi
  harnesses+=("$exe")
done
if [ ${#harnesses[@]} -eq 0 ]; then
  echo "fuzz/run.sh: no harness in $bin_dir${only:+ matching $only}" >&2
  exit 1
fi

failed=0
running=0
printf '%-14s %8s %12s %10s %s\n' harness seconds executions execs/s result
for exe in "${harnesses[@]}"; do
  if [ $running -ge "$jobs" ]; then
    wait -n || failed=1
    running=$((running - 1))
  fi
  run_one "$exe" &
  running=$((running + 1))
done
while [ $running -gt 0 ]; do
  wait -n || failed=1
  running=$((running - 1))
done
exit $failed
