#!/usr/bin/env bash
# The test command (the CI's: .ci/run): installs what is missing, builds, runs
# the tests with ctest in build/ (or $OG_BUILD_DIR), two at a time.
#
#   deploy/test.sh [--quick] [-- CTEST_ARGS...]
#
# Options:
#   (none)        build everything (tests and benchmarks) and run every test:
#                 the unit, integration and system tiers
#   --quick       build only what the unit tier needs (the gtest executables)
#                 and run only it (ctest -L unit): no DDS, no whole episodes
#   -h, --help    this text
# Anything after `--` goes to ctest (e.g. -- -L integration, -- -R realtime).
#
# Every build here treats a compiler warning as an error (OG_WERROR).
#
# The tiers are ctest labels (tests/CMakeLists.txt):
#   unit          fast, in-process, no whole episodes
#   integration   real processes over DDS (tests/integration)
#   system        whole episodes: sweeps, robustness from random starts, real
#                 time (the real-time tests first calibrate their time scale to
#                 what this machine needs: tests/integration/lib.sh)
# Run one tier with: cd build && ctest -L '^integration$'
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
quick=0
ctest_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --quick) quick=1; shift ;;
    --) shift; ctest_args=("$@"); break ;;
    *) echo "test: unknown option '$1' (see $0 --help)" >&2; exit 2 ;;
  esac
done
"$root/deploy/setup.sh"
if [ $quick -eq 1 ]; then
  "$root/deploy/build.sh" -DOG_BUILD_TESTS=ON -DOG_WERROR=ON --target og_unit_tests
  cd "${OG_BUILD_DIR:-$root/build}"
  exec ctest --output-on-failure -j 2 --timeout 900 -L '^unit$' "${ctest_args[@]}"
fi
"$root/deploy/build.sh" -DOG_BUILD_TESTS=ON -DOG_WERROR=ON
cd "${OG_BUILD_DIR:-$root/build}"
exec ctest --output-on-failure -j 2 --timeout 900 "${ctest_args[@]}"
