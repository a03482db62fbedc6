#!/usr/bin/env bash
# A short soak: deploy/soak.sh for about a minute and a half of E1 in real
# time at time scale 1 on an idle machine (slower on a busy one: see below)
# (26 s an episode: 3 episodes back to back, the world keeping its
# DDS participant and its agents across them), world and agents pinned to
# cores 0-1. Asserts from OUT/soak.json: at least 3 complete episodes, no
# fallback, no deadline miss (but for stalls of the machine, one per 100 steps:
# check_realtime in lib.sh), no collision, and no process's RSS growing by
# more than RSS_GROWTH_MAX_KIB between the end of the first episode and the end
# of the last.
#
# The bound, from measurements on this machine (2 cores, Debian 12, Fast DDS
# 2.9.1): after the first episode every process's RSS stays flat to within a
# few tens of KiB. Growth from the end of episode 1 to the end of the last:
# a 2-minute run, world 24-28 KiB, agents 0-4 KiB; a 30-minute soak (68
# episodes, 8840 steps), world 44 KiB, agents 0 KiB. The first episode is
# where RSS builds up (~20 -> ~21-23 MiB: DDS discovery and history pools,
# the planners' buffers), which is why growth is counted after it. 2 MiB is
# some 50x that noise (heap fragmentation, log buffers) yet catches a leak
# that grows with the steps: 2 episodes after the first are 260 steps, so
# 2 MiB is about 8 KiB a step (e.g. a sample, a record row or a planner's
# matrices kept every step would show up).
source "$(dirname "$0")/lib.sh"
domain="${1:-60}"
RSS_GROWTH_MAX_KIB=2048

[ "$(nproc)" -ge 2 ] || skip "needs 2 cores (the soak pins to CPUs 0-1)"
command -v taskset >/dev/null || skip "taskset (util-linux) not installed"

# the time scale this machine needs now (calibrate_scale in lib.sh: one
# lockstep episode on the same cores first): 1 when idle, slower when busy;
# the duration covers more than two episodes, so at least three complete
calibrate_scale "$SCEN/e1_homogeneous.yaml" "$domain" --taskset 0-1
duration=$(awk -v s="$SCALE" 'BEGIN { d = 2.3 * 26 / s; if (d < 60) d = 60; printf "%d", d }')
echo "soak_short: time scale $SCALE, duration $duration s"
"$ROOT/deploy/soak.sh" --duration "$duration" --time-scale "$SCALE" --scenario "$SCEN/e1_homogeneous.yaml" \
  --out "$WORK/soak" --domain "$domain" >"$WORK/soak.log" 2>&1 ||
  { tail -n 30 "$WORK/soak.log"; fail "the soak run failed"; }
sed -n '/^soak: ----/,$p' "$WORK/soak.log"
json="$WORK/soak/soak.json"
"$CHECK" json "$json" completed == true
"$CHECK" json "$json" episodes '>=' 3
check_realtime "$json"
"$CHECK" json "$json" collisions == 0
n=$(wc -l <"$WORK/soak/pids")
[ "$n" -ge 3 ] || fail "expected the world and 2 agents in the PID file, found $n processes"
for ((i = 0; i < n; i++)); do
  "$CHECK" json "$json" "processes.$i.rss_growth_kib" '<' "$RSS_GROWTH_MAX_KIB" ||
    fail "RSS of $(sed -n "$((i + 1))p" "$WORK/soak/pids") grew by more than" \
      "$RSS_GROWTH_MAX_KIB KiB after the first episode (see $WORK/soak/rss.csv)"
done
echo "soak_short: OK"
