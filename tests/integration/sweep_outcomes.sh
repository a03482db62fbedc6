#!/usr/bin/env bash
# E2 and E3 over 20 symmetry-breaking seeds, 200 steps each (model.md 9.3):
# no collision in any seed, and in E3 (car 1 on L1) the published booths
# (car 1 booth 2, car 2 booth 1) in at least 70% of the seeds. Then the
# robust model over the same sweeps: safe (no collision, station entry or
# road departure) and live (both cars past the station) in every seed, and
# E3's outcome kept.
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/sweep_lib.sh"

# published NAME: seeds of sweep NAME with the paper's E3 booths (2, 1)
published() {
  local csv="$WORK/$1/sweep.csv" b1 b2
  b1=$(head -n 1 "$csv" | tr ',' '\n' | grep -nx booth_1 | cut -d: -f1)
  b2=$(head -n 1 "$csv" | tr ',' '\n' | grep -nx booth_2 | cut -d: -f1)
  awk -F, -v a="$b1" -v b="$b2" 'NR > 1 && $a == 2 && $b == 1' "$csv" | wc -l
}

for e in e2_heterogeneous e3_l1_vs_l0; do
  og_sweep "$e" "$SCEN/$e.yaml" 20
  hits=$(sweep_count "$e" collision "!= 0")
  [ "$hits" -eq 0 ] || fail "$e: $hits of 20 seeds collided"
  echo "$e: no collision in 20 seeds"
done
n=$(published e3_l1_vs_l0)
[ "$n" -ge 14 ] || fail "E3: the published booths in $n of 20 seeds (< 70%)"
echo "E3: the published booths (2, 1) in $n of 20 seeds"
tail -n 8 "$WORK/e3_l1_vs_l0.txt"

for e in e2_heterogeneous_robust e3_l1_vs_l0_robust; do
  og_sweep "$e" "$SCEN/$e.yaml" 20
  sweep_safe_and_live "$e" "$e"
  echo "$e: safe and live in 20 seeds"
done
n=$(published e3_l1_vs_l0_robust)
[ "$n" -ge 14 ] || fail "E3 robust: the paper's booths in $n of 20 seeds (< 70%)"
echo "E3 robust: the paper's booths (2, 1) in $n of 20 seeds"
