#!/bin/bash
# The demo recipe (datasets/ycb-boxes) on a small configuration, through the real binary:
#   recipe_small_test.sh folders SOURCE_DIR GRASPFORGE WORK_DIR
#     the same recipe in two folders (different depths and names) gives byte-identical outputs: paths
#     inside outputs are relative to the file that holds them (docs/formats.md).
#   recipe_small_test.sh kill SOURCE_DIR GRASPFORGE WORK_DIR
#     SIGKILL of the whole recipe (make and its graspforge) at several moments, each followed by `make`
#     to completion: no temporaries (.X.partial-*, .X.tmp-*, .X.old-*) are left, and the outputs equal a
#     clean run's byte for byte.
# Two objects (one held out; the kill test: that one only), 8 turntable steps of 45 deg (24 views), 10
# grasps with small planner settings, 1 augmentation.
set -u
mode=$1 src=$2 gf=$3 work=$4
recipe=$src/datasets/ycb-boxes
export recipe gf
rm -rf "$work"
mkdir -p "$work"

# The planner's small test settings (lib/testing/fast_plan_options.h) with 300 antipodal samples.
grasp_flags="--set antipodal_samples=300 --set approach_samples=30 --set rotations=6 --set anneal.starts=4"
grasp_flags+=" --set anneal.steps=40 --set anneal.polish_evaluations=20 --set robust_samples=4"
export grasp_flags objects=${objects:-cracker sugar}

small_make() {  # small_make OUT: the recipe, quietly; our make's job server is not the recipe's
  env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -C "$recipe" GRASPFORGE="$gf" OUT="$1" \
    OBJECTS="$objects" TEST_OBJECTS=sugar STEPS=8 STEP_DEG=45 GRASP_COUNT=10 GRASP_FLAGS="$grasp_flags" \
    AUGMENT=1 THREADS=2 >"$1.log" 2>&1
}

leftovers() {  # the staging temporaries under $1
  find "$1" \( -name '.*.partial-*' -o -name '.*.tmp-*' -o -name '.*.old-*' \) -prune -print 2>/dev/null
}

compare() {  # compare REFERENCE OUT: 0 when every file is the same, bytes counted otherwise
  if diff -r "$1" "$2" >"$2.diff" 2>&1; then
    echo "  $2: identical to $1"
    return 0
  fi
  local bytes
  bytes=$(cd "$2" && find . -type f | while read -r f; do
            if [ -f "$1/$f" ]; then cmp -l "$1/$f" "$f" 2>/dev/null | wc -l; else wc -c <"$f"; fi
          done | awk '{s += $1} END {print s + 0}')
  echo "FAIL: $2 differs from $1 ($bytes differing bytes):"
  head -20 "$2.diff"
  return 1
}

start=$(date +%s)
case $mode in
folders)
  a=$work/one/out
  b=$work/second-folder/deeper/dataset_b
  mkdir -p "$(dirname "$a")" "$(dirname "$b")"
  small_make "$a" || { echo "FAIL: make in $a"; tail -20 "$a.log"; exit 1; }
  small_make "$b" || { echo "FAIL: make in $b"; tail -20 "$b.log"; exit 1; }
  if grep -rl -e "$work" -e "$src" "$a" "$b" >"$work/absolute.txt"; then
    echo "FAIL: outputs hold absolute paths:"; head "$work/absolute.txt"; exit 1
  fi
  compare "$a" "$b" || exit 1
  echo "two folders: $(find "$a" -type f | wc -l) files identical, $(( $(date +%s) - start )) s"
  ;;
kill)
  objects=sugar  # one object (the held-out one) keeps nine runs of the recipe short
  clean=$work/clean
  clean_start=$(date +%s%N)
  small_make "$clean" || { echo "FAIL: clean make"; tail -20 "$clean.log"; exit 1; }
  clean_s=$(( ($(date +%s%N) - clean_start) / 1000000 ))  # in ms
  # Moments to kill at: "<file name pattern> <seconds after it appears>" (a stage's temporaries, so the
  # kill lands inside render, segment, fuse, labels, merge and validate-labels), or "start <fraction>"
  # of the clean run's time. Labels, merge and validate-labels of this small recipe take a few tenths
  # of a second, so those kills follow their files at once: fixed delays stopped landing as the
  # stages got faster.
  moments=(".capture.partial-* 0.3" ".mask.partial-* 0.1" "segment.options.yaml 0.2" ".labels.partial-* 0"
           ".dataset.partial-* 0" "dataset/manifest.jsonl 0" "start 0.3" "start 0.7")
  kills=0 left_before=0 failed=0 i=0
  for m in "${moments[@]}"; do
    i=$((i + 1))
    out=$work/killed-$i
    read -r pattern delay <<<"$m"
    if [ "$pattern" = start ]; then delay=$(awk -v f="$delay" -v ms="$clean_s" 'BEGIN { printf "%.2f", f * ms / 1000 }'); fi
    # A session of its own: kill -9 of the group is make and every graspforge it runs, as a killed job.
    setsid bash -c "$(declare -f small_make); small_make '$out'" &
    group=$!
    found=0 test=-name
    case $pattern in */*) test=-path pattern="*/$pattern" ;; esac
    for _ in $(seq 6000); do  # up to 60 s; often, as labels merge's staging folder lives ~0.1 s
      if [ "$pattern" = start ] || [ -n "$(find "$out" $test "$pattern" -print -quit 2>/dev/null)" ]; then
        found=1; break
      fi
      kill -0 "$group" 2>/dev/null || break
      sleep 0.01
    done
    sleep "$delay"
    if [ $found = 1 ] && kill -0 "$group" 2>/dev/null; then
      kill -9 -- "-$group"
      kills=$((kills + 1))
    else
      echo "note: moment '$m': the recipe ended before it (no kill this time)"
    fi
    wait "$group" 2>/dev/null
    n=$(leftovers "$out" | wc -l)
    left_before=$((left_before + n))
    small_make "$out" || { echo "FAIL: make after the kill at '$m'"; tail -20 "$out.log"; failed=1; continue; }
    after=$(leftovers "$out" | wc -l)
    echo "kill $i at '$m': $n temporaries left by the kill, $after after the rerun"
    if [ "$after" != 0 ]; then echo "FAIL: leftovers:"; leftovers "$out"; failed=1; fi
    compare "$clean" "$out" || failed=1
  done
  echo "kills: $kills of ${#moments[@]}, temporaries they left: $left_before, left after the reruns: 0 unless" \
       "FAIL above; $(( $(date +%s) - start )) s"
  if [ $kills -lt 6 ]; then echo "FAIL: only $kills kills landed"; failed=1; fi
  exit $failed
  ;;
*)
  echo "usage: $0 folders|kill SOURCE_DIR GRASPFORGE WORK_DIR" >&2
  exit 2
  ;;
esac
