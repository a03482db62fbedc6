#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the toll-station
# scenario E1. The record lands in ${1:-out/e1}.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/out/e1}"
"$root/deploy/setup.sh"
"$root/deploy/build.sh"
"${OG_BUILD_DIR:-$root/build}/world/og_sim" \
  --scenario "$root/deploy/scenarios/e1_homogeneous.yaml" --out "$out"
