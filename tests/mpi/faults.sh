#!/usr/bin/env bash
# A process of an MPI crowd that hangs or dies stops the whole run with an error
# naming it (and the last checkpoint), instead of leaving the others waiting for
# ever (docs/crowds.md §9). SIMHUMAN_CROWD_FAULT=RANK:SECONDS:hang|exit makes that
# process hang or exit when the run reaches SECONDS of simulated time.
#   tests/mpi/faults.sh SIMHUMAN SCENE
set -uo pipefail
simhuman=$1 scene=$2
mpi=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
status=0
for fault in hang exit; do
  start=$SECONDS
  timeout 240 "${mpi[@]}" -np 3 -x SIMHUMAN_CROWD_FAULT="1:6:$fault" "$simhuman" crowd "$scene" --seconds 30 \
    --threads 1 --points --mpi-timeout 5 --checkpoint "$out/run.ckpt" --checkpoint-every 3 --json \
    >"$out/$fault.out" 2>"$out/$fault.err"
  rc=$?
  took=$((SECONDS - start))
  echo "process 1 told to $fault at 6 s: mpirun exit $rc after $took s; its messages:"
  grep -E "process|Process name|checkpoint" "$out/$fault.err" | grep -v "crowd: t =" | head -6
  if [[ $rc -eq 0 || $rc -eq 124 ]]; then echo "FAIL: the run did not stop with an error ($rc)"; status=1; fi
  # A hang: the others' deadline names it. A death: mpirun ends the job at once and
  # names it itself ("Process name: [[job,1],1]"), after the checkpoint lines.
  if ! grep -qE "no answer from process 1 |Process name: \[\[[0-9]+,[0-9]+\],1\]" "$out/$fault.err"; then
    echo "FAIL: process 1 is not named"; status=1
  fi
  grep -q "last checkpoint .* at t = 3.0 s" "$out/$fault.err" || { echo "FAIL: the last checkpoint (3 s) is not named"; status=1; }
  # What survived the fault resumes: on to 12 s in one process, as a run that never failed.
  "$simhuman" crowd "$scene" --seconds 12 --threads 1 --points --resume "$out/run.ckpt" --json >"$out/resumed.json" 2>/dev/null
  "$simhuman" crowd "$scene" --seconds 12 --threads 1 --points --json >"$out/whole.json" 2>/dev/null
  hash() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['people_hash'])" "$1"; }
  if [[ $(hash "$out/resumed.json") != $(hash "$out/whole.json") ]]; then
    echo "FAIL: the checkpoint left by the fault does not resume to the same crowd"; status=1
  else
    echo "  its checkpoint resumed on one process ends as a run that never failed ($(hash "$out/whole.json"))"
  fi
  [[ -s $out/run.ckpt ]] || { echo "FAIL: no checkpoint survived"; status=1; }
done
exit $status
