#!/usr/bin/env bash
# Malformed scenario files and command-line arguments end every program with
# a message naming what was wrong and a non-zero status.
source "$(dirname "$0")/lib.sh"
expect_fail() {  # expect_fail "message part" command...
  local want="$1"; shift
  set +e
  out=$("$@" 2>&1 </dev/null)
  rc=$?
  set -e
  [ $rc -ne 0 ] || fail "'$*' exited 0"
  grep -q -- "$want" <<<"$out" || fail "'$*' said: $out -- expected it to mention '$want'"
  echo "ok (status $rc): $* -> $(head -n 1 <<<"$out")"
}
sed 's/^dt: .*/dt: -0.2/' "$SCEN/e1_homogeneous.yaml" >"$WORK/neg_dt.yaml"
grep -q '^dt: -0.2' "$WORK/neg_dt.yaml" || fail "test set-up: no top-level dt in e1_homogeneous.yaml"
printf 'name: broken\ndt: 0.2\nsteps: [1, 2\n' >"$WORK/syntax.yaml"
for prog in "$WORLD" "$AGENT --vehicle 1" "$SIM --out $WORK/o"; do
  # shellcheck disable=SC2086
  expect_fail "dt" $prog --scenario "$WORK/neg_dt.yaml"
  # shellcheck disable=SC2086
  expect_fail "line" $prog --scenario "$WORK/syntax.yaml"
  # shellcheck disable=SC2086
  expect_fail "not found\|cannot\|does not exist" $prog --scenario "$WORK/missing.yaml"
done
expect_fail "vehicle" "$AGENT" --scenario "$SCEN/e1_homogeneous.yaml" --vehicle 9
expect_fail "policy" "$AGENT" --scenario "$SCEN/e1_homogeneous.yaml" --vehicle 1 --policy L7
expect_fail "clock" "$WORLD" --scenario "$SCEN/e1_homogeneous.yaml" --clock sometimes
expect_fail "time-scale" "$WORLD" --scenario "$SCEN/e1_homogeneous.yaml" --time-scale -1
expect_fail "domain" "$WORLD" --scenario "$SCEN/e1_homogeneous.yaml" --domain 999
expect_fail "vehicle" "$EXTERNAL" --booth-y 0
# every command-line string is bounded at parse, the message naming the
# option and the bound: a 65-character world id would go out cut to the
# IDL's 64, and the world would take its own cut id for another world's
id65=$(printf 'w%.0s' $(seq 65))
expect_fail "--world-id: the value has 65 characters, more than 64" \
  "$WORLD" --scenario "$SCEN/e1_homogeneous.yaml" --world-id "$id65"
expect_fail "--agent-id: the value has 65 characters, more than 64" \
  "$AGENT" --scenario "$SCEN/e1_homogeneous.yaml" --vehicle 1 --agent-id "$id65"
expect_fail "--agent-id: the value 'car 1' holds a character other than printable ASCII" \
  "$AGENT" --scenario "$SCEN/e1_homogeneous.yaml" --vehicle 1 --agent-id "car 1"
long=$(printf 'd%.0s' $(seq 4097))
expect_fail "--out: the value has 4097 characters, more than 4096" \
  "$SIM" --scenario "$SCEN/e1_homogeneous.yaml" --out "$long"
expect_fail "--identity: the value has 65 characters, more than 64" \
  "$WORLD" --scenario "$SCEN/e1_homogeneous.yaml" --identity "$id65"
# a scenario file past the size cap (1 MiB) is refused by its size, before
# it is parsed: E1 with a comment that makes it one byte too long
e1="$SCEN/e1_homogeneous.yaml"
{ cat "$e1"; printf '# '; head -c $((1048576 - $(wc -c <"$e1") - 2)) /dev/zero | tr '\0' x; echo; } \
  >"$WORK/big.yaml"
[ "$(wc -c <"$WORK/big.yaml")" -eq 1048577 ] || fail "test set-up: big.yaml is not 1 MiB + 1 byte"
for prog in "$WORLD" "$AGENT --vehicle 1" "$SIM --out $WORK/o"; do
  # shellcheck disable=SC2086
  expect_fail "big.yaml' is 1048577 bytes (1.0 MiB), more than the 1048576 bytes (1.0 MiB) a scenario file may hold" \
    $prog --scenario "$WORK/big.yaml"
done
