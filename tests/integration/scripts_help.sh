#!/usr/bin/env bash
# Every script a user runs (deploy/*.sh, deploy/security/make_security.sh,
# tests/bench/scaling.sh and flood.sh) answers --help and -h with its usage
# on stdout and status 0, and does nothing else (no install, no build, no
# run). Needs no build and no DDS.
source "$(dirname "$0")/lib.sh"
scripts=("$ROOT"/deploy/*.sh "$ROOT/deploy/security/make_security.sh" "$ROOT/tests/bench/scaling.sh"
  "$ROOT/tests/bench/flood.sh")
mkdir -p "$WORK/fake"
for tool in sudo apt-get cmake ctest og_world og_agent og_sim; do
  printf '#!/bin/sh\necho "%s called" >&2\nexit 97\n' "$tool" >"$WORK/fake/$tool"
  chmod +x "$WORK/fake/$tool"
done
[ ${#scripts[@]} -ge 9 ] || fail "expected at least 9 scripts, found ${#scripts[@]}"
for s in "${scripts[@]}"; do
  for opt in --help -h; do
    set +e
    # a fake sudo/apt-get/cmake first on PATH: were a script to do more than
    # print its usage, it would fail here rather than install or build
    out=$(cd "$WORK" && PATH="$WORK/fake:$PATH" timeout 20 bash "$s" "$opt" 2>"$WORK/err" </dev/null)
    rc=$?
    set -e
    rel=${s#"$ROOT/"}
    [ $rc -eq 0 ] || { cat "$WORK/err"; fail "$rel $opt exited $rc"; }
    [ -n "$out" ] || fail "$rel $opt printed nothing on stdout"
    grep -q "${rel##*/}\|Usage\|usage\|Options" <<<"$out" ||
      fail "$rel $opt does not look like a usage text: $(head -n 2 <<<"$out")"
    echo "ok: $rel $opt ($(wc -l <<<"$out") lines)"
  done
done
