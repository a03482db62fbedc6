#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs every test.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/setup.sh"
"$root/deploy/build.sh" -DOG_BUILD_TESTS=ON
cd "${OG_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j 2 --timeout 900
