# Shared by scripts/test and scripts/demo: install packages, configure and build.
# Environment: BUILD_DIR (default build), BUILD_TYPE (default Release), PLANTNERF_PORTABLE=1 for a
# build without -march=native, PLANTNERF_SKIP_DEPS=1 to skip apt-get.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
BUILD_TYPE="${BUILD_TYPE:-Release}"
JOBS="${JOBS:-$(nproc)}"

plantnerf_setup_and_build() {
  "$ROOT/scripts/setup-deps"
  local generator=()
  if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]] && command -v ninja >/dev/null; then
    generator=(-G Ninja)
  fi
  cmake -S "$ROOT" -B "$BUILD_DIR" "${generator[@]}" -DCMAKE_BUILD_TYPE="$BUILD_TYPE" \
    -DPLANTNERF_PORTABLE="${PLANTNERF_PORTABLE:-OFF}" "$@"
  cmake --build "$BUILD_DIR" -j "$JOBS"
}
