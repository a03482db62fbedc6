#!/usr/bin/env bash
# The test command (the CI's: .ci/run): installs what is missing, builds, runs
# the tests with ctest in build/ (or $OG_BUILD_DIR), two at a time.
#
#   deploy/test.sh [--quick | --sanitize] [-- CTEST_ARGS...]
#
# Options:
#   (none)        build everything (tests and benchmarks); run the unit tier
#                 built with the sanitizers (below), then every test: the
#                 unit, integration and system tiers
#   --quick       build only what the unit tier needs (the gtest executables)
#                 and run only it (ctest -L unit): no DDS, no whole episodes,
#                 no sanitizer build
#   --sanitize    only the sanitizer run of the unit tier
#   -h, --help    this text
# Anything after `--` goes to ctest (e.g. -- -L integration, -- -R realtime);
# not to the sanitizer run.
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
#
# The sanitizer run: the unit tier's gtest executables built at -O1 with
# AddressSanitizer (and its leak check) and UndefinedBehaviorSanitizer, every
# finding fatal (OG_SANITIZE), in build-asan/ (or $OG_ASAN_BUILD_DIR), run
# with ctest -L unit there.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
asan="${OG_ASAN_BUILD_DIR:-$root/build-asan}"
quick=0 sanitize_only=0
ctest_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --quick) quick=1; shift ;;
    --sanitize) sanitize_only=1; shift ;;
    --) shift; ctest_args=("$@"); break ;;
    *) echo "test: unknown option '$1' (see $0 --help)" >&2; exit 2 ;;
  esac
done
[ $quick -eq 1 ] && [ $sanitize_only -eq 1 ] && { echo "test: --quick or --sanitize, not both" >&2; exit 2; }

# the unit tier built with the sanitizers, in its own build folder; the
# scripts of the tier (doc_links, scripts_help, layers) have nothing to sanitize.
# new_delete_type_mismatch=0: Debian's Fast DDS 2.9 deletes an RTPSReader with
# the wrong size inside the library (test_dds_qos meets it), not our code.
sanitizer_tier() {
  OG_BUILD_DIR="$asan" "$root/deploy/build.sh" -DCMAKE_BUILD_TYPE=Release -DOG_SANITIZE=ON \
    -DOG_WERROR=ON -DOG_BUILD_TESTS=ON -DOG_BUILD_BENCHMARKS=OFF --target og_unit_tests
  (cd "$asan" &&
    ASAN_OPTIONS=detect_leaks=1:new_delete_type_mismatch=0 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      ctest --output-on-failure -j 2 --timeout 900 -L '^unit$' \
        -E '^(doc_links|doc_links_self_test|scripts_help|layers|layers_self_test|format|format_self_test)$')
}

"$root/deploy/setup.sh"
if [ $sanitize_only -eq 1 ]; then
  sanitizer_tier
  exit 0
fi
if [ $quick -eq 1 ]; then
  "$root/deploy/build.sh" -DOG_BUILD_TESTS=ON -DOG_WERROR=ON --target og_unit_tests
  cd "${OG_BUILD_DIR:-$root/build}"
  exec ctest --output-on-failure -j 2 --timeout 900 -L '^unit$' "${ctest_args[@]}"
fi
"$root/deploy/build.sh" -DOG_BUILD_TESTS=ON -DOG_WERROR=ON
sanitizer_tier
cd "${OG_BUILD_DIR:-$root/build}"
exec ctest --output-on-failure -j 2 --timeout 900 "${ctest_args[@]}"
