#!/usr/bin/env bash
# The bridge tests' node packages (package.json, pinned by package-lock.json)
# installed from the npm registry into the build tree:
#   npm_setup.sh BUILD_DIR    ->  BUILD_DIR/tests/integration/bridge_npm/node_modules
# Skips (77) where node or npm is missing (deploy/setup.sh installs them).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
dest="$1/tests/integration/bridge_npm"
command -v node >/dev/null && command -v npm >/dev/null || { echo "SKIP: node or npm missing"; exit 77; }
mkdir -p "$dest"
cp "$here/package.json" "$here/package-lock.json" "$dest/"
if [ -d "$dest/node_modules" ] && cmp -s "$here/package-lock.json" "$dest/node_modules/.package-lock.json.copy"; then
  echo "npm_setup: node packages up to date in $dest"
  exit 0
fi
cd "$dest"
timeout 600 npm ci --no-audit --no-fund
cp package-lock.json node_modules/.package-lock.json.copy
echo "npm_setup: installed $(ls node_modules | wc -l) packages in $dest"
