#!/usr/bin/env bash
# The crowd over MPI processes ends with the same people as one process: runs
# `simhuman crowd SCENE` once without mpirun, then under `mpirun -np N` for each N
# given, and compares the people hashes (docs/crowds.md §9). Also checks that the
# runs over several processes did hand people across (migrations) and that the
# counts agree.
#   tests/mpi/same_crowd_on_ranks.sh SIMHUMAN SCENE SECONDS [--points] -- N...
set -euo pipefail
simhuman=$1 scene=$2 seconds=$3
shift 3
extra=()
while [[ $# -gt 0 && $1 != -- ]]; do extra+=("$1"); shift; done
shift
mpi=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
field() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))$2)" "$1"; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$simhuman" crowd "$scene" --seconds "$seconds" --threads 1 --json "${extra[@]}" >"$out/one.json" 2>/dev/null
want=$(field "$out/one.json" "['people_hash']")
left=$(field "$out/one.json" "['left']")
overlaps=$(field "$out/one.json" "['overlaps']['deeper_than_1cm']")
echo "one process: people hash $want, $left out, $overlaps overlaps"
status=0
for n in "$@"; do
  "${mpi[@]}" -np "$n" "$simhuman" crowd "$scene" --seconds "$seconds" --threads 1 --json "${extra[@]}" \
    >"$out/$n.json" 2>"$out/$n.err" || { echo "mpirun -np $n failed:"; cat "$out/$n.err"; exit 1; }
  got=$(field "$out/$n.json" "['people_hash']")
  echo "$n processes: people hash $got, $(field "$out/$n.json" "['left']") out," \
    "$(field "$out/$n.json" "['overlaps']['deeper_than_1cm']") overlaps," \
    "$(field "$out/$n.json" "['migrations']") migrations, $(field "$out/$n.json" "['ghosts_per_step']") ghosts" \
    "and $(field "$out/$n.json" "['bytes_per_step']") bytes per step, neighbours $(field "$out/$n.json" "['neighbours_per_rank']")," \
    "imbalance $(field "$out/$n.json" "['imbalance']")"
  [[ $got == "$want" ]] || { echo "FAIL: $n processes end with other people than one"; status=1; }
  [[ $(field "$out/$n.json" "['ranks']") == "$n" ]] || { echo "FAIL: the report says another process count"; status=1; }
  [[ $(field "$out/$n.json" "['left']") == "$left" ]] || { echo "FAIL: other people left"; status=1; }
  [[ $(field "$out/$n.json" "['overlaps']['deeper_than_1cm']") == "$overlaps" ]] || { echo "FAIL: other overlaps"; status=1; }
  if [[ $n -gt 1 && $(field "$out/$n.json" "['migrations']") -eq 0 ]]; then
    echo "FAIL: nobody crossed between processes: the test proves nothing"; status=1
  fi
done
exit $status
