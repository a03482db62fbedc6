# What the bench scripts share (sourced first thing, with their arguments):
#   -h | --help   prints the calling script's header comment and exits
#   root, bin     the source tree and the build folder (OG_BUILD_DIR)
#   work          a fresh temporary folder named after the script, removed at
#                 exit together with the background process whose pid is in
#                 `background` (if one is set)
#   field FILE KEY.SUB
#                 a value from a JSON file: "-" where it is absent, a number
#                 with a fraction to one decimal (no jq on a fresh machine)
set -euo pipefail
case "${1:-}" in
  -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;;
esac
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${OG_BUILD_DIR:-$root/build}"
work="$(mktemp -d "${TMPDIR:-/tmp}/og-$(basename "$0" .sh).XXXXXX")"
background=""
trap '[ -n "$background" ] && kill "$background" 2>/dev/null; rm -rf "$work"' EXIT
field() {
  python3 -c 'import json,sys
d=json.load(open(sys.argv[1]))
for k in sys.argv[2].split("."):
    d=d.get(k) if isinstance(d,dict) else (d[int(k)] if isinstance(d,list) and k.isdigit() and int(k)<len(d) else None)
print("-" if d is None else (round(d,1) if isinstance(d,float) else d))' "$1" "$2"
}
