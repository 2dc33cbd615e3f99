#!/usr/bin/env bash
# scripts/slurm/submit-dataset.sh on a one-node Slurm cluster that this test starts itself (Debian's
# slurmctld, slurmd and munge, no systemd; ../shared/SLURM_NOTES.md), stopped again on exit:
#   1. a 3-object ycb-boxes config with one object's folder blocked: its task fails, the other two
#      succeed, and the merge job is cancelled instead of left pending;
#   2. the blocked object resubmitted alone (--only): its task and a new merge job complete;
#   3. the same config made by a local `make`, in the same OUT folder (the first output moved aside), and
#      the two compared byte for byte (diff -r);
#   4. the Slurm overhead per array task: the gap from the job it waited for ending to the task starting
#      (teardown, scheduling, launch), at most GF_SLURM_MAX_GAP_S (2 s) on average.
# Usage: slurm_test.sh SOURCE_DIR GRASPFORGE. Exit 77 (CTest's SKIP_RETURN_CODE) only when slurmctld is
# not installed. ~1-2 min on 2 idle cores: 72 views an object (a 24-step rig), 8 grasps, no augmentation.
set -euo pipefail

PATH=$PATH:/usr/sbin:/sbin
if ! command -v slurmctld >/dev/null; then
  echo "slurm_test: SKIP: slurmctld is not installed (scripts/install-deps.sh installs it)"
  exit 77
