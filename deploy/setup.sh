#!/usr/bin/env bash
# Installs the Debian 12 packages opinion-game needs, only those missing.
# Idempotent: a second run installs nothing and takes a second.
#
#   deploy/setup.sh        (as root, or with sudo)
#   deploy/setup.sh -h | --help   this text
set -euo pipefail
case "${1:-}" in
  -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; exit 0 ;;
esac

packages=(
  build-essential cmake pkg-config ninja-build  # toolchain (ninja: deploy/build.sh)
  libeigen3-dev libnlopt-cxx-dev             # linear algebra, optimisation
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev # tests and benchmarks
  libfastrtps-dev fastddsgen fastdds-tools   # Fast DDS 2.9, IDL compiler, discovery server
  cyclonedds-dev cyclonedds-tools            # Cyclone DDS, idlc: interoperability example and test
  gnuplot-nox                                # episode.png
  iproute2 openssl util-linux procps         # namespaces, security, taskset, ps
  python3                                    # the documentation link check (tests/unit/doc_links.sh)
  clang-format                               # the format check (tests/unit/format.sh)
  libwebsocketpp-dev libasio-dev             # og_bridge's WebSocket server (header only)
  nodejs chromium                            # the bridge tests: a Foxglove client, a headless browser
)
# npm (the bridge tests' packages): Debian's, unless a nodejs from elsewhere
# brought its own
command -v npm >/dev/null || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then SUDO="sudo"; else
    echo "setup: not root and no sudo: install as root: apt-get install ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
