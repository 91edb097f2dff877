#!/usr/bin/env bash
# The browser viewer (web/viewer/) in headless Chromium: exports 6 s of the head-on
# crowd scene (two people walking past each other), builds the viewer folder around
# it (scripts/web_viewer.sh) and runs tests/web/viewer_test.mjs, which leaves its
# screenshots in OUT_DIR. Installs puppeteer-core (and three.js) from npm into
# NPM_PREFIX the first time; Chromium is Debian's (scripts/deps.sh).
#   viewer_test.sh SIMHUMAN_EXE NPM_PREFIX SOURCE_DIR OUT_DIR
set -euo pipefail
exe=$1 prefix=$2 src=$3 out=$4
if [[ ! -d "$prefix/node_modules/puppeteer-core" ]]; then
  mkdir -p "$prefix"
  npm install --prefix "$prefix" --no-audit --no-fund --loglevel=error puppeteer-core@23.11.1
fi
mkdir -p "$out"
"$exe" export "$src/data/scenes/crowd/head_on.json" --seconds 6 --fps 15 -o "$out/head_on.glb"
SIMHUMAN_NPM_DIR=$prefix "$src/scripts/web_viewer.sh" "$out/site" "$out/head_on.glb"
node "$src/tests/web/viewer_test.mjs" "$prefix" "$out/site" head_on.glb "$out"