fi
[ $# = 2 ] || { echo "usage: slurm_test.sh SOURCE_DIR GRASPFORGE" >&2; exit 2; }
src=$(cd "$1" && pwd)
graspforge=$(cd "$(dirname "$2")" && pwd)/$(basename "$2")
max_gap_s=${GF_SLURM_MAX_GAP_S:-2}
for tool in slurmd munged sbatch squeue scontrol sinfo python3; do
  command -v "$tool" >/dev/null || { echo "slurm_test: $tool not found" >&2; exit 1; }
done
[ -x "$graspforge" ] || { echo "slurm_test: $graspforge is not executable" >&2; exit 1; }

# munged refuses a folder that others cannot read, and sinfo then retries authentication for minutes.
tmp=$(mktemp -d "${TMPDIR:-/tmp}/gf-slurm-test.XXXXXX")
chmod 755 "$tmp"
daemon_pids=()
munged_pid=""
cleanup() {
  set +e
  if [ ${#daemon_pids[@]} -gt 0 ]; then
    timeout 10 scontrol shutdown >/dev/null 2>&1
    for _ in $(seq 50); do
      kill -0 "${daemon_pids[@]}" 2>/dev/null || break
      sleep 0.1
    done
    # slurmd ignores SIGTERM while it cannot register.
    kill -9 "${daemon_pids[@]}" 2>/dev/null
    wait "${daemon_pids[@]}" 2>/dev/null
  fi
  if [ -n "$munged_pid" ]; then
    kill "$munged_pid" 2>/dev/null
    wait "$munged_pid" 2>/dev/null
  fi
  if [ -n "${GF_SLURM_TEST_KEEP:-}" ]; then
    echo "slurm_test: kept $tmp"
  else
    rm -rf "$tmp"
  fi
}
trap cleanup EXIT

fail() {
  echo "slurm_test: FAIL: $*" >&2
  for f in "$tmp"/logs/*.log "$tmp"/slurm/slurmctld.log "$tmp"/slurm/slurmd.log; do
    [ -f "$f" ] && { echo "--- tail of $f" >&2; tail -n 15 "$f" >&2; }
  done
  exit 1
}
now() { date +%s.%N; }
minus() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", a - b }'; }

# --- the cluster --------------------------------------------------------------------------------------
start_cluster() {
  local d=$tmp/slurm
  mkdir -p "$d/state" "$d/spool" "$d/munge"
  chmod 755 "$d" "$d/munge"
  head -c 1024 /dev/urandom >"$d/munge/munge.key"
  chmod 400 "$d/munge/munge.key"
  munged -F --socket="$d/munge/munge.socket" --key-file="$d/munge/munge.key" \
    --pid-file="$d/munge/munged.pid" --seed-file="$d/munge/munged.seed" \
    --log-file="$d/munge/munged.log" 2>"$d/munge/munged.out" &
  munged_pid=$!
  for _ in $(seq 100); do
    [ -S "$d/munge/munge.socket" ] && break
    sleep 0.05
  done
  [ -S "$d/munge/munge.socket" ] || fail "munged did not open its socket"

  # Free ports, so that a second cluster on the machine (another test, a real one) does not clash.
  local ports
  ports=$(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
  read -r ctld_port slurmd_port <<<"$ports"
  local mem
  mem=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
  : >"$d/plugstack.conf"
  cat >"$d/slurm.conf" <<EOF
ClusterName=gftest
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
AuthType=auth/munge
AuthInfo=socket=$d/munge/munge.socket
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/slurmctld.log
SlurmdLogFile=$d/slurmd.log
PlugStackConfig=$d/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerParameters=batch_sched_delay=0
MailProg=/bin/true
ReturnToService=2
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=${mem:-1000} State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF=$d/slurm.conf
  slurmctld -D >"$d/slurmctld.out" 2>&1 &
  daemon_pids+=($!)
  slurmd -D -N localhost >"$d/slurmd.out" 2>&1 &
  daemon_pids+=($!)
  local state=""
  for _ in $(seq 300); do
    state=$(sinfo -h -o %t 2>/dev/null || true)
    [ "$state" = idle ] && return 0
    sleep 0.1
  done
  fail "the node is '$state', not idle, after 30 s"
}

# --- jobs ---------------------------------------------------------------------------------------------
# Submits (extra arguments first), sets job_ids (objects, array, merge) and waits until none is queued
# or running.
submit_and_wait() {
  local listing
  listing=$("$src/scripts/slurm/submit-dataset.sh" "$src/datasets/ycb-boxes" --logs "$tmp/logs" \
    --max-parallel 1 "$@" "${config[@]}") || fail "submit-dataset.sh $*"
  read -r -a job_ids <<<"$(echo "$listing" | awk '{print $2}' | paste -sd' ' -)"
  [ ${#job_ids[@]} = 3 ] || fail "submit-dataset.sh printed '$listing'"
  local ids deadline=$(($(date +%s) + ${GF_SLURM_TEST_WAIT_S:-600}))
  ids=$(IFS=,; echo "${job_ids[*]}")
  while [ -n "$(squeue -h -j "$ids" 2>/dev/null)" ]; do
    [ "$(date +%s)" -lt "$deadline" ] || fail "jobs $ids still queued after ${GF_SLURM_TEST_WAIT_S:-600} s"
    sleep 0.2
  done
}
# "<array task id or -> <state> <exit code>" for every job or task of ID.
job_states() {
  scontrol -o show job "$1" | sed -n 's/.*ArrayTaskId=\([^ ]*\).*JobState=\([^ ]*\).*ExitCode=\([^ ]*\).*/\1 \2 \3/p;
    /ArrayTaskId=/!s/.*JobState=\([^ ]*\).*ExitCode=\([^ ]*\).*/- \1 \2/p' | sort
}
expect_states() {
  local got
  got=$(job_states "$1")
  [ "$got" = "$2" ] || fail "job $1: states '${got//$'\n'/, }', expected '${2//$'\n'/, }'"
}

# --- the config ---------------------------------------------------------------------------------------
sed -e 's/^name: .*/name: slurm_test/' -e 's/^turntable_step_deg: .*/turntable_step_deg: 15/' \
  -e 's/^steps: .*/steps: 24/' "$src/configs/rigs/turntable_3x_d435.yaml" >"$tmp/rig.yaml"
threads=$(($(nproc) >= 2 ? 2 : 1))
out=$tmp/out
objects=(cracker sugar pudding)
config=(GRASPFORGE="$graspforge" OUT="$out" THREADS="$threads" SEED=1 OBJECTS="${objects[*]}"
  TEST_OBJECTS=sugar GRASP_COUNT=8 AUGMENT=1 RIG="$tmp/rig.yaml")
unset MAKEFLAGS MFLAGS MAKELEVEL

t0=$(now)
start_cluster
t_cluster=$(now)

# 1. pudding's folder is a file: its render cannot write, before anything else is written.
mkdir -p "$out"
: >"$out/pudding"
submit_and_wait
read -r objects_job array_job merge_job <<<"${job_ids[*]}"
expect_states "$objects_job" "- COMPLETED 0:0"
expect_states "$array_job" "0 COMPLETED 0:0
1 COMPLETED 0:0
2 FAILED 2:0"
expect_states "$merge_job" "- CANCELLED 0:0"
grep -q "submit-dataset: pudding exit 2 " "$tmp/logs/pudding.log" || fail "pudding.log has no failed attempt"
[ ! -e "$out/dataset" ] || fail "the merge ran although a task failed"

# 2. pudding alone, then the merge.
rm "$out/pudding"
submit_and_wait --only pudding
read -r objects_job2 array_job2 merge_job2 <<<"${job_ids[*]}"
expect_states "$objects_job2" "- COMPLETED 0:0"
expect_states "$array_job2" "0 COMPLETED 0:0"
expect_states "$merge_job2" "- COMPLETED 0:0"
t_slurm=$(now)
for o in "${objects[@]}"; do
  [ -s "$out/$o/labels/manifest.jsonl" ] || fail "$o: no labels"
  [ "$(grep -c 'submit-dataset: .* exit 0 ' "$tmp/logs/$o.log")" = 1 ] || fail "$o.log: not one successful attempt"
done
[ -s "$out/dataset/validate_labels.json" ] || fail "no dataset/validate_labels.json"
grep -q "^validate-labels: .* samples lift" "$tmp/logs/merge.log" || fail "merge.log: no validate-labels summary"

# 3. The same config made locally, in the same folder, timed per step.
mv "$out" "$tmp/out.slurm"
declare -A local_s
local_make() {
  local t
  t=$(now)
  make -s -C "$src/datasets/ycb-boxes" "${config[@]}" "$1" >>"$tmp/local.log" 2>&1 || fail "local make $1 (see $tmp/local.log)"
  local_s[$1]=$(minus "$(now)" "$t")
}
for goal in objects "${objects[@]/#/object-}" all; do
  local_make "$goal"
done
t_local=$(now)
if ! diff -r "$tmp/out.slurm" "$out" >"$tmp/diff.txt"; then
  head -n 20 "$tmp/diff.txt" >&2
  fail "Slurm and local outputs differ ($(grep -c . "$tmp/diff.txt") lines of diff -r)"
fi
files=$(find "$out" -type f | wc -l)

# 4. Per array task: the gap between the end of the job it waited for (the objects job, or the task before
# it: --max-parallel 1) and its start, both stamped by the job scripts themselves.
stamps() { # "S <start>" and "E <end>" of each attempt of job script LABEL in LOG
  sed -n "s/^submit-dataset: $1 start \([0-9.]*\) .*/S \1/p; s/^submit-dataset: $1 exit [0-9]* end \([0-9.]*\)/E \1/p" "$2"
}
gaps=$(
  {
    stamps objects "$tmp/logs/objects.log"
    for o in "${objects[@]}"; do stamps "$o" "$tmp/logs/$o.log" | sed "s/\$/ $o/"; done
    stamps merge "$tmp/logs/merge.log" | sed 's/$/ merge/'
  } | sort -k2,2n | awk '
    $1 == "E" { last_end = $2 }
    $1 == "S" && NF == 3 { printf "%s %.3f\n", $3, $2 - last_end }'
)
echo "slurm_test: gap before each array task (s): ${gaps//$'\n'/, }"
mean_gap=$(echo "$gaps" | grep -v '^merge' | awk '{ s += $2; n++ } END { printf "%.3f", s / n }')
merge_gap=$(echo "$gaps" | awk '$1 == "merge" { print $2 }')
task_make=$(for o in "${objects[@]}"; do
  stamps "$o" "$tmp/logs/$o.log" | tail -n 2 | paste -sd' ' | awk -v o="$o" -v l="${local_s[object-$o]}" \
    '{ printf "%s %.2f/%.2f ", o, $4 - $2, l }'
done)
printf 'slurm_test: cluster start %.1f s; Slurm run (2 rounds) %.1f s; local make %.1f s; %s files identical\n' \
  "$(minus "$t_cluster" "$t0")" "$(minus "$t_slurm" "$t_cluster")" "$(minus "$t_local" "$t_slurm")" "$files"
echo "slurm_test: make time per object in its task / locally (s): $task_make"
echo "slurm_test: mean gap per array task $mean_gap s (at most $max_gap_s), merge job $merge_gap s"
awk -v g="$mean_gap" -v m="$max_gap_s" 'BEGIN { exit !(g <= m) }' ||
  fail "mean Slurm overhead per array task $mean_gap s > $max_gap_s s"
echo "slurm_test: OK"
