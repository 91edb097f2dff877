#!/usr/bin/env bash
# A crowd over MPI processes filmed: process 0 draws every process's people from
# the poses they send it at each frame (docs/crowds.md §9). The video has every
# frame, and filming does not change the crowd (the same people hash as one process
# without a video).
#   tests/mpi/video_from_ranks.sh SIMHUMAN SCENE
set -euo pipefail
simhuman=$1 scene=$2
mpi=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)
field() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))$2)" "$1"; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$simhuman" crowd "$scene" --seconds 3 --threads 1 --json >"$out/one.json" 2>/dev/null
"${mpi[@]}" -np 2 "$simhuman" crowd "$scene" --seconds 3 --threads 1 --video "$out/v.mp4" --fps 5 --width 320 \
  --height 180 --json >"$out/two.json" 2>"$out/two.err" || { cat "$out/two.err"; exit 1; }
frames=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$out/v.mp4")
echo "2 processes filmed: $frames frames, $(field "$out/two.json" "['draw_bytes_per_frame']") bytes of poses a frame;" \
  "people hash $(field "$out/two.json" "['people_hash']"), one process without a video $(field "$out/one.json" "['people_hash']")"
[[ $frames -eq 15 ]] || { echo "FAIL: expected 15 frames (3 s at 5 fps)"; exit 1; }
[[ $(field "$out/two.json" "['people_hash']") == $(field "$out/one.json" "['people_hash']") ]] ||
  { echo "FAIL: filming changed the crowd"; exit 1; }
