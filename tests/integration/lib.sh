# Shared helpers of the integration tests (sourced). Every test works in a
# fresh temporary directory and stops whatever it started.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="${OG_BUILD_DIR:-$ROOT/build}"
CHECK="$BIN/tests/integration/og_check"
SIM="$BIN/world/og_sim"
WORLD="$BIN/world/og_world"
AGENT="$BIN/agents/og_agent"
EXTERNAL="$BIN/agents/og_external_driver"
SCEN="$ROOT/deploy/scenarios"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/og-test.XXXXXX")"
keep_work() { echo "test files kept in $WORK"; }
trap 'rc=$?; [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT

# wait_rows FILE N: wait (at most 60 s) until trajectory FILE holds N steps;
# sets ROWS to the number it holds
wait_rows() {
  local i
  for i in $(seq 600); do
    ROWS=$(($(wc -l <"$1" 2>/dev/null || echo 1) - 1))
    [ "$ROWS" -ge "$2" ] && return 0
    sleep 0.1
  done
  fail "the episode did not reach step $2 ($1 holds $ROWS)"
}

# skip: ctest maps exit code 77 to "skipped" (SKIP_RETURN_CODE)
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }
