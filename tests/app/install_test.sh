#!/usr/bin/env bash
# `cmake --install` gives a relocatable copy: the binaries and presets land under the prefix, and
# after the prefix is moved the installed plantnerf reads the presets beside itself (a marker put
# into the installed fast.json shows up in --print-config), not the source tree's.
#   tests/app/install_test.sh BUILD_DIR
set -euo pipefail
build="$1"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
for f in bin/plantnerf share/plantnerf/presets/fast.json share/plantnerf/presets/balanced.json \
         share/plantnerf/shaders/mesh.vert; do
  [[ -e "$tmp/prefix/$f" ]] || { echo "install_test: $f not installed"; cat "$tmp/install.log"; exit 1; }
done
mv "$tmp/prefix" "$tmp/moved"
sed -i 's/"description": "/"description": "INSTALLED-COPY /' "$tmp/moved/share/plantnerf/presets/fast.json"
out="$(cd "$tmp" && env -u PLANTNERF_RESOURCE_DIR -u PLANTNERF_PRESET_DIR \
         "$tmp/moved/bin/plantnerf" train --print-config --preset fast 2>&1)"
if [[ "$out" != *INSTALLED-COPY* ]]; then
  echo "install_test: the moved install did not read its own presets:"
  echo "$out" | head -20
  exit 1
fi
echo "install_test: ok (moved prefix reads $tmp/moved/share/plantnerf/presets)"
