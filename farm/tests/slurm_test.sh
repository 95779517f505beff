#!/usr/bin/env bash
# `dustdome farm submit` against a real Slurm (issue [farm] item 5): a single-node cluster on
# loopback (slurm_cluster.sh), the tiny show as a job array of 3 tasks, then a --missing-only
# resubmission after a frame is lost. Checks that `dustdome farm status` reports the sequence
# complete and that every frame is identical to a local render. If the cluster does not start,
# the test fails with the daemons' logs; it never skips.
# Usage: slurm_test.sh DUSTDOME SOURCE_DIR WORK_DIR CACHE_DIR
set -uo pipefail
dustdome=$1 src=$2 work=$3
export DUSTDOME_CACHE_DIR=$4
show=$src/farm/tests/data/tiny.yaml
job_timeout=${FARM_JOB_TIMEOUT:-90}
# shellcheck source=slurm_cluster.sh
source "$src/farm/tests/slurm_cluster.sh"

rm -rf "$work"
mkdir -p "$work"
# The cluster's folder is short: munge's socket path must fit a sockaddr_un (108 bytes).
cluster=$(mktemp -d /tmp/dd-slurm.XXXXXX)
cleanup() {
  slurm_cluster_stop
  rm -rf "$cluster"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*" >&2
  slurm_cluster_logs
  for f in "$work"/slurm-out/farm/logs/*.log; do
    [[ -f $f ]] && { echo "----- $f -----" >&2; tail -n 20 "$f" >&2; }
  done
  exit 1
}

# Waits for every task of job $1 to leave the queue, then checks each finished COMPLETED.
wait_for_job() {
  local id=$1 tasks=$2 t=0
  # Here-strings, not `squeue | grep -q`: under pipefail, grep -q closing the pipe early can
  # SIGPIPE the writer and end the wait while the job still runs.
  while grep -q . <<<"$(squeue -h -j "$id" -o %i 2>/dev/null)"; do
    ((t++ < job_timeout * 2)) || fail "job $id still queued or running after ${job_timeout}s: $(squeue -j "$id" 2>&1)"
    sleep 0.5
  done
  local done
  done=$(grep -c "ArrayJobId=$id .*JobState=COMPLETED\|JobState=COMPLETED.*ArrayJobId=$id " "$cluster/log/jobcomp.txt" 2>/dev/null)
  [[ $done == "$tasks" ]] || fail "job $id: $done of $tasks tasks COMPLETED: $(grep "ArrayJobId=$id " "$cluster/log/jobcomp.txt" 2>&1)"
}

# The reference: the same frames rendered here, in one run.
"$dustdome" render "$show" --quiet --out "$work/local" >/dev/null || fail "local render"

slurm_cluster_start "$cluster" || fail "the Slurm cluster did not start"
sinfo

out=$work/slurm-out
submit=$("$dustdome" farm submit "$show" --chunk 2 --cpus 1 --mem 1G --time 5 --out "$out") ||
  fail "farm submit: $submit"
echo "$submit"
id=$(sed -n 's/^submitted job \([0-9]*\):.*/\1/p' <<<"$submit")
[[ -n $id ]] || fail "no job id in: $submit"
[[ -f $out/farm/tiny.sbatch ]] || fail "no batch script in the output folder"
grep -qx "#SBATCH --array=0-2" "$out/farm/tiny.sbatch" || fail "6 frames in chunks of 2 are not 3 tasks"
wait_for_job "$id" 3
"$dustdome" farm status "$show" --out "$out" || fail "farm status after the job: exit $?"
for f in "$work"/local/tiny.*.exr; do
  cmp "$f" "$out/$(basename "$f")" || fail "$(basename "$f") from Slurm differs from the local render"
done
echo "job $id: 6 frames complete and identical to the local render"

# A lost frame and a broken one: --missing-only resubmits just those (one task of 2 frames).
rm "$out/tiny.00001.exr"
head -c 500 "$work/local/tiny.00004.exr" >"$out/tiny.00004.exr"
"$dustdome" farm status "$show" --out "$out" >/dev/null && fail "status did not notice the lost frames"
submit=$("$dustdome" farm submit "$show" --chunk 2 --cpus 1 --mem 1G --time 5 --out "$out" --missing-only 2>/dev/null) ||
  fail "farm submit --missing-only: $submit"
echo "$submit"
id=$(sed -n 's/^submitted job \([0-9]*\):.*/\1/p' <<<"$submit")
[[ -n $id ]] || fail "no job id in: $submit"
grep -q "frames 1,4$" <<<"$submit" || fail "--missing-only did not select frames 1 and 4"
wait_for_job "$id" 1
"$dustdome" farm status "$show" --out "$out" || fail "farm status after --missing-only: exit $?"
for f in "$work"/local/tiny.*.exr; do
  cmp "$f" "$out/$(basename "$f")" || fail "$(basename "$f") differs after --missing-only"
done
echo "PASS"
rm -rf "$work"
