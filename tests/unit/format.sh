#!/usr/bin/env bash
# Every tracked C and C++ file is as clang-format leaves it (.clang-format at
# the top of the tree): a change that was not formatted fails here, naming
# the file and line.
#
#   tests/unit/format.sh SOURCE_DIR     check the tree
#   tests/unit/format.sh --self-test    a misformatted file must fail the check
#
# Exit status 77 (a skip) without clang-format or outside a git checkout.
set -euo pipefail
case "${1:-}" in
  -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; exit 0 ;;
esac
command -v clang-format >/dev/null || { echo "format: no clang-format: skipped"; exit 77; }
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [ "${1:-}" = "--self-test" ]; then
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' EXIT
  cp "$here/../../.clang-format" "$tmp/"
  printf 'int  main( ) {return 0 ;}\n' >"$tmp/bad.cpp"
  if clang-format --dry-run --Werror "$tmp/bad.cpp" 2>/dev/null; then
    echo "format: self-test: a misformatted file passed" >&2
    exit 1
  fi
  echo "format: self-test: a misformatted file is refused"
  exit 0
fi
src="${1:?usage: format.sh SOURCE_DIR}"
git -C "$src" rev-parse --git-dir >/dev/null 2>&1 || { echo "format: not a git checkout: skipped"; exit 77; }
mapfile -t files < <(git -C "$src" ls-files '*.cpp' '*.hpp' '*.c' '*.h')
[ ${#files[@]} -gt 0 ] || { echo "format: no C++ files found in $src" >&2; exit 1; }
cd "$src"
if ! clang-format --dry-run --Werror "${files[@]}"; then
  echo "format: run clang-format -i on the files above" >&2
  exit 1
fi
echo "format: ${#files[@]} files as clang-format leaves them"
