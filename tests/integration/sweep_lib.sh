# Seeded og_sim sweeps for the sweep tests (sourced after lib.sh).

# og_sweep TAG FILE SEEDS [OG_SIM ARGS...]: SEEDS seeds of scenario FILE
# into $WORK/TAG (its log in $WORK/TAG.txt); fails unless every seed has a
# row in sweep.csv
og_sweep() {
  local tag="$1" file="$2" n="$3"
  shift 3
  "$SIM" --scenario "$file" --seeds "$n" --out "$WORK/$tag" "$@" >"$WORK/$tag.txt" 2>&1 ||
    { cat "$WORK/$tag.txt"; fail "sweep of $tag failed"; }
  local rows=$(($(wc -l <"$WORK/$tag/sweep.csv") - 1))
  [ "$rows" -eq "$n" ] || fail "$tag: $rows seeds in sweep.csv, expected $n"
}

# sweep_count TAG COLUMN TEST: how many seeds of sweep TAG have COLUMN TEST
# (an awk comparison, e.g. "!= 0")
sweep_count() {
  local csv="$WORK/$1/sweep.csv" c
  c=$(head -n 1 "$csv" | tr ',' '\n' | grep -nx "$2" | cut -d: -f1)
  [ -n "$c" ] || fail "$1: no column $2 in sweep.csv"
  awk -F, -v c="$c" "NR > 1 && \$c $3" "$csv" | wc -l
}

# sweep_safe_and_live TAG WHAT: no seed of sweep TAG collided, entered the
# station or left the road, and in every seed every car got past the
# station; WHAT names the sweep in a failure
sweep_safe_and_live() {
  local tag="$1" what="$2" n flag hits stalled
  n=$(($(wc -l <"$WORK/$tag/sweep.csv") - 1))
  for flag in collision obstacle_entered road_departure; do
    hits=$(sweep_count "$tag" "$flag" "!= 0")
    [ "$hits" -eq 0 ] || { tail -n 25 "$WORK/$tag.txt"; fail "$what: $flag in $hits of $n seeds"; }
  done
  stalled=$(sweep_count "$tag" passed_all "!= 1")
  [ "$stalled" -eq 0 ] || { tail -n 25 "$WORK/$tag.txt"; fail "$what: stalled in $stalled of $n seeds"; }
}
