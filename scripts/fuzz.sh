#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build for a fixed time each.
#   scripts/fuzz.sh [BUILD_DIR] [SECONDS]      (defaults: build-fuzz 60)
# Targets are listed in BUILD_DIR/fuzz/fuzz_targets.txt (written by fuzz/CMakeLists.txt).
# Environment: FUZZ_TARGETS="a b" runs only those; FUZZ_FLAGS adds libFuzzer flags.
# Corpus: fuzz/corpus-<name>/ (grows, ignored by git) plus fuzz/seeds/<name>/ if present.
# Crashes are written to BUILD_DIR/fuzz/artifacts/<name>/; any failure fails the run
# after all targets have had their turn.
set -euo pipefail
cd "$(dirname "$0")/.."

build=${1:-build-fuzz}
seconds=${2:-60}
list="$build/fuzz/fuzz_targets.txt"

if [[ ! -f "$list" ]]; then
  echo "fuzz.sh: $list not found; configure with -DSIMHUMAN_BUILD_FUZZ=ON first" >&2
  exit 1
fi
if [[ ! -s "$list" ]]; then
  echo "no fuzz targets (add fuzz/<name>_fuzz.cpp)"
  exit 0
fi

failed=()
ran=0
while read -r name exe <&3; do
  [[ -n "$name" ]] || continue
  if [[ -n "${FUZZ_TARGETS:-}" && " $FUZZ_TARGETS " != *" $name "* ]]; then continue; fi
  corpus="fuzz/corpus-$name"
  artifacts="$build/fuzz/artifacts/$name"
  mkdir -p "$corpus" "$artifacts"
  dirs=("$corpus")
  [[ -d "fuzz/seeds/$name" ]] && dirs+=("fuzz/seeds/$name")
  echo "== fuzz $name: ${seconds}s, corpus ${dirs[*]}"
  # shellcheck disable=SC2086  # FUZZ_FLAGS is a list of flags
  if "$exe" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$artifacts/" ${FUZZ_FLAGS:-} "${dirs[@]}"; then
    echo "== fuzz $name: ok"
  else
    echo "== fuzz $name: FAILED (inputs in $artifacts/)"
    failed+=("$name")
  fi
  ran=$((ran + 1))
done 3< "$list"

if [[ $ran -eq 0 ]]; then
  echo "no fuzz targets matched FUZZ_TARGETS='${FUZZ_TARGETS:-}'" >&2
  exit 1
fi
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzz.sh: failing targets: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz.sh: $ran target(s) ran ${seconds}s each without failures"
