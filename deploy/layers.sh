#!/usr/bin/env bash
# Prints the layers of the build: every library and program target, bottom up,
# with the headers it exposes and the targets it links, as CMake sees them
# (a configure of this tree into a scratch folder; no build, nothing else is
# written). common/README.md shows its output.
#
#   deploy/layers.sh [REPO_ROOT]
#
# Columns: layer (0 links no target of the project; otherwise one more than
# the highest target it links), target, kind (static, interface, executable),
# headers (the include names og_headers, the top-level CMakeLists.txt, gives it: a
# library's are on the include path of whoever links it, an executable's are
# its own; a folder/ is included as "folder/file.hpp"), links (the targets and
# packages it links; "private:" ones reach the library's own sources only).
# The check that the includes keep to these links is tests/unit/layers.sh
# (ctest -R layers).
set -eu
case "${1:-}" in
  -h|--help) sed -n '2,/^set -eu/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
esac
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
exec bash "$here/../tests/unit/layers.sh" --print "${1:-$here/..}"
