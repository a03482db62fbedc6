#!/usr/bin/env bash
# The scaling figures of tests/README.md ("Scaling with the number of cars"):
# for each scenario, the world and every agent as separate processes in real
# time at time scale 1, pinned to cores 0-1, with shared subgame solving on
# and off; and og_sim's step for reference. Prints one table row per run:
# the agents' planning per step (the slowest agent's, median and p99 over
# the episode), the CPU of all processes per step (user + sys of the world
# and every agent over the episode / steps), deadline misses and fallbacks.
# Run it with nothing else on the machine.
#
#   tests/bench/scaling.sh [SCENARIO.yaml ...]   (default: e1_homogeneous,
#                                                 three_cars, four_cars,
#                                                 five_cars_robust)
#   BUSY=1 tests/bench/scaling.sh ...            also a busy loop pinned to core 1
#   tests/bench/scaling.sh --traffic [N ...]     og_sim alone, one thread, on
#                                                 eight_cars_four_booths_robust's
#                                                 waves of four repeated 30 m
#                                                 apart to N cars (default 4 8
#                                                 16 32): per N the median step
#                                                 over STEPS (150) steps, the
#                                                 instructions per car-step over
#                                                 the first ISTEPS (20) steps
#                                                 (valgrind's callgrind), and the
#                                                 groups and bytes of the first
#                                                 step (og_bench_state)
#   tests/bench/scaling.sh -h | --help            this text
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
domain="${DOMAIN:-93}"

if [ "${1:-}" = --traffic ]; then
  shift
  sizes=("$@")
  [ ${#sizes[@]} -gt 0 ] || sizes=(4 8 16 32)
  steps="${STEPS:-150}" isteps="${ISTEPS:-20}"
  base="$root/deploy/scenarios/eight_cars_four_booths_robust.yaml"
  command -v valgrind >/dev/null || { echo "scaling: valgrind not found (apt-get install valgrind)" >&2; exit 2; }
  printf '| %-5s | %-6s | %-14s | %-22s | %s |\n' cars groups "og_sim step" \
    "instructions / car-step" "state bytes / step"
  for n in "${sizes[@]}"; do
    [[ "$n" =~ ^[1-9][0-9]*$ ]] && [ $((n % 4)) -eq 0 ] && [ "$n" -le 64 ] ||
      { echo "scaling: --traffic sizes are multiples of 4 up to 64, got '$n'" >&2; exit 2; }
    f="$work/traffic$n.yaml"
    # the file up to its cars, its first wave of four repeated every 30 m,
    # and the rest of the file
    python3 - "$base" "$n" "$f" <<'PY'
import re, sys
src, n, dst = sys.argv[1], int(sys.argv[2]), sys.argv[3]
text = open(src).read()
head, rest = text.split("\nvehicles:\n", 1)
cars = re.split(r"(?m)^(?=  - name: )", rest)
tail_at = cars[-1].find("\n\n")
last, after = cars[-1][:tail_at + 1], cars[-1][tail_at + 1:]
cars = [c for c in cars[1:-1]] + [last]
wave = cars[:4]
out = []
for w in range(n // 4):
    for k, c in enumerate(wave):
        c = re.sub(r"name: car\d+", "name: car%d" % (4 * w + k + 1), c)
        c = re.sub(r"x0: \[([-0-9.]+),", lambda m: "x0: [%.1f," % (float(m.group(1)) - 30.0 * w), c)
        out.append(c)
body = head.replace("name: eight_cars_four_booths_robust", "name: traffic%d" % n)
open(dst, "w").write(body + "\nvehicles:\n" + "".join(out) + after)
PY
    "$bin/world/og_sim" --scenario "$f" --steps "$steps" --threads 1 --out "$work/t$n" --quiet \
      >/dev/null 2>&1 || { echo "scaling: og_sim failed on $n cars" >&2; exit 1; }
    med="$(field "$work/t$n/summary.json" step_time_ms.median) ms"
    valgrind --tool=callgrind --callgrind-out-file="$work/cg$n" "$bin/world/og_sim" --scenario "$f" \
      --steps "$isteps" --threads 1 --out "$work/c$n" --quiet >"$work/cg$n.log" 2>&1
    ir=$(awk '/^summary:/ {print $2}' "$work/cg$n")
    per=$(awk -v i="$ir" -v n="$n" -v k="$isteps" 'BEGIN {printf "%.1f M", i / (n * k) / 1e6}')
    read -r groups bytes < <("$bin/tests/bench/og_bench_state" --scenario "$f" || echo "- -")
    printf '| %-5s | %-6s | %-14s | %-22s | %s |\n' "$n" "$groups" "$med" "$per" "$bytes"
  done
  exit 0
fi
scenarios=("$@")
[ ${#scenarios[@]} -gt 0 ] || scenarios=(e1_homogeneous.yaml three_cars.yaml four_cars.yaml five_cars_robust.yaml)
if [ "${BUSY:-0}" = 1 ]; then
  taskset -c 1 bash -c 'while :; do :; done' &
  background=$!
fi
printf '| %-22s | %-7s | %-18s | %-12s | %-14s | %s |\n' scenario sharing \
  "agent step med (p99)" "CPU per step" "og_sim step" "misses / fallbacks"
for sc in "${scenarios[@]}"; do
  f="$sc"
  [ -f "$f" ] || f="$root/deploy/scenarios/$sc"
  name=$(basename "$f" .yaml)
  "$bin/world/og_sim" --scenario "$f" --out "$work/sim-$name" --quiet >/dev/null 2>&1
  sim="$(field "$work/sim-$name/summary.json" step_time_ms.median) ms"
  for shared in on off; do
    out="$work/$name-$shared"
    TIMEFORMAT='%U %S'
    t=$( { time "$root/deploy/launch.sh" --scenario "$f" --out "$out" --domain "$domain" \
             --clock realtime --taskset 0,1 --shared-solving "$shared" >"$out.log" 2>&1; } 2>&1 )
    steps=$(field "$out/summary.json" steps)
    cpu=$(echo "$t" | awk -v n="$steps" '{printf "%.0f ms", 1000 * ($1 + $2) / n}')
    med=$(field "$out/summary.json" step_time_ms.median)
    p99=$(field "$out/summary.json" step_time_ms.p99)
    printf '| %-22s | %-7s | %-18s | %-12s | %-14s | %s |\n' "$name" "$shared" \
      "$med ms ($p99 ms)" "$cpu" "$sim" \
      "$(field "$out/summary.json" deadline_misses) / $(field "$out/summary.json" fallbacks)"
  done
done
