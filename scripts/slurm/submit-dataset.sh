#!/usr/bin/env bash
# Submits a dataset recipe to Slurm: one array task per object, then the merge and validate-labels job.
#
#   scripts/slurm/submit-dataset.sh RECIPE [options] [VAR=value ...]
#
#   scripts/slurm/submit-dataset.sh datasets/ycb-boxes GRASPFORGE=$PWD/build/bin/graspforge \
#       OUT=/shared/ycb THREADS=4
#
# RECIPE is a folder under datasets/ whose Makefile has the targets `objects` (the shared step, run once),
# `object-<o>` (one object's chain up to its labels), `all` (merge + validate-labels) and `print-VAR`.
# VAR=value arguments go to every make call unchanged, as in `make -C RECIPE VAR=value`: relative paths
# (OUT, GRASPFORGE, RIG) are relative to RECIPE, so give absolute ones. Three jobs are submitted:
#   objects   `make objects` (objects.yaml -> OUT/objects), so that no two tasks race on it;
#   array     task i runs `make object-<object i>`, after `objects` succeeded;
#   merge     `make all`, with --dependency=afterok:<array> --kill-on-invalid-dep=yes: it starts when every
#             task succeeded and is cancelled (not left pending) when one failed.
# stdout gets one line per job, `<name> <job id> <log>`; the logs go to LOGS (default OUT/logs):
# objects.log, <object>.log (appended to by every attempt, each framed by `submit-dataset:` lines with its
# job id, start time and exit status), merge.log, and Slurm's own messages per task (time limits,
# cancellations) in slurm/<array id>_<task>.out.
#
# A failed task: read LOGS/<object>.log, fix the cause, and resubmit that object alone with the same
# variables plus `--only OBJECT` (repeatable, or a comma-separated list): its chain resumes where make
# stopped, and a new merge job follows it. The objects job is submitted again too (a no-op when done).
#
# Options:
#   --only OBJECT[,OBJECT]   submit these objects only (each must be in the recipe's OBJECTS)
#   --logs DIR               log folder (default OUT/logs); keep it outside OUT to leave OUT as make makes it
#   --max-parallel K         at most K tasks at once (--array=...%K, like make -jK)
#   --cpus-per-task N        CPUs per job (default THREADS when it is above 0, else 1): set THREADS=N too,
#                            since the stages use THREADS threads (0 = every core of the node)
#   --sbatch ARG             one more sbatch option for every job (repeatable): --sbatch=--partition=long
#   -h, --help               this text
# Other sbatch settings come from the environment as usual (SBATCH_PARTITION, SBATCH_TIMELIMIT, ...);
# jobs inherit the submitting shell's environment, SLURM_CONF included.
set -euo pipefail

usage() {
  sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"
  exit "$1"
}
die() {
  echo "submit-dataset: $*" >&2
  exit 2
}

recipe=""
only=()
logs=""
max_parallel=""
cpus=""
sbatch_extra=()
vars=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h | --help) usage 0 ;;
    --only | --logs | --max-parallel | --cpus-per-task | --sbatch)
      [ $# -ge 2 ] || die "$1 needs a value"
      set -- "$1=$2" "${@:3}"
      continue
      ;;
    --only=*) IFS=', ' read -r -a names <<<"${1#*=}" && only+=("${names[@]}") ;;
    --logs=*) logs=${1#*=} ;;
    --max-parallel=*) max_parallel=${1#*=} ;;
    --cpus-per-task=*) cpus=${1#*=} ;;
    --sbatch=*) sbatch_extra+=("${1#*=}") ;;
    -*) die "unknown option $1 (see --help)" ;;
    *=*) vars+=("$1") ;;
    *)
      [ -z "$recipe" ] || die "one RECIPE only (got '$recipe' and '$1')"
      recipe=$1
      ;;
  esac
  shift
