#!/usr/bin/env bash
# E2 and E3 over 20 symmetry-breaking seeds, 200 steps each (model.md 9.3):
# no collision in any seed, and in E3 (car 1 on L1) the published booths
# (car 1 booth 2, car 2 booth 1) in at least 70% of the seeds.
source "$(dirname "$0")/lib.sh"
for e in e2_heterogeneous e3_l1_vs_l0; do
  "$SIM" --scenario "$SCEN/$e.yaml" --seeds 20 --out "$WORK/$e" >"$WORK/$e.txt" 2>&1 ||
    { cat "$WORK/$e.txt"; fail "sweep of $e failed"; }
  csv="$WORK/$e/sweep.csv"
  rows=$(($(wc -l <"$csv") - 1))
  [ "$rows" -eq 20 ] || fail "$e: $rows seeds in sweep.csv, expected 20"
  col() { head -n 1 "$csv" | tr ',' '\n' | grep -nx "$1" | cut -d: -f1; }
  c=$(col collision)
  hits=$(awk -F, -v c="$c" 'NR > 1 && $c != 0' "$csv" | wc -l)
  [ "$hits" -eq 0 ] || fail "$e: $hits of 20 seeds collided"
  echo "$e: no collision in 20 seeds"
done
csv="$WORK/e3_l1_vs_l0/sweep.csv"
b1=$(head -n 1 "$csv" | tr ',' '\n' | grep -nx booth_1 | cut -d: -f1)
b2=$(head -n 1 "$csv" | tr ',' '\n' | grep -nx booth_2 | cut -d: -f1)
published=$(awk -F, -v a="$b1" -v b="$b2" 'NR > 1 && $a == 2 && $b == 1' "$csv" | wc -l)
[ "$published" -ge 14 ] || fail "E3: the published booths in $published of 20 seeds (< 70%)"
echo "E3: the published booths (2, 1) in $published of 20 seeds"
tail -n 8 "$WORK/e3_l1_vs_l0.txt"

# The robust model over the same sweeps: safe (no collision, station entry or
# road departure) and live (both cars past the station) in every seed, and
# E3's outcome kept.
for e in e2_heterogeneous_robust e3_l1_vs_l0_robust; do
  "$SIM" --scenario "$SCEN/$e.yaml" --seeds 20 --out "$WORK/$e" >"$WORK/$e.txt" 2>&1 ||
    { cat "$WORK/$e.txt"; fail "sweep of $e failed"; }
  csv="$WORK/$e/sweep.csv"
  col() { head -n 1 "$csv" | tr ',' '\n' | grep -nx "$1" | cut -d: -f1; }
  for flag in collision obstacle_entered road_departure; do
    c=$(col "$flag")
    hits=$(awk -F, -v c="$c" 'NR > 1 && $c != 0' "$csv" | wc -l)
    [ "$hits" -eq 0 ] || { tail -n 25 "$WORK/$e.txt"; fail "$e: $flag in $hits of 20 seeds"; }
  done
  c=$(col passed_all)
  stalled=$(awk -F, -v c="$c" 'NR > 1 && $c != 1' "$csv" | wc -l)
  [ "$stalled" -eq 0 ] || { tail -n 25 "$WORK/$e.txt"; fail "$e: stalled in $stalled of 20 seeds"; }
  echo "$e: safe and live in 20 seeds"
done
csv="$WORK/e3_l1_vs_l0_robust/sweep.csv"
b1=$(head -n 1 "$csv" | tr ',' '\n' | grep -nx booth_1 | cut -d: -f1)
b2=$(head -n 1 "$csv" | tr ',' '\n' | grep -nx booth_2 | cut -d: -f1)
published=$(awk -F, -v a="$b1" -v b="$b2" 'NR > 1 && $a == 2 && $b == 1' "$csv" | wc -l)
[ "$published" -ge 14 ] || fail "E3 robust: the paper's booths in $published of 20 seeds (< 70%)"
echo "E3 robust: the paper's booths (2, 1) in $published of 20 seeds"
