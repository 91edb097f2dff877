#!/usr/bin/env bash
# scripts/tidy.sh BUILD_DIR JOBS [DIR...]: runs clang-tidy (the repository's
# .clang-tidy) on every translation unit of BUILD_DIR/compile_commands.json under the
# given source directories (default: the libraries and the app), then prints the
# diagnostics per check, each counted once even when a header is seen by many files.
# The full output is BUILD_DIR/tidy.log. Exit 0 unless TIDY_STRICT=1 and there are
# diagnostics, which are then printed too (the code is clean and CI runs it strict;
# see README, Habits).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: scripts/tidy.sh BUILD_DIR JOBS [DIR...]}
jobs=${2:-2}
shift 2 || true
dirs=("$@")
[[ ${#dirs[@]} -gt 0 ]] || dirs=(ecs components systems io app)
db="$build/compile_commands.json"
[[ -f $db ]] || { echo "tidy.sh: $db not found (configure with CMAKE_EXPORT_COMPILE_COMMANDS=ON)" >&2; exit 1; }
tidy=${CLANG_TIDY:-clang-tidy}
root=$(pwd)

# The sources: the "file" entries of the database under the chosen directories.
pattern=$(printf '|%s' "${dirs[@]}")
mapfile -t files < <(sed -n 's/^ *"file": "\(.*\)",\{0,1\}$/\1/p' "$db" | sort -u |
  grep -E "^$root/(${pattern:1})/" || true)
[[ ${#files[@]} -gt 0 ]] || { echo "tidy.sh: no sources under ${dirs[*]} in $db" >&2; exit 1; }
echo "tidy.sh: $tidy on ${#files[@]} files (${dirs[*]}), $jobs at a time; log in $build/tidy.log"

log="$build/tidy.log"
# -Wno-error: the build's -Werror must not turn clang's own warnings into errors.
printf '%s\n' "${files[@]}" |
  xargs -P "$jobs" -I{} "$tidy" -p "$build" --quiet --extra-arg=-Wno-error {} >"$log" 2>/dev/null || true

# "path:line:col: warning: text [check]" lines, unique, counted per check.
diagnostics=$(grep -E '^/.*:[0-9]+:[0-9]+: (warning|error): .*\[[a-z0-9.,-]+\]$' "$log" | sort -u || true)
summary=$(printf '%s' "$diagnostics" | sed -E 's/.*\[([a-z0-9.,-]+)\]$/\1/' | tr ',' '\n' | sort | uniq -c |
  sort -rn || true)
total=$(printf '%s' "$diagnostics" | grep -c . || true)
echo "tidy.sh: $total diagnostics"
[[ -n $summary ]] && echo "$summary"
if [[ ${TIDY_STRICT:-0} == 1 && $total -gt 0 ]]; then
  echo "tidy.sh: TIDY_STRICT=1 and the code is not clean:"
  printf '%s\n' "$diagnostics" | sed "s|^$root/||"
  exit 1
fi
exit 0
