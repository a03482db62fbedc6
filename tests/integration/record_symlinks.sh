#!/usr/bin/env bash
# Records are never written through a link planted in --out: og_sim and
# og_world, with a record name in --out a symbolic link to a file (each name
# they write in turn), refuse at once, naming the path, and the link's
# target keeps its bytes and its modification time; a name that is a hard
# link to another file is replaced, the other file untouched. An --out that
# is itself a symbolic link to a folder works (og_sim, and og_world with its
# agents by deploy/launch.sh).
#   record_symlinks.sh DOMAIN
source "$(dirname "$0")/lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
# the victim: a file of the size the red team's was
head -c 51716 /dev/urandom >"$WORK/victim"
touch -d '2020-01-02 03:04:05.123456789' "$WORK/victim"
cp -p "$WORK/victim" "$WORK/victim.orig"
stamp() { stat -c '%y %s' "$1"; }
before=$(stamp "$WORK/victim")
untouched() {  # untouched WHAT: the victim keeps its bytes and its mtime
  cmp -s "$WORK/victim" "$WORK/victim.orig" || fail "$1: the link's target was written"
  [ "$(stamp "$WORK/victim")" = "$before" ] ||
    fail "$1: the link's target changed ($(stamp "$WORK/victim"), was $before)"
}
# refused PROGRAM NAME command...: the program, with --out/NAME a link to the
# victim, exits non-zero within 20 s saying the path is a symbolic link
refused() {
  local what="$1" name="$2" out rc
  shift 2
  out="$WORK/out-$what-${name#.}"
  mkdir -p "$out"
  ln -s "$WORK/victim" "$out/$name"
  set +e
  timeout 20 "$@" --out "$out" >"$out.log" 2>&1 </dev/null
  rc=$?
  set -e
  [ $rc -ne 0 ] && [ $rc -ne 124 ] || { cat "$out.log"; fail "$what with $name a link: status $rc"; }
  grep -q "'$out/$name' is a symbolic link" "$out.log" ||
    { cat "$out.log"; fail "$what with $name a link: no message naming '$out/$name'"; }
  untouched "$what, $name"
  [ -L "$out/$name" ] || fail "$what replaced the link $out/$name"
  echo "$what: $name a symbolic link: refused (status $rc), its target untouched"
}
for name in trajectory.csv summary.json summary.json.tmp episode.png .og_write_check; do
  refused og_sim "$name" "$SIM" --scenario "$scenario" --steps 3 --quiet
  refused og_world "$name" "$WORLD" --scenario "$scenario" --domain "$domain" --join-timeout 5
done
refused og_sim_sweep sweep.csv "$SIM" --scenario "$scenario" --steps 3 --seeds 1
refused og_sim_sweep sweep.csv.tmp "$SIM" --scenario "$scenario" --steps 3 --seeds 1
# launch.sh's logs likewise (refused before any process starts)
for name in world.log car2.log; do
  mkdir -p "$WORK/out-launch-$name/logs"
  ln -s "$WORK/victim" "$WORK/out-launch-$name/logs/$name"
  set +e
  "$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$WORK/out-launch-$name" \
    --domain "$domain" >"$WORK/launch-$name.log" 2>&1
  rc=$?
  set -e
  [ $rc -eq 2 ] && grep -q "'$WORK/out-launch-$name/logs/$name' is a symbolic link" \
    "$WORK/launch-$name.log" || { cat "$WORK/launch-$name.log"; fail "launch.sh wrote through logs/$name"; }
  untouched "launch.sh, logs/$name"
done
echo "launch.sh: a log name a symbolic link: refused, its target untouched"
# hard links: an earlier record's names, as far as they go, are replaced
mkdir -p "$WORK/hard"
for name in trajectory.csv summary.json; do ln "$WORK/victim" "$WORK/hard/$name"; done
"$SIM" --scenario "$scenario" --steps 3 --quiet --out "$WORK/hard" >"$WORK/hard.log" 2>&1 ||
  { cat "$WORK/hard.log"; fail "og_sim over hard-linked record names failed"; }
untouched "og_sim, hard links"
[ "$(stat -c %h "$WORK/victim")" -eq 1 ] || fail "the victim is still linked from the record"
"$CHECK" csv-rows "$WORK/hard/trajectory.csv" 3
echo "og_sim: hard-linked record names replaced, the other file untouched"
# --out a symbolic link to a folder: allowed
mkdir -p "$WORK/real-sim" "$WORK/real-world"
ln -s "$WORK/real-sim" "$WORK/link-sim"
ln -s "$WORK/real-world" "$WORK/link-world"
"$SIM" --scenario "$scenario" --steps 3 --quiet --out "$WORK/link-sim" >"$WORK/link-sim.log" 2>&1 ||
  { cat "$WORK/link-sim.log"; fail "og_sim with --out a link to a folder failed"; }
"$CHECK" csv-rows "$WORK/real-sim/trajectory.csv" 3
"$CHECK" json "$WORK/real-sim/summary.json" partial == false
"$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$WORK/link-world" --domain "$domain" \
  >"$WORK/launch.log" 2>&1 || { tail -n 30 "$WORK/launch.log"; fail "launch.sh with --out a link failed"; }
"$CHECK" csv-rows "$WORK/real-world/trajectory.csv" 130
"$CHECK" json "$WORK/real-world/summary.json" partial == false
[ -L "$WORK/link-world" ] && [ -L "$WORK/link-sim" ] || fail "an --out link was replaced"
echo "--out a symbolic link to a folder: og_sim and og_world wrote their records in it"
