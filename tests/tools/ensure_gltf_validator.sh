#!/usr/bin/env bash
# Makes sure the Khronos glTF validator (npm package gltf-validator) is installed under
# tests/tools/node_modules. Idempotent: does nothing when it is already there (works offline
# then); otherwise runs `npm install` (needs the npm registry once, or a warm npm cache).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [[ -f "$here/node_modules/gltf-validator/package.json" ]]; then
  exit 0
fi
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "ensure_gltf_validator: node and npm are required (Debian: apt-get install nodejs npm; scripts/setup-deps does it)" >&2
  exit 2
fi
# A lock so parallel test runs do not install twice into the same folder.
exec 9>"$here/.install.lock"
flock 9
if [[ ! -f "$here/node_modules/gltf-validator/package.json" ]]; then
  (cd "$here" && npm install --no-audit --no-fund --prefer-offline --no-package-lock >&2)
fi