done
[ -n "$recipe" ] || usage 2 >&2
[ -f "$recipe/Makefile" ] || die "$recipe/Makefile: no such recipe"
recipe_dir=$(cd "$recipe" && pwd)
name=$(basename "$recipe_dir")
command -v sbatch >/dev/null || die "sbatch not found (Debian: slurm-client)"
case "$max_parallel" in "" | [1-9] | [1-9][0-9]*) ;; *) die "--max-parallel must be a positive integer" ;; esac
case "$cpus" in "" | [1-9] | [1-9][0-9]*) ;; *) die "--cpus-per-task must be a positive integer" ;; esac

# A submitting make's job server is not the jobs' to use, and sbatch would export it.
unset MAKEFLAGS MFLAGS MAKELEVEL
make_args=(-C "$recipe_dir" ${vars[@]+"${vars[@]}"})
print() { make --no-print-directory -s "${make_args[@]}" "print-$1"; }

read -r -a objects <<<"$(print OBJECTS)"
[ ${#objects[@]} -gt 0 ] || die "$recipe: OBJECTS is empty"
if [ ${#only[@]} -gt 0 ]; then
  for o in "${only[@]}"; do
    case " ${objects[*]} " in *" $o "*) ;; *) die "--only $o: not in OBJECTS (${objects[*]})" ;; esac
  done
  objects=("${only[@]}")
fi
out=$(print OUT)
case "$out" in /*) ;; *) out=$recipe_dir/$out ;; esac
logs=${logs:-$out/logs}
mkdir -p "$logs/slurm"
logs=$(cd "$logs" && pwd)
if [ -z "$cpus" ]; then
  threads=$(print THREADS)
  case "$threads" in [1-9] | [1-9][0-9]*) cpus=$threads ;; *) cpus=1 ;; esac
fi

# The job scripts: bash, with every value quoted once here.
q() { printf '%q ' "$@"; }
make_line="make $(q "${make_args[@]}")"
# $1 = the label in the log frame, $2 = the make goal (a shell word, expanded in the job).
job_body() {
  cat <<EOF
echo "submit-dataset: $1 start \$(date +%s.%N) job \${SLURM_ARRAY_JOB_ID:-\$SLURM_JOB_ID}\${SLURM_ARRAY_TASK_ID:+_\$SLURM_ARRAY_TASK_ID} on \$(hostname) \$(date -u +%FT%TZ)"
$make_line$2
rc=\$?
echo "submit-dataset: $1 exit \$rc end \$(date +%s.%N)"
exit \$rc
EOF
}
submit() {
  sbatch --parsable --chdir="$recipe_dir" --cpus-per-task="$cpus" ${sbatch_extra[@]+"${sbatch_extra[@]}"} "$@" |
    cut -d';' -f1
}

objects_job=$(
  {
    echo '#!/bin/bash'
    job_body objects objects
  } | submit --job-name="gf-$name-objects" --output="$logs/objects.log" --open-mode=append
)
echo "objects $objects_job $logs/objects.log"

array="0-$((${#objects[@]} - 1))${max_parallel:+%$max_parallel}"
# shellcheck disable=SC2016 # $o and $SLURM_ARRAY_TASK_ID are the job's to expand
array_job=$(
  {
    echo '#!/bin/bash'
    echo "objects=($(q "${objects[@]}"))"
    echo 'o=${objects[$SLURM_ARRAY_TASK_ID]}'
    echo "exec >>$(printf %q "$logs")/\"\$o.log\" 2>&1"
    job_body '$o' ' "object-$o"'
  } | submit --job-name="gf-$name" --array="$array" --output="$logs/slurm/%A_%a.out" \
    --dependency="afterok:$objects_job" --kill-on-invalid-dep=yes
)
echo "array $array_job $logs/{$(
  IFS=,
  echo "${objects[*]}"
)}.log"

merge_job=$(
  {
    echo '#!/bin/bash'
    job_body merge all
  } | submit --job-name="gf-$name-merge" --output="$logs/merge.log" --open-mode=append \
    --dependency="afterok:$array_job" --kill-on-invalid-dep=yes
)
echo "merge $merge_job $logs/merge.log"
echo "submit-dataset: ${#objects[@]} tasks (${objects[*]}); a failed one: read its log, then resubmit" \
  "with the same arguments and --only OBJECT" >&2
