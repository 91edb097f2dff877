#!/usr/bin/env bash
# Installs the Debian packages simhuman needs, but only those that are missing.
#   scripts/deps.sh          the packages to build, test and benchmark
#   scripts/deps.sh fuzz     those plus the clang toolchain for the libFuzzer targets
#   scripts/deps.sh tidy     those plus clang-tidy (make tidy)
# To add a dependency, add it to PACKAGES (or FUZZ_PACKAGES) below; nothing else.
set -euo pipefail

PACKAGES=(
  build-essential
  cmake
  libgtest-dev
  libgmock-dev
  libbenchmark-dev
  libcli11-dev
  libglm-dev
  librecast-dev
  nlohmann-json3-dev
  libtinygltf-dev
  libepoxy-dev
  pkgconf
  libegl-dev
  libgl-dev
  libegl-mesa0
  libgl1-mesa-dri
  libstb-dev
  ffmpeg
  libglfw3-dev
  libimgui-dev
  xvfb
  xauth
  nodejs
  chromium
  libopenmpi-dev
  openmpi-bin
)
# Commands whose package is installed only when the command is missing: a Node.js
# from elsewhere (NodeSource) brings its own npm, which Debian's npm would fight.
#   command:package
COMMAND_PACKAGES=(
  npm:npm
)
FUZZ_PACKAGES=(
  clang
  libclang-rt-dev
)
TIDY_PACKAGES=(
  clang-tidy
)

wanted=("${PACKAGES[@]}")
for group in "$@"; do
  case "$group" in
    fuzz) wanted+=("${FUZZ_PACKAGES[@]}") ;;
    tidy) wanted+=("${TIDY_PACKAGES[@]}") ;;
    *) echo "deps.sh: unknown group '$group' (known: fuzz, tidy)" >&2; exit 2 ;;
  esac
done

missing=()
for pkg in "${wanted[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$pkg")
done
for entry in "${COMMAND_PACKAGES[@]}"; do
  command -v "${entry%%:*}" >/dev/null 2>&1 || missing+=("${entry#*:}")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

echo "deps.sh: installing missing packages: ${missing[*]}"
if [[ $(id -u) -eq 0 ]]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "deps.sh: not root and no sudo; install these yourself: ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
# Try with the current package lists first; refresh them only if that fails.
if ! "${as_root[@]}" apt-get install -y --no-install-recommends "${missing[@]}"; then
  "${as_root[@]}" apt-get update
  "${as_root[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi
