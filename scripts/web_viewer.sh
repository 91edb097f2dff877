#!/usr/bin/env bash
# Builds the browser viewer (web/viewer/) into a folder a static web server can
# serve: the page, its script, three.js from npm (the module and the loader and
# controls it uses), and the runs given.
#   scripts/web_viewer.sh OUT_DIR [RUN.glb ...] [--serve [PORT]]
# three.js is installed with npm into build/npm the first time (THREE_VERSION).
# With --serve it then serves OUT_DIR on http://localhost:PORT/ (default 8000) with
# Python's http.server: open http://localhost:8000/?run=RUN.glb.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:?usage: web_viewer.sh OUT_DIR [RUN.glb ...] [--serve [PORT]]}
shift
npm_dir=${SIMHUMAN_NPM_DIR:-$root/build/npm}
THREE_VERSION=0.170.0
runs=() serve=0 port=8000
while [[ $# -gt 0 ]]; do
  case "$1" in
    --serve) serve=1; if [[ $# -gt 1 && "$2" =~ ^[0-9]+$ ]]; then port=$2; shift; fi ;;
    *) runs+=("$1") ;;
  esac
  shift
done
three=$npm_dir/node_modules/three
if [[ ! -f "$three/package.json" ]] || ! grep -q "\"version\": \"$THREE_VERSION\"" "$three/package.json"; then
  mkdir -p "$npm_dir"
  npm install --prefix "$npm_dir" --no-audit --no-fund --loglevel=error "three@$THREE_VERSION"
fi
mkdir -p "$out/three/addons/loaders" "$out/three/addons/controls" "$out/three/addons/utils"
cp "$root/web/viewer/index.html" "$root/web/viewer/viewer.js" "$out/"
cp "$three/build/three.module.js" "$out/three/"
cp "$three/examples/jsm/loaders/GLTFLoader.js" "$out/three/addons/loaders/"
cp "$three/examples/jsm/controls/OrbitControls.js" "$out/three/addons/controls/"
cp "$three/examples/jsm/utils/BufferGeometryUtils.js" "$out/three/addons/utils/"
cp "$three/LICENSE" "$out/three/"
for r in "${runs[@]}"; do cp "$r" "$out/"; done
echo "web viewer in $out (three.js $THREE_VERSION); serve the folder and open index.html?run=FILE.glb"
if [[ $serve -eq 1 ]]; then
  echo "serving on http://localhost:$port/  (Ctrl-C stops)"
  exec python3 -m http.server --directory "$out" "$port"
fi
