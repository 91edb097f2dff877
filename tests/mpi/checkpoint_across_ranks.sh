#!/usr/bin/env bash
# A crowd checkpointed on one number of MPI processes and resumed on another ends
# with the same people as one process run without a break (docs/crowds.md §9):
# one process runs SECONDS; `mpirun -np A` runs half of it with --checkpoint; then
# `mpirun -np B --resume` runs on to SECONDS; the people hashes must agree.
#   tests/mpi/checkpoint_across_ranks.sh SIMHUMAN SCENE SECONDS A B
set -euo pipefail
simhuman=$1 scene=$2 seconds=$3 a=$4 b=$5
mpi=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
hash_of() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['people_hash'])" "$1"; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
half=$(python3 -c "print($seconds / 2)")
"$simhuman" crowd "$scene" --seconds "$seconds" --threads 1 --json >"$out/whole.json" 2>/dev/null
"${mpi[@]}" -np "$a" "$simhuman" crowd "$scene" --seconds "$half" --threads 1 --checkpoint "$out/run.ckpt" \
  --json >"$out/first.json" 2>"$out/first.err" || { cat "$out/first.err"; exit 1; }
"${mpi[@]}" -np "$b" "$simhuman" crowd "$scene" --seconds "$seconds" --threads 1 --resume "$out/run.ckpt" \
  --json >"$out/second.json" 2>"$out/second.err" || { cat "$out/second.err"; exit 1; }
want=$(hash_of "$out/whole.json") got=$(hash_of "$out/second.json")
echo "one process for $seconds s: $want; $a processes to $half s, checkpoint of $(stat -c %s "$out/run.ckpt") bytes," \
  "then $b processes to $seconds s: $got"
[[ $got == "$want" ]] || { echo "FAIL: the resumed run ends with other people"; exit 1; }
