#!/usr/bin/env bash
# The disk fills while the world records E1 (lockstep): its record directory
# is a 24 KB tmpfs in a mount namespace of the world's own. The world must
# publish ABORTED with the reason (the agents log it and stop), exit with
# the aborted status, and leave what it recorded valid: trajectory.csv cut
# at its last whole row, summary.json a complete file that says partial.
#   record_disk_full.sh DOMAIN
source "$(dirname "$0")/lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
command -v unshare >/dev/null || skip "unshare is not installed"
unshare -m --propagation private true 2>/dev/null || skip "cannot make a mount namespace here"
out="$WORK/full"
mkdir -p "$out"
pids=()
trap 'rc=$?; for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
      [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT
# the world sees a small tmpfs at $out; the files stay in the namespace, so
# it copies them out for the checks when it ends
unshare -m --propagation private bash -c '
  mount -t tmpfs -o size=24k tmpfs "$1" || exit 77
  shift; out="$1"; shift
  "$@"; rc=$?
  mkdir -p "$out.copy" && cp -a "$out"/. "$out.copy"/
  exit $rc' _ "$out" "$out" "$WORLD" --scenario "$scenario" --out "$out" --domain "$domain" \
  >"$WORK/world.log" 2>&1 &
world=$!; pids+=($world)
for k in 1 2; do
  "$AGENT" --scenario "$scenario" --vehicle $k --domain "$domain" >"$WORK/car$k.log" 2>&1 &
  pids+=($!)
done
set +e
timeout -k 5 120 tail --pid $world -f /dev/null
wait $world
rc=$?
set -e
[ $rc -eq 77 ] && skip "cannot mount a tmpfs here"
echo "world exit status $rc"
tail -n 5 "$WORK/world.log"
[ $rc -eq 4 ] || fail "the world exited with $rc, not 4 (aborted)"
grep -q "cannot write the record: cannot write .*No space left on device" "$WORK/world.log" ||
  fail "the world did not say the record could not be written, and why"
for k in 1 2; do
  grep -q "aborted by the world: cannot write the record" "$WORK/car$k.log" ||
    fail "car $k's agent was not told the episode was aborted"
done
copy="$out.copy"
# every row on disk is whole: as many fields as the header
fields=$(head -n 1 "$copy/trajectory.csv" | tr ',' '\n' | wc -l)
rows=$(($(wc -l <"$copy/trajectory.csv") - 1))
awk -F, -v n="$fields" 'NF != n { exit 1 }' "$copy/trajectory.csv" ||
  fail "trajectory.csv holds a cut-off row"
[ "$(tail -c 1 "$copy/trajectory.csv" | od -An -c | tr -d ' ')" = '\n' ] || fail "trajectory.csv does not end with a whole row"
[ "$rows" -gt 0 ] && [ "$rows" -lt 130 ] || fail "trajectory.csv holds $rows steps"
"$CHECK" json "$copy/summary.json" partial == true
steps=$(sed -nE 's/^  "steps": ([0-9]+),?/\1/p' "$copy/summary.json")
[ -n "$steps" ] && [ "$steps" -le "$rows" ] || fail "summary.json describes $steps steps, the record holds $rows"
echo "disk full at step $rows: ABORTED published, $rows whole rows kept, summary.json (steps $steps) partial"
