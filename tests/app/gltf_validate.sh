#!/usr/bin/env bash
# The glTF export against the Khronos glTF-Validator: exports a model, a model in a
# posture, 3 s of the two-human game, 2 s of a crowd scene and the shipped motion
# capture played on the man (`simhuman mocap --glb`), then validates each
# (tests/app/gltf_validate.mjs). Installs the validator from npm into NPM_PREFIX the
# first time (the README's test command needs nothing else).
#   gltf_validate.sh SIMHUMAN_EXE NPM_PREFIX SOURCE_DIR
set -euo pipefail
exe=$1 prefix=$2 src=$3
if [[ ! -d "$prefix/node_modules/gltf-validator" ]]; then
  mkdir -p "$prefix"
  npm install --prefix "$prefix" --no-audit --no-fund --loglevel=error gltf-validator@2.0.0-dev.3.10
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$exe" export "$src/data/man.dat" -o "$out/man.glb"
"$exe" export "$src/data/woman.dat" --posture "$src/data/throw.pos" -o "$out/woman_throw.glb"
"$exe" export --demo --seconds 3 --fps 20 -o "$out/demo.glb"
"$exe" export "$src/data/scenes/crowd/head_on.json" --seconds 2 --fps 10 -o "$out/head_on.glb"
"$exe" mocap --walk-after 1 --glb "$out/mocap.glb" > /dev/null
node "$src/tests/app/gltf_validate.mjs" "$prefix" "$out"/*.glb
