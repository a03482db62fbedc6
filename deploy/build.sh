#!/usr/bin/env bash
# Configures (Release) and builds into build/ (or $OG_BUILD_DIR) with every core.
#
#   deploy/build.sh [--target T ...] [-DVAR=VALUE ...]
#
# Options:
#   --target T    build only T and what it links (repeatable; default: everything
#                 the configuration has, tests and benchmarks included)
#   -DVAR=VALUE   passed to cmake when configuring (e.g. -DOG_BUILD_TESTS=OFF)
#   -h, --help    this text
#
# The build folder is configured once (Release, tests and benchmarks ON unless
# told otherwise) and its cache is kept: building a few targets and then
# everything in the same folder compiles nothing twice. The configuration runs
# again only when -D options are given or the folder has none yet; cmake itself
# re-runs it when a CMakeLists.txt changed. A new folder gets the Ninja
# generator where ninja is installed (deploy/setup.sh installs it): it starts
# compiling a target's files before the libraries below it are linked, which
# on two cores cuts a whole build by about a third; a folder configured
# earlier keeps the generator it has.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OG_BUILD_DIR:-$root/build}"
usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
targets=() defs=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --target)
      [ $# -ge 2 ] || { echo "build: --target needs a name" >&2; exit 2; }
      targets+=("$2"); shift 2 ;;
    -D*) defs+=("$1"); shift ;;
    *) echo "build: unknown option '$1' (see $0 --help)" >&2; exit 2 ;;
  esac
done
if [ ! -f "$build/CMakeCache.txt" ] || [ ${#defs[@]} -gt 0 ]; then
  # the build type only on the first configuration: later ones keep the cache's
  bt=() gen=()
  grep -q '^CMAKE_BUILD_TYPE:' "$build/CMakeCache.txt" 2>/dev/null || bt=(-DCMAKE_BUILD_TYPE=Release)
  if [ ! -f "$build/CMakeCache.txt" ] && [ -z "${CMAKE_GENERATOR:-}" ] && command -v ninja >/dev/null; then
    gen=(-G Ninja)
  fi
  cmake -S "$root" -B "$build" "${gen[@]}" "${bt[@]}" "${defs[@]}" >/dev/null
fi
if [ ${#targets[@]} -gt 0 ]; then
  cmake --build "$build" -j "$(nproc)" --target "${targets[@]}"
else
  cmake --build "$build" -j "$(nproc)"
fi
