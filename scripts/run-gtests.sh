#!/usr/bin/env bash
# scripts/run-gtests.sh BUILD_DIR JOBS EXE...: runs GoogleTest executables of a build
# directly (not through ctest), each split into JOBS shards run at once
# (GTEST_TOTAL_SHARDS / GTEST_SHARD_INDEX), in the executable's own directory as
# ctest would. For a sanitizer pass over a subset of the suite (`make test-asan
# ASAN_TARGETS=...`): only those executables need building, and one process per
# shard is much cheaper than one per test. Prints each failing shard's output; exits
# non-zero when any shard fails.
set -uo pipefail
build=${1:?usage: scripts/run-gtests.sh BUILD_DIR JOBS EXE...}
jobs=${2:?}
shift 2
[[ $# -gt 0 ]] || { echo "run-gtests.sh: no executables given" >&2; exit 2; }
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT
failed=0
for name in "$@"; do
  exe=$(find "$(cd "$build" && pwd)" -type f -name "$name" -perm -u+x -not -path '*/CMakeFiles/*' | head -1)
  if [[ -z $exe ]]; then
    echo "run-gtests.sh: $name not found under $build (built?)" >&2
    failed=1
    continue
  fi
  start=$(date +%s)
  pids=()
  for ((i = 0; i < jobs; i++)); do
    (cd "$(dirname "$exe")" && GTEST_TOTAL_SHARDS=$jobs GTEST_SHARD_INDEX=$i "$exe" --gtest_brief=1) \
      >"$logs/$name.$i" 2>&1 &
    pids+=($!)
  done
  status=ok
  for ((i = 0; i < jobs; i++)); do
    if ! wait "${pids[$i]}"; then
      status=FAILED
      failed=1
      echo "---- $name shard $i/$jobs:"
      cat "$logs/$name.$i"
    fi
  done
  tests=$(cat "$logs/$name".* | sed -n 's/^\[==========\] \([0-9]*\) tests\{0,1\} from .* ran\..*/\1/p' |
          awk '{s += $1} END {print s + 0}')
  echo "run-gtests.sh: $name: $status, $tests tests in $(($(date +%s) - start)) s"
done
exit $failed
