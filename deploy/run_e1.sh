#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the toll-station
# scenario E1 with the world and every agent as separate processes (lockstep,
# over DDS on this host). The record lands in ${1:-out/e1}.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/out/e1}"
"$root/deploy/setup.sh"
"$root/deploy/build.sh"
"$root/deploy/launch.sh" --scenario "$root/deploy/scenarios/e1_homogeneous.yaml" --out "$out"
