#!/usr/bin/env bash
# Weak and strong scaling of the crowd over MPI processes (docs/crowds.md §9):
#   bench/mpi_scaling.sh [SIMHUMAN] [SECONDS]
# Strong: one fixed crowd (a 60 m x 20 m hall, 2,000 walkers) on 1, 2 and 4
# processes. Weak: the hall grows with the processes (20 m x 20 m and 500 walkers
# per process). Each run is SECONDS of simulated time (default 10) with one thread
# per process; the table gives the wall ms per tick of the tick loop, the ghosts and
# bytes per step, the migrations, and the efficiency against one process (strong:
# t1 / (N t_N); weak: t1 / t_N). On a machine with fewer cores than processes the
# processes share them (mpirun --oversubscribe), which the efficiency shows.
set -euo pipefail
simhuman=${1:-build/app/simhuman}
seconds=${2:-10}
mpi=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

# A hall `width` m x 20 m with `people` walkers who start spread over it and walk to
# exits on its two short walls.
hall() {
  python3 - "$1" "$2" "$3" <<'PY'
import json, sys
width, people, path = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
h = width / 2
scene = {
    "description": f"scaling hall {width:g} m x 20 m, {people} walkers (bench/mpi_scaling.sh)",
    "plan": {
        "floor": {"rect": [-h, -10, h, 10]},
        "exits": [{"name": "west", "a": [-h, 3], "b": [-h, -3]}, {"name": "east", "a": [h, -3], "b": [h, 3]}],
        "regions": [{"name": "everyone", "rect": [-h + 1, -9, h - 1, 9], "count": people}],
    },
    "crowd": {"seed": 5, "locomotion": "walker"},
}
json.dump(scene, open(path, "w"), indent=1)
PY
}

run() {  # run N SCENE -> prints "ms_per_tick ghosts bytes migrations people"
  local n=$1 scene=$2 json=$out/run.json
  if [[ $n -eq 1 ]]; then
    "$simhuman" crowd "$scene" --seconds "$seconds" --threads 1 --json >"$json" 2>/dev/null
  else
    "${mpi[@]}" -np "$n" "$simhuman" crowd "$scene" --seconds "$seconds" --threads 1 --json >"$json" 2>/dev/null
  fi
  python3 - "$json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
ticks = max(1.0, j["seconds"] * 60)
print(f'{1000 * j["run_s"] / ticks:.3f} {j.get("ghosts_per_step", 0):.0f} {j.get("bytes_per_step", 0):.0f} '
      f'{j.get("migrations", 0)} {j["humans"]}')
PY
}

echo "strong scaling: one hall 60 m x 20 m, 2000 walkers, $seconds s, one thread per process"
hall 60 2000 "$out/strong.json"
printf '%-9s %-7s %-12s %-9s %-11s %-10s %s\n' processes people ms/tick ghosts bytes/step migrations efficiency
t1=
for n in 1 2 4; do
  read -r ms ghosts bytes mig people < <(run "$n" "$out/strong.json")
  [[ -z $t1 ]] && t1=$ms
  eff=$(python3 -c "print(f'{$t1 / ($n * $ms):.2f}')")
  printf '%-9s %-7s %-12s %-9s %-11s %-10s %s\n' "$n" "$people" "$ms" "$ghosts" "$bytes" "$mig" "$eff"
done
echo
echo "weak scaling: 20 m x 20 m and 500 walkers per process, $seconds s"
printf '%-9s %-7s %-12s %-9s %-11s %-10s %s\n' processes people ms/tick ghosts bytes/step migrations efficiency
t1=
for n in 1 2 4; do
  hall $((20 * n)) $((500 * n)) "$out/weak$n.json"
  read -r ms ghosts bytes mig people < <(run "$n" "$out/weak$n.json")
  [[ -z $t1 ]] && t1=$ms
  eff=$(python3 -c "print(f'{$t1 / $ms:.2f}')")
  printf '%-9s %-7s %-12s %-9s %-11s %-10s %s\n' "$n" "$people" "$ms" "$ghosts" "$bytes" "$mig" "$eff"
done
